#include "acquisition/ray_caster.h"

#include <Imath/ImathMatrix.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "common/embree.h"
#include "common/log.h"
#include "scene/texture.h"

namespace sonar {

namespace {

using Imath::V2f;
using Imath::V3d;
using Imath::V3f;

void embree_error(void* /*user*/, RTCError code, const char* message) {
  if (code == RTC_ERROR_NONE) return;
  log(LogLevel::Error, std::string("embree: ") + (message ? message : "unknown error") + " (code " +
                           std::to_string(static_cast<int>(code)) + ")");
}

// Rays are cast in packets of kPacket neighbouring elevations of one column
// of the pattern: rays that leave the sensor a fraction of a degree apart and
// mostly hit the same surface, the most coherent set a sonar has. Embree then
// traverses the packet together (with AVX2, four to five times the rays per
// second of single rays on the bundled example). Packets are grouped into
// tiles for TBB, which keeps its scheduling negligible.
constexpr int kPacket = 16;
constexpr std::size_t kPacketsPerTile = 16;

// Shading data of one mesh, laid out for the hit loop.
struct MeshShading {
  const Mesh* mesh = nullptr;
  std::uint32_t scene_index = 0;        // the mesh's index in Scene::meshes (its surface_id)
  const Material* material = nullptr;   // null: reflectivity 1, no textures
  const TextureSampler* base_color = nullptr;  // null: untextured (no sampling)
  const TextureSampler* normal_map = nullptr;
  const std::vector<V2f>* base_uv = nullptr;
  const std::vector<V2f>* normal_uv = nullptr;
  // With a base colour texture: its ReflectivityMap (the material index),
  // and per triangle the gradients of u and v in the world (for any dP on
  // the triangle's plane, du = uv_gradient[t][0] . dP, dv = [1] . dP).
  int reflectivity_map = -1;
  const FootprintFilter* filter = nullptr;  // Footprint filtering only
  std::vector<std::array<V3f, 2>> uv_gradient;
  // Vertex normals are interpolated only where they differ from the face
  // normal somewhere in the mesh: flat-shaded meshes use Embree's Ng.
  bool smooth = false;
};

bool has_smooth_normals(const Mesh& m) {
  if (m.normals.size() != m.positions.size()) return false;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const V3d& a = m.positions[m.indices[t]];
    const V3d face = (m.positions[m.indices[t + 1]] - a).cross(m.positions[m.indices[t + 2]] - a);
    const double len = face.length();
    if (len == 0.0) continue;
    const V3d f = face / len;
    for (int k = 0; k < 3; ++k) {
      const V3f& n = m.normals[m.indices[t + k]];
      if (std::fabs(f.x * n.x + f.y * n.y + f.z * n.z) < 1.0 - 1e-6) return true;
    }
  }
  return false;
}

template <typename T>
T barycentric(const std::vector<T>& v, const std::uint32_t* tri, float u, float w) {
  return v[tri[0]] * (1.0f - u - w) + v[tri[1]] * u + v[tri[2]] * w;
}

const std::vector<V2f>* texcoord_set(const Mesh& mesh, int set) {
  if (set < 0 || static_cast<std::size_t>(set) >= mesh.texcoords.size()) return nullptr;
  const auto& uv = mesh.texcoords[static_cast<std::size_t>(set)];
  return uv.size() == mesh.positions.size() ? &uv : nullptr;
}

// Per triangle, the world gradients of the texture coordinate on the
// triangle's plane: with edges e1, e2 and their uv changes d1, d2, a step
// dP = alpha e1 + beta e2 changes uv by alpha d1 + beta d2, and (alpha, beta)
// solves the 2 x 2 Gram system of the edges. A degenerate triangle (or UV
// triangle) gets zero gradients: lookups there are point lookups.
std::vector<std::array<V3f, 2>> uv_gradients(const Mesh& m, const std::vector<V2f>& uv) {
  std::vector<std::array<V3f, 2>> g(m.indices.size() / 3);
  for (std::size_t t = 0; t < g.size(); ++t) {
    const std::uint32_t* tri = &m.indices[3 * t];
    const V3d e1 = m.positions[tri[1]] - m.positions[tri[0]], e2 = m.positions[tri[2]] - m.positions[tri[0]];
    const double g11 = e1.dot(e1), g12 = e1.dot(e2), g22 = e2.dot(e2);
    const double det = g11 * g22 - g12 * g12;
    g[t] = {V3f(0.0f), V3f(0.0f)};
    if (!(det > 1e-12 * g11 * g22)) continue;
    const V2f d1 = uv[tri[1]] - uv[tri[0]], d2 = uv[tri[2]] - uv[tri[0]];
    for (int k = 0; k < 2; ++k) {
      const double a = d1[k], b = d2[k];
      const V3d grad = e1 * ((a * g22 - b * g12) / det) + e2 * ((b * g11 - a * g12) / det);
      g[t][static_cast<std::size_t>(k)] = V3f(static_cast<float>(grad.x), static_cast<float>(grad.y),
                                              static_cast<float>(grad.z));
    }
  }
  return g;
}

struct Bounds {
  V3d lo{std::numeric_limits<double>::infinity()}, hi{-std::numeric_limits<double>::infinity()};
  void extend(const V3d& p) {
    lo = V3d(std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z));
    hi = V3d(std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z));
  }
  bool empty() const { return !(lo.x <= hi.x); }
};

