// normalize_keys and make_continuous, and the two in one pass (see quat.hpp), bit-identical to
// the exact scalar routines in quat.cpp (detail::*_reference). On x86-64 CPUs with AVX2 and FMA,
// kernels over blocks of 64 keys prove what the reference would do and skip it (on the 60 s
// clip, bench_quat.cpp: about 0.4 of memcpy's bandwidth as two passes, 0.5-0.9 in one); keys or
// blocks they cannot prove, and other CPUs, take the exact path below, which is the reference's
// arithmetic, vectorized.
//
// Why the exact path is exact:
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
//
// Why the kernels' proofs hold (u = 2^-24, float's unit roundoff):
// - A key is left unchanged by normalizing when t = |n2 - 1| < 2^-24 - 2^-42, n2 the reference's
//   squared length: then 1/sqrt(n2), rounded twice, is 1 + e with |e| <= t/2 + t^2 + 2^-52
//   < 2^-25 - 2^-44, and c * (1 + e), rounded to double, is within |c| (2^-25 - 2^-45) of c. A
//   float c in [2^k, 2^(k+1)) keeps every value closer than 2^(k-25) (2^(k-24) unless c is a
//   power of two, and |c| < 2^(k+1)), a subnormal or zero c every value closer than 2^-150, so
//   the float is c again (and the length is not off 1 by 1e-3, nor the key zero or not finite).
// - The kernel computes n2 - 1 in float from exact parts: c * c + 4 rounds to the grid of 2^-21
//   when c * c < 2, so hi = (c * c + 4) - 4 is c * c within 2^-22, the hi parts and -1 sum exactly
//   (all on that grid, below 8), and lo = c * c - hi is off by <= 2^-47; the lo sum and the last
//   add are off by < 2^-42.6 + u |n2 - 1|. So a computed |n2 - 1| <= 2^-24 - 2^-40 proves
//   t < 2^-24 - 2^-42 (the reference's double sum is off by < 2^-51). Keys with c * c >= 2, zero
//   lengths or NaN / inf come out far above the bound (or NaN) and take the exact path.
// - Pairs of unchanged keys (or an unchanged key after a final normalized one, not nudged): both
//   lengths are below 1 + 2^-22, so the float dot (4 products, 2 levels of sums) is off by
//   < 3.01 u + 2^-147 < 1.8e-7; |float dot| > 2e-5 proves |exact dot| > 1e-5, the case above.
// - Continuity: when every component of a block (and of the key before) is below 2 in magnitude
//   (bit 30 of their OR is clear), the four products are below 4, so a float dot is off by
//   < 3.01 u * 16 + 2^-147 < 2^-18: |float dot| > 2^-18 proves its sign. Negating a key negates
//   its dot with the next key, so key i is negated iff an odd number of the block's dots up to i
//   (the first with the final previous key, the others with the keys as they were) is negative:
//   a prefix XOR. Blocks that fail the proof take the exact path.
// - In one pass: a block the normalizing certificate proves unchanged and in class holds unit
//   keys (components below 2) whose float dots, the first with the final key before, are all
//   above 2e-5 > 2^-18 in magnitude, so the same dots prove the continuity signs.
// The kernels' arithmetic is a proof only: every output byte is the reference's, whatever the CPU.
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "quat_exact.hpp"
#include "rotclean/quat.hpp"
#include "vector_kernel.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define ROTCLEAN_X86_KERNELS 1
#else
#define ROTCLEAN_X86_KERNELS 0
#endif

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

