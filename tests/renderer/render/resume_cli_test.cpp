// sonar-render killed for real: a SIGKILL after some frames landed, then
// --resume, gives the bytes of a run never interrupted; SIGTERM leaves no
// temporary file and exits 143; a killed --overwrite never leaves metadata
// of the old dataset beside new frames; shards merge into the whole run.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "support/cli_run.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kExample = fs::path(SONAR_SOURCE_DIR) / "examples" / "default";

std::string bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The folder's files by name, with their bytes.
std::map<std::string, std::string> files_in(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename().string()] = bytes_of(e.path());
  return files;
}

bool has_temp_file(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

// The JSON of a file, or null while it is not there.
nlohmann::json json_of(const fs::path& p) {
  if (!fs::exists(p)) return nullptr;
  return nlohmann::json::parse(bytes_of(p), nullptr, false);
}

class ResumeCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sonar_resume_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    // The bundled example's first 150 poses: long enough on one thread to be
    // caught mid-way, short enough for a test.
    std::ifstream in(kExample / "poses.csv");
    std::ofstream out(dir_ / "poses.csv");
    std::string line;
    for (int i = 0; i <= 150 && std::getline(in, line); ++i) out << line << "\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> args(const fs::path& out, const std::vector<std::string>& extra) const {
    std::vector<std::string> a = {SONAR_RENDER_EXE, "--scene", (kExample / "scene.gltf").string(),
                                  "--poses", (dir_ / "poses.csv").string(), "--sonar", "didson300",
                                  "--out", out.string(), "--threads", "1", "-q", "--fan"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  std::string command(const fs::path& out, const std::vector<std::string>& extra) const {
    std::string c;
    for (const std::string& a : args(out, extra)) c += (c.empty() ? "" : " ") + a;
    return c;
  }
  sonar::test::CliRun run(const fs::path& out, const std::vector<std::string>& extra) const {
    const std::vector<std::string> a = args(out, extra);
    std::string rest;
    for (std::size_t i = 1; i < a.size(); ++i) rest += " " + a[i];
    return sonar::test::run_command(a[0], rest);
  }
  // Starts sonar-render, its output into a file.
  pid_t spawn(const fs::path& out, const std::vector<std::string>& extra) const {
    std::vector<std::string> a = args(out, extra);
    std::vector<char*> argv;
    for (std::string& s : a) argv.push_back(s.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string log = (dir_ / "log.txt").string();
    posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    pid_t pid = -1;
    EXPECT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
    posix_spawn_file_actions_destroy(&actions);
    return pid;
  }
  // Waits until `ready` holds (polling), at most 60 s; false if the process ended first.
  template <class F>
  static bool wait_for(pid_t pid, F&& ready) {
    const auto until = std::chrono::steady_clock::now() + 60s;
    while (std::chrono::steady_clock::now() < until) {
      if (ready()) return true;
      int status = 0;
      if (::waitpid(pid, &status, WNOHANG) == pid) return ready();
      std::this_thread::sleep_for(2ms);
    }
    return false;
  }
  static int end(pid_t pid, int sig) {
    ::kill(pid, sig);
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : -1;
  }
  static std::size_t frames_listed(const fs::path& manifest) {
    const nlohmann::json m = json_of(manifest);
    return m.is_object() && m.contains("frames") ? m["frames"].size() : 0;
  }
  fs::path dir_;
};

// Killed after 5 frames landed (manifest and all), then --resume: all files
// as an uninterrupted run wrote them. The same for a shard (--frames).
TEST_F(ResumeCli, SigkillThenResumeGivesTheWholeRunsBytes) {
  for (const std::vector<std::string>& range : {std::vector<std::string>{}, std::vector<std::string>{"--frames", "10:140"}}) {
    const fs::path whole = dir_ / "whole", part = dir_ / "part";
    fs::remove_all(whole);
    fs::remove_all(part);
    ASSERT_EQ(run(whole, range).exit_code, 0);
    const std::string manifest = range.empty() ? "manifest.json" : "manifest_frames_10-140.json";
    const pid_t pid = spawn(part, range);
    ASSERT_TRUE(wait_for(pid, [&] { return frames_listed(part / manifest) >= 5; })) << bytes_of(dir_ / "log.txt");
    EXPECT_EQ(end(pid, SIGKILL), 128 + SIGKILL);
    const nlohmann::json killed = json_of(part / manifest);
    ASSERT_EQ(killed["complete"], false) << "the run ended before it was killed";
    EXPECT_TRUE(fs::exists(part / "sonar.json"));
    EXPECT_TRUE(fs::exists(part / "poses_gt.csv"));
    std::vector<std::string> again = range;
    const sonar::test::CliRun refused = run(part, again);
    EXPECT_EQ(refused.exit_code, 1);
    EXPECT_NE(refused.out.find("--resume"), std::string::npos) << refused.out;
    again.push_back("--resume");
    const sonar::test::CliRun resumed = run(part, again);
    ASSERT_EQ(resumed.exit_code, 0) << resumed.out;
    EXPECT_FALSE(has_temp_file(part));
    const auto a = files_in(whole), b = files_in(part);
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, bytes] : a) EXPECT_TRUE(b.count(name) && b.at(name) == bytes) << name << " differs";
    // Resumed again: nothing to do, nothing changes.
    ASSERT_EQ(run(part, again).exit_code, 0);
    EXPECT_TRUE(files_in(part) == a);
  }
}

