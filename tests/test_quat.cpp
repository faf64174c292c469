// The quaternion engine against independent facts: hand-computed rotations, Eigen's and GLM's
// slerp, closed-form nlerp timing errors, and the exact sign of dot products around 180 degrees.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <random>
#include <vector>

#include "rotclean/quat.hpp"

namespace rotclean {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation by `deg` degrees about the unit axis (ax, ay, az), built from the half-angle formula.
glm::quat axis_angle(double deg, double ax, double ay, double az) {
  const double h = deg * kPi / 360.0;
  const double s = std::sin(h);
  return quat_from_xyzw(float(s * ax), float(s * ay), float(s * az), float(std::cos(h)));
}

glm::vec3 rotate(const glm::quat& q, const glm::vec3& p) {
  const glm::quat r = q * glm::quat(0.0f, p.x, p.y, p.z) * glm::conjugate(q);
  return {r.x, r.y, r.z};
}

glm::quat random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  double c[4], len = 0;
  for (double& v : c) {
    v = n(rng);
    len += v * v;
  }
  len = std::sqrt(len);
  return quat_from_xyzw(float(c[0] / len), float(c[1] / len), float(c[2] / len), float(c[3] / len));
}

long double dot_ld(const glm::quat& a, const glm::quat& b) {
  return (long double)a.x * b.x + (long double)a.y * b.y + (long double)a.z * b.z +
         (long double)a.w * b.w;
}

long double length_ld(const glm::quat& a) { return std::sqrt(dot_ld(a, a)); }

TEST(QuatConvert, XyzwOrderMapsToGlmMembers) {
  const glm::quat q = quat_from_xyzw(1.0f, 2.0f, 3.0f, 4.0f);
  EXPECT_EQ(q.x, 1.0f);
  EXPECT_EQ(q.y, 2.0f);
  EXPECT_EQ(q.z, 3.0f);
  EXPECT_EQ(q.w, 4.0f);
  EXPECT_EQ(q, glm::quat(4.0f, 1.0f, 2.0f, 3.0f));  // glm's constructor is (w, x, y, z)
  const float stored[4] = {0.5f, -0.25f, 0.125f, 0.75f};
  const glm::quat p = quat_from_xyzw(stored);
  EXPECT_EQ(p.x, 0.5f);
  EXPECT_EQ(p.w, 0.75f);
  const std::array<float, 4> back = quat_to_xyzw(p);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(back[i], stored[i]);
}

TEST(QuatConvert, NinetyAboutZTurnsXIntoY) {
  // glTF's (x, y, z, w) of 90 degrees about z is (0, 0, sin 45, cos 45).
  const float h = float(std::sqrt(0.5));
  const glm::quat q = quat_from_xyzw(0.0f, 0.0f, h, h);
  const glm::vec3 p = rotate(q, {1.0f, 0.0f, 0.0f});
  EXPECT_NEAR(p.x, 0.0f, 1e-6f);
  EXPECT_NEAR(p.y, 1.0f, 1e-6f);
  EXPECT_NEAR(p.z, 0.0f, 1e-6f);
}

TEST(QuatConvert, CompositionIsNotCommutative) {
  const glm::quat q0 = axis_angle(90, 1, 0, 0);  // y -> z
  const glm::quat q1 = axis_angle(90, 0, 0, 1);  // x -> y, y -> -x
  // q1 q0 applies q0 first: y -> z, which q1 leaves alone.
  const glm::vec3 a = rotate(q1 * q0, {0.0f, 1.0f, 0.0f});
  EXPECT_NEAR(a.x, 0.0f, 1e-6f);
  EXPECT_NEAR(a.y, 0.0f, 1e-6f);
  EXPECT_NEAR(a.z, 1.0f, 1e-6f);
  // q0 q1 applies q1 first: y -> -x, which q0 leaves alone.
  const glm::vec3 b = rotate(q0 * q1, {0.0f, 1.0f, 0.0f});
  EXPECT_NEAR(b.x, -1.0f, 1e-6f);
  EXPECT_NEAR(b.y, 0.0f, 1e-6f);
  EXPECT_NEAR(b.z, 0.0f, 1e-6f);
}

