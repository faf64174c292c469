// Measuring a subset of nodes (measure_subset.hpp) against the full measurement on real rigs: a
// node asked for gets exactly the errors of measuring every node, the others get zero, for
// every play the compression stage uses and with local angles on.
#include <gtest/gtest.h>

#include <vector>

#include "measure_subset.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/quat.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

// Every rotation track turned a little at every key (a different turn per track), so that every
// animated node and everything below it moves.
std::vector<RotationTrack> turned(const Animation& anim) {
  std::vector<RotationTrack> out;
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    RotationTrack t = anim.rotations[i].track;
    const float a = 0.002f * static_cast<float>(i % 5 + 1);
    for (glm::quat& q : t.values) q = q * quat_from_xyzw(a, 0.5f * a, 0.0f, 1.0f);
    out.push_back(std::move(t));
  }
  return out;
}

void expect_subset_matches(const char* rig, std::size_t stride) {
  const Document doc = load(test::testdata(rig));
  ASSERT_FALSE(doc.animations.empty());
  const Animation& anim = doc.animations[0];
  const Skeleton sk = make_skeleton(doc);
  const std::vector<RotationTrack> cand_tracks = turned(anim);
  std::vector<const RotationTrack*> ref, cand;
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    ref.push_back(&anim.rotations[i].track);
    cand.push_back(&cand_tracks[i]);
  }
  MeasureOptions mo;
  mo.grid_hz = 1000;
  mo.jobs = 2;
  const CandidatePlay plays[] = {
      {Blend::Slerp, true}, {Blend::Slerp, false}, {Blend::Nlerp, false}};
  const std::vector<NodeError> all = measure_worst(sk, anim, ref, cand, mo, plays);
  const std::size_t n = sk.parent.size();
  std::vector<char> nodes(n, 0);
  for (std::size_t j = 0; j < n; j += stride) nodes[j] = 1;
  const std::vector<NodeError> some = detail::measure_worst(sk, anim, ref, cand, mo, plays, nodes);
  ASSERT_EQ(some.size(), n);
  std::size_t moved = 0;
  for (std::size_t j = 0; j < n; ++j) {
    if (nodes[j]) {
      EXPECT_EQ(some[j].max_object_mm, all[j].max_object_mm) << rig << " node " << j;
      EXPECT_EQ(some[j].max_angle_deg, all[j].max_angle_deg) << rig << " node " << j;
      EXPECT_EQ(some[j].mean_angle_deg, all[j].mean_angle_deg) << rig << " node " << j;
      EXPECT_EQ(some[j].worst_time, all[j].worst_time) << rig << " node " << j;
      if (all[j].max_object_mm > 0.0) ++moved;
    } else {
      EXPECT_EQ(some[j].max_object_mm, 0.0) << rig << " node " << j;
      EXPECT_EQ(some[j].max_angle_deg, 0.0) << rig << " node " << j;
    }
  }
  EXPECT_GT(moved, 2u) << rig << ": the test must compare real errors";
}

TEST(MeasureSubset, AskedNodesGetExactlyTheFullMeasurementsErrors) {
  expect_subset_matches("CesiumMan/CesiumMan.glb", 3);
  expect_subset_matches("Fox/Fox.glb", 4);
  expect_subset_matches("RecursiveSkeletons/RecursiveSkeletons.glb", 2);
}

TEST(MeasureSubset, WorldMatricesOfActiveNodesAreTheFullOnes) {
  const Document doc = load(test::testdata("CesiumMan/CesiumMan.glb"));
  const Skeleton sk = make_skeleton(doc);
  Pose pose = rest_pose(sk);
  pose_at(sk, doc.animations[0], {}, 0.37f, Blend::Slerp, pose);
  std::vector<glm::dmat4> full, part;
  world_matrices(sk, pose, full, false);
  // A leaf and its ancestors.
  std::vector<char> active(sk.parent.size(), 0);
  int leaf = sk.order.back();
  for (int j = leaf; j >= 0; j = sk.parent[static_cast<std::size_t>(j)])
    active[static_cast<std::size_t>(j)] = 1;
  part.assign(sk.parent.size(), glm::dmat4(0.0));
  detail::world_matrices(sk, pose, part, false, active);
  for (std::size_t j = 0; j < active.size(); ++j) {
    if (active[j])
      EXPECT_EQ(part[j], full[j]) << "node " << j;
    else
      EXPECT_EQ(part[j], glm::dmat4(0.0)) << "node " << j << " was not asked for";
  }
}

}  // namespace
}  // namespace rotclean