// SIGTERM: the run stops between frames, lists what landed, removes its
// temporary files and exits 128 + 15.
TEST_F(ResumeCli, SigtermLeavesNoTemporaryFile) {
  const fs::path out = dir_ / "out";
  const pid_t pid = spawn(out, {"--exr"});
  ASSERT_TRUE(wait_for(pid, [&] { return frames_listed(out / "manifest.json") >= 2; }));
  EXPECT_EQ(end(pid, SIGTERM), 143) << bytes_of(dir_ / "log.txt");
  EXPECT_FALSE(has_temp_file(out));
  const nlohmann::json m = json_of(out / "manifest.json");
  EXPECT_EQ(m["complete"], false);
  for (const auto& e : m["frames"])
    for (std::size_t i = 0; i < e["files"].size(); ++i)
      EXPECT_EQ(fs::file_size(out / e["files"][i].get<std::string>()), e["bytes"][i].get<std::uintmax_t>()) << e;
  // One line says what happened and what finishes the run.
  const std::string log = bytes_of(dir_ / "log.txt");
  EXPECT_EQ(sonar::test::count_lines(log), 1) << log;
  EXPECT_NE(log.find("--resume"), std::string::npos) << log;
  EXPECT_EQ(run(out, {"--exr", "--resume"}).exit_code, 0);
  EXPECT_EQ(json_of(out / "manifest.json")["complete"], true);
}

// --overwrite --seed 2 over a seed-1 dataset, killed at several moments: no
// metadata ever says seed 1 beside a seed-2 frame, nor seed 2 beside a seed-1 one.
TEST_F(ResumeCli, KilledOverwriteNeverMixesSeeds) {
  const fs::path out = dir_ / "out";
  ASSERT_EQ(run(out, {"--seed", "1"}).exit_code, 0);
  const auto seed1 = files_in(out);
  for (const int landed : {-1, 0, 3}) {
    const pid_t pid = spawn(out, {"--seed", "2", "--overwrite"});
    if (landed >= 0)  // else at once, wherever the run is
      ASSERT_TRUE(wait_for(pid, [&] {
        const nlohmann::json s = json_of(out / "sonar.json");
        return s.is_object() && s["seed"] == 2 && frames_listed(out / "manifest.json") >= std::size_t(landed);
      }));
    end(pid, SIGKILL);
    const nlohmann::json sonar = json_of(out / "sonar.json");
    for (const auto& [name, bytes] : files_in(out)) {
      if (name.rfind("frame_", 0) != 0 && name.rfind("fan_", 0) != 0) continue;
      const bool old = seed1.count(name) && seed1.at(name) == bytes;
      ASSERT_TRUE(sonar.is_object()) << name << " without sonar.json (killed when " << landed << " landed)";
      EXPECT_EQ(sonar["seed"], old ? 1 : 2) << name << " (killed when " << landed << " landed)";
    }
    for (const auto& e : fs::directory_iterator(out))
      if (e.path().filename().string().rfind("manifest", 0) == 0) {
        const nlohmann::json m = json_of(e.path());
        if (m.is_object()) EXPECT_EQ(m["sonar"], sonar) << e.path();
      }
  }
  ASSERT_EQ(run(out, {"--seed", "2", "--resume"}).exit_code, 0);
  EXPECT_EQ(json_of(out / "manifest.json")["sonar"]["seed"], 2);
}

// Shards with options that change the bytes are refused in one line naming
// the shard and the field; shards alike merge into the whole run's manifest.
TEST_F(ResumeCli, ShardsAgreeOrAreRefusedAndMerge) {
  const fs::path whole = dir_ / "whole", split = dir_ / "split";
  ASSERT_EQ(run(whole, {}).exit_code, 0);
  ASSERT_EQ(run(split, {"--frames", ":20"}).exit_code, 0);
  for (const std::vector<std::string>& other :
       {std::vector<std::string>{"--png-compression", "none"}, {"--exr"}, {"--embree-isa", "sse2"}, {"--seed", "4"}}) {
    std::vector<std::string> a = {"--frames", "20:"};
    a.insert(a.end(), other.begin(), other.end());
    const sonar::test::CliRun r = run(split, a);
    EXPECT_EQ(r.exit_code, 1) << other[0];
    EXPECT_EQ(sonar::test::count_lines(r.out), 1) << r.out;
    EXPECT_TRUE(r.out.find("manifest_frames_-20.json") != std::string::npos ||
                r.out.find("sonar.json") != std::string::npos)
        << r.out;
    EXPECT_FALSE(fs::exists(split / "frame_000020.png")) << other[0];
  }
  const sonar::test::CliRun gap = sonar::test::run_command(SONAR_RENDER_EXE, "--merge-shards --out " + split.string());
  EXPECT_EQ(gap.exit_code, 1);
  EXPECT_EQ(sonar::test::count_lines(gap.out), 1) << gap.out;
  EXPECT_NE(gap.out.find("frame 20"), std::string::npos) << gap.out;
  ASSERT_EQ(run(split, {"--frames", "20:"}).exit_code, 0);
  const sonar::test::CliRun merged = sonar::test::run_command(SONAR_RENDER_EXE, "--merge-shards -q --out " + split.string());
  ASSERT_EQ(merged.exit_code, 0) << merged.out;
  for (const auto& [name, bytes] : files_in(whole)) EXPECT_TRUE(bytes_of(split / name) == bytes) << name << " differs";
}

}  // namespace
