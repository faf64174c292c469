// compress_track (quantize.hpp): per encoding, optimal reduction within what the encoding's
// worst case leaves of the budget, then the code search; the smallest output that fits wins.
// With a memo (compress_memo.hpp) it skips the reductions and searches whose result an earlier
// call already fixed.
#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <limits>
#include <optional>

#include "fingerprint.hpp"
#include "quantize_search.hpp"
#include "reduce_math.hpp"
#include "rotclean/compress_memo.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quantize.hpp"
#include "source_curve.hpp"

namespace rotclean {
namespace {

const detail::SourceCurve& source_curve(std::span<const float> times,
                                        std::span<const glm::quat> values,
                                        const CompressOptions& options,
                                        std::optional<detail::SourceCurve>& scratch);

struct Track {
  std::span<const float> times;
  std::span<const glm::quat> values;
  const CompressOptions& options;
  CompressMemo* memo;  // null: no memo

  // The source curve, built on first use: a call the memo answers whole (every key, searched
  // before) needs none, and on a long clip the memo does not keep it.
  const detail::SourceCurve& curve() const {
    if (!built) built = &source_curve(times, values, options, scratch);
    return *built;
  }

  // What `times`, `values` played as the player measure against the source.
  double played_error(std::span<const float> t, std::span<const glm::quat> v) const {
    return detail::max_angle_error(curve(), times, values, t, v, options.reduce.player);
  }

