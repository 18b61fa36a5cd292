#include "imaging/image_formation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <emmintrin.h>

namespace sonar {

int range_bin(double range, double range_min, double range_max, int bins) {
  if (!(range > range_min) || !(range <= range_max)) return 0;  // also NaN
  const double m = std::ceil((range - range_min) / (range_max - range_min) * bins);
  // (R - Rmin) / (Rmax - Rmin) is exactly 1 at R = Rmax and positive above
  // Rmin, but may underflow or round past M at the extremes: clamp.
  return static_cast<int>(std::clamp(m, 1.0, static_cast<double>(bins)));
}

RangeBinner::RangeBinner(const SonarDescription& d)
    : min_(d.range_min_m), max_(d.range_max_m), bins_(d.range_bins), scale_(d.range_bins / (max_ - min_)) {}

namespace {

void check_layout(const RayPattern& pattern, const RayLayers& layers) {
  const std::size_t n = pattern.size();
  if (layers.rows != pattern.rows || layers.cols != pattern.columns() || layers.range.size() != n ||
      layers.hit.size() != n || layers.reflectivity.size() != n || layers.incidence.size() != n ||
      pattern.weight.size() != n)
    throw std::invalid_argument("form_image: layers (" + std::to_string(layers.rows) + " x " +
                                std::to_string(layers.cols) +
                                ") do not match the ray pattern or lack reflectivity/incidence");
}

// The one place where both schemes deposit a pixel's echo: `value` into
// its sum and, when the run records echoes, the contribution where()
// describes (called, and its echo worked out, only then; an objects-only
// recorder takes the weight and the mesh alone). kRecord is
// whether echoes are recorded: the run that records none compiles to the
// plain sum.
template <bool kRecord, class Where>
inline void deposit_echo(std::vector<double>& sums, EchoRecorder* echoes, std::size_t pixel, double value,
                         const Where& where) {
  sums[pixel] += value;
  if constexpr (kRecord) {
    if (echoes->objects_only())
      echoes->add_object(pixel, where().mesh_of(), value);
    else
      echoes->add(pixel, where().echo(value));
  }
}

// A contribution from one point: a ray's hit (or a part of an elevation
// interval deposited at one range).
struct PointEcho {
  double elevation = 0.0, range = 0.0;
  Imath::V3d dir{0.0, 0.0, 0.0};  // unit, body frame
  std::uint32_t mesh = 0;
  Echo echo(double value) const { return {value, elevation, 0.0, dir * range, mesh}; }
  std::uint32_t mesh_of() const { return mesh; }
};

// Paper and stratified schemes (eq. 2-3): each hit adds w * C * L to the bin
// of its range in its beam's column.
template <bool kRecord>
void deposit_points(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                    std::vector<double>& sums, EchoRecorder* echoes) {
  const int cols = pattern.columns();
  const int M = d.range_bins;
  const RangeBinner bin_of(d);
  for (int row = 0; row < pattern.rows; ++row) {
    const std::size_t base = static_cast<std::size_t>(row) * cols;
    for (int col = 0; col < cols; ++col) {
      const std::size_t i = base + col;
      if (!layers.hit[i]) continue;
      const int m = bin_of(layers.range[i]);
      if (m == 0) continue;
      deposit_echo<kRecord>(sums, echoes, static_cast<std::size_t>(bin_row(m, M)) * pattern.beams + col / pattern.azimuth_samples,
                   static_cast<double>(pattern.weight[i]) * layers.reflectivity[i] * layers.incidence[i], [&] {
                     return PointEcho{pattern.elevation_rad[i], layers.range[i], Imath::V3d(pattern.directions[i]),
                                      layers.surface_id.empty() ? 0u : layers.surface_id[i]};
                   });
    }
  }
}

// Footprint splatting. Two adjacent rays a, b of one column (one azimuth
// theta) that hit one plane bound an elevation interval whose energy
// integral of S*C*L dphi is spread over the ranges between their hits.
//
// On a plane with unit normal m (away from the sonar) at distance p, a ray
// of elevation phi in the column has d(phi).m = rho cos(psi), psi = phi -
// psi0, where (rho cos psi0, rho sin psi0) is m projected on the column's
// vertical plane. Hence R(psi) = q / cos(psi) with q = p / rho, and the
// geometric incidence is rho cos(psi). In psi the energy density is
// kappa * rho * cos(psi), with kappa = D*C*L / (d.m) the part that varies
// slowly (constant on a bare plane), so the energy between two elevations is
// kappa * rho * (sin psi2 - sin psi1), and as a function of range
// |sin psi| = sqrt(1 - (q/R)^2) =: G(R). The mass in a bin [e0, e1] of one
// monotone side of psi = 0 is therefore kappa*rho*(G(e1) - G(e0)): exact for
// a plane of constant reflectivity, whether the interval spans many bins
// (grazing) or lies inside one (normal incidence). An interval through
// psi = 0 (the foot of the perpendicular) is split there.
//
// Where a and b are not on one plane, each ray keeps its part of the
// interval, spread over its own tangent plane, up to where the two planes
// cross (a crease, exact) or else up to the mid-direction (a jump in depth:
// an occluding edge, a shadow, a miss): nothing bridges the gap between two
// surfaces, and each part lands where its surface puts it, not in one spike.
// Imath's length() guards against underflow at a cost the hot loop does not
// need: these vectors are unit up to rounding.
Imath::V3d unit(const Imath::V3d& v) { return v / std::sqrt(v.dot(v)); }
// Imath's V2f length(), inlined: the compiler calls the library's out of
// line for its tiny-vector branch, in the loop that extends plane runs;
// that branch is taken here only for the vectors it is for.
inline float length_of(const Imath::V2f& v) {
  const float l2 = v.x * v.x + v.y * v.y;
  return l2 < 2.0f * std::numeric_limits<float>::min() ? v.length() : std::sqrt(l2);
}

// One ray as footprint splatting sees it (from the pattern's rays or from
// the sub-rays of an edge refinement).
struct Sample {
  Imath::V3d dir{0.0, 0.0, 0.0};  // unit, body frame
  double phi = 0.0;          // elevation
  double density = 0.0;      // image weight per radian of elevation
  double range = 0.0;
  double value = 0.0;        // C * L
  double shade = 0.0;        // L
  Imath::V3d normal{0.0, 0.0, 0.0};  // zero when not known
  std::uint32_t surface = 0;
  bool hit = false;
  // Where the hit is in its reflectivity texture (map < 0: untextured, or
  // the layers were not cast).
  int map = -1;
  Imath::V2f uv{0.0f, 0.0f}, uv_dphi{0.0f, 0.0f}, uv_dtheta{0.0f, 0.0f};
};

// The plane a single ray sees: unit m away from the sonar, distance p,
// c = d.m; usable when c is not grazing.
struct RayPlane {
  Imath::V3d m{0.0, 0.0, 0.0};
  double p = 0.0, c = 0.0;
  bool usable = false;
};

// How the interval between two adjacent samples is integrated.
enum class Join {
  Empty,   // neither ray hit
  Plane,   // both on one plane: exact splat between them
  Crease,  // two planes crossing inside the interval: exact split there
  Jump,    // a depth discontinuity: split at the mid-direction (refinable)
};

struct Interval {
  Join join = Join::Empty;
  RayPlane A, B;        // Plane: A is the common plane
  Imath::V3d split;     // Crease, Jump: where a's part ends and b's begins
};

// A contribution from one range bin's part of an elevation interval on a
// plane (on_plane), or else from one point: on a plane, |sin psi| runs from
// g0 to g1 on one side (the sign `side`) of the foot of the perpendicular,
// psi = phi - psi0, at ranges R = q / cos psi, the mass uniform in sin psi.
// Its elevation is the one at the mean sine, its variance that of psi over
// the span, its point the plane's at that elevation in the column `axis`.
struct SpanEcho {
  PointEcho point;  // its mesh also when on_plane
  bool on_plane = false;
  double psi0 = 0.0, q = 0.0, side = 1.0, g0 = 0.0, g1 = 0.0;
  Imath::V2d axis{1.0, 0.0};
  std::uint32_t mesh_of() const { return point.mesh; }
  Echo echo(double value) const {
    if (!on_plane) return point.echo(value);
    const double g = 0.5 * (g0 + g1);
    const double cos_psi = std::sqrt(std::max(1e-300, (1.0 - g) * (1.0 + g)));
    const double phi = psi0 + side * std::asin(std::min(g, 1.0));
    const double width = (g1 - g0) / cos_psi;  // of the span in psi
    const double range = q / cos_psi, c = std::cos(phi);
    return {value, phi, width * width / 12.0, Imath::V3d(c * axis.x, c * axis.y, std::sin(phi)) * range,
            point.mesh};
  }
};

// A sample with its tangent plane, computed once per ray (each ray bounds
// two intervals).
struct Ray {
  Sample s;
  RayPlane P;
};

// kRecord: echoes are recorded (into `echoes`, which is then not null).
template <bool kRecord>
class FootprintSplatter {
 public:
  FootprintSplatter(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                    std::vector<double>* sums, const ReflectivityMaps* maps, EchoRecorder* echoes = nullptr)
      : pattern_(pattern), layers_(layers), sums_(sums), maps_(maps), echoes_(echoes), beams_(pattern.beams), M_(d.range_bins),
        rmin_(d.range_min_m), rmax_(d.range_max_m), bin_width_((d.range_max_m - d.range_min_m) / d.range_bins),
        bins_per_metre_(d.range_bins / (d.range_max_m - d.range_min_m)),
        // Weight per radian of elevation around a ray. Normalized: w / extent
        // (= S / (E * azimuth_samples)). Paper: S * Nr / E, the density whose
        // integral is the paper's plain sum over Nr rays.
        paper_density_(d.intensity_mode == IntensityMode::Paper
                           ? d.rays_per_beam / (d.elevation_aperture_deg * 3.14159265358979323846 / 180.0)
                           : 0.0) {}

