// Per-track compression for the compression stage (private to the library): what one rotation
// track becomes within a local angle tolerance (reduction, STEP merging, quantization, meshopt
// filter, the source's own storage, --drop-rest), and a Compressor that does it for every track
// of an animation (in parallel) and measures the full pose of the result.
#pragma once
#include <array>
#include <memory>
#include <mutex>
#include <optional>
#include <span>
#include <vector>

#include "clean_compress.hpp"
#include "fingerprint.hpp"
#include "measure_subset.hpp"
#include "packed_keys.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/compress_memo.hpp"
#include "rotclean/metric.hpp"

namespace rotclean::detail {

// A candidate's written track: its own, or one it shares read-only with other candidates (a
// track's every-key candidate is the same at every tolerance that picks its encoding, and the
// passes the refinement holds would otherwise each keep a copy: on a long clip, most of the
// memory). A shared every-key track may also hold its keys packed (packed_keys.hpp): then the
// track holds its times and interpolation and no values, and packed() its keys. Reading never
// copies; edit() and take() copy a shared track first, and decode packed keys.
class WrittenTrack {
 public:
  WrittenTrack() = default;
  WrittenTrack& operator=(RotationTrack t) {
    own_ = std::move(t);
    shared_.reset();
    packed_.reset();
    return *this;
  }
  const RotationTrack& operator*() const { return shared_ ? *shared_ : own_; }
  const RotationTrack* operator->() const { return &**this; }
  const PackedKeys* packed() const { return packed_.get(); }
  std::size_t keys() const { return packed_ ? packed_->size() : (**this).values.size(); }
  RotationTrack& edit() {
    if (shared_ || packed_) *this = copy();
    return own_;
  }
  void share(std::shared_ptr<RotationTrack> t, std::shared_ptr<const PackedKeys> packed = {}) {
    own_ = RotationTrack{};
    shared_ = std::move(t);
    packed_ = std::move(packed);
  }
  // The track, moved out where this holds the only reference (the caller's last use of it).
  RotationTrack take() {
    if (!shared_) return std::move(own_);
    RotationTrack t = packed_ || shared_.use_count() > 1 ? copy() : std::move(*shared_);
    shared_.reset();
    packed_.reset();
    return t;
  }

 private:
  RotationTrack copy() const {
    RotationTrack t = **this;
    if (packed_) t.values = packed_->keys();
    return t;
  }
  RotationTrack own_;
  std::shared_ptr<RotationTrack> shared_;  // never written through while shared
  std::shared_ptr<const PackedKeys> packed_;
};

// One track as the pipeline would store it.
struct Candidate {
  WrittenTrack write;  // what the writer stores (meshopt: the keys it filters)
  // What a player reads when it is not `write` (meshopt's decoded keys); see played().
  std::optional<RotationTrack> decoded;
  Encoding encoding = Encoding::Float;
  int meshopt_bits = 0;
  bool constant = false;
  bool dropped = false;
  double tolerance_rad = 0.0;

  PlayedTrack played() const {
    return decoded ? PlayedTrack{&*decoded, nullptr} : PlayedTrack{&*write, write.packed()};
  }
};

// The angle between two rotations in radians (quat.hpp's angle_deg).
double angle_rad(const glm::quat& a, const glm::quat& b);

// Whether compression may rewrite the track (any interpolation, with keys).
bool compressible(const RotationTrack& t);

// Bytes the candidate's output and time accessors hold (CUBICSPLINE: three quaternions a key).
std::size_t candidate_bytes(const Candidate& c);

// A CUBICSPLINE track within `tol` (clean_cubic.cpp): every key kept, values and tangents in the
// smallest integer encoding whose decoded spline, played as a player plays it, fits; else as it
// is.
Candidate compress_cubic(const RotationTrack& src, double tol, const CleanOptions& o);

// A LINEAR track through compress_track within `tol` (meshopt's filter where allowed). With
// `limits`, compress_track's byte limits (CompressOptions::max_bytes) and what came of them: a
// candidate only when the outcome is Within (else an empty one, and `at_least`).
struct LinearLimits {
  std::array<std::size_t, 3> max_bytes{};
  LimitOutcome outcome = LimitOutcome::Within;
  std::size_t at_least = 0;  // Over: the unlimited candidate stores at least this many bytes
};
Candidate compress_linear(const RotationTrack& src, double tol, bool keep_duration,
                          const CleanOptions& o, CompressMemo* memo,
                          LinearLimits* limits = nullptr);

struct Compressor {
  const Skeleton& skeleton;
  const Animation& anim;
  std::span<const RotationTrack> cleaned;
  std::span<const RotationTrack* const> reference;
  std::span<const StoredTrack> stored;
  const CleanOptions& options;
  // One per track (compress_memo.hpp): compress_one's earlier results at other tolerances.
  // Track i's memo is only touched by the job compressing track i.
  std::span<CompressMemo> memos;
  // The measurements made so far, per node: a node's errors depend only on the grid and on the
  // played tracks of its chain (itself and its ancestors), so they are kept by a 128-bit
  // fingerprint of those, and a measurement after a change measures again only the nodes whose
  // chains changed (refinement often changes a few tracks, or none). Null: no reuse.
  struct MeasureMemo {
    std::vector<std::vector<std::pair<Fingerprint, NodeError>>> nodes;
  };
  MeasureMemo* measured = nullptr;
  // Per track and encoding, the every-key candidate's written track, shared by the candidates
  // of every pass that holds it (every_key_candidate). Guarded: tracks run on several jobs.
  struct EveryKey {
    std::weak_ptr<RotationTrack> track;
    std::weak_ptr<const PackedKeys> packed;
  };
  mutable std::vector<std::array<EveryKey, 3>> every_key_written = {};
  mutable std::mutex every_key_mutex = {};