Bounds bounds_of(const Mesh& m) {
  Bounds b;
  for (const V3d& p : m.positions) b.extend(p);
  return b;
}

}  // namespace

struct RayCaster::Impl {
  const Scene& scene;
  RTCDevice device = nullptr;
  RTCScene rtc_scene = nullptr;
  // Geometry is stored relative to this point (the scene's bounding-box
  // centre) so that scenes far from the world origin keep single-precision
  // accuracy near the sensor.
  V3d origin{0.0, 0.0, 0.0};
  std::vector<MeshShading> shading;  // indexed by Embree geometry id
  // Samplers of the textures the cast meshes' materials read, by scene
  // texture index (unused ones stay empty). They read the scene's texels in
  // place: a run holds each texture once.
  std::vector<TextureSampler> samplers;
  // Footprint filtering: the mip-mapped textures, by scene texture index
  // (built only for the base colour textures of cast meshes), and every
  // material's ReflectivityMap.
  TextureFilter filter;
  std::vector<FootprintFilter> filters;
  std::vector<ReflectivityMap> maps;
  bool textured = false;

  std::vector<std::size_t> cast_indices;  // scene mesh indices in the acceleration structure

  Impl(const Scene& s, const std::vector<char>* include, EmbreeIsa isa, TextureFilter texture_filter)
      : scene(s), filter(texture_filter) {
    // Embree only builds; casting runs on TBB threads.
    const std::string config =
        isa == EmbreeIsa::Auto ? "threads=0" : std::string("threads=0,max_isa=") + embree_isa_name(isa);
    device = rtcNewDevice(config.c_str());
    if (!device)
      throw std::runtime_error("embree: cannot create device (error " +
                               std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))) + ")");
    rtcSetDeviceErrorFunction(device, embree_error, nullptr);
    rtc_scene = rtcNewScene(device);
    rtcSetSceneFlags(rtc_scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(rtc_scene, RTC_BUILD_QUALITY_HIGH);

    Bounds all;
    for (const Mesh& m : scene.meshes)
      for (const V3d& p : m.positions) all.extend(p);
    if (!all.empty()) origin = (all.lo + all.hi) * 0.5;
    samplers.resize(scene.textures.size());
    filters.resize(scene.textures.size());
    maps.resize(scene.materials.size());

    for (std::size_t mesh_index = 0; mesh_index < scene.meshes.size(); ++mesh_index) {
      const Mesh& m = scene.meshes[mesh_index];
      if (m.indices.size() < 3 || m.positions.empty()) continue;
      if (include && mesh_index < include->size() && !(*include)[mesh_index]) continue;
      cast_indices.push_back(mesh_index);
      RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                   3 * sizeof(float), m.positions.size()));
      auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                     3 * sizeof(unsigned), m.indices.size() / 3));
      if (!vertices || !indices) {
        rtcReleaseGeometry(geom);
        throw std::runtime_error("embree: cannot allocate geometry buffers for " + m.name);
      }
      for (std::size_t i = 0; i < m.positions.size(); ++i) {
        const V3d p = m.positions[i] - origin;
        vertices[3 * i + 0] = static_cast<float>(p.x);
        vertices[3 * i + 1] = static_cast<float>(p.y);
        vertices[3 * i + 2] = static_cast<float>(p.z);
      }
      std::copy(m.indices.begin(), m.indices.begin() + (m.indices.size() / 3) * 3, indices);
      rtcCommitGeometry(geom);
      const unsigned id = rtcAttachGeometry(rtc_scene, geom);
      rtcReleaseGeometry(geom);  // the scene owns it now

      if (shading.size() <= id) shading.resize(id + 1);
      MeshShading& sh = shading[id];
      sh.mesh = &m;
      sh.scene_index = static_cast<std::uint32_t>(mesh_index);
      sh.smooth = has_smooth_normals(m);
      if (m.material >= 0 && static_cast<std::size_t>(m.material) < scene.materials.size()) {
        const Material& mat = scene.materials[static_cast<std::size_t>(m.material)];
        sh.material = &mat;
        auto texture = [&](int index) -> const TextureSampler* {
          if (index < 0 || static_cast<std::size_t>(index) >= scene.textures.size()) return nullptr;
          TextureSampler& s = samplers[static_cast<std::size_t>(index)];
          if (s.channels() == 0) s = TextureSampler(scene.textures[static_cast<std::size_t>(index)]);
          return s.channels() > 0 ? &s : nullptr;
        };
        sh.base_color = texture(mat.base_color_texture);
        sh.base_uv = texcoord_set(m, mat.base_color_texcoord);
        if (!sh.base_uv) sh.base_color = nullptr;
        maps[static_cast<std::size_t>(m.material)].factor = mat.base_color_red;
        if (sh.base_color) {
          textured = true;
          sh.reflectivity_map = m.material;
          // Footprints only: point lookups need no uv gradients nor mip-maps.
          if (filter == TextureFilter::Footprint) {
            sh.uv_gradient = uv_gradients(m, *sh.base_uv);
            FootprintFilter& f = filters[static_cast<std::size_t>(mat.base_color_texture)];
            if (f.empty()) f = FootprintFilter(scene.textures[static_cast<std::size_t>(mat.base_color_texture)]);
            sh.filter = &f;
            maps[static_cast<std::size_t>(m.material)].texture = &f;
          }
        }
        sh.normal_map = texture(mat.normal_texture);
        sh.normal_uv = texcoord_set(m, mat.normal_texcoord);
        if (!sh.normal_uv || (sh.normal_map && sh.normal_map->channels() < 3)) sh.normal_map = nullptr;
      }
    }
    rtcCommitScene(rtc_scene);
  }

  ~Impl() {
    if (rtc_scene) rtcReleaseScene(rtc_scene);
    if (device) rtcReleaseDevice(device);
  }

  // World-frame ray set-up of one frame.
  struct Frame {
    Imath::M33d rotation;  // body -> world
    float r[3][3];         // the same in float, for the packet set-up loop
    V3f org;               // sensor position relative to `origin`
    float tfar;
    // A body-frame direction in the world (Imath matrices act on row
    // vectors: world = body * M), in float: cast_packet applies it to a
    // packet's lanes in a loop the compiler vectorises.
    V3f world(const V3f& body) const {
      return V3f(body.x * r[0][0] + body.y * r[1][0] + body.z * r[2][0],
                 body.x * r[0][1] + body.y * r[1][1] + body.z * r[2][1],
                 body.x * r[0][2] + body.y * r[1][2] + body.z * r[2][2]);
    }
  };

  Frame frame_for(const Pose& pose, float tfar) const {
    Imath::Quatd q = pose.orientation;
    const double n = q.length();
    if (n > 0.0) q /= n;
    Frame f;
    f.rotation = q.toMatrix33();
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) f.r[a][b] = static_cast<float>(f.rotation[a][b]);
    const V3d o = pose.position - origin;
    f.org = V3f(static_cast<float>(o.x), static_cast<float>(o.y), static_cast<float>(o.z));
    f.tfar = tfar;
    return f;
  }

  // How a hit's texture coordinate moves per radian of the ray's elevation
  // and azimuth, in the body frame. The ray of body direction d(theta, phi)
  // = (cos phi cos theta, cos phi sin theta, sin phi) meets the hit's plane
  // (normal n) at P = R d, R = p / (d . n); a change dd of direction moves
  // the hit by dP = R (dd - d (dd . n) / (d . n)), on the plane, and the
  // triangle's uv gradients g turn that into du = g . dP. Here dd/dtheta =
  // (-d_y, d_x, 0) and dd/dphi = (-sin phi cos theta, -sin phi sin theta,
  // cos phi), both read off d itself. The triangle's gradients and normal in
  // the body frame are computed once for the hits on it (TriangleFrame).
  struct TriangleFrame {
    unsigned geom = RTC_INVALID_GEOMETRY_ID, prim = RTC_INVALID_GEOMETRY_ID;
    V3f g0{0.0f}, g1{0.0f}, n{0.0f};  // body frame
    float grazing = 0.0f;             // 1e-12 |n|: a smaller |d . n| is grazing
    void update(const MeshShading& sh, unsigned geom_id, unsigned prim_id, const V3f& ng_world,
                const Imath::M33d& to_body) {
      if (geom_id == geom && prim_id == prim) return;
      geom = geom_id;
      prim = prim_id;
      const std::array<V3f, 2>& g = sh.uv_gradient[prim_id];
      const auto body = [&](const V3f& w) {
        const V3d b = V3d(w.x, w.y, w.z) * to_body;
        return V3f(static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z));
      };
      g0 = body(g[0]);
      g1 = body(g[1]);
      n = body(ng_world);
      grazing = 1e-12f * n.length();
    }
  };

  // Per lane of a packet, what the texture-coordinate derivatives read: the
  // ray's body direction and range and its triangle's frame, lane by lane
  // (structure of arrays), so that the derivatives of all lanes are computed
  // in one loop the compiler vectorises. Lanes without a textured hit carry
  // whatever they held: their results are not read.
  struct LaneFrames {
    float n[3][kPacket], g0[3][kPacket], g1[3][kPacket], grazing[kPacket];
    void set(int k, const TriangleFrame& t) {
      for (int a = 0; a < 3; ++a) {
        n[a][k] = t.n[a];
        g0[a][k] = t.g0[a];
        g1[a][k] = t.g1[a];
      }
      grazing[k] = t.grazing;
    }
  };
  // Whether Imath's length() of v scales it first (|v|^2 below twice the
  // smallest normal float): the lane loops' plain square root would differ.
  static bool tiny(const V3f& v) { return v.dot(v) < 2.0f * std::numeric_limits<float>::min(); }

  struct LaneDerivatives {
    float dphi[2][kPacket], dtheta[2][kPacket];
  };
  // Grazing or degenerate lanes get zero derivatives. Every lane's arithmetic
  // is done (divisions by zero included) and the result selected, which is
  // what lets the loop vectorise; the operations are those of the scalar
  // formula above, in its order, so each lane's result is bit for bit the
  // scalar one.
  static void texcoord_derivatives(const float* dx_, const float* dy_, const float* dz_, const float* range,
                                   const LaneFrames& t, LaneDerivatives& out) {
    for (int k = 0; k < kPacket; ++k) {
      const float dx = dx_[k], dy = dy_[k], dz = dz_[k];
      const float nx = t.n[0][k], ny = t.n[1][k], nz = t.n[2][k];
      const float dn = dx * nx + dy * ny + dz * nz;
      const float horizontal = std::sqrt(dx * dx + dy * dy);
      const bool usable = std::fabs(dn) > t.grazing[k] && horizontal > 0.0f;
      const float s = dz / horizontal;
      // The two directional derivatives of d dotted with a body vector v.
      const auto along_theta = [&](float vx, float vy) { return dx * vy - dy * vx; };
      const auto along_phi = [&](float vx, float vy, float vz) { return horizontal * vz - s * (dx * vx + dy * vy); };
      const float k_theta = along_theta(nx, ny) / dn, k_phi = along_phi(nx, ny, nz) / dn;
      const float* g[2][3] = {{t.g0[0], t.g0[1], t.g0[2]}, {t.g1[0], t.g1[1], t.g1[2]}};
      for (int c = 0; c < 2; ++c) {
        const float gx = g[c][0][k], gy = g[c][1][k], gz = g[c][2][k];
        const float gd = gx * dx + gy * dy + gz * dz;
        const float dtheta = (along_theta(gx, gy) - gd * k_theta) * range[k];
        const float dphi = (along_phi(gx, gy, gz) - gd * k_phi) * range[k];
        out.dtheta[c][k] = usable ? dtheta : 0.0f;
        out.dphi[c][k] = usable ? dphi : 0.0f;
      }
    }
  }

  // One packet of the pattern: up to kPacket rays of column `col`, from row
  // `row0` down, with their pattern indices in `index`.
  struct Packet {
    RTCRayHit16 rh;
    int valid[kPacket];
    std::size_t index[kPacket];
    float body[3][kPacket];  // the lanes' directions in the body frame (the pattern's)
    int count = 0;
  };

  // Packets are numbered chunk-major: packet p covers rows [16 c, 16 c + 16)
  // of column p % columns, with c = p / columns, so consecutive packets are
  // neighbouring columns (and write neighbouring layer entries). A pattern
  // of one row (an edge refinement's bisection step: a ray per jump) is
  // packed along its row instead, columns [16 p, 16 p + 16): down the
  // columns every packet would hold one ray, and Embree would trace sixteen
  // lanes' worth of packet for it.
  static std::size_t packet_count(const RayPattern& pattern) {
    const std::size_t cols = static_cast<std::size_t>(pattern.columns());
    if (pattern.rows == 1) return (cols + kPacket - 1) / kPacket;
    const std::size_t chunks = (static_cast<std::size_t>(pattern.rows) + kPacket - 1) / kPacket;
    return chunks * cols;
  }

  // Fills packet p and casts it.
  void cast_packet(const RayPattern& pattern, const Frame& f, std::size_t p, embree::RayQuery& query,
                   Packet& pk) const {
    const std::size_t cols = static_cast<std::size_t>(pattern.columns());
    const bool along_row = pattern.rows == 1;
    // The pattern index of lane 0 and the step from lane to lane.
    const std::size_t first = along_row ? p * kPacket : (p / cols) * kPacket * cols + p % cols;
    const std::size_t stride = along_row ? 1 : cols;
    const std::size_t lanes = along_row ? cols - first : static_cast<std::size_t>(pattern.rows) - (p / cols) * kPacket;
    pk.count = static_cast<int>(std::min<std::size_t>(kPacket, lanes));
    RTCRay16& ray = pk.rh.ray;
    // The lanes' body directions first (strided reads down the column), then
    // the set-up itself in loops over the lanes that the compiler vectorises.
    for (int k = 0; k < kPacket; ++k) {
      // Lanes past the column's (row's) end repeat its last ray, masked off.
      const std::size_t i = first + static_cast<std::size_t>(std::min(k, pk.count - 1)) * stride;
      pk.index[k] = i;
      pk.valid[k] = k < pk.count ? -1 : 0;
      const V3f& d = pattern.directions[i];
      pk.body[0][k] = d.x;
      pk.body[1][k] = d.y;
      pk.body[2][k] = d.z;
    }
    for (int k = 0; k < kPacket; ++k) {
      const V3f d = f.world(V3f(pk.body[0][k], pk.body[1][k], pk.body[2][k]));
      ray.dir_x[k] = d.x;
      ray.dir_y[k] = d.y;
      ray.dir_z[k] = d.z;
    }
    for (int k = 0; k < kPacket; ++k) {
      ray.org_x[k] = f.org.x;
      ray.org_y[k] = f.org.y;
      ray.org_z[k] = f.org.z;
      ray.tnear[k] = 0.0f;
      ray.tfar[k] = f.tfar;
      ray.time[k] = 0.0f;
    }
    for (int k = 0; k < kPacket; ++k) {
      ray.mask[k] = 0xFFFFFFFFu;
      ray.flags[k] = 0;
      pk.rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      pk.rh.hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
      pk.rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    query.intersect16(pk.valid, rtc_scene, pk.rh);
  }
};

