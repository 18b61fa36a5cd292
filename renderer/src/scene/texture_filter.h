#pragma once
// Area-filtered texture lookups: the mean of a texture's red channel over a
// footprint, the patch of surface that one range bin of one beam (or one
// ray) stands for. A point lookup at one position per ray ties the texture
// seen to the rays, which move with the sonar; the mean over the footprint
// is what the sonar's resolution cell integrates, and follows the seabed.
//
// A footprint is a parallelogram in texture space, centre c and full edge
// vectors a (along range) and b (across the beam):
//   {c + s a + t b : s, t in [-1/2, 1/2]}.
// Its mean is taken in one of two ways, by the footprint's size in texels:
// - Small footprints (the shorter edge at most 2 texels, the longer at most
//   kMaxSamples: textures at the sonar's scale, textures/README.md): the
//   mean of n_a x n_b bilinear lookups on a grid of midpoints of the
//   parallelogram, k per texel along each edge, on the texture itself. The
//   midpoint rule's error comes from the interpolant's kinks at texel
//   lines, in proportion to the texels' second differences over k^2: k is
//   set per level from its RMS second difference D over its std sigma, the
//   fewest taps that keep the error near kTapError of the texture's part
//   (k^2 = D / sigma / (kTapError / kKinkError)), at least
//   kMinTapsPerTexel: 2 for smooth textures (Perlin of high correlation,
//   D / sigma 0.05; a cosine of 16 texels a period, 0.15), 3.3 for white
//   noise (D / sigma 2.45), at most kMaxTapsPerTexel.
// - Larger ones, on a texture that repeats on both axes: the exact integral
//   of the bilinear interpolant over the parallelogram, by Green's theorem
//   (the area integral of f is the boundary integral of F dy, F the
//   integral of f along rows, kept per row as a prefix table), on the finest
//   level of a pyramid of box-filtered levels (mip-maps) on which the longer
//   edge spans at most kMaxExact texels. Along each edge F is a cubic
//   between the edge's crossings of texel centre lines, so a 2-point Gauss
//   rule per piece is exact. A footprint of zero area (one point, or one
//   edge zero) is the exact mean along its segment, or the bilinear value.
// - Larger ones on other wrap modes: bilinear lookups on a grid as above, on
//   the finest level on which the shorter edge spans at most 2 texels and
//   the longer at most kMaxSamples.
// Texture detail finer than the footprint is thus averaged, not aliased; the
// pyramid blurs by at most one level texel, under 1/kMaxExact of the
// footprint, and the cost of a lookup is bounded (the exact path's by the
// crossings of texel lines along its edges, at most about 4 kMaxExact).
#include <cstddef>
#include <vector>

#include <Imath/ImathVec.h>

#include "scene/scene.h"
#include "scene/texture.h"

namespace sonar {

class FootprintFilter {
 public:
  static constexpr int kMaxSamples = 8;
  // The exact path's level: the blur of the box-filtered level it reads
  // moves the mean by about (1 / kMaxExact)^2 or less of the texture's
  // part; on the DIDSON 300 over cosines of 5 mm (bins 50-130 texels of
  // level 0 long) that is 1.3 % relative L2 of the image at 16, 0.28 % at
  // 32 (0.36 % since each bin takes one whole footprint, where a ray used to
  // cut some in two), 0.03 % at 64 (docs/study). 32 keeps the image within
  // the study's 0.5 % at twice the cost of 16 on the footprints it concerns
  // (those spanning more than 16 texels of level 0).
  static constexpr int kMaxExact = 32;
  // The tap grid's error on a footprint of 1-2 texels, relative to the
  // texture's part (its deviation from the mean), is about kKinkError (D /
  // sigma) / k^2 (measured against a brute-force mean on white noise: 0.22,
  // 0.055, 0.020 at k = 1, 2, 3); kTapError is what the grid is allowed, the
  // value at which white-noise seabeds move within 1 % of the exact shift
  // (docs/study).
  static constexpr float kKinkError = 0.09f;
  static constexpr float kTapError = 0.02f;
  // One tap a texel is the midpoint rule at the texel spacing, whose error
  // at the interpolant's kinks (kKinkError D / sigma) is 1.4 % of the
  // texture's part on a cosine of 16 texels a period, 0.45-0.53 % relative
  // L2 of the study's images of 5-10 cm cosines (docs/study): two a texel
  // quarter it, within the study's 0.5 % of the image on every smooth
  // texture; white noise needs more (3.3) and keeps its count.
  static constexpr float kMinTapsPerTexel = 2.0f;
  static constexpr float kMaxTapsPerTexel = 4.0f;

