// Decoded-key playback (playback.hpp) against independent facts: Eigen's slerp for unit keys,
// three.js's slerpFlat formula written out by hand for raw keys, the matrix three's compose()
// builds from a raw quaternion, and a hand-computed byte quarter turn.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "rotclean/playback.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean {
namespace {

glm::dquat random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  glm::dquat q(n(rng), n(rng), n(rng), n(rng));
  return q * (1.0 / std::sqrt(glm::dot(q, q)));
}

// For unit keys three's slerpFlat is the short-arc slerp: Eigen's (which takes the short arc).
TEST(Playback, ThreeSlerpOfUnitKeysIsEigenSlerp) {
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    const glm::dquat a = random_unit(rng), b = random_unit(rng);
    const double t = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    const glm::dquat r = three_slerp(a, b, t);
    const Eigen::Quaterniond ea(a.w, a.x, a.y, a.z), eb(b.w, b.x, b.y, b.z);
    const Eigen::Quaterniond e = ea.slerp(t, eb);
    const double dot = r.w * e.w() + r.x * e.x() + r.y * e.y() + r.z * e.z();
    EXPECT_NEAR(std::abs(dot), 1.0, 1e-12) << i;
    EXPECT_NEAR(glm::dot(r, r), 1.0, 1e-12) << i;
  }
}

// Raw keys: the weights come from their raw dot product and the result is not normalized.
TEST(Playback, ThreeSlerpOfRawKeysKeepsTheirLength) {
  // Two byte-decoded quarter turns about z and x, lengths 1.0022 (codes 90 / 127).
  const double c = 90.0 / 127.0;
  const glm::dquat a(c, 0.0, 0.0, c), b(c, c, 0.0, 0.0);  // (w, x, y, z)
  const double cos = glm::dot(a, b);                      // c^2
  const double len = std::atan2(std::sqrt(1.0 - cos * cos), cos);
  const double s = std::sin(0.5 * len) / std::sin(len);
  const glm::dquat expect = a * s + b * s;  // t = 0.5: both weights equal
  const glm::dquat r = three_slerp(a, b, 0.5);
  EXPECT_NEAR(r.w, expect.w, 1e-15);
  EXPECT_NEAR(r.x, expect.x, 1e-15);
  EXPECT_NEAR(r.z, expect.z, 1e-15);
  EXPECT_GT(glm::dot(r, r), 1.001);  // not renormalized
  // At the keys, the keys as they are.
  EXPECT_EQ(three_slerp(a, b, 0.0), a);
  EXPECT_EQ(three_slerp(a, b, 1.0), b);
  // Two equal keys longer than one: 1 - cos^2 < 0, three lerps and normalizes.
  const glm::dquat d = three_slerp(a, a * 1.0000001, 0.5);
  EXPECT_NEAR(glm::dot(d, d), 1.0, 1e-12);
}

// Without normalization, world_matrices builds what three's compose() does: I + |q|^2 (R - I).
TEST(Playback, RawRotationMatrixIsComposeOfTheRawQuaternion) {
  Skeleton sk;
  sk.parent = {-1};
  sk.order = {0};
  sk.has_matrix = {false};
  sk.matrix = {glm::dmat4(1.0)};
  const double c = 90.0 / 127.0;
  const glm::dquat q(c, 0.0, 0.0, c);  // byte quarter turn about z
  sk.rest_rotation = {q};
  sk.rest_translation = {glm::dvec3(0.0)};
  sk.rest_scale = {glm::dvec3(1.0)};
  std::vector<glm::dmat4> world;
  world_matrices(sk, rest_pose(sk), world, false);
  const double l2 = 2.0 * c * c;
  // R = quarter turn about z: x -> y. M x = l2 * y + (1 - l2) * x.
  EXPECT_NEAR(world[0][0][0], 1.0 - l2, 1e-15);
  EXPECT_NEAR(world[0][0][1], l2, 1e-15);
  EXPECT_NEAR(world[0][2][2], 1.0, 1e-15);
  world_matrices(sk, rest_pose(sk), world, true);
  EXPECT_NEAR(world[0][0][0], 0.0, 1e-15);
  EXPECT_NEAR(world[0][0][1], 1.0, 1e-15);
}

// The distortion of a byte quarter turn, by hand: ||q|^2 - 1| * |R - I| with |R - I| = sqrt 2.
TEST(Playback, LengthDistortionOfAByteQuarterTurn) {
  const float c = 90.0f / 127.0f;
  const glm::quat q(c, 0.0f, 0.0f, c);
  const double l2 = 2.0 * double(c) * double(c);
  EXPECT_NEAR(length_distortion(q), (l2 - 1.0) * std::sqrt(2.0), 1e-7);
  EXPECT_GT(length_distortion(q) * 2000.0, 9.0);  // mm at 2 m: the trap of issue 11
  // The identity moves nothing whatever its length; a half turn moves by 2 ||q|^2 - 1|.
  EXPECT_EQ(length_distortion(glm::quat(1.01f, 0.0f, 0.0f, 0.0f)), 0.0);
  EXPECT_NEAR(length_distortion(glm::quat(0.0f, 1.01f, 0.0f, 0.0f)), 2.0 * (1.0201 - 1.0), 1e-6);
}

// STEP and clamped times give the key as decoded; LINEAR is three_slerp of the raw pair.
TEST(Playback, SampleAsDecodedPlaysRawKeys) {
  RotationTrack t;
  t.interpolation = Interpolation::Step;
  t.times = {0.0f, 1.0f};
  t.values = {glm::quat(1.01f, 0.0f, 0.0f, 0.0f), glm::quat(0.0f, 0.0f, 0.0f, 1.02f)};
  EXPECT_DOUBLE_EQ(sample_as_decoded(t, 0.5f).w, double(1.01f));
  EXPECT_DOUBLE_EQ(sample_as_decoded(t, 2.0f).z, double(1.02f));
  t.interpolation = Interpolation::Linear;
  const glm::dquat mid = sample_as_decoded(t, 0.5f);
  const glm::dquat expect = three_slerp(glm::dquat(t.values[0]), glm::dquat(t.values[1]), 0.5);
  EXPECT_DOUBLE_EQ(mid.w, expect.w);
  EXPECT_DOUBLE_EQ(mid.z, expect.z);
}

}  // namespace
}  // namespace rotclean
