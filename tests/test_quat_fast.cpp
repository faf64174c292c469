// normalize_keys, make_continuous and the two in one pass (fast paths, quat_fast.cpp) against the
// exact scalar routines they replace (detail::*_reference in quat.cpp): bit-identical keys, the
// same counts and the same first bad key, on random tracks and on adversarial ones (dot products
// at or within rounding of zero, non-unit, denormal, huge, zero and non-finite keys), placed
// across the 256-key block boundaries too.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "quat_exact.hpp"
#include "rotclean/quat.hpp"

using namespace rotclean;

namespace {

bool same_bits(const std::vector<glm::quat>& a, const std::vector<glm::quat>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::quat)) == 0;
}

// Runs both engines on copies of `keys` and compares everything they return.
void expect_same(const std::vector<glm::quat>& keys, const char* what) {
  std::vector<glm::quat> fast = keys, ref = keys;
  const NormalizeResult f = normalize_keys(fast), r = detail::normalize_keys_reference(ref);
  std::vector<glm::quat> ref_copy = ref;  // normalized by the reference, for the fused pass
  EXPECT_EQ(f.off_unit, r.off_unit) << what;
  EXPECT_EQ(f.bad_key, r.bad_key) << what;
  EXPECT_TRUE(same_bits(fast, ref)) << what << ": normalize_keys differs";
  EXPECT_EQ(make_continuous(fast), detail::make_continuous_reference(ref)) << what;
  EXPECT_TRUE(same_bits(fast, ref)) << what << ": make_continuous differs";
  // Both in one pass.
  std::vector<glm::quat> fused = keys;
  const NormalizedContinuous nc = normalize_and_make_continuous(fused);
  EXPECT_EQ(nc.normalized.off_unit, r.off_unit) << what;
  EXPECT_EQ(nc.normalized.bad_key, r.bad_key) << what;
  EXPECT_EQ(nc.flips, detail::make_continuous_reference(ref_copy)) << what;
  EXPECT_TRUE(same_bits(fused, ref_copy)) << what << ": normalize_and_make_continuous differs";
  // Continuity alone, on keys that were not normalized first.
  std::vector<glm::quat> cf = keys, cr = keys;
  EXPECT_EQ(make_continuous(cf), detail::make_continuous_reference(cr)) << what;
  EXPECT_TRUE(same_bits(cf, cr)) << what << ": make_continuous (raw) differs";
}

glm::quat q(float x, float y, float z, float w) { return quat_from_xyzw(x, y, z, w); }

// A key orthogonal to `a` in 4D (a 180-degree rotation away), moved `ulps` ulps along one axis.
glm::quat near_orthogonal(const glm::quat& a, int ulps, int axis) {
  glm::quat b = q(-a.y, a.x, -a.w, a.z);  // exactly orthogonal: dot = 0
  for (int i = 0; i < std::abs(ulps); ++i)
    b[axis] = std::nextafter(b[axis], ulps > 0 ? 2.0f : -2.0f);
  return b;
}

}  // namespace

TEST(QuatFast, RandomTracksMatchTheReferenceBitForBit) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n;
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int track = 0; track < 20; ++track) {
    std::vector<glm::quat> keys(1000 + 37 * track);
    glm::quat prev = q(0, 0, 0, 1);
    for (auto& k : keys) {
      // A smooth walk with random lengths and sign flips.
      glm::quat step = q(0.05f * n(rng), 0.05f * n(rng), 0.05f * n(rng), 1.0f);
      k = prev * step;
      normalize_exact(k);
      prev = k;
      const float len = u(rng) < 0.1f ? 0.5f + 1.5f * u(rng) : 1.0f + 1e-4f * n(rng);
      k = k * (u(rng) < 0.05f ? -len : len);
    }
    expect_same(keys, "random walk");
  }
  std::vector<glm::quat> wild(3000);  // unrelated consecutive keys: every dot sign, any angle
  for (auto& k : wild) k = q(n(rng), n(rng), n(rng), n(rng));
  expect_same(wild, "random keys");
}

