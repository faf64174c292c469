// Shoemake's squad through a track's keys (see squad.hpp for the construction and its promise).
#include "rotclean/squad.hpp"

#include <algorithm>
#include <cmath>
#include <glm/ext/quaternion_double.hpp>
#include <stdexcept>

#include "rotclean/quat.hpp"

namespace rotclean {

namespace {

glm::dquat to_d(const glm::quat& q) { return glm::dquat(q.w, q.x, q.y, q.z); }

glm::dquat log_d(glm::dquat q) {
  // q is a unit quaternion on the hemisphere w >= 0 or not: atan2 handles every angle and stays
  // accurate as the vector part goes to zero (where log -> the vector part itself).
  const double s = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z);
  if (s == 0.0) return glm::dquat(0.0, 0.0, 0.0, 0.0);
  const double a = std::atan2(s, q.w);
  const double k = a / s;
  return glm::dquat(0.0, q.x * k, q.y * k, q.z * k);
}

glm::dquat exp_d(const glm::dquat& v) {
  const double a = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
  if (a == 0.0) return glm::dquat(1.0, 0.0, 0.0, 0.0);
  const double k = std::sin(a) / a;
  return glm::dquat(std::cos(a), v.x * k, v.y * k, v.z * k);
}

}  // namespace

glm::quat quat_log(const glm::quat& q) { return glm::quat(log_d(to_d(q))); }

glm::quat quat_exp(const glm::quat& v) { return glm::quat(exp_d(to_d(v))); }

SquadCurve make_squad(std::span<const float> times, std::span<const glm::quat> values) {
  if (times.empty() || times.size() != values.size()) {
    throw std::invalid_argument("make_squad: times and values must have the same non-zero size");
  }
  SquadCurve c;
  c.times.assign(times.begin(), times.end());
  c.keys.assign(values.begin(), values.end());
  make_continuous(c.keys);
  const std::size_t n = c.keys.size();
  c.controls = c.keys;
  for (std::size_t i = 1; i + 1 < n; ++i) {
    const glm::dquat q = glm::normalize(to_d(c.keys[i]));
    const glm::dquat qi = glm::conjugate(q);
    const glm::dquat a = log_d(glm::normalize(qi * to_d(c.keys[i + 1])));
    const glm::dquat b = log_d(glm::normalize(qi * to_d(c.keys[i - 1])));
    const double d0 = double(c.times[i]) - double(c.times[i - 1]);
    const double d1 = double(c.times[i + 1]) - double(c.times[i]);
    const double k = -1.0 / (2.0 * (d0 + d1));
    const glm::dquat v(0.0, k * (d1 * b.x + d0 * a.x), k * (d1 * b.y + d0 * a.y),
                       k * (d1 * b.z + d0 * a.z));
    c.controls[i] = glm::quat(glm::normalize(q * exp_d(v)));
  }
  return c;
}

glm::quat squad(const glm::quat& q0, const glm::quat& q1, const glm::quat& s0, const glm::quat& s1,
                float h) {
  return slerp(slerp(q0, q1, h), slerp(s0, s1, h), 2.0f * h * (1.0f - h));
}

glm::quat sample(const SquadCurve& curve, float t) {
  const auto& ts = curve.times;
  if (ts.empty()) return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
  if (t <= ts.front()) return curve.keys.front();
  if (t >= ts.back()) return curve.keys.back();
  // The segment [ts[i], ts[i+1]) holding t.
  const std::size_t i = std::size_t(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin()) - 1;
  const float h = float((double(t) - ts[i]) / (double(ts[i + 1]) - ts[i]));
  return squad(curve.keys[i], curve.keys[i + 1], curve.controls[i], curve.controls[i + 1], h);
}

}  // namespace rotclean
