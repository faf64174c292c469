// Reading glTF accessor data from raw bytes, with every form the spec allows: accessor and view
// byte offsets, byteStride, every componentType (normalized or not) and sparse substitution
// (indices of unsigned byte / short / int). Nothing here knows JSON or tinygltf: the caller hands
// over the byte ranges and the accessor's plain parameters. Every read is bounds-checked BEFORE
// anything is allocated, so an absurd declared count can never make us allocate more than the
// data really holds; a problem throws AccessorError with a message that the caller prefixes
// with the file and accessor it was reading.
#pragma once
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

namespace rotclean::detail {

struct AccessorError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// glTF componentType codes.
inline constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123,
                     kUnsignedInt = 5125, kFloat = 5126;

// Bytes per component of a glTF componentType; 0 when the code is not one of the spec's.
std::size_t component_size(int component_type);

struct SparseDesc {
  std::size_t count = 0;
  int index_component_type = kUnsignedInt;
  std::span<const std::uint8_t> indices;  // from the indices' byteOffset to the end of its view
  std::span<const std::uint8_t> values;   // from the values' byteOffset to the end of its view
};

// One accessor, described by plain values. Elements are `components` components each, packed
// without matrix column padding (animation data is SCALAR / VEC3 / VEC4).
struct AccessorDesc {
  int component_type = kFloat;
  bool normalized = false;
  std::size_t components = 1;
  std::size_t count = 0;
  bool has_view = true;                // false: every element starts as zero (sparse-only)
  std::span<const std::uint8_t> view;  // the whole bufferView
  std::size_t byte_offset = 0;         // the accessor's byteOffset within the view
  std::size_t byte_stride = 0;         // the view's byteStride; 0 means tightly packed
  std::optional<SparseDesc> sparse;
};

std::size_t element_size(const AccessorDesc& desc);

// The accessor's elements, tightly packed (count * element_size bytes), sparse values applied,
// each byte exactly as stored.
std::vector<std::uint8_t> gather(const AccessorDesc& desc);

// Converts tightly packed components to float. Normalized: signed byte max(c/127, -1), unsigned
// byte c/255, signed short max(c/32767, -1), unsigned short c/65535, unsigned int c/4294967295;
// otherwise the plain value. out.size() components are converted.
void to_floats(std::span<const std::uint8_t> packed, int component_type, bool normalized,
               std::span<float> out);

// gather + to_floats: count * components floats.
std::vector<float> decode_floats(const AccessorDesc& desc);

}  // namespace rotclean::detail
