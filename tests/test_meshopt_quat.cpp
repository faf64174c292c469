// The QUATERNION filter round trip through libmeshoptimizer: decoded keys stay within the
// stated estimate, the estimate is not loose, and exact keys survive exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"

namespace rotclean {
namespace {

glm::quat random_unit(std::mt19937& rng) {
  std::normal_distribution<float> n;
  glm::quat q(n(rng), n(rng), n(rng), n(rng));
  return glm::normalize(q);
}

TEST(MeshoptQuat, IdentityAndAxisKeysRoundTripExactly) {
  // The largest component is reconstructed from the others; with the others exactly 0 it is
  // exactly 1 (32767 / 32767), whatever the bit depth.
  const std::vector<glm::quat> keys = {glm::quat(1, 0, 0, 0), glm::quat(0, 1, 0, 0),
                                       glm::quat(0, 0, 0, 1)};
  for (int bits : {4, 8, 12, 16}) {
    const std::vector<glm::quat> back = meshopt_quat_roundtrip(keys, bits);
    ASSERT_EQ(back.size(), keys.size());
    for (std::size_t i = 0; i < keys.size(); ++i)
      EXPECT_NEAR(std::abs(glm::dot(back[i], keys[i])), 1.0f, 1e-6f) << "bits " << bits;
  }
}

TEST(MeshoptQuat, RoundTripWithinBoundAndBoundIsTight) {
  std::mt19937 rng(7);
  std::vector<glm::quat> keys(20000);
  for (glm::quat& q : keys) q = random_unit(rng);
  for (int bits = kMeshoptQuatMinBits; bits <= kMeshoptQuatMaxBits; ++bits) {
    const std::vector<glm::quat> back = meshopt_quat_roundtrip(keys, bits);
    ASSERT_EQ(back.size(), keys.size());
    double worst = 0.0;
    for (std::size_t i = 0; i < keys.size(); ++i)
      worst = std::max(worst, angle_deg(keys[i], glm::normalize(back[i])) * M_PI / 180.0);
    const double bound = meshopt_quat_error_bound(bits);
    EXPECT_LE(worst, bound) << "bits " << bits;
    EXPECT_GT(worst, 0.5 * bound) << "bits " << bits << ": the estimate is loose";
  }
}

TEST(MeshoptQuat, EncodedLayoutIsFourShortsPerKey) {
  const std::vector<glm::quat> keys(5, glm::quat(1, 0, 0, 0));
  EXPECT_EQ(meshopt_quat_encode(keys, 12).size(), 20u);
  EXPECT_THROW(meshopt_quat_encode(keys, 3), std::invalid_argument);
  EXPECT_THROW(meshopt_quat_encode(keys, 17), std::invalid_argument);
}

}  // namespace
}  // namespace rotclean