RayCaster::RayCaster(const Scene& scene, const std::vector<char>* cast_meshes, EmbreeIsa isa, TextureFilter filter)
    : impl_(std::make_unique<Impl>(scene, cast_meshes, isa, filter)) {}

namespace {

constexpr std::pair<EmbreeIsa, const char*> kIsaNames[] = {
    {EmbreeIsa::Auto, "auto"}, {EmbreeIsa::Sse2, "sse2"}, {EmbreeIsa::Sse42, "sse4.2"},
    {EmbreeIsa::Avx, "avx"},   {EmbreeIsa::Avx2, "avx2"}, {EmbreeIsa::Avx512, "avx512"}};

// Whether the CPU has `isa` as Embree 3 and 4 define it (AVX-512: the Skylake-X
// set F, CD, DQ, BW and VL; AVX2 with FMA, BMI1 and BMI2).
bool cpu_has(EmbreeIsa isa) {
  __builtin_cpu_init();
  switch (isa) {
    case EmbreeIsa::Avx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && cpu_has(EmbreeIsa::Avx2);
    case EmbreeIsa::Avx2:
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && __builtin_cpu_supports("bmi") &&
             __builtin_cpu_supports("bmi2") && cpu_has(EmbreeIsa::Avx);
    case EmbreeIsa::Avx:
      return __builtin_cpu_supports("avx") && cpu_has(EmbreeIsa::Sse42);
    case EmbreeIsa::Sse42:
      return __builtin_cpu_supports("sse4.2");
    default:
      return true;  // SSE2 is part of x86-64
  }
}

}  // namespace

