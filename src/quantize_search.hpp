// The quantizer's per-key search without the track's `accept` test, for compress_track's memo
// (compress_memo.hpp): on failure it says at which angle the failing key's best code lies.
#pragma once
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "rotclean/quantize.hpp"

namespace rotclean::detail {

// A key's code held in 8 bits instead of 64: the search only tries, per component, floor to
// ceil of the unit key's component times the scale, widened by `extra` steps (one for bytes),
// so a code is its offset from the lowest code tried (2 bits a component, bits 0-7), given the
// key searched. Exact both ways. The bits above are the memo's (kPackedNegated, kPackedFree).
std::uint16_t pack_code(const std::array<int, 4>& code, const glm::quat& searched, Encoding e);
std::array<int, 4> unpack_code(std::uint16_t packed, const glm::quat& searched, Encoding e);
// unpack_code over a whole key set: the codes (x, y, z, w per key) and the keys they decode to.
void unpack_codes(std::span<const std::uint16_t> packed, std::span<const glm::quat> searched,
                  Encoding e, std::span<std::int16_t> codes, std::span<glm::quat> decoded);
constexpr std::uint16_t kPackedNegated = 0x100;  // the key searched: the unit source key negated
constexpr std::uint16_t kPackedFree = 0x200;     // the previous-key filter refused no code for it
// The key searched: the track's key (as stored, or made unit: packed_keys.hpp) negated. Marked on
// every key of a set searched over the track's own keys, whatever the previous-key filter did.
constexpr std::uint16_t kPackedFlip = 0x400;

// Codes a search over a superset of the keys chose (the memo's search over every key), to
// reuse where that is exact (see KeySearch::reuse in quantize.cpp).
struct KnownCodes {
  std::span<const glm::quat> source;     // the superset's keys before reduce made them unit
  std::span<const std::uint16_t> codes;  // its codes, packed with their marks (pack_code)
  std::span<const std::size_t> index;    // per key searched now: its index in the superset
  Encoding encoding = Encoding::Int16;
  // The unit source key i as the superset's search saw it, and its code.
  glm::quat searched(std::size_t i) const;
  std::array<int, 4> code(std::size_t i) const {
    return unpack_code(codes[i], searched(i), encoding);
  }
};

// quantize_keys without options.accept. When a key has no code within options.tolerance_rad,
// returns nullopt with `failed_angle` the best angle that key's search found (infinity when no
// code passes the unit-length and direction filters): the codes do not depend on the
// tolerance, so every tolerance below that angle fails at that key too. With `known`, a key the
// superset search saw keeps its code where that is exact; `free` (if given) receives per key 1
// where the previous-key filter refused no code.
std::optional<QuantizedTrack> quantize_search(std::span<const glm::quat> values, Encoding encoding,
                                              const QuantizeOptions& options, double& failed_angle,
                                              const KnownCodes* known = nullptr,
                                              std::vector<std::uint8_t>* free = nullptr);

}  // namespace rotclean::detail
