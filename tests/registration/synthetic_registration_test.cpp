// Known motions of a synthetic textured plane, where the answer is exact:
// every polar pixel samples a closed-form texture at its body position (the
// renderer's PolarGrid), from poses whose relative motion is given.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "synthetic_frames.h"

namespace sonar::registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;

// The paper's sonar: DIDSON 300, 96 beams x 512 bins, 29 deg, 0-5 m.
SonarDescription didson() { return resolve_sonar("didson300"); }

// Intensity 60 +- 50 (clipped at 0: about 12 % of pixels are empty), with
// wavelengths of 6-40 cm: two to fifteen beams apart at the far range.
test::SmoothTexture texture(std::uint32_t seed) { return test::SmoothTexture(seed, 64, 0.06, 0.4, 60.0, 50.0); }

struct Registered {
  PairEstimate e;
  double mpp;  // metres per fan pixel
};

// Frame 0 at the origin, frame 1 at `motion`; the static profile from both.
Registered register_motion(const PlanarMotion& motion, test::Noise noise, std::uint32_t seed,
                           const RegistrationOptions& options = {}, test::RangeBand band = test::no_band) {
  const SonarDescription d = didson();
  const test::SmoothTexture tex = texture(seed);
  const auto a = test::synthetic_frame(d, tex, {}, noise, 2 * seed + 1, band);
  const auto b = test::synthetic_frame(d, tex, motion, noise, 2 * seed + 2, band);
  const Registrar reg(d, options, static_range_profile({a.data(), b.data()}, d.range_bins, d.beams, options, empty_pixel_level(d)));
  RegistrationWorkspace ws;
  PreparedFrame fa, fb;
  reg.prepare(a.data(), fa, ws);
  reg.prepare(b.data(), fb, ws);
  return {reg.register_pair(fa, fb, ws), reg.fan().metres_per_pixel()};
}

// Sub-pixel motions of the size consecutive frames of the paper's
// trajectories have (5 m in 250 frames: 2 cm; 120 deg in 300 frames: 0.4 deg).
const PlanarMotion kMotions[] = {
    {0.0123, 0.0041, 0.05 * kDeg},   // mostly forward
    {-0.0034, -0.0234, 0.0},         // to starboard, a little back
    {0.0, 0.0, 0.37 * kDeg},         // turn to port on the spot
    {0.0157, 0.0083, -0.41 * kDeg},  // all three
};

void expect_known_motions(test::Noise noise) {
  for (std::uint32_t seed = 1; seed <= 6; ++seed)
    for (const PlanarMotion& m : kMotions) {
      const Registered r = register_motion(m, noise, seed);
      const double ex = (r.e.motion.x - m.x) / r.mpp, ey = (r.e.motion.y - m.y) / r.mpp;
      const double eyaw = (r.e.motion.yaw - m.yaw) / kDeg;
      SCOPED_TRACE(::testing::Message() << "seed " << seed << ", motion " << m.x << " m, " << m.y << " m, "
                                        << m.yaw / kDeg << " deg");
      EXPECT_LE(std::abs(ex), 0.1) << "x error in pixels";
      EXPECT_LE(std::abs(ey), 0.1) << "y error in pixels";
      EXPECT_LE(std::abs(eyaw), 0.02) << "yaw error in degrees";
      EXPECT_GT(r.e.translation_confidence, 0.3);
      EXPECT_GT(r.e.rotation_confidence, 0.3);
    }
}

TEST(SyntheticRegistration, KnownSubPixelMotionsWithoutNoise) { expect_known_motions(test::Noise::None); }

TEST(SyntheticRegistration, KnownSubPixelMotionsWithThePapersNoise) { expect_known_motions(test::Noise::Paper); }