TEST(QuatNormalize, ScalesToUnitLength) {
  glm::quat q = quat_from_xyzw(0.0f, 0.0f, 0.0f, 2.0f);
  ASSERT_TRUE(normalize_exact(q));
  EXPECT_EQ(q, quat_from_xyzw(0.0f, 0.0f, 0.0f, 1.0f));
  q = quat_from_xyzw(3.0f, 0.0f, 4.0f, 0.0f);
  ASSERT_TRUE(normalize_exact(q));
  EXPECT_EQ(q.x, 0.6f);
  EXPECT_EQ(q.z, 0.8f);
}

TEST(QuatNormalize, DenormalsAndHugeValuesHaveADirection) {
  const float tiny = std::numeric_limits<float>::denorm_min();  // 1.4e-45
  glm::quat q = quat_from_xyzw(tiny, 0.0f, 0.0f, tiny);
  ASSERT_TRUE(normalize_exact(q));
  EXPECT_FLOAT_EQ(q.x, float(std::sqrt(0.5)));
  EXPECT_FLOAT_EQ(q.w, float(std::sqrt(0.5)));
  // Two and three denorm_min: direction (2, 3) / sqrt 13, exactly.
  q = quat_from_xyzw(0.0f, 2 * tiny, 0.0f, 3 * tiny);
  ASSERT_TRUE(normalize_exact(q));
  EXPECT_FLOAT_EQ(q.y, float(2 / std::sqrt(13.0)));
  EXPECT_FLOAT_EQ(q.w, float(3 / std::sqrt(13.0)));
  // Squares of these overflow float.
  q = quat_from_xyzw(3e38f, -3e38f, 0.0f, 0.0f);
  ASSERT_TRUE(normalize_exact(q));
  EXPECT_FLOAT_EQ(q.x, float(std::sqrt(0.5)));
  EXPECT_FLOAT_EQ(q.y, -float(std::sqrt(0.5)));
}

TEST(QuatNormalize, RefusesZeroAndNonFinite) {
  const glm::quat zero = quat_from_xyzw(0.0f, -0.0f, 0.0f, 0.0f);
  glm::quat q = zero;
  EXPECT_FALSE(normalize_exact(q));
  EXPECT_EQ(q, zero);
  q = quat_from_xyzw(std::nanf(""), 0.0f, 0.0f, 1.0f);
  EXPECT_FALSE(normalize_exact(q));
  EXPECT_TRUE(std::isnan(q.x));
  q = quat_from_xyzw(0.0f, std::numeric_limits<float>::infinity(), 0.0f, 1.0f);
  EXPECT_FALSE(normalize_exact(q));
}

TEST(QuatNormalize, KeysCountOffUnitAndFirstBadKey) {
  std::vector<glm::quat> keys = {
      quat_from_xyzw(0, 0, 0, 1),              // unit
      quat_from_xyzw(0, 0, 0, 1.0005f),        // off by 5e-4: within tolerance
      quat_from_xyzw(0, 0, 0, 1.002f),         // off by 2e-3: counted
      quat_from_xyzw(0, 0, 0, 0),              // bad
      quat_from_xyzw(0, 0.5f, 0, 0.5f),        // off by 0.29: counted
      quat_from_xyzw(std::nanf(""), 0, 0, 1),  // bad, but not the first
  };
  const NormalizeResult r = normalize_keys(keys);
  EXPECT_EQ(r.off_unit, 2u);
  ASSERT_TRUE(r.bad_key.has_value());
  EXPECT_EQ(*r.bad_key, 3u);
  EXPECT_EQ(keys[2], quat_from_xyzw(0, 0, 0, 1));
  EXPECT_NEAR(double(length_ld(keys[4])), 1.0, 1e-7);
  EXPECT_FLOAT_EQ(keys[4].y, float(std::sqrt(0.5)));
}