  // Row-major over ray pairs (row, row + 1), so the layers stream through
  // memory; each column's horizontal axis comes from `column_axes`. The
  // intervals listed in `refinement` (in the same order) are integrated
  // through their sub-rays.
  void run(const std::vector<Imath::V2d>& column_axes, const EdgeRefinement* refinement) {
    const int cols = pattern_.columns();
    const auto beam_of = [&](int col) { return col / pattern_.azimuth_samples; };
    // The aperture's outer half-intervals have no neighbour (zero wide when
    // the rays sit on the aperture edges, as footprint patterns do).
    const std::size_t last = static_cast<std::size_t>(pattern_.rows - 1) * cols;
    for (int col = 0; col < cols; ++col) {
      const std::size_t top = static_cast<std::size_t>(col), bottom = last + col;
      deposit(sample(top), pattern_.elevation_upper_rad[top] - pattern_.elevation_rad[top], beam_of(col));
      deposit(sample(bottom), pattern_.elevation_rad[bottom] - pattern_.elevation_lower_rad[bottom], beam_of(col));
    }
    std::size_t next_refined = 0;
    const std::size_t refined = refinement ? refinement->intervals.size() : 0;
    Rows& rays = first_rows();
    thread_local std::vector<PlaneRun> runs;
    runs.resize(static_cast<std::size_t>(cols));
    for (PlaneRun& r : runs) r.open = false;
    for (int row = 0; row + 1 < pattern_.rows; ++row) {
      const std::size_t base = static_cast<std::size_t>(row) * cols;
      for (int col = 0; col < cols; ++col) {
        const std::size_t a = base + col;
        const int beam = beam_of(col);
        const Imath::V2d& axis = column_axes[static_cast<std::size_t>(col)];
        const Ray& ra = rays.upper[static_cast<std::size_t>(col)];
        Ray& rb = rays.lower[static_cast<std::size_t>(col)];
        PlaneRun& run = runs[static_cast<std::size_t>(col)];
        set_ray(rb, a + cols);
        if (next_refined < refined && refinement->intervals[next_refined] == a) {
          close(run, axis, beam);
          integrate_refined(*refinement, next_refined++, ra, rb, axis, beam);
        } else if (ra.s.hit || rb.s.hit) {
          const Interval iv = classify(ra, rb, axis);
          if (iv.join != Join::Plane) {
            close(run, axis, beam);
            integrate(ra, rb, iv, axis, beam);
          } else if (!extend(run, ra, rb, iv, axis)) {
            close(run, axis, beam);
            open(run, ra, rb, iv, axis);
          }
        } else {
          close(run, axis, beam);
        }
      }
      std::swap(rays.upper, rays.lower);
    }
    for (int col = 0; col < cols; ++col)
      close(runs[static_cast<std::size_t>(col)], column_axes[static_cast<std::size_t>(col)], beam_of(col));
    if (pending_.n) flush();
  }