  mutable std::optional<detail::SourceCurve> scratch = std::nullopt;
  mutable const detail::SourceCurve* built = nullptr;
};

// Every key, sign-continuous (--no-reduce).
ReduceResult every_key(const Track& t) {
  ReduceResult r;
  r.times.assign(t.times.begin(), t.times.end());
  r.values.assign(t.values.begin(), t.values.end());
  for (std::size_t k = 1; k < r.values.size(); ++k)
    if (glm::dot(r.values[k - 1], r.values[k]) < 0.0f) r.values[k] = -r.values[k];
  return r;
}

// Every key stored as Float, played against the source (memoized: it does not depend on the
// tolerance).
double plain_float_error(const Track& t, const ReduceResult& r) {
  if (t.memo && t.memo->plain_float_error >= 0.0) return t.memo->plain_float_error;
  const double e = t.played_error(r.times, r.values);
  if (t.memo) t.memo->plain_float_error = e;
  return e;
}

// Optimal reduction within `tol`; `kept_all` says whether it kept every (augmented) key.
// max_angle_rad is measured when `measure`. Gives up when more than `max_keys` keys (if not 0)
// are needed.
ReduceResult reduced(const Track& t, double tol, bool measure, std::size_t max_keys,
                     bool& kept_all) {
  CompressMemo* m = t.memo;
  kept_all = false;
  if (m && max_keys > 0 && m->keys_needed(tol) > max_keys) {
    ReduceResult r;
    r.gave_up = true;
    r.fewest_keys = m->keys_needed(tol);
    return r;
  }
  if (m && tol <= m->every_key_tol) {
    kept_all = true;
    ReduceResult r = m->every_key_with_midpoints ? *m->every_key_with_midpoints
                                                 : keep_every_key(t.times, t.values);
    r.inserted = m->every_key_inserted;
    if (measure && m->every_key_error < 0.0) m->every_key_error = t.played_error(r.times, r.values);
    r.max_angle_rad = measure ? m->every_key_error : 0.0;
    return r;
  }
  ReduceOptions ro = t.options.reduce;
  ro.tolerance_rad = tol;
  ro.measure = measure;
  ro.max_keys = max_keys;
  ReduceResult r = detail::reduce(t.curve(), t.times, t.values, ro);
  if (m) m->needs.emplace_back(tol, r.gave_up ? r.fewest_keys : r.times.size());
  if (r.gave_up) return r;
  const std::size_t n = std::min(t.times.size(), t.values.size());
  kept_all = !r.constant && r.times.size() == n + r.inserted;
  if (m && kept_all) {
    if (m->every_key_tol < 0.0) {
      m->every_key_inserted = r.inserted;
      if (r.inserted > 0) {
        m->every_key_with_midpoints = r;
        m->every_key_with_midpoints->source_index.clear();
        m->every_key_with_midpoints->max_angle_rad = 0.0;
      }
    }
    m->every_key_tol = std::max(m->every_key_tol, tol);
    if (measure && m->every_key_error < 0.0) m->every_key_error = r.max_angle_rad;
  }
  return r;
}

// Which keys a memo search ran over: times and keys bit for bit.
std::string keys_fingerprint(std::span<const float> times, std::span<const glm::quat> values) {
  detail::Fingerprint f;
  f.add(times.size());
  f.add(times.data(), times.size_bytes());
  f.add(values.data(), values.size_bytes());
  return f.bytes();
}

bool same_float_bits(const glm::quat& a, const glm::quat& b) {
  return std::bit_cast<std::array<std::uint32_t, 4>>(a) ==
         std::bit_cast<std::array<std::uint32_t, 4>>(b);
}

// The search's codes packed (quantize_search.hpp's pack_code, from the keys searched), marked
// kPackedNegated where the key searched is the track's key k made unit and negated (KnownCodes
// reads a code back from the track's key) and kPackedFree where `free` says no code was refused
// for it. A key searched that is neither that key nor its negation (a set with midpoints) is
// never marked free, so no code is ever read back for it. Where every key searched is the
// track's own, as stored or made unit, up to sign, kPackedFlip marks the negated ones and
// `searched` says which (CompressMemo::Search::searched).
std::vector<std::uint16_t> pack_codes(const Track& t, std::span<const glm::quat> values,
                                      const QuantizedTrack& q,
                                      const std::vector<std::uint8_t>& free,
                                      CompressMemo::Search::Keys& searched) {
  using namespace reduce_detail;
  using Keys = CompressMemo::Search::Keys;
  std::vector<std::uint16_t> packed(values.size());
  const bool own = values.size() == t.values.size();
  bool as_stored = own, unit = own;
  std::vector<bool> unit_flip(own ? values.size() : 0);
  for (std::size_t k = 0; k < values.size(); ++k) {
    const std::array<int, 4> c = {q.codes[4 * k], q.codes[4 * k + 1], q.codes[4 * k + 2],
                                  q.codes[4 * k + 3]};
    packed[k] = detail::pack_code(c, values[k], q.encoding);
    if (!own) continue;
    if (same_float_bits(-t.values[k], values[k]))
      packed[k] |= detail::kPackedFlip;
    else if (!same_float_bits(t.values[k], values[k]))
      as_stored = false;
    const glm::quat u = to_f(normalized(to_d(t.values[k])));
    const bool negated = same_float_bits(-u, values[k]);
    unit_flip[k] = negated;
    if (!negated && !same_float_bits(u, values[k])) unit = false;
    if (k >= free.size() || !free[k]) continue;
    if (negated)
      packed[k] |= detail::kPackedNegated | detail::kPackedFree;
    else if (same_float_bits(u, values[k]))
      packed[k] |= detail::kPackedFree;
  }
  searched = as_stored ? Keys::AsStored : unit ? Keys::Unit : Keys::Other;
  if (searched != Keys::AsStored)
    for (std::size_t k = 0; k < packed.size(); ++k) {
      packed[k] &= static_cast<std::uint16_t>(~detail::kPackedFlip);
      if (searched == Keys::Unit && unit_flip[k]) packed[k] |= detail::kPackedFlip;
    }
  return packed;
}

// The memo's search over one key set, within `tolerance` (infinity: whatever the tolerance):
// its codes, per-key freedom, largest key angle and what playing the decoded keys against the
// source measures. A search that fails records below which tolerance every search fails (a key
// with no code at all: every tolerance).
void search_once(const Track& t, std::span<const float> times, std::span<const glm::quat> values,
                 Encoding enc, double tolerance, CompressMemo::Search& s,
                 const CompressMemo::Search& other) {
  // The other search of this encoding over the very same keys: its result is this one's (the
  // codes do not depend on the tolerance; a whole search's result does not either).
  std::string keys = keys_fingerprint(times, values);
  if (other.done && other.keys == keys) {
    const double fails_below = s.fails_below;
    s = other;
    s.fails_below = std::max(fails_below, other.fails_below);
    return;
  }
  QuantizeOptions qo;
  qo.tolerance_rad = tolerance;
  double failed = 0.0;
  std::vector<std::uint8_t> free;
  std::optional<QuantizedTrack> q =
      detail::quantize_search(values, enc, qo, failed, nullptr, &free);
  if (!q) {
    s.fails_below = std::max(s.fails_below, failed);
    return;
  }
  s.played_error = t.played_error(times, q->decoded);
  s.length_error = max_length_distortion(q->decoded);
  s.max_angle_rad = q->max_angle_rad;
  s.codes = std::make_shared<const std::vector<std::uint16_t>>(
      pack_codes(t, values, *q, free, s.searched));
  s.keys = std::move(keys);
  s.done = true;
}

// The code search over r's keys within `budget` (reusing the memo's every-key codes where that
// is exact), accepted when the decoded keys played against the source, plus what a player that
// does not renormalize adds (playback.hpp), fit. Sets c.values, c.codes and c.max_angle_rad.
bool quantize_fresh(const Track& t, const ReduceResult& r, Encoding enc, double budget,
                    CompressedTrack& c, double& distortion) {
  QuantizeOptions qo;
  qo.tolerance_rad = budget;
  // Reduced keys are source keys when no midpoint was inserted (r.inserted is the same at every
  // tolerance), so the every-key set is keep_every_key()'s.
  std::optional<detail::KnownCodes> known;
  if (t.memo && t.options.reduce_keys && r.inserted == 0 &&
      r.source_index.size() == r.values.size()) {
    CompressMemo::Search& s = t.memo->search(enc, false);
    if (!s.done && enc == Encoding::Int16 && 2 * r.values.size() >= t.values.size()) {
      // Once, whatever the tolerance: later reductions of the track reuse its codes.
      const ReduceResult every = keep_every_key(t.times, t.values);
      search_once(t, every.times, every.values, enc, std::numeric_limits<double>::infinity(), s,
                  t.memo->search(enc, true));
    }
    if (s.done) known = detail::KnownCodes{t.values, *s.codes, r.source_index, enc};
  }
  double failed = 0.0;
  std::optional<QuantizedTrack> q =
      detail::quantize_search(r.values, enc, qo, failed, known ? &*known : nullptr);
  if (!q) return false;
  c.max_angle_rad = t.played_error(r.times, q->decoded);
  distortion = max_length_distortion(q->decoded);
  if (!(c.max_angle_rad + distortion <= budget)) return false;
  c.values = std::move(q->decoded);
  c.codes = std::move(q->codes);
  return true;
}

// The same for a key set the memo searches once (every key of the reduction or of the source):
// the codes are the memo's, only the acceptance depends on `budget`.
bool quantize_memoized(const Track& t, const ReduceResult& r, Encoding enc, double budget,
                       CompressedTrack& c) {
  CompressMemo::Search& s = t.memo->search(enc, !t.options.reduce_keys);
  if (budget < s.fails_below) return false;
  if (!s.done)
    search_once(t, r.times, r.values, enc, budget, s, t.memo->search(enc, t.options.reduce_keys));
  if (!s.done) return false;
  if (!(s.max_angle_rad <= budget)) return false;  // the search's per-key test
  c.max_angle_rad = s.played_error;
  if (!(s.played_error + s.length_error <= budget)) return false;
  const std::vector<std::uint16_t>& packed = *s.codes;
  if (packed.size() != r.values.size()) return false;  // not the key set searched: never here
  c.codes.resize(4 * packed.size());
  c.values.resize(packed.size());
  detail::unpack_codes(packed, r.values, enc, c.codes, c.values);
  return true;
}

// The code search over r's keys, accepted within `budget`. Reduction left room for the
// encoding's worst angle only, not for the length distortion a player that does not renormalize
// sees (a large rotation stored in shorts: up to ~0.007 degrees), so a refused reduced set is
// reduced again leaving room for the distortion it showed, and then every key is tried: each is
// a valid candidate (accepted by the same test), and a track that fits in integers at every key
// no longer falls to Float.
// On success r holds the key set that was quantized. On a failure that `max_keys` caused,
// `limited` is the fewest keys a result without it could hold (else 0).
bool quantize_within(const Track& t, Encoding enc, double budget, std::size_t max_keys,
                     bool kept_all, ReduceResult& r, CompressedTrack& c, std::size_t& limited) {
  limited = 0;
  auto once = [&](double& distortion) {
    distortion = -1.0;  // unknown: the search itself failed
    return t.memo && (kept_all || !t.options.reduce_keys)
               ? quantize_memoized(t, r, enc, budget, c)
               : quantize_fresh(t, r, enc, budget, c, distortion);
  };
  double distortion = -1.0;
  if (once(distortion)) return true;
  if (kept_all || !t.options.reduce_keys) return false;
  const double room = budget - quantization_error_bound(enc) - distortion;
  if (distortion > 0.0 && room > 0.0) {
    r = reduced(t, room, false, max_keys, kept_all);
    if (r.gave_up) {
      limited = std::min(r.fewest_keys, std::min(t.times.size(), t.values.size()));
      return false;
    }
    if (once(distortion)) return true;
    if (kept_all) return false;
  }
  // The every-key set is keep_every_key()'s unless reduction inserts half-turn midpoints (the
  // same number at every tolerance).
  const std::size_t n = std::min(t.times.size(), t.values.size());
  if (r.inserted > 0) return false;
  if (max_keys > 0 && n > max_keys) {
    limited = n;
    return false;
  }
  r = keep_every_key(t.times, t.values);
  kept_all = true;
  return once(distortion);
}

// The track's source curve: the memo's when it keeps one (built on first use), else one for
// this call. Every reduction and measurement of the call shares it.
const detail::SourceCurve& source_curve(std::span<const float> times,
                                        std::span<const glm::quat> values,
                                        const CompressOptions& options,
                                        std::optional<detail::SourceCurve>& scratch) {
  const double min_dot = options.reduce.min_dot;
  const int sub = std::max(0, options.reduce.subdivisions);
  CompressMemo* memo = options.memo;
  // A memo belongs to one track; the check only guards against a caller that breaks that.
  const std::size_t n = std::min(times.size(), values.size());
  if (memo && memo->curve && memo->curve->min_dot == min_dot && memo->curve->subdivisions == sub &&
      memo->curve->keys.times.size() == n + memo->curve->keys.inserted &&
      (n == 0 || (memo->curve->keys.times.front() == times.front() &&
                  memo->curve->keys.times.back() == times[n - 1])))
    return *memo->curve;
  detail::SourceCurve c = detail::source_curve(times, values, min_dot, sub);
  if (memo && memo->keep_curve) {
    memo->curve = std::make_shared<const detail::SourceCurve>(std::move(c));
    return *memo->curve;
  }
  scratch = std::move(c);
  return *scratch;
}

// One encoding's candidate: optimal reduction within what the encoding's worst case leaves of
// the budget (a budget below it still lets the encoding try every key unreduced: the code
// search often does better than its bound), then the code search. nullopt when there is none,
// or when it needs more than `max_keys` keys (0: any): then `floor`, if set, is a lower bound
// on its bytes.
std::optional<CompressedTrack> encode(const Track& t, Encoding enc, std::size_t max_keys,
                                      std::size_t& floor) {
  const CompressOptions& options = t.options;
  const double budget = options.reduce.tolerance_rad;
  // Only Float reports reduction's own measurement; the others measure their decoded keys.
  const bool is_float = enc == Encoding::Float;
  bool kept_all = false;
  ReduceResult r = options.reduce_keys
                       ? reduced(t, std::max(0.0, budget - quantization_error_bound(enc)), is_float,
                                 max_keys, kept_all)
                       : every_key(t);
  if (r.gave_up) {
    floor = encoded_bytes(r.fewest_keys, enc);
    return std::nullopt;
  }
  CompressedTrack c;
  std::size_t limited = 0;
  if (is_float) {
    c.values = r.values;
    // reduce measured exactly this (same grid, same keys); kept-every-key tracks were not.
    c.max_angle_rad = options.reduce_keys ? r.max_angle_rad : plain_float_error(t, r);
  } else if (!quantize_within(t, enc, budget, max_keys, kept_all, r, c, limited)) {
    if (limited > 0) floor = encoded_bytes(limited, enc);
    return std::nullopt;
  }
  c.constant = r.constant;
  c.inserted = r.inserted;
  c.encoding = enc;
  c.times = r.times;
  c.bytes = encoded_bytes(c.times.size(), enc);
  return c;
}

// Whether every key in integer encoding `e` is accepted within the budget (the memo's
// every-key search, the test the candidate's last resort passes): then e's candidate, which
// tries that set when no smaller one fits, stores at most every key's bytes.
bool every_key_fits(const Track& t, Encoding e) {
  if (!t.memo || !t.options.reduce_keys || e == Encoding::Float || t.curve().keys.inserted > 0)
    return false;
  const ReduceResult every = keep_every_key(t.times, t.values);
  CompressedTrack c;
  return quantize_memoized(t, every, e, t.options.reduce.tolerance_rad, c);
}

// With byte limits (CompressOptions::max_bytes): per encoding, whether its candidate was
// computed or only bounded (`floor`: a lower bound on its bytes, 0 when computed or none), and
// for one over its limit, an upper bound on its bytes where known (`upper`, 0: none).
struct Limits {
  std::array<std::size_t, 3> max_bytes{};
  std::array<std::size_t, 3> floor{};
  std::array<std::size_t, 3> upper{};
  bool over = false;  // some candidate over its limit is known to be the unlimited result
  static std::size_t at(Encoding e) { return static_cast<std::size_t>(e); }
  bool active() const { return max_bytes != std::array<std::size_t, 3>{}; }

