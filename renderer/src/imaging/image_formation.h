#pragma once
// Image formation (paper II.B, eq. 2-3): per-ray layers -> M x Nb intensity.
#include <cstdint>
#include <functional>
#include <vector>

#include "acquisition/ray_layers.h"
#include "acquisition/ray_pattern.h"
#include "imaging/echo_record.h"
#include "imaging/layer_needs.h"  // layers_needed: what form_image reads
#include "scene/texture_filter.h"
#include "sonar/sonar_description.h"

namespace sonar {

// The reflectivity C of a hit is the red channel of its base colour in [0, 1]
// (paper II.A); the paper sums it into 8-bit images clamped at 255 (eq. 3,
// "e.g., 255") whose seabeds and objects show plainly, which a value in 0-1
// summed over a few rays per bin cannot give. C is therefore read on the
// 0-255 scale of the red channel it comes from: every intensity is
// gain * 255 * the sum of eq. 3 (or of its normalized quadrature).
constexpr double kReflectivityScale = 255.0;

// The materials' reflectivities, indexed as RayLayers::reflectivity_map.
using ReflectivityMaps = std::vector<ReflectivityMap>;

// Polar intensity image. Row 0 (top) is the farthest bin (m = M), row M-1 the
// nearest (m = 1); column 0 is the port-most beam.
struct IntensityImage {
  int rows = 0, cols = 0;       // M, Nb
  std::vector<float> values;    // rows * cols, unclamped, before noise
  float& at(int row, int col) { return values[static_cast<std::size_t>(row) * cols + col]; }
  float at(int row, int col) const { return values[static_cast<std::size_t>(row) * cols + col]; }
};

// Eq. 2: m = ceil((R - Rmin) / (Rmax - Rmin) * M), 1-based; 0 when R is
// outside (Rmin, Rmax] (the ray is dropped).
int range_bin(double range, double range_min, double range_max, int bins);
// range_bin for many rays of one window, bit for bit, at a fraction of its
// cost: the division becomes a product with M / (Rmax - Rmin), and only where
// that product lands within a hair (1e-9) of a whole number, at a bin edge
// where the two could round apart, is range_bin itself called.
class RangeBinner {
 public:
  explicit RangeBinner(const SonarDescription& d);
  int operator()(double range) const {
    if (!(range > min_) || !(range <= max_)) return 0;  // also NaN
    const double q = (range - min_) * scale_;          // in (0, M (1 + eps)]
    const int t = static_cast<int>(q);
    const double frac = q - t;
    if (frac < 1e-9 || frac > 1.0 - 1e-9) return range_bin(range, min_, max_, bins_);
    return t + 1 < bins_ ? t + 1 : bins_;
  }

 private:
  double min_, max_;
  int bins_;
  double scale_;
};

// Image row of bin m (1..M): M - m.
inline int bin_row(int m, int bins) { return bins - m; }

// Sums the rays into bins per the description's scheme and intensity mode
// (times gain and kReflectivityScale). Output is not clamped: clamping
// happens with noise. With `maps` and layers cast with texture_footprint,
// the footprint scheme takes a textured plane's reflectivity per range bin,
// as the texture's mean over the bin's footprint (the part of the interval
// between two rays that falls in the bin, by the column's azimuth width),
// instead of from the two rays. With `echoes`, every contribution to a
// pixel is also recorded there (begin() is called first); `layers` must
// then carry surface_id for the contributions to name their meshes.
void form_image(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                IntensityImage& out, const ReflectivityMaps* maps = nullptr, EchoRecorder* echoes = nullptr);

// Edge refinement for the footprint scheme. Footprint splatting is exact on
// planes and across creases; at a depth jump (an occluding edge, a shadow,
// a hit next to a miss) it can only halve the interval between the two rays,
// an error of the order of the ray spacing. Refinement locates the jump by
// bisection: a ray is cast at the middle of the interval, and of the two
// halves only those still holding a jump are halved again, down to 1 / 2^D
// of the interval for D = ceil(log2 subdivisions). The error is divided by
// at least `subdivisions` (the jump sits in a sub-interval that narrow), for
// D extra rays per jump where uniform sub-rays would take 2^D - 1: the
// halves that lie on one plane or meet at a crease are exact whole.
//   caster.cast(pose, pattern, request, layers);
//   refine_depth_jumps(pattern, layers, d, 64,
//                      [&](const RayPattern& r, RayLayers& l) { caster.cast(pose, r, request, l); }, refinement);
//   form_image(pattern, layers, d, refinement, image);
// A sub-ray of a refinement: ray `index` of the cast of bisection step `level`.
struct SubRay {
  std::uint32_t level = 0, index = 0;
};
struct EdgeRefinement {
  // The rays cast at one bisection step (one row: column j = ray j) and their layers.
  struct Level {
    RayPattern rays;
    RayLayers layers;
  };
  std::vector<std::uint32_t> intervals;  // per refined interval: its upper ray (row, col) of the pattern, row-major
  // Interval k's sub-rays from top to bottom: order[first[k]] .. order[first[k + 1] - 1].
  std::vector<std::uint32_t> first;
  std::vector<SubRay> order;
  std::vector<Level> levels;  // one per bisection step taken
  std::size_t sub_rays() const { return order.size(); }
};
// Casts `rays` into `layers` (with the LayerRequest the pattern was cast with).
using CastRays = std::function<void(const RayPattern& rays, RayLayers& layers)>;
// Fills `out` (no intervals unless d uses the footprint scheme and subdivisions > 1),
// calling `cast` once per bisection step.
void refine_depth_jumps(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                        int subdivisions, const CastRays& cast, EdgeRefinement& out);
void form_image(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                const EdgeRefinement& refinement, IntensityImage& out, const ReflectivityMaps* maps = nullptr,
                EchoRecorder* echoes = nullptr);

}  // namespace sonar