  // The depth jumps, in the order run() visits intervals.
  void find_jumps(const std::vector<Imath::V2d>& column_axes, std::vector<std::uint32_t>& out) const {
    const int cols = pattern_.columns();
    Rows& rays = first_rows(/*shapes_only=*/true);
    for (int row = 0; row + 1 < pattern_.rows; ++row) {
      const std::size_t base = static_cast<std::size_t>(row) * cols;
      for (int col = 0; col < cols; ++col) {
        const std::size_t a = base + col;
        const Ray& ra = rays.upper[static_cast<std::size_t>(col)];
        Ray& rb = rays.lower[static_cast<std::size_t>(col)];
        set_shape(rb, a + cols);
        if ((ra.s.hit || rb.s.hit) && classify(ra, rb, column_axes[static_cast<std::size_t>(col)]).join == Join::Jump)
          out.push_back(static_cast<std::uint32_t>(a));
      }
      std::swap(rays.upper, rays.lower);
    }
  }

  // Edge refinement by bisection (see refine_depth_jumps): at most `depth`
  // steps, each casting the middle rays of the sub-intervals still holding
  // a depth jump.
  void refine(const std::vector<Imath::V2d>& column_axes, int depth, const CastRays& cast,
              EdgeRefinement& out) const {
    out.intervals.clear();
    find_jumps(column_axes, out.intervals);
    const std::size_t cols = static_cast<std::size_t>(pattern_.columns());
    constexpr std::uint32_t kPattern = ~std::uint32_t{0};  // a SubRay level: a ray of the pattern
    // A sub-interval still holding a jump: its interval, its ends (as
    // SubRays and as rays), their elevations and (cos, sin) of those in the
    // column's vertical plane.
    struct Open {
      std::uint32_t k;
      SubRay upper, lower;
      Ray ray_upper, ray_lower;
      double phi_upper, phi_lower, c_upper, s_upper, c_lower, s_lower;
    };
    // Every sub-ray cast: its interval and elevation, to order them.
    struct Cast {
      std::uint32_t k;
      double phi;
      SubRay ray;
    };
    thread_local std::vector<Open> open, next;
    thread_local std::vector<Cast> casts;
    thread_local std::vector<Imath::V2d> mids;  // per open sub-interval of a step: (cos, sin) of its middle
    open.resize(out.intervals.size());
    casts.clear();
    for (std::size_t k = 0; k < out.intervals.size(); ++k) {
      const std::uint32_t a = out.intervals[k], b = static_cast<std::uint32_t>(a + cols);
      const double pa = pattern_.elevation_rad[a], pb = pattern_.elevation_rad[b];
      Open& o = open[k];
      o.k = static_cast<std::uint32_t>(k);
      o.upper = {kPattern, a};
      o.lower = {kPattern, b};
      set_shape(o.ray_upper, a);
      set_shape(o.ray_lower, b);
      o.phi_upper = pa, o.phi_lower = pb;
      o.c_upper = std::cos(pa), o.s_upper = std::sin(pa), o.c_lower = std::cos(pb), o.s_lower = std::sin(pb);
    }
    std::uint32_t level = 0;
    for (; !open.empty() && static_cast<int>(level) < depth; ++level) {
      if (out.levels.size() <= level) out.levels.emplace_back();
      EdgeRefinement::Level& L = out.levels[level];
      RayPattern& r = L.rays;
      const std::size_t n = open.size();
      r.beams = static_cast<int>(n);
      r.azimuth_samples = 1;
      r.rows = 1;
      r.range_limit_m = pattern_.range_limit_m;
      r.column_width_rad = pattern_.column_width_rad;
      r.azimuth_rad.resize(n);
      r.directions.resize(n);
      r.elevation_rad.resize(n);
      r.weight.assign(n, 0.0f);
      r.elevation_lower_rad.resize(n);
      r.elevation_upper_rad.resize(n);
      mids.resize(n);
      for (std::size_t j = 0; j < n; ++j) {
        const Open& o = open[j];
        const std::size_t col = out.intervals[o.k] % cols;
        const Imath::V2d& axis = column_axes[col];
        // The bisector of the two ends' directions in the column's plane:
        // exactly the middle elevation.
        const double c = o.c_upper + o.c_lower, s = o.s_upper + o.s_lower, len = std::sqrt(c * c + s * s);
        mids[j] = Imath::V2d(c / len, s / len);
        r.azimuth_rad[j] = pattern_.azimuth_rad[col];
        r.directions[j] = Imath::V3f(Imath::V3d(mids[j].x * axis.x, mids[j].x * axis.y, mids[j].y));
        r.elevation_rad[j] = r.elevation_lower_rad[j] = r.elevation_upper_rad[j] =
            static_cast<float>(0.5 * (o.phi_upper + o.phi_lower));
      }
      cast(r, L.layers);
      check_layout(r, L.layers);
      const bool last = static_cast<int>(level) + 1 >= depth;
      next.clear();
      Ray mid;
      for (std::size_t j = 0; j < n; ++j) {
        const Open& o = open[j];
        const SubRay m{level, static_cast<std::uint32_t>(j)};
        const double phi = 0.5 * (o.phi_upper + o.phi_lower);
        casts.push_back({o.k, phi, m});
        if (last) continue;
        const Imath::V2d& axis = column_axes[out.intervals[o.k] % cols];
        shape_of(r, L.layers, j, mid.s);
        mid.P = plane_of(mid.s);
        const Imath::V2d& cs = mids[j];
        if (classify(o.ray_upper, mid, axis).join == Join::Jump)
          next.push_back({o.k, o.upper, m, o.ray_upper, mid, o.phi_upper, phi, o.c_upper, o.s_upper, cs.x, cs.y});
        if (classify(mid, o.ray_lower, axis).join == Join::Jump)
          next.push_back({o.k, m, o.lower, mid, o.ray_lower, phi, o.phi_lower, cs.x, cs.y, o.c_lower, o.s_lower});
      }
      std::swap(open, next);
    }
    out.levels.resize(level);
    // Each interval's sub-rays from top (highest elevation) to bottom: by
    // interval, then by elevation within each (a few each: insertion).
    out.first.assign(out.intervals.size() + 1, 0);
    for (const Cast& c : casts) ++out.first[c.k + 1];
    for (std::size_t k = 0; k < out.intervals.size(); ++k) out.first[k + 1] += out.first[k];
    thread_local std::vector<std::uint32_t> fill;
    fill.assign(out.first.begin(), out.first.end() - 1);
    thread_local std::vector<double> phis;
    phis.resize(casts.size());
    out.order.resize(casts.size());
    for (const Cast& c : casts) {
      std::uint32_t j = fill[c.k]++;
      for (; j > out.first[c.k] && phis[j - 1] < c.phi; --j) out.order[j] = out.order[j - 1], phis[j] = phis[j - 1];
      out.order[j] = c.ray;
      phis[j] = c.phi;
    }
  }