// Keys about 180 degrees apart (dot ~ +-1e-9): rounding the normalized keys to float perturbs
// their dot by ~1e-8, enough to flip its sign and so the direction a short-arc player turns.
// normalize_keys must keep the source's sign class. The cases are searched for, and the test
// insists that plain normalization would have flipped some of them, so it can fail.
TEST(QuatNormalize, KeepsSignClassOfKeysNear180Degrees) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> scale(0.6, 1.6);
  int cases = 0, would_flip = 0, positive = 0, negative = 0;
  for (int trial = 0; trial < 200000 && cases < 400; ++trial) {
    const glm::quat a0 = random_unit(rng);
    glm::quat b0 = random_unit(rng);
    // Make b orthogonal to a (to float precision), then aim at dot = +-1e-9 of the unit keys.
    const double target = (trial % 2 ? 1e-9 : -1e-9);
    const long double d = dot_ld(a0, b0) - target;
    b0 = quat_from_xyzw(float(b0.x - d * a0.x), float(b0.y - d * a0.y), float(b0.z - d * a0.z),
                        float(b0.w - d * a0.w));
    const double sa = scale(rng), sb = scale(rng);
    const glm::quat a =
        quat_from_xyzw(float(a0.x * sa), float(a0.y * sa), float(a0.z * sa), float(a0.w * sa));
    const glm::quat b =
        quat_from_xyzw(float(b0.x * sb), float(b0.y * sb), float(b0.z * sb), float(b0.w * sb));
    const long double cosine = dot_ld(a, b) / (length_ld(a) * length_ld(b));
    if (std::fabs(cosine) < 0.5e-9L || std::fabs(cosine) > 2e-9L) continue;  // sign is reliable
    ++cases;
    const bool raw_negative = cosine < 0;
    (raw_negative ? negative : positive)++;
    glm::quat na = a, nb = b;
    ASSERT_TRUE(normalize_exact(na));
    ASSERT_TRUE(normalize_exact(nb));
    if ((dot_ld(na, nb) < 0) != raw_negative) ++would_flip;

    std::vector<glm::quat> keys = {a, b};
    const NormalizeResult r = normalize_keys(keys);
    EXPECT_FALSE(r.bad_key.has_value());
    EXPECT_EQ(dot_ld(keys[0], keys[1]) < 0, raw_negative) << "trial " << trial;
    EXPECT_EQ(glm::dot(keys[0], keys[1]) < 0.0f, raw_negative) << "trial " << trial;
    EXPECT_EQ(keys[0], na);                   // the first key is plain normalization
    EXPECT_LT(angle_deg(keys[1], nb), 1e-4);  // the nudge is a few ulps
    EXPECT_NEAR(double(length_ld(keys[1])), 1.0, 1e-6);
    // Continuity then agrees with the source: a flip exactly when the source dot was negative.
    EXPECT_EQ(make_continuous(keys), raw_negative ? 1u : 0u);
  }
  EXPECT_GE(cases, 400);
  EXPECT_GT(positive, 100);
  EXPECT_GT(negative, 100);
  EXPECT_GT(would_flip, 100) << "plain float normalization never flipped: the test is vacuous";
}

TEST(QuatContinuity, NegatesKeysAgainstTheFixedPrevious) {
  const glm::quat q0 = axis_angle(10, 0, 1, 0);
  const glm::quat q1 = axis_angle(20, 0, 1, 0);
  const glm::quat q2 = axis_angle(30, 0, 1, 0);
  std::vector<glm::quat> keys = {q0, -q1, -q2, q2};
  // -q1 flips; -q2 is then continuous with the fixed q1?  No: dot(q1, -q2) < 0, so it flips too;
  // q2 follows the fixed q2 and stays.
  EXPECT_EQ(make_continuous(keys), 2u);
  EXPECT_EQ(keys[0], q0);
  EXPECT_EQ(keys[1], q1);
  EXPECT_EQ(keys[2], q2);
  EXPECT_EQ(keys[3], q2);
  std::vector<glm::quat> alternating = {q0, -q0, q0, -q0};
  EXPECT_EQ(make_continuous(alternating), 2u);
  for (const glm::quat& k : alternating) EXPECT_EQ(k, q0);
}

TEST(QuatSlerp, ExactAtEndsAndShortArc) {
  const glm::quat a = axis_angle(20, 1, 0, 0);
  const glm::quat b = axis_angle(170, 0, 0.6, 0.8);
  EXPECT_EQ(slerp(a, b, 0.0f), a);
  EXPECT_EQ(slerp(a, b, 1.0f), b);
  EXPECT_EQ(slerp(a, -b, 1.0f), b);  // sign-corrected b, bit for bit
  EXPECT_EQ(nlerp(a, -b, 0.0f), a);
  EXPECT_EQ(nlerp(a, -b, 1.0f), b);
  // Short arc: with -b the path is the same rotations as with b.
  for (float t : {0.1f, 0.5f, 0.9f}) {
    EXPECT_LT(angle_deg(slerp(a, b, t), slerp(a, -b, t)), 1e-5);
    EXPECT_LT(angle_deg(nlerp(a, b, t), nlerp(a, -b, t)), 1e-5);
  }
}

