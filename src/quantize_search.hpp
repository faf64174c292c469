// The quantizer's per-key search without the track's `accept` test, for compress_track's memo
// (compress_memo.hpp): on failure it says at which angle the failing key's best code lies.
#pragma once
#include <optional>
#include <span>

#include "rotclean/quantize.hpp"

namespace rotclean::detail {

// quantize_keys without options.accept. When a key has no code within options.tolerance_rad,
// returns nullopt with `failed_angle` the best angle that key's search found (infinity when no
// code passes the unit-length and direction filters): the codes do not depend on the
// tolerance, so every tolerance below that angle fails at that key too.
std::optional<QuantizedTrack> quantize_search(std::span<const glm::quat> values, Encoding encoding,
                                              const QuantizeOptions& options, double& failed_angle);

}  // namespace rotclean::detail
