// The labels (--labels) of frames rendered from scenes built in code, against
// closed forms: a sphere's and a box's polar extents (beams from their
// angular half-widths, range bins from their nearest and farthest visible
// points), the class mask, the boxes and pixel counts, the fan masks against
// the fan's geometry, and a box's acoustic shadow on a flat seabed.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "imaging/fan_image.h"
#include "labels/label_masks.h"
#include "render/frame_renderer.h"
#include "support/analytic_scene.h"

namespace sonar {
namespace {

using Imath::V3d;
constexpr double kDeg = 3.14159265358979323846 / 180.0;

SonarDescription didson() {
  SonarDescription d = resolve_sonar("didson300");
  d.noise.model = NoiseModel::None;
  return d;
}

ClassCatalogue catalogue() { return load_class_catalogue(default_class_catalogue_path()); }

// A scene of meshes, each its own labelled object (class names given; "" = background).
Scene labelled_scene(const std::vector<std::pair<Mesh, std::string>>& objects) {
  Scene s;
  for (const auto& [mesh, cls] : objects) {
    Mesh m = mesh;
    m.node = static_cast<int>(s.meshes.size());
    if (!cls.empty()) {
      s.labelled.push_back({m.node, m.name, cls, "nodes[" + std::to_string(m.node) + "].extras.sonar_class"});
      m.instance = static_cast<std::uint32_t>(s.labelled.size());
    }
    s.meshes.push_back(m);
  }
  return s;
}

struct Rendered {
  FrameBuffers b;
  LabelTable table;
};

void render_labels(const Scene& scene, const SonarDescription& d, bool fan, Rendered& out) {
  out.table = make_label_table(scene, catalogue(), "scene");
  FrameOutputs o;
  o.labels = true;
  o.fan = fan;
  const FrameRenderer r(scene, d, o, nullptr, EmbreeIsa::Auto, &out.table);
  r.render(test::pose_at(V3d(0, 0, 0), 0.0), out.b);
}

// Bin m (0-based from Rmin) holding range r, and the image row it sits on.
int bin_of(const SonarDescription& d, double r) {
  return static_cast<int>(std::floor((r - d.range_min_m) / ((d.range_max_m - d.range_min_m) / d.range_bins)));
}
int row_of_bin(const SonarDescription& d, int m) { return d.range_bins - 1 - m; }
double beam_azimuth(const SonarDescription& d, int b) {
  return (d.azimuth_aperture_deg / 2 - (b + 0.5) * d.azimuth_aperture_deg / d.beams) * kDeg;
}

// The mask's pixels of `id` in column `beam`: first and last bin (-1 when none).
std::pair<int, int> bins_in_beam(const LabelMask& m, const SonarDescription& d, int beam, std::uint16_t id) {
  int first = -1, last = -1;
  for (int bin = 0; bin < d.range_bins; ++bin)
    if (m.values[static_cast<std::size_t>(row_of_bin(d, bin)) * m.width + beam] == id) {
      if (first < 0) first = bin;
      last = bin;
    }
  return {first, last};
}

// Sphere of radius R at c (in the x-y plane) and a box [x0, x1] x [y0, y1] x
// [-h, h], both before an untilted sonar, nothing else.
constexpr double kR = 0.2;
const V3d kCentre(3.0, 0.4, 0.0);
constexpr double kX0 = 2.5, kX1 = 2.7, kY0 = -0.6, kY1 = -0.2, kH = 0.2;

Scene sphere_and_box() {
  return labelled_scene(
      {{test::sphere(kCentre, kR), "mine_sphere"}, {test::box(V3d(kX0, kY0, -kH), V3d(kX1, kY1, kH)), "box"}});
}

TEST(Labels, SphereAndBoxMasksMatchTheirPolarExtents) {
  const SonarDescription d = didson();
  Rendered r;
  render_labels(sphere_and_box(), d, false, r);
  const LabelMask& inst = r.b.labels.instances;
  ASSERT_EQ(inst.width, d.beams);
  ASSERT_EQ(inst.height, d.range_bins);

  // Sphere (id 1): the beam plane at azimuth theta is |c| sin|theta - theta_c|
  // from the centre, so it cuts a circle of radius rc = sqrt(R^2 - that^2)
  // centred |c| cos(theta - theta_c) away; its nearest point, and the
  // tangent rays' sqrt(|c|^2 - R^2), bound the bins.
  const double c = std::hypot(kCentre.x, kCentre.y), theta_c = std::atan2(kCentre.y, kCentre.x);
  const double alpha = std::asin(kR / c);
  // Box (id 2): the ray at azimuth theta in the x-y plane enters its
  // footprint [x0, x1] x [y0, y1] at horizontal distance rho (front face, or
  // the side facing the sonar); the beam plane cuts that face in a vertical
  // segment from -h to h, so the box's bins run from rho to sqrt(rho^2 + h^2).
  const auto entry = [](double theta) {
    const double cx = std::cos(theta), sy = std::sin(theta);
    const double xa = kX0 / cx, xb = kX1 / cx, ya = std::min(kY0 / sy, kY1 / sy), yb = std::max(kY0 / sy, kY1 / sy);
    const double in = std::max(xa, ya), out = std::min(xb, yb);
    return in <= out ? in : -1.0;
  };
  int sphere_beams = 0, box_beams = 0;
  for (int b = 0; b < d.beams; ++b) {
    const double theta = beam_azimuth(d, b);
    const double delta = theta - theta_c;
    const auto [s_first, s_last] = bins_in_beam(inst, d, b, 1);
    const double margin =
        0.35 * d.azimuth_aperture_deg / d.beams * kDeg;  // a third of a beam: edge beams may go either way
    if (std::abs(delta) < alpha - margin) {
      ++sphere_beams;
      const double rc = std::sqrt(kR * kR - std::pow(c * std::sin(delta), 2));
      EXPECT_NEAR(s_first, bin_of(d, c * std::cos(delta) - rc), 1) << "beam " << b;
      EXPECT_NEAR(s_last, bin_of(d, std::sqrt(c * c - kR * kR)), 1) << "beam " << b;
    } else if (std::abs(delta) > alpha + margin) {
      EXPECT_EQ(s_first, -1) << "beam " << b;
    }
    const auto [b_first, b_last] = bins_in_beam(inst, d, b, 2);
    if (entry(theta - margin) > 0 && entry(theta + margin) > 0) {
      ++box_beams;
      const double rho = entry(theta);
      EXPECT_NEAR(b_first, bin_of(d, rho), 1) << "beam " << b;
      EXPECT_NEAR(b_last, bin_of(d, std::hypot(rho, kH)), 1) << "beam " << b;
    } else if (entry(theta - margin) < 0 && entry(theta + margin) < 0) {
      EXPECT_EQ(b_first, -1) << "beam " << b;
    }
  }
  // 2 alpha / (A / Nb) and the box's azimuth span over the beam width.
  EXPECT_NEAR(sphere_beams, 2 * alpha / (d.azimuth_aperture_deg / d.beams * kDeg), 2);
  EXPECT_NEAR(box_beams, (std::atan(kY1 / kX1) - std::atan(kY0 / kX0)) / (d.azimuth_aperture_deg / d.beams * kDeg), 2);

  // Classes: the category of each pixel's instance (catalogue: mine_sphere 13, box 14).
  const std::map<std::uint16_t, std::uint16_t> category{{0, 0}, {1, 13}, {2, 14}};
  for (std::size_t i = 0; i < inst.values.size(); ++i)
    ASSERT_EQ(r.b.labels.classes.values[i], category.at(inst.values[i])) << i;

  // Boxes: the masks' extents, counted independently here.
  const std::vector<MaskBox> boxes = mask_boxes(inst, 2);
  for (std::uint16_t id : {1, 2}) {
    int x0 = inst.width, y0 = inst.height, x1 = -1, y1 = -1;
    std::uint64_t n = 0;
    for (int y = 0; y < inst.height; ++y)
      for (int x = 0; x < inst.width; ++x)
        if (inst.values[static_cast<std::size_t>(y) * inst.width + x] == id) {
          ++n;
          x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    ASSERT_GT(n, 0u);
    EXPECT_EQ(boxes[id].pixels, n);
    EXPECT_EQ(boxes[id].x0, x0);
    EXPECT_EQ(boxes[id].y0, y0);
    EXPECT_EQ(boxes[id].width(), x1 - x0 + 1);
    EXPECT_EQ(boxes[id].height(), y1 - y0 + 1);
  }
  // The JSON says the same.
  const nlohmann::json j = nlohmann::json::parse(labels_json(5, r.table, boxes, nullptr));
  EXPECT_EQ(j["frame"], 5);
  ASSERT_EQ(j["instances"].size(), 2u);
  for (const nlohmann::json& e : j["instances"]) {
    const std::uint16_t id = e["id"].get<std::uint16_t>();
    EXPECT_EQ(e["polar"]["pixels"], boxes[id].pixels);
    EXPECT_EQ(e["polar"]["bbox"], nlohmann::json({boxes[id].x0, boxes[id].y0, boxes[id].width(), boxes[id].height()}));
    EXPECT_EQ(e["category_id"], category.at(id));
    EXPECT_EQ(e["class"], id == 1 ? "mine_sphere" : "box");
    EXPECT_FALSE(e.contains("fan"));
  }
}

TEST(Labels, FanMasksTakeTheNearestPolarPixel) {
  const SonarDescription d = didson();
  Rendered r;
  render_labels(sphere_and_box(), d, true, r);
  const LabelMasks& m = r.b.labels;
  const FanMapping fan(d.range_bins, d.beams, d, d.range_bins);
  ASSERT_EQ(m.fan_instances.width, fan.width());
  ASSERT_EQ(m.fan_instances.height, fan.height());
  // Each fan pixel's centre as (range, azimuth), on the polar grid, rounded.
  const PolarGrid grid(d.range_bins, d.beams, d);
  std::size_t inside = 0, ties = 0;
  for (int y = 0; y < fan.height(); ++y)
    for (int x = 0; x < fan.width(); ++x) {
      double forward, port;
      fan.pixel_to_body(x, y, forward, port);
      const double range = std::hypot(forward, port), theta = std::atan2(port, forward);
      const std::size_t i = static_cast<std::size_t>(y) * fan.width() + x;
      if (!grid.inside(range, theta)) {
        EXPECT_EQ(m.fan_instances.values[i], 0);
        continue;
      }
      ++inside;
      const double row = std::clamp(grid.row_of(range), 0.0, d.range_bins - 1.0);
      const double col = std::clamp(grid.col_of(theta), 0.0, d.beams - 1.0);
      // Halfway between two pixels either is nearest: skipped.
      if (std::abs(row - std::floor(row) - 0.5) < 1e-4 || std::abs(col - std::floor(col) - 0.5) < 1e-4) {
        ++ties;
        continue;
      }
      const std::size_t p = static_cast<std::size_t>(std::lround(row)) * d.beams + std::lround(col);
      ASSERT_EQ(m.fan_instances.values[i], m.instances.values[p]) << x << "," << y;
      ASSERT_EQ(m.fan_classes.values[i], m.classes.values[p]) << x << "," << y;
      ASSERT_EQ(m.fan_shadows.values[i], m.shadows.values[p]) << x << "," << y;
    }
  EXPECT_GT(inside, 1000u);
  EXPECT_LT(ties, inside / 100);
  // Both instances are in the fan, and its boxes are its mask's.
  const std::vector<MaskBox> fan_boxes = mask_boxes(m.fan_instances, 2);
  EXPECT_GT(fan_boxes[1].pixels, 0u);
  EXPECT_GT(fan_boxes[2].pixels, 0u);
}

TEST(Labels, ABoxCastsItsShadowOnTheSeabedUpToWhereTheGrazingRayLands) {
  // Untilted sonar 0.3 m above a flat seabed; on it a box 0.1 m high, its top
  // 0.2 m below the sonar, from x = 3.0 to 3.2. In a beam at azimuth theta
  // that meets the top face, the box's echo ends at its top back edge,
  // sqrt((3.2 / cos)^2 + 0.2^2); the ray grazing it goes on to the seabed at
  // 0.3 / 0.2 of that distance. Between the two, no echo: the box's shadow.
  const SonarDescription d = didson();
  const double z_seabed = -0.3, z_top = -0.2, x0 = 3.0, x1 = 3.2, half_width = 0.2;
  Mesh seabed = test::quad(V3d(5.0, 0.0, z_seabed), V3d(1, 0, 0), V3d(0, 1, 0), 10.0);
  const Scene scene = labelled_scene(
      {{seabed, ""}, {test::box(V3d(x0, -half_width, z_seabed), V3d(x1, half_width, z_top)), "concrete_block"}});
  Rendered r;
  render_labels(scene, d, false, r);
  const LabelMask& shadows = r.b.labels.shadows;
  int checked = 0;
  for (int b = 0; b < d.beams; ++b) {
    const double theta = beam_azimuth(d, b);
    const auto [first, last] = bins_in_beam(shadows, d, b, 1);  // the box is instance 1 (the seabed has no class)
    if (std::abs(x1 * std::tan(theta)) < half_width - 0.02) {
      ++checked;
      const double edge = std::hypot(x1 / std::cos(theta), z_top);
      const double lands = edge * z_seabed / z_top;
      EXPECT_NEAR(first, bin_of(d, edge) + 1, 1) << "beam " << b;
      EXPECT_NEAR(last, bin_of(d, lands), 1) << "beam " << b;
      // Every bin between is the box's shadow; behind it the seabed echoes again.
      for (int bin = first; bin <= last; ++bin)
        EXPECT_EQ(shadows.values[static_cast<std::size_t>(row_of_bin(d, bin)) * d.beams + b], 1) << b << "," << bin;
      const int after = bin_of(d, lands) + 2;
      EXPECT_EQ(r.b.labels.instances.values[static_cast<std::size_t>(row_of_bin(d, after)) * d.beams + b], 0);
      EXPECT_TRUE(r.b.echoes.has_echo(static_cast<std::size_t>(row_of_bin(d, after)) * d.beams + b));
    } else if (std::abs(x0 * std::tan(theta)) > half_width + 0.05) {
      EXPECT_EQ(first, -1) << "beam " << b;  // beams that miss the box have no object's shadow
    }
  }
  EXPECT_GT(checked, 20);
  // The shadow pixels are the ground truth's: no echo, behind the beam's first hit.
  for (std::size_t i = 0; i < shadows.values.size(); ++i)
    if (shadows.values[i]) ASSERT_FALSE(r.b.echoes.has_echo(i)) << i;
}

TEST(Labels, AnObjectWithLessThanHalfOfAPixelsEchoLeavesItToTheBackground) {
  // The box's front face on the seabed: the bins where both echo hold either
  // the box (share >= 1/2) or nothing; every pixel labelled 1 has echo.
  const SonarDescription d = didson();
  Mesh seabed = test::quad(V3d(5.0, 0.0, -0.3), V3d(1, 0, 0), V3d(0, 1, 0), 10.0);
  const Scene scene = labelled_scene({{seabed, ""}, {test::box(V3d(3.0, -0.2, -0.3), V3d(3.2, 0.2, -0.2)), "box"}});
  Rendered r;
  render_labels(scene, d, false, r);
  std::size_t labelled = 0, echo = 0;
  for (std::size_t i = 0; i < r.b.labels.instances.values.size(); ++i) {
    echo += r.b.echoes.has_echo(i);
    if (r.b.labels.instances.values[i]) {
      ++labelled;
      ASSERT_TRUE(r.b.echoes.has_echo(i));
    }
  }
  EXPECT_GT(labelled, 100u);
  EXPECT_GT(echo, 10 * labelled);  // the seabed's pixels are background
}

}  // namespace
}  // namespace sonar