 private:
  // Normals within ~1.1 degrees and plane distances within 1e-3 count as one
  // plane: far above the float noise of the layers, far below any real edge
  // (a 1 cm step seen from 10 m is 1e-3 of the distance).
  static constexpr double kSameNormal = 0.9998;
  static constexpr double kSamePlane = 1e-3;
  static constexpr double kMinCos = 1e-7;  // closer to grazing: point deposits

  double density(std::size_t i) const {
    if (paper_density_ > 0.0) return pattern_.weight[i] * paper_density_;
    const double extent = static_cast<double>(pattern_.elevation_upper_rad[i]) - pattern_.elevation_lower_rad[i];
    return extent > 0.0 ? pattern_.weight[i] / extent : 0.0;
  }

  // Ray i of the pattern, written in place (a Ray is large: no copies).
  void set_ray(Ray& r, std::size_t i) const {
    sample_of(pattern_, layers_, i, r.s);
    r.s.density = density(i);
    r.P = plane_of(r.s);
  }

  // The rays of two rows, in per-thread scratch reused from frame to frame:
  // the pass over the rows fills `lower` with a row's rays while `upper`
  // holds the row above (the upper ray of each column's interval), then
  // swaps the two. Row 0 is filled into `upper`.
  struct Rows {
    std::vector<Ray> upper, lower;
  };
  Rows& first_rows(bool shapes_only = false) const {
    thread_local Rows rays;
    rays.upper.resize(static_cast<std::size_t>(pattern_.columns()));
    rays.lower.resize(rays.upper.size());
    for (std::size_t c = 0; c < rays.upper.size(); ++c) {
      if (shapes_only)
        set_shape(rays.upper[c], c);
      else
        set_ray(rays.upper[c], c);
    }
    return rays;
  }

  // What classify() reads of a ray, and nothing else: whether it hit, its
  // direction, elevation, range, normal and surface (find_jumps and the
  // bisection only classify; their rays' value, density and texture
  // coordinates are never read).
  static void shape_of(const RayPattern& p, const RayLayers& l, std::size_t i, Sample& s) {
    s.hit = l.hit[i] != 0;
    s.dir = Imath::V3d(p.directions[i]);
    s.phi = p.elevation_rad[i];
    s.range = s.hit ? static_cast<double>(l.range[i]) : 0.0;
    s.normal = s.hit && !l.normal.empty() ? Imath::V3d(l.normal[i]) : Imath::V3d(0.0);
    s.surface = s.hit && !l.surface_id.empty() ? l.surface_id[i] : 0u;
  }
  void set_shape(Ray& r, std::size_t i) const {
    shape_of(pattern_, layers_, i, r.s);
    r.P = plane_of(r.s);
  }

  // The whole sample: shape_of's fields, then what the splatting reads besides.
  static void sample_of(const RayPattern& p, const RayLayers& l, std::size_t i, Sample& s) {
    s = Sample{};
    shape_of(p, l, i, s);
    if (!s.hit) return;
    s.value = static_cast<double>(l.reflectivity[i]) * l.incidence[i];
    s.shade = l.incidence[i];
    if (!l.reflectivity_map.empty() && l.reflectivity_map[i] >= 0) {
      s.map = l.reflectivity_map[i];
      s.uv = l.texcoord[i];
      s.uv_dphi = l.texcoord_dphi[i];
      s.uv_dtheta = l.texcoord_dtheta[i];
    }
  }
  Sample sample(std::size_t i) const {
    Sample s;
    sample_of(pattern_, layers_, i, s);
    s.density = density(i);
    return s;
  }

  void add(int m, int beam, double value) {
    if (pending_.n) flush();
    deposit_echo<kRecord>(*sums_, echoes_, pixel_of(m, beam), value, [this]() -> const SpanEcho& { return where_; });
  }
  std::size_t pixel_of(int m, int beam) const { return static_cast<std::size_t>(bin_row(m, M_)) * beams_ + beam; }

  // Textured bins whose footprint means are still to take: each bin's
  // footprint, pixel and mass times the material's factor (and, when echoes
  // are recorded, its echo but for the weight), in the order of their
  // deposits. The means are taken together (FootprintFilter's batch average:
  // the same values) and added to their pixels in that order when the buffer
  // is full, when another texture's bin comes, before any other deposit and
  // at the end of run(): every pixel's sum, and the recorder, get their
  // additions in the same order as one by one.
  struct PendingBins {
    static constexpr std::size_t kSize = 64;
    const FootprintFilter* filter = nullptr;
    std::size_t n = 0;
    FootprintFilter::Footprint footprint[kSize];
    std::size_t pixel[kSize];
    double mass[kSize];
    float mean[kSize];
    Echo echo[kRecord ? kSize : 1];
  };
  // A deferred bin's echo, with its weight once known.
  struct Deferred {
    const Echo& e;
    std::uint32_t mesh_of() const { return e.mesh; }
    Echo echo(double value) const {
      Echo out = e;
      out.weight = value;
      return out;
    }
  };
  void flush() {
    PendingBins& p = pending_;
    p.filter->average(p.footprint, p.n, p.mean);
    for (std::size_t k = 0; k < p.n; ++k)
      deposit_echo<kRecord>(*sums_, echoes_, p.pixel[k], p.mass[k] * p.mean[k],
                            [&]() { return Deferred{p.echo[kRecord ? k : 0]}; });
    p.n = 0;
  }
  void defer(const FootprintFilter* filter, const FootprintFilter::Footprint& f, int m, int beam, double mass) {
    PendingBins& p = pending_;
    if (p.n && p.filter != filter) flush();
    p.filter = filter;
    p.footprint[p.n] = f;
    p.pixel[p.n] = pixel_of(m, beam);
    if constexpr (kRecord) {
      if (echoes_->objects_only())
        p.echo[p.n].mesh = where_.point.mesh;
      else
        p.echo[p.n] = where_.echo(0.0);
    }
    p.mass[p.n++] = mass;
    if (p.n == PendingBins::kSize) flush();
  }
  // What the deposits that follow come from, when echoes are recorded: the
  // mesh, the plane and its side (each span's sines are set per bin).
  void from_mesh(std::uint32_t mesh) {
    if constexpr (kRecord) where_.point.mesh = mesh;
  }
  double from_side(double side) {
    if constexpr (kRecord) where_.side = side;
    return side;
  }

  // The elevation extent `extent` of a sample, all at its own range.
  void deposit(const Sample& s, double extent, int beam) {
    if (!s.hit || !(extent > 0.0)) return;
    if constexpr (kRecord) where_ = {{s.phi, s.range, s.dir, s.surface}};
    const int m = range_bin(s.range, rmin_, rmax_, M_);
    if (m != 0) add(m, beam, s.density * extent * s.value);
  }

