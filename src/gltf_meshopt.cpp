// EXT_meshopt_compression bufferViews (gltf_meshopt.hpp): the extension's validity rules, and
// libmeshoptimizer's decoders and attribute encoder.
#include "gltf_meshopt.hpp"

#include <meshoptimizer.h>

#include <limits>
#include <string>

namespace rotclean::detail {
using nlohmann::json;

namespace {

[[noreturn]] void bad(const std::string& what) { throw MeshoptError(what); }

// A non-negative integer property; `fallback` when absent and not required.
std::size_t get_size(const json& o, const char* key, bool required, std::size_t fallback = 0) {
  auto it = o.find(key);
  if (it == o.end()) {
    if (required) bad(std::string("EXT_meshopt_compression has no '") + key + "'");
    return fallback;
  }
  if (!it->is_number_unsigned() && !(it->is_number_integer() && it->get<long long>() >= 0))
    bad(std::string("EXT_meshopt_compression '") + key + "' is not a non-negative integer");
  const auto v = it->get<unsigned long long>();
  if (v > std::numeric_limits<std::size_t>::max() / 2)
    bad(std::string("EXT_meshopt_compression '") + key + "' is too large");
  return std::size_t(v);
}

std::string get_string(const json& o, const char* key, bool required, const char* fallback) {
  auto it = o.find(key);
  if (it == o.end()) {
    if (required) bad(std::string("EXT_meshopt_compression has no '") + key + "'");
    return fallback;
  }
  if (!it->is_string()) bad(std::string("EXT_meshopt_compression '") + key + "' is not a string");
  return it->get<std::string>();
}

// libmeshoptimizer's codecs cannot expand their input further than this: the attribute codec
// spends at least 2 header bits per 16 bytes of a byte column (64x), the index codecs at least
// one byte per triangle or index. A declared size beyond it is malformed, and refusing it
// before allocating keeps memory bounded by the real file.
constexpr std::size_t kMaxExpansion = 64;
constexpr std::size_t kSlack = 4096;

}  // namespace

const char* to_string(MeshoptMode mode) {
  switch (mode) {
    case MeshoptMode::Attributes:
      return "ATTRIBUTES";
    case MeshoptMode::Triangles:
      return "TRIANGLES";
    case MeshoptMode::Indices:
      return "INDICES";
  }
  return "ATTRIBUTES";
}

const char* to_string(MeshoptFilter filter) {
  switch (filter) {
    case MeshoptFilter::None:
      return "NONE";
    case MeshoptFilter::Octahedral:
      return "OCTAHEDRAL";
    case MeshoptFilter::Quaternion:
      return "QUATERNION";
    case MeshoptFilter::Exponential:
      return "EXPONENTIAL";
  }
  return "NONE";
}

const json* meshopt_extension(const json& view) {
  if (!view.is_object()) return nullptr;
  auto ext = view.find("extensions");
  if (ext == view.end() || !ext->is_object()) return nullptr;
  auto it = ext->find(kMeshoptExtension);
  return it == ext->end() ? nullptr : &*it;
}

bool is_fallback_buffer(const json& buffer) {
  const json* e = meshopt_extension(buffer);
  if (!e || !e->is_object()) return false;
  auto it = e->find("fallback");
  return it != e->end() && it->is_boolean() && it->get<bool>();
}

namespace {

MeshoptMode parse_mode(const std::string& mode) {
  if (mode == "ATTRIBUTES") return MeshoptMode::Attributes;
  if (mode == "TRIANGLES") return MeshoptMode::Triangles;
  if (mode == "INDICES") return MeshoptMode::Indices;
  bad("EXT_meshopt_compression has unknown mode '" + mode + "'");
}

MeshoptFilter parse_filter(const std::string& filter) {
  if (filter == "NONE") return MeshoptFilter::None;
  if (filter == "OCTAHEDRAL") return MeshoptFilter::Octahedral;
  if (filter == "QUATERNION") return MeshoptFilter::Quaternion;
  if (filter == "EXPONENTIAL") return MeshoptFilter::Exponential;
  bad("EXT_meshopt_compression has unknown filter '" + filter + "'");
}

// The byteStride, filter and count the mode allows.
void check_layout(const MeshoptView& d) {
  const std::string stride = "byteStride " + std::to_string(d.byte_stride);
  if (d.mode == MeshoptMode::Attributes) {
    if (d.byte_stride == 0 || d.byte_stride % 4 != 0 || d.byte_stride > 256)
      bad("EXT_meshopt_compression mode ATTRIBUTES needs a byteStride that is a multiple of 4 "
          "and at most 256, has " +
          stride);
    if (d.filter == MeshoptFilter::Octahedral && d.byte_stride != 4 && d.byte_stride != 8)
      bad("EXT_meshopt_compression filter OCTAHEDRAL needs byteStride 4 or 8, has " + stride);
    if (d.filter == MeshoptFilter::Quaternion && d.byte_stride != 8)
      bad("EXT_meshopt_compression filter QUATERNION needs byteStride 8, has " + stride);
  } else {
    if (d.byte_stride != 2 && d.byte_stride != 4)
      bad(std::string("EXT_meshopt_compression mode ") + to_string(d.mode) +
          " needs byteStride 2 or 4, has " + stride);
    if (d.filter != MeshoptFilter::None)
      bad(std::string("EXT_meshopt_compression mode ") + to_string(d.mode) +
          " allows no filter, has " + to_string(d.filter));
    if (d.mode == MeshoptMode::Triangles && d.count % 3 != 0)
      bad("EXT_meshopt_compression mode TRIANGLES needs a count divisible by 3, has " +
          std::to_string(d.count));
  }
}

// The decoded size against the parent bufferView, the compressed range against its buffer.
void check_extent(const MeshoptView& d, const json& view,
                  std::span<const std::size_t> buffer_lengths) {
  const std::string stride = "byteStride " + std::to_string(d.byte_stride);
  // count is at most SIZE_MAX / 2, so its product with the stride can still overflow.
  if (d.count > std::numeric_limits<std::size_t>::max() / d.byte_stride)
    bad("EXT_meshopt_compression count " + std::to_string(d.count) + " times " + stride +
        " overflows");
  const std::size_t parent_length = view.value("byteLength", std::size_t(0));
  if (parent_length != d.decoded_size())
    bad("EXT_meshopt_compression count " + std::to_string(d.count) + " times " + stride + " (" +
        std::to_string(d.decoded_size()) + " bytes) differs from the bufferView's byteLength " +
        std::to_string(parent_length));
  if (view.contains("byteStride") && view["byteStride"] != d.byte_stride)
    bad("EXT_meshopt_compression " + stride + " differs from the bufferView's byteStride " +
        view["byteStride"].dump());
  if (d.buffer >= buffer_lengths.size())
    bad("EXT_meshopt_compression refers to buffer " + std::to_string(d.buffer) +
        ", which does not exist");
  const std::size_t blen = buffer_lengths[d.buffer];
  if (d.byte_length == 0 || d.byte_offset > blen || d.byte_length > blen - d.byte_offset)
    bad("EXT_meshopt_compression data (byteOffset " + std::to_string(d.byte_offset) +
        ", byteLength " + std::to_string(d.byte_length) + ") is outside buffer " +
        std::to_string(d.buffer) + " (byteLength " + std::to_string(blen) + ")");
}

}  // namespace

MeshoptView parse_meshopt_view(const json& view, std::span<const std::size_t> buffer_lengths) {
  const json* e = meshopt_extension(view);
  if (!e || !e->is_object()) bad("EXT_meshopt_compression is not an object");
  MeshoptView d;
  d.buffer = get_size(*e, "buffer", true);
  d.byte_offset = get_size(*e, "byteOffset", false);
  d.byte_length = get_size(*e, "byteLength", true);
  d.byte_stride = get_size(*e, "byteStride", true);
  d.count = get_size(*e, "count", true);
  const std::string mode = get_string(*e, "mode", true, "");
  const std::string filter = get_string(*e, "filter", false, "NONE");
  d.mode = parse_mode(mode);
  d.filter = parse_filter(filter);
  check_layout(d);
  check_extent(d, view, buffer_lengths);
  return d;
}

namespace {

// The filter's decode step, in place, as a player runs it after decompressing.
void apply_decode_filter(std::vector<std::uint8_t>& out, std::size_t count, std::size_t stride,
                         MeshoptFilter filter) {
  switch (filter) {
    case MeshoptFilter::None:
      break;
    case MeshoptFilter::Octahedral:
      meshopt_decodeFilterOct(out.data(), count, stride);
      break;
    case MeshoptFilter::Quaternion:
      meshopt_decodeFilterQuat(out.data(), count, stride);
      break;
    case MeshoptFilter::Exponential:
      meshopt_decodeFilterExp(out.data(), count, stride);
      break;
  }
}

}  // namespace

std::vector<std::uint8_t> meshopt_decode(const MeshoptView& d,
                                         std::span<const std::uint8_t> compressed) {
  if (compressed.size() != d.byte_length)
    bad("EXT_meshopt_compression data is " + std::to_string(compressed.size()) +
        " bytes, byteLength says " + std::to_string(d.byte_length));
  if (d.decoded_size() / kMaxExpansion > d.byte_length + kSlack)
    bad("EXT_meshopt_compression count " + std::to_string(d.count) + " x byteStride " +
        std::to_string(d.byte_stride) + " cannot come from " + std::to_string(d.byte_length) +
        " compressed bytes");
  std::vector<std::uint8_t> out(d.decoded_size());
  if (d.count == 0) return out;
  int rc = 0;
  switch (d.mode) {
    case MeshoptMode::Attributes:
      rc = meshopt_decodeVertexBuffer(out.data(), d.count, d.byte_stride, compressed.data(),
                                      compressed.size());
      break;
    case MeshoptMode::Triangles:
      rc = meshopt_decodeIndexBuffer(out.data(), d.count, d.byte_stride, compressed.data(),
                                     compressed.size());
      break;
    case MeshoptMode::Indices:
      rc = meshopt_decodeIndexSequence(out.data(), d.count, d.byte_stride, compressed.data(),
                                       compressed.size());
      break;
  }
  if (rc != 0)
    bad(std::string("EXT_meshopt_compression ") + to_string(d.mode) +
        " data does not decode (libmeshoptimizer error " + std::to_string(rc) +
        (rc == -2 ? ": truncated or too short)" : ": not a valid version 0 stream)"));
  apply_decode_filter(out, d.count, d.byte_stride, d.filter);
  return out;
}

std::vector<std::uint8_t> meshopt_unfiltered(std::span<const std::uint8_t> data, std::size_t stride,
                                             MeshoptFilter filter) {
  std::vector<std::uint8_t> out(data.begin(), data.end());
  if (stride > 0) apply_decode_filter(out, out.size() / stride, stride, filter);
  return out;
}

std::vector<std::uint8_t> meshopt_encode_attributes(std::span<const std::uint8_t> data,
                                                    std::size_t stride) {
  if (stride == 0 || stride % 4 != 0 || stride > 256 || data.size() % stride != 0)
    bad("cannot encode " + std::to_string(data.size()) + " bytes with byteStride " +
        std::to_string(stride));
  const std::size_t count = data.size() / stride;
  // EXT_meshopt_compression specifies bitstream version 0 (newer versions belong to
  // KHR_meshopt_compression); say so rather than rely on the library's default.
  meshopt_encodeVertexVersion(0);
  std::vector<std::uint8_t> out(meshopt_encodeVertexBufferBound(count, stride));
  const std::size_t n =
      meshopt_encodeVertexBuffer(out.data(), out.size(), data.data(), count, stride);
  if (n == 0) bad("libmeshoptimizer could not encode the data");
  out.resize(n);
  return out;
}

}  // namespace rotclean::detail
