// The compression stage of `clean` (private to the library): one animation's cleaned rotation
// tracks reduced and quantized within the hierarchy-aware object-space budget.
//
// Promise: for every LINEAR and STEP track (CUBICSPLINE tracks are left as cleaned) it picks the
// keys and the storage that cost the fewest bytes such that, after the whole chain is composed,
// every node's virtual vertices stay within their bound of the source for the player asked. The
// budget starts from the guaranteed split (budget.hpp), is loosened by full-pose checks
// (refine_budget), and the final check is always the full pose: where it still exceeds a bound
// (e.g. because resampling alone errs more), the ancestors are tightened and the tracks
// compressed again; what remains over is reported, never hidden.
#pragma once
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "measure_subset.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/document.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean::detail {

struct TrackOutcome {
  // What a player reads where it is not the written track (meshopt's decoded keys).
  std::optional<RotationTrack> played;
  bool constant = false;
  bool dropped = false;
  double tolerance_rad = 0.0;  // the local tolerance it was given (0: not compressed)
};

struct AnimationOutcome {
  std::vector<TrackOutcome> tracks;  // one per anim.rotations
  double budget_scale = 1.0;
  int evaluations = 0;
  std::vector<NodeError> errors;  // the final check of the written tracks (the report's)
};

// A track's keys exactly as the source stores them (decoded normalized integers, signs made
// continuous), usable when the cleaned track has the same keys: keeping them costs no error and
// no bytes, so a cleaned file cleaned again stays as it is unless something strictly smaller
// fits the budget.
struct StoredTrack {
  RotationTrack track;
  Encoding encoding = Encoding::Float;
  bool usable = false;  // integer storage, same key times as the cleaned track
  // The track carries rotclean's mark for this very budget (RotationChannel::compressed_at):
  // it is kept as stored, taking no share of the budget.
  bool keep = false;
};

// The uniform grid rate of the final check: 1 kHz whatever the clip's length (the dense grid of
// every key and 4 points between applies too).
double final_grid_hz(const Animation& anim);

// The mark compressed tracks carry: every option that decides their keys and storage.
std::string budget_key(const CleanOptions& options);

// Compresses anim.rotations in place (their tracks, encodings, meshopt bits and remove flags)
// against `cleaned` (the tracks as cleaned, one per anim.rotations) and `reference` (the source
// as a player plays it, for the full-pose checks; an entry may point into `cleaned` where the two
// play the same). anim.rotations' tracks are not read, only written at the end. node_error_mm:
// per-node bounds resolved from --joint-error.
AnimationOutcome compress_animation(const Skeleton& skeleton, Animation& anim,
                                    std::span<const RotationTrack> cleaned,
                                    std::span<const RotationTrack* const> reference,
                                    std::span<const StoredTrack> stored,
                                    const std::vector<std::pair<int, double>>& node_error_mm,
                                    const CleanOptions& options);

// The per-node bound (mm) every node's vertices must hold: max_error_mm, or its override.
std::vector<double> node_bounds_mm(std::size_t nodes, double max_error_mm,
                                   const std::vector<std::pair<int, double>>& node_error_mm);

// Measures `candidate` against `reference` for the player(s) asked, per node the worst of them:
// Slerp is three.js (keys as decoded, never renormalized) and slerp players that renormalize,
// Nlerp players that nlerp and renormalize, Both all three. `nodes`: only the nodes marked
// (empty: all), see measure_subset.hpp.
std::vector<NodeError> measure_for_player(const Skeleton& skeleton, const Animation& anim,
                                          std::span<const RotationTrack* const> reference,
                                          std::span<const RotationTrack* const> candidate,
                                          MeasureOptions options, Player player,
                                          std::span<const char> nodes = {});
std::vector<NodeError> measure_for_player(const Skeleton& skeleton, const Animation& anim,
                                          std::span<const RotationTrack* const> reference,
                                          std::span<const PlayedTrack> candidate,
                                          MeasureOptions options, Player player,
                                          std::span<const char> nodes = {});

}  // namespace rotclean::detail
