// Analytic render tests of the ray caster: planes and boxes whose first-hit
// range and incidence are known in closed form.
#include "acquisition/ray_caster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "support/analytic_scene.h"

namespace sonar {
namespace {

using Imath::V3d;
using test::box;
using test::grid_pattern;
using test::pose_at;
using test::quad;
using test::to_world;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// Ray/plane: distance along unit d from o to the plane n.x = c, or -1.
double plane_hit(const V3d& o, const V3d& d, const V3d& n, double c) {
  const double dn = d ^ n;
  if (dn == 0.0) return -1.0;
  const double t = (c - (o ^ n)) / dn;
  return t > 0.0 ? t : -1.0;
}

// Ray/box slab test: entry distance or -1.
double box_hit(const V3d& o, const V3d& d, const V3d& lo, const V3d& hi) {
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double inv = 1.0 / d[k];
    double a = (lo[k] - o[k]) * inv, b = (hi[k] - o[k]) * inv;
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 && t0 > 0.0 ? t0 : -1.0;
}

struct FlatCase {
  double altitude, tilt_deg, seabed_tilt_deg, yaw_deg;
};

class FlatSeabed : public ::testing::TestWithParam<FlatCase> {};

TEST_P(FlatSeabed, RangeAndIncidenceMatchClosedForm) {
  const FlatCase c = GetParam();
  // Seabed plane through the origin, tilted about the world y axis.
  const double a = c.seabed_tilt_deg * kDeg;
  const V3d n(-std::sin(a), 0.0, std::cos(a));
  const V3d u(std::cos(a), 0.0, std::sin(a)), v(0.0, 1.0, 0.0);
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), u, v, 200.0));
  RayCaster caster(scene);

  const RayPattern pattern = grid_pattern(48, 64, 29 * kDeg, 14 * kDeg);
  const Pose pose = pose_at(V3d(-3.0, 0.5, c.altitude), c.tilt_deg * kDeg, c.yaw_deg * kDeg);
  RayLayers layers;
  caster.cast(pose, pattern, LayerRequest{}, layers);
  ASSERT_EQ(layers.size(), pattern.size());

  int hits = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const auto& df = pattern.directions[i];
    const V3d d = to_world(pose, V3d(df.x, df.y, df.z)).normalized();
    const double t = plane_hit(pose.position, d, n, 0.0);
    if (t < 0.0) {
      EXPECT_EQ(layers.hit[i], 0) << "ray " << i;
      continue;
    }
    ++hits;
    ASSERT_EQ(layers.hit[i], 1) << "ray " << i;
    EXPECT_NEAR(layers.range[i], t, 1e-4 * t) << "ray " << i;
    EXPECT_NEAR(layers.incidence[i], std::fabs(d ^ n), 1e-4) << "ray " << i;
    EXPECT_FLOAT_EQ(layers.reflectivity[i], 1.0f);  // no material: reflectivity 1
  }
  EXPECT_GT(hits, static_cast<int>(pattern.size() / 2));
}

INSTANTIATE_TEST_SUITE_P(AltitudesAndTilts, FlatSeabed,
                         ::testing::Values(FlatCase{1.5, 30, 0, 0}, FlatCase{2.0, 10, 0, 35},
                                           FlatCase{0.7, 60, 12, -20}, FlatCase{5.0, 89, 0, 0},
                                           FlatCase{1.0, 3, -5, 170}));