// The exact path over keys [base, base + n), n <= kBlock, carrying st across calls.
void normalize_range(std::span<glm::quat> keys, std::size_t base, std::size_t n, Normalized& blk,
                     PairState& st, NormalizeResult& result) {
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

// The exact continuity step over keys [base, base + n), base >= 1, keys[base - 1] final.
std::size_t continuity_range(std::span<glm::quat> keys, std::size_t base, std::size_t n,
                             Components& c, signed char* sign) {
  load_block(keys.data() + base - 1, n + 1, c);
  if (dot_signs(c, n + 1, sign) == 0) return 0;  // every dot proven positive: nothing to negate
  std::size_t flips = 0;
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
  return flips;
}

#if ROTCLEAN_X86_KERNELS
#define ROTCLEAN_AVX2_FMA __attribute__((target("avx2,fma")))

static_assert(sizeof(glm::quat) == 4 * sizeof(float), "the kernels read keys as packed floats");

constexpr std::size_t kGroup = 8;          // keys per step of the kernels
constexpr std::size_t kFast = 8 * kGroup;  // keys per kernel call: one bit each in a word
// Bounds of the proofs in the file header.
constexpr float kUnit = 0x1p-24f - 0x1p-40f;  // computed |n2 - 1| at most this: key unchanged
constexpr float kPairDot = 2e-5f;             // |float dot| above this: |exact dot| > 1e-5
constexpr float kSignProof = 0x1p-18f;        // |float dot| above this: its sign is exact

// A kernel's lanes hold keys 0 2 4 6 1 3 5 7 of a group; kKeyOrder[m] is lane mask m by key.
constexpr std::array<std::uint8_t, 256> kKeyOrder = [] {
  std::array<std::uint8_t, 256> t{};
  for (unsigned m = 0; m < 256; ++m)
    for (unsigned lane = 0; lane < 8; ++lane)
      if (m >> lane & 1) t[m] |= std::uint8_t(1u << (lane < 4 ? 2 * lane : 2 * lane - 7));
  return t;
}();

std::uint64_t in_key_order(std::uint64_t lanes) {
  std::uint64_t keys = 0;
  while (lanes != 0) {  // the bytes that have a bit set: few, for the signs' masks
    const unsigned shift = unsigned(std::countr_zero(lanes)) & ~7u;
    keys |= std::uint64_t(kKeyOrder[(lanes >> shift) & 0xff]) << shift;
    lanes &= ~(std::uint64_t(0xff) << shift);
  }
  return keys;
}

bool have_avx2_fma() {
  static const bool yes = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return yes;
}

// The sum of each key's four lanes, keys two per register (a: keys 0 1, b: 2 3, c: 4 5, d: 6 7),
// in lanes 0 2 4 6 1 3 5 7: a transpose by unpacks, as a tree (hadd costs more uops).
ROTCLEAN_AVX2_FMA inline __m256 key_sums(__m256 a, __m256 b, __m256 c, __m256 d) {
  const __m256 u = _mm256_add_ps(_mm256_unpacklo_ps(a, b), _mm256_unpackhi_ps(a, b));
  const __m256 v = _mm256_add_ps(_mm256_unpacklo_ps(c, d), _mm256_unpackhi_ps(c, d));
  return _mm256_add_ps(_mm256_shuffle_ps(u, v, 0x44), _mm256_shuffle_ps(u, v, 0xee));
}

ROTCLEAN_AVX2_FMA inline __m256 abs_ps(__m256 v) {
  return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), v);
}

// Float dot of each key of the group at f (32 floats) with the key before it (f[-4, 0)): the
// previous key's data is loaded again at an offset rather than shuffled in (loads are cheaper).
ROTCLEAN_AVX2_FMA inline __m256 pair_dots(const float* f) {
  return key_sums(_mm256_mul_ps(_mm256_loadu_ps(f), _mm256_loadu_ps(f - 4)),
                  _mm256_mul_ps(_mm256_loadu_ps(f + 8), _mm256_loadu_ps(f + 4)),
                  _mm256_mul_ps(_mm256_loadu_ps(f + 16), _mm256_loadu_ps(f + 12)),
                  _mm256_mul_ps(_mm256_loadu_ps(f + 24), _mm256_loadu_ps(f + 20)));
}

// c * c split exactly enough: hi on the grid of 2^-21 (c * c + 4 rounds to it when c * c < 2; the
// subtraction is then exact), lo = c * c - hi rounded (|lo| <= 2^-22, off by <= 2^-47).
ROTCLEAN_AVX2_FMA inline __m256 square_hi(__m256 c, __m256& lo) {
  const __m256 hi = _mm256_sub_ps(_mm256_fmadd_ps(c, c, _mm256_set1_ps(4)), _mm256_set1_ps(4));
  lo = _mm256_fmsub_ps(c, c, hi);
  return hi;
}

