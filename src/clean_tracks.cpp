// Per-track compression (see clean_tracks.hpp): LINEAR tracks through compress_track (optimal
// reduction + the cheapest quantization that fits), STEP tracks by merging runs and quantizing,
// meshopt's QUATERNION filter at the fewest bits that fit, the source's storage when it is no
// larger; the Compressor runs them over an animation and measures the full pose.
#include "clean_tracks.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include "content_set.hpp"
#include "parallel.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/compress_memo.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/reduce.hpp"
#include "rotclean/sample.hpp"

namespace rotclean::detail {
namespace {

constexpr double kMinDot = 1e-5;  // a decoded pair's |dot| a float player cannot misread

// Largest error between a STEP source and a STEP candidate (both hold each key until the next):
// at every source key, the candidate's value there, as an angle plus what a player that applies
// the decoded key as it is adds (playback.hpp).
double step_error(const RotationTrack& src, std::span<const float> times,
                  std::span<const glm::quat> values) {
  double worst = 0.0;
  std::size_t j = 0;
  for (std::size_t k = 0; k < src.times.size(); ++k) {
    while (j + 1 < times.size() && times[j + 1] <= src.times[k]) ++j;
    worst = std::max(worst, angle_rad(src.values[k], values[j]) + length_distortion(values[j]));
  }
  return worst;
}

// The fewest filter bits whose decoded keys keep the track within `tolerance` (LINEAR: played
// against the source on the dense grid; STEP: key by key). nullopt when even 16 bits do not.
std::optional<std::pair<int, std::vector<glm::quat>>> try_meshopt(const RotationTrack& src,
                                                                  std::span<const float> times,
                                                                  std::span<const glm::quat> values,
                                                                  double tolerance, Player player,
                                                                  int subdivisions) {
  for (int bits = kMeshoptQuatMinBits; bits <= kMeshoptQuatMaxBits; ++bits) {
    if (meshopt_quat_error_bound(bits) > 4.0 * tolerance) continue;  // hopeless: skip the work
    std::vector<glm::quat> decoded = meshopt_quat_roundtrip(values, bits);
    bool ok = true;
    if (src.interpolation == Interpolation::Linear)
      for (std::size_t k = 1; k < decoded.size() && ok; ++k) {
        const glm::dquat a(decoded[k - 1]), b(decoded[k]);
        ok = std::abs(glm::dot(a, b)) >= kMinDot * std::sqrt(glm::dot(a, a) * glm::dot(b, b));
      }
    if (!ok) continue;
    const double err =
        src.interpolation == Interpolation::Step
            ? step_error(src, times, decoded)
            : max_angle_error(src.times, src.values, times, decoded, player, subdivisions) +
                  max_length_distortion(decoded);
    if (err <= tolerance) return std::make_pair(bits, std::move(decoded));
  }
  return std::nullopt;
}

bool meshopt_allowed(const CleanOptions& o) {
  return o.write.meshopt && (o.quantize == QuantizeMode::Auto || o.quantize == QuantizeMode::Int16);
}

// Keys a player reads exactly as written.
void set_keys(Candidate& c, Interpolation interp, std::vector<float> times,
              std::vector<glm::quat> values) {
  RotationTrack& w = c.write.edit();
  w.interpolation = interp;
  w.times = std::move(times);
  w.values = std::move(values);
  c.decoded.reset();
}

// Keys a player reads decoded from what is written (meshopt's filter).
void set_keys(Candidate& c, Interpolation interp, std::vector<float> times,
              std::vector<glm::quat> write, std::vector<glm::quat> played) {
  RotationTrack& w = c.write.edit();
  w.interpolation = interp;
  w.times = times;
  w.values = std::move(write);
  c.decoded = RotationTrack{};
  c.decoded->interpolation = interp;
  c.decoded->times = std::move(times);
  c.decoded->values = std::move(played);
}

// A candidate that keeps every source key reads the source's times rather than a copy of them
// (on a long clip, a copy per track and per candidate held).
void reuse_source_times(Candidate& c, const RotationTrack& src) {
  auto same = [&](const SharedArray<float>& t) {
    return !t.shares(src.times) && same_bytes(t, src.times);
  };
  if (same(c.write->times)) c.write.edit().times = src.times;
  if (c.decoded && same(c.decoded->times)) c.decoded->times = src.times;
}

// Tries the meshopt filter on keys chosen for its own bound; keeps it when it fits.
void prefer_meshopt(Candidate& c, const RotationTrack& src, double tol, const CleanOptions& o,
                    const ReduceOptions& base) {
  // Reduce for a filter depth that leaves most of the budget to the keys.
  int bits = kMeshoptQuatMinBits;
  while (bits < kMeshoptQuatMaxBits && meshopt_quat_error_bound(bits) > 0.3 * tol) ++bits;
  const double room = std::max(0.0, tol - meshopt_quat_error_bound(bits));
  std::vector<float> times;
  std::vector<glm::quat> values;
  if (o.reduce && src.interpolation == Interpolation::Linear) {
    ReduceOptions ro = base;
    ro.tolerance_rad = room;
    ReduceResult r = reduce(src.times, src.values, ro);
    times = std::move(r.times);
    values = std::move(r.values);
  } else {
    times = c.write->times;  // STEP merge or every key: same keys as the plain candidate
    values = c.write->values;
    if (c.encoding != Encoding::Float) {  // the plain candidate holds decoded keys: use unit ones
      for (glm::quat& q : values) q = glm::normalize(q);
    }
  }
  auto m = try_meshopt(src, times, values, tol, o.player, std::max(4, o.measure_subdivisions));
  if (!m) return;
  if (times.size() > c.write->times.size() && c.encoding != Encoding::Float) return;
  c.encoding = Encoding::Int16;
  c.meshopt_bits = m->first;
  set_keys(c, src.interpolation, std::move(times), std::move(values), std::move(m->second));
}

Candidate compress_step(const RotationTrack& src, double tol, const CleanOptions& o) {
  const std::vector<Encoding> order = encodings_to_try(o.quantize);
  std::optional<Candidate> best;
  for (Encoding enc : order) {
    if (best && o.quantize != QuantizeMode::Auto) break;
    const double merge_tol = o.reduce ? std::max(0.0, tol - quantization_error_bound(enc)) : 0.0;
    std::vector<float> times;
    std::vector<glm::quat> values;
    for (std::size_t k = 0; k < src.times.size(); ++k) {
      const bool last = k + 1 == src.times.size();  // kept: the animation's duration
      if (!values.empty() && !last && angle_rad(values.back(), src.values[k]) <= merge_tol)
        continue;
      times.push_back(src.times[k]);
      values.push_back(src.values[k]);
    }
    Candidate c;
    c.encoding = enc;
    if (enc == Encoding::Float) {
      set_keys(c, Interpolation::Step, times, values);
    } else {
      QuantizeOptions qo;
      qo.tolerance_rad = tol - merge_tol;
      qo.min_dot = 0.0;  // STEP keys are never blended: no direction to keep
      auto q = quantize_keys(values, enc, qo);
      if (!q || step_error(src, times, q->decoded) > tol) continue;
      set_keys(c, Interpolation::Step, times, q->decoded);
    }
    if (!best || encoded_bytes(c.write->times.size(), enc) <
                     encoded_bytes(best->write->times.size(), best->encoding))
      best = std::move(c);
  }
  if (meshopt_allowed(o)) prefer_meshopt(*best, src, tol, o, ReduceOptions{});
  return std::move(*best);
}

bool covers(std::span<const float> times, const Animation& a) {
  return !times.empty() && times.front() <= a.start && times.back() >= a.end;
}

// --drop-rest: a constant track whose every key is within tolerance of the node's rest
// rotation (a geodesic ball under pi / 2 is convex, so the played curve between the keys is
// too) plays as the rest pose.
bool at_rest(const RotationTrack& src, const glm::dquat& rest, double tol) {
  const glm::quat r(rest);
  for (const glm::quat& q : src.values)
    if (angle_rad(q, r) > tol) return false;
  return true;
}

// Un-drops tracks whose removal would shorten the animation or leave it without channels.
void keep_duration_and_channels(const Animation& anim, std::vector<Candidate>& cands,
                                std::span<const RotationTrack> cleaned) {
  auto any_cover = [&] {
    for (std::size_t i = 0; i < cands.size(); ++i)
      if (!cands[i].dropped && covers(cands[i].write->times, anim)) return true;
    for (const Vec3Channel& t : anim.translations)
      if (covers(t.track.times, anim)) return true;
    for (const Vec3Channel& t : anim.scales)
      if (covers(t.track.times, anim)) return true;
    return false;
  };
  std::size_t remaining = anim.channels.size();
  for (const Candidate& c : cands) remaining -= c.dropped ? 1 : 0;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    if (!cands[i].dropped) continue;
    if (remaining > 0 && (any_cover() || !covers(cleaned[i].times, anim))) continue;
    cands[i].dropped = false;  // its constant keys stay; they span what it spanned
    ++remaining;
  }
}

// Whether some pair of consecutive keys, made unit, has |dot| below min_dot: the pairs
// augment() (source_curve.hpp) inserts midpoints into.
bool turns_past(const RotationTrack& t, double min_dot) {
  for (std::size_t k = 1; k < t.values.size(); ++k) {
    const glm::dquat a = glm::normalize(glm::dquat(t.values[k - 1]));
    const glm::dquat b = glm::normalize(glm::dquat(t.values[k]));
    if (std::abs(glm::dot(a, b)) < min_dot) return true;
  }
  return false;
}

}  // namespace

