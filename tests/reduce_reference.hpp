// Independent references for the reduction tests, written without any rotclean numeric code:
// tracks played with GLM's own short-arc glm::slerp (or a hand-written nlerp) in double, angles
// from Eigen's angularDistance, and the classic reducers to compare against: a greedy forward
// pass, Ramer-Douglas-Peucker, and an exhaustive O(n^2) shortest path. All three use the same
// admissibility definition as rotclean's reducer (every source key plus `sub` points between
// consecutive keys), so key counts are comparable.
#pragma once
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <glm/ext/quaternion_double.hpp>
#include <glm/gtc/quaternion.hpp>
#include <random>
#include <span>
#include <vector>

namespace rotclean::test {

inline constexpr double kPi = 3.14159265358979323846;

inline glm::dquat to_dq(const glm::quat& q) {
  glm::dquat d;
  d.x = q.x, d.y = q.y, d.z = q.z, d.w = q.w;
  return d;
}

inline glm::quat to_fq(const glm::dquat& d) {
  glm::quat q;
  q.x = float(d.x), q.y = float(d.y), q.z = float(d.z), q.w = float(d.w);
  return q;
}

// Rotation angle (radians) between two (possibly non-unit) quaternions, by Eigen.
inline double eigen_angle(const glm::dquat& a, const glm::dquat& b) {
  const Eigen::Quaterniond ea(a.w, a.x, a.y, a.z), eb(b.w, b.x, b.y, b.z);
  return ea.normalized().angularDistance(eb.normalized());
}

enum class RefPlayer { Slerp, Nlerp };

// Short-arc blend of a and b at u, as a glTF player does.
inline glm::dquat ref_blend(glm::dquat a, glm::dquat b, double u, RefPlayer player) {
  a = glm::normalize(a);
  b = glm::normalize(b);
  if (player == RefPlayer::Slerp) return glm::slerp(a, b, u);  // GLM takes the short path
  if (glm::dot(a, b) < 0.0) b = -b;
  return glm::normalize(a * (1.0 - u) + b * u);
}

// A track played at time t (clamped outside its keys).
inline glm::dquat ref_play(std::span<const float> times, std::span<const glm::quat> values,
                           double t, RefPlayer player) {
  const std::size_t n = values.size();
  if (n == 1 || t <= times[0]) return glm::normalize(to_dq(values[0]));
  if (t >= times[n - 1]) return glm::normalize(to_dq(values[n - 1]));
  const std::size_t k = std::upper_bound(times.begin(), times.end(), float(t)) - times.begin() - 1;
  const std::size_t kk = std::min(k, n - 2);
  const double u = (t - times[kk]) / (double(times[kk + 1]) - times[kk]);
  return ref_blend(to_dq(values[kk]), to_dq(values[kk + 1]), std::clamp(u, 0.0, 1.0), player);
}

// Max angle between the candidate (played by `player`) and the source (played by slerp) on a
// 1 kHz grid over the source's time range, plus every key of both.
inline double error_1khz(std::span<const float> st, std::span<const glm::quat> sv,
                         std::span<const float> ct, std::span<const glm::quat> cv,
                         RefPlayer player) {
  std::vector<double> grid;
  for (double t = st.front(); t < st.back(); t += 1e-3) grid.push_back(t);
  grid.insert(grid.end(), st.begin(), st.end());
  grid.insert(grid.end(), ct.begin(), ct.end());
  double worst = 0.0;
  for (double t : grid) {
    worst = std::max(
        worst, eigen_angle(ref_play(st, sv, t, RefPlayer::Slerp), ref_play(ct, cv, t, player)));
  }
  return worst;
}

// Segment i->j of a source track is admissible when its playback is within tol of the source
// at every key and `sub` points between consecutive keys (the reducer's own definition).
struct RefAdmissible {
  std::span<const float> t;
  std::span<const glm::quat> q;
  double tol;
  int sub = 4;
  RefPlayer player = RefPlayer::Slerp;

