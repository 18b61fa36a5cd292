#pragma once
// A frame's labels (--labels): the instance, class and shadow masks of the
// polar image, their views in the fan's geometry, and each instance's pixel
// count and box.
//
// Pixel rule: a polar pixel belongs to instance i when it holds an echo
// (image formation deposited some of its intensity, before the azimuth
// pattern, gains and noise) and the meshes of instance i (its node and the
// descendants that inherit its class) give at least half of that echo.
//
// Shadow rule: a pixel without echo is in instance i's shadow when, along its
// beam, the nearest depth jump in front of it is on instance i. Exactly: for
// each ray of the beam that hits something at range a, and each of its two
// neighbours in elevation (same column; beyond the beam's top and bottom
// rows, a ray that hits nothing) that hits farther, at b > a, or nothing (b =
// infinity), the interval [a, b) is a gap behind the ray's surface. A pixel
// without echo whose range bin's near edge lies in some gap is shadow (these
// are the pixels of the ground truth's `shadow` flag); its value is the
// instance of the gap's near surface (0 for background) of the gap whose near
// range a is the largest (the occluder nearest to the pixel), on a tie the
// smaller instance id.
#include <cstdint>
#include <string>
#include <vector>

#include "acquisition/ray_layers.h"
#include "acquisition/ray_pattern.h"
#include "imaging/echo_record.h"
#include "imaging/fan_image.h"
#include "labels/label_table.h"
#include "sonar/sonar_description.h"

namespace sonar {

// A 16-bit mask, row-major, row 0 at the top (the images' orientation).
struct LabelMask {
  int width = 0, height = 0;
  std::vector<std::uint16_t> values;
};

struct LabelMasks {
  LabelMask instances, classes, shadows;              // polar: range bins x beams
  LabelMask fan_instances, fan_classes, fan_shadows;  // with a fan only
  // Working memory, per polar pixel: whether it holds an echo, the near range of its chosen gap.
  std::vector<std::uint8_t> echo;
  std::vector<float> shadow_near;
};

// The polar masks of a recorded frame. `layers.surface_id` holds each hit's
// scene mesh (image formation's, before the layer file renames them).
void label_polar(const EchoRecorder& echoes, const RayPattern& pattern, const RayLayers& layers,
                 const SonarDescription& d, const LabelTable& table, LabelMasks& out);
// The fan masks, from the polar ones: `nearest` is fan.nearest_pixels().
void label_fan(const FanMapping& fan, const std::vector<FanMapping::NearestPixel>& nearest, LabelMasks& masks);

// One instance's pixels in a mask: count and box, COCO's [x, y, w, h] (x the
// first column, y the first row, inclusive extents + 1).
struct MaskBox {
  std::uint64_t pixels = 0;
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  // inclusive
  int width() const { return x1 - x0 + 1; }
  int height() const { return y1 - y0 + 1; }
};
// Per instance id 0..instances (index 0, the background, left empty).
std::vector<MaskBox> mask_boxes(const LabelMask& mask, std::size_t instances);

// labels_NNNNNN.json: {"frame": f, "instances": [{"id", "node", "name", "class", "category_id",
// "polar": {"pixels", "bbox"}, "fan": {...}}]}, the instances with a pixel in the polar mask; "fan" (with a
// fan) has "bbox": null when the instance has no fan pixel.
std::string labels_json(std::int64_t frame, const LabelTable& table, const std::vector<MaskBox>& polar,
                        const std::vector<MaskBox>* fan);

}  // namespace sonar