// Lane mask of the group's keys (at f) that normalizing leaves unchanged: |n2 - 1| <= kUnit,
// n2 the squared length from square_hi's parts (the sum of the hi parts is exact).
ROTCLEAN_AVX2_FMA inline unsigned unchanged_lanes(const float* f) {
  const __m256 a = _mm256_loadu_ps(f), b = _mm256_loadu_ps(f + 8), c = _mm256_loadu_ps(f + 16),
               d = _mm256_loadu_ps(f + 24);
  // Transposed within each 128-bit half: x holds x of keys 0 2 4 6 | 1 3 5 7, and so on.
  const __m256 t0 = _mm256_unpacklo_ps(a, b), t1 = _mm256_unpackhi_ps(a, b),
               t2 = _mm256_unpacklo_ps(c, d), t3 = _mm256_unpackhi_ps(c, d);
  __m256 lx, ly, lz, lw;
  const __m256 hx = square_hi(_mm256_shuffle_ps(t0, t2, 0x44), lx),
               hy = square_hi(_mm256_shuffle_ps(t0, t2, 0xee), ly),
               hz = square_hi(_mm256_shuffle_ps(t1, t3, 0x44), lz),
               hw = square_hi(_mm256_shuffle_ps(t1, t3, 0xee), lw);
  const __m256 h =
      _mm256_add_ps(_mm256_add_ps(hx, hy), _mm256_add_ps(hz, _mm256_sub_ps(hw, _mm256_set1_ps(1))));
  const __m256 l = _mm256_add_ps(_mm256_add_ps(lx, ly), _mm256_add_ps(lz, lw));
  const __m256 off = abs_ps(_mm256_add_ps(h, l));
  return unsigned(_mm256_movemask_ps(_mm256_cmp_ps(off, _mm256_set1_ps(kUnit), _CMP_LE_OQ)));
}

// What normalize_keys may skip in the kFast keys at keys[0] (keys[-1] readable), by lane.
struct Certificate {
  std::uint64_t unchanged = 0;  // normalizing leaves the key as it is
  std::uint64_t pair = 0;       // |float dot| with the key before, as in memory, > kPairDot
  std::uint64_t negative = 0;   // that float dot is negative
};

ROTCLEAN_AVX2_FMA Certificate certify_block(const glm::quat* keys) {
  const float* f = reinterpret_cast<const float*>(keys);
  Certificate c;
  for (unsigned g = 0; g < 8; ++g, f += 4 * kGroup) {
    const __m256 dots = pair_dots(f);
    const __m256 big = _mm256_cmp_ps(abs_ps(dots), _mm256_set1_ps(kPairDot), _CMP_GT_OQ);
    c.pair |= std::uint64_t(unsigned(_mm256_movemask_ps(big))) << 8 * g;
    c.negative |= std::uint64_t(unsigned(_mm256_movemask_ps(dots))) << 8 * g;
    c.unchanged |= std::uint64_t(unchanged_lanes(f)) << 8 * g;
  }
  return c;
}

// Signs of dot(keys[i - 1], keys[i]) for the kFast keys at keys[0], as in memory.
struct Signs {
  std::uint64_t negative = 0;  // by lane
  bool proven = false;         // every sign is exact
};

ROTCLEAN_AVX2_FMA Signs sign_block(const glm::quat* keys) {
  const float* f = reinterpret_cast<const float*>(keys);
  __m256 bits = _mm256_loadu_ps(f - 4);  // OR of every component: |c| < 2 iff bit 30 is clear
  __m256 least = _mm256_set1_ps(INFINITY);
  Signs s;
  for (unsigned g = 0; g < 8; ++g, f += 4 * kGroup) {
    bits = _mm256_or_ps(
        bits, _mm256_or_ps(_mm256_or_ps(_mm256_loadu_ps(f), _mm256_loadu_ps(f + 8)),
                           _mm256_or_ps(_mm256_loadu_ps(f + 16), _mm256_loadu_ps(f + 24))));
    const __m256 dot = pair_dots(f);
    least = _mm256_min_ps(least, abs_ps(dot));
    s.negative |= std::uint64_t(unsigned(_mm256_movemask_ps(dot))) << 8 * g;
  }
  const bool small = _mm256_testz_si256(_mm256_castps_si256(bits), _mm256_set1_epi32(1 << 30));
  const __m256 proven = _mm256_cmp_ps(least, _mm256_set1_ps(kSignProof), _CMP_GT_OQ);
  s.proven = small && _mm256_movemask_ps(proven) == 0xff;
  return s;
}