  // Eq. 2 for a range inside (Rmin, Rmax], by a multiplication: a range on a
  // bin edge may land in either bin, which moves no mass (the G clamps).
  // (Integer ceiling: std::ceil is a library call on baseline x86-64.)
  int bin_of(double r) const {
    const double x = (r - rmin_) * bins_per_metre_;
    const int k = static_cast<int>(x);
    return std::clamp(k + (k < x), 1, M_);
  }

  // G(R) = sqrt(1 - (q/R)^2), written to stay accurate near R = q.
  static double sine_at_range(double r, double q) {
    if (r <= q) return 0.0;
    return std::sqrt((r - q) * (r + q)) / r;
  }

  // How splat_side deposits a bin's mass: times a constant reflectivity
  // (Constant: 1 when it is in K already), or a texture's mean over the bin's
  // footprint (Textured). at(g, r) gives a position along the interval where
  // |sin psi| = g at range r, once per bin edge; deposit() gets the bin's two.
  struct Constant {
    static constexpr bool kVaries = false;
    double c = 1.0;
    double at(double, double) const { return 0.0; }
    void deposit(FootprintSplatter& s, int m, int beam, double mass, double, double) const {
      s.add(m, beam, mass * c);
    }
  };

  // A textured interval: its hits a, b sit at the signed distances s_a, s_b
  // along the plane's line in the column's vertical plane from the foot of
  // the perpendicular (s = R sin psi), their texture coordinates are linear
  // in s on a plane (affine UVs), and the bin's footprint runs from s(g0) to
  // s(g1) along that line and over the column's azimuth width across it.
  struct Textured {
    static constexpr bool kVaries = true;
    const FootprintFilter* filter;
    double factor, side, s_a, inv_span;  // side: the sign of sin psi on this side
    Imath::V2f uv_a, duv, across_a, dacross;
    // The interval's parameter t (0 at a, 1 at b).
    double at(double g, double r) const { return (side * r * g - s_a) * inv_span; }
    FootprintFilter::Footprint footprint(double t0, double t1) const {
      const float tm = static_cast<float>(0.5 * (t0 + t1)), dt = static_cast<float>(t1 - t0);
      return {uv_a + duv * tm, duv * dt, across_a + dacross * tm};
    }
    void deposit(FootprintSplatter& s, int m, int beam, double mass, double t0, double t1) const {
      const FootprintFilter::Footprint f = footprint(t0, t1);
      s.defer(filter, f, m, beam, mass * factor);
    }
  };

  // Spreads mass K * (G(R2) - G(R1)) over the bins of [r_lo, r_hi], one
  // monotone side where |sin psi| runs from g_lo to g_hi, through `reflect`.
  template <class Reflect>
  void splat_side(double K, double q, double g_lo, double g_hi, double r_lo, double r_hi, int beam,
                  const Reflect& reflect) {
    if (!(g_hi > g_lo) || r_hi <= rmin_ || r_lo > rmax_) return;
    const auto g_at = [&](double r) { return std::clamp(sine_at_range(r, q), g_lo, g_hi); };
    const int m_lo = r_lo <= rmin_ ? 1 : bin_of(r_lo);
    const int m_hi = r_hi > rmax_ ? M_ : bin_of(r_hi);
    double g_prev = r_lo <= rmin_ ? g_at(rmin_) : g_lo;
    double x_prev = 0.0;
    if constexpr (Reflect::kVaries) x_prev = reflect.at(g_prev, r_lo <= rmin_ ? rmin_ : r_lo);
    // g_at of the bins' far edges, kChunk at a time, two a vector.
    constexpr int kChunk = 16;
    alignas(16) double g_edge[kChunk];
    for (int m0 = m_lo; m0 <= m_hi; m0 += kChunk) {
      const int count = std::min(kChunk, m_hi - m0 + 1);
      sines_at_edges(m0, count, q, g_lo, g_hi, g_edge);
      for (int k = 0; k < count; ++k) {
        const int m = m0 + k;
        const bool last = m == m_hi && r_hi <= rmax_;
        const double r_next = last ? r_hi : rmin_ + m * bin_width_;
        const double g_next = last ? g_hi : g_edge[k];
        if (g_next > g_prev) {
          double x_next = 0.0;
          if constexpr (Reflect::kVaries) x_next = reflect.at(g_next, r_next);
          if constexpr (kRecord) where_.g0 = g_prev, where_.g1 = g_next;
          reflect.deposit(*this, m, beam, K * (g_next - g_prev), x_prev, x_next);
          x_prev = x_next;
          g_prev = g_next;
        }
      }
    }
  }

  // out[k] = clamp(G(R), g_lo, g_hi) at the far edge R = Rmin + m dR of bin
  // m = m0 + k, k < count: sine_at_range and std::clamp by the same
  // operations, two bins a vector (SSE2, in every x86-64), so that the
  // square roots and divisions of neighbouring bins run side by side where
  // one bin after another waits for each.
  void sines_at_edges(int m0, int count, double q, double g_lo, double g_hi, double* out) const {
    const __m128d vq = _mm_set1_pd(q), lo = _mm_set1_pd(g_lo), hi = _mm_set1_pd(g_hi);
    const __m128d rmin = _mm_set1_pd(rmin_), width = _mm_set1_pd(bin_width_);
    for (int k = 0; k < count; k += 2) {
      const __m128d m = _mm_set_pd(static_cast<double>(m0 + k + 1), static_cast<double>(m0 + k));
      const __m128d r = _mm_add_pd(rmin, _mm_mul_pd(m, width));
      const __m128d g = _mm_div_pd(_mm_sqrt_pd(_mm_mul_pd(_mm_sub_pd(r, vq), _mm_add_pd(r, vq))), r);
      const __m128d sine = _mm_andnot_pd(_mm_cmple_pd(r, vq), g);  // 0 where R <= q
      const __m128d below = _mm_cmplt_pd(sine, lo), above = _mm_cmplt_pd(hi, sine);
      const __m128d upper = _mm_or_pd(_mm_and_pd(above, hi), _mm_andnot_pd(above, sine));
      const __m128d clamped = _mm_or_pd(_mm_and_pd(below, lo), _mm_andnot_pd(below, upper));
      if (k + 1 < count) {
        _mm_storeu_pd(out + k, clamped);
      } else {
        _mm_store_sd(out + k, clamped);
      }
    }
  }

