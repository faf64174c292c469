// Tracks that share their source's time input (see clean_tracks.hpp): where a reduced track
// stores more than its every key would beside an input the group stores anyway, it keeps every
// key. On dense capture that is nearly every track at every tolerance the budget tries, so
// run() first compresses such a track only as far as it could still beat its every-key
// candidate (compress_track's byte limits), and reduction that provably cannot is never
// searched. The outcome is the same as compressing every track in full and then comparing.
#include <algorithm>
#include <limits>
#include <map>

#include "clean_tracks.hpp"
#include "content_set.hpp"
#include "rotclean/quantize.hpp"

namespace rotclean::detail {

namespace {

// The values bytes of an every-key candidate of n keys (its times being the shared input).
std::size_t values_bytes(std::size_t n, Encoding e) { return encoded_bytes(n, e) - 4 * n; }

}  // namespace

bool Compressor::limits_apply(std::size_t i) const {
  return options.quantize == QuantizeMode::Auto && options.reduce && !options.drop_rest &&
         !options.shared_times && !options.write.meshopt && i < cleaned.size() &&
         cleaned[i].interpolation == Interpolation::Linear &&
         !(i < stored.size() && stored[i].usable);
}

std::optional<Candidate> Compressor::compress_within(std::size_t i, double tol,
                                                     std::size_t max_bytes,
                                                     std::size_t& at_least) const {
  at_least = 0;
  if (max_bytes == 0) return compress_one(i, tol);
  LinearLimits limits;
  limits.max_bytes.fill(max_bytes);
  Candidate c = compress_one(i, tol, &limits);
  if (limits.outcome == LimitOutcome::Over) {
    at_least = limits.at_least;
    return std::nullopt;
  }
  return c;
}

Candidate Compressor::every_key_candidate(std::size_t i, double tol) const {
  CleanOptions every_key = options;
  every_key.reduce = false;
  Candidate full =
      compress_linear(cleaned[i], tol, false, every_key, i < memos.size() ? &memos[i] : nullptr);
  full.tolerance_rad = tol;
  prefer_stored(i, full);
  share_every_key(i, full);
  return full;
}

// The written track one copy for all: while a candidate holds track i's every-key keys in an
// encoding, a later one of that encoding shares them when its keys are the same (they are: the
// codes of a fixed key set do not depend on the tolerance; compared anyway, so nothing rests on
// it). Once no candidate holds them, they are freed. They are held packed where the memo's
// search over the track's own keys gives them (packed_keys.hpp): every track's are held at once.
void Compressor::share_every_key(std::size_t i, Candidate& full) const {
  if (full.decoded || full.meshopt_bits != 0 || i >= cleaned.size()) return;
  const std::lock_guard<std::mutex> lock(every_key_mutex);
  if (every_key_written.size() != cleaned.size()) every_key_written.resize(cleaned.size());
  EveryKey& slot = every_key_written[i][static_cast<std::size_t>(full.encoding)];
  std::shared_ptr<RotationTrack> kept = slot.track.lock();
  std::shared_ptr<const PackedKeys> packed = slot.packed.lock();
  const RotationTrack& w = *full.write;
  if (!kept) {
    packed = pack_every_key(i, full);
    kept = std::make_shared<RotationTrack>(full.write.take());
    if (packed) kept->values = std::vector<glm::quat>();  // freed: a move, not a clear
    slot = {kept, packed};
  } else {
    const bool same_keys =
        packed ? packed_equals(*packed, w.values) : same_bytes(kept->values, w.values);
    if (!(same_keys && kept->interpolation == w.interpolation && same_bytes(kept->times, w.times) &&
          same_bytes(kept->in_tangents, w.in_tangents) &&
          same_bytes(kept->out_tangents, w.out_tangents)))
      return;
  }
  full.write.share(kept, packed);
}

// Track i's every-key candidate packed: when the memo's search over the track's every key
// holds its codes and they decode to the candidate's keys.
std::shared_ptr<const PackedKeys> Compressor::pack_every_key(std::size_t i,
                                                             const Candidate& full) const {
  using Keys = CompressMemo::Search::Keys;
  if (i >= memos.size() || full.encoding == Encoding::Float || full.write.packed()) return nullptr;
  const RotationTrack& w = *full.write;
  if (w.interpolation != Interpolation::Linear) return nullptr;
  for (bool plain : {true, false}) {
    const CompressMemo::Search& s = memos[i].search(full.encoding, plain);
    if (!s.done || s.searched == Keys::Other) continue;
    std::optional<PackedKeys> p =
        packed_keys(s.codes, cleaned[i].values, s.searched == Keys::Unit, full.encoding, w.values);
    if (p) return std::make_shared<const PackedKeys>(std::move(*p));
  }
  return nullptr;
}

namespace {

// A group: LINEAR tracks with the same source times, more than two (share_source_times').
bool in_group(const Candidate& c, const RotationTrack& src) {
  return c.tolerance_rad > 0.0 && !c.dropped && src.interpolation == Interpolation::Linear &&
         src.times.size() > 2;
}

}  // namespace

bool Compressor::compress_sharing(std::size_t i, double tol, Shared& prepared,
                                  Candidate& out) const {
  const std::size_t n = cleaned[i].times.size();
  if (!limits_apply(i) || !(tol > 0.0) || n <= 2) return false;
  Candidate full = every_key_candidate(i, tol);
  if (full.write->times.size() != n) return false;
  // share_source_times keeps a reduced candidate in encoding e when it stores no more than the
  // larger of every key's values in e and the full candidate's values: limits per encoding.
  LinearLimits limits;
  for (Encoding e : {Encoding::Float, Encoding::Int16, Encoding::Int8})
    limits.max_bytes[static_cast<std::size_t>(e)] =
        std::max(values_bytes(n, e), values_bytes(n, full.encoding));
  Candidate c = compress_one(i, tol, &limits);
  if (limits.outcome == LimitOutcome::Over) {
    prepared.over[i] = limits.at_least;
    out = std::move(full);  // stands in until share_source_times decides
    return true;
  }
  out = std::move(c);
  return true;
}

namespace {

// One group of share_source_times: its members' every-key candidates and what switching to
// them gains, counting the group's input once.
struct Group {
  const Compressor& comp;
  std::vector<Candidate>& out;
  std::size_t n = 0;  // source keys, the shared input's times
  bool paid = false;  // some member keeps every key: the input is stored anyway
  std::size_t gain = 0;
  std::vector<std::pair<std::size_t, Candidate>> switches = {};
  std::optional<Candidate> computed = std::nullopt;

