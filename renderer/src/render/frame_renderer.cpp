#include "render/frame_renderer.h"

#include <stdexcept>

#include "common/atomic_file.h"

namespace sonar {

FrameFileNames frame_file_names(std::int64_t frame, const FrameOutputs& outputs) {
  const auto name = [&](FrameFile f) {
    return frame_file_rule(f).written(outputs) ? frame_file_name(f, frame) : std::string();
  };
  return {name(FrameFile::Polar), name(FrameFile::Fan), name(FrameFile::Layers)};
}

FrameRenderer::FrameRenderer(const Scene& scene, const SonarDescription& sonar, const FrameOutputs& outputs,
                             const std::vector<const Pose*>* poses, EmbreeIsa isa, const LabelTable* labels)
    : sonar_(sonar),
      outputs_(outputs),
      pattern_(make_ray_pattern(sonar)),
      cast_meshes_(poses && pattern_.range_limit_m > 0.0f
                       ? meshes_within_reach(scene, *poses, pattern_.range_limit_m)
                       : std::vector<char>{}),
      caster_(scene, cast_meshes_.empty() ? nullptr : &cast_meshes_, isa, sonar.texture_filter),
      request_(sonar::layer_request(
          layer_needs(sonar, caster_.has_reflectivity_textures(), outputs.ground_truth, outputs.labels))),
      refine_edges_(sonar.elevation_scheme == ElevationScheme::Footprint && sonar.edge_subdivisions > 1),
      image_writer_(make_png_writer(outputs.png_compression)),
      layer_writer_(writes_layers(outputs) ? make_exr_writer() : nullptr),
      speckle_(sonar.noise.model == NoiseModel::Speckle ? std::make_unique<SpeckleModel>(sonar) : nullptr),
      // The speckle model applies the TVG itself, after its receiver noise.
      row_gains_(speckle_ ? row_losses(sonar) : row_gains(sonar)),
      azimuth_(speckle_ || sonar.azimuth_pattern == AzimuthPattern::None ? std::nullopt
                                                                           : std::make_optional<AzimuthKernel>(sonar)) {
  if (writes_layers(outputs_))
    for (const Mesh& m : scene.meshes) object_ids_.push_back(surface_id_of(m));
  if (outputs_.fan)
    fan_ = std::make_unique<FanMapping>(sonar_.range_bins, sonar_.beams, sonar_, fan_rows(outputs_, sonar_.range_bins));
  if (outputs_.labels) {
    if (!labels) throw std::logic_error("FrameRenderer: labels asked for without a label table");
    labels_ = labels;
    if (fan_) fan_nearest_ = fan_->nearest_pixels();
  }
}

void FrameRenderer::render(const Pose& pose, FrameBuffers& b) const {
  EchoRecorder* echoes = records_echoes(outputs_) ? &b.echoes : nullptr;
  // The labels alone need each pixel's echo weight and that of the labelled
  // instances' meshes, not the ground truth's moments.
  b.echoes.set_objects_only(!outputs_.ground_truth, labels_ ? &labels_->instance_of_mesh : nullptr);
  caster_.cast(pose, pattern_, request_, b.rays);
  if (refine_edges_) {
    // Footprint splatting is exact on planes; only the elevation intervals
    // across depth jumps are cast again, finer.
    refine_depth_jumps(
        pattern_, b.rays, sonar_, sonar_.edge_subdivisions,
        [&](const RayPattern& rays, RayLayers& layers) { caster_.cast(pose, rays, request_, layers); },
        b.refinement);
    form_image(pattern_, b.rays, sonar_, b.refinement, b.intensity, maps(), echoes);
  } else {
    form_image(pattern_, b.rays, sonar_, b.intensity, maps(), echoes);
  }
  // The beams' azimuth pattern (none by default) and the propagation loss
  // (and TVG; none by default): per row across the beams, and per row.
  const bool paper_noise = sonar_.noise.model == NoiseModel::Paper && azimuth_;
  if (azimuth_) azimuth_->apply(b.intensity, b.azimuth_row, paper_noise ? &b.no_echo : nullptr);
  apply_row_gains(row_gains_, b.intensity);
  if (outputs_.ground_truth) b.echoes.finish(pattern_, b.rays, sonar_, pose, object_ids_, b.truth);
  if (labels_) {
    label_polar(b.echoes, pattern_, b.rays, sonar_, *labels_, b.labels);
    if (fan_) label_fan(*fan_, fan_nearest_, b.labels);
  }
  if (speckle_)
    speckle_->apply(b.intensity, pattern_, b.rays, pose, b.final_image, b.speckle);
  else
    apply_noise(b.intensity, sonar_, pose.frame, b.final_image, paper_noise ? &b.no_echo : nullptr);
  // Image formation told surfaces apart by scene mesh; the layer file names
  // the object (glTF node) each ray hit.
  if (layer_writer_)
    for (std::size_t i = 0; i < b.rays.surface_id.size(); ++i)
      b.rays.surface_id[i] = b.rays.hit[i] ? object_ids_[b.rays.surface_id[i]] : 0u;
  b.polar.width = b.final_image.cols;
  b.polar.height = b.final_image.rows;
  b.polar.pixels.assign(b.final_image.pixels.begin(), b.final_image.pixels.end());
}

void FrameRenderer::write(const Pose& pose, const FrameBuffers& b, const std::filesystem::path& dir) const {
  const FrameFileNames names = frame_file_names(pose.frame, outputs_);
  image_writer_->write(dir / names.polar, b.polar);
  if (fan_) image_writer_->write(dir / names.fan, fan_->apply(b.final_image.pixels));
  if (layer_writer_) {
    FrameLayers layers;
    layers.rays = &b.rays;
    layers.intensity = &b.intensity;
    layers.final_image = &b.final_image;
    if (outputs_.ground_truth) layers.truth = &b.truth;
    layer_writer_->write(dir / names.layers, layers);
  }
  if (labels_) {
    const LabelMasks& m = b.labels;
    const auto mask = [&](FrameFile f, const LabelMask& l) {
      image_writer_->write(dir / frame_file_name(f, pose.frame), Gray16View{l.width, l.height, l.values.data()});
    };
    mask(FrameFile::Instances, m.instances);
    mask(FrameFile::Classes, m.classes);
    mask(FrameFile::Shadows, m.shadows);
    if (fan_) {
      mask(FrameFile::FanInstances, m.fan_instances);
      mask(FrameFile::FanClasses, m.fan_classes);
      mask(FrameFile::FanShadows, m.fan_shadows);
    }
    const std::size_t k = labels_->instances.size();
    const std::vector<MaskBox> polar = mask_boxes(m.instances, k);
    const std::vector<MaskBox> fan = fan_ ? mask_boxes(m.fan_instances, k) : std::vector<MaskBox>{};
    write_file_atomically(dir / frame_file_name(FrameFile::Labels, pose.frame),
                          labels_json(pose.frame, *labels_, polar, fan_ ? &fan : nullptr));
  }
}

}  // namespace sonar