const char* embree_isa_name(EmbreeIsa isa) {
  for (const auto& [value, name] : kIsaNames)
    if (value == isa) return name;
  return "auto";
}

std::vector<std::string> embree_isa_names() {
  std::vector<std::string> names;
  for (const auto& [value, name] : kIsaNames) names.emplace_back(name);
  return names;
}

bool parse_embree_isa(const std::string& name, EmbreeIsa& out) {
  for (const auto& [value, text] : kIsaNames)
    if (name == text) {
      out = value;
      return true;
    }
  return false;
}

EmbreeIsa embree_isa_used(EmbreeIsa cap) {
  constexpr EmbreeIsa kDescending[] = {EmbreeIsa::Avx512, EmbreeIsa::Avx2, EmbreeIsa::Avx, EmbreeIsa::Sse42};
  for (EmbreeIsa isa : kDescending)
    if ((cap == EmbreeIsa::Auto || static_cast<int>(isa) <= static_cast<int>(cap)) && cpu_has(isa)) return isa;
  return EmbreeIsa::Sse2;
}

std::size_t RayCaster::meshes_cast() const { return impl_->cast_indices.size(); }
const std::vector<std::size_t>& RayCaster::cast_mesh_indices() const { return impl_->cast_indices; }
const Imath::V3d& RayCaster::origin() const { return impl_->origin; }
bool RayCaster::has_reflectivity_textures() const { return impl_->textured; }
const std::vector<ReflectivityMap>& RayCaster::reflectivity_maps() const { return impl_->maps; }