  Candidate& full_of(std::size_t i) {
    computed = comp.every_key_candidate(i, out[i].tolerance_rad);
    return *computed;
  }

  void consider(std::size_t i) {
    const std::size_t k = out[i].write->times.size();
    const std::size_t own_values = values_bytes(n, out[i].encoding);
    if (k == n) {
      paid = true;
      // Where limits apply, a track that keeps every key takes its every-key candidate (the
      // same keys, made unit as the source's were): the one run() stands in with for a track
      // over its limits, which may be such a track. The group's input is paid now, so the
      // group switches: taken at once, not held beside the track's own (a long clip's keys).
      if (!comp.limits_apply(i)) return;
      Candidate& full = full_of(i);
      if (full.write->times.size() == n && values_bytes(n, full.encoding) <= own_values)
        out[i] = std::move(full);
      return;
    }
    const std::size_t reduced = encoded_bytes(k, out[i].encoding);  // values + own times
    if (reduced <= own_values) return;
    Candidate& full = full_of(i);
    const std::size_t values = values_bytes(n, full.encoding);
    if (full.write->times.size() != n || values >= reduced) return;
    gain += reduced - values;
    switches.emplace_back(i, std::move(full));
  }
};

}  // namespace

// Reduced keys carry their own time input (4 bytes a key), while tracks that keep their
// source keys share one input (the writer stores identical inputs once). Per group of tracks
// with the same source times, keep a track's every key (quantized the same way) where that
// is smaller, counting the group's shared input once.
//
// A track run() found over its limits (prepared->over) has a candidate that is either every
// key (then the group's input is paid) or one that would switch; so when the group's input is
// paid, or the gains known plus those bounds already exceed it, the group switches and such a
// track takes its every-key candidate, whatever its own. Otherwise its own candidate is needed,
// and computed here.
void Compressor::share_source_times(std::vector<Candidate>& out, const Shared* prepared) const {
  std::map<std::vector<float>, std::vector<std::size_t>> groups;
  for (std::size_t i = 0; i < cleaned.size(); ++i)
    if (in_group(out[i], cleaned[i])) groups[cleaned[i].times].push_back(i);
  for (const auto& [times, members] : groups) {
    Group g{.comp = *this, .out = out, .n = times.size()};
    std::vector<std::size_t> unknown;
    std::size_t over_gain = 0;
    for (std::size_t i : members) {
      if (!prepared || prepared->over[i] == 0) {
        g.consider(i);
        continue;
      }
      unknown.push_back(i);
      const std::size_t values = values_bytes(g.n, out[i].encoding);  // its stand-in's
      over_gain += prepared->over[i] > values ? prepared->over[i] - values : 0;
    }
    const std::size_t shared_input = 4 * g.n;
    // Where the group switches whatever those candidates are (see above), they stay the
    // every-key candidates that stand in for them.
    const bool settled = !unknown.empty() && (g.paid || g.gain + over_gain > shared_input);
    if (!settled) {
      for (std::size_t i : unknown) {
        out[i] = compress_one(i, out[i].tolerance_rad);
        g.consider(i);
      }
      if (!g.paid && g.gain <= shared_input) continue;
    }
    for (auto& [i, c] : g.switches) out[i] = std::move(c);
  }
}

}  // namespace rotclean::detail
