// Per-pixel ground truth against closed forms: a tilted plane's elevation,
// its spread and 3-D point per pixel; two boxes' ids and shares; a box's
// acoustic shadow. Scenes are cast by the ray caster, expected values come
// from the geometry alone.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "acquisition/ray_caster.h"
#include "imaging/echo_record.h"
#include "imaging/image_formation.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRad = kPi / 180.0;

struct Truth {
  IntensityImage image;
  PixelTruth truth;
};

// The scheme's layers with the surface ids the ground truth needs.
RayLayers cast(const Scene& scene, const SonarDescription& d, const RayPattern& pattern, const Pose& pose) {
  RayCaster caster(scene);
  LayerRequest request = layers_needed(d);
  request.surface_id = true;
  RayLayers layers;
  caster.cast(pose, pattern, request, layers);
  return layers;
}

Truth render(const Scene& scene, const SonarDescription& d, const Pose& pose,
             const std::vector<std::uint32_t>& object_ids) {
  const RayPattern pattern = make_ray_pattern(d);
  const RayLayers layers = cast(scene, d, pattern, pose);
  Truth t;
  EchoRecorder echoes;
  form_image(pattern, layers, d, t.image, nullptr, &echoes);
  echoes.finish(pattern, layers, d, pose, object_ids, t.truth);
  return t;
}

SonarDescription one_beam(ElevationScheme scheme, int rays) {
  SonarDescription d;
  d.beams = 1;
  d.azimuth_aperture_deg = 0.5;  // the one column at theta = 0
  d.elevation_scheme = scheme;
  d.rays_per_beam = rays;
  d.intensity_mode = IntensityMode::Normalized;
  d.noise.model = NoiseModel::None;
  return d;
}

// The seabed z = 0 seen from height h, pitched down by t, in the column
// theta = 0: a ray of elevation phi meets it at R = h / sin(t - phi). With
// psi = phi - (t - pi/2), g = sin psi = sqrt(1 - (h/R)^2), and the echo is
// uniform in g (density cos psi dpsi, Lambertian incidence), so over a bin
// [e0, e1] the echo-weighted moments of psi are those of asin(g), g uniform
// in [G(e0), G(e1)] (clamped to the aperture):
//   integral asin g dg   = g asin g + sqrt(1 - g^2)
//   integral asin^2 g dg = g asin^2 g + 2 sqrt(1 - g^2) asin g - 2 g.
struct SeabedBin {
  double g0, g1;
  double mean_phi, spread;
  double x, z;  // mean point, body frame (quadrature of the closed-form integrand)
};

SeabedBin seabed_bin(double h, double t, double E, double e0, double e1) {
  const auto G = [&](double r) { return r <= h ? 0.0 : std::sqrt(1.0 - (h / r) * (h / r)); };
  const double gmin = std::cos(t + E / 2), gmax = std::cos(t - E / 2);
  SeabedBin b;
  b.g0 = std::clamp(G(e0), gmin, gmax);
  b.g1 = std::clamp(G(e1), gmin, gmax);
  const auto F1 = [](double g) { return g * std::asin(g) + std::sqrt(1 - g * g); };
  const auto F2 = [](double g) {
    const double a = std::asin(g);
    return g * a * a + 2 * std::sqrt(1 - g * g) * a - 2 * g;
  };
  const double w = b.g1 - b.g0;
  const double mean_psi = (F1(b.g1) - F1(b.g0)) / w;
  const double second = (F2(b.g1) - F2(b.g0)) / w;
  b.mean_phi = mean_psi + t - kPi / 2;
  b.spread = std::sqrt(std::max(0.0, second - mean_psi * mean_psi));
  // Mean point: R(g) (cos phi, sin phi), Simpson's rule in g.
  const int n = 2000;
  double sx = 0.0, sz = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double g = b.g0 + w * k / n;
    const double phi = std::asin(g) + t - kPi / 2;
    const double r = h / std::sqrt(1 - g * g);
    const double c = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
    sx += c * r * std::cos(phi);
    sz += c * r * std::sin(phi);
  }
  b.x = sx / (3.0 * n);
  b.z = sz / (3.0 * n);
  return b;
}

