// Playing one rotation track at increasing times, as the metric's grid visits it: a cursor walks
// the keys and the current segment's arc is computed once, so a grid point costs two sines
// instead of a search, an arc and an arctangent. The values are sample()'s and
// sample_as_decoded()'s (playback.hpp) up to rounding: short-arc slerp of the normalized keys,
// or three.js's slerpFlat of the keys as decoded; nlerp normalized; STEP and clamped times the
// key (normalized, or as decoded); CUBICSPLINE through sample().
#pragma once
#include <glm/ext/quaternion_double.hpp>
#include <limits>

#include "reduce_math.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/track.hpp"

namespace rotclean::detail {

class TrackCursor {
 public:
  TrackCursor(const RotationTrack& track, Blend blend, bool as_decoded);
  glm::dquat at(float t);

 private:
  void enter(std::size_t k);            // make segment k current
  glm::dquat key(std::size_t k) const;  // key k, normalized or as decoded

  const RotationTrack* track_;
  Blend blend_;
  bool as_decoded_;
  std::size_t n_ = 0;  // keys with a time
  std::size_t k_ = 0;
  std::size_t arc_k_ = std::numeric_limits<std::size_t>::max();
  reduce_detail::Arc arc_{glm::dquat(1, 0, 0, 0), glm::dquat(1, 0, 0, 0)};
  ThreeArc three_;
};

}  // namespace rotclean::detail
