// Decoded-key playback (see playback.hpp): three.js's slerpFlat and key lookup, in double.
#include "rotclean/playback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rotclean/sample.hpp"

namespace rotclean {

glm::dquat three_slerp(const glm::dquat& a, const glm::dquat& b, double t) {
  if (t == 0.0) return a;
  if (t == 1.0) return b;
  if (a == b) return a;
  double s = 1.0 - t;
  const double cos = glm::dot(a, b);
  const double dir = cos >= 0.0 ? 1.0 : -1.0;
  const double sqr_sin = 1.0 - cos * cos;
  if (sqr_sin > std::numeric_limits<double>::epsilon()) {
    const double sin = std::sqrt(sqr_sin);
    const double len = std::atan2(sin, cos * dir);
    s = std::sin(s * len) / sin;
    t = std::sin(t * len) / sin;
  }
  const double t_dir = t * dir;
  glm::dquat r(a.w * s + b.w * t_dir, a.x * s + b.x * t_dir, a.y * s + b.y * t_dir,
               a.z * s + b.z * t_dir);
  if (s == 1.0 - t) r = r * (1.0 / std::sqrt(glm::dot(r, r)));  // the lerp fallback
  return r;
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
