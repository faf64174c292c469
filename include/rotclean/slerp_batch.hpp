// Batched short-arc slerp with no trigonometry per sample. A segment (a, b) is prepared once
// (`slerp_arc`: the 4-vector angle theta in [0, pi/2] and the unit c orthogonal to a in the plane
// of a and b, in double), then every sample is slerp(a, b, t) = cos(t theta) a + sin(t theta) c,
// with sin and cos from fixed polynomials (Taylor to degree 11 / 12 on [0, pi/2], truncation
// error below 6e-8) evaluated in double and rounded to float once.
//
// Promises (tests/test_slerp_batch.cpp checks them against a long-double reference over a fine
// sweep of rotation angles 0..pi, near 0 and near pi included, and random quaternions):
// - the same short-arc rule as rotclean::slerp and glTF: b is negated when the exact dot product
//   of a and b is negative (an exactly zero dot keeps b);
// - for unit-length a and b, every result is within 1e-6 rad (rotation angle) of exact slerp,
//   and its length is within 1e-6 of 1 (it is not renormalized);
// - t == 0 returns a and t == 1 returns the short-arc b bit for bit, as rotclean::slerp does;
// - inputs that are not unit length are normalized in double first.
// Per sample: about 25 multiplies and adds, no call, vectorized (AVX2 where the CPU has it);
// tools/bench/bench_slerp.cpp compares it with glm::slerp (README "Speed").
#pragma once
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <span>

namespace rotclean {

struct SlerpArc {
  double a[4];      // unit a: x, y, z, w
  double c[4];      // unit, orthogonal to a, towards the short-arc b (zero when theta == 0)
  double theta;     // 4-vector angle between a and the short-arc b, in [0, pi/2]
  glm::quat a_key;  // a and the short-arc b exactly as given, for t == 0 and t == 1
  glm::quat b_key;
};

// Prepares the segment from a to b. a and b must be finite and non-zero.
SlerpArc slerp_arc(const glm::quat& a, const glm::quat& b);

// One sample of a prepared segment.
glm::quat slerp_eval(const SlerpArc& arc, float t);

// out[i] = slerp(a, b, t[i]); out.size() must equal t.size().
void slerp_batch(const SlerpArc& arc, std::span<const float> t, std::span<glm::quat> out);

// Many segments: arcs[i] = slerp_arc(keys[i], keys[i + 1]); arcs.size() == keys.size() - 1.
void slerp_arcs(std::span<const glm::quat> keys, std::span<SlerpArc> arcs);

// out[i] = slerp along arcs[segment[i]] at t[i] (segment[i] < arcs.size()).
void slerp_segments(std::span<const SlerpArc> arcs, std::span<const std::uint32_t> segment,
                    std::span<const float> t, std::span<glm::quat> out);

}  // namespace rotclean
