// The quaternion engine's exact routines (quat.cpp), shared with its fast paths (quat_fast.cpp)
// and the batched slerp (slerp_batch.cpp) so all decide signs identically. The *_reference
// functions are the plain scalar definitions that normalize_keys and make_continuous must match
// bit for bit (tests/test_quat_fast.cpp compares them).
#pragma once
#include <glm/gtc/quaternion.hpp>
#include <span>

#include "rotclean/quat.hpp"

namespace rotclean::detail {

// -1, 0 or +1: the sign of the exact dot product of a and b (finite components).
int exact_dot_sign(const glm::quat& a, const glm::quat& b);

// Makes the dot product of prev and q fall in the sign class `negative` (dot < 0) or not (dot
// >= 0), exactly and as players compute it in float and double, by nudging q a few ulps when
// it does not. Returns whether q was changed.
bool keep_sign_class(const glm::quat& prev, glm::quat& q, bool negative);

NormalizeResult normalize_keys_reference(std::span<glm::quat> keys);
std::size_t make_continuous_reference(std::span<glm::quat> keys);

}  // namespace rotclean::detail