std::vector<char> meshes_within_reach(const Scene& scene, const std::vector<const Pose*>& poses, double reach) {
  std::vector<char> within(scene.meshes.size(), 0);
  const double reach2 = reach * reach;
  for (std::size_t i = 0; i < scene.meshes.size(); ++i) {
    const Bounds b = bounds_of(scene.meshes[i]);
    if (b.empty()) continue;
    for (const Pose* pose : poses) {
      const V3d& c = pose->position;
      double d2 = 0.0;
      for (int k = 0; k < 3; ++k) {
        const double gap = c[k] < b.lo[k] ? b.lo[k] - c[k] : (c[k] > b.hi[k] ? c[k] - b.hi[k] : 0.0);
        d2 += gap * gap;
      }
      if (!(d2 > reach2)) {  // NaN-safe: keep the mesh when in doubt
        within[i] = 1;
        break;
      }
    }
  }
  return within;
}
RayCaster::~RayCaster() = default;

namespace {

// Calls f(first, count) for each run of equal keys[0..n) (a run of queued
// lookups into one texture), in order.
template <class Key, class F>
void for_each_run(const Key* keys, int n, F&& f) {
  for (int j = 0, end; j < n; j = end) {
    for (end = j + 1; end < n && keys[end] == keys[j];) ++end;
    f(j, end - j);
  }
}

// The farthest range a run can use: hits beyond it never reach the image.
float cast_limit(const RayPattern& pattern) {
  return pattern.range_limit_m > 0.0f ? pattern.range_limit_m : std::numeric_limits<float>::infinity();
}

}  // namespace

