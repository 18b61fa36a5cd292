// A flat textured seabed rendered by the real renderer (FrameRenderer on a
// Scene built in code), the sonar moved by a known step in its own x-y
// plane, then registered.
//
// Expected values and tolerance. The sonar is 1.5 m above a flat bottom,
// pitched down 30 deg: the seabed is seen between the ranges where the
// elevation fan's edges (+-7 deg) meet it, 1.5 / sin 37 = 2.49 m and
// 1.5 / sin 23 = 3.84 m. A step in the body x-y plane (no body-z component)
// moves a seabed point at elevation phi in the fan by the step itself, up to
// the fan's drawing every echo at elevation 0: a point at horizontal range
// rho and height z = r sin(phi) is drawn at r = sqrt(rho^2 + z^2), so a step
// d changes where it is drawn by d (1 + O(tan^2 phi)); with |phi| <= 7 deg,
// tan^2 phi <= 0.015: 0.3 mm for a 2 cm step, 0.03 px. A turn about body z
// keeps r and phi of every point: its image is exactly the fan turned.
// So the estimate's error is the registration's own on a textured band of
// 1.35 m of range with the paper's noise: the static-band synthetic test's
// tolerance (0.2 px, 0.04 deg), plus the 0.03 px.
#include <gtest/gtest.h>

#include <cmath>

#include "registration/evaluation.h"
#include "registration/registrar.h"
#include "render/frame_renderer.h"
#include "support/analytic_scene.h"
#include "synthetic_frames.h"

namespace sonar::registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
constexpr double kAltitude = 1.5, kTilt = 30 * kDeg;

// A 24 m square seabed at z = 0 whose reflectivity texture (1024 x 1024
// texels, 2.3 cm each) holds a smooth random field of 6-40 cm wavelengths.
Scene textured_seabed(std::uint32_t seed) {
  Scene scene;
  const double size = 24.0;
  scene.meshes.push_back(sonar::test::quad({size / 2 - 4, 0, 0}, {1, 0, 0}, {0, 1, 0}, size, 0));
  Material m;
  m.name = "seabed";
  m.base_color_texture = 0;
  scene.materials.push_back(m);
  Texture t;
  t.name = "seabed texture";
  t.width = t.height = 1024;
  t.channels = 1;
  t.wrap_s = t.wrap_t = WrapMode::ClampToEdge;
  const test::SmoothTexture field(seed, 64, 0.06, 0.4, 0.5, 0.35);
  for (int row = 0; row < t.height; ++row)
    for (int col = 0; col < t.width; ++col) {
      // texcoords run along +x (u) and -y (v) from the quad's corner
      const double x = (col + 0.5) / t.width * size, y = size - (row + 0.5) / t.height * size;
      t.texels.push_back(static_cast<float>(std::clamp(field(x, y), 0.05, 1.0)));
    }
  scene.textures.push_back(std::move(t));
  return scene;
}

struct Case {
  const char* name;
  Pose second;            // the first is at (0, 0, altitude), tilted
  PlanarMotion expected;  // in the first frame's x-y plane
};

TEST(RenderedRegistration, FlatTexturedSeabedMovedByAKnownStep) {
  // The paper's sonar and noise, as the preset has them (reflectivity on the
  // 0-255 scale: the seabed well above the noise).
  const SonarDescription sonar = resolve_sonar("didson300");
  const Scene scene = textured_seabed(11);
  const FrameRenderer renderer(scene, sonar, {});
  const Pose first = sonar::test::pose_at({0, 0, kAltitude}, kTilt);
  const double step = 0.02, turn = 0.4 * kDeg;

  // Along body x (forward and down the boresight), along body y (to port,
  // level), and a turn about body z (tilted with the sonar).
  Pose forward = first;
  forward.position += sonar::test::to_world(first, {step, 0, 0});
  Pose port = first;
  port.position += sonar::test::to_world(first, {0, step, 0});
  Pose turned = first;
  turned.orientation = first.orientation * Imath::Quatd(std::cos(turn / 2), 0, 0, std::sin(turn / 2));
  const Case cases[] = {{"forward", forward, {step, 0, 0}},
                        {"port", port, {0, step, 0}},
                        {"turn to port", turned, {0, 0, turn}}};

  for (Case c : cases) {
    SCOPED_TRACE(c.name);
    // The renderer's noise is a hash of (seed, frame, pixel): another frame
    // number draws other noise, as in a dataset.
    c.second.frame = first.frame + 1;
    // The ground truth the tool compares with is the same motion.
    const PlanarMotion truth = planar_relative_motion(first, c.second);
    EXPECT_NEAR(truth.x, c.expected.x, 1e-12);
    EXPECT_NEAR(truth.y, c.expected.y, 1e-12);
    EXPECT_NEAR(truth.yaw, c.expected.yaw, 1e-12);

    FrameBuffers a, b;
    renderer.render(first, a);
    renderer.render(c.second, b);
    ASSERT_EQ(a.polar.pixels.size(), static_cast<std::size_t>(sonar.range_bins) * sonar.beams);
    const Registrar reg(sonar, {},
                        static_range_profile({a.polar.pixels.data(), b.polar.pixels.data()}, sonar.range_bins,
                                             sonar.beams, {}, empty_pixel_level(sonar)));
    RegistrationWorkspace ws;
    PreparedFrame fa, fb;
    reg.prepare(a.polar.pixels.data(), fa, ws);
    reg.prepare(b.polar.pixels.data(), fb, ws);
    const PairEstimate e = reg.register_pair(fa, fb, ws);
    const double mpp = reg.fan().metres_per_pixel(), elevation = 0.015 * std::hypot(c.expected.x, c.expected.y);
    EXPECT_NEAR(e.motion.x, c.expected.x, 0.2 * mpp + elevation);
    EXPECT_NEAR(e.motion.y, c.expected.y, 0.2 * mpp + elevation);
    EXPECT_NEAR(e.motion.yaw, c.expected.yaw, 0.04 * kDeg);
  }
}

}  // namespace
}  // namespace sonar::registration