void check_tilted_plane(ElevationScheme scheme, int rays, double phi_tolerance, double spread_tolerance) {
  const double h = 1.5, t = 30.0 * kRad;
  const SonarDescription d = one_beam(scheme, rays);
  const double E = d.elevation_aperture_deg * kRad, bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  Scene scene;
  scene.meshes.push_back(test::quad(Imath::V3d(10, 0, 0), Imath::V3d(1, 0, 0), Imath::V3d(0, 1, 0), 40.0));
  const Pose pose = test::pose_at(Imath::V3d(3.0, -2.0, h), t, 0.0);
  const Truth r = render(scene, d, pose, {5});
  const double near = h / std::sin(t + E / 2), far = h / std::sin(t - E / 2);
  int checked = 0;
  for (int m = 1; m <= d.range_bins; ++m) {
    const double e0 = d.range_min_m + (m - 1) * bin, e1 = e0 + bin;
    const std::size_t i = static_cast<std::size_t>(bin_row(m, d.range_bins));
    if (e1 < near || e0 > far) {
      EXPECT_EQ(r.truth.object[i], 0u) << "bin " << m;
      continue;
    }
    if (e0 < near + bin || e1 > far - bin) continue;  // the aperture's edges cut these
    const SeabedBin x = seabed_bin(h, t, E, e0, e1);
    const double width = std::asin(x.g1) - std::asin(x.g0);  // the bin's elevation extent
    EXPECT_NEAR(r.truth.elevation[i], x.mean_phi, phi_tolerance * width + 1e-6) << "bin " << m;
    EXPECT_NEAR(r.truth.elevation_spread[i], x.spread, spread_tolerance * x.spread + 1e-6) << "bin " << m;
    // The point: on the bin's range and the plane's elevation, in the
    // sonar frame; on the seabed (z = 0) in the world.
    // The bin's extent along the plane, in x and z: the point may be off by
    // the elevation's tolerance of it.
    const auto x_at = [&](double g) { return h / std::sqrt(1 - g * g) * std::cos(std::asin(g) + t - kPi / 2); };
    const auto z_at = [&](double g) { return h / std::sqrt(1 - g * g) * std::sin(std::asin(g) + t - kPi / 2); };
    const double dx = std::abs(x_at(x.g1) - x_at(x.g0)), dz = std::abs(z_at(x.g1) - z_at(x.g0));
    EXPECT_NEAR(r.truth.point_sonar[i].x, x.x, phi_tolerance * dx + 1e-5) << "bin " << m;
    EXPECT_NEAR(r.truth.point_sonar[i].y, 0.0, 1e-5) << "bin " << m;
    EXPECT_NEAR(r.truth.point_sonar[i].z, x.z, phi_tolerance * dz + 1e-5) << "bin " << m;
    EXPECT_NEAR(r.truth.point_world[i].z, 0.0, 2e-5) << "bin " << m;
    EXPECT_NEAR(r.truth.point_world[i].y, -2.0, 1e-5) << "bin " << m;
    const Imath::V3d w = pose.position + test::to_world(pose, Imath::V3d(r.truth.point_sonar[i]));
    EXPECT_NEAR(r.truth.point_world[i].x, w.x, 1e-4) << "bin " << m;
    EXPECT_EQ(r.truth.object[i], 5u);
    EXPECT_FLOAT_EQ(r.truth.object_share[i], 1.0f);
    EXPECT_EQ(r.truth.shadow[i], 0u);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(PixelTruth, TiltedPlaneFootprintMatchesTheClosedForm) {
  // Exact spans per bin: the elevation at each span's mean sine is within a
  // few per cent of the bin's extent of the exact mean, the spread within 2 %.
  check_tilted_plane(ElevationScheme::Footprint, 64, 0.02, 0.02);
}

TEST(PixelTruth, TiltedPlanePaperMatchesTheClosedForm) {
  // Point samples: 4000 rays over 14 degrees put 10-40 rays in each bin; the
  // mean is off by up to about one ray spacing (a few per cent of a bin's
  // extent), the spread by the discreteness of the rays in the bin.
  check_tilted_plane(ElevationScheme::Paper, 4000, 0.1, 0.15);
}

TEST(PixelTruth, RecordingLeavesTheImageAlone) {
  for (ElevationScheme scheme : {ElevationScheme::Paper, ElevationScheme::Footprint}) {
    SonarDescription d = one_beam(scheme, 200);
    d.beams = 8;
    d.azimuth_aperture_deg = 20.0;
    Scene scene;
    scene.meshes.push_back(test::quad(Imath::V3d(10, 0, 0), Imath::V3d(1, 0, 0), Imath::V3d(0, 1, 0), 40.0));
    scene.meshes.push_back(test::box(Imath::V3d(3, -0.2, 0), Imath::V3d(3.4, 0.3, 0.5)));
    const Pose pose = test::pose_at(Imath::V3d(0, 0, 1.5), 30.0 * kRad);
    const RayPattern pattern = make_ray_pattern(d);
    const RayLayers layers = cast(scene, d, pattern, pose);
    IntensityImage plain, recorded;
    EchoRecorder echoes;
    form_image(pattern, layers, d, plain);
    form_image(pattern, layers, d, recorded, nullptr, &echoes);
    EXPECT_EQ(plain.values, recorded.values);
  }
}

TEST(PixelTruth, TwoBoxesIdsAndShares) {
  // Two boxes whose front faces share the plane x = D, port (y > y0) and
  // starboard (y < y0) of y0 = D tan(0.5 deg). A column at azimuth theta
  // sees the face at y = D tan theta, so which box it sees follows from its
  // azimuth; 4 beams of 2 degrees, 4 columns each: beam 0 sees the port box
  // only, beams 2-3 the starboard one only, beam 1 the port box in 3 columns
  // and the starboard one in 1. On a face-on plane a column's echo in bin
  // [e0, e1] is 2 cos theta (Gc(e1) - Gc(e0)) (both sides of the foot,
  // psi0 = 0), Gc(R) = clamp(sqrt(1 - (q/R)^2), 0, sin(E/2)), q = D / cos theta,
  // so beam 1's shares are the ratio of those sums.
  const double D = 2.0, y0 = D * std::tan(0.5 * kRad);
  SonarDescription d = one_beam(ElevationScheme::Footprint, 32);
  d.beams = 4;
  d.azimuth_aperture_deg = 8.0;
  d.azimuth_samples = 4;
  d.elevation_aperture_deg = 30.0;  // echoes from D to D / cos 15 deg, in half-millimetre bins
  d.range_min_m = 1.95;
  d.range_max_m = 2.1;
  d.range_bins = 300;
  Scene scene;
  scene.meshes.push_back(test::box(Imath::V3d(D, y0, -1), Imath::V3d(D + 1, 1, 1)));    // port: object 7
  scene.meshes.push_back(test::box(Imath::V3d(D, -1, -1), Imath::V3d(D + 1, y0, 1)));   // starboard: object 9
  const Pose pose = test::pose_at(Imath::V3d(0, 0, 0), 0.0);
  const Truth r = render(scene, d, pose, {7, 9});
  const RayPattern pattern = make_ray_pattern(d);
  const double E = d.elevation_aperture_deg * kRad, bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  int mixed = 0;
  for (int m = 1; m <= d.range_bins; ++m) {
    const double e0 = d.range_min_m + (m - 1) * bin, e1 = e0 + bin;
    double port = 0.0, starboard = 0.0;
    for (int s = 0; s < 4; ++s) {
      const double theta = pattern.azimuth_rad[static_cast<std::size_t>(4 + s)];
      const double q = D / std::cos(theta);
      const auto Gc = [&](double R) { return R <= q ? 0.0 : std::min(std::sqrt(1 - (q / R) * (q / R)), std::sin(E / 2)); };
      const double mass = 2 * std::cos(theta) * (Gc(e1) - Gc(e0));
      (D * std::tan(theta) > y0 ? port : starboard) += mass;
    }
    for (int beam = 0; beam < 4; ++beam) {
      const std::size_t i = static_cast<std::size_t>(bin_row(m, d.range_bins)) * 4 + beam;
      if (r.image.values[i] == 0.0f) {
        EXPECT_EQ(r.truth.object[i], 0u);
        continue;
      }
      if (beam == 0) {
        EXPECT_EQ(r.truth.object[i], 7u) << "bin " << m;
        EXPECT_FLOAT_EQ(r.truth.object_share[i], 1.0f);
      } else if (beam >= 2) {
        EXPECT_EQ(r.truth.object[i], 9u) << "bin " << m;
        EXPECT_FLOAT_EQ(r.truth.object_share[i], 1.0f);
      } else if (port + starboard > 0.0 && e0 > D / std::cos(2 * kRad) + bin) {
        // Inside the range every column of the beam reaches.
        EXPECT_EQ(r.truth.object[i], port > starboard ? 7u : 9u) << "bin " << m;
        EXPECT_NEAR(r.truth.object_share[i], std::max(port, starboard) / (port + starboard), 2e-3) << "bin " << m;
        ++mixed;
      }
    }
  }
  EXPECT_GT(mixed, 100);
}

TEST(PixelTruth, BoxShadowMatchesTheClosedForm) {
  // A box face-on at x = D covering the whole elevation aperture and
  // |y| <= 0.3: a beam whose columns all hit it echoes from its nearest
  // point, D / cos theta_near, to its farthest, D / (cos(E/2) cos theta_far);
  // every bin past that is acoustic shadow, the bins before D are water. A
  // beam that misses the box has no shadow at all.
  const double D = 2.0, half = 0.3;
  SonarDescription d = one_beam(ElevationScheme::Footprint, 32);
  d.beams = 8;
  d.azimuth_aperture_deg = 40.0;
  d.azimuth_samples = 2;
  Scene scene;
  scene.meshes.push_back(test::box(Imath::V3d(D, -half, -1), Imath::V3d(D + 1, half, 1)));
  const Truth r = render(scene, d, test::pose_at(Imath::V3d(0, 0, 0), 0.0), {1});
  const RayPattern pattern = make_ray_pattern(d);
  const double E = d.elevation_aperture_deg * kRad, bin = (d.range_max_m - d.range_min_m) / d.range_bins;
  int shadows = 0, covered = 0;
  for (int beam = 0; beam < d.beams; ++beam) {
    int hits = 0;
    double near = 1e9, far = 0.0;
    for (int s = 0; s < 2; ++s) {
      const double theta = pattern.azimuth_rad[static_cast<std::size_t>(beam * 2 + s)];
      if (std::abs(D * std::tan(theta)) >= half) continue;
      ++hits;
      near = std::min(near, D / std::cos(theta));
      far = std::max(far, D / (std::cos(E / 2) * std::cos(theta)));
    }
    if (hits == 1) continue;  // half covered: not a closed form worth the name
    covered += hits == 2;
    for (int m = 1; m <= d.range_bins; ++m) {
      const double e0 = d.range_min_m + (m - 1) * bin, e1 = e0 + bin;
      const std::size_t i = static_cast<std::size_t>(bin_row(m, d.range_bins)) * d.beams + beam;
      if (hits == 0) {
        EXPECT_EQ(r.truth.shadow[i], 0) << "beam " << beam << " bin " << m;
        continue;
      }
      if (e1 < near) {
        EXPECT_EQ(r.truth.shadow[i], 0) << "water, beam " << beam << " bin " << m;
      } else if (e0 > far + bin) {
        EXPECT_EQ(r.truth.shadow[i], 1) << "shadow, beam " << beam << " bin " << m;
        shadows += r.truth.shadow[i];
      } else if (e0 > near + bin && e1 < far - bin) {
        EXPECT_EQ(r.truth.shadow[i], 0) << "echo, beam " << beam << " bin " << m;
        EXPECT_EQ(r.truth.object[i], 1u);
      }
    }
  }
  EXPECT_GE(covered, 2);
  EXPECT_GT(shadows, 500);
}

}  // namespace
}  // namespace sonar
