// Forward kinematics against hand-computed transforms: T * R * S order, parent before child,
// fixed matrices, animated translations and rotations overriding the rest pose.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "rotclean/error.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean {
namespace {

constexpr double kPi = 3.14159265358979323846;

glm::quat about_z(double deg) {
  const double h = deg * kPi / 360.0;
  return quat_from_xyzw(0.0f, 0.0f, float(std::sin(h)), float(std::cos(h)));
}

glm::dvec3 apply(const glm::dmat4& m, const glm::dvec3& p) {
  return glm::dvec3(m * glm::dvec4(p, 1));
}

void expect_near(const glm::dvec3& a, const glm::dvec3& b, double tol = 1e-6) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

// 0 (root) -> 1 -> 2, and 3 a second root with a fixed matrix, 4 its child. Nodes are listed
// child before parent on purpose, so `order` must be computed.
Document chain() {
  Document doc;
  doc.nodes.resize(5);
  doc.nodes[2].parent = 1;
  doc.nodes[1].parent = 0;
  doc.nodes[0].children = {1};
  doc.nodes[1].children = {2};
  doc.nodes[0].translation = {1, 0, 0};
  doc.nodes[0].rotation = about_z(90);
  doc.nodes[1].translation = {0, 2, 0};
  doc.nodes[2].translation = {0, 3, 0};
  doc.nodes[3].has_matrix = true;
  doc.nodes[3].matrix = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, 7));
  doc.nodes[3].children = {4};  // parent only through `children`
  doc.nodes[4].translation = {1, 0, 0};
  return doc;
}

TEST(Skeleton, ParentsComeFirst) {
  const Skeleton sk = make_skeleton(chain());
  EXPECT_EQ(sk.parent, (std::vector<int>{-1, 0, 1, -1, 3}));
  ASSERT_EQ(sk.order.size(), 5u);
  std::vector<int> position(5);
  for (int i = 0; i < 5; ++i) position[sk.order[i]] = i;
  for (int j = 0; j < 5; ++j) {
    if (sk.parent[j] >= 0) {
      EXPECT_LT(position[sk.parent[j]], position[j]);
    }
  }
}

TEST(Skeleton, CycleIsAnInputError) {
  Document doc;
  doc.nodes.resize(2);
  doc.nodes[0].parent = 1;
  doc.nodes[1].parent = 0;
  EXPECT_THROW(make_skeleton(doc), InputError);
}

TEST(Skeleton, RestWorldMatricesByHand) {
  const Skeleton sk = make_skeleton(chain());
  std::vector<glm::dmat4> world;
  world_matrices(sk, rest_pose(sk), world);
  // The root turns 90 degrees about z: its children's +y offsets point along -x.
  expect_near(apply(world[0], {0, 0, 0}), {1, 0, 0});
  expect_near(apply(world[1], {0, 0, 0}), {-1, 0, 0});
  expect_near(apply(world[2], {0, 0, 0}), {-4, 0, 0});
  expect_near(apply(world[2], {1, 0, 0}), {-4, 1, 0});  // local x -> world y
  expect_near(apply(world[4], {0, 0, 0}), {1, 0, 7});   // under the fixed matrix
}

TEST(Skeleton, LocalTransformIsTranslateRotateScale) {
  Document doc;
  doc.nodes.resize(2);
  doc.nodes[0].scale = {2, 1, 1};
  doc.nodes[0].rotation = about_z(90);
  doc.nodes[0].translation = {0, 0, 5};
  doc.nodes[1].parent = 0;
  doc.nodes[1].translation = {1, 0, 0};
  const Skeleton sk = make_skeleton(doc);
  std::vector<glm::dmat4> world;
  world_matrices(sk, rest_pose(sk), world);
  // Scale first: (1,0,0) -> (2,0,0); rotate: (0,2,0); translate: (0,2,5).
  expect_near(apply(world[0], {1, 0, 0}), {0, 2, 5});
  expect_near(apply(world[1], {0, 0, 0}), {0, 2, 5});
}

TEST(Skeleton, PoseAtOverridesRestWithTracks) {
  Document doc = chain();
  Animation anim;
  Vec3Channel tr;
  tr.node = 1;
  tr.track.times = {0, 1};
  tr.track.values = {{0, 2, 0}, {0, 4, 0}};
  anim.translations.push_back(tr);
  Vec3Channel sc;
  sc.node = 2;
  sc.track.times = {0};
  sc.track.values = {{3, 3, 3}};
  anim.scales.push_back(sc);
  RotationChannel rot;
  rot.node = 0;
  rot.track.times = {0, 1};
  rot.track.values = {about_z(90), about_z(180)};
  anim.rotations.push_back(rot);
  const Skeleton sk = make_skeleton(doc);

  Pose pose;
  std::vector<glm::dmat4> world;
  const RotationTrack* none[] = {nullptr};  // null: the animation's own track
  pose_at(sk, anim, none, 0.5f, Blend::Slerp, pose);
  world_matrices(sk, pose, world);
  // At 0.5 s the root is at 135 degrees about z and node 1 is 3 up its local y.
  const double c = std::cos(135 * kPi / 180), s = std::sin(135 * kPi / 180);
  expect_near(apply(world[1], {0, 0, 0}), {1 - 3 * s, 3 * c, 0});
  EXPECT_EQ(pose.scale[2], glm::dvec3(3, 3, 3));
  EXPECT_EQ(pose.translation[4], glm::dvec3(1, 0, 0));  // rest, no track

  // Another version of the rotation track replaces the animation's.
  RotationTrack still;
  still.times = {0};
  still.values = {about_z(0)};
  const RotationTrack* other[] = {&still};
  pose_at(sk, anim, other, 0.5f, Blend::Slerp, pose);
  world_matrices(sk, pose, world);
  expect_near(apply(world[1], {0, 0, 0}), {1, 3, 0});
}

}  // namespace
}  // namespace rotclean
