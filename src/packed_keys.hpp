// A track's every key held as a code search's packed codes (quantize_search.hpp's pack_code)
// over the source's own keys: 2 bytes a key where the decoded keys take 16. On a long clip the
// compression stage holds an every-key candidate of every track at once, beside the source;
// held packed, they cost an eighth of that (private to the library).
//
// Promise: key(k) is bit for bit the key the search decoded (unpack_codes), so a player reading
// these keys plays exactly what the decoded track plays.
#pragma once
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "fingerprint.hpp"
#include "rotclean/track.hpp"

namespace rotclean::detail {

struct PackedKeys {
  std::shared_ptr<const std::vector<std::uint16_t>> codes;  // with kPackedFlip marks
  std::span<const glm::quat> source;  // the source's keys as stored (the caller keeps them)
  bool unit = false;  // the keys searched were the source's made unit (reduce's), not as stored
  Encoding encoding = Encoding::Int16;
  Fingerprint values;  // values_fingerprint() of the decoded keys

  std::size_t size() const { return codes ? codes->size() : 0; }
  glm::quat key(std::size_t k) const;
  void keys(std::size_t first, std::span<glm::quat> out) const;  // keys first, first + 1, ...
  std::vector<glm::quat> keys() const;
};

// A fingerprint of keys' bit patterns, the same for keys held packed and decoded.
inline Fingerprint values_fingerprint(std::span<const glm::quat> keys) {
  Fingerprint f;
  f.add(keys.size());
  f.add(keys.data(), keys.size_bytes());
  return f;
}

// Whether `packed` decodes to `keys` bit for bit.
bool packed_equals(const PackedKeys& packed, std::span<const glm::quat> keys);

// The packed keys of a search over `searched` (codes from pack_code with kPackedFlip marks
// relative to `source`), when they decode to `decoded` bit for bit; else nullopt.
std::optional<PackedKeys> packed_keys(std::shared_ptr<const std::vector<std::uint16_t>> codes,
                                      std::span<const glm::quat> source, bool unit, Encoding e,
                                      std::span<const glm::quat> decoded);

}  // namespace rotclean::detail