Candidate compress_linear(const RotationTrack& src, double tol, bool keep_duration,
                          const CleanOptions& o, CompressMemo* memo, LinearLimits* limits) {
  CompressOptions co;
  co.reduce.tolerance_rad = tol;
  co.reduce.player = o.player;
  co.reduce.subdivisions = std::max(4, o.measure_subdivisions);
  co.reduce.keep_duration = keep_duration;
  co.mode = o.quantize;
  co.reduce_keys = o.reduce;
  co.memo = memo;
  if (limits) co.max_bytes = limits->max_bytes;
  CompressedTrack ct = compress_track(src.times, src.values, co);
  Candidate c;
  if (limits) {
    limits->outcome = ct.limit;
    limits->at_least = ct.limit == LimitOutcome::Over ? ct.bytes : 0;
    if (ct.limit != LimitOutcome::Within) return c;
  }
  c.encoding = ct.encoding;
  c.constant = ct.constant;
  set_keys(c, Interpolation::Linear, std::move(ct.times), std::move(ct.values));
  if (meshopt_allowed(o)) prefer_meshopt(c, src, tol, o, co.reduce);
  reuse_source_times(c, src);
  return c;
}

double angle_rad(const glm::quat& a, const glm::quat& b) {
  return angle_deg(a, b) * (std::acos(-1.0) / 180.0);
}