TEST(RayCaster, BoxShadowsTheSeabedBehindIt) {
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 100.0));
  const V3d lo(2.0, -0.4, 0.0), hi(2.5, 0.4, 0.6);
  scene.meshes.push_back(box(lo, hi));
  RayCaster caster(scene);
  const RayPattern pattern = grid_pattern(64, 96, 40 * kDeg, 20 * kDeg);
  const Pose pose = pose_at(V3d(0, 0, 1.0), 20 * kDeg);
  LayerRequest req;
  req.surface_id = true;
  RayLayers layers;
  caster.cast(pose, pattern, req, layers);

  int on_box = 0, shadowed_seabed = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const auto& df = pattern.directions[i];
    const V3d d = to_world(pose, V3d(df.x, df.y, df.z)).normalized();
    const double tb = box_hit(pose.position, d, lo, hi);
    const double ts = plane_hit(pose.position, d, V3d(0, 0, 1), 0.0);
    if (tb > 0.0) {
      ++on_box;
      if (ts > tb) ++shadowed_seabed;
      ASSERT_EQ(layers.hit[i], 1);
      EXPECT_NEAR(layers.range[i], tb, 1e-4 * tb) << "ray " << i << " must stop at the box";
      EXPECT_EQ(layers.surface_id[i], 1u);
    } else if (ts > 0.0) {
      EXPECT_NEAR(layers.range[i], ts, 1e-4 * ts);
      EXPECT_EQ(layers.surface_id[i], 0u);
    }
  }
  EXPECT_GT(on_box, 100);
  EXPECT_GT(shadowed_seabed, 100);  // the seabed behind the box is not seen
}

// The surface_id layer is the hit mesh's index in the scene: leaving a mesh
// out of the caster (beyond a run's reach) renumbers Embree's geometries but
// not the layer.
TEST(RayCaster, SurfaceIdsAreSceneIndicesWhateverIsCast) {
  Scene scene;
  scene.meshes.push_back(quad(V3d(100, 0, 0), V3d(0, 1, 0), V3d(0, 0, 1), 1.0));  // out of reach
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 100.0));
  scene.meshes.push_back(box(V3d(2.0, -0.4, 0.0), V3d(2.5, 0.4, 0.6)));
  const std::vector<char> cast = {0, 1, 1};
  const RayCaster all(scene), some(scene, &cast);
  ASSERT_EQ(some.meshes_cast(), 2u);
  const RayPattern pattern = grid_pattern(64, 96, 40 * kDeg, 20 * kDeg);
  const Pose pose = pose_at(V3d(0, 0, 1.0), 20 * kDeg);
  LayerRequest req;
  req.surface_id = true;
  RayLayers a, b;
  all.cast(pose, pattern, req, a);
  some.cast(pose, pattern, req, b);
  EXPECT_EQ(a.surface_id, b.surface_id);
  int seabed = 0, on_box = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    if (!b.hit[i]) continue;
    if (b.surface_id[i] == 1u)
      ++seabed;
    else if (b.surface_id[i] == 2u)
      ++on_box;
    else
      ADD_FAILURE() << "ray " << i << " hit surface " << b.surface_id[i];
  }
  EXPECT_GT(seabed, 100);
  EXPECT_GT(on_box, 100);
}

