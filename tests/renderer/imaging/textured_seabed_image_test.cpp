// Images of a textured flat seabed through the real pipeline (Embree casting
// of the scene's texture, image formation with the sonar's texture filter)
// against the exact image (renderer/study/textured_seabed.h), and how they
// move when the sonar does. Each bound comes with what limits the error; the
// figures quoted are those of docs/study (textured.csv, motion.csv).
#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "../../../renderer/study/image_shift.h"
#include "../../../renderer/study/study_render.h"
#include "../../../renderer/study/textured_seabed.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

using study::FlatSeabed;
using study::SonarPlacement;

Scene cosine_scene(double wavelength_m, double direction_deg) {
  study::CosineSeabed wave;  // 0.5 + 0.5 cos, 16 texels a period
  wave.wavelength_m = wavelength_m;
  wave.direction_deg = direction_deg;
  return study::cosine_seabed_scene(FlatSeabed{}, wave);
}

// The seabed of reflectivity 1 (no material): a sonar's own envelope.
Scene uniform_scene() {
  Scene s;
  s.meshes.push_back(test::quad({3.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, 4.0));
  return s;
}

// A textured seabed scene with its exact reflectivity and its caster (which
// reads the scene in place: built here, never moved).
struct Seabed {
  explicit Seabed(Scene s)
      : scene(std::move(s)),
        reflectivity(study::seabed_reflectivity(scene)),
        caster(scene, nullptr, EmbreeIsa::Auto, TextureFilter::Footprint) {}
  Seabed(const Seabed&) = delete;
  std::vector<double> exact(const SonarDescription& d, const SonarPlacement& at = {}, int b0 = 0, int b1 = -1) const {
    return study::textured_seabed_reference(d, FlatSeabed{}, reflectivity, at, {}, b0, b1);
  }
  std::vector<double> render(const SonarDescription& d, const SonarPlacement& at = {}) const {
    return study::render_image(caster, study::flat_seabed_pose(FlatSeabed{}, at), d);
  }
  Scene scene;
  study::SeabedReflectivity reflectivity;
  RayCaster caster;
};

// Relative L2 of sonar d's image of the seabed against its exact image.
double image_error(const Seabed& seabed, const SonarDescription& d, const std::vector<double>& exact) {
  return study::compare(seabed.render(d), exact).rel_l2;
}

// The same for the seabed of reflectivity 1: the elevation scheme's own error.
double flat_error(const SonarDescription& d) {
  const Scene scene = uniform_scene();
  const RayCaster caster(scene);
  return study::compare(study::render_image(caster, study::flat_seabed_pose(FlatSeabed{}), d),
                        study::flat_seabed_reference(d, FlatSeabed{}))
      .rel_l2;
}

SonarDescription point_sampled(SonarDescription d) {
  d.texture_filter = TextureFilter::Point;
  return d;
}

// The default (footprint splatting, 64 rays) is exact on a flat seabed of
// constant reflectivity (1e-5), so its error here is the texture filter's
// (16 texels a period). At 10 cm a bin's footprint spans at most 2 x 8
// texels and takes a grid of bilinear taps, two a texel for so smooth a
// texture: the midpoint rule's error at the interpolant's kinks, measured
// 0.12 % (at one tap a texel 0.44 % along, 0.54 % across). At 50 cm the
// footprint lies within half a texel and is looked up at its centre, which
// misses only the texel centres' kinks inside it (measured 0.09 % along,
// 0.17 % across, that of the beam centre's line). Looking the texture up at
// each ray's hit instead ties it to the rays, 2.3 cm of seabed apart: along
// the boresight the image then shows the texture in steps of ray intervals
// (20 % at 10 cm). From 2 cm down (1.25 mm texels and finer) a bin's
// footprint spans 8 x 13 texels or more and takes the exact mean of the
// interpolant over its parallelogram on the finest level on which it spans
// at most 32 texels: at 2 cm level 0, where what is left is the
// parallelogram's straight edges and the bin's even weight along it
// (measured 0.13 % along, 0.02 % across; a mip level of 2-texel footprints,
// the filter's first version, gave 27 % and 20 %); at 5 mm (bins of 50-130
// texels) a box-filtered level, whose blur is most of the 0.36 % measured
// (1.3 % when the level was that of 16 texels). Bounds: the 0.5 %,
// 0.3 % where the measurement is well under it.
TEST(TexturedSeabedImage, DefaultFollowsTheTexture) {
  const SonarDescription d = resolve_sonar("didson300");
  ASSERT_EQ(d.texture_filter, TextureFilter::Footprint);
  const struct {
    double wavelength, direction, bound;
  } cases[] = {{0.005, 0.0, 0.005}, {0.005, 90.0, 0.005}, {0.02, 0.0, 0.003}, {0.02, 90.0, 0.003},
               {0.1, 0.0, 0.003},   {0.1, 90.0, 0.003},   {0.5, 0.0, 0.003},  {0.5, 90.0, 0.003}};
  for (const auto& k : cases) {
    const Seabed seabed(cosine_scene(k.wavelength, k.direction));
    const std::vector<double> exact = seabed.exact(d);
    const double error = image_error(seabed, d, exact), point = image_error(seabed, point_sampled(d), exact);
    std::printf("didson300, %g m cosine at %g deg: %.3g (point-sampled %.3g)\n", k.wavelength, k.direction, error,
                point);
    EXPECT_LT(error, k.bound) << k.wavelength << " m at " << k.direction << " deg";
    if (k.wavelength == 0.1 && k.direction == 0.0) EXPECT_GT(point, 0.1);
  }
}

// The paper and stratified schemes put whole rays in bins: their error is
// the flat seabed's, 7.35 % (paper, 700 rays) and 10.4 % (stratified) per
// bin stripes or noise, weighted by the image. A texture smooth at the ray
// spacing (10 cm against 2 mm of seabed between rays) only reweights the
// bins, the stripes being alike across the band, and each ray's filtered
// lookup adds its footprint's blur, 1e-3 of the image: the errors stay
// within 10 % of the flat seabed's (measured within 1 %; 6 % at 50 cm).
TEST(TexturedSeabedImage, PointSchemesErrAsOnTheFlatSeabed) {
  const SonarDescription paper = resolve_sonar("didson300_paper");
  const SonarDescription stratified = study::didson300({ElevationScheme::Stratified, 1, 700});
  for (double direction : {0.0, 90.0}) {
    const Seabed seabed(cosine_scene(0.1, direction));
    const std::vector<double> exact_paper = seabed.exact(paper);
    // The stratified description is normalized with gain 1: its exact image
    // is the paper one's times gain / (Nr gain_paper), the same shape.
    std::vector<double> exact_stratified = exact_paper;
    const double scale = study::intensity_per_radian(stratified) / study::intensity_per_radian(paper);
    for (double& v : exact_stratified) v *= scale;
    for (const auto& [d, exact] : {std::pair{paper, exact_paper}, std::pair{stratified, exact_stratified}}) {
      const double flat = flat_error(d);
      ASSERT_GT(flat, 0.05);
      EXPECT_NEAR(image_error(seabed, d, exact), flat, 0.1 * flat)
          << "scheme " << static_cast<int>(d.elevation_scheme) << " at " << direction << " deg";
    }
  }
}

// The image shift between two placements of the sonar, rendered by d and
// exact, over beams [b0, b1) (image_shift.h; the exact shift is the same
// estimator between the two exact images, so its own bias cancels).
struct Shift {
  double exact, rendered;
  double ratio() const { return rendered / exact; }
};

Shift measure_shift(const Seabed& seabed, const SonarDescription& d, const SonarPlacement& from,
                    const SonarPlacement& to, study::ShiftAxis axis, double guess, int b0, int b1) {
  const Scene uniform = uniform_scene();
  const RayCaster uniform_caster(uniform);
  const std::vector<double> envelope = study::render_image(uniform_caster, study::flat_seabed_pose(FlatSeabed{}), d);
  const std::vector<double> exact_envelope = study::flat_seabed_reference(d, FlatSeabed{});
  const auto reflectivity = [&](const std::vector<double>& image, const std::vector<double>& own_envelope) {
    study::PolarImage q = study::reflectivity_image(image, own_envelope, exact_envelope, d.range_bins, d.beams);
    for (std::size_t i = 0; i < q.valid.size(); ++i) {
      const int col = static_cast<int>(i % static_cast<std::size_t>(d.beams));
      if (col < b0 || col >= b1) q.valid[i] = 0;  // beams the exact images leave out
    }
    return q;
  };
  const auto exact = [&](const SonarPlacement& at) {
    return reflectivity(seabed.exact(d, at, b0, b1), exact_envelope);
  };
  const auto rendered = [&](const SonarPlacement& at) { return reflectivity(seabed.render(d, at), envelope); };
  return {study::image_shift(exact(from), exact(to), axis, guess - 1.5, guess + 1.5),
          study::image_shift(rendered(from), rendered(to), axis, guess - 1.5, guess + 1.5)};
}

constexpr double kBin = 5.0 / 512;      // DIDSON 300, 0-5 m in 512 bins
constexpr double kBeamDeg = 29.0 / 96;  // one beam
// A forward step of f bins moves the seabed's points by ~0.87 f bins of
// slant range at 30 deg of tilt; a turn by ~the turn across the beams.
constexpr double kRowsPerBin = 0.87;

SonarPlacement forward(double bins) {
  SonarPlacement p;
  p.x_m = bins * kBin;
  return p;
}
SonarPlacement turned(double deg) {
  SonarPlacement p;
  p.yaw_deg = deg;
  return p;
}

// The paper's trajectory-2 step (0.74 bin, 7.23 mm) over a 10 cm cosine
// along the boresight: the default's filtered images move by the exact
// shift (measured 1.0000 of it), where images that look the texture up at
// the rays' hits move by 0.79 of it: the texture shows in steps of ray
// intervals fixed to the sonar. And a turn of 0.25 deg over the cosine
// across the boresight (measured 1.0000).
TEST(TexturedSeabedMotion, DefaultImagesMoveByTheExactShift) {
  const SonarDescription d = resolve_sonar("didson300");
  const Seabed along(cosine_scene(0.1, 0.0));
  const Shift step = measure_shift(along, d, {}, forward(0.74), study::ShiftAxis::Rows, kRowsPerBin * 0.74, 0, 96);
  std::printf("0.74 bin forward: exact %.5f rows, rendered %.5f (ratio %.5f)\n", step.exact, step.rendered,
              step.ratio());
  EXPECT_GT(step.exact, 0.6);
  EXPECT_LT(step.exact, 0.74);
  EXPECT_NEAR(step.ratio(), 1.0, 0.01);
  EXPECT_LT(measure_shift(along, point_sampled(d), {}, forward(0.74), study::ShiftAxis::Rows, 0.64, 0, 96).ratio(),
            0.9);

  const Seabed across(cosine_scene(0.1, 90.0));
  const Shift turn = measure_shift(across, d, {}, turned(0.25), study::ShiftAxis::Columns, 0.25 / kBeamDeg, 0, 96);
  std::printf("0.25 deg turn: exact %.5f beams, rendered %.5f (ratio %.5f)\n", turn.exact, turn.rendered, turn.ratio());
  EXPECT_GT(turn.exact, 0.6);
  EXPECT_NEAR(turn.ratio(), 1.0, 0.01);
}

// A smooth random seabed (Perlin noise, features of 2-8 cm, 5 mm texels),
// on central beams only (the exact images of 2-D textures cost more): the
// step and the turn within 1 % (measured over all beams 0.998 and 0.995;
// four such steps in a row 0.996).
TEST(TexturedSeabedMotion, DefaultImagesOfARandomSeabedMoveByTheExactShift) {
  const SonarDescription d = resolve_sonar("didson300");
  const Seabed perlin(
      study::square_texture_seabed_scene(FlatSeabed{}, study::perlin_texture(256, 16, 3, 0.5, 0.5, 0.2, 3), 0.005));
  const Shift step = measure_shift(perlin, d, {}, forward(0.74), study::ShiftAxis::Rows, kRowsPerBin * 0.74, 40, 56);
  std::printf("Perlin, 0.74 bin forward: exact %.5f, rendered %.5f (ratio %.5f)\n", step.exact, step.rendered,
              step.ratio());
  EXPECT_NEAR(step.ratio(), 1.0, 0.01);
  const Shift turn = measure_shift(perlin, d, {}, turned(0.25), study::ShiftAxis::Columns, 0.25 / kBeamDeg, 36, 60);
  std::printf("Perlin, 0.25 deg turn: exact %.5f, rendered %.5f (ratio %.5f)\n", turn.exact, turn.rendered,
              turn.ratio());
  EXPECT_NEAR(turn.ratio(), 1.0, 0.01);
}

// The paper's Gaussian white-noise seabed at the sonar's scale (1 cm
// texels, textures/README.md: one texel a range bin), whose footprints of
// about 1 x 1.6 texels take the tap grid, and at 5 mm texels (the exact
// integral): the default within 1 % of the exact shift for sub-bin steps and
// a turn. With one tap a texel the 1 cm seabed moved by 1.048-1.069 of the
// exact shift for 0.5-0.74 bin (docs/study); point-sampled, the 5 mm one by
// -0.99 (the fit jumps to another texel's match).
TEST(TexturedSeabedMotion, DefaultImagesOfWhiteNoiseMoveByTheExactShift) {
  const SonarDescription d = resolve_sonar("didson300");
  const Seabed coarse(
      study::square_texture_seabed_scene(FlatSeabed{}, study::gaussian_noise_texture(128, 0.5, 0.2, 2), 0.01));
  for (double bins : {0.5, 0.74}) {
    const Shift step = measure_shift(coarse, d, {}, forward(bins), study::ShiftAxis::Rows, kRowsPerBin * bins, 32, 64);
    std::printf("Gaussian 1 cm, %.2f bin forward: exact %.5f, rendered %.5f (ratio %.5f)\n", bins, step.exact,
                step.rendered, step.ratio());
    EXPECT_NEAR(step.ratio(), 1.0, 0.01) << bins << " bin";
  }
  const Shift turn = measure_shift(coarse, d, {}, turned(0.25), study::ShiftAxis::Columns, 0.25 / kBeamDeg, 36, 60);
  std::printf("Gaussian 1 cm, 0.25 deg turn: exact %.5f, rendered %.5f (ratio %.5f)\n", turn.exact, turn.rendered,
              turn.ratio());
  EXPECT_NEAR(turn.ratio(), 1.0, 0.01);

  const Seabed fine(
      study::square_texture_seabed_scene(FlatSeabed{}, study::gaussian_noise_texture(256, 0.5, 0.2, 1), 0.005));
  const Shift step = measure_shift(fine, d, {}, forward(0.74), study::ShiftAxis::Rows, kRowsPerBin * 0.74, 32, 64);
  std::printf("Gaussian 5 mm, 0.74 bin forward: exact %.5f, rendered %.5f (ratio %.5f)\n", step.exact, step.rendered,
              step.ratio());
  EXPECT_NEAR(step.ratio(), 1.0, 0.01);
}

}  // namespace
}  // namespace sonar
