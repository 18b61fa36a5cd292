#pragma once
// One frame, start to finish: cast the rays from a pose, form the image, add
// noise, and hand the products to the writers.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/ray_caster.h"
#include "acquisition/ray_pattern.h"
#include "imaging/image_formation.h"
#include "imaging/noise.h"
#include "imaging/propagation.h"
#include "imaging/azimuth_pattern.h"
#include "imaging/speckle.h"
#include "labels/label_masks.h"
#include "output/frame_products.h"
#include "output/image_writer.h"
#include "scene/scene.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar {

// Per-thread working memory, reused from frame to frame.
struct FrameBuffers {
  RayLayers rays;  // when layers are written, render() leaves in surface_id the object ids (surface_id_of)
  EdgeRefinement refinement;  // footprint scheme with edge_subdivisions > 1
  IntensityImage intensity;
  FinalImage final_image;
  SpeckleBuffers speckle;  // noise.model = speckle only
  std::vector<float> azimuth_row;  // an azimuth pattern without the speckle model only: one image row
  std::vector<std::uint8_t> no_echo;  // the same: pixels without an echo of their own column
  EchoRecorder echoes;     // outputs.ground_truth or outputs.labels only (else left empty)
  PixelTruth truth;        // outputs.ground_truth only
  LabelMasks labels;       // outputs.labels only
  GrayImage polar;  // the 8-bit image handed to the writer
};

// The names of a frame's image and layer files, relative to the output
// folder (output/frame_products.h: frame_files()).
struct FrameFileNames {
  std::string polar, fan, layers;  // empty when not written
};
FrameFileNames frame_file_names(std::int64_t frame, const FrameOutputs& outputs);

class FrameRenderer {
 public:
  // The scene must outlive the renderer. With `poses`, meshes that no ray
  // cast from any of them can reach are left out of the ray caster. `isa`
  // caps Embree's instruction set (see EmbreeIsa).
  // `labels`: the scene's label table (labels/label_table.h), needed with
  // outputs.labels and outliving the renderer.
  FrameRenderer(const Scene& scene, const SonarDescription& sonar, const FrameOutputs& outputs,
                const std::vector<const Pose*>* poses = nullptr, EmbreeIsa isa = EmbreeIsa::Auto,
                const LabelTable* labels = nullptr);

  // Casting, image formation and noise: fills `buffers`, writes nothing.
  void render(const Pose& pose, FrameBuffers& buffers) const;
  // Writes the frame's files into `dir` (atomically).
  void write(const Pose& pose, const FrameBuffers& buffers, const std::filesystem::path& dir) const;

  const SonarDescription& sonar() const { return sonar_; }
  const RayPattern& pattern() const { return pattern_; }
  const RayCaster& caster() const { return caster_; }
  const FrameOutputs& outputs() const { return outputs_; }
  const LayerRequest& layer_request() const { return request_; }
  // The reflectivity maps image formation filters textures with (null when
  // the layers carry no texture coordinates).
  const ReflectivityMaps* maps() const {
    return request_.texture_footprint ? &caster_.reflectivity_maps() : nullptr;
  }

 private:
  SonarDescription sonar_;
  FrameOutputs outputs_;
  RayPattern pattern_;
  std::vector<char> cast_meshes_;  // empty: every mesh
  std::vector<std::uint32_t> object_ids_;  // per scene mesh: the id the layer file gives its object (surface_id_of)
  RayCaster caster_;
  LayerRequest request_;  // after caster_: it depends on the cast scene's textures
  bool refine_edges_;
  std::unique_ptr<GrayImageWriter> image_writer_;
  std::unique_ptr<LayerWriter> layer_writer_;  // null unless layers are written
  std::unique_ptr<FanMapping> fan_;             // null unless fans are drawn
  const LabelTable* labels_ = nullptr;          // null unless labels are written
  std::vector<FanMapping::NearestPixel> fan_nearest_;  // labels with fans only
  std::unique_ptr<SpeckleModel> speckle_;       // null unless noise.model = speckle
  std::vector<float> row_gains_;  // per image row: propagation loss (and TVG without speckle); empty: none
  // The beams' azimuth pattern on the intensity (none without a pattern, or
  // when the speckle model applies it to its complex field).
  std::optional<AzimuthKernel> azimuth_;
};

}  // namespace sonar