bool compressible(const RotationTrack& t) { return !t.times.empty(); }

std::size_t candidate_bytes(const Candidate& c) {
  const std::size_t keys = c.write->times.size();
  const std::size_t per = encoded_bytes(1, c.encoding) - 4;  // one quaternion
  return keys * (4 + per * (c.write->interpolation == Interpolation::CubicSpline ? 3 : 1));
}

std::optional<std::pair<Candidate, double>> Compressor::every_key_int16(std::size_t i) const {
  if (cleaned[i].interpolation != Interpolation::Linear || !compressible(cleaned[i]) ||
      i >= memos.size())
    return std::nullopt;
  // A reducing clean keeps every played pair within reduce.hpp's min_dot (about 174 degrees),
  // inserting midpoints where the source turns further: its source keys alone would leave a pair
  // whose direction hangs on the sign of a dot near 0, which players may read either way.
  if (options.reduce && turns_past(cleaned[i], ReduceOptions{}.min_dot)) return std::nullopt;
  CleanOptions o = options;
  o.reduce = false;
  o.quantize = QuantizeMode::Int16;
  // Any tolerance accepts the codes: the caller's full-pose check decides.
  Candidate c = compress_linear(cleaned[i], std::numbers::pi, false, o, &memos[i]);
  const CompressMemo::Search& s = memos[i].search(Encoding::Int16, true);
  if (c.encoding != Encoding::Int16 || !s.done) return std::nullopt;
  return std::pair{std::move(c), s.played_error + s.length_error};
}

// The source's own storage, when it is no larger than `c` (ties keep the source).
void Compressor::prefer_stored(std::size_t i, Candidate& c) const {
  if (i >= stored.size() || !stored[i].usable || c.dropped) return;
  const StoredTrack& st = stored[i];
  if (encoded_bytes(st.track.times.size(), st.encoding) >
      encoded_bytes(c.write->times.size(), c.encoding))
    return;
  // Stored integers point the right way but are not unit length: what a player that does
  // not renormalize adds must fit the tolerance too (on a rig 100 units tall it often does
  // not).
  const double tol = c.tolerance_rad;
  if (max_length_distortion(st.track.values) > tol) return;
  c = Candidate{};
  c.write = st.track;
  c.encoding = st.encoding;
  c.tolerance_rad = tol;
}