TEST(SyntheticRegistration, NoMotionGivesZeroAndFullConfidence) {
  const Registered r = register_motion({}, test::Noise::None, 3);
  EXPECT_NEAR(r.e.motion.x, 0.0, 1e-6);
  EXPECT_NEAR(r.e.motion.y, 0.0, 1e-6);
  EXPECT_NEAR(r.e.motion.yaw, 0.0, 1e-6);
  // Identical images: the whitened cross-power is the weights themselves.
  EXPECT_NEAR(r.e.translation_confidence, 1.0, 1e-3);
  EXPECT_NEAR(r.e.rotation_confidence, 1.0, 1e-3);
}

// The generator follows the README: a turn to port by exactly one beam
// moves everything one column to starboard (column 0 is the port-most beam).
TEST(SyntheticRegistration, GeneratorFollowsTheReadmesPolarLayout) {
  const SonarDescription d = didson();
  const double beam = d.azimuth_aperture_deg / d.beams * kDeg;
  const test::SmoothTexture tex = texture(2);
  const auto a = test::synthetic_frame(d, tex, {}, test::Noise::None, 1);
  const auto b = test::synthetic_frame(d, tex, {0, 0, beam}, test::Noise::None, 1);
  int differing = 0;
  for (int row = 0; row < d.range_bins; ++row)
    for (int col = 1; col < d.beams; ++col)
      differing += std::abs(b[row * d.beams + col] - a[row * d.beams + col - 1]) > 1;
  EXPECT_EQ(differing, 0);
}

// Signs: forward motion gives +x, a move to port +y, a turn to port +yaw.
TEST(SyntheticRegistration, SignConventions) {
  const double step = 0.02, turn = 0.5 * kDeg;
  const Registered forward = register_motion({step, 0, 0}, test::Noise::Paper, 5);
  EXPECT_NEAR(forward.e.motion.x, step, 0.1 * forward.mpp);
  const Registered back = register_motion({-step, 0, 0}, test::Noise::Paper, 5);
  EXPECT_NEAR(back.e.motion.x, -step, 0.1 * back.mpp);
  const Registered port = register_motion({0, step, 0}, test::Noise::Paper, 5);
  EXPECT_NEAR(port.e.motion.y, step, 0.1 * port.mpp);
  const Registered starboard = register_motion({0, -step, 0}, test::Noise::Paper, 5);
  EXPECT_NEAR(starboard.e.motion.y, -step, 0.1 * starboard.mpp);
  const Registered left = register_motion({0, 0, turn}, test::Noise::Paper, 5);
  EXPECT_NEAR(left.e.motion.yaw, turn, 0.02 * kDeg);
  const Registered right = register_motion({0, 0, -turn}, test::Noise::Paper, 5);
  EXPECT_NEAR(right.e.motion.yaw, -turn, 0.02 * kDeg);
}

// Static structure: a seabed that is seen only between 2 and 3.5 m (as a
// tilted sonar sees a flat bottom), brighter than the water column, inside
// a fan with sharp edges. Both stay where they are in every frame while the
// texture moves.
double seabed_band(double r) { return r >= 2.0 && r <= 3.5 ? 40.0 : -1000.0; }

TEST(SyntheticRegistration, StaticBandAndFanEdgesDoNotPullTheEstimateToZero) {
  const PlanarMotion m{0.0137, -0.0061, 0.23 * kDeg};
  for (std::uint32_t seed : {1u, 2u, 3u}) {
    SCOPED_TRACE(::testing::Message() << "seed " << seed);
    const Registered r = register_motion(m, test::Noise::Paper, seed, {}, seabed_band);
    // With texture on 1.5 m of range only, rotation and a move to the side
    // look alike (the paper's Fig. 8): looser than on the whole fan.
    EXPECT_LE(std::abs(r.e.motion.x - m.x) / r.mpp, 0.2);
    EXPECT_LE(std::abs(r.e.motion.y - m.y) / r.mpp, 0.2);
    EXPECT_LE(std::abs(r.e.motion.yaw - m.yaw) / kDeg, 0.04);

    // The same frames without the handling (no profile subtracted, the raw
    // fan mask as window): the static band and edges win, and the estimate
    // sticks near zero.
    RegistrationOptions naive;
    naive.subtract_static_profile = false;
    naive.taper_static_band = false;
    naive.mask_erosion_px = 0;
    naive.mask_blur_sigma_px = 0;
    naive.rounds = 0;
    const Registered n = register_motion(m, test::Noise::Paper, seed, naive, seabed_band);
    EXPECT_LT(std::abs(n.e.motion.x), 0.5 * std::abs(m.x)) << "the naive estimate was not pulled to zero";
  }
}