  // Energy kappa * rho * |sin psi1 - sin psi0| between unit directions d0, d1
  // of one column on the plane {x : x.m = p} (m unit, away from the sonar),
  // spread over range. With `texture` (the samples at d0 and d1, textured
  // alike), kappa leaves out the reflectivity, which is the texture's mean
  // over each bin's footprint instead.
  void splat_on_plane(const RayPlane& P, const Imath::V3d& d0, const Imath::V3d& d1, double kappa,
                      const Imath::V2d& axis, int beam, const Sample* texture0 = nullptr,
                      const Sample* texture1 = nullptr) {
    const double u = P.m.x * axis.x + P.m.y * axis.y, v = P.m.z;  // m in the column's vertical plane
    const double rho = std::sqrt(u * u + v * v);
    if (!(rho > 0.0)) return;
    const double q = P.p / rho, K = kappa * rho;
    if constexpr (kRecord) {
      if (!echoes_->objects_only())
        where_.on_plane = true, where_.psi0 = std::atan2(v, u), where_.q = q, where_.axis = axis;
    }
    // (cos psi, sin psi) of a direction, renormalised so that the range of an
    // end, q / cos psi, and its |sin psi| agree exactly through G: near normal
    // incidence G is too steep to absorb the float rounding of directions.
    struct Angle {
      double c, s;
    };
    const auto angle = [&](const Imath::V3d& dir) {
      const double horizontal = dir.x * axis.x + dir.y * axis.y;
      const double c = horizontal * u + dir.z * v, s = dir.z * u - horizontal * v;
      const double len = std::sqrt(c * c + s * s);
      return Angle{c / len, s / len};
    };
    const Angle a0 = angle(d0), a1 = angle(d1);
    if (!(a0.c > kMinCos && a1.c > kMinCos)) return;
    const double r0 = q / a0.c, r1 = q / a1.c;
    const auto splat = [&](const auto& reflect_of_side) {
      if ((a0.s >= 0.0) == (a1.s >= 0.0)) {
        const bool first_nearer = std::abs(a0.s) < std::abs(a1.s);
        splat_side(K, q, std::min(std::abs(a0.s), std::abs(a1.s)), std::max(std::abs(a0.s), std::abs(a1.s)),
                   first_nearer ? r0 : r1, first_nearer ? r1 : r0, beam,
                   reflect_of_side(from_side(a0.s >= 0.0 ? 1.0 : -1.0)));
      } else {
        splat_side(K, q, 0.0, std::abs(a0.s), q, r0, beam, reflect_of_side(from_side(a0.s >= 0.0 ? 1.0 : -1.0)));
        splat_side(K, q, 0.0, std::abs(a1.s), q, r1, beam, reflect_of_side(from_side(a1.s >= 0.0 ? 1.0 : -1.0)));
      }
    };
    if (!texture0) return splat([](double) { return Constant{}; });
    const Sample &t0 = *texture0, &t1 = *texture1;
    const ReflectivityMap& map = (*maps_)[static_cast<std::size_t>(t0.map)];
    const double s0 = q * a0.s / a0.c, s1 = q * a1.s / a1.c;
    const float width = pattern_.column_width_rad;
    if (!(std::abs(s1 - s0) > 1e-12 * q)) {  // one point: its footprint across the beam
      const Imath::V2f across = (t0.uv_dtheta + t1.uv_dtheta) * (0.5f * width);
      const double c = map.factor * map.texture->average((t0.uv + t1.uv) * 0.5f, Imath::V2f(0.0f), across);
      return splat([&](double) { return Constant{c}; });
    }
    splat([&](double side) {
      return Textured{map.texture, map.factor, side, s0, 1.0 / (s1 - s0), t0.uv, t1.uv - t0.uv,
                      t0.uv_dtheta * width, (t1.uv_dtheta - t0.uv_dtheta) * width};
    });
  }

  // Whether the interval between a and b, on one plane, can take its
  // reflectivity from the texture between them: both on one textured
  // material whose map has a filter, and texture coordinates that change
  // between them as their elevation derivatives say (not across a UV seam,
  // where they jump).
  bool textured_between(const Sample& a, const Sample& b) const {
    if (!maps_ || a.map < 0 || a.map != b.map || static_cast<std::size_t>(a.map) >= maps_->size() ||
        !(*maps_)[static_cast<std::size_t>(a.map)].texture)
      return false;
    const Imath::V2f step = b.uv - a.uv;
    const Imath::V2f expected = (a.uv_dphi + b.uv_dphi) * (0.5f * static_cast<float>(b.phi - a.phi));
    return length_of(step - expected) <= 0.25f * length_of(expected) + 1e-7f && length_of(expected) > 0.0f;
  }

  // kappa = D*C*L / (d.m): the slowly varying part of the energy density.
  static double kappa(const Sample& s, double c) { return s.density * s.value / c; }

  static RayPlane plane_of(const Sample& s) {
    RayPlane r;
    const double len = std::sqrt(s.normal.dot(s.normal));
    if (!s.hit || !(len > 0.0)) return r;
    r.m = -s.normal / len;
    r.c = s.dir.dot(r.m);
    if (r.c < 0.0) r.m = -r.m, r.c = -r.c;  // a normal given facing away
    r.p = s.range * r.c;
    r.usable = r.c > kMinCos;
    return r;
  }

  // Where the planes of a and b cross inside the interval between them (a
  // crease: the corner of a box, a box standing on the seabed), the surfaces
  // meet there: that direction. Otherwise none (a jump in depth: an
  // occluding edge, a shadow), and the caller halves the interval.
  static bool crease_direction(const RayPlane& A, const RayPlane& B, const Sample& a, const Sample& b,
                               const Imath::V2d& axis, Imath::V3d& out) {
    if (!A.usable || !B.usable) return false;
    // R_a(d) = R_b(d)  <=>  d.(p_a m_b - p_b m_a) = 0, for d = (cos phi axis, sin phi).
    const Imath::V3d w = B.m * A.p - A.m * B.p;
    const double wh = w.x * axis.x + w.y * axis.y, wz = w.z;
    double cphi = wz, sphi = -wh;
    if (cphi < 0.0) cphi = -cphi, sphi = -sphi;
    const double len = std::sqrt(cphi * cphi + sphi * sphi);
    if (!(len > 0.0)) return false;
    const double phi = std::atan2(sphi, cphi);
    if (!(phi < a.phi && phi > b.phi)) return false;
    const Imath::V3d x(cphi / len * axis.x, cphi / len * axis.y, sphi / len);
    if (!(x.dot(A.m) > kMinCos && x.dot(B.m) > kMinCos)) return false;
    out = x;
    return true;
  }