  // max_keys for `enc` (from the best so far) narrowed to what fits its limit, and to what
  // beats an earlier encoding over its limit (a tie goes to that one); false when not even one
  // key does.
  bool narrow(Encoding enc, std::size_t per_key, std::size_t& max_keys) {
    std::size_t most = std::numeric_limits<std::size_t>::max();
    const std::size_t limit = max_bytes[at(enc)];
    if (limit > 0) most = limit / per_key;
    for (std::size_t u : upper)
      if (u > 0) most = std::min(most, (u - 1) / per_key);
    if (most == 0) {
      floor[at(enc)] = per_key;
      return false;
    }
    if (most != std::numeric_limits<std::size_t>::max())
      max_keys = max_keys > 0 ? std::min(max_keys, most) : most;
    return true;
  }
  // When the unlimited result is over its limit, a lower bound on its bytes: the least of the
  // bounds of the encodings it may be in, and more than the smallest limit (it is over its own).
  std::size_t at_least() const {
    std::size_t least = std::numeric_limits<std::size_t>::max();
    std::size_t limit = least;
    for (std::size_t e = 0; e < floor.size(); ++e) {
      if (floor[e] > 0) least = std::min(least, floor[e]);
      if (max_bytes[e] > 0) limit = std::min(limit, max_bytes[e]);
    }
    if (least == std::numeric_limits<std::size_t>::max()) least = 0;
    return limit == std::numeric_limits<std::size_t>::max() ? least : std::max(least, limit + 1);
  }
  bool over_limit(const CompressedTrack& c) const {
    const std::size_t limit = max_bytes[at(c.encoding)];
    return limit > 0 && c.bytes > limit;
  }

