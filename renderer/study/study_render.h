#pragma once
// One frame of the error study as the renderer makes it (Embree casting,
// edge refinement, image formation), timed on the calling thread, and the
// error of an image against a reference. Shared by the parts of sonar-study.
#include <time.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "acquisition/ray_caster.h"
#include "imaging/image_formation.h"
#include "sonar/sonar_description.h"
#include "trajectory/pose.h"

namespace sonar::study {

struct Config {
  ElevationScheme scheme;
  int azimuth_samples;
  int rays_per_beam;
  int edge_subdivisions = 0;  // footprint only: sub-rays per depth jump (0 = none)
};

inline std::string scheme_name(const Config& c) {
  switch (c.scheme) {
    case ElevationScheme::Paper: return "paper";
    case ElevationScheme::Stratified: return "stratified";
    case ElevationScheme::Footprint:
      return c.edge_subdivisions > 1 ? "footprint+edges" + std::to_string(c.edge_subdivisions) : "footprint";
  }
  return "?";
}

// The DIDSON 300 geometry of the study, normalized intensity, gain 1.
inline SonarDescription didson300(const Config& c) {
  SonarDescription d;
  d.name = "DIDSON 300";
  d.azimuth_aperture_deg = 29.0;
  d.elevation_aperture_deg = 14.0;
  d.beams = 96;
  d.range_bins = 512;
  d.range_min_m = 0.0;
  d.range_max_m = 5.0;
  d.intensity_mode = IntensityMode::Normalized;
  d.gain = 1.0;
  d.elevation_scheme = c.scheme;
  d.azimuth_samples = c.azimuth_samples;
  d.rays_per_beam = c.rays_per_beam;
  d.edge_subdivisions = std::max(1, c.edge_subdivisions);
  return d;
}

struct Error {
  double rel_l2, worst;  // ||I - ref|| / ||ref||, max |I - ref| / max ref
};

template <typename Image>
Error compare(const Image& image, const std::vector<double>& ref) {
  double num = 0.0, den = 0.0, worst = 0.0, peak = 0.0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const double e = image[i] - ref[i];
    num += e * e;
    den += ref[i] * ref[i];
    worst = std::max(worst, std::abs(e));
    peak = std::max(peak, std::abs(ref[i]));
  }
  return {std::sqrt(num / den), worst / peak};
}

struct Timing {
  double frame_ms, cast_ms, form_ms;
  std::size_t rays;  // cast per frame, edge refinement included
};

// CPU time of the calling thread: with one TBB thread all the work runs on
// it, and time stolen by other processes on a shared machine is not counted.
inline double thread_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

// Working memory of one configuration, reused across repetitions.
struct Frame {
  RayLayers layers;
  EdgeRefinement refinement;
  IntensityImage image;
};

// The layers a frame of `d` asks of `caster`, as FrameRenderer asks them:
// with the Footprint texture filter over a textured scene (the caster built
// with that filter), where each hit is in its texture, for the footprint
// scheme to filter per range bin, or each ray's lookup filtered over the
// ray's own footprint (the other schemes).

// One frame as the renderer makes it: cast, (refine the depth jumps), form.
// Edge refinement follows the description (edge_subdivisions > 1).
inline Timing render_once(const RayCaster& caster, const Pose& pose, const SonarDescription& d, const RayPattern& p,
                          Frame& f) {
  const LayerRequest request = layers_needed(d, caster.has_reflectivity_textures());
  const ReflectivityMaps* maps = request.texture_footprint ? &caster.reflectivity_maps() : nullptr;
  const double t0 = thread_ms();
  caster.cast(pose, p, request, f.layers);
  double t1 = thread_ms(), refine_cast = 0.0;
  if (d.elevation_scheme == ElevationScheme::Footprint && d.edge_subdivisions > 1) {
    refine_depth_jumps(
        p, f.layers, d, d.edge_subdivisions,
        [&](const RayPattern& r, RayLayers& l) {
          const double s0 = thread_ms();
          caster.cast(pose, r, request, l);
          refine_cast += thread_ms() - s0;
        },
        f.refinement);
    form_image(p, f.layers, d, f.refinement, f.image, maps);
  } else {
    f.refinement = EdgeRefinement{};
    form_image(p, f.layers, d, f.image, maps);
  }
  const double t2 = thread_ms();
  return {t2 - t0, t1 - t0 + refine_cast, t2 - t1 - refine_cast, p.size() + f.refinement.sub_rays()};
}

// The minimum over repetitions (at least 3, at least min_seconds in all) is
// the figure least disturbed by other work.
inline Timing render(const RayCaster& caster, const Pose& pose, const SonarDescription& d, const RayPattern& p,
                     Frame& f, double min_seconds) {
  Timing best{1e300, 1e300, 1e300, 0};
  double spent = 0.0;
  for (int rep = 0; rep < 3 || spent < min_seconds; ++rep) {
    const Timing t = render_once(caster, pose, d, p, f);
    best.cast_ms = std::min(best.cast_ms, t.cast_ms);
    best.form_ms = std::min(best.form_ms, t.form_ms);
    best.frame_ms = std::min(best.frame_ms, t.frame_ms);
    best.rays = t.rays;
    spent += t.frame_ms / 1000.0;
  }
  return best;
}

// One untimed frame's intensity image, in double.
inline std::vector<double> render_image(const RayCaster& caster, const Pose& pose, const SonarDescription& d) {
  const RayPattern p = make_ray_pattern(d);
  Frame f;
  render_once(caster, pose, d, p, f);
  return {f.image.values.begin(), f.image.values.end()};
}

}  // namespace sonar::study