// The static profile's band on frames like the paper's Fig. 5 datasets
// (README polar layout, row 0 the farthest): a seabed from the far end of
// the window to row 479, fading with range from 176 at its near edge to 87
// at the far one, with a texture of std `contrast` (std::normal, clipped
// to 0..255), and the water column below it (Gaussian(35, 8), the paper's
// noise on empty pixels). The band must run from row 0 (open: the image
// ends there) to the seabed's start, eroded by 6 bins and blurred by 3
// (a normal CDF centred at row 479 - 6 = 473, std 3 rows): weight over 0.99
// up to row 464 (3 stds in), under 0.01 from row 485 (4 stds out, a row of
// slack for where the mean level crosses the threshold).
std::vector<std::vector<std::uint8_t>> fading_seabed_frames(double contrast, bool water) {
  std::mt19937 rng(7);
  std::normal_distribution<double> unit(0.0, 1.0);
  const int rows = 512, cols = 96, start = water ? 479 : rows - 1;
  std::vector<std::vector<std::uint8_t>> frames(20, std::vector<std::uint8_t>(static_cast<std::size_t>(rows) * cols));
  for (auto& f : frames)
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < cols; ++c) {
        const double level = 87.0 + (176.0 - 87.0) * r / start;
        const double v = r <= start ? level + contrast * unit(rng) : 35.0 + 8.0 * unit(rng);
        f[static_cast<std::size_t>(r) * cols + c] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
  return frames;
}

TEST(StaticProfile, AFadingSeabedBandRunsToTheImagesEdge) {
  const SonarDescription d = didson();
  ASSERT_NEAR(empty_pixel_level(d), 35.0, 0.5);  // Gaussian(35, 8) rounded: its mean
  // A smooth seabed (std 20) and a photograph's contrast (std 60): a
  // threshold midway between the rows' 10th and 90th percentiles cut the
  // first at about row 240; a band required to stand out by twice the
  // pixels' contrast between those percentiles missed the second.
  for (double contrast : {20.0, 60.0}) {
    SCOPED_TRACE(::testing::Message() << "texture std " << contrast);
    const auto frames = fading_seabed_frames(contrast, true);
    std::vector<const std::uint8_t*> ptrs;
    for (const auto& f : frames) ptrs.push_back(f.data());
    const StaticProfile p = static_range_profile(ptrs, 512, 96, {}, empty_pixel_level(d));
    ASSERT_EQ(p.weight.size(), 512u * 96u);
    for (int c : {0, 47, 95}) {
      for (int r : {0, 100, 240, 400, 464}) EXPECT_GT(p.weight[static_cast<std::size_t>(r) * 96 + c], 0.99) << r;
      for (int r : {485, 495, 511}) EXPECT_LT(p.weight[static_cast<std::size_t>(r) * 96 + c], 0.01) << r;
    }
  }
  // No water column in the window: the seabed fills the image, no band end
  // to taper (its far rows are not water, whatever their level).
  const auto frames = fading_seabed_frames(20.0, false);
  std::vector<const std::uint8_t*> ptrs;
  for (const auto& f : frames) ptrs.push_back(f.data());
  const StaticProfile p = static_range_profile(ptrs, 512, 96, {}, empty_pixel_level(d));
  for (float w : p.weight) ASSERT_EQ(w, 1.0f);
}

}  // namespace
}  // namespace sonar::registration