bool Compressor::keeps_duration(std::size_t i) const {
  const RotationTrack& src = cleaned[i];
  return !src.times.empty() && (src.times.front() <= anim.start || src.times.back() >= anim.end);
}

// One track compressed within `tol` (its node's tolerance), as the pipeline stores it.
Candidate Compressor::compress_one(std::size_t i, double tol, LinearLimits* limits) const {
  const RotationTrack& src = cleaned[i];
  const auto node = static_cast<std::size_t>(anim.rotations[i].node);
  if (limits && !limits_apply(i)) limits = nullptr;
  Candidate c = src.interpolation == Interpolation::CubicSpline ? compress_cubic(src, tol, options)
                : src.interpolation == Interpolation::Step
                    ? compress_step(src, tol, options)
                    : compress_linear(src, tol, keeps_duration(i), options,
                                      i < memos.size() ? &memos[i] : nullptr, limits);
  c.tolerance_rad = tol;
  if (limits && limits->outcome != LimitOutcome::Within) return c;
  prefer_stored(i, c);
  if (options.drop_rest && c.constant && at_rest(src, skeleton.rest_rotation[node], tol)) {
    c.dropped = true;
    const glm::quat rest(skeleton.rest_rotation[node]);
    set_keys(c, Interpolation::Linear, {src.times.front()}, {rest});
    c.encoding = Encoding::Float;
    c.meshopt_bits = 0;
  }
  // A candidate that keeps every key (it reads the source's times) is held once for every pass
  // that picks it, packed where it can be. Where byte limits apply, every_key_candidate's are.
  if (!c.dropped && !limits_apply(i) && src.interpolation == Interpolation::Linear &&
      c.write->times.shares(src.times))
    share_every_key(i, c);
  return c;
}

std::vector<Candidate> Compressor::run(std::span<const NodeTolerance> tols) const {
  std::vector<Candidate> out(cleaned.size());
  std::vector<std::size_t> shared;  // LINEAR tracks that share one time input
  std::vector<std::size_t> own;     // tracks compressed on their own
  for (std::size_t i = 0; i < cleaned.size(); ++i) {
    const RotationTrack& src = cleaned[i];
    const int node = anim.rotations[i].node;
    if (!compressible(src) || node < 0 || static_cast<std::size_t>(node) >= tols.size()) {
      out[i].write = src;
    } else if (i < stored.size() && stored[i].keep) {
      out[i].write = stored[i].track;
      out[i].encoding = stored[i].encoding;
    } else if (options.shared_times && src.interpolation == Interpolation::Linear) {
      shared.push_back(i);
    } else {
      own.push_back(i);
    }
  }
  // Tracks are independent: each job takes the next, writing only that track's entry.
  Shared prepared;
  prepared.over.assign(cleaned.size(), 0);
  detail::parallel_items(own.size(), options.jobs, [&](std::size_t k) {
    const std::size_t i = own[k];
    const double tol = tols[static_cast<std::size_t>(anim.rotations[i].node)].angle_rad;
    if (!compress_sharing(i, tol, prepared, out[i])) out[i] = compress_one(i, tol);
  });
  if (!shared.empty()) {
    run_shared(shared, tols, out);
    finish(out, false);
  } else {
    finish(out, true, &prepared);
  }
  return out;
}

void Compressor::finish(std::vector<Candidate>& out, bool share, const Shared* prepared) const {
  if (share && options.reduce) share_source_times(out, prepared);
  one_key_constants(out);
  if (options.drop_rest) keep_duration_and_channels(anim, out, cleaned);
}

