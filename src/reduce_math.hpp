// Private double-precision quaternion helpers shared by reduce.cpp, quantize.cpp and budget.cpp:
// the hot loops of reduction evaluate many points of one segment, so the segment's angle is
// computed once (Arc) and each point costs two sines.
#pragma once
#include <algorithm>
#include <cmath>
#include <glm/ext/quaternion_double.hpp>
#include <glm/gtc/quaternion.hpp>

#include "small_trig.hpp"

namespace rotclean::reduce_detail {

inline constexpr double kPi = 3.14159265358979323846;

// Component-wise (no constructor argument order involved).
inline glm::dquat to_d(const glm::quat& q) {
  glm::dquat d;
  d.x = q.x;
  d.y = q.y;
  d.z = q.z;
  d.w = q.w;
  return d;
}

inline glm::quat to_f(const glm::dquat& d) {
  glm::quat q;
  q.x = static_cast<float>(d.x);
  q.y = static_cast<float>(d.y);
  q.z = static_cast<float>(d.z);
  q.w = static_cast<float>(d.w);
  return q;
}

inline glm::dquat normalized(const glm::dquat& q) {
  const double len = std::sqrt(glm::dot(q, q));
  return len > 0.0 ? q * (1.0 / len) : glm::dquat(1.0, 0.0, 0.0, 0.0);
}

// Rotation angle between two unit quaternions (q and -q alike), accurate near 0 and near pi:
// 4 atan2(|a - b|, |a + b|) with b on a's side (the angle on the unit sphere is half of it).
inline double angle_between(const glm::dquat& a, glm::dquat b) {
  if (glm::dot(a, b) < 0.0) b = -b;
  const glm::dquat d = a - b, s = a + b;
  return 4.0 * atan2_small(std::sqrt(glm::dot(d, d)), std::sqrt(glm::dot(s, s)));
}

// The short arc from a to b as a glTF player takes it (b negated when dot < 0).
struct Arc {
  glm::dquat a, b;
  double dot = 1.0;    // >= 0 after the short-arc choice
  double theta = 0.0;  // angle between a and b on the unit sphere (half the rotation angle)
  double inv_sin = 0.0;

  Arc(const glm::dquat& from, const glm::dquat& to) : a(from), b(to) {
    dot = glm::dot(a, b);
    if (dot < 0.0) {
      b = -b;
      dot = -dot;
    }
    const glm::dquat d = a - b, s = a + b;
    theta = 2.0 * atan2_small(std::sqrt(glm::dot(d, d)), std::sqrt(glm::dot(s, s)));
    inv_sin = theta > 1e-7 ? 1.0 / sin_small(theta) : 0.0;
  }

  glm::dquat slerp(double u) const {
    if (inv_sin == 0.0) return nlerp(u);  // below 1e-7 rad the two agree to ~1e-21
    const double wa = sin_small((1.0 - u) * theta) * inv_sin;
    const double wb = sin_small(u * theta) * inv_sin;
    return a * wa + b * wb;
  }

  glm::dquat nlerp(double u) const { return normalized(a * (1.0 - u) + b * u); }
};

}  // namespace rotclean::reduce_detail
