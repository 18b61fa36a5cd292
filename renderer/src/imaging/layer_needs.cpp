#include "imaging/layer_needs.h"

#include <stdexcept>

namespace sonar {

LayerNeeds layer_needs(const SonarDescription& d, bool textured_scene, bool ground_truth, bool labels) {
  LayerNeeds run;
  run.scheme = d.elevation_scheme;
  run.texture_filter = textured_scene && d.texture_filter == TextureFilter::Footprint;
  run.ground_truth = ground_truth;
  run.labels = labels;
  return run;
}

namespace {

bool footprint(const LayerNeeds& run) { return run.scheme == ElevationScheme::Footprint; }

}  // namespace

const std::vector<RayLayerRule>& ray_layer_rules() {
  static const std::vector<RayLayerRule> rules = {
      // Every scheme sums C * L (eq. 3).
      {&LayerRequest::reflectivity, "always", [](const LayerNeeds&) { return true; }},
      {&LayerRequest::incidence, "always", [](const LayerNeeds&) { return true; }},
      // Footprint splatting spreads an interval over the plane of its rays.
      {&LayerRequest::normal, "`footprint` scheme", footprint},
      // Footprint splatting keeps two surfaces apart; the ground truth names the objects of the echo; the
      // labels name the object casting a shadow.
      {&LayerRequest::surface_id, "`footprint` scheme, or `--ground-truth`, or `--labels`",
       [](const LayerNeeds& run) { return footprint(run) || run.ground_truth || run.labels; }},
      // The footprint scheme filters textures per range bin, the others per ray.
      {&LayerRequest::texture_footprint, "`footprint` scheme and texture filter, on a textured scene",
       [](const LayerNeeds& run) { return footprint(run) && run.texture_filter; }},
      {&LayerRequest::filtered_reflectivity, "`paper` or `stratified` scheme, `footprint` texture filter, on a textured scene",
       [](const LayerNeeds& run) { return !footprint(run) && run.texture_filter; }},
  };
  return rules;
}

const RayLayerRule& ray_layer_rule(bool LayerRequest::*layer) {
  for (const RayLayerRule& r : ray_layer_rules())
    if (r.layer == layer) return r;
  throw std::logic_error("ray_layer_rule: a LayerRequest member without a rule");
}

LayerRequest layer_request(const LayerNeeds& run) {
  LayerRequest request;
  for (const RayLayerRule& r : ray_layer_rules()) request.*r.layer = r.needed(run);
  return request;
}

}  // namespace sonar