// Every set of Embree kernels the CPU has, capped to it, gives the closed
// form: a tilted seabed with a box standing on it (ranges, incidences and the
// box's shadow), so that --embree-isa never trades correctness for
// reproducibility.
TEST(RayCaster, EveryEmbreeIsaCastsTheClosedForm) {
  const V3d lo(2.0, -0.4, 0.0), hi(2.6, 0.4, 0.7);
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 200.0));
  scene.meshes.push_back(box(lo, hi));
  const RayPattern pattern = grid_pattern(40, 50, 29 * kDeg, 14 * kDeg);
  const Pose pose = pose_at(V3d(0.0, 0.1, 1.5), 25 * kDeg, 3 * kDeg);
  int tested = 0;
  for (EmbreeIsa isa : {EmbreeIsa::Sse2, EmbreeIsa::Sse42, EmbreeIsa::Avx, EmbreeIsa::Avx2, EmbreeIsa::Avx512}) {
    if (embree_isa_used(isa) != isa) continue;  // the CPU lacks it
    ++tested;
    RayCaster caster(scene, nullptr, isa);
    RayLayers layers;
    caster.cast(pose, pattern, LayerRequest{}, layers);
    int on_box = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
      const auto& df = pattern.directions[i];
      const V3d d = to_world(pose, V3d(df.x, df.y, df.z)).normalized();
      const double tb = box_hit(pose.position, d, lo, hi), ts = plane_hit(pose.position, d, V3d(0, 0, 1), 0.0);
      const double t = tb > 0.0 ? tb : ts;
      if (t < 0.0) {
        EXPECT_EQ(layers.hit[i], 0) << embree_isa_name(isa) << " ray " << i;
        continue;
      }
      ASSERT_EQ(layers.hit[i], 1) << embree_isa_name(isa) << " ray " << i;
      // Rays within a millimetre of a box edge may take either face.
      if (tb > 0.0) ++on_box;
      if (std::fabs(layers.range[i] - t) > 1e-4 * t) {
        const V3d p = pose.position + d * layers.range[i];
        const double edge = std::min({std::fabs(p.x - lo.x), std::fabs(p.x - hi.x), std::fabs(p.y - lo.y),
                                      std::fabs(p.y - hi.y), std::fabs(p.z - hi.z)});
        EXPECT_LT(edge, 1e-3) << embree_isa_name(isa) << " ray " << i << ": range " << layers.range[i] << ", expected " << t;
      }
    }
    EXPECT_GT(on_box, 100) << embree_isa_name(isa);
  }
  EXPECT_GE(tested, 1);  // SSE2 at least: x86-64 has it
}

TEST(EmbreeIsa, NamesAndTheCpusChoice) {
  for (EmbreeIsa isa : {EmbreeIsa::Auto, EmbreeIsa::Sse2, EmbreeIsa::Sse42, EmbreeIsa::Avx, EmbreeIsa::Avx2,
                        EmbreeIsa::Avx512}) {
    EmbreeIsa back{};
    ASSERT_TRUE(parse_embree_isa(embree_isa_name(isa), back));
    EXPECT_EQ(back, isa);
    // A cap is never exceeded, and nothing the CPU has is above its own choice.
    const EmbreeIsa used = embree_isa_used(isa);
    if (isa != EmbreeIsa::Auto) EXPECT_LE(static_cast<int>(used), static_cast<int>(isa));
    EXPECT_LE(static_cast<int>(used), static_cast<int>(embree_isa_used(EmbreeIsa::Auto)));
    EXPECT_NE(used, EmbreeIsa::Auto);
  }
  EmbreeIsa unused = EmbreeIsa::Avx2;
  EXPECT_FALSE(parse_embree_isa("avx3", unused));
  EXPECT_FALSE(parse_embree_isa("", unused));
  EXPECT_EQ(unused, EmbreeIsa::Avx2);
}

