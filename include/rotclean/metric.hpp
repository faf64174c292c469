// The error metric used everywhere (clean, diff, tests). Local: the angle between two rotations in
// degrees. Object space: each node carries virtual vertices at the shell distance along its local
// axes (+-x, +-y, +-z), placed so that the distance holds in model space whatever the node's
// accumulated scale; the error is the largest displacement of those points in model space after
// forward kinematics through the whole hierarchy, in millimetres (scene units taken as metres).
// Errors are measured on a dense time grid: every key of both versions plus `subdivisions`
// points between consecutive grid times (and a uniform grid at `grid_hz` when > 0).
#pragma once
#include <span>
#include <vector>

#include "rotclean/skeleton.hpp"

namespace rotclean {

struct MeasureOptions {
  double shell_mm = 30.0;  // virtual vertex distance from the joint, model space (30 mm)
  int subdivisions = 4;    // extra points between consecutive grid times
  double grid_hz = 0.0;    // also sample on a uniform grid at this rate (0 = off)
  Blend reference_blend = Blend::Slerp;  // how LINEAR reference keys are played
  Blend candidate_blend = Blend::Slerp;  // how LINEAR candidate keys are played
  // Play the candidate's keys as decoded, never renormalized, as three.js does (playback.hpp):
  // a key's length error then moves the node's subtree and counts in the error. Otherwise the
  // candidate is normalized like the reference (players that renormalize). The reference is
  // played normalized (the source as the spec means it) unless reference_as_decoded, which plays
  // it as decoded too (diff of two files: what a player shows of each), rest rotations included.
  bool candidate_as_decoded = false;
  bool reference_as_decoded = false;
};

struct NodeError {
  double max_angle_deg = 0.0;  // local rotation angle (nodes with a rotation channel)
  double mean_angle_deg = 0.0;
  double max_object_mm = 0.0;  // virtual vertex displacement in model space
  float worst_time = 0.0f;     // time of max_object_mm (or of max_angle_deg if no object error)
};

// Compares two versions of `anim`'s rotation tracks (one entry per anim.rotations, in order; a
// null entry means "same as the reference") under the same translations and scales. Returns one
// NodeError per node of the skeleton.
std::vector<NodeError> measure(const Skeleton& skeleton, const Animation& anim,
                               std::span<const RotationTrack* const> reference,
                               std::span<const RotationTrack* const> candidate,
                               const MeasureOptions& options = {});

// The dense grid `measure` uses for the given tracks over [anim.start, anim.end].
std::vector<float> dense_grid(const Animation& anim,
                              std::span<const RotationTrack* const> reference,
                              std::span<const RotationTrack* const> candidate,
                              const MeasureOptions& options);

}  // namespace rotclean