  double error(std::size_t i, std::size_t j) const {
    double worst = 0.0;
    for (std::size_t k = i; k < j; ++k) {
      for (int m = 0; m <= sub; ++m) {
        const double tk = t[k] + (double(t[k + 1]) - t[k]) * m / (sub + 1);
        const glm::dquat src =
            ref_blend(to_dq(q[k]), to_dq(q[k + 1]), double(m) / (sub + 1), RefPlayer::Slerp);
        const double u = (tk - t[i]) / (double(t[j]) - t[i]);
        worst = std::max(worst, eigen_angle(src, ref_blend(to_dq(q[i]), to_dq(q[j]), u, player)));
      }
    }
    return worst;
  }
  bool operator()(std::size_t i, std::size_t j) const { return j == i + 1 || error(i, j) <= tol; }
};

// Greedy: from each kept key, extend while the segment is admissible; keep the last good end.
inline std::size_t greedy_keys(const RefAdmissible& ok) {
  const std::size_t n = ok.q.size();
  std::size_t keys = 1, i = 0;
  while (i + 1 < n) {
    std::size_t j = i + 1;
    while (j + 1 < n && ok(i, j + 1)) ++j;
    i = j;
    ++keys;
  }
  return keys;
}

// Ramer-Douglas-Peucker: split at the source key farthest from the segment's playback until
// every segment is admissible.
inline std::size_t rdp_keys(const RefAdmissible& ok, std::size_t i, std::size_t j) {
  if (ok(i, j)) return 1;  // segments (each adds its end key)
  std::size_t split = i + 1;
  double far = -1.0;
  for (std::size_t k = i + 1; k < j; ++k) {
    const double u = (double(ok.t[k]) - ok.t[i]) / (double(ok.t[j]) - ok.t[i]);
    const double e =
        eigen_angle(to_dq(ok.q[k]), ref_blend(to_dq(ok.q[i]), to_dq(ok.q[j]), u, ok.player));
    if (e > far) far = e, split = k;
  }
  return rdp_keys(ok, i, split) + rdp_keys(ok, split, j);
}
inline std::size_t rdp_keys(const RefAdmissible& ok) {
  return 1 + rdp_keys(ok, 0, ok.q.size() - 1);
}

// Exhaustive shortest path over every admissible segment (no pruning): the true optimum.
inline std::size_t optimal_keys(const RefAdmissible& ok) {
  const std::size_t n = ok.q.size();
  std::vector<std::size_t> best(n, n + 1);
  best[0] = 1;
  for (std::size_t j = 1; j < n; ++j)
    for (std::size_t i = 0; i < j; ++i)
      if (best[i] + 1 < best[j] && ok(i, j)) best[j] = best[i] + 1;
  return best[n - 1];
}

// A smooth random rotation track: the rotation vector is a sum of three random sinusoids
// (amplitudes up to `amplitude_deg`, 0.3 to 2.5 Hz), sampled at `rate` Hz for `seconds`, signs
// made continuous.
struct SmoothTrack {
  std::vector<float> times;
  std::vector<glm::quat> values;
};

inline SmoothTrack smooth_track(unsigned seed, double seconds, double rate,
                                double amplitude_deg = 60.0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), freq(0.3, 2.5), phase(0.0, 2 * kPi);
  Eigen::Vector3d amp[3];
  double w[3], ph[3];
  for (int m = 0; m < 3; ++m) {
    amp[m] = Eigen::Vector3d(uni(rng), uni(rng), uni(rng)) * (amplitude_deg * kPi / 180.0 / 1.7);
    w[m] = 2 * kPi * freq(rng);
    ph[m] = phase(rng);
  }
  SmoothTrack track;
  const int n = int(seconds * rate) + 1;
  for (int k = 0; k < n; ++k) {
    const float t = float(k / rate);
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    for (int m = 0; m < 3; ++m) v += amp[m] * std::sin(w[m] * t + ph[m]);
    const double angle = v.norm();
    const Eigen::Quaterniond e(Eigen::AngleAxisd(
        angle, angle > 0 ? Eigen::Vector3d(v / angle) : Eigen::Vector3d::UnitX()));
    glm::quat q;
    q.x = float(e.x()), q.y = float(e.y()), q.z = float(e.z()), q.w = float(e.w());
    if (!track.values.empty() && glm::dot(track.values.back(), q) < 0.0f) q = -q;
    track.times.push_back(t);
    track.values.push_back(q);
  }
  return track;
}

}  // namespace rotclean::test