TEST(RayCaster, CheckerboardReflectivityIsTheBilinearTexture) {
  Scene scene;
  Texture tex;
  tex.width = tex.height = 8;
  tex.channels = 1;
  for (int j = 0; j < 8; ++j)
    for (int i = 0; i < 8; ++i) tex.texels.push_back(((i + j) % 2) ? 0.8f : 0.2f);
  scene.textures.push_back(tex);
  Material mat;
  mat.base_color_red = 0.5f;
  mat.base_color_texture = 0;
  scene.materials.push_back(mat);
  const double size = 4.0;
  scene.meshes.push_back(quad(V3d(3, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), size, 0));
  RayCaster caster(scene);
  const RayPattern pattern = grid_pattern(32, 32, 30 * kDeg, 30 * kDeg);
  const Pose pose = pose_at(V3d(0, 0, 1.5), 30 * kDeg);
  RayLayers layers;
  caster.cast(pose, pattern, LayerRequest{}, layers);

  // Expected: bilinear interpolation of the checkerboard between texel
  // centres, repeat wrap, at the hit's uv (u along +x, v along -y).
  auto texel = [](int i, int j) { i = ((i % 8) + 8) % 8; j = ((j % 8) + 8) % 8; return ((i + j) % 2) ? 0.8 : 0.2; };
  int checked = 0;
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const auto& df = pattern.directions[i];
    const V3d d = to_world(pose, V3d(df.x, df.y, df.z)).normalized();
    const double t = plane_hit(pose.position, d, V3d(0, 0, 1), 0.0);
    if (t < 0) continue;
    const V3d p = pose.position + d * t;
    const double uu = (p.x - 3 + size / 2) / size, vv = (size / 2 - p.y) / size;
    if (uu < 0.01 || uu > 0.99 || vv < 0.01 || vv > 0.99) continue;  // stay off the quad's edges
    const double s = uu * 8 - 0.5, r = vv * 8 - 0.5;
    const int i0 = static_cast<int>(std::floor(s)), j0 = static_cast<int>(std::floor(r));
    const double fs = s - i0, fr = r - j0;
    const double expected = 0.5 * ((1 - fs) * (1 - fr) * texel(i0, j0) + fs * (1 - fr) * texel(i0 + 1, j0) +
                                   (1 - fs) * fr * texel(i0, j0 + 1) + fs * fr * texel(i0 + 1, j0 + 1));
    ASSERT_EQ(layers.hit[i], 1);
    EXPECT_NEAR(layers.reflectivity[i], expected, 2e-3) << "uv " << uu << "," << vv;
    ++checked;
  }
  EXPECT_GT(checked, 200);
}

TEST(RayCaster, PortIsPositiveYAndUpIsPositiveZ) {
  // A wall ahead, a small plate only on the port side: only port rays hit it.
  Scene scene;
  scene.meshes.push_back(quad(V3d(4, 1.0, 0), V3d(0, 1, 0), V3d(0, 0, 1), 1.0));  // normal along x
  RayCaster caster(scene);
  const RayPattern pattern = grid_pattern(20, 20, 60 * kDeg, 60 * kDeg);
  RayLayers layers;
  caster.cast(pose_at(V3d(0, 0, 0), 0.0), pattern, LayerRequest{}, layers);
  for (int r = 0; r < pattern.rows; ++r)
    for (int b = 0; b < pattern.beams; ++b) {
      const std::size_t i = static_cast<std::size_t>(r) * pattern.beams + b;
      if (layers.hit[i]) EXPECT_GT(pattern.azimuth_rad[b], 0.0f) << "hit on the starboard side";
    }
  int port_hits = 0;
  for (auto h : layers.hit) port_hits += h;
  EXPECT_GT(port_hits, 0);
}

TEST(RayCaster, FarFromTheOriginKeepsMillimetres) {
  // The same flat-seabed case 10 km from the world origin.
  const V3d far(10000.0, -7000.0, 0.0);
  Scene scene;
  scene.meshes.push_back(quad(far, V3d(1, 0, 0), V3d(0, 1, 0), 50.0));
  RayCaster caster(scene);
  const RayPattern pattern = grid_pattern(16, 16, 29 * kDeg, 14 * kDeg);
  const Pose pose = pose_at(far + V3d(-2, 0, 1.5), 30 * kDeg);
  RayLayers layers;
  caster.cast(pose, pattern, LayerRequest{}, layers);
  for (std::size_t i = 0; i < pattern.size(); ++i) {
    const auto& df = pattern.directions[i];
    const V3d d = to_world(pose, V3d(df.x, df.y, df.z)).normalized();
    const double t = plane_hit(pose.position, d, V3d(0, 0, 1), 0.0);
    ASSERT_EQ(layers.hit[i], 1);
    EXPECT_NEAR(layers.range[i], t, 1e-4);  // 0.1 mm
  }
}

