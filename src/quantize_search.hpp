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

// Codes a search over a superset of the keys chose (the memo's search over every key), to
// reuse where that is exact (see KeySearch::reuse in quantize.cpp).
struct KnownCodes {
  std::span<const glm::quat> source;    // the superset's keys before reduce made them unit
  std::span<const std::int16_t> codes;  // its codes, x, y, z, w per key
  std::span<const std::uint8_t> free;   // 1 where its previous-key filter refused no code
  std::span<const std::size_t> index;   // per key searched now: its index in the superset
  std::array<int, 4> code(std::size_t i) const {
    return {codes[4 * i], codes[4 * i + 1], codes[4 * i + 2], codes[4 * i + 3]};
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