// A track whose keys are all the same value (a constant one keeps a second key for the
// animation's duration; a quantized one can come out so) plays that value at every time with
// one key. Only the duration needs more: a player takes the clip's length from its longest
// input. So where another channel spans the animation, such tracks keep one key each (and can
// share one single-time input); where none does, the first of them keeps its keys.
void Compressor::one_key_constants(std::vector<Candidate>& out) const {
  if (options.shared_times) return;  // one input for every track was asked for
  auto all_equal = [](const std::vector<glm::quat>& v) {
    for (const glm::quat& q : v)
      if (!(q == v.front())) return false;
    return true;
  };
  auto all_keys_equal = [&](const WrittenTrack& w) {
    const PackedKeys* p = w.packed();
    if (!p) return all_equal(w->values);
    const glm::quat first = p->key(0);
    for (std::size_t k = 1; k < p->size(); ++k)
      if (!(p->key(k) == first)) return false;
    return true;
  };
  std::vector<std::size_t> still;
  bool spanned = false;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Candidate& c = out[i];
    if (c.dropped) continue;
    const RotationTrack& w = *c.write;
    const bool blend =
        w.interpolation == Interpolation::Linear || w.interpolation == Interpolation::Step;
    if (blend && w.times.size() >= 2 && c.write.keys() == w.times.size() &&
        all_keys_equal(c.write) && (!c.decoded || all_equal(c.decoded->values))) {
      still.push_back(i);
    } else if (covers(w.times, anim)) {
      spanned = true;
    }
  }
  for (const Vec3Channel& t : anim.translations) spanned = spanned || covers(t.track.times, anim);
  for (const Vec3Channel& t : anim.scales) spanned = spanned || covers(t.track.times, anim);
  for (std::size_t k = spanned ? 0 : 1; k < still.size(); ++k) {
    Candidate& c = out[still[k]];
    for (RotationTrack* t : {&c.write.edit(), c.decoded ? &*c.decoded : nullptr})
      if (t) {
        t->times.resize(1);
        t->values.resize(1);
      }
  }
}