  FootprintFilter() = default;
  // Level 0 reads `texture` in place (it must outlive the filter); the
  // coarser levels are copies of the red channel, 1/3 of its size in all;
  // on a texture that repeats on both axes each level also gets its row
  // integrals (8 bytes a texel), and level 0 a copy of its red channel
  // (with kPad texels of wrapped border when it has kPadMin texels a side or
  // more: (w + 32) (h + 32) floats; else only when it has more channels).
  explicit FootprintFilter(const Texture& texture);
  explicit FootprintFilter(Texture&&) = delete;
  FootprintFilter(const FootprintFilter&) = delete;
  FootprintFilter& operator=(const FootprintFilter&) = delete;
  FootprintFilter(FootprintFilter&&) = default;
  FootprintFilter& operator=(FootprintFilter&&) = default;

  bool empty() const { return levels_.empty(); }
  int levels() const { return static_cast<int>(levels_.size()); }
  const Texture& level(int k) const;  // k >= 1: the box-filtered copies

  // Mean of the red channel over the footprint (uv units, as TextureSampler).
  // A zero footprint is TextureSampler::red at its centre. Non-finite input
  // gives 0.
  float average(Imath::V2f centre, Imath::V2f a, Imath::V2f b) const;

  // average() of n footprints at once, into out[0..n): the same values, bit
  // for bit, faster. On a padded level 0 (a texture that repeats on both
  // axes, at least kPadMin texels a side) eight tap grids are set up and
  // summed side by side, a footprint a vector lane (with AVX2); footprints
  // that take another path are taken one by one.
  struct Footprint {
    Imath::V2f centre, a, b;
  };
  void average(const Footprint* footprints, std::size_t n, float* out) const;

  // The tap grid's taps per texel on level k (kMinTapsPerTexel to kMaxTapsPerTexel).
  float taps_per_texel(int k) const { return levels_.at(static_cast<std::size_t>(k)).taps_per_texel; }

 private:
  // One level as the lookups read it: its texels (in place, channels
  // interleaved), its texels per unit of u and of v (0 for an axis of one
  // texel, along which the interpolant is constant), a sampler for wrap modes other than Repeat; with Repeat
  // on both axes, the red channel alone (`red`, one float a texel, rows
  // `pitch` apart) and each row's integral of the interpolant from x = 0 to
  // n, n = 0..width (`prefix`, width + 1 doubles a row; texel coordinates,
  // texel centres at whole numbers).
  struct Level {
    const float* texels = nullptr;
    int width = 0, height = 0;
    float per_u = 1.0f, per_v = 1.0f;
    float taps_per_texel = 1.0f;
    TextureSampler sampler;
    const float* red = nullptr;
    int pitch = 0;         // floats from one row of `red` to the next
    bool padded = false;   // `red` has kPad texels of wrapped border
    const double* prefix = nullptr;
  };
  static constexpr int kPad = 16, kPadMin = 32;
  template <bool kRepeat>
  float grid_mean(const Level& l, Imath::V2f first, Imath::V2f step_a, Imath::V2f step_b, int na, int nb) const;
  float exact_mean(Imath::V2f centre, Imath::V2f a, Imath::V2f b) const;
  // An edge's length in the texels of level l; an axis of one texel does
  // not count (the interpolant is constant along it).
  static float texels(const Level& l, Imath::V2f e);

  int width_ = 0, height_ = 0;
  bool repeat_ = false;                    // both axes wrap with Repeat
  std::vector<Texture> coarse_;            // levels 1.., each about half the last
  std::vector<Level> levels_;              // levels 0..
  std::vector<float> red0_;                // level 0's red channel, if it has more channels and no padding
  std::vector<float> padded_;              // Repeat, level 0 of kPadMin texels a side or more: its red channel padded
  std::vector<std::vector<double>> prefix_;  // Repeat only: each level's row integrals
};

// The reflectivity a material gives a hit: factor * texture(uv), the texture
// optional (null: the factor alone, no lookup).
struct ReflectivityMap {
  const FootprintFilter* texture = nullptr;
  float factor = 1.0f;
};

}  // namespace sonar
