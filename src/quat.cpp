// The quaternion engine (see quat.hpp): the exact routines. normalize_keys and make_continuous
// themselves are the fast paths in quat_fast.cpp, which fall back on these. Every decision that
// depends on the sign of a dot product uses its exact sign (products of floats are exact in double;
// their sum is kept as an error-free expansion), so no rounding can decide which way a key turns.
// Arithmetic on values is done in double and rounded to float once at the end.
#include "rotclean/quat.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "quat_exact.hpp"

namespace rotclean {

glm::quat quat_from_xyzw(float x, float y, float z, float w) { return glm::quat(w, x, y, z); }

glm::quat quat_from_xyzw(const float* xyzw) {
  return quat_from_xyzw(xyzw[0], xyzw[1], xyzw[2], xyzw[3]);
}

std::array<float, 4> quat_to_xyzw(const glm::quat& q) { return {q.x, q.y, q.z, q.w}; }

namespace {

struct Q4 {
  double c[4];  // x, y, z, w
};

Q4 to_double(const glm::quat& q) { return {{q.x, q.y, q.z, q.w}}; }

glm::quat to_float(const Q4& q) {
  return quat_from_xyzw(static_cast<float>(q.c[0]), static_cast<float>(q.c[1]),
                        static_cast<float>(q.c[2]), static_cast<float>(q.c[3]));
}

double dot(const Q4& a, const Q4& b) {
  return a.c[0] * b.c[0] + a.c[1] * b.c[1] + a.c[2] * b.c[2] + a.c[3] * b.c[3];
}

double norm(const Q4& q) { return std::sqrt(dot(q, q)); }

// Knuth's TwoSum: s + e == a + b exactly.
void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bv = s - a;
  e = (a - (s - bv)) + (b - bv);
}

}  // namespace

// The exact sign (-1, 0, +1) of dot(a, b) for finite float quaternions: each product of two
// floats is exact in double (48 significant bits, no under- or overflow), and Shewchuk's
// grow-expansion keeps their sum exact as non-overlapping components whose largest non-zero one
// carries the sign.
int detail::exact_dot_sign(const glm::quat& a, const glm::quat& b) {
  const double p[4] = {double(a.x) * b.x, double(a.y) * b.y, double(a.z) * b.z, double(a.w) * b.w};
  double e[4];
  int n = 0;
  for (double v : p) {
    double q = v;
    for (int i = 0; i < n; ++i) two_sum(q, e[i], q, e[i]);
    e[n++] = q;
  }
  for (int i = n - 1; i >= 0; --i) {
    if (e[i] > 0) return 1;
    if (e[i] < 0) return -1;
  }
  return 0;
}

namespace {

using detail::exact_dot_sign;

bool finite(const glm::quat& q) {
  return std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z) && std::isfinite(q.w);
}

// Scales q by a power of two (exact) so that its largest component is in [0.5, 1); returns the
// exponent used, so |q| = |scaled| * 2^exponent. Requires q finite and non-zero.
int scale_to_unit_range(Q4& q) {
  const double m =
      std::max({std::fabs(q.c[0]), std::fabs(q.c[1]), std::fabs(q.c[2]), std::fabs(q.c[3])});
  int exponent = 0;
  std::frexp(m, &exponent);
  for (double& c : q.c) c = std::ldexp(c, -exponent);
  return exponent;
}

// Does the dot product of a and b fall in the sign class `negative` (dot < 0) or not (dot >= 0)
// both exactly and as players compute it in float (glm's order) and in double (sequential)?
bool in_class(const glm::quat& a, const glm::quat& b, bool negative) {
  const int s = exact_dot_sign(a, b);
  const float f = glm::dot(a, b);
  const double d = dot(to_double(a), to_double(b));
  return negative ? (s < 0 && f < 0 && d < 0) : (s >= 0 && f >= 0 && d >= 0);
}

// Steps q one float at a time along the component that moves dot(prev, q) fastest, until the
// dot is in the wanted class. Deliberately not renormalized: the change is a few ulps.
void nudge_into_class(const glm::quat& prev, glm::quat& q, bool negative) {
  int j = 0;
  for (int k = 1; k < 4; ++k)
    if (std::fabs(prev[k]) > std::fabs(prev[j])) j = k;
  // Increase the dot when it must become >= 0, decrease it when it must become < 0.
  const bool up = (prev[j] > 0) != negative;
  const float target =
      up ? std::numeric_limits<float>::infinity() : -std::numeric_limits<float>::infinity();
  for (int step = 0; step < 256 && !in_class(prev, q, negative); ++step)
    q[j] = std::nextafter(q[j], target);
}

// sin(x)/x, accurate for every x including 0.
double sinc(double x) {
  if (std::fabs(x) < 1e-4) return 1.0 - x * x / 6.0;
  return std::sin(x) / x;
}

// The angle between the 4-vectors a and b, in [0, pi], accurate near 0 and near pi.
double angle_between(const Q4& a, const Q4& b) {
  Q4 diff, sum;
  for (int i = 0; i < 4; ++i) {
    diff.c[i] = a.c[i] - b.c[i];
    sum.c[i] = a.c[i] + b.c[i];
  }
  return 2.0 * std::atan2(norm(diff), norm(sum));
}

Q4 normalized(Q4 q) {
  const double n = norm(q);
  if (n > 0) {
    const double inv = 1.0 / n;
    for (double& c : q.c) c *= inv;
  }
  return q;
}

