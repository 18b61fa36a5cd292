#include "render/dataset_files.h"

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <system_error>

#include "common/atomic_file.h"
#include "common/error.h"
#include "output/coco_writer.h"
#include "output/frame_products.h"
#include "render/render_job.h"
#include "trajectory/pose_csv.h"

namespace sonar {

namespace fs = std::filesystem;

namespace {

const std::regex kManifest(R"(manifest(_frames_-?[0-9]*--?[0-9]*)?\.json)");
const std::regex kShardManifest(R"(manifest_frames_-?[0-9]*--?[0-9]*\.json)");

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

template <typename Match>
std::vector<fs::path> files_where(const fs::path& dir, Match&& match) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (match(it->path().filename().string())) found.push_back(it->path());
  std::sort(found.begin(), found.end());
  return found;
}

std::vector<fs::path> files_matching(const fs::path& dir, const std::regex& re) {
  return files_where(dir, [&](const std::string& name) { return std::regex_match(name, re); });
}

// A file name of the folder itself, not a path out of it.
bool plain_name(const std::string& name) {
  return !name.empty() && name != "." && name != ".." && name.find('/') == std::string::npos;
}

std::string frame_text(const nlohmann::json& entry) {
  return entry.is_object() && entry.contains("frame") ? entry["frame"].dump() : "?";
}

}  // namespace

std::vector<fs::path> manifests_in(const fs::path& dir) { return files_matching(dir, kManifest); }

nlohmann::json read_manifest(const fs::path& path) {
  const std::string text = read_bytes(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const std::size_t line = 1 + std::count(text.begin(), text.begin() + std::min(e.byte, text.size()), '\n');
    throw InputError(path.string(), "line " + std::to_string(line), "not JSON");
  }
  if (!j.is_object()) throw InputError(path.string(), "", "not a manifest (a JSON object is needed)");
  if (!j.contains("frames") || !j["frames"].is_array())
    throw InputError(path.string(), "field frames", "a list of frames is needed");
  return j;
}

std::string manifest_text(const nlohmann::json& manifest) { return manifest.dump(2) + "\n"; }

nlohmann::json run_identity(const nlohmann::json& manifest) {
  nlohmann::json id = manifest;
  for (const char* k : {"frames", "frame_range", "complete"}) id.erase(k);
  if (id.contains("meshes") && id["meshes"].is_object()) {
    id["meshes"].erase("kept");
    id["meshes"].erase("within_reach");
  }
  return id;
}

std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path) {
  if (a.is_object() && b.is_object()) {
    std::set<std::string> keys;
    for (const auto& [k, v] : a.items()) keys.insert(k);
    for (const auto& [k, v] : b.items()) keys.insert(k);
    for (const std::string& k : keys) {
      const std::string sub = path.empty() ? k : path + "." + k;
      if (!a.contains(k) || !b.contains(k)) return sub + " (" + (a.contains(k) ? a[k].dump() : "absent") +
                                                    " against " + (b.contains(k) ? b[k].dump() : "absent") + ")";
      const std::string d = first_difference(a[k], b[k], sub);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array() && b.is_array() && a.size() == b.size()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string d = first_difference(a[i], b[i], path + "[" + std::to_string(i) + "]");
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a == b) return "";
  return (path.empty() ? std::string("the whole") : path) + " (" + a.dump() + " against " + b.dump() + ")";
}

bool frame_landed(const fs::path& dir, const nlohmann::json& entry) {
  if (!entry.is_object() || !entry.contains("files") || !entry.contains("bytes")) return false;
  const nlohmann::json &files = entry["files"], &bytes = entry["bytes"];
  if (!files.is_array() || !bytes.is_array() || files.size() != bytes.size() || files.empty()) return false;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (!files[i].is_string() || !bytes[i].is_number_unsigned()) return false;
    const std::string name = files[i].get<std::string>();
    std::error_code ec;
    if (!plain_name(name) || !fs::is_regular_file(dir / name, ec) ||
        fs::file_size(dir / name, ec) != bytes[i].get<std::uintmax_t>() || ec)
      return false;
  }
  return true;
}

nlohmann::json frame_entry(const fs::path& dir, std::int64_t frame, double time_s,
                           const std::vector<std::string>& files) {
  nlohmann::json sizes = nlohmann::json::array();
  for (const std::string& f : files) {
    std::error_code ec;
    const std::uintmax_t n = fs::file_size(dir / f, ec);
    if (ec) throw OutputError((dir / f).string() + ": written but cannot be read back: " + ec.message());
    sizes.push_back(n);
  }
  return {{"frame", frame}, {"time_s", time_s}, {"files", files}, {"bytes", sizes}};
}

void remove_dataset(const fs::path& dir) {
  const RunFileNames names = run_file_names(std::nullopt);
  std::vector<fs::path> doomed = manifests_in(dir);  // first: nothing may describe what goes next
  for (const fs::path& p : files_where(dir, is_frame_file_name)) doomed.push_back(p);
  for (const std::string& stem : coco_stems()) {
    const std::regex coco(stem + R"((_frames_-?[0-9]*--?[0-9]*)?\.json)");
    for (const fs::path& p : files_matching(dir, coco)) doomed.push_back(p);
  }
  doomed.push_back(dir / names.poses);
  doomed.push_back(dir / names.sonar);
  for (const fs::path& p : doomed) {
    std::error_code ec;
    fs::remove(p, ec);
    if (ec) throw OutputError(p.string() + ": cannot remove it to replace the dataset: " + ec.message());
  }
  remove_stale_temp_files(dir);
}