void RayCaster::cast(const Pose& pose, const RayPattern& pattern, const LayerRequest& request, RayLayers& out) const {
  const Impl& im = *impl_;
  const std::size_t n = pattern.size();
  out.rows = pattern.rows;
  out.cols = pattern.columns();
  // Every entry is written below, hit or miss: the buffers are only sized
  // (a no-op from frame to frame), not cleared first.
  auto sized = [n](auto& v, bool wanted) {
    if (wanted)
      v.resize(n);
    else
      v.clear(), v.shrink_to_fit();
  };
  sized(out.range, true);
  sized(out.hit, true);
  sized(out.reflectivity, request.reflectivity);
  sized(out.incidence, request.incidence);
  sized(out.normal, request.normal);
  sized(out.surface_id, request.surface_id);
  // Both need the uv gradients and mip-maps, built for the Footprint filter only.
  const bool footprint_layers = request.texture_footprint && im.textured && im.filter == TextureFilter::Footprint;
  sized(out.reflectivity_map, footprint_layers);
  sized(out.texcoord, footprint_layers);
  sized(out.texcoord_dphi, footprint_layers);
  sized(out.texcoord_dtheta, footprint_layers);
  // Texture coordinates and their derivatives are needed for the footprint
  // layers or for filtering each ray's own lookup.
  const bool filtered = request.reflectivity && request.filtered_reflectivity && im.filter == TextureFilter::Footprint;
  const bool need_uv_derivatives = footprint_layers || filtered;
  const float column_width = pattern.column_width_rad;

  const Impl::Frame f = im.frame_for(pose, cast_limit(pattern));
  const Imath::M33d to_body = f.rotation.transposed();  // world -> body (the rotation's inverse)
  const bool need_normal = request.incidence || request.normal;

  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, Impl::packet_count(pattern), kPacketsPerTile),
                    [&](const tbb::blocked_range<std::size_t>& r) {
    embree::RayQuery query(/*coherent=*/true);
    // Zeroed once: Embree leaves the hit fields of missed lanes as they were,
    // and the lane loops below read every lane.
    Impl::Packet pk{};
    // Per packet: first what every lane needs, in loops over all lanes that
    // the compiler vectorises (the geometric incidence, the unit normal and
    // its body-frame copy facing the sonar, the texture coordinate and its
    // derivatives); then each hit's entries, lane by lane. Texture lookups
    // are queued and made together, a run of lookups into one texture at a
    // time (TextureSampler::red_many vectorises their arithmetic). Only lanes
    // on smooth or normal-mapped meshes take the per-lane shading path below.
    constexpr int kQueue = kPacket * static_cast<int>(kPacketsPerTile);
    float incidence[kPacket];
    float unit[3][kPacket], facing[3][kPacket];  // the unit normal, world and body frame (facing the sonar)
    float corner[3][2][kPacket], uv[2][kPacket];  // the triangle's texture coordinates, the hit's
    bool textured_hit[kPacket];
    Impl::LaneFrames frames;
    Impl::LaneDerivatives derivatives;
    float factor[kQueue], texel[kQueue];
    V2f texcoord[kQueue];
    const TextureSampler* sampler[kQueue];
    std::size_t textured[kQueue];
    int lookups = 0;
    // Footprint means (filtered lookups) are queued alike, a run into one
    // texture's filter at a time (FootprintFilter's batch average: eight
    // footprints side by side, the same values).
    const FootprintFilter* filter[kQueue];
    FootprintFilter::Footprint footprint[kQueue];
    float filter_factor[kQueue], mean[kQueue];
    std::size_t filtered_at[kQueue];
    int means = 0;
    Impl::TriangleFrame triangle;  // of the last textured hit
    const auto flush = [&] {
      for_each_run(sampler, lookups, [&](int j, int count) { sampler[j]->red_many(texcoord + j, count, texel + j); });
      for (int j = 0; j < lookups; ++j) out.reflectivity[textured[j]] = factor[j] * texel[j];
      lookups = 0;
      for_each_run(filter, means, [&](int j, int count) {
        filter[j]->average(footprint + j, static_cast<std::size_t>(count), mean + j);
      });
      for (int j = 0; j < means; ++j) out.reflectivity[filtered_at[j]] = filter_factor[j] * mean[j];
      means = 0;
    };
    for (std::size_t packet = r.begin(); packet != r.end(); ++packet) {
      if (lookups + kPacket > kQueue || means + kPacket > kQueue) flush();
      im.cast_packet(pattern, f, packet, query, pk);
      const RTCHit16& hit = pk.rh.hit;
      const RTCRay16& ray = pk.rh.ray;
      for (int k = 0; k < kPacket; ++k) {
        const float nx = hit.Ng_x[k], ny = hit.Ng_y[k], nz = hit.Ng_z[k];
        const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
        const float dot = nx * ray.dir_x[k] + ny * ray.dir_y[k] + nz * ray.dir_z[k];
        // A degenerate normal counts as +z, as below.
        const float c = len > 0.0f ? std::fabs(dot) / len : std::fabs(ray.dir_z[k]);
        incidence[k] = std::min(c, 1.0f);
      }
      // Ng / |Ng| as Imath's normalisation computes it, but for normals so
      // short that Imath scales them first (tiny_normal: redone per lane),
      // when the run keeps normals; else only shaded lanes need it, per lane.
      if (request.normal)
        for (int k = 0; k < kPacket; ++k) {
          const float nx = hit.Ng_x[k], ny = hit.Ng_y[k], nz = hit.Ng_z[k];
          const float len = std::sqrt(nx * nx + ny * ny + nz * nz);
          const bool usable = len > 0.0f;
          unit[0][k] = usable ? nx / len : 0.0f;
          unit[1][k] = usable ? ny / len : 0.0f;
          unit[2][k] = usable ? nz / len : 1.0f;
        }
      if (request.normal)
        for (int k = 0; k < kPacket; ++k) {
          const float ux = unit[0][k], uy = unit[1][k], uz = unit[2][k];
          const bool away = ux * ray.dir_x[k] + uy * ray.dir_y[k] + uz * ray.dir_z[k] > 0.0f;
          const double x = away ? -ux : ux, y = away ? -uy : uy, z = away ? -uz : uz;
          for (int a = 0; a < 3; ++a)
            facing[a][k] = static_cast<float>(x * to_body[0][a] + y * to_body[1][a] + z * to_body[2][a]);
        }
      // The corners' texture coordinates of the textured hits (and their
      // triangles' frames), then every lane's barycentric mix and derivatives.
      bool any_textured = false;
      for (int k = 0; k < kPacket; ++k) {
        textured_hit[k] = false;
        if (k >= pk.count || hit.geomID[k] == RTC_INVALID_GEOMETRY_ID || !request.reflectivity) continue;
        const MeshShading& sh = im.shading[hit.geomID[k]];
        if (!sh.base_color) continue;
        textured_hit[k] = any_textured = true;
        const std::uint32_t* tri = &sh.mesh->indices[3 * static_cast<std::size_t>(hit.primID[k])];
        for (int c = 0; c < 3; ++c) {
          const V2f& t = (*sh.base_uv)[tri[c]];
          corner[c][0][k] = t.x;
          corner[c][1][k] = t.y;
        }
        if (need_uv_derivatives) {
          triangle.update(sh, hit.geomID[k], hit.primID[k], V3f(hit.Ng_x[k], hit.Ng_y[k], hit.Ng_z[k]), to_body);
          frames.set(k, triangle);
        }
      }
      if (any_textured) {
        for (int k = 0; k < kPacket; ++k) {
          const float u = hit.u[k], w = hit.v[k], v0 = 1.0f - u - w;
          for (int a = 0; a < 2; ++a) uv[a][k] = corner[0][a][k] * v0 + corner[1][a][k] * u + corner[2][a][k] * w;
        }
        if (need_uv_derivatives)
          Impl::texcoord_derivatives(pk.body[0], pk.body[1], pk.body[2], ray.tfar, frames, derivatives);
      }
      for (int k = 0; k < pk.count; ++k) {
        const std::size_t i = pk.index[k];
        if (hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
          out.hit[i] = 0;
          out.range[i] = 0.0f;
          if (request.reflectivity) out.reflectivity[i] = 0.0f;
          if (request.incidence) out.incidence[i] = 0.0f;
          if (request.normal) out.normal[i] = V3f(0.0f);
          if (request.surface_id) out.surface_id[i] = 0;
          if (footprint_layers) out.reflectivity_map[i] = -1;
          continue;
        }
        out.hit[i] = 1;
        out.range[i] = ray.tfar[k];  // directions are unit: t is the Euclidean range
        const MeshShading& sh = im.shading[hit.geomID[k]];

        if (request.reflectivity) {
          const float c = sh.material ? sh.material->base_color_red : 1.0f;
          if (textured_hit[k]) {
            const V2f at(uv[0][k], uv[1][k]);
            bool looked_up = false;
            if (need_uv_derivatives) {
              const V2f uv_dphi(derivatives.dphi[0][k], derivatives.dphi[1][k]);
              const V2f uv_dtheta(derivatives.dtheta[0][k], derivatives.dtheta[1][k]);
              if (footprint_layers) {
                out.reflectivity_map[i] = sh.reflectivity_map;
                out.texcoord[i] = at;
                out.texcoord_dphi[i] = uv_dphi;
                out.texcoord_dtheta[i] = uv_dtheta;
              }
              if (filtered) {
                const float extent = pattern.elevation_upper_rad[i] - pattern.elevation_lower_rad[i];
                filter[means] = sh.filter;
                footprint[means] = {at, uv_dphi * extent, uv_dtheta * column_width};
                filter_factor[means] = c;
                filtered_at[means++] = i;
                looked_up = true;
              }
            }
            if (!looked_up) {  // the bilinear value at the hit, queued
              factor[lookups] = c;
              texcoord[lookups] = at;
              sampler[lookups] = sh.base_color;
              textured[lookups++] = i;
            }
          } else {
            out.reflectivity[i] = c;
            if (footprint_layers) out.reflectivity_map[i] = -1;
          }
        }
        if (request.surface_id) out.surface_id[i] = sh.scene_index;
        if (!need_normal) continue;
        const bool shaded = sh.smooth || sh.normal_map;
        if (!request.normal && !shaded) {
          out.incidence[i] = incidence[k];
          continue;
        }

        const V3f dir(ray.dir_x[k], ray.dir_y[k], ray.dir_z[k]);
        const bool tiny_normal = Impl::tiny(V3f(hit.Ng_x[k], hit.Ng_y[k], hit.Ng_z[k]));
        V3f ng(hit.Ng_x[k], hit.Ng_y[k], hit.Ng_z[k]);
        if (request.normal && !tiny_normal) {
          ng = V3f(unit[0][k], unit[1][k], unit[2][k]);
        } else {
          const float ng_len = ng.length();
          ng = ng_len > 0.0f ? ng / ng_len : V3f(0.0f, 0.0f, 1.0f);
        }
        if (request.normal) {
          if (tiny_normal) {
            const V3f away = ng.dot(dir) > 0.0f ? -ng : ng;
            const V3d b = V3d(away.x, away.y, away.z) * to_body;
            out.normal[i] = V3f(static_cast<float>(b.x), static_cast<float>(b.y), static_cast<float>(b.z));
          } else {
            out.normal[i] = V3f(facing[0][k], facing[1][k], facing[2][k]);
          }
        }
        if (!request.incidence) continue;
        if (!shaded) {
          out.incidence[i] = incidence[k];
          continue;
        }

        const std::uint32_t* tri = &sh.mesh->indices[3 * static_cast<std::size_t>(hit.primID[k])];
        const float u = hit.u[k], w = hit.v[k];
        V3f n = ng;
        if (sh.smooth) {
          const V3f s = barycentric(sh.mesh->normals, tri, u, w);
          const float len = s.length();
          if (len > 0.0f) n = s / len;
        }
        if (sh.normal_map) {
          // Tangent frame from the mesh's tangents or, without them, from the
          // triangle's UV derivatives.
          const std::vector<V2f>& uv = *sh.normal_uv;
          V3f t(0.0f);
          float handed = 1.0f;
          const auto& vt = sh.mesh->tangents;
          if (vt.size() == sh.mesh->positions.size()) {
            const Imath::V4f t4 = barycentric(vt, tri, u, w);
            t = V3f(t4.x, t4.y, t4.z);
            handed = t4.w < 0.0f ? -1.0f : 1.0f;
          } else {
            // dp/du and dp/dv of the triangle; glTF's v runs down the image, so
            // the normal map's green (+y) axis points along -dp/dv.
            const V3d& p0 = sh.mesh->positions[tri[0]];
            const V3d e1 = sh.mesh->positions[tri[1]] - p0, e2 = sh.mesh->positions[tri[2]] - p0;
            const V2f d1 = uv[tri[1]] - uv[tri[0]], d2 = uv[tri[2]] - uv[tri[0]];
            const double det = static_cast<double>(d1.x) * d2.y - static_cast<double>(d2.x) * d1.y;
            if (det != 0.0) {
              const V3d dpdu = (e1 * d2.y - e2 * d1.y) / det;
              const V3d dpdv = (e2 * d1.x - e1 * d2.x) / det;
              t = V3f(static_cast<float>(dpdu.x), static_cast<float>(dpdu.y), static_cast<float>(dpdu.z));
              const V3f green(static_cast<float>(-dpdv.x), static_cast<float>(-dpdv.y), static_cast<float>(-dpdv.z));
              handed = n.cross(t).dot(green) < 0.0f ? -1.0f : 1.0f;
            }
          }
          t -= n * n.dot(t);  // Gram-Schmidt against the normal
          const float tl = t.length();
          if (tl > 1e-12f) {
            t /= tl;
            const V3f b = n.cross(t) * handed;
            const V3f m = sh.normal_map->rgb(barycentric(uv, tri, u, w)) * 2.0f - V3f(1.0f);
            const float scale = sh.material->normal_scale;
            const V3f p = t * (m.x * scale) + b * (m.y * scale) + n * m.z;
            const float pl = p.length();
            if (pl > 1e-12f) n = p / pl;
          }
        }
        // The pattern's directions are unit and the rotation keeps them so.
        out.incidence[i] = std::min(std::fabs(n.dot(dir)), 1.0f);
      }
    }
    flush();
  });
}

