// Decoded-key playback (see playback.hpp): three.js's slerpFlat and key lookup, in double.
#include "rotclean/playback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rotclean/sample.hpp"
#include "small_trig.hpp"

namespace rotclean {

ThreeArc::ThreeArc(const glm::dquat& from, const glm::dquat& to) : a(from), b(to) {
  same = a == b;
  const double cos = glm::dot(a, b);
  dir = cos >= 0.0 ? 1.0 : -1.0;
  const double sqr_sin = 1.0 - cos * cos;
  lerp = !(sqr_sin > std::numeric_limits<double>::epsilon());
  if (!lerp) {
    sin_len = std::sqrt(sqr_sin);
    len = reduce_detail::atan2_small(sin_len, cos * dir);
  }
}

glm::dquat ThreeArc::at(double t) const {
  if (t == 0.0 || same) return a;
  if (t == 1.0) return b;
  double s = 1.0 - t;
  if (!lerp) {
    s = reduce_detail::sin_small(s * len) / sin_len;
    t = reduce_detail::sin_small(t * len) / sin_len;
  }
  const double t_dir = t * dir;
  glm::dquat r(a.w * s + b.w * t_dir, a.x * s + b.x * t_dir, a.y * s + b.y * t_dir,
               a.z * s + b.z * t_dir);
  if (lerp) r = r * (1.0 / std::sqrt(glm::dot(r, r)));
  return r;
}

glm::dquat three_slerp(const glm::dquat& a, const glm::dquat& b, double t) {
  return ThreeArc(a, b).at(t);
}

namespace {

// The key index at or before t and the segment fraction, as three's interpolant finds them:
// clamped (fraction < 0) before the first and from the last key on.
std::pair<std::size_t, double> locate_key(const std::vector<float>& times, float t) {
  if (!(t > times.front())) return {0, -1.0};
  if (t >= times.back()) return {times.size() - 1, -1.0};
  const std::size_t k =
      std::size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  const double t0 = times[k], t1 = times[k + 1];
  return {k, (double(t) - t0) / (t1 - t0)};
}

}  // namespace

glm::dquat sample_as_decoded(const RotationTrack& track, float t, Blend blend) {
  if (track.values.empty() || track.times.empty()) return glm::dquat(1.0, 0.0, 0.0, 0.0);
  if (track.interpolation == Interpolation::CubicSpline) return glm::dquat(sample(track, t, blend));
  const auto [k, u] = locate_key(track.times, t);
  if (u < 0.0 || track.interpolation == Interpolation::Step) return glm::dquat(track.values[k]);
  if (blend == Blend::Nlerp) return glm::dquat(sample(track, t, blend));
  return three_slerp(glm::dquat(track.values[k]), glm::dquat(track.values[k + 1]), u);
}

double length_distortion(const glm::quat& decoded) {
  const glm::dquat q(decoded);
  const double len2 = glm::dot(q, q);
  if (!(len2 > 0.0)) return 0.0;
  // |v| / |q| is sin(theta / 2) of the normalized key.
  const double sin_half = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z) / std::sqrt(len2);
  return std::abs(len2 - 1.0) * 2.0 * std::min(1.0, sin_half);
}

double max_length_distortion(std::span<const glm::quat> decoded) {
  double worst = 0.0;
  for (const glm::quat& q : decoded) worst = std::max(worst, length_distortion(q));
  return worst;
}

}  // namespace rotclean
