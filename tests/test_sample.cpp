// Track evaluation and resampling against hand-computed values: STEP holds, LINEAR is short-arc
// slerp (or nlerp), CUBICSPLINE reproduces cubic polynomials exactly (which pins the tangent
// scaling by the segment duration) and ignores the short-arc rule; uniform grids end exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "rotclean/error.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"

namespace rotclean {
namespace {

constexpr double kPi = 3.14159265358979323846;

glm::quat about_z(double deg) {
  const double h = deg * kPi / 360.0;
  return quat_from_xyzw(0.0f, 0.0f, float(std::sin(h)), float(std::cos(h)));
}

const glm::quat kId = quat_from_xyzw(0, 0, 0, 1);

RotationTrack track(Interpolation interp, std::vector<float> times, std::vector<glm::quat> v) {
  RotationTrack t;
  t.interpolation = interp;
  t.times = std::move(times);
  t.values = std::move(v);
  if (interp == Interpolation::CubicSpline) {
    t.in_tangents.assign(t.values.size(), glm::quat(0, 0, 0, 0));
    t.out_tangents.assign(t.values.size(), glm::quat(0, 0, 0, 0));
  }
  return t;
}

TEST(SampleRotation, StepHoldsThePreviousKey) {
  const RotationTrack t =
      track(Interpolation::Step, {0, 1, 2}, {about_z(0), about_z(40), about_z(80)});
  EXPECT_EQ(sample(t, -1.0f), t.values[0]);
  EXPECT_EQ(sample(t, 0.5f), t.values[0]);
  EXPECT_EQ(sample(t, 1.0f), t.values[1]);  // exactly at a key: that key
  EXPECT_EQ(sample(t, 1.999f), t.values[1]);
  EXPECT_EQ(sample(t, 2.0f), t.values[2]);
  EXPECT_EQ(sample(t, 9.0f), t.values[2]);
}

TEST(SampleRotation, LinearIsShortArcSlerpOrNlerp) {
  // 90 degrees about z over 2 s: at 0.5 s slerp is a quarter of the way, 22.5 degrees.
  const RotationTrack t = track(Interpolation::Linear, {0, 2}, {kId, about_z(90)});
  const glm::quat q = sample(t, 0.5f);
  EXPECT_NEAR(q.z, std::sin(11.25 * kPi / 180), 1e-7);
  EXPECT_NEAR(q.w, std::cos(11.25 * kPi / 180), 1e-7);
  // nlerp at a quarter: normalize(0.75 (0,0,0,1) + 0.25 (0,0,s45,c45)).
  const double s45 = std::sqrt(0.5);
  const double nz = 0.25 * s45, nw = 0.75 + 0.25 * s45;
  EXPECT_NEAR(angle_deg(kId, sample(t, 0.5f, Blend::Nlerp)), 2 * std::atan2(nz, nw) * 180 / kPi,
              1e-5);
  // Stored in the far hemisphere, the second key still plays the short way.
  const RotationTrack flipped = track(Interpolation::Linear, {0, 2}, {kId, -about_z(90)});
  EXPECT_NEAR(angle_deg(kId, sample(flipped, 0.5f)), 22.5, 1e-5);
  EXPECT_EQ(sample(t, 2.0f), t.values[1]);
  EXPECT_EQ(sample(t, -3.0f), t.values[0]);
}

TEST(SampleRotation, SingleKeyAndEmpty) {
  const RotationTrack one = track(Interpolation::Linear, {0.5f}, {about_z(30)});
  EXPECT_EQ(sample(one, 0.0f), one.values[0]);
  EXPECT_EQ(sample(one, 7.0f), one.values[0]);
  EXPECT_EQ(sample(RotationTrack{}, 1.0f), kId);
}

TEST(SampleRotation, CubicSplineIsHermitePerComponentWithoutShortArc) {
  // Zero tangents, half-way: the basis weights are 1/2 and 1/2, so the result is
  // normalize((0, 0, s45/2, (1 + c45)/2)): 45 degrees about z.
  RotationTrack t = track(Interpolation::CubicSpline, {0, 1}, {kId, about_z(90)});
  EXPECT_NEAR(angle_deg(kId, sample(t, 0.5f)), 45.0, 1e-5);
  // At s = 1/4 the weights are 27/32 and 5/32.
  const double s45 = std::sqrt(0.5);
  EXPECT_NEAR(angle_deg(kId, sample(t, 0.25f)),
              2 * std::atan2(5.0 / 32 * s45, 27.0 / 32 + 5.0 / 32 * s45) * 180 / kPi, 1e-5);
  // The second key negated: a player blends components as written, so the curve goes the long
  // way, through normalize((0, 0, -s45/2, (1 - s45)/2)): 135 degrees, not 45.
  t.values[1] = -t.values[1];
  EXPECT_NEAR(angle_deg(kId, sample(t, 0.5f)), 135.0, 1e-4);
  const glm::quat mid = sample(t, 0.5f);
  EXPECT_NEAR(double(glm::length(mid)), 1.0, 1e-6);
}

TEST(SampleRotation, CubicSplineTangentsAreScaledByTheSegmentDuration) {
  // w(t) = t^3 / 8 over [0, 2] in the w component only (x = y = z = 0), normalization aside:
  // values 0 and 1, tangents per second w'(0) = 0 and w'(2) = 3 * 4 / 8 = 1.5. With x held at
  // a constant 1 (tangent 0) the normalized result reveals w(t) as w / x = t^3 / 8.
  RotationTrack t = track(Interpolation::CubicSpline, {0, 2},
                          {quat_from_xyzw(1, 0, 0, 0), quat_from_xyzw(1, 0, 0, 1)});
  t.in_tangents[1] = quat_from_xyzw(0, 0, 0, 1.5f);
  for (float time : {0.5f, 1.0f, 1.5f}) {
    const glm::quat q = sample(t, time);
    EXPECT_NEAR(q.w / q.x, std::pow(time, 3) / 8, 1e-6) << time;
  }
}

TEST(SampleVec3, LinearStepAndCubic) {
  Vec3Track lin;
  lin.times = {1, 3};
  lin.values = {{0, 0, 0}, {2, 4, -6}};
  EXPECT_EQ(sample(lin, 2.0f), glm::vec3(1, 2, -3));
  EXPECT_EQ(sample(lin, 0.0f), glm::vec3(0, 0, 0));
  EXPECT_EQ(sample(lin, 5.0f), glm::vec3(2, 4, -6));
  Vec3Track step = lin;
  step.interpolation = Interpolation::Step;
  EXPECT_EQ(sample(step, 2.9f), glm::vec3(0, 0, 0));
  // p(t) = t^3 on [0, 2]: values 0, 8; tangents 3 t^2 = 0 and 12 per second. Hermite reproduces
  // cubics exactly, which it does only if the tangents are scaled by the 2 s duration.
  Vec3Track cubic;
  cubic.interpolation = Interpolation::CubicSpline;
  cubic.times = {0, 2};
  cubic.values = {{0, 0, 0}, {8, 8, 8}};
  cubic.in_tangents = {{0, 0, 0}, {12, 12, 12}};
  cubic.out_tangents = {{0, 0, 0}, {0, 0, 0}};
  EXPECT_NEAR(sample(cubic, 0.5f).x, 0.125, 1e-6);
  EXPECT_NEAR(sample(cubic, 1.5f).y, 3.375, 1e-6);
}

TEST(SampleGrid, UniformGridEndsExactlyWithoutDrift) {
  const std::vector<float> g = uniform_grid(0.0f, 1000.0f, 30.0);
  ASSERT_EQ(g.size(), 30001u);
  for (std::size_t i = 0; i < g.size(); ++i) ASSERT_EQ(g[i], float(double(i) / 30.0)) << i;
  EXPECT_EQ(g.back(), 1000.0f);
  const std::vector<float> third = uniform_grid(0.0f, 1.0f, 3.0);
  EXPECT_EQ(third, (std::vector<float>{0.0f, float(1.0 / 3), float(2.0 / 3), 1.0f}));
  const std::vector<float> offset = uniform_grid(0.5f, 2.5f, 10.0);
  ASSERT_EQ(offset.size(), 21u);
  EXPECT_EQ(offset.front(), 0.5f);
  EXPECT_EQ(offset[7], float(0.5 + 0.7));
  EXPECT_EQ(offset.back(), 2.5f);
}

TEST(SampleGrid, NearEndPointsDroppedAndDegenerateRanges) {
  // 1.0 is half a percent of a step before the end: dropped.
  EXPECT_EQ(uniform_grid(0.0f, 1.005f, 1.0), (std::vector<float>{0.0f, 1.005f}));
  EXPECT_EQ(uniform_grid(0.0f, 1.02f, 1.0), (std::vector<float>{0.0f, 1.0f, 1.02f}));
  EXPECT_EQ(uniform_grid(2.0f, 2.0f, 30.0), (std::vector<float>{2.0f}));
  EXPECT_THROW(uniform_grid(0.0f, 1.0f, 0.0), UsageError);
  EXPECT_THROW(uniform_grid(0.0f, 1.0f, -5.0), UsageError);
  // Far from zero a float step is ~1 ms: a 1 MHz grid still comes out strictly increasing.
  const std::vector<float> dense = uniform_grid(10000.0f, 10000.01f, 1e6);
  for (std::size_t i = 1; i < dense.size(); ++i) ASSERT_LT(dense[i - 1], dense[i]);
  EXPECT_EQ(dense.front(), 10000.0f);
  EXPECT_EQ(dense.back(), 10000.01f);
}

TEST(SampleResample, ReturnsContinuousLinearTracksWithTheSourceMotion) {
  const RotationTrack stepped = track(Interpolation::Step, {0, 1}, {about_z(10), -about_z(50)});
  const std::vector<float> grid = {0.0f, 0.5f, 0.99f, 1.0f};
  const RotationTrack r = resample(stepped, grid, Blend::Slerp);
  EXPECT_EQ(r.interpolation, Interpolation::Linear);
  EXPECT_EQ(r.times, grid);
  ASSERT_EQ(r.values.size(), 4u);
  EXPECT_LT(angle_deg(r.values[2], about_z(10)), 1e-5);  // STEP holds
  EXPECT_LT(angle_deg(r.values[3], about_z(50)), 1e-5);
  EXPECT_GE(glm::dot(r.values[2], r.values[3]), 0.0f);  // sign made continuous

  // A CUBICSPLINE curve that goes the long way (second key negated) is resampled along that
  // same long way, with keys made continuous.
  RotationTrack cubic = track(Interpolation::CubicSpline, {0, 1}, {kId, -about_z(90)});
  const std::vector<float> fine = uniform_grid(0.0f, 1.0f, 20.0);
  const RotationTrack rc = resample(cubic, fine, Blend::Slerp);
  for (std::size_t i = 0; i < fine.size(); ++i) {
    EXPECT_LT(angle_deg(rc.values[i], sample(cubic, fine[i])), 1e-5);
    EXPECT_NEAR(double(glm::length(rc.values[i])), 1.0, 1e-6);
    if (i) {
      EXPECT_GE(glm::dot(rc.values[i - 1], rc.values[i]), 0.0f);
    }
  }
  EXPECT_NEAR(angle_deg(kId, rc.values[10]), 135.0, 1e-4);

  // LINEAR with nlerp blending evaluates with nlerp.
  const RotationTrack lin = track(Interpolation::Linear, {0, 1}, {kId, about_z(90)});
  const float quarter[] = {0.25f};
  EXPECT_LT(
      angle_deg(resample(lin, quarter, Blend::Nlerp).values[0], nlerp(kId, about_z(90), 0.25f)),
      1e-6);
}

// The hinted sample() walks from a guess: whatever the guess and the order of times (forward
// as the metric asks, backward, random, at keys, outside the track, duplicate key times), it
// returns exactly what the binary search does.
TEST(SampleVec3, HintedSampleIsTheBinarySearchWhateverTheHint) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> uni(-1.0f, 6.0f);
  for (Interpolation interp :
       {Interpolation::Linear, Interpolation::Step, Interpolation::CubicSpline}) {
    Vec3Track tr;
    tr.interpolation = interp;
    float t = 0.0f;
    for (int k = 0; k < 40; ++k) {
      tr.times.push_back(t);
      t += k == 7 ? 0.0f : 0.05f + 0.2f * float(k % 3);  // one duplicate time
      tr.values.emplace_back(uni(rng), uni(rng), uni(rng));
      tr.in_tangents.emplace_back(uni(rng), uni(rng), uni(rng));
      tr.out_tangents.emplace_back(uni(rng), uni(rng), uni(rng));
    }
    std::vector<float> times;
    for (float s = -0.5f; s < 7.0f; s += 0.01f) times.push_back(s);  // forward
    for (float s : tr.times) times.push_back(s);                     // keys, forward again
    for (int k = 0; k < 500; ++k) times.push_back(uni(rng));         // random
    for (std::size_t hint : {std::size_t{0}, std::size_t{5}, std::size_t{39}, std::size_t{1000}}) {
      std::size_t h = hint;
      for (float s : times) {
        const glm::vec3 a = sample(tr, s), b = sample(tr, s, h);
        EXPECT_TRUE(a == b) << s;
      }
    }
  }
}

}  // namespace
}  // namespace rotclean
