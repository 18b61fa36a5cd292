#include "gltf/gltf_accessors.h"

#include <algorithm>
#include <cstring>
#include <limits>
#include <type_traits>

namespace sonar::gltf {
namespace {

using tinygltf::Accessor;

const char* type_name(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return "SCALAR";
    case TINYGLTF_TYPE_VEC2: return "VEC2";
    case TINYGLTF_TYPE_VEC3: return "VEC3";
    case TINYGLTF_TYPE_VEC4: return "VEC4";
    case TINYGLTF_TYPE_MAT2: return "MAT2";
    case TINYGLTF_TYPE_MAT3: return "MAT3";
    case TINYGLTF_TYPE_MAT4: return "MAT4";
    default: return "unknown type";
  }
}

const char* component_name(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: return "BYTE";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case TINYGLTF_COMPONENT_TYPE_SHORT: return "SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return "UNSIGNED_INT";
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return "FLOAT";
    default: return "an invalid component type";
  }
}

int component_size(int component_type) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

// An accessor with no bufferView reads as zeros: nothing in the file bounds
// its count, so this does (16 Mi elements, 192 MiB of VEC3 floats).
constexpr std::size_t kMaxElementsWithoutBufferView = std::size_t(1) << 24;

// `count` elements of `element_size` bytes, `stride` apart, starting
// `offset` bytes into a bufferView: all of them inside it.
struct Strided {
  const unsigned char* data = nullptr;  // nullptr: no bufferView (all zeros)
  std::size_t stride = 0;
  std::size_t count = 0;
};

Strided locate(const Context& ctx, int view, std::size_t offset, std::size_t count, std::size_t element_size,
               bool strided, const std::string& where) {
  const Bytes bytes = buffer_view_bytes(ctx, view, where);
  const tinygltf::BufferView& bv = ctx.model.bufferViews[static_cast<std::size_t>(view)];
  std::size_t stride = element_size;
  if (strided && bv.byteStride != 0) {
    if (bv.byteStride < element_size)
      ctx.fail(element("bufferViews", view), "byteStride " + std::to_string(bv.byteStride) +
                                                 " is smaller than the element size " +
                                                 std::to_string(element_size) + " of " + where);
    stride = bv.byteStride;
  }
  // offset + stride * (count - 1) + element_size <= byteLength, without overflow.
  const std::size_t n = count == 0 ? 0 : count - 1;
  const bool fits = offset <= bytes.size && element_size <= bytes.size - offset &&
                    (n == 0 || (bytes.size - offset - element_size) / stride >= n);
  if (!fits)
    ctx.fail(where, std::to_string(count) + " elements of " + std::to_string(element_size) + " bytes (stride " +
                        std::to_string(stride) + ") from byte " + std::to_string(offset) + " overrun " +
                        element("bufferViews", view) + " of " + std::to_string(bytes.size) + " bytes");
  return Strided{bytes.data + offset, stride, count};
}

template <class T>
float to_float(const unsigned char* p, bool normalized) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (std::is_floating_point_v<T>) {
    return v;
  } else {
    if (!normalized) return static_cast<float>(v);
    const float x = static_cast<float>(v) / static_cast<float>(std::numeric_limits<T>::max());
    return std::max(x, -1.0f);
  }
}

template <class T>
void convert_rows(const Strided& s, int components, bool normalized, const std::uint32_t* rows, float* out) {
  for (std::size_t i = 0; i < s.count; ++i) {
    const unsigned char* p = s.data + i * s.stride;
    float* o = out + static_cast<std::size_t>(rows ? rows[i] : i) * components;
    for (int c = 0; c < components; ++c) o[c] = to_float<T>(p + c * sizeof(T), normalized);
  }
}

