// Measuring some nodes of a pose only (private to the library): the compression stage measures
// the full pose after every change of its tolerances, but a node's errors depend only on the
// tracks of its own chain (itself and its ancestors), so nodes whose chains did not change keep
// their earlier errors and only the others are measured again.
//
// Promise: a node measured here gets exactly the errors measure_worst() gives it (same grid,
// same blocks, same order); the others get zero errors. Forward kinematics runs for the nodes
// asked and their ancestors only.
#pragma once
#include <glm/mat4x4.hpp>
#include <span>
#include <vector>

#include "packed_keys.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean::detail {

// world_matrices() for the nodes marked in `active` (every node when empty); `active` must hold
// every ancestor of a marked node. Entries of the others are left as they are.
void world_matrices(const Skeleton& skeleton, const Pose& pose, std::vector<glm::dmat4>& world,
                    bool normalize_rotations, std::span<const char> active);

// A candidate's track as the metric plays it: the track's own keys, or (packed) its times and
// interpolation with the keys decoded from `packed` where they are read. A null track: the
// reference's.
struct PlayedTrack {
  const RotationTrack* track = nullptr;
  const PackedKeys* packed = nullptr;
};

// Tracks played as they are (no packed keys).
inline std::vector<PlayedTrack> played_tracks(std::span<const RotationTrack* const> tracks) {
  std::vector<PlayedTrack> played;
  played.reserve(tracks.size());
  for (const RotationTrack* t : tracks) played.push_back({t, nullptr});
  return played;
}

// dense_grid() for played tracks (the grid reads their times only).
std::vector<float> dense_grid(const Animation& anim,
                              std::span<const RotationTrack* const> reference,
                              std::span<const PlayedTrack> candidate,
                              const MeasureOptions& options);

// measure_worst() for the nodes marked in `nodes` (every node when empty).
std::vector<NodeError> measure_worst(const Skeleton& skeleton, const Animation& anim,
                                     std::span<const RotationTrack* const> reference,
                                     std::span<const RotationTrack* const> candidate,
                                     const MeasureOptions& options,
                                     std::span<const CandidatePlay> plays,
                                     std::span<const char> nodes);
std::vector<NodeError> measure_worst(const Skeleton& skeleton, const Animation& anim,
                                     std::span<const RotationTrack* const> reference,
                                     std::span<const PlayedTrack> candidate,
                                     const MeasureOptions& options,
                                     std::span<const CandidatePlay> plays,
                                     std::span<const char> nodes);

}  // namespace rotclean::detail