TEST(QuatSlerp, HandComputedThirdOfNinetyDegrees) {
  const glm::quat id = quat_from_xyzw(0, 0, 0, 1);
  const glm::quat q = slerp(id, axis_angle(90, 0, 0, 1), 1.0f / 3.0f);
  EXPECT_NEAR(q.z, std::sin(15 * kPi / 180), 1e-7);
  EXPECT_NEAR(q.w, std::cos(15 * kPi / 180), 1e-7);
  EXPECT_NEAR(angle_deg(id, q), 30.0, 1e-5);
}

TEST(QuatSlerp, MatchesEigenAndGlm) {
  std::mt19937 rng(7);
  double worst_eigen = 0, worst_glm = 0;
  for (int i = 0; i < 2000; ++i) {
    const glm::quat a = random_unit(rng);
    const glm::quat b = random_unit(rng);  // half of them have dot < 0
    const float t = float(i % 11) / 10.0f;
    const glm::quat ours = slerp(a, b, t);
    // Eigen (double) takes the short arc.
    const Eigen::Quaterniond ea(a.w, a.x, a.y, a.z), eb(b.w, b.x, b.y, b.z);
    const Eigen::Quaterniond e = ea.slerp(double(t), eb);
    worst_eigen = std::max(
        worst_eigen,
        angle_deg(ours, quat_from_xyzw(float(e.x()), float(e.y()), float(e.z()), float(e.w()))));
    // glm::slerp: 0.9.9.x negates for the short arc, older releases did not; hand it the
    // sign-corrected b so the comparison holds for any version.
    const glm::quat bs = glm::dot(a, b) < 0 ? -b : b;
    worst_glm = std::max(worst_glm, angle_deg(ours, glm::normalize(glm::slerp(a, bs, t))));
  }
  EXPECT_LT(worst_eigen, 2e-5);
  EXPECT_LT(worst_glm, 5e-4);  // glm works in float (acos near 1 loses digits)
}

TEST(QuatSlerp, GlmMixTakesTheLongArcOursDoesNot) {
  const glm::quat a = axis_angle(0, 1, 0, 0);
  const glm::quat b = -axis_angle(60, 0, 0, 1);  // 60 degrees, stored in the far hemisphere
  EXPECT_NEAR(angle_deg(a, slerp(a, b, 0.5f)), 30.0, 1e-4);
  EXPECT_NEAR(angle_deg(a, glm::mix(a, b, 0.5f)), 150.0, 1e-3);  // 300-degree path, half-way
}

TEST(QuatSlerp, StableAsTheAngleGoesToZero) {
  const glm::quat a = quat_from_xyzw(0, 0, 0, 1);
  EXPECT_EQ(slerp(a, a, 0.5f), a);
  for (double deg : {1e-2, 1e-4, 1e-5}) {
    const glm::quat b = axis_angle(deg, 1, 0, 0);
    const glm::quat m = slerp(a, b, 0.25f);
    EXPECT_FALSE(std::isnan(m.x));
    EXPECT_NEAR(angle_deg(a, m), 0.25 * deg, 0.25 * deg * 1e-6) << deg;
    EXPECT_NEAR(angle_deg(m, b), 0.75 * deg, 0.75 * deg * 1e-6) << deg;
  }
}

TEST(QuatAngle, HandValuesAndTinyAngles) {
  const glm::quat id = quat_from_xyzw(0, 0, 0, 1);
  EXPECT_NEAR(angle_deg(id, axis_angle(90, 0, 0, 1)), 90.0, 1e-5);
  EXPECT_NEAR(angle_deg(id, quat_from_xyzw(1, 0, 0, 0)), 180.0, 1e-12);
  const glm::quat q = axis_angle(37, 0.6, 0, 0.8);
  EXPECT_EQ(angle_deg(q, -q), 0.0);
  EXPECT_EQ(angle_deg(q, q), 0.0);
  // 0.001 degrees is measurable to 5 digits (2 acos(dot) in float would say 0 or 0.0395).
  EXPECT_NEAR(angle_deg(id, axis_angle(0.001, 0, 1, 0)), 0.001, 1e-8);
  // Non-unit inputs are the rotations of their directions.
  EXPECT_NEAR(angle_deg(id * 3.0f, axis_angle(90, 0, 0, 1) * 0.5f), 90.0, 1e-5);
}

