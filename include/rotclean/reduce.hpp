// Keyframe reduction of a LINEAR rotation track with a guaranteed error.
//
// Promise: `reduce` keeps the fewest keys (a subset of the source keys, plus rare inserted
// midpoints, see below) such that the kept keys, played as glTF LINEAR (short-arc slerp, nlerp,
// or both, per `Player`), stay within the tolerance of the source curve at every point of a
// dense grid: every source key and `subdivisions` points between consecutive source keys. The
// source curve is the source keys played as glTF plays them (short-arc slerp).
//
// Optimal, not greedy: segment i->j is "admissible" when its playback stays within tolerance on
// the grid points of [t_i, t_j]; the result is a shortest path from the first to the last key
// over admissible segments (breadth-first search, so the fewest keys). Cost stays near linear on
// real clips because
//  - each key is tested as the end of a segment only until it is first reached (BFS: a key
//    reached in layer d cannot be improved by a later layer), and
//  - extending a segment from key i stops as soon as no later end key can be admissible. That is
//    decided by necessary conditions that only grow stricter as the segment grows: in the log map
//    at q_i, playback of i->j runs along one great circle through q_i, so its direction must lie
//    in the cone of directions that passes within tolerance of every source point seen so far
//    (exact spherical trigonometry: sin d = sin(rho) sin(beta)); for slerp it also runs at one
//    angular velocity, which must lie in the ball around p/tau of every point seen (radius
//    widened by the log map's stretch rho/sin(rho)). Both sets are kept as bounding boxes; an
//    empty box proves no longer segment works. Inflated by a safety margin, never tightened.
//
// Direction: near 180 degrees apart, the sign of the dot product alone decides which way a
// short-arc player turns, and float rounding or quantization can flip it. No kept segment spans
// keys whose |dot| is below `min_dot` (default 0.05, about 174 degrees), and a source pair that
// is itself that far apart gets its midpoint (on the source curve) inserted. Output keys are
// sign-continuous (every consecutive dot >= min_dot), so the direction is explicit.
//
// Constant tracks: when one value is within tolerance of the whole curve, the result is that one
// key (two, at the first and last time, with `keep_duration`).
//
// Inputs are plain spans: times (float seconds, strictly increasing) and unit quaternions of a
// LINEAR track (any signs; each source pair is played short-arc as a glTF player would).
#pragma once
#include <cstddef>
#include <functional>
#include <glm/ext/quaternion_double.hpp>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <span>
#include <vector>

#include "rotclean/track.hpp"

namespace rotclean {

// Model-space displacement of a point at distance `lever` from a joint when the joint's rotation
// is off by `angle_rad`: 2 lever sin(angle / 2). And its inverse (clamped to pi when the distance
// exceeds the chord 2 lever).
double displacement_for_angle(double angle_rad, double lever);
double angle_for_displacement(double displacement, double lever);

// An extra admissibility test per grid point, for callers that bound something other than the
// local angle (e.g. the hierarchy-aware object-space error). Returns a normalized error:
// admissible when <= 1. `played` is what the player produces at float time t, `source` the
// source curve there. It adds to the angle tolerance (both must hold); the angle tolerance still
// drives the pruning, so set it to the loosest angle the check could ever accept.
using PointCheck =
    std::function<double(float t, const glm::dquat& source, const glm::dquat& played)>;

struct ReduceOptions {
  double tolerance_rad = 1e-3;       // max local angle between playback and source (radians)
  Player player = Player::Slerp;     // playback the bound must hold for
  int subdivisions = 4;              // grid points between consecutive source keys
  double min_dot = 0.05;             // kept pairs' |dot| at least this (about 174 degrees)
  std::size_t max_segment_keys = 0;  // longest segment in source keys (0 = unlimited)
  bool detect_constant = true;       // collapse a track within tolerance of one value
  bool keep_duration = false;        // a constant track keeps its first and last time
  PointCheck check;                  // optional extra per-point test (see PointCheck)
  bool measure = true;               // fill ReduceResult::max_angle_rad (a dense-grid pass)
  // Give up (ReduceResult::gave_up) once the fewest keys within tolerance are known to be more
  // than this; 0: no limit. For a caller that only wants a result smaller than one it has.
  std::size_t max_keys = 0;
};

struct ReduceResult {
  std::vector<float> times;
  std::vector<glm::quat> values;  // unit, sign-continuous
  // Index of each output key in the source, or npos for an inserted midpoint or the constant
  // value.
  std::vector<std::size_t> source_index;
  static constexpr std::size_t npos = std::numeric_limits<std::size_t>::max();
  bool constant = false;            // collapsed to one value
  std::size_t inserted = 0;         // midpoints inserted for near-180-degree source pairs
  double max_angle_rad = 0.0;       // measured on the dense grid, for the player(s) asked
                                    // (0 unless ReduceOptions::measure)
  std::size_t segments_tested = 0;  // admissibility tests run (cost, for benchmarks)
  bool gave_up = false;  // more than ReduceOptions::max_keys keys needed; nothing else is set
  std::size_t fewest_keys = 0;  // when gave_up: the keys needed are at least this (> max_keys)
};

ReduceResult reduce(std::span<const float> times, std::span<const glm::quat> values,
                    const ReduceOptions& options);

// The times and values reduce() returns when it keeps every key of a track that needs no
// half-turn midpoints: each key made unit in double, then float, signs continuous. Nothing is
// measured. (compress_track's memo rebuilds that result instead of storing it.)
ReduceResult keep_every_key(std::span<const float> times, std::span<const glm::quat> values);

// --shared-times: one set of key times for several tracks (one input accessor), the fewest
// such that every track, played at those times, stays within its own tolerance (a segment is
// admissible when it is admissible for every track; same search, pruning and half-turn rule).
// All tracks are sampled at the same `times`. Constant tracks are not collapsed and
// options.check is not used (both are per track); tolerance_rad has one entry per track.
struct SharedReduceResult {
  std::vector<float> times;
  std::vector<std::vector<glm::quat>> values;  // per track, unit, sign-continuous
  std::vector<std::size_t> source_index;       // per kept time (npos for inserted midpoints)
  std::size_t inserted = 0;
  std::vector<double> max_angle_rad;  // per track, measured on the dense grid
  std::size_t segments_tested = 0;
};

SharedReduceResult reduce_shared(std::span<const float> times,
                                 std::span<const std::span<const glm::quat>> tracks,
                                 std::span<const double> tolerance_rad,
                                 const ReduceOptions& options);

// The largest angle (radians) between `candidate` played as `player` and `source` played as
// glTF LINEAR (short-arc slerp), on the grid of every key of both plus `subdivisions` points
// between consecutive grid times. Candidate values need not be unit (they are normalized as a
// player would, e.g. decoded normalized integers). Both tracks are clamped outside their times.
double max_angle_error(std::span<const float> source_times,
                       std::span<const glm::quat> source_values,
                       std::span<const float> candidate_times,
                       std::span<const glm::quat> candidate_values, Player player,
                       int subdivisions = 4);

}  // namespace rotclean
