// The batched slerp kernel (slerp_batch.hpp) against an independent long-double slerp over a fine
// sweep of rotation angles 0..pi (near 0 and near pi included) and random quaternions: within
// 1e-6 rad everywhere, the glTF short-arc rule, exact endpoints.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/slerp_batch.hpp"

using namespace rotclean;

namespace {

using LD = long double;
struct Q {
  LD c[4];  // x, y, z, w
};

Q to_ld(const glm::quat& q) { return {{q.x, q.y, q.z, q.w}}; }
LD dot(const Q& a, const Q& b) {
  return a.c[0] * b.c[0] + a.c[1] * b.c[1] + a.c[2] * b.c[2] + a.c[3] * b.c[3];
}
Q unit(Q q) {
  const LD n = std::sqrt(dot(q, q));
  for (LD& c : q.c) c /= n;
  return q;
}
LD chord_angle(const Q& a, const Q& b) {  // 4-vector angle, accurate at both ends
  LD d2 = 0, s2 = 0;
  for (int i = 0; i < 4; ++i) {
    d2 += (a.c[i] - b.c[i]) * (a.c[i] - b.c[i]);
    s2 += (a.c[i] + b.c[i]) * (a.c[i] + b.c[i]);
  }
  return 2 * std::atan2(std::sqrt(d2), std::sqrt(s2));
}

// Textbook slerp of the unit a and short-arc b, in long double.
Q reference(const glm::quat& qa, const glm::quat& qb, float t) {
  const Q a = unit(to_ld(qa));
  Q b = unit(to_ld(qb));
  if (dot(a, b) < 0)
    for (LD& c : b.c) c = -c;
  const LD omega = chord_angle(a, b);
  Q r;
  for (int i = 0; i < 4; ++i)
    r.c[i] = omega < 1e-15L ? (1 - t) * a.c[i] + t * b.c[i]
                            : (std::sin((1 - t) * omega) * a.c[i] + std::sin(t * omega) * b.c[i]) /
                                  std::sin(omega);
  return unit(r);
}

// Rotation angle (radians) between the result, as stored, and the reference; and |length - 1|.
double deviation(const glm::quat& got, const Q& ref) {
  return double(2 * chord_angle(unit(to_ld(got)), ref));
}
double length_error(const glm::quat& q) {
  return std::fabs(double(std::sqrt(dot(to_ld(q), to_ld(q)))) - 1.0);
}

glm::quat random_unit(std::mt19937& rng) {
  std::normal_distribution<float> n;
  glm::quat q(n(rng), n(rng), n(rng), n(rng));
  normalize_exact(q);
  return q;
}

glm::quat rotated(const glm::quat& a, glm::vec3 axis, double angle) {
  axis = glm::normalize(axis);
  const float s = float(std::sin(angle / 2));
  glm::quat r(float(std::cos(angle / 2)), s * axis.x, s * axis.y, s * axis.z);
  glm::quat b = a * r;
  normalize_exact(b);
  return b;
}

std::vector<double> sweep_angles() {
  std::vector<double> angles;
  const double pi = 3.14159265358979323846;
  for (int i = 0; i <= 4000; ++i) angles.push_back(pi * i / 4000);
  for (double e = 1e-9; e < 1e-2; e *= 3.0) {
    angles.push_back(e);
    angles.push_back(pi - e * 100);  // |dot| >= 5e-8 (the sign of a tinier dot: see below)
  }
  return angles;
}

}  // namespace

TEST(SlerpBatch, WithinAMicroradianOfExactSlerpOverAllAngles) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> ts;
  for (int i = 0; i <= 64; ++i) ts.push_back(float(i) / 64);
  for (int i = 0; i < 32; ++i) ts.push_back(u(rng));
  std::vector<glm::quat> out(ts.size());
  double worst = 0, worst_len = 0;
  for (double angle : sweep_angles()) {
    const glm::quat a = random_unit(rng);
    glm::quat b = rotated(a, {u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f}, angle);
    if (u(rng) < 0.5f) b = -b;  // the short-arc rule must undo this
    slerp_batch(slerp_arc(a, b), ts, out);
    for (std::size_t i = 0; i < ts.size(); ++i) {
      worst = std::max(worst, deviation(out[i], reference(a, b, ts[i])));
      worst_len = std::max(worst_len, length_error(out[i]));
    }
  }
  EXPECT_LE(worst, 1e-6);
  EXPECT_LE(worst_len, 1e-6);
  EXPECT_GT(worst, 0.0);  // the comparison is live: float results are not exact
}