  // The best candidate within its limit is the unlimited result only if every encoding only
  // bounded stores more (on a tie, the earlier encoding wins). Where a bound does not show it,
  // that encoding is searched again, limited to what would beat the best; what it finds is
  // over its own limit (the bound was), so then the unlimited result is.
  void settle(const Track& t, std::span<const Encoding> order, const CompressedTrack& best) {
    bool before = true;
    for (Encoding e : order) {  // one over its limit stores less than the best: it wins
      if (e == best.encoding) before = false;
      const std::size_t u = upper[at(e)];
      if (u > 0 && (u < best.bytes || (before && u == best.bytes))) {
        over = true;
        return;
      }
    }
    before = true;
    for (Encoding e : order) {
      if (e == best.encoding) {
        before = false;
        continue;
      }
      std::size_t& f = floor[at(e)];
      if (f == 0 || f > best.bytes || (!before && f == best.bytes)) continue;
      const std::size_t per_key = encoded_bytes(1, e);
      const std::size_t max_keys = (before ? best.bytes : best.bytes - 1) / per_key;
      if (max_keys == 0) continue;
      f = 0;
      std::optional<CompressedTrack> c = encode(t, e, max_keys, f);
      if (!c) continue;
      f = c->bytes;
      if (c->bytes < best.bytes || (before && c->bytes == best.bytes)) over = true;
    }
  }
};

}  // namespace

CompressedTrack compress_track(std::span<const float> times, std::span<const glm::quat> values,
                               const CompressOptions& options) {
  CompressMemo* memo = options.reduce.check ? nullptr : options.memo;
  const Track t{times, values, options, memo};
  const std::vector<Encoding> order = encodings_to_try(options.mode);
  Limits limits;
  if (options.mode == QuantizeMode::Auto) limits.max_bytes = options.max_bytes;
  std::optional<CompressedTrack> best;
  for (Encoding enc : order) {
    // A forced mode stops at the first encoding that fits; Auto compares them all.
    if (best && options.mode != QuantizeMode::Auto) break;
    // Only fewer keys than fit in the best output's bytes could make this encoding win.
    const std::size_t per_key = encoded_bytes(1, enc);
    std::size_t max_keys = best ? std::max<std::size_t>(1, (best->bytes - 1) / per_key) : 0;
    if (!limits.narrow(enc, per_key, max_keys)) continue;
    std::size_t& floor = limits.floor[Limits::at(enc)];
    std::optional<CompressedTrack> c = encode(t, enc, max_keys, floor);
    if (c && limits.over_limit(*c)) {
      floor = c->bytes;  // every key (the memo's): over its limit, by exactly this
      c.reset();
    }
    if (!c) {
      if (limits.active() && floor > 0 && every_key_fits(t, enc))
        limits.upper[Limits::at(enc)] = encoded_bytes(std::min(times.size(), values.size()), enc);
      continue;
    }
    if (!best || c->bytes < best->bytes) best = std::move(c);
  }
  if (best) limits.settle(t, order, *best);
  if (!best || limits.over) {
    // No candidate within its limit, or one over its limit stores less: the unlimited result
    // is over its limit.
    CompressedTrack c;
    c.limit = LimitOutcome::Over;
    c.bytes = limits.at_least();
    return c;
  }
  return std::move(*best);  // Float always yields a candidate without limits
}

}  // namespace rotclean