// rows == nullptr: element i goes to row i; otherwise to row rows[i] (sparse).
void convert(const Strided& s, int component_type, int components, bool normalized, const std::uint32_t* rows,
             float* out) {
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: convert_rows<std::int8_t>(s, components, normalized, rows, out); break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: convert_rows<std::uint8_t>(s, components, normalized, rows, out); break;
    case TINYGLTF_COMPONENT_TYPE_SHORT: convert_rows<std::int16_t>(s, components, normalized, rows, out); break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: convert_rows<std::uint16_t>(s, components, normalized, rows, out); break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: convert_rows<std::uint32_t>(s, components, normalized, rows, out); break;
    default: convert_rows<float>(s, components, normalized, rows, out); break;
  }
}

template <class T>
void widen_rows(const Strided& s, std::uint32_t* out) {
  for (std::size_t i = 0; i < s.count; ++i) {
    T v;
    std::memcpy(&v, s.data + i * s.stride, sizeof v);
    out[i] = v;
  }
}

bool is_index_type(int component_type) {
  return component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
         component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ||
         component_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
}

std::vector<std::uint32_t> widen(const Strided& s, int component_type) {
  std::vector<std::uint32_t> out(s.count);
  switch (component_type) {
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: widen_rows<std::uint8_t>(s, out.data()); break;
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: widen_rows<std::uint16_t>(s, out.data()); break;
    default: widen_rows<std::uint32_t>(s, out.data()); break;
  }
  return out;
}

const Accessor& checked_accessor(const Context& ctx, int index, const std::string& user) {
  check_index(ctx, index, ctx.model.accessors, "accessors", user);
  const Accessor& a = ctx.model.accessors[static_cast<std::size_t>(index)];
  if (component_size(a.componentType) == 0)
    ctx.fail(element("accessors", index), "invalid componentType " + std::to_string(a.componentType));
  if (tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)) <= 0)
    ctx.fail(element("accessors", index), "invalid type");
  if (a.count == 0) ctx.fail(element("accessors", index), "count is 0");
  return a;
}

// Both the dense part and the sparse substitutions, into `out` (resized).
void read_elements(const Context& ctx, int index, const Accessor& a, int components, bool normalized,
                   std::vector<float>& out) {
  const std::string where = element("accessors", index);
  const std::size_t element_size = static_cast<std::size_t>(component_size(a.componentType)) * components;
  // Every size is checked before anything is allocated: the dense part must
  // lie in its bufferView, and an accessor without one (zeros, maybe with
  // sparse substitutions) is held to kMaxElementsWithoutBufferView.
  Strided dense;
  if (a.bufferView >= 0) {
    dense = locate(ctx, a.bufferView, a.byteOffset, a.count, element_size, true, where);
  } else if (a.count > kMaxElementsWithoutBufferView) {
    ctx.fail(where, "count " + std::to_string(a.count) + " without a bufferView is more than the limit of " +
                        std::to_string(kMaxElementsWithoutBufferView) + " elements");
  }
  if (a.count > std::numeric_limits<std::size_t>::max() / sizeof(float) / static_cast<std::size_t>(components))
    ctx.fail(where, "count " + std::to_string(a.count) + " is too large");
  out.assign(a.count * static_cast<std::size_t>(components), 0.0f);
  if (dense.data) convert(dense, a.componentType, components, normalized, nullptr, out.data());
  if (!a.sparse.isSparse) return;
  const std::string sparse = where + ".sparse";
  if (a.sparse.count <= 0 || static_cast<std::size_t>(a.sparse.count) > a.count)
    ctx.fail(sparse, "count " + std::to_string(a.sparse.count) + " must be in [1, " + std::to_string(a.count) + "]");
  if (!is_index_type(a.sparse.indices.componentType))
    ctx.fail(sparse + ".indices", "componentType must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  if (a.sparse.indices.byteOffset < 0 || a.sparse.values.byteOffset < 0)
    ctx.fail(sparse, "negative byteOffset");
  const std::size_t n = static_cast<std::size_t>(a.sparse.count);
  const Strided idx = locate(ctx, a.sparse.indices.bufferView, static_cast<std::size_t>(a.sparse.indices.byteOffset),
                             n, static_cast<std::size_t>(component_size(a.sparse.indices.componentType)), false,
                             sparse + ".indices");
  const std::vector<std::uint32_t> rows = widen(idx, a.sparse.indices.componentType);
  // Checked against the storage the substitutions are written into.
  const std::size_t stored_rows = out.size() / static_cast<std::size_t>(components);
  for (std::uint32_t r : rows)
    if (r >= stored_rows)
      ctx.fail(sparse + ".indices", "index " + std::to_string(r) + " >= count " + std::to_string(stored_rows));
  const Strided values = locate(ctx, a.sparse.values.bufferView, static_cast<std::size_t>(a.sparse.values.byteOffset),
                                n, element_size, false, sparse + ".values");
  convert(values, a.componentType, components, normalized, rows.data(), out.data());
}

}  // namespace