  static Interval classify(const Ray& ra, const Ray& rb, const Imath::V2d& axis) {
    Interval iv;
    const Sample &a = ra.s, &b = rb.s;
    if (!a.hit && !b.hit) return iv;
    iv.A = ra.P;
    iv.B = rb.P;
    if (a.hit && b.hit && a.surface == b.surface && iv.A.usable && iv.B.usable &&
        iv.A.m.dot(iv.B.m) >= kSameNormal) {
      RayPlane common;
      common.m = iv.A.m == iv.B.m ? iv.A.m : unit(iv.A.m + iv.B.m);
      const double ca = a.dir.dot(common.m), cb = b.dir.dot(common.m);
      const double pa = a.range * ca, pb = b.range * cb;
      if (ca > kMinCos && cb > kMinCos && std::abs(pa - pb) <= kSamePlane * std::max(pa, pb)) {
        common.p = 0.5 * (pa + pb);
        common.usable = true;
        iv.join = Join::Plane;
        iv.A = common;
        return iv;
      }
    }
    if (crease_direction(iv.A, iv.B, a, b, axis, iv.split)) {
      iv.join = Join::Crease;
      return iv;
    }
    iv.join = Join::Jump;
    iv.split = unit(a.dir + b.dir);
    return iv;
  }

  void integrate(const Ray& ra, const Ray& rb, const Interval& iv, const Imath::V2d& axis, int beam) {
    const Sample &a = ra.s, &b = rb.s;
    switch (iv.join) {
      case Join::Empty:
        return;
      case Join::Plane: {
        from_mesh(a.surface);
        const double ca = a.dir.dot(iv.A.m), cb = b.dir.dot(iv.A.m);
        if (textured_between(a, b))
          splat_on_plane(iv.A, a.dir, b.dir, 0.5 * (a.density * a.shade / ca + b.density * b.shade / cb), axis,
                         beam, &a, &b);
        else
          splat_on_plane(iv.A, a.dir, b.dir, 0.5 * (kappa(a, ca) + kappa(b, cb)), axis, beam);
        return;
      }
      case Join::Crease:
      case Join::Jump: {
        // Each ray keeps its part on its own tangent plane (at its range
        // when it has none).
        const double split_phi = std::atan2(iv.split.z, iv.split.x * axis.x + iv.split.y * axis.y);
        from_mesh(a.surface);
        if (iv.A.usable) splat_on_plane(iv.A, a.dir, iv.split, kappa(a, iv.A.c), axis, beam);
        else deposit(a, a.phi - split_phi, beam);
        from_mesh(b.surface);
        if (iv.B.usable) splat_on_plane(iv.B, iv.split, b.dir, kappa(b, iv.B.c), axis, beam);
        else deposit(b, split_phi - b.phi, beam);
        return;
      }
    }
  }

  // Consecutive intervals of one column on one plane, integrated as one:
  // the same integral (splatting is exact on a plane) with one footprint
  // mean per bin instead of one per interval and bin, where the intervals
  // agree on everything splatting reads: the plane, the slowly varying
  // part of the energy density (kappa), and for a textured run the texture
  // coordinates and their azimuth derivatives, affine along the run as they
  // are on one planar projection (a UV seam, a change of scale, smooth
  // shading or a beam pattern that varies kappa end the run there).
  struct PlaneRun {
    bool open = false, textured = false;
    bool extensible = false;  // its first interval's two rays agree on kappa: it may take others
    Sample start, end;        // its first and last rays (splatting reads their samples alone)
    RayPlane plane;           // the common plane of its first interval
    double kappa = 0.0;       // its first ray's (textured: without the reflectivity)
    double s_start = 0.0, s_end = 0.0;  // the ends' distances along the plane's line in the column's plane
  };
  static constexpr double kRunNormal = 5e-9;  // 1 - cos of the angle between two planes' normals
  static constexpr double kRunPlane = 1e-5;   // relative difference of their distances
  static constexpr double kRunKappa = 1e-6;   // relative difference of two rays' kappa
  static constexpr float kRunAffine = 1e-3f;  // texture coordinates off the run's line (see extend())

  // A ray's kappa on plane P (textured: without the reflectivity).
  double ray_kappa(const Sample& s, const RayPlane& P, bool textured) const {
    const double c = s.dir.dot(P.m);
    return textured ? s.density * s.shade / c : kappa(s, c);
  }
  // The interval's kappa as integrate() takes it for a Plane join.
  double plane_kappa(const Sample& a, const Sample& b, const RayPlane& P, bool textured) const {
    const double ca = a.dir.dot(P.m), cb = b.dir.dot(P.m);
    return textured ? 0.5 * (a.density * a.shade / ca + b.density * b.shade / cb)
                    : 0.5 * (kappa(a, ca) + kappa(b, cb));
  }
  // Signed distance of a ray's hit along the line where the plane cuts the column's vertical plane.
  static double along_line(const Sample& s, const RayPlane& P, const Imath::V2d& axis) {
    const double u = P.m.x * axis.x + P.m.y * axis.y, v = P.m.z;
    const double h = s.dir.x * axis.x + s.dir.y * axis.y;
    return s.range * (s.dir.z * u - h * v);
  }
  void open(PlaneRun& run, const Ray& ra, const Ray& rb, const Interval& iv, const Imath::V2d& axis) const {
    run.open = true;
    run.start = ra.s;
    run.end = rb.s;
    run.plane = iv.A;
    run.textured = textured_between(ra.s, rb.s);
    run.kappa = ray_kappa(ra.s, iv.A, run.textured);
    run.extensible = std::abs(ray_kappa(rb.s, iv.A, run.textured) - run.kappa) <= kRunKappa * std::abs(run.kappa);
    run.s_start = along_line(ra.s, iv.A, axis);
    run.s_end = along_line(rb.s, iv.A, axis);
  }
  // Whether the interval (ra, rb), whose ra ends the run, continues it; if so, it does.
  bool extend(PlaneRun& run, const Ray& ra, const Ray& rb, const Interval& iv, const Imath::V2d& axis) const {
    if (!run.open || !run.extensible || ra.s.surface != run.start.surface) return false;
    const RayPlane& P = run.plane;
    if (!(1.0 - iv.A.m.dot(P.m) <= kRunNormal) || !(std::abs(iv.A.p - P.p) <= kRunPlane * P.p)) return false;
    const bool textured = textured_between(ra.s, rb.s);
    if (textured != run.textured) return false;
    if (!(std::abs(ray_kappa(rb.s, P, textured) - run.kappa) <= kRunKappa * std::abs(run.kappa))) return false;
    const double s_b = along_line(rb.s, P, axis);
    if (textured) {
      const Sample &t0 = run.start, &t1 = ra.s, &t = rb.s;
      if (t.map != t0.map) return false;
      const double span = run.s_end - run.s_start;
      if (!(std::abs(span) > 0.0)) return false;
      const float f = static_cast<float>((s_b - run.s_start) / span);
      // The texture coordinate on the run's line to a fraction of the last
      // step (and above its float rounding); the azimuth derivative, which
      // only shapes the footprints, to a fraction of itself (off the centre
      // column it is not affine along a plane that slopes across it).
      const auto off_line = [&](Imath::V2f x0, Imath::V2f x1, Imath::V2f x) {
        return length_of(x - (x0 + (x1 - x0) * f));
      };
      if (!(off_line(t0.uv, t1.uv, t.uv) <= kRunAffine * length_of(t.uv - t1.uv) + 1e-6f * length_of(t.uv)) ||
          !(off_line(t0.uv_dtheta, t1.uv_dtheta, t.uv_dtheta) <= kRunAffine * length_of(t.uv_dtheta)))
        return false;
    }
    run.end = rb.s;
    run.s_end = s_b;
    return true;
  }
  // Integrates an open run and closes it.
  void close(PlaneRun& run, const Imath::V2d& axis, int beam) {
    if (!run.open) return;
    run.open = false;
    const Sample &a = run.start, &b = run.end;
    from_mesh(a.surface);
    const double K = plane_kappa(a, b, run.plane, run.textured);
    if (run.textured)
      splat_on_plane(run.plane, a.dir, b.dir, K, axis, beam, &a, &b);
    else
      splat_on_plane(run.plane, a.dir, b.dir, K, axis, beam);
  }