TEST(SlerpBatch, RandomPairsAndSegmentsMatchTheReference) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<glm::quat> keys(500);
  for (auto& k : keys) k = random_unit(rng);
  std::vector<SlerpArc> arcs(keys.size() - 1);
  slerp_arcs(keys, arcs);
  std::vector<std::uint32_t> seg;
  std::vector<float> ts;
  for (int i = 0; i < 20000; ++i) {
    seg.push_back(std::uint32_t(rng() % arcs.size()));
    ts.push_back(u(rng));
  }
  std::vector<glm::quat> out(ts.size()), one(ts.size());
  slerp_segments(arcs, seg, ts, out);
  // The vectorized batch (an AVX2 clone where the CPU has one) rounds as the scalar path does.
  slerp_batch(arcs[0], ts, one);
  for (std::size_t i = 0; i < ts.size(); ++i) ASSERT_EQ(one[i], slerp_eval(arcs[0], ts[i])) << i;
  double worst = 0;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    worst = std::max(worst, deviation(out[i], reference(keys[seg[i]], keys[seg[i] + 1], ts[i])));
    EXPECT_EQ(out[i], slerp_eval(arcs[seg[i]], ts[i]));
  }
  EXPECT_LE(worst, 1e-6);
}

TEST(SlerpBatch, EndpointsAreTheKeysAndTheShortArcIsTheEnginesRule) {
  const glm::quat a = quat_from_xyzw(0.1f, 0.2f, 0.3f, 0.927362f);  // not exactly unit
  const glm::quat b = quat_from_xyzw(-0.5f, 0.1f, -0.2f, -0.8366600f);
  const SlerpArc arc = slerp_arc(a, b);
  EXPECT_EQ(slerp_eval(arc, 0.0f), a);
  EXPECT_EQ(slerp_eval(arc, 1.0f), -b);  // dot(a, b) < 0: the short arc ends at -b
  // Dot products within rounding of zero (rotations 180 degrees apart): the exact sign decides,
  // as in rotclean::slerp, so both turn the same way.
  const glm::quat x = quat_from_xyzw(1, 0, 0, 0);
  for (float e : {0.0f, 1e-30f, -1e-30f, 1e-8f, -1e-8f, 3e-7f, -3e-7f}) {
    const glm::quat y = quat_from_xyzw(e, 1, 0, 0);
    const SlerpArc xy = slerp_arc(x, y);
    EXPECT_EQ(slerp_eval(xy, 1.0f), rotclean::slerp(x, y, 1.0f)) << e;
    for (float t : {0.25f, 0.5f, 0.9f})
      EXPECT_LE(angle_deg(slerp_eval(xy, t), rotclean::slerp(x, y, t)), 1e-6 * 180 / 3.14159) << e;
  }
  // Identical keys: no direction to turn, the key itself at every t.
  const SlerpArc same = slerp_arc(a, a);
  EXPECT_EQ(same.theta, 0.0);
  EXPECT_LE(angle_deg(slerp_eval(same, 0.5f), a), 1e-5);
}

TEST(SlerpBatch, ResampleAgreesWithSampleAtEveryGridPoint) {
  std::mt19937 rng(3);
  RotationTrack track;
  for (int i = 0; i < 40; ++i) {
    track.times.push_back(0.1f * float(i) + (i % 3 ? 0.0f : 0.013f));
    track.values.push_back(random_unit(rng));
  }
  std::vector<float> grid = uniform_grid(-0.05f, 4.2f, 97.0);
  grid.insert(grid.end(), track.times.begin(), track.times.end());  // decreasing, then the keys
  const RotationTrack r = resample(track, grid, Blend::Slerp);
  ASSERT_EQ(r.values.size(), grid.size());
  double worst = 0;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const glm::quat s = sample(track, grid[i], Blend::Slerp);
    worst = std::max(worst, angle_deg(r.values[i], s));
  }
  EXPECT_LE(worst * 3.14159265 / 180, 1e-6);
  // At and beyond the ends, and at every key time, the key itself (up to continuity's sign).
  EXPECT_EQ(r.values.front(), track.values.front());
  for (std::size_t k = 0; k < track.times.size(); ++k) {
    const glm::quat got = r.values[grid.size() - track.times.size() + k];
    EXPECT_TRUE(got == track.values[k] || got == -track.values[k]) << k;
  }
}