Bytes buffer_view_bytes(const Context& ctx, int view, const std::string& user) {
  check_index(ctx, view, ctx.model.bufferViews, "bufferViews", user);
  const tinygltf::BufferView& bv = ctx.model.bufferViews[static_cast<std::size_t>(view)];
  const std::string where = element("bufferViews", view);
  check_index(ctx, bv.buffer, ctx.model.buffers, "buffers", where);
  const std::vector<unsigned char>& data = ctx.model.buffers[static_cast<std::size_t>(bv.buffer)].data;
  if (bv.byteOffset > data.size() || bv.byteLength > data.size() - bv.byteOffset)
    ctx.fail(where, "byteOffset " + std::to_string(bv.byteOffset) + " + byteLength " + std::to_string(bv.byteLength) +
                        " exceeds the " + std::to_string(data.size()) + " bytes of " + element("buffers", bv.buffer));
  return Bytes{data.data() + bv.byteOffset, bv.byteLength};
}

std::size_t accessor_count(const Context& ctx, int accessor, const std::string& user) {
  return checked_accessor(ctx, accessor, user).count;
}

std::vector<float> read_floats(const Context& ctx, int index, const AccessorUse& use) {
  const Accessor& a = checked_accessor(ctx, index, use.user);
  const std::string where = element("accessors", index);
  if (a.type != use.type)
    ctx.fail(use.user, where + " is " + type_name(a.type) + ", expected " + type_name(use.type));
  const bool float_ok = a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT;
  const bool int_ok = use.normalized_integers && a.normalized &&
                      (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                       a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT);
  if (!float_ok && !int_ok)
    ctx.fail(use.user, where + " has components " + component_name(a.componentType) + (a.normalized ? " (normalized)" : "") +
                           ", expected FLOAT" + (use.normalized_integers ? " or normalized UNSIGNED_BYTE/SHORT" : ""));
  std::vector<float> out;
  read_elements(ctx, index, a, tinygltf::GetNumComponentsInType(static_cast<std::uint32_t>(a.type)), a.normalized, out);
  return out;
}

std::vector<std::uint32_t> read_indices(const Context& ctx, int index, const std::string& user) {
  const Accessor& a = checked_accessor(ctx, index, user);
  const std::string where = element("accessors", index);
  if (a.type != TINYGLTF_TYPE_SCALAR) ctx.fail(user, where + " is " + type_name(a.type) + ", expected SCALAR");
  if (!is_index_type(a.componentType))
    ctx.fail(user, where + " has components " + component_name(a.componentType) +
                       ", expected UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
  if (!a.sparse.isSparse && a.bufferView >= 0) {
    const Strided s = locate(ctx, a.bufferView, a.byteOffset, a.count,
                             static_cast<std::size_t>(component_size(a.componentType)), true, where);
    return widen(s, a.componentType);
  }
  // Rare (sparse or bufferView-less indices): through floats, exact below 2^24.
  std::vector<float> values;
  read_elements(ctx, index, a, 1, false, values);
  std::vector<std::uint32_t> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] >= 16777216.0f) ctx.fail(where, "sparse index values of 2^24 and more are not supported");
    out[i] = static_cast<std::uint32_t>(values[i]);
  }
  return out;
}

}  // namespace sonar::gltf