TEST(RayCaster, OnlyRequestedLayersAreStored) {
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 10.0));
  RayCaster caster(scene);
  const RayPattern pattern = grid_pattern(4, 4, 0.5, 0.2);
  LayerRequest req;
  req.reflectivity = false;
  req.incidence = false;
  RayLayers layers;
  caster.cast(pose_at(V3d(0, 0, 1), 0.5), pattern, req, layers);
  EXPECT_TRUE(layers.reflectivity.empty());
  EXPECT_TRUE(layers.incidence.empty());
  EXPECT_TRUE(layers.normal.empty());
  EXPECT_EQ(layers.range.size(), pattern.size());
  EXPECT_EQ(caster.cast_bare(pose_at(V3d(0, 0, 1), 0.5), pattern), pattern.size());
}

TEST(RayCaster, PacketsCoverEveryRayOnceWhateverTheRowCount) {
  // Rays are cast in packets of 16 down each column: row counts that are not
  // multiples of 16 leave a partial packet per column. A level sensor above a
  // seabed: exactly the rays below the horizon hit, each at h / sin(-phi).
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 1000.0));
  RayCaster caster(scene);
  for (int rows : {1, 15, 16, 17, 37, 64}) {
    const RayPattern pattern = grid_pattern(5, rows, 20 * kDeg, 30 * kDeg);
    const Pose pose = pose_at(V3d(0, 0, 2.0), 0.0);
    RayLayers layers;
    caster.cast(pose, pattern, LayerRequest{}, layers);
    std::size_t below = 0;
    for (std::size_t i = 0; i < pattern.size(); ++i) {
      const double phi = pattern.elevation_rad[i];
      const bool hits = phi < 0.0;
      below += hits;
      ASSERT_EQ(layers.hit[i], hits ? 1 : 0) << "rows " << rows << " ray " << i;
      if (hits) EXPECT_NEAR(layers.range[i], 2.0 / std::sin(-phi), 1e-4 * 2.0 / std::sin(-phi)) << rows << " " << i;
    }
    EXPECT_EQ(caster.cast_bare(pose, pattern), below) << rows;
    EXPECT_EQ(caster.cast_bare_single(pose, pattern), below) << rows;
  }
}


TEST(RayCaster, OneRowPatternsArePackedAlongTheRow) {
  // An edge refinement's bisection step casts one row of rays, one per
  // depth jump, each at its own elevation: such a pattern is packed sixteen
  // columns at a time, with a partial packet at the row's end. Ray j of a
  // level sensor 2 m above the seabed looks down at its own elevation (every
  // third one up, missing), so a lane written into another ray's entry, or
  // left out, gives the wrong range or hit.
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 1000.0));
  RayCaster caster(scene);
  const Pose pose = pose_at(V3d(0, 0, 2.0), 0.0);
  for (int columns : {1, 15, 16, 17, 37, 240}) {
    RayPattern pattern;
    pattern.beams = columns;
    pattern.rows = 1;
    for (int j = 0; j < columns; ++j) {
      const double az = (j % 7 - 3) * 2.0 * kDeg;
      const double el = j % 3 == 2 ? 5.0 * kDeg : -(2.0 + 50.0 * j / columns) * kDeg;
      pattern.azimuth_rad.push_back(static_cast<float>(az));
      pattern.directions.emplace_back(static_cast<float>(std::cos(el) * std::cos(az)),
                                      static_cast<float>(std::cos(el) * std::sin(az)),
                                      static_cast<float>(std::sin(el)));
      pattern.elevation_rad.push_back(static_cast<float>(el));
      pattern.weight.push_back(1.0f);
    }
    RayLayers layers;
    caster.cast(pose, pattern, LayerRequest{}, layers);
    ASSERT_EQ(layers.rows, 1);
    ASSERT_EQ(layers.cols, columns);
    std::size_t below = 0;
    for (int j = 0; j < columns; ++j) {
      const double phi = pattern.elevation_rad[static_cast<std::size_t>(j)];
      const bool hits = phi < 0.0;
      below += hits;
      ASSERT_EQ(layers.hit[static_cast<std::size_t>(j)], hits ? 1 : 0) << columns << " columns, ray " << j;
      if (hits)
        EXPECT_NEAR(layers.range[static_cast<std::size_t>(j)], 2.0 / std::sin(-phi), 1e-5 * 2.0 / std::sin(-phi))
            << columns << " columns, ray " << j;
    }
    EXPECT_EQ(caster.cast_bare(pose, pattern), below) << columns;
  }
}
TEST(RayCaster, RangeLimitDropsFartherHits) {
  Scene scene;
  scene.meshes.push_back(quad(V3d(0, 0, 0), V3d(1, 0, 0), V3d(0, 1, 0), 100.0));
  RayCaster caster(scene);
  RayPattern pattern = grid_pattern(1, 2, 0.0, 0.2);
  const Pose pose = pose_at(V3d(0, 0, 1), 0.5);
  RayLayers layers;
  caster.cast(pose, pattern, LayerRequest{}, layers);
  ASSERT_TRUE(layers.hit[0] && layers.hit[1]);
  pattern.range_limit_m = 0.5f * (layers.range[0] + layers.range[1]);  // between the two hits
  caster.cast(pose, pattern, LayerRequest{}, layers);
  EXPECT_EQ(layers.hit[0] + layers.hit[1], 1);
}

}  // namespace
}  // namespace sonar