// nlerp follows slerp's arc at uneven speed. For keys 2w apart (w the 4-D half angle) nlerp is at
// 4-D angle atan2(t sin w, 1 - t + t cos w) where slerp is at t w; twice the difference is the
// rotation error. Its maximum over t (computed to 1e-5 in t) and where it is:
//   30 deg: 0.033089 at t = 0.2120;  90 deg: 0.918815 at t = 0.2175;  180 deg: 8.149137 at 0.2386
// (and mirrored about t = 0.5, where the error is 0).
TEST(QuatNlerp, TimingErrorAgainstSlerp) {
  struct Case {
    double between_deg, peak_deg, peak_t;
  };
  for (const Case c :
       {Case{30, 0.033089, 0.2120}, Case{90, 0.918815, 0.2175}, Case{180, 8.149137, 0.2386}}) {
    const glm::quat a = quat_from_xyzw(0, 0, 0, 1);
    const glm::quat b = axis_angle(c.between_deg, 0, 0, 1);
    double peak = 0, peak_t = 0;
    for (int i = 0; i <= 10000; ++i) {
      const float t = float(i) / 10000.0f;
      const double e = angle_deg(nlerp(a, b, t), slerp(a, b, t));
      if (t <= 0.5f && e > peak) {
        peak = e;
        peak_t = t;
      }
      if (i == 5000) {
        EXPECT_LT(e, 1e-5) << c.between_deg;
      }
      if (i == 7500) {
        // Closed form at t = 0.75, independent of the implementation.
        const double w = c.between_deg * kPi / 360.0;
        const double phi = std::atan2(0.75 * std::sin(w), 0.25 + 0.75 * std::cos(w));
        EXPECT_NEAR(e, 2 * std::fabs(phi - 0.75 * w) * 180 / kPi, 2e-5) << c.between_deg;
      }
    }
    EXPECT_NEAR(peak, c.peak_deg, 2e-5 + c.peak_deg * 1e-5) << c.between_deg;
    EXPECT_NEAR(peak_t, c.peak_t, 2e-3) << c.between_deg;
  }
}

// Keys equal up to signs play the same, except where a pair 90 degrees apart on the sphere (dot
// exactly 0: a half turn between them) changes its relative sign: there the written signs choose
// the way round, as slerp itself shows.
TEST(Quat, PlaysSameUpToSignsRefusesTheHalfTurnPairItChanges) {
  const glm::quat id(1.0f, 0.0f, 0.0f, 0.0f);      // w, x, y, z
  const glm::quat half_x(0.0f, 1.0f, 0.0f, 0.0f);  // 180 degrees about x: dot with id is 0
  const glm::quat q2 = glm::normalize(glm::quat(0.3f, 0.9f, 0.1f, 0.2f));
  const std::vector<glm::quat> a = {id, half_x, q2};
  EXPECT_TRUE(plays_same_up_to_signs(a, a));
  EXPECT_TRUE(plays_same_up_to_signs(a, std::vector<glm::quat>{-id, -half_x, -q2}));
  EXPECT_TRUE(plays_same_up_to_signs(a, std::vector<glm::quat>{id, half_x, -q2}));  // dot 0.9
  EXPECT_FALSE(plays_same_up_to_signs(a, std::vector<glm::quat>{id, -half_x, -q2}));
  EXPECT_GT(angle_deg(slerp(id, half_x, 0.5f), slerp(id, -half_x, 0.5f)), 179.0);
  EXPECT_FALSE(plays_same_up_to_signs(a, std::vector<glm::quat>{id, half_x, q2 * 0.5f}));
  EXPECT_FALSE(plays_same_up_to_signs(a, std::vector<glm::quat>{id, half_x}));
}

}  // namespace
}  // namespace rotclean
