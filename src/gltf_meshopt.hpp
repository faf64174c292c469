// EXT_meshopt_compression for the glTF io module: the bufferView extension object parsed and
// checked against the extension's rules, and the compressed bytes decoded or encoded through
// Debian's libmeshoptimizer (never a hand-written codec). Knows JSON but not tinygltf; the loader
// and writer decide which views to decode and where bytes go. Every problem throws MeshoptError
// with a message the caller prefixes with the file and the bufferView.
#pragma once
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <stdexcept>
#include <vector>

namespace rotclean::detail {

inline constexpr const char* kMeshoptExtension = "EXT_meshopt_compression";

struct MeshoptError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

enum class MeshoptMode { Attributes, Triangles, Indices };
enum class MeshoptFilter { None, Octahedral, Quaternion, Exponential };
const char* to_string(MeshoptMode mode);
const char* to_string(MeshoptFilter filter);

// The extension object of one bufferView.
struct MeshoptView {
  std::size_t buffer = 0;       // buffer holding the compressed bytes
  std::size_t byte_offset = 0;  // of the compressed bytes in that buffer
  std::size_t byte_length = 0;  // of the compressed bytes
  std::size_t byte_stride = 0;  // bytes per decoded element
  std::size_t count = 0;        // decoded elements
  MeshoptMode mode = MeshoptMode::Attributes;
  MeshoptFilter filter = MeshoptFilter::None;
  std::size_t decoded_size() const { return byte_stride * count; }
};

// The bufferView's EXT_meshopt_compression object, or nullptr when it has none.
const nlohmann::json* meshopt_extension(const nlohmann::json& view);

// True when `buffer` is tagged `extensions.EXT_meshopt_compression.fallback: true`.
bool is_fallback_buffer(const nlohmann::json& buffer);

// Parses and checks the extension object of `view` (which must have one): required properties,
// mode/filter/byteStride/count rules of the extension, parent byteLength == byteStride * count,
// parent byteStride (if any) == byteStride, and the compressed range inside buffer
// `buffer_lengths[buffer]` (declared byteLength of each buffer).
MeshoptView parse_meshopt_view(const nlohmann::json& view,
                               std::span<const std::size_t> buffer_lengths);

// Decodes `compressed` (exactly desc.byte_length bytes) to desc.decoded_size() bytes: the
// mode's decoder, then the filter. Refuses implausible sizes before allocating: the codecs
// cannot expand data more than ~64x, so the decoded size is bounded by the real input.
std::vector<std::uint8_t> meshopt_decode(const MeshoptView& desc,
                                         std::span<const std::uint8_t> compressed);

// Mode ATTRIBUTES encoding (bitstream version 0, the one EXT_meshopt_compression specifies) of
// `data`: data.size() / stride elements of `stride` bytes (a multiple of 4, at most 256).
std::vector<std::uint8_t> meshopt_encode_attributes(std::span<const std::uint8_t> data,
                                                    std::size_t stride);

// What a player reads from `data` stored with `filter`: the filter's decode step applied (for
// None, the data itself). A view written plain instead of compressed holds these bytes.
std::vector<std::uint8_t> meshopt_unfiltered(std::span<const std::uint8_t> data, std::size_t stride,
                                             MeshoptFilter filter);

}  // namespace rotclean::detail