namespace sonar {
namespace {

TEST(MeshesWithinReach, BoxDistanceToThePoses) {
  Scene scene;
  scene.meshes.push_back(test::box(Imath::V3d(10, -1, -1), Imath::V3d(12, 1, 1)));   // 10 m ahead of the first pose
  scene.meshes.push_back(test::box(Imath::V3d(-1, -1, -1), Imath::V3d(1, 1, 1)));    // around it
  scene.meshes.push_back(test::box(Imath::V3d(3, 4, -1), Imath::V3d(5, 6, 1)));      // corner at (3, 4, 0): 5 m away
  Pose a = test::pose_at(Imath::V3d(0, 0, 0), 0.0), far = test::pose_at(Imath::V3d(100, 0, 0), 0.0);
  EXPECT_EQ(meshes_within_reach(scene, {&a}, 4.99), (std::vector<char>{0, 1, 0}));
  EXPECT_EQ(meshes_within_reach(scene, {&a}, 5.01), (std::vector<char>{0, 1, 1}));
  EXPECT_EQ(meshes_within_reach(scene, {&a}, 10.01), (std::vector<char>{1, 1, 1}));
  EXPECT_EQ(meshes_within_reach(scene, {&far}, 50.0), (std::vector<char>{0, 0, 0}));
  EXPECT_EQ(meshes_within_reach(scene, {&far, &a}, 4.99), (std::vector<char>{0, 1, 0}));
}

TEST(MeshesWithinReach, LeavingMeshesOutChangesNoHit) {
  Scene scene;
  scene.meshes.push_back(test::quad(Imath::V3d(0, 0, 0), Imath::V3d(1, 0, 0), Imath::V3d(0, 1, 0), 20.0));
  scene.meshes.push_back(test::box(Imath::V3d(500, 0, 0), Imath::V3d(501, 1, 1)));  // far away: moves the scene centre
  const std::vector<char> only_seabed = {1, 0};
  RayCaster all(scene), culled(scene, &only_seabed);
  EXPECT_EQ(all.meshes_cast(), 2u);
  EXPECT_EQ(culled.meshes_cast(), 1u);
  const RayPattern pattern = test::grid_pattern(16, 16, 0.5, 0.3);
  RayLayers a, b;
  const Pose pose = test::pose_at(Imath::V3d(0, 0, 1.5), 0.5);
  all.cast(pose, pattern, LayerRequest{}, a);
  culled.cast(pose, pattern, LayerRequest{}, b);
  EXPECT_EQ(a.range, b.range);  // bit for bit
  EXPECT_EQ(a.incidence, b.incidence);
}

}  // namespace
}  // namespace sonar