std::size_t RayCaster::cast_bare(const Pose& pose, const RayPattern& pattern) const {
  const Impl& im = *impl_;
  const Impl::Frame f = im.frame_for(pose, cast_limit(pattern));
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, Impl::packet_count(pattern), kPacketsPerTile), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t hits) {
        embree::RayQuery query(/*coherent=*/true);
        Impl::Packet pk;
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
          im.cast_packet(pattern, f, p, query, pk);
          for (int k = 0; k < pk.count; ++k) hits += pk.rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        }
        return hits;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
}

std::size_t RayCaster::cast_bare_single(const Pose& pose, const RayPattern& pattern) const {
  const Impl& im = *impl_;
  const Impl::Frame f = im.frame_for(pose, cast_limit(pattern));
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, pattern.size(), kPacket * kPacketsPerTile), std::size_t{0},
      [&](const tbb::blocked_range<std::size_t>& r, std::size_t hits) {
        embree::RayQuery query(/*coherent=*/false);
        for (std::size_t i = r.begin(); i != r.end(); ++i) {
          const V3f d = f.world(pattern.directions[i]);
          RTCRayHit rh;
          rh.ray.org_x = f.org.x;
          rh.ray.org_y = f.org.y;
          rh.ray.org_z = f.org.z;
          rh.ray.dir_x = d.x;
          rh.ray.dir_y = d.y;
          rh.ray.dir_z = d.z;
          rh.ray.tnear = 0.0f;
          rh.ray.tfar = f.tfar;
          rh.ray.mask = 0xFFFFFFFFu;
          rh.ray.flags = 0;
          rh.ray.time = 0.0f;
          rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
          rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
          rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
          query.intersect1(im.rtc_scene, rh);
          hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        }
        return hits;
      },
      [](std::size_t a, std::size_t b) { return a + b; });
}

}  // namespace sonar
