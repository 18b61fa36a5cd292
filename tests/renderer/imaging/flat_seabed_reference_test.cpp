// Image formation against the exact eq. 1 over a flat seabed (the analytic
// reference of the error study, renderer/study/flat_seabed.h), on layers
// synthesised in closed form so that no ray caster is involved.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <tuple>

#include "../../../renderer/study/flat_seabed.h"
#include "imaging/image_formation.h"

namespace sonar {
namespace {

using study::FlatSeabed;

SonarDescription didson300(ElevationScheme scheme, int rays) {
  SonarDescription d;  // the defaults are the DIDSON 300 geometry
  d.intensity_mode = IntensityMode::Normalized;
  // Undoes the 0-255 reading of C: images are then eq. 1's integrals of C
  // in [0, 1] themselves, the closed forms below.
  d.gain = 1.0 / kReflectivityScale;
  d.elevation_scheme = scheme;
  d.rays_per_beam = rays;
  return d;
}

IntensityImage render_synthetic(const SonarDescription& d, const FlatSeabed& s) {
  const RayPattern p = make_ray_pattern(d);
  RayLayers layers;
  study::synthesize_flat_seabed_layers(p, s, layers_needed(d), layers);
  IntensityImage img;
  form_image(p, layers, d, img);
  return img;
}

double relative_l2(const IntensityImage& img, const std::vector<double>& ref) {
  double num = 0.0, den = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    num += (img.values[i] - ref[i]) * (img.values[i] - ref[i]);
    den += ref[i] * ref[i];
  }
  return std::sqrt(num / den);
}

double column_sum(const std::vector<double>& v, int cols, int col) {
  double s = 0.0;
  for (std::size_t i = static_cast<std::size_t>(col); i < v.size(); i += static_cast<std::size_t>(cols)) s += v[i];
  return s;
}

TEST(FlatSeabedReference, ColumnTotalsEqualTheClosedFormIntegral) {
  // With every hit inside the window, a beam's bins add up to
  // (1/E) * integral of D over the aperture = sin t cos theta * 2 sin(E/2) / E.
  const SonarDescription d = didson300(ElevationScheme::Paper, 1);
  const FlatSeabed s;
  const std::vector<double> ref = study::flat_seabed_reference(d, s);
  const double E = 14.0 * study::kRad, t = 30.0 * study::kRad;
  for (int b : {0, 17, 48, 95}) {
    const double expected = std::sin(t) * std::cos(beam_azimuth_rad(d, b)) * 2.0 * std::sin(E / 2) / E;
    EXPECT_NEAR(column_sum(ref, d.beams, b), expected, 1e-12) << "beam " << b;
  }
}

TEST(FlatSeabedReference, BinsHoldTheElevationsThatLandThere) {
  // Beam through the boresight plane (1 beam, theta = 0): R = h / sin(t - phi),
  // so bin m holds phi in [t - asin(h / e_{m-1}), t - asin(h / e_m)] and its
  // value is the integral of sin(t - phi) across it over E: an independent closed form.
  SonarDescription d = didson300(ElevationScheme::Paper, 1);
  d.beams = 1;
  d.azimuth_aperture_deg = 1.0;
  const FlatSeabed s;
  const std::vector<double> ref = study::flat_seabed_reference(d, s);
  const double E = 14.0 * study::kRad, t = 30.0 * study::kRad, h = 1.5, w = 5.0 / 512;
  double checked = 0;
  for (int m = 1; m <= 512; ++m) {
    const auto phi = [&](double e) { return std::clamp(t - std::asin(std::min(1.0, h / e)), -E / 2, E / 2); };
    const double a = phi((m - 1) * w), b = phi(m * w);
    const double expected = (std::cos(t - b) - std::cos(t - a)) / E;  // integral of sin(t - phi) dphi
    EXPECT_NEAR(ref[static_cast<std::size_t>(bin_row(m, 512))], expected, 1e-12) << "bin " << m;
    checked += expected;
  }
  EXPECT_GT(checked, 0.4);
}

TEST(FootprintSplatting, ConvergesToTheExactIntegralWherePointSamplingStripes) {
  // Footprint is exact on a plane up to the float rounding of the layers
  // (ranges and normals to ~1e-7 relative): at 64 rays per beam it must be
  // within 1e-5. The paper's equal spacing puts whole rays into bins whose
  // elevation extent is about 0.3 ray spacings wide (~150 bins over 64 rays):
  // an error of tens of percent.
  const FlatSeabed s;
  const std::vector<double> ref = study::flat_seabed_reference(didson300(ElevationScheme::Paper, 1), s);
  const double footprint = relative_l2(render_synthetic(didson300(ElevationScheme::Footprint, 64), s), ref);
  const double paper = relative_l2(render_synthetic(didson300(ElevationScheme::Paper, 64), s), ref);
  const double paper700 = relative_l2(render_synthetic(didson300(ElevationScheme::Paper, 700), s), ref);
  std::printf("rel L2: footprint(64) %.3g paper(64) %.3g paper(700) %.3g\n", footprint, paper, paper700);
  EXPECT_LT(footprint, 1e-5);
  EXPECT_GT(paper, 0.2);
  EXPECT_GT(paper700, 0.02);
  const double footprint8 = relative_l2(render_synthetic(didson300(ElevationScheme::Footprint, 8), s), ref);
  std::printf("rel L2: footprint(8) %.3g\n", footprint8);
  EXPECT_LT(footprint8, 1e-5);
}

bool all_finite(const IntensityImage& img) {
  for (float v : img.values)
    if (!std::isfinite(v) || v < 0.0f) return false;
  return true;
}

TEST(FootprintSplatting, GrazingIncidenceWhereRaysSkipBins) {
  // 10 degrees of tilt from 0.5 m: the top rays meet the seabed at 3 degrees,
  // range grows ~10x faster than elevation and 32 rays leave most far bins
  // without a ray. Splatting must fill them exactly; point sampling cannot.
  SonarDescription d = didson300(ElevationScheme::Footprint, 32);
  FlatSeabed s;
  s.altitude_m = 0.5;
  s.tilt_deg = 10.0;
  const std::vector<double> ref = study::flat_seabed_reference(d, s);
  const IntensityImage fp = render_synthetic(d, s);
  ASSERT_TRUE(all_finite(fp));
  EXPECT_LT(relative_l2(fp, ref), 1e-5);
  d.elevation_scheme = ElevationScheme::Paper;
  EXPECT_GT(relative_l2(render_synthetic(d, s), ref), 0.5);
  // The far bins of the centre beam all hold energy (no gaps).
  for (int m = 400; m <= 512; ++m) EXPECT_GT(fp.at(bin_row(m, 512), 48), 0.0f) << "bin " << m;
}

TEST(FootprintSplatting, WindowClipsSplatsExactly) {
  // A window (3.0, 3.5] m inside the seabed's ranges (2.49-3.84 m): intervals
  // straddling Rmin and Rmax keep exactly their part inside, and rays beyond
  // the cast limit (Rmax + half the window) are misses.
  SonarDescription d = didson300(ElevationScheme::Footprint, 24);
  d.range_min_m = 3.0;
  d.range_max_m = 3.5;
  d.range_bins = 64;
  const FlatSeabed s;
  const IntensityImage img = render_synthetic(d, s);
  ASSERT_TRUE(all_finite(img));
  EXPECT_LT(relative_l2(img, study::flat_seabed_reference(d, s)), 1e-5);
  EXPECT_GT(img.at(0, 48), 0.0f);   // the bin at Rmax
  EXPECT_GT(img.at(63, 48), 0.0f);  // the bin just above Rmin
}

TEST(FootprintSplatting, NormalIncidencePutsAWholeBeamInOneBin) {
  // Looking straight down from 2 m with 16 bins of 0.3125 m: every range of
  // the fan lies in [2, 2.08] m, bin 7, and eq. 1 gives the beam's whole
  // integral there: cos(theta) * 2 sin(E/2) / E. The beam at theta ~ 0 has the
  // foot of the perpendicular inside its fan (R not monotone in phi).
  SonarDescription d = didson300(ElevationScheme::Footprint, 9);
  d.range_bins = 16;
  FlatSeabed s;
  s.altitude_m = 2.0;
  s.tilt_deg = 90.0;
  const IntensityImage img = render_synthetic(d, s);
  ASSERT_TRUE(all_finite(img));
  const double E = 14.0 * study::kRad;
  for (int b = 0; b < d.beams; ++b) {
    const double expected = std::cos(beam_azimuth_rad(d, b)) * 2.0 * std::sin(E / 2) / E;
    EXPECT_NEAR(img.at(bin_row(7, 16), b), expected, 1e-6) << "beam " << b;
    double total = 0.0;
    for (int r = 0; r < 16; ++r) total += img.at(r, b);
    EXPECT_NEAR(total, expected, 1e-6);
  }
  // With 512 bins the beam covers several bins, split at the perpendicular.
  // Near the foot, G(e) = sqrt(1 - (q/e)^2) is steep: the float ranges' 6e-8
  // relative rounding of q is amplified ~(q/e)^2 / G^2 ~ 100x in the first
  // bins above it (measured 1.2e-5).
  d.range_bins = 512;
  EXPECT_LT(relative_l2(render_synthetic(d, s), study::flat_seabed_reference(d, s)), 5e-5);
}

// A stepped seabed seen by one beam at theta = 0: two parallel planes with the
// same surface id and normal, at altitude 1.5 m above elevation phi_edge and
// 0.8 m below it (a raised step seen from above).
SonarDescription one_beam_footprint(int rays) {
  SonarDescription d = didson300(ElevationScheme::Footprint, rays);
  d.beams = 1;
  d.azimuth_aperture_deg = 0.5;
  return d;
}

void synthesize_step(const RayPattern& rays, const SonarDescription& d, double phi_edge, RayLayers& out) {
  FlatSeabed near_plane;
  near_plane.altitude_m = 0.8;
  RayLayers near_layers;
  study::synthesize_flat_seabed_layers(rays, FlatSeabed{}, layers_needed(d), out);
  study::synthesize_flat_seabed_layers(rays, near_plane, layers_needed(d), near_layers);
  for (std::size_t i = 0; i < rays.size(); ++i)
    if (rays.elevation_rad[i] < phi_edge) {
      out.range[i] = near_layers.range[i];
      out.incidence[i] = near_layers.incidence[i];
    }
}

// Splatting must not bridge the step: each ray's half of the interval across
// it stays on the ray's own plane, up to the mid-direction phi_mid between
// the two rays. So no bin between R_near(phi_mid) and R_far(phi_mid) holds
// energy, and since both planes have the same incidence D(phi) the total is
// still the exact integral over the aperture.
TEST(FootprintSplatting, DoesNotSmearAcrossADepthDiscontinuity) {
  const SonarDescription d = one_beam_footprint(16);
  const RayPattern p = make_ray_pattern(d);
  const double phi_mid = 0.5 * (p.elevation_rad[7] + p.elevation_rad[8]);  // theta = 0: R = h / sin(t - phi)
  RayLayers step;
  synthesize_step(p, d, phi_mid, step);
  ASSERT_EQ(step.range[8], static_cast<float>(0.8 / std::sin(30.0 * study::kRad - p.elevation_rad[8])));
  IntensityImage img;
  form_image(p, step, d, img);
  ASSERT_TRUE(all_finite(img));
  const double t = 30.0 * study::kRad, E = 14.0 * study::kRad;
  const int near_bin = range_bin(0.8 / std::sin(t - phi_mid), 0.0, 5.0, 512);
  const int far_bin = range_bin(1.5 / std::sin(t - phi_mid), 0.0, 5.0, 512);
  ASSERT_GT(far_bin - near_bin, 100);
  for (int m = near_bin + 1; m < far_bin; ++m) EXPECT_EQ(img.at(bin_row(m, 512), 0), 0.0f) << "bin " << m;
  EXPECT_GT(img.at(bin_row(near_bin, 512), 0), 0.0f);
  EXPECT_GT(img.at(bin_row(far_bin, 512), 0), 0.0f);
  double total = 0.0;
  for (float v : img.values) total += v;
  EXPECT_NEAR(total, std::sin(t) * 2.0 * std::sin(E / 2) / E, 1e-5);

  // Without normals (no plane known) the halves fall back to point deposits
  // at the two rays' own ranges: the gap is then wider still.
  RayLayers bare = step;
  bare.normal.clear();
  form_image(p, bare, d, img);
  for (int m = range_bin(step.range[8], 0.0, 5.0, 512) + 1; m < range_bin(step.range[7], 0.0, 5.0, 512); ++m)
    EXPECT_EQ(img.at(bin_row(m, 512), 0), 0.0f) << "bin " << m;
}

// A wall facing the sonar, x = 3 m, standing on the seabed (a concave
// crease), seen by one beam at theta = 0. The lower rays see the seabed,
// R = h / sin(t - phi), L = sin(t - phi); the upper ones the wall,
// R = X / cos(phi - t), L = cos(phi - t); they meet at phi_x = 3.43 deg where
// both ranges are 3.354 m, and the wall's ranges fold back over the seabed's.
// Where two adjacent rays straddle the crease the planes' crossing is the
// exact split, so the image is exact at any ray count.
TEST(FootprintSplatting, CreaseBetweenTwoSurfacesIsExact) {
  const SonarDescription d = one_beam_footprint(16);
  const RayPattern p = make_ray_pattern(d);
  const double t = 30.0 * study::kRad, E = 14.0 * study::kRad, h = 1.5, X = 3.0;
  RayLayers l;
  study::synthesize_flat_seabed_layers(p, FlatSeabed{}, layers_needed(d), l);
  const Imath::V3f wall_normal(static_cast<float>(-std::cos(t)), 0.0f, static_cast<float>(-std::sin(t)));
  for (int row = 0; row < p.rows; ++row) {
    const double phi = p.elevation_rad[row];
    const double r_wall = X / std::cos(phi - t);
    if (r_wall < l.range[row]) {
      l.range[row] = static_cast<float>(r_wall);
      l.incidence[row] = static_cast<float>(std::cos(phi - t));
      l.normal[row] = wall_normal;
      l.surface_id[row] = 1;
    }
  }
  IntensityImage img;
  form_image(p, l, d, img);
  ASSERT_TRUE(all_finite(img));

  const double phi_x = t - std::atan2(h, X);  // the crease: tan(t - phi) = h / X
  std::vector<double> ref(512, 0.0);
  const double w = 5.0 / 512;
  for (int m = 1; m <= 512; ++m) {
    const double e0 = (m - 1) * w, e1 = m * w;
    // Seabed, phi in [-E/2, phi_x]: phi = t - asin(h / R) rises with R.
    const auto seabed_phi = [&](double e) { return std::clamp(t - std::asin(std::min(1.0, h / e)), -E / 2, phi_x); };
    ref[static_cast<std::size_t>(512 - m)] += (std::cos(t - seabed_phi(e1)) - std::cos(t - seabed_phi(e0))) / E;
    // Wall, phi in [phi_x, E/2]: phi = t - acos(X / R) falls as R rises.
    const auto wall_phi = [&](double e) { return std::clamp(t - std::acos(std::min(1.0, X / e)), phi_x, E / 2); };
    ref[static_cast<std::size_t>(512 - m)] += (std::sin(wall_phi(e0) - t) - std::sin(wall_phi(e1) - t)) / E;
  }
  double total = 0.0;
  for (double v : ref) total += v;
  EXPECT_NEAR(total, (std::cos(t - phi_x) - std::cos(t + E / 2) + std::sin(E / 2 - t) - std::sin(phi_x - t)) / E, 1e-12);
  EXPECT_LT(relative_l2(img, ref), 1e-5);
}

// The step again, its edge at phi_e, 30 % of the way from ray 7 to ray 8:
// halving the interval misplaces 0.2 ray spacings of elevation. Bisection
// with 16 subdivisions casts 4 rays, at 1/2, 1/4, 3/8 and 5/16 of the
// interval (each in the half still holding the jump), and halves the last
// sub-interval [1/4, 5/16] holding it: the image is then exactly the image
// of a step whose edge sits at 9/32 of the interval, 0.019 ray spacings off.
TEST(EdgeRefinement, BisectionLocatesADepthJump) {
  SonarDescription d = one_beam_footprint(16);
  const RayPattern p = make_ray_pattern(d);
  const double t = 30.0 * study::kRad, E = 14.0 * study::kRad, h_far = 1.5, h_near = 0.8;
  const double phi_7 = p.elevation_rad[7], phi_8 = p.elevation_rad[8];
  const double phi_e = phi_7 + 0.3 * (phi_8 - phi_7);
  RayLayers layers;
  synthesize_step(p, d, phi_e, layers);

  // theta = 0: R = h / sin(t - phi), L = sin(t - phi); the near plane below the edge.
  const auto exact_with_edge = [&](double edge) {
    std::vector<double> exact(512, 0.0);
    const double w = 5.0 / 512;
    for (int m = 1; m <= 512; ++m) {
      for (const auto& [h, lo, hi] : {std::tuple{h_near, -E / 2, edge}, std::tuple{h_far, edge, E / 2}}) {
        const auto phi = [&, h = h, lo = lo, hi = hi](double e) {
          return std::clamp(t - std::asin(std::min(1.0, h / e)), lo, hi);
        };
        exact[static_cast<std::size_t>(512 - m)] += (std::cos(t - phi(m * w)) - std::cos(t - phi((m - 1) * w))) / E;
      }
    }
    return exact;
  };

  int casts = 0;
  const CastRays cast = [&](const RayPattern& rays, RayLayers& out) {
    ++casts;
    ASSERT_EQ(rays.rows, 1);
    ASSERT_EQ(rays.columns(), 1);  // one sub-interval holds the jump at each step
    synthesize_step(rays, d, phi_e, out);
  };
  EdgeRefinement refinement;
  refine_depth_jumps(p, layers, d, 16, cast, refinement);
  EXPECT_EQ(casts, 4);
  ASSERT_EQ(refinement.intervals.size(), 1u);
  EXPECT_EQ(refinement.intervals[0], 7u);  // the interval between rows 7 and 8 of the only column
  ASSERT_EQ(refinement.sub_rays(), 4u);
  ASSERT_EQ(refinement.first, (std::vector<std::uint32_t>{0, 4}));
  const double top_to_bottom[] = {0.25, 0.3125, 0.375, 0.5};  // fractions of the interval from ray 7
  for (std::size_t j = 0; j < 4; ++j) {
    const SubRay& r = refinement.order[j];
    const RayPattern& rays = refinement.levels[r.level].rays;
    EXPECT_NEAR(rays.elevation_rad[r.index], phi_7 + top_to_bottom[j] * (phi_8 - phi_7), 1e-7);
    EXPECT_NEAR(std::asin(rays.directions[r.index].z), rays.elevation_rad[r.index], 1e-6);
  }
  IntensityImage coarse, refined;
  form_image(p, layers, d, coarse);
  form_image(p, layers, d, refinement, refined);
  ASSERT_TRUE(all_finite(refined));
  const std::vector<double> exact = exact_with_edge(phi_e);
  const double e_coarse = relative_l2(coarse, exact), e_refined = relative_l2(refined, exact);
  EXPECT_GT(e_coarse, 1e-3);
  EXPECT_LT(e_refined, e_coarse / 8);
  EXPECT_LT(relative_l2(refined, exact_with_edge(phi_7 + 9.0 / 32 * (phi_8 - phi_7))), 1e-5);
  // The same with 9 .. 16 subdivisions (4 steps); 17 takes a fifth.
  refine_depth_jumps(p, layers, d, 9, cast, refinement);
  EXPECT_EQ(refinement.sub_rays(), 4u);
  casts = 0;
  refine_depth_jumps(p, layers, d, 17, cast, refinement);
  EXPECT_EQ(casts, 5);

  // A refinement that does not match what it claims is refused.
  EdgeRefinement broken = refinement;
  broken.order.back().index = 7;
  EXPECT_THROW(form_image(p, layers, d, broken, refined), std::invalid_argument);

  // Planes and creases are exact already: nothing to refine there.
  RayLayers flat;
  study::synthesize_flat_seabed_layers(p, FlatSeabed{}, layers_needed(d), flat);
  casts = 0;
  refine_depth_jumps(p, flat, d, 16, cast, refinement);
  EXPECT_TRUE(refinement.intervals.empty());
  EXPECT_EQ(refinement.sub_rays(), 0u);
  EXPECT_EQ(casts, 0);
  // Other schemes never refine.
  d.elevation_scheme = ElevationScheme::Paper;
  refine_depth_jumps(p, layers, d, 16, cast, refinement);
  EXPECT_TRUE(refinement.intervals.empty());
  EXPECT_EQ(casts, 0);
}

// Two jumps in one interval: between rays 7 and 8, at the fractions f of
// the interval from ray 7, the far seabed (h = 1.5 m) above f = 0.3, a near
// plane (0.8 m) down to f = 0.6, a middle one (1.1 m) below. Both halves are
// followed; each jump is located as a lone one would be, and the image is
// exactly that of edges at the middles of the last sub-intervals holding
// them: [1/4, 5/16] and [9/16, 5/8].
TEST(EdgeRefinement, BisectionFollowsEveryJumpOfAnInterval) {
  const SonarDescription d = one_beam_footprint(16);
  const RayPattern p = make_ray_pattern(d);
  const double t = 30.0 * study::kRad, E = 14.0 * study::kRad;
  const double phi_7 = p.elevation_rad[7], phi_8 = p.elevation_rad[8];
  const auto at = [&](double f) { return phi_7 + f * (phi_8 - phi_7); };
  const auto synthesize = [&](const RayPattern& rays, RayLayers& out) {
    study::synthesize_flat_seabed_layers(rays, FlatSeabed{}, layers_needed(d), out);
    for (const auto& [h, f_top, f_bottom] : {std::tuple{0.8, 0.3, 0.6}, std::tuple{1.1, 0.6, 1e9}}) {
      FlatSeabed plane;
      plane.altitude_m = h;
      RayLayers l;
      study::synthesize_flat_seabed_layers(rays, plane, layers_needed(d), l);
      for (std::size_t i = 0; i < rays.size(); ++i) {
        const double f = (rays.elevation_rad[i] - phi_7) / (phi_8 - phi_7);
        if (f >= f_top && f < f_bottom) out.range[i] = l.range[i], out.incidence[i] = l.incidence[i];
      }
    }
  };
  RayLayers layers;
  synthesize(p, layers);
  EdgeRefinement refinement;
  refine_depth_jumps(p, layers, d, 16, synthesize, refinement);
  ASSERT_EQ(refinement.intervals.size(), 1u);
  EXPECT_EQ(refinement.intervals[0], 7u);
  std::vector<double> fractions;
  for (std::uint32_t j = refinement.first[0]; j < refinement.first[1]; ++j) {
    const SubRay& r = refinement.order[j];
    fractions.push_back((refinement.levels[r.level].rays.elevation_rad[r.index] - phi_7) / (phi_8 - phi_7));
  }
  const std::vector<double> expected = {0.25, 0.3125, 0.375, 0.5, 0.5625, 0.625, 0.75};
  ASSERT_EQ(fractions.size(), expected.size());
  for (std::size_t j = 0; j < expected.size(); ++j) EXPECT_NEAR(fractions[j], expected[j], 1e-5) << j;

  // theta = 0: R = h / sin(t - phi), L = sin(t - phi) on each plane's band of elevations.
  const double e1 = at(9.0 / 32), e2 = at(19.0 / 32);
  std::vector<double> exact(512, 0.0);
  const double w = 5.0 / 512;
  for (int m = 1; m <= 512; ++m)
    for (const auto& [h, lo, hi] : {std::tuple{1.5, e1, E / 2}, std::tuple{0.8, e2, e1}, std::tuple{1.1, -E / 2, e2}}) {
      const auto phi = [&, h = h, lo = lo, hi = hi](double e) {
        return std::clamp(t - std::asin(std::min(1.0, h / e)), lo, hi);
      };
      exact[static_cast<std::size_t>(512 - m)] += (std::cos(t - phi(m * w)) - std::cos(t - phi((m - 1) * w))) / E;
    }
  IntensityImage refined;
  form_image(p, layers, d, refinement, refined);
  EXPECT_LT(relative_l2(refined, exact), 1e-5);
}

// Consecutive intervals on one plane are integrated as one run only where
// every ray of it has the same energy density: a reflectivity alternating
// 0.3, 0.7, 0.3, ... from ray to ray gives every interval the mean 0.5 (the
// trapezoid between its two rays), which a run taking its two end rays alone
// (0.3 and 0.3, or 0.7 and 0.7) would miss by 40 %. The image is the flat
// seabed's at reflectivity 0.5; with 0.5 everywhere (one run per column)
// it is that too.
TEST(FootprintSplatting, RunsOfIntervalsKeepEachRaysDensity) {
  const SonarDescription d = didson300(ElevationScheme::Footprint, 65);  // the first and last rays at 0.3
  const RayPattern p = make_ray_pattern(d);
  std::vector<double> ref = study::flat_seabed_reference(d, FlatSeabed{});
  for (double& v : ref) v *= 0.5;
  RayLayers l;
  study::synthesize_flat_seabed_layers(p, FlatSeabed{}, layers_needed(d), l);
  const RayLayers uniform = l;
  for (int row = 0; row < p.rows; ++row)
    for (int col = 0; col < p.columns(); ++col) {
      const std::size_t i = static_cast<std::size_t>(row) * p.columns() + col;
      l.reflectivity[i] *= row % 2 ? 0.7f : 0.3f;
    }
  IntensityImage img;
  form_image(p, l, d, img);
  EXPECT_LT(relative_l2(img, ref), 1e-5);
  RayLayers half = uniform;
  for (float& c : half.reflectivity) c *= 0.5f;
  form_image(p, half, d, img);
  EXPECT_LT(relative_l2(img, ref), 1e-5);
}

TEST(FootprintSplatting, OneBeamOneRay) {
  for (ElevationScheme scheme : {ElevationScheme::Paper, ElevationScheme::Stratified, ElevationScheme::Footprint}) {
    SonarDescription d = didson300(scheme, 1);
    d.beams = 1;
    const IntensityImage img = render_synthetic(d, FlatSeabed{});
    // The boresight ray: R = h / sin t = 3 m, L = sin t = 0.5 (stratified
    // jitters it inside the whole aperture: only the total is known).
    double total = 0.0;
    for (float v : img.values) total += v;
    ASSERT_TRUE(all_finite(img));
    if (scheme != ElevationScheme::Stratified) {
      EXPECT_NEAR(img.at(bin_row(range_bin(3.0, 0.0, 5.0, 512), 512), 0), 0.5, 1e-6);
      EXPECT_NEAR(total, 0.5, 1e-6);
    } else {
      EXPECT_GT(total, std::sin(23.0 * study::kRad) - 1e-6);
      EXPECT_LT(total, std::sin(37.0 * study::kRad) + 1e-6);
    }
  }
}

TEST(FootprintSplatting, ExtremeFansStayExactAndFinite) {
  const FlatSeabed s;
  SonarDescription many = didson300(ElevationScheme::Footprint, 16);
  many.beams = 4096;
  many.range_bins = 128;
  EXPECT_LT(relative_l2(render_synthetic(many, s), study::flat_seabed_reference(many, s)), 1e-5);

  // Apertures near 180 degrees: rays up to the horizon and beyond (misses),
  // incidence down to grazing, and the perpendicular inside the fan.
  SonarDescription wide = didson300(ElevationScheme::Footprint, 256);
  wide.azimuth_aperture_deg = 179.0;
  wide.elevation_aperture_deg = 179.0;
  wide.beams = 64;
  const IntensityImage w = render_synthetic(wide, s);
  ASSERT_TRUE(all_finite(w));
  EXPECT_LT(relative_l2(w, study::flat_seabed_reference(wide, s)), 1e-4);

  // 0.01 degrees of elevation: a bin's mass is a difference of |sin psi| ~ 0.9
  // across ~1e-5, so the float layers' 6e-8 relative rounding leaves up to
  // ~1e-3 relative per bin (measured 8e-5 over the image).
  SonarDescription thin = didson300(ElevationScheme::Footprint, 700);
  thin.elevation_aperture_deg = 0.01;
  const IntensityImage t = render_synthetic(thin, s);
  ASSERT_TRUE(all_finite(t));
  EXPECT_LT(relative_l2(t, study::flat_seabed_reference(thin, s)), 1e-3);
  thin.elevation_scheme = ElevationScheme::Paper;
  ASSERT_TRUE(all_finite(render_synthetic(thin, s)));
}

TEST(FootprintSplatting, PaperModeIsTheNormalizedImageTimesNr) {
  // The paper's plain sum over Nr rays is Nr times the normalized quadrature.
  SonarDescription d = didson300(ElevationScheme::Footprint, 100);
  const IntensityImage normalized = render_synthetic(d, FlatSeabed{});
  d.intensity_mode = IntensityMode::Paper;
  const IntensityImage paper = render_synthetic(d, FlatSeabed{});
  for (std::size_t i = 0; i < paper.values.size(); ++i)
    ASSERT_NEAR(paper.values[i], 100.0 * normalized.values[i], 1e-4 * (1.0 + paper.values[i]));
}

}  // namespace
}  // namespace sonar
