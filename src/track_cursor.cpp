// See track_cursor.hpp.
#include "track_cursor.hpp"

#include "rotclean/sample.hpp"

namespace rotclean::detail {

TrackCursor::TrackCursor(const RotationTrack& track, Blend blend, bool as_decoded,
                         const PackedKeys* packed, DecodedKeys* shared)
    : track_(&track),
      packed_(packed),
      blend_(blend),
      as_decoded_(as_decoded),
      n_(std::min(track.times.size(), packed ? packed->size() : track.values.size())),
      shared_(shared) {}

glm::dquat TrackCursor::key(std::size_t k) {
  glm::dquat d;
  if (packed_) {
    d = reduce_detail::to_d((shared_ ? *shared_ : own_).get(*packed_, k));
  } else {
    d = reduce_detail::to_d(track_->values[k]);
  }
  return as_decoded_ ? d : reduce_detail::normalized(d);
}

void TrackCursor::enter(std::size_t k) {
  if (arc_k_ == k) return;
  arc_k_ = k;
  const glm::dquat a = key(k), b = key(k + 1);
  if (as_decoded_ && blend_ == Blend::Slerp) {
    three_ = ThreeArc(a, b);
  } else {
    arc_ = reduce_detail::Arc(a, b);
  }
}

glm::dquat TrackCursor::at(float t) {
  const std::vector<float>& times = track_->times;
  const std::size_t n = n_;
  if (n == 0) return glm::dquat(1, 0, 0, 0);
  if (track_->interpolation == Interpolation::CubicSpline)
    return glm::normalize(glm::dquat(sample(*track_, t, blend_)));
  if (!(t > times.front())) return key(0);  // also catches NaN
  if (t >= times[n - 1]) return key(n - 1);
  if (k_ + 1 >= n || t < times[k_]) k_ = 0;  // times went back: start over
  while (k_ + 2 < n && t >= times[k_ + 1]) ++k_;
  if (track_->interpolation == Interpolation::Step) return key(k_);
  enter(k_);
  const double t0 = times[k_], t1 = times[k_ + 1];
  const double u = (double(t) - t0) / (t1 - t0);
  if (blend_ == Blend::Nlerp) return arc_.nlerp(u);
  return as_decoded_ ? three_.at(u) : arc_.slerp(u);
}

}  // namespace rotclean::detail
