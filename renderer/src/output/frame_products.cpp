#include "output/frame_products.h"

#include "imaging/layer_needs.h"

#include <cstdio>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace sonar {

namespace {

template <typename V>
ProductData of(const V& values) {
  if (values.empty()) return {};
  return {values.data(), values.size(), sizeof(values[0])};
}
template <typename F>
ProductData ray(const FrameLayers& f, F layer) {
  return f.rays ? of(layer(*f.rays)) : ProductData{};
}
template <typename F>
ProductData truth(const FrameLayers& f, F layer) {
  return f.truth ? of(layer(*f.truth)) : ProductData{};
}

constexpr auto R = ProductPart::Rays;
constexpr auto I = ProductPart::Image;
constexpr auto F = ProductType::Float;
constexpr auto U = ProductType::Uint;
constexpr auto B = ProductType::ByteFlag;

bool always(const FrameOutputs&) { return true; }
bool fan(const FrameOutputs& o) { return o.fan; }
bool labels(const FrameOutputs& o) { return o.labels; }
bool fan_labels(const FrameOutputs& o) { return o.labels && o.fan; }

}  // namespace

const std::vector<FrameFileRule>& frame_files() {
  using FF = FrameFile;
  static const std::vector<FrameFileRule> table = {
      {FF::Polar, "frame_", ".png", "", always,
       "the final 8-bit polar image (M × Nb), NNNNNN = the CSV's frame number"},
      {FF::Fan, "fan_", ".png", "`--fan`", fan,
       "the same frame as a Cartesian fan: sonar at the bottom centre, port on the left"},
      {FF::Layers, "layers_", ".exr", "`--exr`, `--ground-truth`", writes_layers,
       "part `rays` (Nr × Nb·azimuth samples, rows = elevation from the top, columns port to starboard) and part "
       "`image` (M × Nb, rows = range from the farthest bin, columns port to starboard), with the channels of the "
       "table below. Ids (`surface_id`, `object_id`) are 1 + the index of the glTF node that places the mesh — a "
       "node is what a scene names, and an instanced mesh is one object per node —, 0 for none; the same whatever "
       "meshes a run's frames can reach. ZIP. `oiiotool --info -v` lists them"},
      {FF::Instances, "instances_", ".png", "`--labels`", labels,
       "16-bit grey, the polar image's size and orientation: the labelled instance (1..K, manifest.json: "
       "`labels.instances`) each pixel belongs to, 0 for background (see Labels)"},
      {FF::Classes, "classes_", ".png", "`--labels`", labels,
       "16-bit grey: the category id (the class catalogue's) of that pixel's instance, 0 for background"},
      {FF::Shadows, "shadows_", ".png", "`--labels`", labels,
       "16-bit grey: the instance whose acoustic shadow the pixel is in, 0 elsewhere"},
      {FF::FanInstances, "fan_instances_", ".png", "`--labels --fan`", fan_labels,
       "the instance mask in the fan's geometry (each fan pixel takes its nearest polar pixel's value; 0 outside "
       "the fan)"},
      {FF::FanClasses, "fan_classes_", ".png", "`--labels --fan`", fan_labels, "the class mask in the fan's geometry"},
      {FF::FanShadows, "fan_shadows_", ".png", "`--labels --fan`", fan_labels,
       "the shadow mask in the fan's geometry"},
      {FF::Labels, "labels_", ".json", "`--labels`", labels,
       "the frame's labelled instances with pixels: id, glTF node and name, class, category id, and per geometry "
       "(`polar`, with `--fan` `fan`) the pixel count and the box `[x, y, w, h]` (COCO's convention)"},
  };
  return table;
}

const FrameFileRule& frame_file_rule(FrameFile file) {
  for (const FrameFileRule& r : frame_files())
    if (r.file == file) return r;
  throw std::logic_error("frame_file_rule: a FrameFile without a row");
}

std::string frame_file_name(FrameFile file, std::int64_t frame) {
  const FrameFileRule& r = frame_file_rule(file);
  char number[32];
  std::snprintf(number, sizeof number, "%06lld", static_cast<long long>(frame));
  return std::string(r.prefix) + number + r.extension;
}

std::vector<std::string> frame_file_names_of(std::int64_t frame, const FrameOutputs& outputs) {
  std::vector<std::string> names;
  for (const FrameFileRule& r : frame_files())
    if (r.written(outputs)) names.push_back(frame_file_name(r.file, frame));
  return names;
}