  // Interval k of the refinement: its two pattern rays with the sub-rays
  // between them, each adjacent pair integrated as above.
  void integrate_refined(const EdgeRefinement& r, std::size_t k, const Ray& a, const Ray& b, const Imath::V2d& axis,
                         int beam) {
    // The sub-rays are written in turn into two slots: `prev` stays intact.
    Ray slots[2];
    const Ray* prev = &a;
    const std::uint32_t end = r.first[k + 1];
    for (std::uint32_t j = r.first[k]; j <= end; ++j) {
      const Ray* next = &b;
      if (j < end) {
        Ray& n = slots[j & 1];
        const SubRay& sub = r.order[j];
        const EdgeRefinement::Level& level = r.levels[sub.level];
        Sample& s = n.s;
        sample_of(level.rays, level.layers, sub.index, s);
        const double f = (a.s.phi - s.phi) / (a.s.phi - b.s.phi);
        s.density = a.s.density + f * (b.s.density - a.s.density);
        n.P = plane_of(s);
        next = &n;
      }
      integrate(*prev, *next, classify(*prev, *next, axis), axis, beam);
      prev = next;
    }
  }

  const RayPattern& pattern_;
  const RayLayers& layers_;
  std::vector<double>* sums_;  // M x Nb, row-major like the image; null when only classifying
  const ReflectivityMaps* maps_;  // null: every interval takes its rays' reflectivity
  EchoRecorder* echoes_;          // null: no echo is recorded
  SpanEcho where_;                // what add() deposits comes from (kept only with echoes_)
  PendingBins pending_;           // textured bins to deposit
  const int beams_, M_;
  const double rmin_, rmax_, bin_width_, bins_per_metre_;
  const double paper_density_;
};

// (cos theta, sin theta) per column, in per-thread scratch reused from frame to frame.
const std::vector<Imath::V2d>& column_axes(const RayPattern& pattern) {
  thread_local std::vector<Imath::V2d> axes;
  axes.resize(static_cast<std::size_t>(pattern.columns()));
  for (std::size_t c = 0; c < axes.size(); ++c)
    axes[c] = Imath::V2d(std::cos(pattern.azimuth_rad[c]), std::sin(pattern.azimuth_rad[c]));
  return axes;
}

void form(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d, IntensityImage& out,
          const EdgeRefinement* refinement, const ReflectivityMaps* maps, EchoRecorder* echoes) {
  check_layout(pattern, layers);
  out.rows = d.range_bins;
  out.cols = pattern.beams;
  // Sums in double (a bin may collect thousands of small contributions), in
  // per-thread scratch reused from frame to frame.
  thread_local std::vector<double> sums;
  sums.assign(static_cast<std::size_t>(out.rows) * out.cols, 0.0);
  if (echoes) echoes->begin(out.rows, out.cols);

  if (d.elevation_scheme == ElevationScheme::Footprint) {
    if (refinement) {  // cast with the same request
      if (refinement->first.size() != refinement->intervals.size() + 1 ||
          refinement->first.back() != refinement->order.size())
        throw std::invalid_argument("form_image: edge refinement's sub-ray lists do not match its intervals");
      for (const EdgeRefinement::Level& level : refinement->levels) check_layout(level.rays, level.layers);
      for (const SubRay& r : refinement->order)
        if (r.level >= refinement->levels.size() || r.index >= refinement->levels[r.level].rays.size())
          throw std::invalid_argument("form_image: edge refinement names a sub-ray it has not cast");
    }
    if (echoes)
      FootprintSplatter<true>(pattern, layers, d, &sums, maps, echoes).run(column_axes(pattern), refinement);
    else
      FootprintSplatter<false>(pattern, layers, d, &sums, maps).run(column_axes(pattern), refinement);
  } else if (echoes) {
    deposit_points<true>(pattern, layers, d, sums, echoes);
  } else {
    deposit_points<false>(pattern, layers, d, sums, nullptr);
  }

  out.values.resize(sums.size());
  const double scale = d.gain * kReflectivityScale;
  for (std::size_t i = 0; i < sums.size(); ++i) out.values[i] = static_cast<float>(sums[i] * scale);
}

}  // namespace

void form_image(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                IntensityImage& out, const ReflectivityMaps* maps, EchoRecorder* echoes) {
  form(pattern, layers, d, out, nullptr, maps, echoes);
}

void form_image(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                const EdgeRefinement& refinement, IntensityImage& out, const ReflectivityMaps* maps,
                EchoRecorder* echoes) {
  form(pattern, layers, d, out, &refinement, maps, echoes);
}

void refine_depth_jumps(const RayPattern& pattern, const RayLayers& layers, const SonarDescription& d,
                        int subdivisions, const CastRays& cast, EdgeRefinement& out) {
  out.intervals.clear();
  out.order.clear();
  out.first.assign(1, 0);
  if (d.elevation_scheme != ElevationScheme::Footprint || subdivisions <= 1 || pattern.rows <= 1) {
    out.levels.clear();
    return;
  }
  check_layout(pattern, layers);
  int depth = 0;  // ceil(log2 subdivisions)
  while ((1 << depth) < subdivisions) ++depth;
  FootprintSplatter<false>(pattern, layers, d, nullptr, nullptr).refine(column_axes(pattern), depth, cast, out);
}

}  // namespace sonar
