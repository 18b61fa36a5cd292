#pragma once
// The files a run leaves in its output folder, read back: the manifests
// (manifest.json for a whole run, manifest_frames_A-B.json for --frames A:B),
// what in them must agree between runs sharing a folder, which frames have
// landed, and the merge of the shard manifests into a whole run's.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace sonar {

// The manifests in `dir`, by name.
std::vector<std::filesystem::path> manifests_in(const std::filesystem::path& dir);
// Throws InputError(path, "line N", ...) when it is not a JSON object.
nlohmann::json read_manifest(const std::filesystem::path& path);
// The manifest's text as written (the same JSON gives the same bytes).
std::string manifest_text(const nlohmann::json& manifest);

// What decides a run's bytes: the manifest without its frame range, frames,
// state and culled meshes (the parts runs splitting one trajectory differ in).
nlohmann::json run_identity(const nlohmann::json& manifest);
// The first field (dotted path, "sonar.seed") in which two JSON values
// differ, with both values; empty when they are equal.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b, const std::string& path = "");

// A frame entry of a manifest whose files are all in `dir` with their
// recorded sizes.
bool frame_landed(const std::filesystem::path& dir, const nlohmann::json& entry);
// The entry of a landed frame: its files' sizes read from `dir`.
nlohmann::json frame_entry(const std::filesystem::path& dir, std::int64_t frame, double time_s,
                           const std::vector<std::string>& files);

// Removes the dataset sonar-render wrote in `dir`: the manifests first (so
// that nothing describes frames about to go), then the frames, the ground
// truth, the sonar description and temporary files. Other files stay.
void remove_dataset(const std::filesystem::path& dir);

// sonar-render --merge-shards: checks that `dir`'s shard manifests agree and
// cover every pose of its poses_gt.csv with landed frames, and writes
// manifest.json (atomically), as a whole run would have. Throws OutputError
// or InputError naming the shard or frame at fault. Returns the frames merged.
std::size_t merge_shard_manifests(const std::filesystem::path& dir, bool overwrite);

}  // namespace sonar
