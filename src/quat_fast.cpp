// normalize_keys and make_continuous (see quat.hpp), bit-identical to the exact scalar routines
// in quat.cpp (detail::*_reference), which they fall back on key by key where a fast proof does
// not hold; together about 12x faster than those (0.16 of memcpy's bandwidth: README "Speed").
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
// - Continuity: detail::proven_dot_sign (the double sum of four exact products, with its error
//   bound) decides where it can; otherwise the exact expansion does.
// The arithmetic runs over blocks of 256 keys, component by component, in loops GCC vectorizes
// (AVX2 clones where the CPU has it: vector_kernel.hpp); a block whose every key is good and every
// pair proven skips the scalar decisions, others run them key by key.
#include <algorithm>
#include <cmath>

#include "quat_exact.hpp"
#include "rotclean/quat.hpp"
#include "vector_kernel.hpp"

namespace rotclean {
namespace {

constexpr std::size_t kBlock = 256;

// One block of normalized keys, component by component (SoA: the loops below then need no
// shuffles), with what the scalar decisions need.
struct Normalized {
  float x[kBlock], y[kBlock], z[kBlock], w[kBlock];
  double dot_prev[kBlock];  // dot(normalized key i - 1, normalized key i)
  unsigned char bad[kBlock];
  unsigned char off_unit[kBlock];
  glm::quat key(std::size_t i) const { return quat_from_xyzw(x[i], y[i], z[i], w[i]); }
  void set(std::size_t i, const glm::quat& q) {
    x[i] = q.x;
    y[i] = q.y;
    z[i] = q.z;
    w[i] = q.w;
  }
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
    out.x[i] = float(x * inv);
    out.y[i] = float(y * inv);
    out.z[i] = float(z * inv);
    out.w[i] = float(w * inv);
  }
}

// dot_prev for keys 1..n-1 of the block, and how many keys need the scalar decisions (a bad
// key, or a dot product too near zero for the fast proof); key 0 is left to the caller.
ROTCLEAN_VECTOR_KERNEL std::size_t dots_block(std::size_t n, Normalized& b) {
  std::size_t attention = b.bad[0];
  for (std::size_t i = 1; i < n; ++i) {
    const double d = double(b.x[i - 1]) * b.x[i] + double(b.y[i - 1]) * b.y[i] +
                     double(b.z[i - 1]) * b.z[i] + double(b.w[i - 1]) * b.w[i];
    b.dot_prev[i] = d;
    attention += b.bad[i] | !(std::fabs(d) > 1e-5);
  }
  return attention;
}

ROTCLEAN_VECTOR_KERNEL std::size_t count_off_unit(std::size_t n, const Normalized& b) {
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) count += b.off_unit[i];
  return count;
}

ROTCLEAN_VECTOR_KERNEL void store_block(const Normalized& b, std::size_t n, glm::quat* keys) {
  for (std::size_t i = 0; i < n; ++i) {
    keys[i].x = b.x[i];
    keys[i].y = b.y[i];
    keys[i].z = b.z[i];
    keys[i].w = b.w[i];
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
      blk.set(i, raw);  // bad keys are left as they are
      if (!result.bad_key) result.bad_key = base + i;
      st.prev_ok = false;
      continue;
    }
    result.off_unit += blk.off_unit[i];
    bool nudged = false;
    if (st.prev_ok && (st.prev_nudged || !(std::fabs(blk.dot_prev[i]) > 1e-5))) {
      const glm::quat prev = i == 0 ? keys[base - 1] : blk.key(i - 1);
      glm::quat q = blk.key(i);
      nudged = detail::keep_sign_class(prev, q, detail::exact_dot_sign(st.raw_prev, raw) < 0);
      blk.set(i, q);
    }
    st.raw_prev = raw;
    st.prev_ok = true;
    st.prev_nudged = nudged;
  }
}

// Keys [0, n) of a block, component by component.
struct Components {
  float x[kBlock + 1], y[kBlock + 1], z[kBlock + 1], w[kBlock + 1];
};

ROTCLEAN_VECTOR_KERNEL void load_block(const glm::quat* keys, std::size_t n, Components& c) {
  for (std::size_t i = 0; i < n; ++i) {
    c.x[i] = keys[i].x;
    c.y[i] = keys[i].y;
    c.z[i] = keys[i].z;
    c.w[i] = keys[i].w;
  }
}

// Signs of dot(key i - 1, key i) for i in [1, n): +1 / -1 when the double sum proves it, 0 when
// only the exact expansion can tell. Returns how many are not +1.
ROTCLEAN_VECTOR_KERNEL std::size_t dot_signs(const Components& c, std::size_t n,
                                             signed char* sign) {
  std::size_t not_positive = 0;
  for (std::size_t i = 1; i < n; ++i) {
    const int s = detail::proven_dot_sign(c.x[i - 1], c.y[i - 1], c.z[i - 1], c.w[i - 1], c.x[i],
                                          c.y[i], c.z[i], c.w[i]);
    sign[i] = static_cast<signed char>(s);
    not_positive += s != 1;
  }
  return not_positive;
}

}  // namespace

NormalizeResult normalize_keys(std::span<glm::quat> keys) {
  NormalizeResult result;
  PairState st;
  Normalized blk;
  for (std::size_t base = 0; base < keys.size(); base += kBlock) {
    const std::size_t n = std::min(kBlock, keys.size() - base);
    normalize_block(keys.data() + base, n, blk);
    const std::size_t attention = dots_block(n, blk);
    if (base > 0) {
      const glm::quat p = keys[base - 1];
      blk.dot_prev[0] = double(p.x) * blk.x[0] + double(p.y) * blk.y[0] + double(p.z) * blk.z[0] +
                        double(p.w) * blk.w[0];
    }
    // The common block: every key good, every pair proven in class (key 0's pair included).
    const bool first_ok = !st.prev_ok || (!st.prev_nudged && std::fabs(blk.dot_prev[0]) > 1e-5);
    if (attention == 0 && first_ok) {
      result.off_unit += count_off_unit(n, blk);
      st = {keys[base + n - 1], true, false};
    } else {
      decide_block(keys, base, n, blk, st, result);
    }
    store_block(blk, n, keys.data() + base);
  }
  return result;
}

std::size_t make_continuous(std::span<glm::quat> keys) {
  std::size_t flips = 0;
  signed char sign[kBlock + 1];
  Components c;
  // Block b covers keys [base, base + n); its signs compare each key with the one before, the
  // first with keys[base - 1] as already fixed, the others with keys as they were.
  for (std::size_t base = 1; base < keys.size(); base += kBlock) {
    const std::size_t n = std::min(kBlock, keys.size() - base);
    load_block(keys.data() + base - 1, n + 1, c);
    if (dot_signs(c, n + 1, sign) == 0) continue;  // every dot proven positive: nothing to negate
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
