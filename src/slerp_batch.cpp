// Batched short-arc slerp (see slerp_batch.hpp). The per-sample loop is straight-line double
// arithmetic that GCC vectorizes (ROTCLEAN_VECTOR_KERNEL); the exact endpoints are patched in a
// second, scalar pass.
#include "rotclean/slerp_batch.hpp"

#include <cmath>

#include "quat_exact.hpp"
#include "vector_kernel.hpp"

namespace rotclean {
namespace {

// sin(x) and cos(x) for x in [0, pi/2] by their Taylor series to x^11 and x^12 (Horner in x^2):
// the first omitted terms are below 5.7e-8 and 6.4e-9 there (at pi/2; far less for smaller x),
// and the direction they give is off by less than 6e-8 rad (the test bounds the total).
inline void sincos_poly(double x, double& s, double& c) {
  const double x2 = x * x;
  s = -1.0 / 39916800.0;
  s = s * x2 + 1.0 / 362880.0;
  s = s * x2 - 1.0 / 5040.0;
  s = s * x2 + 1.0 / 120.0;
  s = s * x2 - 1.0 / 6.0;
  s = x + x * x2 * s;  // x - x^3/3! + ... - x^11/11!
  c = 1.0 / 479001600.0;
  c = c * x2 - 1.0 / 3628800.0;
  c = c * x2 + 1.0 / 40320.0;
  c = c * x2 - 1.0 / 720.0;
  c = c * x2 + 1.0 / 24.0;
  c = c * x2 - 0.5;
  c = 1.0 + x2 * c;  // 1 - x^2/2! + ... + x^12/12!
}

inline glm::quat eval_interior(const SlerpArc& arc, float t) {
  double s, c;
  sincos_poly(double(t) * arc.theta, s, c);
  glm::quat q;
  q.x = static_cast<float>(c * arc.a[0] + s * arc.c[0]);
  q.y = static_cast<float>(c * arc.a[1] + s * arc.c[1]);
  q.z = static_cast<float>(c * arc.a[2] + s * arc.c[2]);
  q.w = static_cast<float>(c * arc.a[3] + s * arc.c[3]);
  return q;
}

inline glm::quat eval(const SlerpArc& arc, float t) {
  if (t == 0.0f) return arc.a_key;
  if (t == 1.0f) return arc.b_key;
  return eval_interior(arc, t);
}

ROTCLEAN_VECTOR_KERNEL void eval_all(const SlerpArc& arc, const float* t, std::size_t n,
                                     glm::quat* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = eval_interior(arc, t[i]);
}

void unit4(const glm::quat& q, double out[4]) {
  const double v[4] = {q.x, q.y, q.z, q.w};
  // Squares of floats cannot under- or overflow in double, so no rescaling is needed.
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
  const double inv = n > 0 ? 1.0 / n : 0.0;
  for (int i = 0; i < 4; ++i) out[i] = v[i] * inv;
}

}  // namespace

SlerpArc slerp_arc(const glm::quat& a, const glm::quat& b) {
  SlerpArc arc;
  arc.a_key = a;
  arc.b_key = detail::dot_sign(a, b) < 0 ? -b : b;
  double ub[4];
  unit4(a, arc.a);
  unit4(arc.b_key, ub);
  double d = 0.0;
  for (int i = 0; i < 4; ++i) d += arc.a[i] * ub[i];
  // v = b - (a.b) a is orthogonal to a with |v| = sin(theta); atan2(|v|, a.b) is accurate at
  // both ends (near 0, where acos loses half its digits, and near pi/2).
  double v[4], n2 = 0.0;
  for (int i = 0; i < 4; ++i) {
    v[i] = ub[i] - d * arc.a[i];
    n2 += v[i] * v[i];
  }
  const double n = std::sqrt(n2);
  arc.theta = n > 0 ? std::atan2(n, d < 0 ? 0.0 : d) : 0.0;  // d < 0 only by rounding
  const double inv = n > 0 ? 1.0 / n : 0.0;
  for (int i = 0; i < 4; ++i) arc.c[i] = v[i] * inv;
  return arc;
}

glm::quat slerp_eval(const SlerpArc& arc, float t) { return eval(arc, t); }

void slerp_batch(const SlerpArc& arc, std::span<const float> t, std::span<glm::quat> out) {
  const std::size_t n = t.size() < out.size() ? t.size() : out.size();
  eval_all(arc, t.data(), n, out.data());
  for (std::size_t i = 0; i < n; ++i) {
    if (t[i] == 0.0f) out[i] = arc.a_key;
    if (t[i] == 1.0f) out[i] = arc.b_key;
  }
}

void slerp_arcs(std::span<const glm::quat> keys, std::span<SlerpArc> arcs) {
  for (std::size_t i = 0; i + 1 < keys.size() && i < arcs.size(); ++i)
    arcs[i] = slerp_arc(keys[i], keys[i + 1]);
}

void slerp_segments(std::span<const SlerpArc> arcs, std::span<const std::uint32_t> segment,
                    std::span<const float> t, std::span<glm::quat> out) {
  const std::size_t n = t.size() < out.size() ? t.size() : out.size();
  for (std::size_t i = 0; i < n && i < segment.size(); ++i) out[i] = eval(arcs[segment[i]], t[i]);
}

}  // namespace rotclean
