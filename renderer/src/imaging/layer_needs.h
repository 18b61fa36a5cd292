#pragma once
// Which ray layers a run asks the caster for, declared once: for each layer
// of LayerRequest, the runs that read it (image formation's scheme and
// texture filter, the per-pixel ground truth). The caster's request
// (layer_request), the layer file's ray channels and the README's "written"
// column (output/frame_products) come from this table. The layer file adds
// nothing of its own: it carries the layers the run cast.
#include <vector>

#include "acquisition/ray_layers.h"
#include "sonar/sonar_description.h"

namespace sonar {

// What a run is, as far as its ray layers go.
struct LayerNeeds {
  ElevationScheme scheme = ElevationScheme::Paper;
  // The cast scene has textured reflectivities (RayCaster::has_reflectivity_textures)
  // and the description filters textures over footprints (TextureFilter::Footprint).
  bool texture_filter = false;
  bool ground_truth = false;  // the per-pixel ground truth is written (--ground-truth)
  bool labels = false;        // the labels are written (--labels)
};
LayerNeeds layer_needs(const SonarDescription& d, bool textured_scene, bool ground_truth = false, bool labels = false);

struct RayLayerRule {
  bool LayerRequest::*layer;
  const char* when;  // the runs that cast it, in the README's words
  bool (*needed)(const LayerNeeds& run);
};
const std::vector<RayLayerRule>& ray_layer_rules();
// The rule of one layer (every LayerRequest member has one).
const RayLayerRule& ray_layer_rule(bool LayerRequest::*layer);

// The request of a run: every layer whose rule says the run needs it.
LayerRequest layer_request(const LayerNeeds& run);

// Image formation's own request (no ground truth). `textured_scene`: the
// cast scene has textured reflectivities (RayCaster::has_reflectivity_textures);
// with the Footprint texture filter the footprint scheme then asks for the
// texture layers it filters per bin, the paper and stratified schemes for
// rays filtered over their footprints.
inline LayerRequest layers_needed(const SonarDescription& d, bool textured_scene = false) {
  return layer_request(layer_needs(d, textured_scene));
}

}  // namespace sonar