TEST(QuatFast, AdversarialKeysMatchTheReference) {
  const float denorm = std::numeric_limits<float>::denorm_min();
  const float huge = 3e38f;
  const float inf = std::numeric_limits<float>::infinity();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const glm::quat a = q(0.3f, -0.5f, 0.1f, 0.80622577f);
  std::vector<glm::quat> keys;
  std::size_t pairs_near_zero = 0;
  for (int ulps = -6; ulps <= 6; ++ulps)
    for (int axis = 0; axis < 4; ++axis) {
      keys.push_back(a * (ulps % 2 ? 1.7f : 0.9f));
      keys.push_back(near_orthogonal(a, ulps, axis) * (axis % 2 ? 1e-3f : 1.0f));
      ++pairs_near_zero;
    }
  const std::vector<glm::quat> special = {q(1, 0, 0, 0),
                                          q(0, 1, 0, 0),  // dot exactly 0
                                          q(denorm, 0, 0, 0),
                                          q(0, denorm, denorm, 0),
                                          q(denorm, -denorm, 0, denorm),
                                          q(huge, huge, -huge, huge),
                                          q(-huge, huge, huge, huge),
                                          q(1e-40f, 2e-41f, 0, -3e-40f),
                                          q(0, 0, 0, 0),
                                          q(1, 0, 0, 0),  // a zero key, then a fresh start
                                          q(inf, 0, 0, 1),
                                          q(nan, 0, 0, 1),
                                          q(0, 0, 0, -1),
                                          q(0.5f, 0.5f, 0.5f, 0.5f),
                                          q(1.0001f, 0, 0, 0),
                                          q(0.999f, 0, 0, 0),
                                          q(1.001f, 0, 0, 0),
                                          q(0, 0, 0, 1.00100005f),
                                          q(-1, -1e-7f, 0, 0),
                                          q(1e-7f, -1, 0, 0),
                                          q(-1e-8f, 1, 1e-8f, 0)};
  keys.insert(keys.end(), special.begin(), special.end());
  expect_same(keys, "adversarial");
  // The same keys straddling block boundaries (255 | 256, 511 | 512, ...).
  std::vector<glm::quat> padded(250, a);
  for (int rep = 0; rep < 4; ++rep) {
    padded.insert(padded.end(), keys.begin(), keys.end());
    padded.resize(padded.size() + 256 - (padded.size() % 256) - 3, -a);
  }
  expect_same(padded, "adversarial at block boundaries");
  // Some of these pairs need the reference's nudge: the fast path must have handed them over.
  std::vector<glm::quat> plain = keys, ref = keys;
  for (auto& k : plain) normalize_exact(k);
  detail::normalize_keys_reference(ref);
  EXPECT_FALSE(same_bits(plain, ref)) << "no adversarial pair needed a nudge: the test is dead";
  EXPECT_GT(pairs_near_zero, 0u);
}

TEST(QuatFast, CountsFlipsAndBadKeysAsSpecified) {
  // Independent of the reference: hand-made facts.
  std::vector<glm::quat> keys = {q(0, 0, 0, 1), q(0, 0, 0, -1), q(0, 0, 0, 2), q(0, 0, 0, 0),
                                 q(0, 0, 0, -1)};
  const NormalizeResult r = normalize_keys(keys);
  EXPECT_EQ(r.off_unit, 1u);  // the length-2 key
  ASSERT_TRUE(r.bad_key.has_value());
  EXPECT_EQ(*r.bad_key, 3u);
  EXPECT_EQ(keys[2], q(0, 0, 0, 1));
  // -1 after +1 is negated; +1 then agrees with it; the zero key's dot products are 0, so neither
  // it nor the -1 after it is negated.
  EXPECT_EQ(make_continuous(keys), 1u);
  EXPECT_EQ(keys[1], q(0, 0, 0, 1));
  EXPECT_EQ(keys[4], q(0, 0, 0, -1));
}