bool is_frame_file_name(const std::string& name) {
  static const std::regex pattern = [] {
    std::string alternatives;
    for (const FrameFileRule& r : frame_files())
      alternatives += (alternatives.empty() ? "" : "|") + std::string(r.prefix) + "-?[0-9]+\\" + r.extension;
    return std::regex(alternatives);
  }();
  return std::regex_match(name, pattern);
}

std::string frame_files_markdown() {
  std::ostringstream s;
  for (const FrameFileRule& r : frame_files())
    s << "| `" << r.prefix << "NNNNNN" << r.extension << "`" << (*r.options ? std::string(" (") + r.options + ")" : "")
      << " | " << r.description << " |\n";
  return s.str();
}

const std::vector<FrameProduct>& frame_products() {
  static const std::vector<FrameProduct> table = {
      {"range", R, F, 1, "m", "sonar to hit, 0 if no hit", nullptr, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.range; }); }},
      {"hit", R, B, 1, "", "1 where the ray hit, else 0", nullptr, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.hit; }); }},
      {"reflectivity", R, F, 1, "", "C in [0, 1], the red of the hit's base colour", &LayerRequest::reflectivity, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.reflectivity; }); }},
      {"incidence", R, F, 1, "", "L, the absolute cosine between the ray and the shading normal", &LayerRequest::incidence, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.incidence; }); }},
      {"normal", R, F, 3, "", "unit geometric normal in the sonar frame (x forward, y port, z up), facing the sonar",
       &LayerRequest::normal, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.normal; }); }},
      {"surface_id", R, U, 1, "",
       "the object hit: 1 + its glTF node index (manifest.json: surface_ids), 0 if none", &LayerRequest::surface_id, false,
       [](const FrameLayers& f) { return ray(f, [](const RayLayers& r) -> auto& { return r.surface_id; }); }},
      {"intensity", I, F, 1, "", "summed echo before noise, unclamped", nullptr, false,
       [](const FrameLayers& f) { return f.intensity ? of(f.intensity->values) : ProductData{}; }},
      {"final", I, F, 1, "", "after noise, clamped to [0, max_intensity]", nullptr, false,
       [](const FrameLayers& f) { return f.final_image ? of(f.final_image->values) : ProductData{}; }},
      {"elevation", I, F, 1, "rad", "echo-weighted mean elevation of the pixel's echo (up positive), 0 without echo",
       nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.elevation; }); }},
      {"elevation_spread", I, F, 1, "rad",
       "echo-weighted standard deviation of that elevation: the ambiguity the pixel hides", nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.elevation_spread; }); }},
      {"point_world", I, F, 3, "m", "echo-weighted mean point of the echo in the world frame", nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.point_world; }); }},
      {"point_sonar", I, F, 3, "m", "the same point in the sonar frame (x forward, y port, z up)", nullptr,
       true, [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.point_sonar; }); }},
      {"object_id", I, U, 1, "",
       "the object contributing most to the pixel: 1 + its glTF node index (manifest.json: surface_ids), 0 "
       "without echo",
       nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.object; }); }},
      {"object_share", I, F, 1, "", "that object's share of the pixel's echo, in (0, 1]", nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.object_share; }); }},
      {"shadow", I, B, 1, "",
       "1: acoustic shadow (no echo, behind the first hit of some ray of the beam), 0: echo or water before any hit",
       nullptr, true,
       [](const FrameLayers& f) { return truth(f, [](const PixelTruth& t) -> auto& { return t.shadow; }); }},
  };
  return table;
}

std::vector<std::string> channel_names(const FrameProduct& p) {
  if (p.components == 1) return {p.name};
  return {std::string(p.name) + ".X", std::string(p.name) + ".Y", std::string(p.name) + ".Z"};
}

std::string frame_products_markdown() {
  std::ostringstream s;
  s << "| part | channel | type | unit | written | what |\n| --- | --- | --- | --- | --- | --- |\n";
  for (const FrameProduct& p : frame_products()) {
    std::string names;
    for (const std::string& n : channel_names(p)) names += (names.empty() ? "`" : ", `") + n + "`";
    const char* type = p.type == ProductType::Uint ? "uint32" : "float32";
    const char* when = p.part == ProductPart::Image ? (p.ground_truth ? "`--ground-truth`" : "always")
                       : p.request               ? ray_layer_rule(p.request).when
                                                 : "always";
    s << "| " << (p.part == ProductPart::Rays ? "rays" : "image") << " | " << names << " | " << type << " | "
      << (*p.unit ? p.unit : "—") << " | " << when << " | " << p.description << " |\n";
  }
  return s.str();
}

}  // namespace sonar