// q / |q| for any finite q, however small (zero stays zero). Squares of float components cannot
// under- or overflow in double (float's range is 1e-45 .. 3e38), so the power-of-two rescaling is
// a guard for doubles from elsewhere and is skipped in the common case.
Q4 unit(Q4 q) {
  const double n2 = dot(q, q);
  if (n2 == 0) {
    if (q.c[0] == 0 && q.c[1] == 0 && q.c[2] == 0 && q.c[3] == 0) return q;
    scale_to_unit_range(q);
  } else if (n2 < 1e-280 || n2 > 1e280) {
    scale_to_unit_range(q);
  }
  return normalized(q);
}

}  // namespace

bool normalize_exact(glm::quat& q) {
  if (!finite(q)) return false;
  Q4 d = to_double(q);
  if (d.c[0] == 0 && d.c[1] == 0 && d.c[2] == 0 && d.c[3] == 0) return false;
  q = to_float(unit(d));
  return true;
}

bool detail::keep_sign_class(const glm::quat& prev, glm::quat& q, bool negative) {
  if (in_class(prev, q, negative)) return false;
  nudge_into_class(prev, q, negative);
  return true;
}

NormalizeResult detail::normalize_keys_reference(std::span<glm::quat> keys) {
  NormalizeResult result;
  glm::quat raw_prev{};
  bool prev_ok = false;
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const glm::quat raw = keys[i];
    bool ok = finite(raw);
    if (ok) {
      Q4 d = to_double(raw);
      if (d.c[0] == 0 && d.c[1] == 0 && d.c[2] == 0 && d.c[3] == 0) {
        ok = false;
      } else {
        const int exponent = scale_to_unit_range(d);
        const double length = std::ldexp(norm(d), exponent);
        if (std::fabs(length - 1.0) > 1e-3) ++result.off_unit;
        keys[i] = to_float(normalized(d));
      }
    }
    if (!ok) {
      if (!result.bad_key) result.bad_key = i;
      prev_ok = false;
      continue;
    }
    // The 180-degree trap: the source's sign class decides the direction a player turns, so
    // the normalized pair must keep it.
    if (prev_ok) keep_sign_class(keys[i - 1], keys[i], exact_dot_sign(raw_prev, raw) < 0);
    raw_prev = raw;
    prev_ok = true;
  }
  return result;
}

bool plays_same_up_to_signs(std::span<const glm::quat> a, std::span<const glm::quat> b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const bool flipped = !(a[k] == b[k]);
    if (flipped && !(a[k] == -b[k])) return false;
    if (k == 0 || flipped == !(a[k - 1] == b[k - 1])) continue;
    const glm::dvec4 p(b[k - 1].x, b[k - 1].y, b[k - 1].z, b[k - 1].w);
    const glm::dvec4 q(b[k].x, b[k].y, b[k].z, b[k].w);
    if (std::abs(glm::dot(p, q)) < 1e-9) return false;
  }
  return true;
}

std::size_t detail::make_continuous_reference(std::span<glm::quat> keys) {
  std::size_t flips = 0;
  for (std::size_t i = 1; i < keys.size(); ++i) {
    if (exact_dot_sign(keys[i - 1], keys[i]) < 0) {
      keys[i] = -keys[i];
      ++flips;
    }
  }
  return flips;
}

glm::quat slerp(const glm::quat& a, const glm::quat& b, float t) {
  const glm::quat bs = exact_dot_sign(a, b) < 0 ? -b : b;
  if (t == 0.0f) return a;
  if (t == 1.0f) return bs;
  const Q4 da = to_double(a), db = to_double(bs);
  const double omega = angle_between(unit(da), unit(db));  // in [0, pi/2]
  const double u = t;
  // sin((1-u)w)/sin(w) and sin(uw)/sin(w) written with sinc, so they tend to 1-u and u as w -> 0.
  const double s = sinc(omega);
  const double w0 = (1.0 - u) * sinc((1.0 - u) * omega) / s;
  const double w1 = u * sinc(u * omega) / s;
  Q4 r;
  for (int i = 0; i < 4; ++i) r.c[i] = w0 * da.c[i] + w1 * db.c[i];
  return to_float(normalized(r));
}

glm::quat nlerp(const glm::quat& a, const glm::quat& b, float t) {
  const glm::quat bs = exact_dot_sign(a, b) < 0 ? -b : b;
  if (t == 0.0f) return a;
  if (t == 1.0f) return bs;
  const Q4 da = to_double(a), db = to_double(bs);
  const double u = t;
  Q4 r;
  for (int i = 0; i < 4; ++i) r.c[i] = (1.0 - u) * da.c[i] + u * db.c[i];
  return to_float(normalized(r));
}

double angle_deg(const glm::quat& a, const glm::quat& b) {
  // The 4-vector angle between a and the nearer of +-b is half the rotation angle; atan2 of the
  // chord lengths keeps it accurate near 0, where acos(|dot|) loses half its digits.
  const Q4 da = unit(to_double(a));
  Q4 db = unit(to_double(b));
  if (exact_dot_sign(a, b) < 0)
    for (double& c : db.c) c = -c;
  return 2.0 * angle_between(da, db) * (180.0 / 3.14159265358979323846);
}

}  // namespace rotclean