TEST(QuatFast, KernelBlocksMatchTheReferenceOnMixedTracks) {
  // Long tracks of float-normalized keys (the kernels prove most of them unchanged) with, at
  // random places inside and across their 64-key blocks: lengths just inside and outside the
  // certificate's 2^-24, non-unit, zero, NaN, inf and huge keys, sign flips, runs of negated
  // keys, near-orthogonal pairs of unit keys and components of 2 or more.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (unsigned seed = 1; seed <= 12; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> n;
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<glm::quat> keys(3000 + 101 * seed);
    glm::quat prev = q(0, 0, 0, 1);
    bool negated_run = false;
    for (auto& k : keys) {
      k = prev * q(0.03f * n(rng), 0.03f * n(rng), 0.03f * n(rng), 1.0f);
      normalize_exact(k);
      prev = k;
      if (u(rng) < 0.01f) negated_run = !negated_run;
      if (negated_run) k = -k;
      const float r = u(rng);
      if (r < 0.02f) {
        k = k * (1.0f + std::ldexp(float(int(u(rng) * 9) - 4), -26));  // around 1 +- 2^-24
      } else if (r < 0.03f) {
        k = k * (0.5f + 2.0f * u(rng));
      } else if (r < 0.035f) {
        k = -k;
      } else if (r < 0.04f) {
        k = near_orthogonal(k, int(u(rng) * 7) - 3, int(u(rng) * 4));
      } else if (r < 0.042f) {
        k = q(0, 0, 0, 0);
      } else if (r < 0.044f) {
        k[int(u(rng) * 4)] = u(rng) < 0.5f ? nan : -inf;
      } else if (r < 0.046f) {
        k = k * 3e37f;
      } else if (r < 0.048f) {
        k = k * 2.5f;
      }
    }
    expect_same(keys, "mixed track");
  }
  // Keys nearly orthogonal to the one before: the exact dot is a rounding error off 0 and a float
  // dot has the wrong sign for about one in five, so only sound proofs pass.
  std::mt19937 rng(99);
  std::normal_distribution<float> n;
  std::vector<glm::quat> chain(2000);
  chain[0] = q(0.3f, -0.5f, 0.1f, 0.80622577f);
  for (std::size_t i = 1; i < chain.size(); ++i) {
    glm::quat r = q(n(rng), n(rng), n(rng), n(rng));
    normalize_exact(r);
    // Every other key: r minus its component along the key before, unit, in double, then float
    // (retried while a float dot rounds to exactly 0, which no proof would accept anyway).
    for (bool tiny = i % 2 == 1; tiny;) {
      const glm::quat& a = chain[i - 1];
      double d = 0, v[4];
      float p[4];
      for (int j = 0; j < 4; ++j) d += double(a[j]) * r[j];
      for (int j = 0; j < 4; ++j) v[j] = r[j] - d * a[j];
      const double len = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
      for (int j = 0; j < 4; ++j) p[j] = a[j] * float(v[j] /= len);  // unit: mostly unchanged
      if ((p[0] + p[2]) + (p[1] + p[3]) != 0 && (p[0] + p[1]) + (p[2] + p[3]) != 0) {
        r = q(float(v[0]), float(v[1]), float(v[2]), float(v[3]));
        tiny = false;
      } else {
        r = q(n(rng), n(rng), n(rng), n(rng));
        normalize_exact(r);
      }
    }
    chain[i] = r;
  }
  expect_same(chain, "near-orthogonal chain");
}

TEST(QuatFast, FusedPassAtKernelBlockEdgesMatchesTheReference) {
  // The fused pass negates a block's keys before it normalizes the next block, whose first key
  // reads the one before it: a flip on the last key of a kernel block (keys 8 + 64 m - 1), then
  // a key within rounding of orthogonal to it, whose sign class that read decides.
  std::mt19937 rng(7);
  std::normal_distribution<float> n;
  int cases = 0;
  for (int m : {1, 2, 5})
    for (int ulps = -3; ulps <= 3; ++ulps)
      for (int axis = 0; axis < 4; ++axis) {
        std::vector<glm::quat> keys(8 + 64 * 8 + 100);
        glm::quat prev = q(0, 0, 0, 1);
        for (auto& k : keys) {
          k = prev * q(0.02f * n(rng), 0.02f * n(rng), 0.02f * n(rng), 1.0f);
          normalize_exact(k);
          prev = k;
        }
        const std::size_t edge = 8 + 64 * std::size_t(m) - 1;
        keys[edge] = -keys[edge];
        keys[edge + 1] = near_orthogonal(keys[edge], ulps, axis);
        expect_same(keys, "flip at a kernel block's edge");
        ++cases;
      }
  EXPECT_EQ(cases, 84);
}
