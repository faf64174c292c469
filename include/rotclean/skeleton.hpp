// Forward kinematics through a glTF node hierarchy, in double precision. A Pose holds every
// node's local rotation, translation and scale (rest values unless a track overrides them);
// `world` composes them parent before child into model-space matrices (scene units, metres).
#pragma once
#include <glm/ext/matrix_double4x4.hpp>
#include <glm/ext/quaternion_double.hpp>
#include <glm/ext/vector_double3.hpp>
#include <span>
#include <vector>

#include "rotclean/document.hpp"

namespace rotclean {

struct Skeleton {
  std::vector<int> parent;         // -1 for roots
  std::vector<int> order;          // every node, parents before their children
  std::vector<bool> has_matrix;    // node uses a fixed local matrix
  std::vector<glm::dmat4> matrix;  // that matrix (identity otherwise)
  std::vector<glm::dquat> rest_rotation;
  std::vector<glm::dvec3> rest_translation;
  std::vector<glm::dvec3> rest_scale;
};

Skeleton make_skeleton(const Document& doc);

struct Pose {
  std::vector<glm::dquat> rotation;
  std::vector<glm::dvec3> translation;
  std::vector<glm::dvec3> scale;
};

// The rest pose (every node at its rest TRS).
Pose rest_pose(const Skeleton& skeleton);

// The pose of `anim` at time t: rest values overridden by the animation's translation and scale
// tracks, and by the rotation tracks given (one per entry of anim.rotations, so a caller can
// pass the source or the rewritten tracks), each blended with `blend` when LINEAR. A null (or
// missing) entry plays anim.rotations[i].track. Reuses `pose`'s storage (no allocation once sized).
void pose_at(const Skeleton& skeleton, const Animation& anim,
             std::span<const RotationTrack* const> rotations, float t, Blend blend, Pose& pose);

// Model-space matrices of every node for `pose`. With normalize_rotations (the spec's unit
// rotations), each rotation is normalized first; without, a rotation q becomes the matrix
// I + |q|^2 (R - I), exactly as a player that applies decoded keys as they are (three.js's
// compose) builds it (see playback.hpp).
void world_matrices(const Skeleton& skeleton, const Pose& pose, std::vector<glm::dmat4>& world,
                    bool normalize_rotations = true);

}  // namespace rotclean
