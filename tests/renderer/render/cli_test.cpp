// sonar-render end to end: the bundled example renders, and each malformed
// input ends with one line naming the file and the place at fault, a
// non-zero exit and nothing written.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include "support/cli_run.h"

#include <OpenImageIO/imageio.h>

#include "sonar/sonar_description.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <vector>
#include <fstream>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;

using sonar::test::CliRun;
CliRun run(const std::string& args) { return sonar::test::run_command(SONAR_RENDER_EXE, args); }
int lines(const std::string& s) { return sonar::test::count_lines(s); }

const fs::path kExample = fs::path(SONAR_SOURCE_DIR) / "examples" / "default";

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("sonar_cli_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ / name, std::ios::binary) << text;
    return dir_ / name;
  }
  std::string example_args(const std::string& extra = "") {
    return "--input " + kExample.string() + " --sonar didson300 --out " + (dir_ / "out").string() + " -q " + extra;
  }
  // The run failed with one line naming `file` and containing `where`, and wrote no frame.
  void expect_one_line_error(const CliRun& r, const std::string& file, const std::string& where) {
    EXPECT_NE(r.exit_code, 0) << r.out;
    EXPECT_EQ(lines(r.out), 1) << r.out;
    EXPECT_NE(r.out.find(file), std::string::npos) << "message does not name " << file << ": " << r.out;
    EXPECT_NE(r.out.find(where), std::string::npos) << "message does not name " << where << ": " << r.out;
    EXPECT_FALSE(fs::exists(dir_ / "out" / "frame_000000.png"));
  }
  fs::path dir_;
};

