// The quaternion engine's exact routines (quat.cpp), shared with its fast paths (quat_fast.cpp)
// and the batched slerp (slerp_batch.cpp) so all decide signs identically. The *_reference
// functions are the plain scalar definitions that normalize_keys and make_continuous must match
// bit for bit (tests/test_quat_fast.cpp compares them).
#pragma once
#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <span>

#include "rotclean/quat.hpp"

namespace rotclean::detail {

// -1, 0 or +1: the sign of the exact dot product of a and b (finite components).
int exact_dot_sign(const glm::quat& a, const glm::quat& b);

// The sign of the exact dot product when the double sum of the four (exact) products proves it,
// else 0: that sum is within 3.4e-16 * sum |p_i| of the exact dot, so beyond 1e-15 * sum |p_i|
// its sign is the exact one. Branch-free, so loops over keys vectorize.
inline int proven_dot_sign(float ax, float ay, float az, float aw, float bx, float by, float bz,
                           float bw) {
  const double p0 = double(ax) * bx, p1 = double(ay) * by, p2 = double(az) * bz,
               p3 = double(aw) * bw;
  const double d = p0 + p1 + p2 + p3;
  const double bound = 1e-15 * (std::fabs(p0) + std::fabs(p1) + std::fabs(p2) + std::fabs(p3));
  return (d > bound) - (d < -bound);
}

inline int proven_dot_sign(const glm::quat& a, const glm::quat& b) {
  return proven_dot_sign(a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w);
}

// exact_dot_sign, cheaper where the double sum proves the sign.
inline int dot_sign(const glm::quat& a, const glm::quat& b) {
  const int s = proven_dot_sign(a, b);
  return s != 0 ? s : exact_dot_sign(a, b);
}

// Makes the dot product of prev and q fall in the sign class `negative` (dot < 0) or not (dot
// >= 0), exactly and as players compute it in float and double, by nudging q a few ulps when
// it does not. Returns whether q was changed.
bool keep_sign_class(const glm::quat& prev, glm::quat& q, bool negative);

NormalizeResult normalize_keys_reference(std::span<glm::quat> keys);
std::size_t make_continuous_reference(std::span<glm::quat> keys);

}  // namespace rotclean::detail
