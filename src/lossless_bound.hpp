// The errors of a lossless clean, bounded without sampling (private to the library).
//
// When every written rotation track is the reference's own (the source's keys and times, changed
// only by signs and float rounding), a player that renormalizes shows exactly the reference. The
// one player that does not, three.js, plays the float keys as decoded: a key of length^2 1 + e
// scales its node's subtree by e, and its slerp weights come from the raw dot product. The bound
// below covers that play at every time of the animation, not only on a grid; README "Lossless
// cleans: a proven bound" gives the proof, and the tests hold it against a 10 kHz grid.
//
// Promise: for tracks t and MeasureOptions{shell_mm}, every error measure() reports with
// reference = candidate = t, the reference played normalized with slerp and the candidate as
// decoded (CandidatePlay{Blend::Slerp, true}), is at most the one returned here, at any grid.
// nullopt where the proof does not reach (a channel on a matrix node, two channels on one
// target, CUBICSPLINE scales, a scale that reaches zero or changes sign, a LINEAR rotation
// segment within 1e-9 of a half turn, keys off unit length by a quarter, values not finite):
// the caller measures instead.
#pragma once
#include <optional>
#include <span>
#include <vector>

#include "rotclean/metric.hpp"

namespace rotclean::detail {

// Per node, upper bounds of max_object_mm and max_angle_deg (mean_angle_deg holds the angle
// bound too: no mean exceeds its maximum; worst_time is 0). `jobs` threads over the tracks.
std::optional<std::vector<NodeError>> bound_decoded_play(
    const Skeleton& skeleton, const Animation& anim, std::span<const RotationTrack* const> tracks,
    double shell_mm, int jobs = 1);

// One LINEAR segment's bounds, its keys included (exposed for the tests): keys a, b as stored.
struct SegmentBound {
  double matrix =
      0.0;  // sup over the segment of |C - R|, C three's local matrix, R the reference's
  double length = 0.0;  // sup of ||c|^2 - 1|, c the quaternion three plays
  double angle = 0.0;   // sup of the rotation angle between c and the reference, radians
};
std::optional<SegmentBound> segment_bound(const glm::quat& a, const glm::quat& b);

}  // namespace rotclean::detail
