// The caster's request against what image formation and the ground truth
// read: for every preset, with each scheme, texture filter and with and
// without the ground truth, on the bundled example (a textured seabed with
// objects), each layer the request asks for changes the image or the ground
// truth when its values are spoilt (it is read), and each layer it leaves out
// changes nothing when cast and spoilt (it is not read).
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "acquisition/ray_caster.h"
#include "gltf/gltf_scene_loader.h"
#include "imaging/echo_record.h"
#include "imaging/image_formation.h"
#include "imaging/layer_needs.h"
#include "trajectory/pose_csv.h"

namespace sonar {
namespace {

const std::string kExample = std::string(SONAR_SOURCE_DIR) + "/examples/default";

// Wrong values in the layers of a request member, unlike both the cast ones
// and what a reader sees when the layer is absent (no normal, surface 0, no
// texture); filtered_reflectivity changes the values of reflectivity instead.
void spoil(bool LayerRequest::*layer, RayLayers& l) {
  if (layer == &LayerRequest::reflectivity)
    for (float& c : l.reflectivity) c *= 0.5f;
  if (layer == &LayerRequest::incidence)
    for (float& c : l.incidence) c *= 0.5f;
  if (layer == &LayerRequest::normal)
    for (Imath::V3f& n : l.normal) n = Imath::V3f(0.6f, 0.0f, 0.8f);
  if (layer == &LayerRequest::surface_id)
    for (std::uint32_t& id : l.surface_id) id = 1;
  if (layer == &LayerRequest::texture_footprint)
    for (Imath::V2f& uv : l.texcoord) uv += Imath::V2f(0.37f, 0.21f);
}

// The float image and ground truth of one frame, as FrameRenderer::render
// forms them, with `request`'s layers and `spoilt` spoilt after casting.
std::vector<std::uint8_t> form(const RayCaster& caster, std::size_t mesh_count, const SonarDescription& d,
                               const Pose& pose, const LayerRequest& request, bool ground_truth,
                               bool LayerRequest::*spoilt) {
  const RayPattern pattern = make_ray_pattern(d);
  RayLayers layers;
  caster.cast(pose, pattern, request, layers);
  if (spoilt) spoil(spoilt, layers);
  EchoRecorder echoes;
  EchoRecorder* recorder = ground_truth ? &echoes : nullptr;
  const ReflectivityMaps* maps = request.texture_footprint ? &caster.reflectivity_maps() : nullptr;
  IntensityImage image;
  if (d.elevation_scheme == ElevationScheme::Footprint && d.edge_subdivisions > 1) {
    EdgeRefinement refinement;
    refine_depth_jumps(
        pattern, layers, d, d.edge_subdivisions,
        [&](const RayPattern& r, RayLayers& l) {
          caster.cast(pose, r, request, l);
          if (spoilt) spoil(spoilt, l);
        },
        refinement);
    form_image(pattern, layers, d, refinement, image, maps, recorder);
  } else {
    form_image(pattern, layers, d, image, maps, recorder);
  }
  std::vector<std::uint8_t> bytes(image.values.size() * sizeof(float));
  std::memcpy(bytes.data(), image.values.data(), bytes.size());
  if (ground_truth) {
    std::vector<std::uint32_t> object_ids(mesh_count, 0);
    for (std::size_t i = 0; i < object_ids.size(); ++i) object_ids[i] = static_cast<std::uint32_t>(7 + i);
    PixelTruth truth;
    echoes.finish(pattern, layers, d, pose, object_ids, truth);
    auto append = [&](const auto& v) {
      const auto* p = reinterpret_cast<const std::uint8_t*>(v.data());
      bytes.insert(bytes.end(), p, p + v.size() * sizeof(v[0]));
    };
    append(truth.elevation);
    append(truth.elevation_spread);
    append(truth.point_world);
    append(truth.point_sonar);
    append(truth.object);
    append(truth.object_share);
    append(truth.shadow);
  }
  return bytes;
}

TEST(LayerRequest, AsksForWhatImageFormationAndTheGroundTruthRead) {
  const Scene scene = load_gltf_scene(kExample + "/scene.gltf").scene;
  const Trajectory trajectory = load_pose_csv(kExample + "/poses.csv");
  const std::vector<Pose> poses = {trajectory.poses.front(), trajectory.poses[trajectory.poses.size() / 2]};
  int read = 0, unread = 0;
  for (const std::string& preset : list_presets()) {
    for (const TextureFilter filter : {TextureFilter::Footprint, TextureFilter::Point}) {
      const SonarDescription base = resolve_sonar(preset);
      const RayCaster caster(scene, nullptr, EmbreeIsa::Auto, filter);
      for (const ElevationScheme scheme :
           {ElevationScheme::Paper, ElevationScheme::Stratified, ElevationScheme::Footprint}) {
        SonarDescription d = base;
        d.texture_filter = filter;
        d.elevation_scheme = scheme;
        // Small enough to run every combination, with a window that holds the
        // example's seabed and objects (2.7 to 6 m ahead).
        d.beams = std::min(d.beams, 24);
        d.beam_bearings_deg.clear();
        d.rays_per_beam = std::min(d.rays_per_beam, 48);
        d.range_bins = std::min(d.range_bins, 128);
        d.range_min_m = 0.5;
        d.range_max_m = 6.0;
        validate(d, preset);
        for (const bool truth : {false, true}) {
          const LayerRequest request = layer_request(layer_needs(d, caster.has_reflectivity_textures(), truth));
          const std::string where = preset + ", scheme " + std::to_string(static_cast<int>(scheme)) + ", filter " +
                                    std::to_string(static_cast<int>(filter)) + (truth ? ", ground truth" : "");
          auto image = [&](const Pose& pose, const LayerRequest& r, bool LayerRequest::*spoilt) {
            return form(caster, scene.meshes.size(), d, pose, r, truth, spoilt);
          };
          for (const RayLayerRule& rule : ray_layer_rules()) {
            // Over both frames (one may not exercise a layer: no object in view).
            bool changes = false;
            for (const Pose& pose : poses) {
              const std::vector<std::uint8_t> reference = image(pose, request, nullptr);
              if (rule.layer == &LayerRequest::filtered_reflectivity) {
                // A change of C, not a layer of its own: leaving it out changes the image.
                LayerRequest other = request;
                other.filtered_reflectivity = !request.filtered_reflectivity;
                if (request.filtered_reflectivity) changes = changes || image(pose, other, nullptr) != reference;
                continue;
              }
              LayerRequest with = request;
              with.*rule.layer = true;
              try {
                changes = changes || image(pose, with, rule.layer) != reference;
              } catch (const std::exception&) {
                changes = true;  // form_image refuses to run without a layer it reads
              }
            }
            if (rule.layer == &LayerRequest::filtered_reflectivity && !request.filtered_reflectivity) continue;
            if (request.*rule.layer) {
              ++read;
              EXPECT_TRUE(changes) << where << ": the request asks for a layer nothing reads (" << rule.when << ")";
            } else {
              ++unread;
              EXPECT_FALSE(changes) << where << ": a layer read but not asked for (" << rule.when << ")";
            }
          }
        }
      }
    }
  }
  EXPECT_GT(read, 100);
  EXPECT_GT(unread, 100);
}

}  // namespace
}  // namespace sonar
