// Shoemake's squad (spherical quadrangle interpolation) through a track's keys: a spherical
// cubic that passes through every key and whose angular velocity is continuous at every key,
// the smooth alternative to slerp that `rotclean diff --modes squad` compares against.
//
// The curve is built on sign-continuous keys (each key on the same hemisphere as the previous
// one), so it never takes the long way between two keys. Inner control points follow Shoemake,
// generalised to uneven key times: at key i, with a = log(q_i^-1 q_i+1), b = log(q_i^-1 q_i-1)
// and segment durations d0 = t_i - t_i-1, d1 = t_i+1 - t_i,
//   s_i = q_i exp(-(d1 b + d0 a) / (2 (d0 + d1)))
// which matches the angular velocity (per second) on both sides of the key; at uniform times it
// is Shoemake's s_i = q_i exp(-(a + b) / 4). The end keys use s = q (no curvature there). Keys on
// one great circle at constant angular speed give s_i = q_i, and squad reduces to slerp.
#pragma once
#include <glm/gtc/quaternion.hpp>
#include <span>
#include <vector>

namespace rotclean {

struct SquadCurve {
  std::vector<float> times;         // key times, strictly increasing
  std::vector<glm::quat> keys;      // sign-continuous unit keys
  std::vector<glm::quat> controls;  // Shoemake's inner control point s_i per key
};

// Builds the curve through (times[i], values[i]); values need not be sign-continuous (a copy is
// made continuous). times and values must have the same non-zero size.
SquadCurve make_squad(std::span<const float> times, std::span<const glm::quat> values);

// squad(q0, q1, s0, s1, h) = slerp(slerp(q0, q1, h), slerp(s0, s1, h), 2 h (1 - h)), h in [0, 1].
glm::quat squad(const glm::quat& q0, const glm::quat& q1, const glm::quat& s0, const glm::quat& s1,
                float h);

// The curve at time t; times outside the keys clamp to the first / last key.
glm::quat sample(const SquadCurve& curve, float t);

// Quaternion logarithm and exponential of unit / pure quaternions (double precision inside):
// log(cos a + sin a n) = a n, exp(a n) = cos a + sin a n.
glm::quat quat_log(const glm::quat& q);
glm::quat quat_exp(const glm::quat& v);

}  // namespace rotclean