std::size_t merge_shard_manifests(const fs::path& dir, bool overwrite) {
  const std::vector<fs::path> shards = files_matching(dir, kShardManifest);
  if (shards.empty()) throw OutputError(dir.string() + ": no manifest_frames_*.json to merge");
  std::vector<nlohmann::json> manifests;
  for (const fs::path& s : shards) manifests.push_back(read_manifest(s));
  const nlohmann::json identity = run_identity(manifests[0]);
  for (std::size_t i = 1; i < shards.size(); ++i) {
    const std::string d = first_difference(identity, run_identity(manifests[i]));
    if (!d.empty())
      throw OutputError(shards[i].string() + ": field " + d + ": differs from " + shards[0].filename().string() +
                        " (shards of one dataset must be rendered alike)");
  }
  const nlohmann::json& gt = manifests[0].value("ground_truth", nlohmann::json());
  if (!gt.is_string() || !plain_name(gt.get<std::string>()))
    throw InputError(shards[0].string(), "field ground_truth", "the ground truth's file name is needed");
  const fs::path poses_path = dir / gt.get<std::string>();
  const Trajectory trajectory = load_pose_csv(poses_path.string());

  // Every frame's entry, from whichever shard lists it; overlaps must agree.
  std::map<std::int64_t, std::pair<const nlohmann::json*, std::size_t>> entries;
  std::set<std::size_t> kept;
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const nlohmann::json& frames = manifests[i]["frames"];
    for (std::size_t k = 0; k < frames.size(); ++k) {
      const nlohmann::json& e = frames[k];
      if (!e.is_object() || !e.contains("frame") || !e["frame"].is_number_integer())
        throw InputError(shards[i].string(), "field frames[" + std::to_string(k) + "]", "needs an integer frame");
      const auto [it, fresh] = entries.emplace(e["frame"].get<std::int64_t>(), std::make_pair(&e, i));
      if (!fresh && *it->second.first != e)
        throw OutputError(shards[i].string() + ": frame " + frame_text(e) + ": its entry differs from " +
                          shards[it->second.second].filename().string() + "'s");
    }
    const nlohmann::json meshes = manifests[i].value("meshes", nlohmann::json::object());
    if (!meshes.is_object() || !meshes.contains("kept") || !meshes["kept"].is_array())
      throw InputError(shards[i].string(), "field meshes.kept", "the list of meshes kept is needed");
    for (const nlohmann::json& m : meshes["kept"]) {
      if (!m.is_number_unsigned())
        throw InputError(shards[i].string(), "field meshes.kept", "mesh indices are needed");
      kept.insert(m.get<std::size_t>());
    }
  }
  nlohmann::json frames = nlohmann::json::array();
  std::set<std::int64_t> posed;
  for (const Pose& p : trajectory.poses) {
    posed.insert(p.frame);
    const auto it = entries.find(p.frame);
    if (it == entries.end())
      throw OutputError(poses_path.string() + ": frame " + std::to_string(p.frame) +
                        ": in no shard manifest (a shard is missing or unfinished: --resume it)");
    if (!frame_landed(dir, *it->second.first))
      throw OutputError(shards[it->second.second].string() + ": frame " + std::to_string(p.frame) +
                        ": a file it lists is missing or not of its recorded size");
    frames.push_back(*it->second.first);
  }
  for (const auto& [frame, where] : entries)
    if (!posed.count(frame))
      throw OutputError(shards[where.second].string() + ": frame " + std::to_string(frame) + ": not in " +
                        poses_path.filename().string());

  nlohmann::json merged = manifests[0];
  merged.erase("frame_range");
  merged["meshes"]["kept"] = kept;
  merged["meshes"]["within_reach"] = kept.size();
  merged["frames"] = frames;
  merged["complete"] = true;
  const std::string text = manifest_text(merged);
  const fs::path out = dir / run_file_names(std::nullopt).manifest;
  const bool same = fs::exists(out) && read_bytes(out) == text;
  if (!overwrite && fs::exists(out) && !same)
    throw OutputError(out.string() + ": exists with other content (pass --overwrite to replace it)");
  // The labels' COCO shards, one per shard manifest, into the whole run's
  // files (the same bytes again when the merge is repeated).
  if (merged.contains("labels")) {
    const bool fan = merged.value("outputs", nlohmann::json::object()).value("fan_png", false);
    for (std::size_t g = 0; g < (fan ? 2u : 1u); ++g) {
      const std::string& stem = coco_stems()[g];
      const std::vector<CocoShard> coco = coco_shards_in(dir, stem);
      for (const fs::path& s : shards) {
        const std::string range = s.filename().string().substr(std::string("manifest").size());  // "_frames_A-B.json"
        if (!fs::exists(dir / (stem + range)))
          throw OutputError((dir / (stem + range)).string() + ": missing, though " + s.filename().string() +
                            " has labels (the shard did not finish: --resume it)");
      }
      if (coco.size() != shards.size())
        throw OutputError(dir.string() + ": " + std::to_string(coco.size()) + " " + stem + "_frames_*.json for " +
                          std::to_string(shards.size()) + " shard manifests (remove the stray ones)");
      merge_coco_shards(coco, dir / (stem + ".json"), overwrite || same);
    }
  }
  write_file_atomically(out, text);
  return frames.size();
}

}  // namespace sonar
