// Shoemake's squad through keys: it passes through every key, reduces to slerp on a great circle
// at constant angular speed (uniform or uneven key times), has a continuous angular velocity at
// the keys (where slerp has not), and does not care about the keys' signs. The log / exp it uses
// are checked against GLM's.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/ext/quaternion_exponential.hpp>
#include <glm/gtc/quaternion.hpp>
#include <vector>

#include "rotclean/quat.hpp"
#include "rotclean/squad.hpp"

namespace rotclean {
namespace {

glm::quat axis_angle(glm::vec3 axis, double degrees) {
  return glm::angleAxis(float(glm::radians(degrees)), glm::normalize(axis));
}

// Angular velocity (rad/s, body frame) of a curve at t from the left or the right side.
glm::dvec3 velocity(const SquadCurve& c, float t, float h, bool right) {
  const glm::quat a = right ? sample(c, t) : sample(c, t - h);
  const glm::quat b = right ? sample(c, t + h) : sample(c, t);
  glm::dquat d = glm::dquat(glm::conjugate(a)) * glm::dquat(b);
  if (d.w < 0) d = -d;
  const glm::dvec3 v(d.x, d.y, d.z);
  const double s = glm::length(v);
  if (s == 0) return glm::dvec3(0);
  return v * (2.0 * std::atan2(s, d.w) / s / double(h));
}

TEST(Squad, LogExpMatchGlm) {
  for (const glm::quat q :
       {axis_angle({1, 2, 3}, 37), axis_angle({0, 0, 1}, 179), axis_angle({-1, 0.5f, 0}, 0.001)}) {
    const glm::quat ours = quat_log(q);
    const glm::quat theirs = glm::log(q);
    EXPECT_NEAR(ours.w, 0.0f, 1e-7f);
    EXPECT_NEAR(ours.x, theirs.x, 1e-6f);
    EXPECT_NEAR(ours.y, theirs.y, 1e-6f);
    EXPECT_NEAR(ours.z, theirs.z, 1e-6f);
    const glm::quat back = quat_exp(ours);
    EXPECT_LT(angle_deg(back, q), 1e-4);
    const glm::quat glm_back = glm::exp(theirs);
    EXPECT_LT(angle_deg(back, glm_back), 1e-4);
  }
  // The identity (where glm::exp returns the zero quaternion) maps to zero and back.
  EXPECT_EQ(quat_log(glm::quat(1, 0, 0, 0)), glm::quat(0, 0, 0, 0));
  EXPECT_EQ(quat_exp(glm::quat(0, 0, 0, 0)), glm::quat(1, 0, 0, 0));
}

TEST(Squad, GreatCircleAtUniformTimesIsSlerp) {
  // Keys 25 degrees apart about one axis, one per 0.5 s: Shoemake's controls equal the keys.
  std::vector<float> times;
  std::vector<glm::quat> keys;
  for (int i = 0; i < 6; ++i) {
    times.push_back(0.5f * float(i));
    keys.push_back(axis_angle({1, 1, 0}, 25.0 * i));
  }
  const SquadCurve c = make_squad(times, keys);
  for (std::size_t i = 0; i < keys.size(); ++i) EXPECT_LT(angle_deg(c.controls[i], keys[i]), 1e-4);
  for (int k = 0; k <= 250; ++k) {
    const float t = 2.5f * float(k) / 250.0f;
    const glm::quat expected = axis_angle({1, 1, 0}, 25.0 * (t / 0.5));
    EXPECT_LT(angle_deg(sample(c, t), expected), 2e-4) << "t = " << t;
  }
}

TEST(Squad, ConstantSpeedAtUnevenTimesIsSlerp) {
  // 40 degrees per second about z, keys at uneven times: the time-aware controls equal the keys.
  const std::vector<float> times = {0.0f, 0.1f, 0.6f, 0.8f, 1.7f, 2.0f};
  std::vector<glm::quat> keys;
  for (float t : times) keys.push_back(axis_angle({0, 0, 1}, 40.0 * t));
  const SquadCurve c = make_squad(times, keys);
  for (int k = 0; k <= 200; ++k) {
    const float t = 2.0f * float(k) / 200.0f;
    EXPECT_LT(angle_deg(sample(c, t), axis_angle({0, 0, 1}, 40.0 * t)), 2e-4) << "t = " << t;
  }
}

// Keys that turn about changing axes (a curve off any great circle).
void wiggly(std::vector<float>& times, std::vector<glm::quat>& keys) {
  times = {0.0f, 0.4f, 0.7f, 1.3f, 1.6f};
  keys = {axis_angle({1, 0, 0}, 0), axis_angle({1, 0, 0}, 50), axis_angle({0, 1, 1}, 70),
          axis_angle({1, 1, 0}, 20), axis_angle({0, 0, 1}, -40)};
}

TEST(Squad, PassesThroughEveryKey) {
  std::vector<float> times;
  std::vector<glm::quat> keys;
  wiggly(times, keys);
  const SquadCurve c = make_squad(times, keys);
  for (std::size_t i = 0; i < keys.size(); ++i)
    EXPECT_LT(angle_deg(sample(c, times[i]), keys[i]), 1e-4) << "key " << i;
  EXPECT_LT(angle_deg(sample(c, -1.0f), keys.front()), 1e-6);  // clamps outside the keys
  EXPECT_LT(angle_deg(sample(c, 9.0f), keys.back()), 1e-6);
  for (int k = 0; k <= 100; ++k) {
    const glm::quat q = sample(c, 1.6f * float(k) / 100.0f);
    EXPECT_NEAR(glm::length(q), 1.0f, 1e-5f);
  }
}

TEST(Squad, AngularVelocityIsContinuousAtKeysWhereSlerpIsNot) {
  std::vector<float> times;
  std::vector<glm::quat> keys;
  wiggly(times, keys);
  const SquadCurve c = make_squad(times, keys);
  // The same keys with every control at its key: piecewise slerp, which has kinks at the keys.
  SquadCurve kinked = c;
  kinked.controls = kinked.keys;
  const float h = 2.5e-4f;
  for (std::size_t i = 1; i + 1 < times.size(); ++i) {
    const glm::dvec3 left = velocity(c, times[i], h, false);
    const glm::dvec3 right = velocity(c, times[i], h, true);
    const double speed = glm::length(left);
    EXPECT_GT(speed, 0.1);
    // One-sided differences of step h differ by O(h) on a C1 curve (measured: it shrinks in
    // proportion to h); the kink of slerp stays O(1).
    EXPECT_LT(glm::length(left - right), 0.02 * speed + 0.005) << "key " << i;
    const glm::dvec3 kl = velocity(kinked, times[i], h, false);
    const glm::dvec3 kr = velocity(kinked, times[i], h, true);
    EXPECT_GT(glm::length(kl - kr), 0.2 * glm::length(kl)) << "key " << i;
  }
}

TEST(Squad, KeySignsDoNotMatter) {
  std::vector<float> times;
  std::vector<glm::quat> keys;
  wiggly(times, keys);
  std::vector<glm::quat> flipped = keys;
  flipped[1] = -flipped[1];
  flipped[3] = -flipped[3];
  const SquadCurve a = make_squad(times, keys);
  const SquadCurve b = make_squad(times, flipped);
  for (int k = 0; k <= 160; ++k) {
    const float t = 1.6f * float(k) / 160.0f;
    EXPECT_LT(angle_deg(sample(a, t), sample(b, t)), 1e-4) << "t = " << t;
  }
}

TEST(Squad, SingleKeyHolds) {
  const std::vector<float> times = {0.5f};
  const std::vector<glm::quat> keys = {axis_angle({0, 1, 0}, 30)};
  const SquadCurve c = make_squad(times, keys);
  EXPECT_LT(angle_deg(sample(c, 0.0f), keys[0]), 1e-6);
  EXPECT_LT(angle_deg(sample(c, 2.0f), keys[0]), 1e-6);
}

}  // namespace
}  // namespace rotclean
