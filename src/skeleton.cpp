// Forward kinematics in double precision (see skeleton.hpp). A node's local transform is
// T * R * S (or its fixed matrix); its world transform is its parent's world times its local,
// evaluated in `order` so every parent is ready before its children.
#include "rotclean/skeleton.hpp"

#include <glm/gtc/quaternion.hpp>
#include <string>

#include "measure_subset.hpp"
#include "rotclean/error.hpp"
#include "rotclean/sample.hpp"

namespace rotclean {

Skeleton make_skeleton(const Document& doc) {
  const int n = static_cast<int>(doc.nodes.size());
  Skeleton sk;
  sk.parent.assign(n, -1);
  sk.has_matrix.assign(n, false);
  sk.matrix.assign(n, glm::dmat4(1.0));
  sk.rest_rotation.resize(n);
  sk.rest_translation.resize(n);
  sk.rest_scale.resize(n);
  std::vector<std::vector<int>> children(n);
  for (int i = 0; i < n; ++i) {
    const Node& node = doc.nodes[i];
    if (node.parent >= 0 && node.parent < n) sk.parent[i] = node.parent;
    sk.has_matrix[i] = node.has_matrix;
    sk.matrix[i] = node.has_matrix ? glm::dmat4(node.matrix) : glm::dmat4(1.0);
    sk.rest_rotation[i] = glm::dquat(node.rotation);
    sk.rest_translation[i] = glm::dvec3(node.translation);
    sk.rest_scale[i] = glm::dvec3(node.scale);
  }
  // A loader may fill only `children`: take the parent from there when `parent` is unset.
  for (int i = 0; i < n; ++i)
    for (int c : doc.nodes[i].children)
      if (c >= 0 && c < n && c != i && sk.parent[c] < 0) sk.parent[c] = i;
  for (int i = 0; i < n; ++i)
    if (sk.parent[i] >= 0) children[sk.parent[i]].push_back(i);
  // Depth-first from the roots; a node never reached sits on a cycle.
  sk.order.reserve(n);
  std::vector<int> stack;
  for (int root = 0; root < n; ++root) {
    if (sk.parent[root] >= 0) continue;
    stack.push_back(root);
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      sk.order.push_back(j);
      for (auto it = children[j].rbegin(); it != children[j].rend(); ++it) stack.push_back(*it);
    }
  }
  if (static_cast<int>(sk.order.size()) != n)
    throw InputError(doc.path.string() + ": the node hierarchy has a cycle");
  return sk;
}

namespace {

// a * b for affine matrices (last row 0, 0, 0, 1, as every glTF node transform is): 36
// multiplications instead of a full product's 64.
glm::dmat4 affine_product(const glm::dmat4& a, const glm::dmat4& b) {
  glm::dmat4 r;
  for (int c = 0; c < 4; ++c) r[c] = a[0] * b[c][0] + a[1] * b[c][1] + a[2] * b[c][2];
  r[3] += a[3];
  return r;
}

}  // namespace

Pose rest_pose(const Skeleton& skeleton) {
  return {skeleton.rest_rotation, skeleton.rest_translation, skeleton.rest_scale};
}

void pose_at(const Skeleton& skeleton, const Animation& anim,
             std::span<const RotationTrack* const> rotations, float t, Blend blend, Pose& pose) {
  // Assignment reuses the pose's storage: no allocation once it has the skeleton's size.
  pose.rotation = skeleton.rest_rotation;
  pose.translation = skeleton.rest_translation;
  pose.scale = skeleton.rest_scale;
  const std::size_t n = pose.rotation.size();
  for (const Vec3Channel& ch : anim.translations)
    if (ch.node >= 0 && std::size_t(ch.node) < n)
      pose.translation[ch.node] = glm::dvec3(sample(ch.track, t));
  for (const Vec3Channel& ch : anim.scales)
    if (ch.node >= 0 && std::size_t(ch.node) < n)
      pose.scale[ch.node] = glm::dvec3(sample(ch.track, t));
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    const int node = anim.rotations[i].node;
    if (node < 0 || std::size_t(node) >= n) continue;
    const RotationTrack* track =
        i < rotations.size() && rotations[i] ? rotations[i] : &anim.rotations[i].track;
    pose.rotation[node] = glm::dquat(sample(*track, t, blend));
  }
}

void world_matrices(const Skeleton& skeleton, const Pose& pose, std::vector<glm::dmat4>& world,
                    bool normalize_rotations) {
  detail::world_matrices(skeleton, pose, world, normalize_rotations, {});
}

void detail::world_matrices(const Skeleton& skeleton, const Pose& pose,
                            std::vector<glm::dmat4>& world, bool normalize_rotations,
                            std::span<const char> active) {
  world.resize(skeleton.parent.size());
  for (int j : skeleton.order) {
    if (!active.empty() && !active[static_cast<std::size_t>(j)]) continue;
    glm::dmat4 local;
    if (skeleton.has_matrix[j]) {
      local = skeleton.matrix[j];
    } else {
      // T * R * S without building three matrices: rotation columns scaled, translation last.
      // mat3_cast applies the unit-quaternion formula as it stands (1 - 2(y^2 + z^2), ...), which
      // for a raw q is I + |q|^2 (R - I): three.js's compose does the same.
      const glm::dquat q =
          normalize_rotations ? glm::normalize(pose.rotation[j]) : pose.rotation[j];
      const glm::dmat3 r = glm::mat3_cast(q);
      const glm::dvec3& s = pose.scale[j];
      local = glm::dmat4(glm::dvec4(r[0] * s.x, 0.0), glm::dvec4(r[1] * s.y, 0.0),
                         glm::dvec4(r[2] * s.z, 0.0), glm::dvec4(pose.translation[j], 1.0));
    }
    const int p = skeleton.parent[j];
    world[j] = p < 0 ? local : affine_product(world[p], local);
  }
}

}  // namespace rotclean
