// The checks a run passes before anything is rendered: float precision of
// the poses, the fan's size, the peak memory. Expected values from the sizes.
#include "render/run_checks.h"

#include <gtest/gtest.h>

#include "common/error.h"
#include "support/error_of.h"
#include "imaging/image_formation.h"

namespace sonar {
namespace {

using test::error_of;

Pose pose_at(double x, double y, double z, std::size_t line) {
  Pose p;
  p.position = Imath::V3d(x, y, z);
  p.line = line;
  return p;
}

// The default description: 512 bins over 0-5 m, half a bin 2^-13 * 40 m;
// float steps at x are x * 2^-23, so poses reach 40960 m less the 5 m range.
TEST(PosePrecision, LimitFollowsTheBinAndFloatSteps) {
  EXPECT_DOUBLE_EQ(max_pose_distance(SonarDescription{}), 40955.0);
}

// y = 1e19 tripped Embree's ray.valid() assertion (exit 134).
TEST(PosePrecision, FarPoseIsALocatedError) {
  const Pose near = pose_at(100.0, 40955.0 + 100.0, 0.0, 2), far = pose_at(0.0, 1e19, 1.0, 7);
  const std::vector<const Pose*> poses{&near, &far};
  const InputError e = error_of([&] { check_pose_precision(poses, Imath::V3d(0.0, 100.0, 0.0), SonarDescription{}, "p.csv"); });
  EXPECT_EQ(e.file(), "p.csv");
  EXPECT_EQ(e.location(), "line 7") << e.what();
  EXPECT_NE(e.message().find("within 4.1e+04 m"), std::string::npos) << e.what();
}

TEST(PosePrecision, DistanceIsFromTheScenesCentre) {
  const Pose p = pose_at(1e6, 0.0, 0.0, 3);
  const std::vector<const Pose*> poses{&p};
  EXPECT_NO_THROW(check_pose_precision(poses, Imath::V3d(1e6 - 40955.0, 0.0, 0.0), SonarDescription{}, "p.csv"));
  EXPECT_EQ(error_of([&] { check_pose_precision(poses, Imath::V3d(1e6 - 40956.0, 0.0, 0.0), SonarDescription{}, "p.csv"); })
                .location(),
            "line 3");
}

// 29 deg: a fan H high is 2 ceil(H sin 14.5 deg - 1/2) + 1 wide.
TEST(FanSize, WidthAndLimit) {
  const SonarDescription d;
  EXPECT_EQ(fan_width(d, 100000), 50077);
  FrameOutputs out;
  out.fan = true;
  out.fan_height = 10000;  // 5009 x 10000
  EXPECT_NO_THROW(check_fan_size(d, out));
  out.fan_height = 100000;  // 50077 x 100000: died in std::bad_alloc
  const InputError e = error_of([&] { check_fan_size(d, out); });
  EXPECT_EQ(e.location(), "--fan-height 100000");
  EXPECT_NE(e.message().find("50077 x 100000 = 5007700000 pixels"), std::string::npos) << e.what();
}

// The footprint scheme keeps 57 bytes a ray (range, hit, C, L, normal,
// surface id, texture footprint), not the 16 the ray limit assumed.
TEST(RunMemory, FootprintRaysPerThread) {
  SonarDescription d;
  d.elevation_scheme = ElevationScheme::Footprint;
  d.beams = 96;
  d.azimuth_samples = 1;
  d.rays_per_beam = 1 << 20;
  d.range_bins = 512;
  const MemoryEstimate e = estimate_run_memory(Scene{}, d, FrameOutputs{}, layers_needed(d, true), 2);
  const std::uint64_t rays = 96ull << 20, pixels = 96 * 512;
  EXPECT_EQ(e.per_thread, rays * 57 + pixels * 19);
  EXPECT_EQ(e.bytes, 2 * e.per_thread + rays * 28);
  EXPECT_EQ(e.field, "rays_per_beam");
  EXPECT_NO_THROW(check_run_memory(e, e.bytes, "s.json"));
  const InputError err = error_of([&] { check_run_memory(e, e.bytes - 1, "s.json"); });
  EXPECT_EQ(err.file(), "s.json");
  EXPECT_EQ(err.location(), "field rays_per_beam");
  EXPECT_NE(err.message().find("2 threads x 5.34 GiB"), std::string::npos) << err.what();
}

// The speckle model's planes: 29 bytes a pixel a thread (anchored flag,
// cell term, two planes before and two after the point-spread function, the
// power), the echo pixels' list (pixel 8, term 8, intensity 4, anchored mask
// 8 bytes: 28 more) and, with a frozen receiver noise, 8 bytes a pixel a look
// shared (ceil(1.5) = 2 looks).
TEST(RunMemory, SpecklePlanesAndFrozenNoise) {
  SonarDescription d;
  d.beams = 96;
  d.range_bins = 512;
  const std::uint64_t pixels = 96 * 512;
  const MemoryEstimate paper = estimate_run_memory(Scene{}, d, FrameOutputs{}, layers_needed(d), 2);
  d.noise.model = NoiseModel::Speckle;
  d.noise.looks = 1.5;
  const MemoryEstimate speckle = estimate_run_memory(Scene{}, d, FrameOutputs{}, layers_needed(d), 2);
  EXPECT_EQ(speckle.per_thread, paper.per_thread + pixels * 57);
  EXPECT_EQ(speckle.bytes, paper.bytes + 2 * pixels * 57);
  d.noise.receiver_noise = 0.5;
  d.noise.frame_correlation = 0.5;
  const MemoryEstimate frozen = estimate_run_memory(Scene{}, d, FrameOutputs{}, layers_needed(d), 2);
  EXPECT_EQ(frozen.per_thread, speckle.per_thread);
  EXPECT_EQ(frozen.bytes, speckle.bytes + pixels * 8 * 2);
}

TEST(RunMemory, TheLargestTermIsNamed) {
  SonarDescription d;
  d.rays_per_beam = 1;
  d.beams = 256;
  d.range_bins = 1 << 20;
  FrameOutputs out;
  EXPECT_EQ(estimate_run_memory(Scene{}, d, out, layers_needed(d), 1).field, "range_bins");
  out.fan = true;
  out.fan_height = 16000;
  d.range_bins = 512;
  const MemoryEstimate e = estimate_run_memory(Scene{}, d, out, layers_needed(d), 1);
  EXPECT_EQ(e.field, "--fan-height");
  EXPECT_EQ(error_of([&] { check_run_memory(e, 1000, "s.json"); }).location(), "--fan-height");
}

TEST(RunMemory, AvailableMemoryIsKnown) {
  const std::uint64_t m = available_memory();
  EXPECT_GT(m, 1u << 20);
  EXPECT_LT(m, std::uint64_t(1) << 50);
}

}  // namespace
}  // namespace sonar