  // The source's own storage, when it is no larger than `c` (ties keep the source).
  void prefer_stored(std::size_t i, Candidate& c) const;

  // One track compressed within `tol` (its node's tolerance), as the pipeline stores it. With
  // `limits`, where they apply (limits_apply), compress_linear's: the candidate is of use only
  // when `limits->outcome` is Within.
  Candidate compress_one(std::size_t i, double tol, LinearLimits* limits = nullptr) const;
  // Track i with every key (LINEAR, quantized within `tol`), as share_source_times compares it.
  Candidate every_key_candidate(std::size_t i, double tol) const;
  void share_every_key(std::size_t i, Candidate& full) const;  // see every_key_written
  std::shared_ptr<const PackedKeys> pack_every_key(std::size_t i, const Candidate& full) const;
  // Whether LINEAR track i, collapsed to a constant, keeps a last key: it starts or ends the
  // clip, whose duration a player takes from its inputs.
  bool keeps_duration(std::size_t i) const;

  // Byte limits (clean_share.cpp). They apply to a LINEAR track of a reducing Auto clean with
  // no stored keys to prefer, no meshopt filter and no --drop-rest: there compress_one is
  // compress_linear and nothing else changes its bytes. compress_within is compress_one
  // wanted only if it stores at most max_bytes (the same for every encoding): nullopt when it
  // is over (`at_least`: a lower bound on its bytes), else compress_one's result.
  bool limits_apply(std::size_t i) const;
  std::optional<Candidate> compress_within(std::size_t i, double tol, std::size_t max_bytes,
                                           std::size_t& at_least) const;

  // What run() prepares for share_source_times: for a track of a group with one source time
  // input whose own candidate is known to lose to its every-key candidate (so it was not
  // computed, and the every-key one stands in for it), a lower bound on its bytes (else 0).
  struct Shared {
    std::vector<std::size_t> over;
  };
  // Compresses track i into `out` against its group's input (false: limits do not apply, the
  // caller compresses it as usual).
  bool compress_sharing(std::size_t i, double tol, Shared& prepared, Candidate& out) const;

  // LINEAR track i with every key in 16-bit codes whatever its tolerance (the memo's every-key
  // search), and the angle those codes err by as a player plays them (length error included);
  // nullopt where no code fits some key, and in a reducing clean where two consecutive keys
  // turn past reduce.hpp's min_dot (the track's every-key set holds midpoints there). Only the
  // full pose can say whether it may be written.
  std::optional<std::pair<Candidate, double>> every_key_int16(std::size_t i) const;

  std::vector<Candidate> run(std::span<const NodeTolerance> tols) const;

  // What every set of tracks goes through once its tracks are compressed (run() does it; so
  // must any caller that replaces a track of run()'s result): tracks that keep nearly every key
  // share the source's time input where that is smaller (`share`: not after run_shared, whose
  // tracks share one input already), constant tracks keep one key, --drop-rest keeps the
  // duration and a channel.
  void finish(std::vector<Candidate>& out, bool share, const Shared* prepared = nullptr) const;

  // Reduced keys carry their own time input (4 bytes a key), while tracks that keep their
  // source keys share one input (the writer stores identical inputs once). Per group of tracks
  // with the same source times, keep a track's every key (quantized the same way) where that
  // is smaller, counting the group's shared input once. `prepared`: run()'s work for it.
  void share_source_times(std::vector<Candidate>& out, const Shared* prepared = nullptr) const;

  // A constant track's second key, where another channel keeps the animation's duration.
  void one_key_constants(std::vector<Candidate>& out) const;

  // --shared-times: every LINEAR track played at the union of their key times (exact for a
  // slerp track: its keys' arcs are subdivided, not changed), reduced to one common set.
  void run_shared(const std::vector<std::size_t>& idx, std::span<const NodeTolerance> tols,
                  std::vector<Candidate>& out) const;

  // The full pose of `cands` against the source. The final check (grid_hz > 0) also measures
  // local angles: its errors are the report's.
  std::vector<NodeError> measure(const std::vector<Candidate>& cands, double grid_hz) const;
  void pointers(const std::vector<Candidate>& cands, std::vector<const RotationTrack*>& ref,
                std::vector<PlayedTrack>& cand) const;
  MeasureOptions measure_options(double grid_hz) const;
  std::vector<Fingerprint> chain_fingerprints(const std::vector<Candidate>& cands,
                                              double grid_hz) const;
  // Without the memo; `nodes`: only the nodes marked (empty: all; see measure_subset.hpp).
  std::vector<NodeError> measure_fresh(const std::vector<Candidate>& cands, double grid_hz,
                                       std::span<const char> nodes = {}) const;
};

}  // namespace rotclean::detail
