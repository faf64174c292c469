// The error metric against hand-computed displacements: a rotation error of theta moves a point
// at distance r from the pivot by the chord 2 r sin(theta / 2). Checked through the hierarchy,
// at every time, under a 0.01-scaled armature, and between keys (nlerp's timing error).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rotclean/metric.hpp"
#include "rotclean/quat.hpp"

namespace rotclean {
namespace {

constexpr double kPi = 3.14159265358979323846;

glm::quat axis_angle(double deg, double ax, double ay, double az) {
  const double h = deg * kPi / 360.0;
  const double s = std::sin(h);
  return quat_from_xyzw(float(s * ax), float(s * ay), float(s * az), float(std::cos(h)));
}

double chord_mm(double radius_m, double theta_deg) {
  return 2000.0 * radius_m * std::sin(theta_deg * kPi / 360.0);
}

RotationTrack linear(std::vector<float> times, std::vector<glm::quat> values) {
  RotationTrack t;
  t.times = std::move(times);
  t.values = std::move(values);
  return t;
}

RotationChannel channel(int node, RotationTrack track) {
  RotationChannel ch;
  ch.node = node;
  ch.track = std::move(track);
  return ch;
}

// An armature root (scale `root_scale`), a joint at its origin and a child joint `d` metres away
// in model space along x (so its local offset is d / root_scale).
struct ParentRig {
  Document doc;
  Animation anim;
};

ParentRig parent_rig(double root_scale, double d) {
  ParentRig r;
  r.doc.nodes.resize(3);
  r.doc.nodes[0].scale = glm::vec3(float(root_scale));
  r.doc.nodes[0].children = {1};
  r.doc.nodes[1].parent = 0;
  r.doc.nodes[1].children = {2};
  r.doc.nodes[2].parent = 1;
  r.doc.nodes[2].translation = {float(d / root_scale), 0, 0};
  r.anim.rotations.push_back(
      channel(1, linear({0, 1}, {axis_angle(0, 0, 0, 1), axis_angle(40, 0, 0, 1)})));
  r.anim.start = 0;
  r.anim.end = 1;
  return r;
}

// The candidate: the same track turned by a further theta about z at every key.
RotationTrack turned(const RotationTrack& t, const glm::quat& delta) {
  RotationTrack out = t;
  for (glm::quat& q : out.values) q = q * delta;
  return out;
}

TEST(Metric, ParentRotationMovesChildByTheChord) {
  const double theta = 10, d = 0.5, shell = 0.030;
  for (double root_scale : {1.0, 0.01}) {
    const ParentRig r = parent_rig(root_scale, d);
    const Skeleton sk = make_skeleton(r.doc);
    const RotationTrack cand = turned(r.anim.rotations[0].track, axis_angle(theta, 0, 0, 1));
    const RotationTrack* ref_tracks[] = {&r.anim.rotations[0].track};
    const RotationTrack* cand_tracks[] = {&cand};
    const std::vector<NodeError> e = measure(sk, r.anim, ref_tracks, cand_tracks);
    ASSERT_EQ(e.size(), 3u);
    EXPECT_EQ(e[0].max_object_mm, 0.0);
    // The rotated joint: its +-x and +-y vertices are `shell` from the pivot (z ones on the axis).
    EXPECT_NEAR(e[1].max_object_mm, chord_mm(shell, theta), 1e-4) << root_scale;
    // The child's joint moves by the chord at radius d; its farthest vertex is at d + shell.
    EXPECT_NEAR(e[2].max_object_mm, chord_mm(d + shell, theta), 1e-4) << root_scale;
    EXPECT_NEAR(e[2].max_object_mm, 92.3851, 1e-3);  // 2 * 530 mm * sin 5 deg
    EXPECT_NEAR(e[1].max_angle_deg, theta, 1e-4);
    EXPECT_NEAR(e[1].mean_angle_deg, theta, 1e-4);
    EXPECT_EQ(e[2].max_angle_deg, 0.0);  // no rotation channel
  }
}

TEST(Metric, ShellDistanceHoldsUnderAScaledArmature) {
  const RotationTrack* none[] = {nullptr};
  std::vector<double> mm;
  for (double root_scale : {1.0, 0.01, 100.0}) {
    const ParentRig r = parent_rig(root_scale, 0.25);
    const RotationTrack cand = turned(r.anim.rotations[0].track, axis_angle(3, 0, 1, 0));
    const RotationTrack* cand_tracks[] = {&cand};
    const std::vector<NodeError> e = measure(make_skeleton(r.doc), r.anim, none, cand_tracks);
    mm.push_back(e[1].max_object_mm);
    mm.push_back(e[2].max_object_mm);
  }
  EXPECT_NEAR(mm[0], chord_mm(0.030, 3), 1e-5);
  for (std::size_t i = 2; i < mm.size(); ++i) EXPECT_NEAR(mm[i], mm[i % 2], 1e-5 * mm[i % 2]) << i;
}

// A constant local error theta about the leaf's local x, under animated parents: the leaf's
// +-y and +-z vertices move by 2 shell sin(theta / 2) at every time.
TEST(Metric, ConstantLeafErrorIsTheShellChordAtEveryTime) {
  Document doc;
  doc.nodes.resize(3);
  doc.nodes[0].children = {1};
  doc.nodes[1].parent = 0;
  doc.nodes[1].children = {2};
  doc.nodes[2].parent = 1;
  doc.nodes[2].translation = {0, 0.4f, 0};
  Animation anim;
  anim.rotations.push_back(channel(
      0, linear({0, 1, 2},
                {axis_angle(0, 0, 1, 0), axis_angle(70, 0, 1, 0), axis_angle(160, 1, 0, 0)})));
  anim.rotations.push_back(
      channel(2, linear({0, 0.7f, 2}, {axis_angle(20, 0, 0, 1), axis_angle(-50, 0.6, 0.8, 0),
                                       axis_angle(110, 0, 0, 1)})));
  Vec3Channel tr;
  tr.node = 1;
  tr.track.times = {0, 2};
  tr.track.values = {{0, 1, 0}, {0.5f, 1, -2}};
  anim.translations.push_back(tr);
  anim.start = 0;
  anim.end = 2;
  const Skeleton sk = make_skeleton(doc);
  const double theta = 2.5, shell_mm = 30;
  const RotationTrack leaf = turned(anim.rotations[1].track, axis_angle(theta, 1, 0, 0));
  const RotationTrack* cand[] = {nullptr, &leaf};
  const RotationTrack* none[] = {nullptr, nullptr};
  // One time at a time: an animation whose range is a single instant has a one-point grid.
  for (float t : {0.0f, 0.13f, 0.7f, 1.0f, 1.61f, 2.0f}) {
    Animation at = anim;
    at.start = at.end = t;
    ASSERT_EQ(dense_grid(at, none, cand, {}).size(), 1u);
    const std::vector<NodeError> e = measure(sk, at, none, cand);
    EXPECT_NEAR(e[2].max_object_mm, chord_mm(shell_mm / 1000, theta), 1e-4) << t;
    EXPECT_NEAR(e[2].max_angle_deg, theta, 1e-4) << t;
    EXPECT_EQ(e[0].max_object_mm, 0.0);
    EXPECT_EQ(e[1].max_object_mm, 0.0);
  }
  const std::vector<NodeError> all = measure(sk, anim, none, cand);
  EXPECT_NEAR(all[2].max_object_mm, 2 * shell_mm * std::sin(theta * kPi / 360), 1e-4);
  EXPECT_NEAR(all[2].mean_angle_deg, theta, 1e-4);
}

TEST(Metric, IdenticalTracksGiveExactlyZero) {
  const ParentRig r = parent_rig(0.01, 0.3);
  const Skeleton sk = make_skeleton(r.doc);
  const RotationTrack copy = r.anim.rotations[0].track;
  const RotationTrack* same[] = {&r.anim.rotations[0].track};
  const RotationTrack* copied[] = {&copy};
  const RotationTrack* none[] = {nullptr};
  for (auto cand :
       {std::span<const RotationTrack* const>(same), std::span<const RotationTrack* const>(copied),
        std::span<const RotationTrack* const>(none)}) {
    for (const NodeError& e : measure(sk, r.anim, none, cand)) {
      EXPECT_EQ(e.max_object_mm, 0.0);
      EXPECT_EQ(e.max_angle_deg, 0.0);
      EXPECT_EQ(e.mean_angle_deg, 0.0);
    }
  }
}

// Keys that differ from the reference's only in their signs (a lossless clean's sign fixes)
// play the same rotations: exactly zero for a player that renormalizes, and nonzero again when
// one key really differs. Played as decoded (three.js) the same keys still count.
TEST(Metric, SignFlippedKeysGiveExactlyZeroAndARealDifferenceDoesNot) {
  ParentRig r = parent_rig(1.0, 0.5);
  r.anim.rotations[0].track =
      linear({0, 0.5f, 1, 1.5f}, {axis_angle(0, 0, 0, 1), axis_angle(50, 0, 0.6, 0.8),
                                  axis_angle(120, 0.6, 0, 0.8), axis_angle(170, 0, 0, 1)});
  r.anim.end = 1.5f;
  const Skeleton sk = make_skeleton(r.doc);
  RotationTrack flipped = r.anim.rotations[0].track;
  flipped.values[1] = -flipped.values[1];
  flipped.values[3] = -flipped.values[3];
  const RotationTrack* cand[] = {&flipped};
  const RotationTrack* none[] = {nullptr};
  for (const NodeError& e : measure(sk, r.anim, none, cand)) {
    EXPECT_EQ(e.max_object_mm, 0.0);
    EXPECT_EQ(e.max_angle_deg, 0.0);
  }
  RotationTrack moved = flipped;
  moved.values[2] = glm::normalize(moved.values[2] * axis_angle(0.01, 1, 0, 0));
  const RotationTrack* moved_cand[] = {&moved};
  const NodeError e = measure(sk, r.anim, none, moved_cand)[1];
  EXPECT_NEAR(e.max_angle_deg, 0.01, 1e-4);
  EXPECT_NEAR(e.max_object_mm, chord_mm(0.03, 0.01), 1e-5);  // the joint's own shell
  MeasureOptions decoded;
  decoded.candidate_as_decoded = true;
  const double as_decoded = measure(sk, r.anim, none, cand, decoded)[1].max_object_mm;
  EXPECT_GT(as_decoded, 0.0);  // float keys' lengths are not exactly one
  EXPECT_LT(as_decoded, 1e-4);
}

// The source played with nlerp instead of slerp, keys 90 degrees apart: zero at the keys, the
// timing error between them (0.918815 degrees at its peak, t = 0.2175 and 0.7825; see
// QuatNlerp.TimingErrorAgainstSlerp) is only visible on a dense grid.
TEST(Metric, MeasuresBetweenKeys) {
  Document doc;
  doc.nodes.resize(1);
  Animation anim;
  anim.rotations.push_back(
      channel(0, linear({0, 1}, {axis_angle(0, 0, 0, 1), axis_angle(90, 0, 0, 1)})));
  anim.start = 0;
  anim.end = 1;
  const Skeleton sk = make_skeleton(doc);
  const RotationTrack* none[] = {nullptr};
  MeasureOptions opt;
  opt.candidate_blend = Blend::Nlerp;
  opt.subdivisions = 0;
  EXPECT_LT(measure(sk, anim, none, none, opt)[0].max_angle_deg, 1e-5);  // keys only
  opt.subdivisions = 4;  // t = 0.2 is the worst of 0.2, 0.4, 0.6, 0.8
  const double w = kPi / 4;
  const double at_02 =
      2 * std::fabs(std::atan2(0.2 * std::sin(w), 0.8 + 0.2 * std::cos(w)) - 0.2 * w) * 180 / kPi;
  EXPECT_NEAR(measure(sk, anim, none, none, opt)[0].max_angle_deg, at_02, 2e-5);
  opt.grid_hz = 10000;
  const NodeError e = measure(sk, anim, none, none, opt)[0];
  EXPECT_NEAR(e.max_angle_deg, 0.918815, 5e-5);
  EXPECT_NEAR(e.max_object_mm, 2 * 30 * std::sin(0.918815 * kPi / 360), 5e-5);  // 0.4811 mm
  EXPECT_NEAR(std::fabs(e.worst_time - 0.5), 0.2825, 1e-3);
}

TEST(Metric, DenseGridUnitesKeysAndSubdivides) {
  Animation anim;
  anim.rotations.push_back(
      channel(0, linear({0, 1}, {axis_angle(0, 0, 0, 1), axis_angle(10, 0, 0, 1)})));
  anim.start = 0;
  anim.end = 1;
  const RotationTrack cand = linear({0, 0.5f, 1, 3}, std::vector<glm::quat>(4));
  const RotationTrack* none[] = {nullptr};
  const RotationTrack* c[] = {&cand};
  MeasureOptions opt;
  opt.subdivisions = 4;
  const std::vector<float> g = dense_grid(anim, none, c, opt);
  ASSERT_EQ(g.size(), 11u);  // 0, 0.5, 1 (3 is outside) and 4 between each pair
  for (int i = 0; i <= 10; ++i) EXPECT_FLOAT_EQ(g[i], 0.1f * i);
  opt.subdivisions = 1;
  opt.grid_hz = 3;
  EXPECT_EQ(dense_grid(anim, none, c, opt),
            (std::vector<float>{0.0f, 0.25f, float(1.0 / 3), 0.5f, float(2.0 / 3), 0.75f, 1.0f}));
}

}  // namespace
}  // namespace rotclean
