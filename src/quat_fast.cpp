// normalize_keys and make_continuous (see quat.hpp) at memory speed, bit-identical to the exact
// scalar routines in quat.cpp (detail::*_reference), which they fall back on key by key.
//
// Why the fast path is exact:
// - Normalizing: for float components the squares and their sum can neither under- nor overflow
//   in double (float's range is 1e-45 .. 3e38), so the reference's power-of-two rescaling changes
//   no rounding: sqrt, 1/n and c * (1/n) give the same doubles unscaled, hence the same floats.
// - The sign class of a normalized pair: when |dot| of the two normalized keys (products exact in
//   double, the sum off by < 1e-15) exceeds 1e-5, the exact dot, glm's float dot (off by < 4e-7)
//   and the raw keys' exact dot (normalizing moves it by < 2e-7) all have its sign, so the
//   reference's class check passes and nothing is nudged. Otherwise, or when the previous key was
//   nudged (by up to 256 ulps), the reference's check runs.
// - Continuity: the double sum of four exact products is within 3.4e-16 * sum |p_i| of the exact
//   dot, so |dot| > 1e-15 * sum |p_i| proves its sign; otherwise the exact expansion decides.
// The arithmetic runs over blocks of keys in loops GCC vectorizes (AVX2 clones where the CPU has
// it: target_clones picks at load time); the decisions are a scalar pass over each block.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "quat_exact.hpp"
#include "rotclean/quat.hpp"
#include "vector_kernel.hpp"

namespace rotclean {
namespace {

constexpr std::size_t kBlock = 256;

struct Normalized {
  glm::quat key[kBlock];
  double dot_prev[kBlock];  // dot(normalized key i - 1, normalized key i)
  unsigned char bad[kBlock];
  unsigned char off_unit[kBlock];
};

// The vectorizable part of normalizing keys[0, n): the reference's double arithmetic unscaled,
// with no branch or select (so GCC vectorizes it). Bad keys (zero or not finite: the squared
// length is 0, inf or NaN) come out as garbage and are restored by decide_block.
ROTCLEAN_VECTOR_KERNEL void normalize_block(const glm::quat* keys, std::size_t n, Normalized& out) {
  for (std::size_t i = 0; i < n; ++i) {
    const double x = keys[i].x, y = keys[i].y, z = keys[i].z, w = keys[i].w;
    const double n2 = x * x + y * y + z * z + w * w;
    const double len = std::sqrt(n2);
    const double inv = 1.0 / len;
    out.bad[i] = !((n2 > 0) & (n2 <= 1e300));
    out.off_unit[i] = std::fabs(len - 1.0) > 1e-3;
    out.key[i].x = float(x * inv);
    out.key[i].y = float(y * inv);
    out.key[i].z = float(z * inv);
    out.key[i].w = float(w * inv);
  }
}

ROTCLEAN_VECTOR_KERNEL void dots_block(const glm::quat& first_prev, std::size_t n,
                                       Normalized& out) {
  const glm::quat& f = out.key[0];
  out.dot_prev[0] = double(first_prev.x) * f.x + double(first_prev.y) * f.y +
                    double(first_prev.z) * f.z + double(first_prev.w) * f.w;
  for (std::size_t i = 1; i < n; ++i) {
    const glm::quat& a = out.key[i - 1];
    const glm::quat& b = out.key[i];
    out.dot_prev[i] = double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z + double(a.w) * b.w;
  }
}

// What normalize_keys carries from one block to the next.
struct PairState {
  glm::quat raw_prev{};
  bool prev_ok = false;
  bool prev_nudged = false;
};

// The reference's decisions over one normalized block whose keys start at keys[base].
void decide_block(std::span<glm::quat> keys, std::size_t base, std::size_t n, Normalized& blk,
                  PairState& st, NormalizeResult& result) {
  for (std::size_t i = 0; i < n; ++i) {
    const glm::quat raw = keys[base + i];
    if (blk.bad[i]) {
      blk.key[i] = raw;  // bad keys are left as they are
      if (!result.bad_key) result.bad_key = base + i;
      st.prev_ok = false;
      continue;
    }
    result.off_unit += blk.off_unit[i];
    bool nudged = false;
    if (st.prev_ok && (st.prev_nudged || !(std::fabs(blk.dot_prev[i]) > 1e-5))) {
      const glm::quat& prev = i == 0 ? keys[base - 1] : blk.key[i - 1];
      nudged =
          detail::keep_sign_class(prev, blk.key[i], detail::exact_dot_sign(st.raw_prev, raw) < 0);
    }
    st.raw_prev = raw;
    st.prev_ok = true;
    st.prev_nudged = nudged;
  }
}

// Signs of dot(keys[i - 1], keys[i]) for i in [1, n): +1 / -1 when the double sum proves it,
// 0 when only the exact expansion can tell.
ROTCLEAN_VECTOR_KERNEL void dot_signs(const glm::quat* keys, std::size_t n, signed char* sign) {
  for (std::size_t i = 1; i < n; ++i) {
    const glm::quat& a = keys[i - 1];
    const glm::quat& b = keys[i];
    const double p0 = double(a.x) * b.x, p1 = double(a.y) * b.y, p2 = double(a.z) * b.z,
                 p3 = double(a.w) * b.w;
    const double d = p0 + p1 + p2 + p3;
    const double bound = 1e-15 * (std::fabs(p0) + std::fabs(p1) + std::fabs(p2) + std::fabs(p3));
    sign[i] = static_cast<signed char>((d > bound) - (d < -bound));
  }
}

}  // namespace

NormalizeResult normalize_keys(std::span<glm::quat> keys) {
  NormalizeResult result;
  PairState st;
  Normalized blk;
  for (std::size_t base = 0; base < keys.size(); base += kBlock) {
    const std::size_t n = std::min(kBlock, keys.size() - base);
    normalize_block(keys.data() + base, n, blk);
    dots_block(base > 0 ? keys[base - 1] : blk.key[0], n, blk);
    decide_block(keys, base, n, blk, st, result);
    std::memcpy(keys.data() + base, blk.key, n * sizeof(glm::quat));
  }
  return result;
}

std::size_t make_continuous(std::span<glm::quat> keys) {
  std::size_t flips = 0;
  signed char sign[kBlock + 1];
  // Block b covers keys [base, base + n); its signs compare each key with the one before, the
  // first with keys[base - 1] as already fixed, the others with keys as they were.
  for (std::size_t base = 1; base < keys.size(); base += kBlock) {
    const std::size_t n = std::min(kBlock, keys.size() - base);
    dot_signs(keys.data() + base - 1, n + 1, sign);
    bool prev_flipped = false;  // keys[base - 1] is final: its sign is in sign[1] already
    for (std::size_t i = 0; i < n; ++i) {
      glm::quat& q = keys[base + i];
      const int s = sign[i + 1];
      // dot(final previous, q) = -dot(original previous, q) when the previous key was negated.
      const bool negative =
          s != 0 ? (s < 0) != prev_flipped : detail::exact_dot_sign(keys[base + i - 1], q) < 0;
      if (negative) {
        q = -q;
        ++flips;
      }
      prev_flipped = negative;
    }
  }
  return flips;
}

}  // namespace rotclean
