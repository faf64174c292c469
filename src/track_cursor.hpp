// Playing one rotation track at increasing times, as the metric's grid visits it: a cursor walks
// the keys and the current segment's arc is computed once, so a grid point costs two sines
// instead of a search, an arc and an arctangent. The values are sample()'s and
// sample_as_decoded()'s (playback.hpp) up to rounding: short-arc slerp of the normalized keys,
// or three.js's slerpFlat of the keys as decoded; nlerp normalized; STEP and clamped times the
// key (normalized, or as decoded); CUBICSPLINE through sample().
#pragma once
#include <array>
#include <glm/ext/quaternion_double.hpp>
#include <limits>

#include "packed_keys.hpp"
#include "reduce_math.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/track.hpp"

namespace rotclean::detail {

// The packed keys decoded last for one track, which the cursors of its plays share: they walk
// the same times one after the other, so each key is decoded once, not once a play.
struct DecodedKeys {
  std::array<std::size_t, 4> index = {npos, npos, npos, npos};
  std::array<glm::quat, 4> key = {};
  std::size_t next = 0;
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
  glm::quat get(const PackedKeys& packed, std::size_t k) {
    for (std::size_t i = 0; i < index.size(); ++i)
      if (index[i] == k) return key[i];
    const std::size_t i = next++ % index.size();
    index[i] = k;
    key[i] = packed.key(k);
    return key[i];
  }
};

class TrackCursor {
 public:
  // With `packed`, the track's keys are those (packed_keys.hpp), decoded as segments are entered
  // (into `shared`, when given: it must outlive the cursor).
  TrackCursor(const RotationTrack& track, Blend blend, bool as_decoded,
              const PackedKeys* packed = nullptr, DecodedKeys* shared = nullptr);
  glm::dquat at(float t);

 private:
  void enter(std::size_t k);      // make segment k current
  glm::dquat key(std::size_t k);  // key k, normalized or as decoded

  const RotationTrack* track_;
  const PackedKeys* packed_;
  Blend blend_;
  bool as_decoded_;
  std::size_t n_ = 0;  // keys with a time
  std::size_t k_ = 0;
  std::size_t arc_k_ = std::numeric_limits<std::size_t>::max();
  reduce_detail::Arc arc_{glm::dquat(1, 0, 0, 0), glm::dquat(1, 0, 0, 0)};
  ThreeArc three_;
  DecodedKeys own_;  // packed keys decoded, when no cache is shared
  DecodedKeys* shared_ = nullptr;
};

}  // namespace rotclean::detail