// The reference's step for key k (keys[k - 1] final): normalized exactly unless `same` (the
// certificate shows normalizing leaves it as it is), then kept in the sign class of its pair
// unless `proven` (the kernel's float dot shows the class holds).
void normalize_key(std::span<glm::quat> keys, std::size_t k, bool same, bool proven, PairState& st,
                   NormalizeResult& result) {
  const glm::quat raw = keys[k];
  glm::quat q = raw;
  if (!same) {  // normalize_block's arithmetic, for one key
    const double x = raw.x, y = raw.y, z = raw.z, w = raw.w;
    const double n2 = x * x + y * y + z * z + w * w;
    if (!(n2 > 0 && n2 <= 1e300)) {  // zero or not finite: left as it is
      if (!result.bad_key) result.bad_key = k;
      st.prev_ok = false;
      return;
    }
    const double len = std::sqrt(n2), inv = 1.0 / len;
    result.off_unit += std::fabs(len - 1.0) > 1e-3;
    q = quat_from_xyzw(float(x * inv), float(y * inv), float(z * inv), float(w * inv));
  }
  bool nudged = false;
  if (st.prev_ok && (st.prev_nudged || !proven)) {
    const glm::quat p = keys[k - 1];
    const double d = double(p.x) * q.x + double(p.y) * q.y + double(p.z) * q.z + double(p.w) * q.w;
    if (st.prev_nudged || !(std::fabs(d) > 1e-5))
      nudged = detail::keep_sign_class(p, q, detail::exact_dot_sign(st.raw_prev, raw) < 0);
  }
  keys[k] = q;
  st.raw_prev = raw;
  st.prev_ok = true;
  st.prev_nudged = nudged;
}

// Normalizing keys[base, base + kFast) given the kernel's certificate: only the keys it does not
// prove unchanged and in class take the reference's step (a key after a nudged one does too).
void patch_block(std::span<glm::quat> keys, std::size_t base, const Certificate& c, PairState& st,
                 NormalizeResult& result) {
  const std::uint64_t changed = in_key_order(~c.unchanged);  // few bits: quick to reorder
  // The kernel's dot for key i used the final key i - 1 if i is the block's first key (the key
  // before is final) or key i - 1 is unchanged.
  const std::uint64_t proven = ~(changed | in_key_order(~c.pair) | changed << 1);
  PairState s = st;
  for (unsigned i = 0; i < kFast; ++i) {
    if (!s.prev_nudged) {  // skip to the next key the kernel did not prove
      const std::uint64_t todo = ~proven >> i;
      const unsigned next = todo == 0 ? unsigned(kFast) : i + unsigned(std::countr_zero(todo));
      if (next > i) {
        s.raw_prev = keys[base + next - 1];
        s.prev_ok = true;
      }
      if ((i = next) == kFast) break;
    }
    normalize_key(keys, base + i, !(changed >> i & 1), proven >> i & 1, s, result);
  }
  st = s;
}

// normalize_keys over keys [0, end) with the kernel; returns end (0: the kernel did not apply).
std::size_t normalize_fast(std::span<glm::quat> keys, Normalized& blk, PairState& st,
                           NormalizeResult& result) {
  if (!have_avx2_fma() || keys.size() < kGroup + kFast) return 0;
  normalize_range(keys, 0, kGroup, blk, st, result);  // key 0 has no key before it to read
  std::size_t base = kGroup;
  for (; base + kFast <= keys.size(); base += kFast) {
    const Certificate c = certify_block(keys.data() + base);
    if ((c.unchanged & c.pair) == ~std::uint64_t(0) && st.prev_ok && !st.prev_nudged)
      st = {keys[base + kFast - 1], true, false};  // normalizing changes nothing here
    else
      patch_block(keys, base, c, st, result);
  }
  return base;
}

// Negates the keys at keys[i] whose flip bit is set: key i flips when an odd number of the
// dots 0..i are negative (each negative dot is with the original previous key, so it toggles).
std::size_t negate_flips(glm::quat* keys, std::uint64_t negative) {
  std::uint64_t flip = negative;  // prefix XOR
  for (unsigned s = 1; s < 64; s *= 2) flip ^= flip << s;
  std::size_t count = 0;
  for (; flip != 0; flip &= flip - 1, ++count) {
    glm::quat& q = keys[std::countr_zero(flip)];
    q = -q;
  }
  return count;
}

// make_continuous over keys [1, end) with the kernel; returns end (1: it did not apply).
std::size_t continuity_fast(std::span<glm::quat> keys, std::size_t& flips, Components& c,
                            signed char* sign) {
  std::size_t base = 1;
  if (!have_avx2_fma()) return base;
  for (; base + kFast <= keys.size(); base += kFast) {
    const Signs s = sign_block(keys.data() + base);
    if (!s.proven)
      flips += continuity_range(keys, base, kFast, c, sign);
    else if (s.negative != 0)
      flips += negate_flips(keys.data() + base, in_key_order(s.negative));
  }
  return base;
}

