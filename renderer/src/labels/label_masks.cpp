#include "labels/label_masks.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

namespace sonar {

namespace {

void size_mask(LabelMask& m, int width, int height) {
  m.width = width;
  m.height = height;
  m.values.resize(static_cast<std::size_t>(width) * height);
}

}  // namespace

void label_polar(const EchoRecorder& echoes, const RayPattern& pattern, const RayLayers& layers,
                 const SonarDescription& d, const LabelTable& table, LabelMasks& out) {
  const int rows = d.range_bins, beams = d.beams;
  const std::size_t n = static_cast<std::size_t>(rows) * beams;
  for (LabelMask* m : {&out.instances, &out.classes, &out.shadows}) size_mask(*m, beams, rows);
  echoes.dominant_groups(table.instance_of_mesh, 0.5, out.instances.values.data());
  for (std::size_t i = 0; i < n; ++i) out.classes.values[i] = table.category_of_instance[out.instances.values[i]];

  // Shadows: each gap behind a hit, over the bins whose near edge lies in it
  // (bin m = rows - row, near edge Rmin + (m - 1) dR, as the ground truth's flag).
  std::fill(out.shadows.values.begin(), out.shadows.values.end(), std::uint16_t{0});
  out.shadow_near.assign(n, -std::numeric_limits<float>::infinity());
  out.echo.resize(n);
  for (std::size_t i = 0; i < n; ++i) out.echo[i] = echoes.has_echo(i);
  const double bin = (d.range_max_m - d.range_min_m) / rows;
  const int columns = pattern.columns();
  const auto instance_of = [&](std::size_t ray) -> std::uint16_t {
    const std::uint32_t mesh = layers.surface_id[ray];
    return mesh < table.instance_of_mesh.size() ? table.instance_of_mesh[mesh] : 0;
  };
  const double per_metre = 1.0 / bin;
  const auto gap = [&](int beam, float a, double b, std::uint16_t instance) {
    // From one bin early (the loop decides by the near edges themselves).
    const int first = std::max(0, static_cast<int>((a - d.range_min_m) * per_metre) - 1);
    for (int m = first; m < rows; ++m) {
      const double near_edge = d.range_min_m + m * bin;
      if (near_edge >= b) break;
      if (near_edge < a) continue;
      const std::size_t i = static_cast<std::size_t>(rows - 1 - m) * beams + beam;
      if (out.echo[i]) continue;
      float& near = out.shadow_near[i];
      std::uint16_t& value = out.shadows.values[i];
      if (a > near || (a == near && instance < value)) near = a, value = instance;
    }
  };
  // Of the gaps that run to infinity only each beam's nearest-to-the-pixels
  // one can win (the largest a, on a tie the smaller id): one sweep a beam.
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<std::pair<float, std::uint16_t>> open(static_cast<std::size_t>(beams),
                                                    {-std::numeric_limits<float>::infinity(), 0});
  for (int col = 0; col < columns; ++col) {
    const int beam = col / pattern.azimuth_samples;
    for (int row = 0; row < pattern.rows; ++row) {
      const std::size_t i = static_cast<std::size_t>(row) * columns + col;
      if (!layers.hit[i]) continue;
      const float a = layers.range[i];
      const std::uint16_t instance = instance_of(i);
      for (const int neighbour : {row - 1, row + 1}) {
        const bool inside = neighbour >= 0 && neighbour < pattern.rows;
        const std::size_t j = inside ? static_cast<std::size_t>(neighbour) * columns + col : 0;
        if (inside && layers.hit[j]) {
          if (layers.range[j] > a) gap(beam, a, layers.range[j], instance);
          continue;
        }
        auto& [near, id] = open[static_cast<std::size_t>(beam)];
        if (a > near || (a == near && instance < id)) near = a, id = instance;
      }
    }
  }
  for (int beam = 0; beam < beams; ++beam) {
    const auto [a, instance] = open[static_cast<std::size_t>(beam)];
    if (a > -inf) gap(beam, a, inf, instance);
  }
}

void label_fan(const FanMapping& fan, const std::vector<FanMapping::NearestPixel>& nearest, LabelMasks& masks) {
  for (LabelMask* m : {&masks.fan_instances, &masks.fan_classes, &masks.fan_shadows}) {
    size_mask(*m, fan.width(), fan.height());
    std::fill(m->values.begin(), m->values.end(), std::uint16_t{0});
  }
  const std::uint16_t *pi = masks.instances.values.data(), *pc = masks.classes.values.data(),
                      *ps = masks.shadows.values.data();
  std::uint16_t *fi = masks.fan_instances.values.data(), *fc = masks.fan_classes.values.data(),
                *fs = masks.fan_shadows.values.data();
  for (const FanMapping::NearestPixel& n : nearest) {
    fi[n.fan] = pi[n.polar];
    fc[n.fan] = pc[n.polar];
    fs[n.fan] = ps[n.polar];
  }
}

std::vector<MaskBox> mask_boxes(const LabelMask& mask, std::size_t instances) {
  std::vector<MaskBox> boxes(instances + 1);
  for (int y = 0; y < mask.height; ++y) {
    const std::uint16_t* row = mask.values.data() + static_cast<std::size_t>(y) * mask.width;
    for (int x = 0; x < mask.width; ++x) {
      if (row[x] == 0 || row[x] > instances) continue;
      MaskBox& b = boxes[row[x]];
      if (b.pixels++ == 0) {
        b.x0 = b.x1 = x;
        b.y0 = b.y1 = y;
      } else {
        b.x0 = std::min(b.x0, x);
        b.x1 = std::max(b.x1, x);
        b.y1 = y;  // rows come in order
      }
    }
  }
  return boxes;
}

std::string labels_json(std::int64_t frame, const LabelTable& table, const std::vector<MaskBox>& polar,
                        const std::vector<MaskBox>* fan) {
  const auto geometry = [](const MaskBox& b) {
    return nlohmann::json{{"pixels", b.pixels},
                          {"bbox", b.pixels ? nlohmann::json{b.x0, b.y0, b.width(), b.height()} : nlohmann::json()}};
  };
  // One instance a line.
  std::string text = "{\"frame\": " + std::to_string(frame) + ", \"instances\": [";
  const char* separator = "\n";
  for (const LabelledInstance& i : table.instances) {
    if (polar[i.id].pixels == 0) continue;
    nlohmann::json e = {{"id", i.id},
                        {"node", i.node},
                        {"name", i.name},
                        {"class", i.class_name},
                        {"category_id", i.category_id},
                        {"polar", geometry(polar[i.id])}};
    if (fan) e["fan"] = geometry((*fan)[i.id]);
    text += separator + e.dump();
    separator = ",\n";
  }
  return text + (*separator == ',' ? "\n]}\n" : "]}\n");
}

}  // namespace sonar
