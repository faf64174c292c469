// The GLB container (glTF 2.0 binary): a 12-byte header, a JSON chunk, an optional BIN chunk and
// chunks of other types, which readers must skip. parse_glb checks every length against the real
// data before touching it, so a truncated or garbled file is a clean error, never a bad read.
// make_glb writes the canonical form: JSON padded with spaces, BIN padded with zeros.
#pragma once
#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace rotclean::detail {

struct GlbError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

bool has_glb_magic(std::span<const std::uint8_t> bytes);

struct GlbParts {
  std::string_view json;                             // the JSON chunk, padding included
  std::optional<std::span<const std::uint8_t>> bin;  // the first BIN chunk, if any
};

// Views into `bytes` (which must outlive the result). Throws GlbError.
GlbParts parse_glb(std::span<const std::uint8_t> bytes);

// The bytes of that GLB around its BIN chunk's data, for a writer that stores the data without
// first copying it into one block: `head` is the header, the JSON chunk and the BIN chunk's
// header (when with_bin); then come the data and `tail_zeros` zero bytes of padding.
struct GlbFrame {
  std::vector<std::uint8_t> head;
  std::size_t tail_zeros = 0;
};
GlbFrame glb_frame(std::string_view json, std::size_t bin_size, bool with_bin);

std::vector<std::uint8_t> make_glb(std::string_view json, std::span<const std::uint8_t> bin,
                                   bool with_bin);

}  // namespace rotclean::detail