// The fused pass (normalize_and_make_continuous): block by block, normalizing and then the
// continuity step, which is exact whatever the blocks (each key is compared with the final key
// before it). Normalizing a block reads the key before it as normalizing left it, so a key the
// continuity step negated is negated back for that read (with_previous_unflipped).
struct Fused {
  std::span<glm::quat> keys;
  NormalizedContinuous out;
  PairState st;
  Normalized blk;
  Components comp;
  signed char sign[kBlock + 1];
  bool last_flipped = false;  // the continuity step negated the key before the next block

  template <class Fn>
  void with_previous_unflipped(std::size_t base, Fn&& normalize) {
    const bool flip = base > 0 && last_flipped;
    if (flip) keys[base - 1] = -keys[base - 1];
    normalize();
    if (flip) keys[base - 1] = -keys[base - 1];
  }

  // The continuity step over [base, base + n) (n <= kBlock), remembering whether the last key
  // was negated.
  void continuity(std::size_t base, std::size_t n) {
    const glm::quat before = keys[base + n - 1];
    out.flips += continuity_range(keys, base, n, comp, sign);
    last_flipped = std::memcmp(&before, &keys[base + n - 1], sizeof before) != 0;
  }

  // One kernel block at base (base >= kGroup): when the certificate proves normalizing changes
  // nothing, its dots (unit keys, |dot| > kPairDot > kSignProof, the first with the final key
  // before) also prove every sign, and the flips follow from them.
  void fast_block(std::size_t base) {
    const Certificate c = certify_block(keys.data() + base);
    std::uint64_t negative = c.negative;
    if ((c.unchanged & c.pair) == ~std::uint64_t(0) && st.prev_ok && !st.prev_nudged) {
      st = {keys[base + kFast - 1], true, false};
    } else {
      with_previous_unflipped(base, [&] { patch_block(keys, base, c, st, out.normalized); });
      const Signs s = sign_block(keys.data() + base);
      if (!s.proven) return continuity(base, kFast);
      negative = s.negative;
    }
    if (negative == 0) {
      last_flipped = false;
      return;
    }
    negative = in_key_order(negative);
    out.flips += negate_flips(keys.data() + base, negative);
    last_flipped = std::popcount(negative) % 2 == 1;  // the prefix XOR's last bit
  }

  void run() {
    const std::size_t n = keys.size();
    normalize_range(keys, 0, kGroup, blk, st, out.normalized);
    continuity(1, kGroup - 1);
    std::size_t base = kGroup;
    for (; base + kFast <= n; base += kFast) fast_block(base);
    for (; base < n; base += kBlock) {
      const std::size_t m = std::min(kBlock, n - base);
      with_previous_unflipped(base,
                              [&] { normalize_range(keys, base, m, blk, st, out.normalized); });
      continuity(base, m);
    }
  }
};
#endif

}  // namespace

NormalizedContinuous normalize_and_make_continuous(std::span<glm::quat> keys) {
#if ROTCLEAN_X86_KERNELS
  if (have_avx2_fma() && keys.size() >= kGroup + kFast) {
    Fused f{keys, {}, {}, {}, {}, {}};
    f.run();
    return f.out;
  }
#endif
  NormalizedContinuous out;
  out.normalized = normalize_keys(keys);
  out.flips = make_continuous(keys);
  return out;
}

NormalizeResult normalize_keys(std::span<glm::quat> keys) {
  NormalizeResult result;
  PairState st;
  Normalized blk;
  std::size_t base = 0;
#if ROTCLEAN_X86_KERNELS
  base = normalize_fast(keys, blk, st, result);
#endif
  for (; base < keys.size(); base += kBlock)
    normalize_range(keys, base, std::min(kBlock, keys.size() - base), blk, st, result);
  return result;
}

std::size_t make_continuous(std::span<glm::quat> keys) {
  std::size_t flips = 0;
  signed char sign[kBlock + 1];
  Components c;
  std::size_t base = 1;
#if ROTCLEAN_X86_KERNELS
  base = continuity_fast(keys, flips, c, sign);
#endif
  // Block b covers keys [base, base + n); its signs compare each key with the one before, the
  // first with keys[base - 1] as already fixed, the others with keys as they were.
  for (; base < keys.size(); base += kBlock)
    flips += continuity_range(keys, base, std::min(kBlock, keys.size() - base), c, sign);
  return flips;
}

}  // namespace rotclean