TEST_F(Cli, RendersTheBundledExample) {
  const CliRun r = run(example_args("--frames 140:143 --exr --fan"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const fs::path out = dir_ / "out";
  for (const char* f : {"frame_000140.png", "frame_000142.png", "fan_000141.png", "layers_000140.exr", "poses_gt.csv",
                        "sonar.json", "manifest_frames_140-143.json"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_FALSE(fs::exists(out / "frame_000143.png"));  // half-open range
  auto in = OIIO::ImageInput::open((out / "frame_000140.png").string());
  ASSERT_TRUE(in);
  EXPECT_EQ(in->spec().width, 96);    // DIDSON 300: 96 beams
  EXPECT_EQ(in->spec().height, 512);  // 512 range bins
  EXPECT_EQ(in->spec().nchannels, 1);
  in->close();
  auto exr = OIIO::ImageInput::open((out / "layers_000140.exr").string());
  ASSERT_TRUE(exr);
  EXPECT_EQ(exr->spec().width, 96);
  const sonar::SonarDescription didson = sonar::resolve_sonar("didson300");
  EXPECT_EQ(exr->spec().height, didson.rays_per_beam);  // Nr rays
  EXPECT_NE(exr->spec().channelindex("range"), -1);
  EXPECT_NE(exr->spec().channelindex("reflectivity"), -1);
  EXPECT_NE(exr->spec().channelindex("incidence"), -1);
  ASSERT_TRUE(exr->seek_subimage(1, 0));
  EXPECT_EQ(exr->spec().height, 512);
  EXPECT_NE(exr->spec().channelindex("intensity"), -1);
  EXPECT_EQ(exr->spec().channelindex("elevation"), -1);  // no ground truth unless asked for
  exr->close();
}

TEST_F(Cli, GroundTruthGoesIntoTheImagePart) {
  // --ground-truth implies --exr; the manifest lists its channels.
  const CliRun r = run(example_args("--frames 140:141 --ground-truth"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  auto exr = OIIO::ImageInput::open((dir_ / "out" / "layers_000140.exr").string());
  ASSERT_TRUE(exr);
  ASSERT_TRUE(exr->seek_subimage(1, 0));
  const OIIO::ImageSpec spec = exr->spec();
  for (const char* c : {"intensity", "final", "elevation", "elevation_spread", "point_world.X", "point_sonar.Z",
                        "object_id", "object_share", "shadow"})
    EXPECT_NE(spec.channelindex(c), -1) << c;
  std::vector<std::uint32_t> ids(static_cast<std::size_t>(spec.width) * spec.height);
  const int id = spec.channelindex("object_id");
  ASSERT_TRUE(exr->read_image(1, 0, id, id + 1, OIIO::TypeDesc::UINT32, ids.data()));
  EXPECT_GT(std::count_if(ids.begin(), ids.end(), [](std::uint32_t v) { return v != 0; }), 1000);
  exr->close();
  std::ifstream manifest(dir_ / "out" / "manifest_frames_140-141.json");
  const std::string text((std::istreambuf_iterator<char>(manifest)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"ground_truth\": [\n        \"elevation\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"surface_ids\""), std::string::npos);
}

TEST_F(Cli, StoredPngsHoldTheSamePixels) {
  // --png-compression none: the same image, stored (every pixel byte plus a
  // filter byte per row), and the manifest says so.
  ASSERT_EQ(run(example_args("--frames 140:141")).exit_code, 0);
  const fs::path huffman = dir_ / "huffman.png";
  fs::rename(dir_ / "out" / "frame_000140.png", huffman);
  const CliRun r = run(example_args("--frames 140:141 --overwrite --png-compression none"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const fs::path stored = dir_ / "out" / "frame_000140.png";
  EXPECT_GE(fs::file_size(stored), static_cast<std::uintmax_t>(97 * 512));
  EXPECT_LT(fs::file_size(huffman), fs::file_size(stored));
  auto pixels = [](const fs::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    std::vector<unsigned char> p(96 * 512);
    EXPECT_TRUE(in && in->read_image(0, 0, 0, 1, OIIO::TypeDesc::UINT8, p.data()));
    return p;
  };
  EXPECT_EQ(pixels(stored), pixels(huffman));
  std::ifstream manifest(dir_ / "out" / "manifest_frames_140-141.json");
  const std::string text((std::istreambuf_iterator<char>(manifest)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"png_compression\": \"none\""), std::string::npos) << text;
  const CliRun bad = run(example_args("--frames 140:141 --overwrite --png-compression zip"));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("--png-compression"), std::string::npos) << bad.out;
}

TEST_F(Cli, EmbreeIsaIsCappedAndRecorded) {
  // SSE2 is on every x86-64 CPU; the manifest names the cap and the set used.
  const CliRun r = run(example_args("--frames 140:142 --embree-isa sse2"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  std::ifstream manifest(dir_ / "out" / "manifest_frames_140-142.json");
  const std::string text((std::istreambuf_iterator<char>(manifest)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"max_isa\": \"sse2\""), std::string::npos) << text;
  EXPECT_NE(text.find("\"isa\": \"sse2\""), std::string::npos) << text;
  const CliRun bad = run(example_args("--frames 140:142 --overwrite --embree-isa avx3"));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("--embree-isa"), std::string::npos) << bad.out;
}

TEST_F(Cli, ListsPresets) {
  const CliRun r = run("--list-presets");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("didson300"), std::string::npos) << r.out;
}

TEST_F(Cli, MissingSceneFile) {
  const std::string missing = (dir_ / "nope.gltf").string();
  expect_one_line_error(run(example_args("--scene " + missing)), missing, "");
}

TEST_F(Cli, TruncatedBuffer) {
  fs::create_directories(dir_ / "scene");
  fs::copy(kExample, dir_ / "scene", fs::copy_options::recursive);
  fs::resize_file(dir_ / "scene" / "scene.bin", 1000);
  expect_one_line_error(run(example_args("--scene " + (dir_ / "scene" / "scene.gltf").string())), "scene.gltf",
                        "buffer");
}

TEST_F(Cli, GltfThatDoesNotParse) {
  const fs::path p = write("broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
  expect_one_line_error(run(example_args("--scene " + p.string())), p.string(), "");
}

TEST_F(Cli, WordInAPoseNumberField) {
  const fs::path p = write("poses.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,1,0,0,0\n1,0.1,abc,0,1,1,0,0,0\n");
  expect_one_line_error(run(example_args("--poses " + p.string())), p.string(), "line 3");
}

TEST_F(Cli, MissingPoseColumn) {
  const fs::path p = write("poses.csv", "frame,time_s,x,y,z,qx,qy,qz\n0,0,0,0,1,0,0,0\n");
  expect_one_line_error(run(example_args("--poses " + p.string())), p.string(), "qw");
}

TEST_F(Cli, ZeroQuaternion) {
  const fs::path p = write("poses.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,0,0,0,0\n");
  expect_one_line_error(run(example_args("--poses " + p.string())), p.string(), "line 2");
}

TEST_F(Cli, NanPosition) {
  const fs::path p = write("poses.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n0,0,nan,0,1,1,0,0,0\n");
  expect_one_line_error(run(example_args("--poses " + p.string())), p.string(), "line 2");
}

TEST_F(Cli, ImpossibleSonarDescription) {
  const fs::path p = write("sonar.json", "{\"beams\": 96, \"range_min_m\": 5, \"range_max_m\": 2}");
  const CliRun r = run("--input " + kExample.string() + " --sonar " + p.string() + " --out " + (dir_ / "out").string());
  expect_one_line_error(r, p.string(), "range_m");
}

TEST_F(Cli, UnknownPreset) {
  const CliRun r = run("--input " + kExample.string() + " --sonar nosuchsonar --out " + (dir_ / "out").string());
  expect_one_line_error(r, "nosuchsonar", "didson300");
}

TEST_F(Cli, BadFrameRange) {
  expect_one_line_error(run(example_args("--frames 9:2")), "--frames", "9:2");
}

TEST_F(Cli, ExistingDatasetIsNotOverwritten) {
  ASSERT_EQ(run(example_args("--frames 0:1")).exit_code, 0);
  const fs::path frame = dir_ / "out" / "frame_000000.png";
  const auto before = fs::last_write_time(frame);
  const CliRun again = run(example_args("--frames 0:1 --seed 5"));
  EXPECT_NE(again.exit_code, 0);
  EXPECT_EQ(lines(again.out), 1) << again.out;
  EXPECT_NE(again.out.find("--overwrite"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(frame), before);
  EXPECT_EQ(run(example_args("--frames 0:1 --seed 5 --overwrite")).exit_code, 0);
}

// Usage errors exited 104-114 with two lines; --fan-height 0 printed the
// 300 digits of DBL_MAX.
TEST_F(Cli, UsageErrorsAreOneLineAndExit1) {
  for (const char* args : {"--bogus", "--threads -2", "--fan-height 0", "--fan-height abc", "--png-compression lzw"}) {
    const CliRun r = run(example_args(args));
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.out;
    EXPECT_EQ(lines(r.out), 1) << args << ": " << r.out;
    EXPECT_LT(r.out.size(), 200u) << args << ": " << r.out;
  }
  EXPECT_EQ(run("--help").exit_code, 0);
}

// CLI11 saturated out-of-range seeds silently (the JSON field refuses them).
TEST_F(Cli, SeedOutOfRange) {
  for (const char* seed : {"18446744073709551616", "-1", "1e3", "0x10"})
    expect_one_line_error(run(example_args(std::string("--seed ") + seed)), "--seed", seed);
}

// y = 1e19 tripped Embree's ray.valid() assertion: exit 134, output left partial.
TEST_F(Cli, FarPose) {
  const fs::path p = write("poses.csv", "frame,time_s,x,y,z,qw,qx,qy,qz\n0,0,0,0,1,1,0,0,0\n1,0.1,0,1e19,1,1,0,0,0\n");
  const CliRun r = run(example_args("--poses " + p.string()));
  EXPECT_EQ(r.exit_code, 1);
  expect_one_line_error(r, p.string(), "line 3");
  EXPECT_FALSE(fs::exists(dir_ / "out" / "sonar.json"));
}

// --fan-height 100000 died in std::bad_alloc.
TEST_F(Cli, FanTooLarge) {
  expect_one_line_error(run(example_args("--fan --fan-height 60000")), "--fan-height 60000", "pixels");
}

TEST_F(Cli, RunThatCannotFitInMemory) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer maps terabytes of shadow memory: no address-space limit can be set";
#endif
  // 96 x 1048576 footprint rays: 5.3 GiB a thread of layers, 2.6 GiB of
  // pattern, refused under a 3 GiB address-space limit before rendering.
  const fs::path p = write("sonar.json", "{\"elevation_scheme\": \"footprint\", \"rays_per_beam\": 1048576}");
  const CliRun r = sonar::test::run_command("ulimit -v 3000000; " + std::string(SONAR_RENDER_EXE),
                                            "--input " + kExample.string() + " --sonar " + p.string() + " --out " +
                                                (dir_ / "out").string() + " --threads 1 -q");
  expect_one_line_error(r, p.string(), "field rays_per_beam");
}

TEST_F(Cli, SceneThatIsAFolder) {
  expect_one_line_error(run(example_args("--scene " + dir_.string())), dir_.string(), "is a directory");
}

// A FIFO as the pose CSV hung forever.
TEST_F(Cli, PosesThatAreAFifo) {
  const fs::path fifo = dir_ / "poses.csv";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const CliRun r = sonar::test::run_command(std::string("timeout 60 ") + SONAR_RENDER_EXE, example_args("--poses " + fifo.string()));
  expect_one_line_error(r, fifo.string(), "not a regular file");
}

// More threads than cores made TBB print a warning, under -q too.
TEST_F(Cli, QuietIsQuietWithManyThreads) {
  const CliRun r = run(example_args("--frames 0:2 --threads 64"));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "");
}

}  // namespace