// --shared-times: every LINEAR track played at the union of their key times (exact for a
// slerp track: its keys' arcs are subdivided, not changed), reduced to one common set.
void Compressor::run_shared(const std::vector<std::size_t>& idx,
                            std::span<const NodeTolerance> tols,
                            std::vector<Candidate>& out) const {
  std::vector<float> times;
  for (std::size_t i : idx)
    times.insert(times.end(), cleaned[i].times.begin(), cleaned[i].times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  std::vector<std::vector<glm::quat>> sampled(idx.size());
  std::vector<std::span<const glm::quat>> spans;
  std::vector<double> reduce_tol;
  const double room_for = quantization_error_bound(
      options.quantize == QuantizeMode::Float ? Encoding::Float : Encoding::Int16);
  for (std::size_t k = 0; k < idx.size(); ++k) {
    for (float t : times) sampled[k].push_back(sample(cleaned[idx[k]], t, Blend::Slerp));
    spans.emplace_back(sampled[k]);
    const double tol = tols[static_cast<std::size_t>(anim.rotations[idx[k]].node)].angle_rad;
    reduce_tol.push_back(std::max(0.0, tol - room_for));
  }
  ReduceOptions ro;
  ro.player = options.player;
  ro.subdivisions = std::max(4, options.measure_subdivisions);
  std::vector<float> kept = times;
  std::vector<std::vector<glm::quat>> values = sampled;
  if (options.reduce) {
    SharedReduceResult r = reduce_shared(times, spans, reduce_tol, ro);
    kept = std::move(r.times);
    values = std::move(r.values);
  } else {
    for (auto& v : values)
      for (std::size_t k = 1; k < v.size(); ++k)
        if (glm::dot(v[k - 1], v[k]) < 0.0f) v[k] = -v[k];
  }
  for (std::size_t k = 0; k < idx.size(); ++k) {
    const RotationTrack& src = cleaned[idx[k]];
    const double tol = tols[static_cast<std::size_t>(anim.rotations[idx[k]].node)].angle_rad;
    QuantizeOptions qo;
    qo.tolerance_rad = tol;
    qo.accept = [&](std::span<const glm::quat> decoded) {
      return max_angle_error(src.times, src.values, kept, decoded, options.player,
                             ro.subdivisions) +
                 max_length_distortion(decoded) <=
             tol;
    };
    QuantizedTrack q = choose_encoding(values[k], options.quantize, qo);
    Candidate& c = out[idx[k]];
    c.encoding = q.encoding;
    c.tolerance_rad = tol;
    set_keys(c, Interpolation::Linear, kept, q.decoded);
    if (meshopt_allowed(options))
      if (auto m = try_meshopt(src, kept, values[k], tol, options.player, ro.subdivisions)) {
        c.encoding = Encoding::Int16;
        c.meshopt_bits = m->first;
        c.write.edit().values = values[k];
        c.decoded = *c.write;
        c.decoded->values = std::move(m->second);
      }
  }
}

namespace {

// A played track's interpolation, key count, times and values (their bit patterns; packed keys
// by the fingerprint of what they decode to).
void add_track(Fingerprint& f, const PlayedTrack& p) {
  const RotationTrack& t = *p.track;
  const std::size_t keys = p.packed ? p.packed->size() : t.values.size();
  f.add(static_cast<std::uint64_t>(t.interpolation) << 56 ^ t.times.size() << 28 ^ keys);
  f.add(t.times.data(), t.times.size() * sizeof(float));
  const Fingerprint v = p.packed ? p.packed->values : values_fingerprint(t.values);
  f.add(v.a);
  f.add(v.b);
}

}  // namespace

// The reference's tracks and the candidates' played tracks, as the metric takes them.
void Compressor::pointers(const std::vector<Candidate>& cands,
                          std::vector<const RotationTrack*>& ref,
                          std::vector<PlayedTrack>& cand) const {
  for (std::size_t i = 0; i < cands.size(); ++i) {
    ref.push_back(reference[i]);
    cand.push_back(cands[i].played());
  }
}

MeasureOptions Compressor::measure_options(double grid_hz) const {
  MeasureOptions mo;
  mo.shell_mm = options.shell_mm;
  // Refinement only steers (the final check decides): it measures keys and midpoints.
  mo.subdivisions = grid_hz > 0.0 ? std::max(4, options.measure_subdivisions) : 1;
  mo.grid_hz = grid_hz;
  mo.angles = grid_hz > 0.0;
  mo.jobs = options.jobs;
  return mo;
}

// Per node, a fingerprint of what its errors depend on: the grid, what is measured, and the
// played tracks of the node and its ancestors.
std::vector<Fingerprint> Compressor::chain_fingerprints(const std::vector<Candidate>& cands,
                                                        double grid_hz) const {
  const std::size_t n = skeleton.parent.size();
  std::vector<const RotationTrack*> ref;
  std::vector<PlayedTrack> cand;
  pointers(cands, ref, cand);
  const MeasureOptions mo = measure_options(grid_hz);
  const std::vector<float> grid = dense_grid(anim, ref, cand, mo);
  Fingerprint root;
  root.add(static_cast<std::uint64_t>(mo.angles) << 32 ^ static_cast<std::uint64_t>(grid.size()));
  root.add(grid.data(), grid.size() * sizeof(float));
  std::vector<Fingerprint> own(n);
  for (std::size_t i = 0; i < cands.size() && i < anim.rotations.size(); ++i) {
    const int node = anim.rotations[i].node;
    if (node >= 0 && static_cast<std::size_t>(node) < n)
      add_track(own[static_cast<std::size_t>(node)], cands[i].played());
  }
  std::vector<Fingerprint> chain(n);
  for (int j : skeleton.order) {
    const int p = skeleton.parent[static_cast<std::size_t>(j)];
    Fingerprint c = p < 0 ? root : chain[static_cast<std::size_t>(p)];
    c.add(own[static_cast<std::size_t>(j)].a);
    c.add(own[static_cast<std::size_t>(j)].b);
    chain[static_cast<std::size_t>(j)] = c;
  }
  return chain;
}

// The full pose of `cands` against the source. The final check (grid_hz > 0) also measures
// local angles: its errors are the report's. Nodes whose chains were measured before keep
// those errors (exactly what measuring them again gives).
std::vector<NodeError> Compressor::measure(const std::vector<Candidate>& cands,
                                           double grid_hz) const {
  if (!measured) return measure_fresh(cands, grid_hz);
  const std::size_t n = skeleton.parent.size();
  const std::vector<Fingerprint> chain = chain_fingerprints(cands, grid_hz);
  measured->nodes.resize(n);
  std::vector<NodeError> errors(n);
  std::vector<char> need(n, 0);
  bool any = false;
  for (std::size_t j = 0; j < n; ++j) {
    const auto& known = measured->nodes[j];
    const auto it = std::find_if(known.begin(), known.end(),
                                 [&](const auto& e) { return e.first == chain[j]; });
    if (it != known.end()) {
      errors[j] = it->second;
    } else {
      need[j] = 1;
      any = true;
    }
  }
  if (!any) return errors;
  const std::vector<NodeError> fresh = measure_fresh(cands, grid_hz, need);
  for (std::size_t j = 0; j < n; ++j) {
    if (!need[j]) continue;
    errors[j] = fresh[j];
    measured->nodes[j].emplace_back(chain[j], fresh[j]);
  }
  return errors;
}

std::vector<NodeError> Compressor::measure_fresh(const std::vector<Candidate>& cands,
                                                 double grid_hz,
                                                 std::span<const char> nodes) const {
  std::vector<const RotationTrack*> ref;
  std::vector<PlayedTrack> cand;
  pointers(cands, ref, cand);
  return measure_for_player(skeleton, anim, ref, cand, measure_options(grid_hz), options.player,
                            nodes);
}

}  // namespace rotclean::detail
