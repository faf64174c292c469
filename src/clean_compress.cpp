// The compression stage of `clean` (see clean_compress.hpp). Per animation:
//   1. the guaranteed split turns the model-space bounds into a local angle tolerance per node;
//   2. every LINEAR track is compressed with compress_track (optimal reduction + the cheapest
//      quantization that fits its tolerance, both measured on the dense grid for the player),
//      every STEP track by merging runs of equal-within-tolerance keys and quantizing; with
//      --meshopt, LINEAR and STEP outputs try the QUATERNION filter at the fewest bits that fit;
//   3. refine_budget loosens all tolerances by one factor while the full pose holds, and the
//      final full pose (dense grid plus a 1 kHz grid) is checked: nodes over their bound
//      tighten their chains and everything is compressed again.
#include "clean_compress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <set>

#include "parallel.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/reduce.hpp"
#include "rotclean/sample.hpp"

namespace rotclean::detail {

namespace {

constexpr double kTarget = 0.95;       // refinement keeps the full pose within 95 % of a bound
constexpr double kFinalGridHz = 1000;  // the final check also samples on a 1 kHz grid
constexpr int kTightenRounds = 4;
constexpr int kLoosenRounds = 2;
constexpr std::size_t kPromotions = 4;
constexpr double kHuge = 1e30;
constexpr double kMinDot = 1e-5;  // a decoded pair's |dot| a float player cannot misread
// The metric the budget mark was measured with: 2 plays decoded keys as three.js does (length
// errors count). Files marked under an older metric are compressed again, not kept.
constexpr int kMetricVersion = 2;

struct Candidate {
  RotationTrack write;   // what the writer stores (meshopt: the keys it filters)
  RotationTrack played;  // what a player reads
  Encoding encoding = Encoding::Float;
  int meshopt_bits = 0;
  bool constant = false;
  bool dropped = false;
  double tolerance_rad = 0.0;
};

bool compressible(const RotationTrack& t) {
  return t.interpolation != Interpolation::CubicSpline && !t.times.empty();
}

double angle_rad(const glm::quat& a, const glm::quat& b) {
  return angle_deg(a, b) * (std::acos(-1.0) / 180.0);
}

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

void set_keys(Candidate& c, Interpolation interp, std::vector<float> times,
              std::vector<glm::quat> write, std::vector<glm::quat> played) {
  c.write.interpolation = c.played.interpolation = interp;
  c.write.times = times;
  c.played.times = std::move(times);
  c.write.values = std::move(write);
  c.played.values = std::move(played);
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
    times = c.write.times;  // STEP merge or every key: same keys as the plain candidate
    values = c.write.values;
    if (c.encoding != Encoding::Float) {  // the plain candidate holds decoded keys: use unit ones
      for (glm::quat& q : values) q = glm::normalize(q);
    }
  }
  auto m = try_meshopt(src, times, values, tol, o.player, std::max(4, o.measure_subdivisions));
  if (!m) return;
  if (times.size() > c.write.times.size() && c.encoding != Encoding::Float) return;
  c.encoding = Encoding::Int16;
  c.meshopt_bits = m->first;
  set_keys(c, src.interpolation, std::move(times), std::move(values), std::move(m->second));
}

Candidate compress_linear(const RotationTrack& src, double tol, bool keep_duration,
                          const CleanOptions& o) {
  CompressOptions co;
  co.reduce.tolerance_rad = tol;
  co.reduce.player = o.player;
  co.reduce.subdivisions = std::max(4, o.measure_subdivisions);
  co.reduce.keep_duration = keep_duration;
  co.mode = o.quantize;
  co.reduce_keys = o.reduce;
  CompressedTrack ct = compress_track(src.times, src.values, co);
  Candidate c;
  c.encoding = ct.encoding;
  c.constant = ct.constant;
  set_keys(c, Interpolation::Linear, ct.times, ct.values, ct.values);
  if (meshopt_allowed(o)) prefer_meshopt(c, src, tol, o, co.reduce);
  return c;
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
      set_keys(c, Interpolation::Step, times, values, values);
    } else {
      QuantizeOptions qo;
      qo.tolerance_rad = tol - merge_tol;
      qo.min_dot = 0.0;  // STEP keys are never blended: no direction to keep
      auto q = quantize_keys(values, enc, qo);
      if (!q || step_error(src, times, q->decoded) > tol) continue;
      set_keys(c, Interpolation::Step, times, q->decoded, q->decoded);
    }
    if (!best || encoded_bytes(c.write.times.size(), enc) <
                     encoded_bytes(best->write.times.size(), best->encoding))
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
      if (!cands[i].dropped && covers(cands[i].write.times, anim)) return true;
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

struct Compressor {
  const Skeleton& skeleton;
  const Animation& anim;
  std::span<const RotationTrack> cleaned;
  std::span<const RotationTrack> reference;
  std::span<const StoredTrack> stored;
  const CleanOptions& options;

  // The source's own storage, when it is no larger than `c` (ties keep the source).
  void prefer_stored(std::size_t i, Candidate& c) const {
    if (i >= stored.size() || !stored[i].usable || c.dropped) return;
    const StoredTrack& st = stored[i];
    if (encoded_bytes(st.track.times.size(), st.encoding) >
        encoded_bytes(c.write.times.size(), c.encoding))
      return;
    // Stored integers point the right way but are not unit length: what a player that does
    // not renormalize adds must fit the tolerance too (on a rig 100 units tall it often does
    // not).
    const double tol = c.tolerance_rad;
    if (max_length_distortion(st.track.values) > tol) return;
    c = Candidate{};
    c.write = c.played = st.track;
    c.encoding = st.encoding;
    c.tolerance_rad = tol;
  }

  // One track compressed within `tol` (its node's tolerance), as the pipeline stores it.
  Candidate compress_one(std::size_t i, double tol) const {
    const RotationTrack& src = cleaned[i];
    const auto node = static_cast<std::size_t>(anim.rotations[i].node);
    Candidate c =
        src.interpolation == Interpolation::Step
            ? compress_step(src, tol, options)
            : compress_linear(src, tol,
                              src.times.front() <= anim.start || src.times.back() >= anim.end,
                              options);
    c.tolerance_rad = tol;
    prefer_stored(i, c);
    if (options.drop_rest && c.constant && at_rest(src, skeleton.rest_rotation[node], tol)) {
      c.dropped = true;
      const glm::quat rest(skeleton.rest_rotation[node]);
      set_keys(c, Interpolation::Linear, {src.times.front()}, {rest}, {rest});
      c.encoding = Encoding::Float;
      c.meshopt_bits = 0;
    }
    return c;
  }

  std::vector<Candidate> run(std::span<const NodeTolerance> tols) const {
    std::vector<Candidate> out(cleaned.size());
    std::vector<std::size_t> shared;  // LINEAR tracks that share one time input
    std::vector<std::size_t> own;     // tracks compressed on their own
    for (std::size_t i = 0; i < cleaned.size(); ++i) {
      const RotationTrack& src = cleaned[i];
      const int node = anim.rotations[i].node;
      if (!compressible(src) || node < 0 || static_cast<std::size_t>(node) >= tols.size()) {
        out[i].write = out[i].played = src;
      } else if (i < stored.size() && stored[i].keep) {
        out[i].write = out[i].played = stored[i].track;
        out[i].encoding = stored[i].encoding;
      } else if (options.shared_times && src.interpolation == Interpolation::Linear) {
        shared.push_back(i);
      } else {
        own.push_back(i);
      }
    }
    // Tracks are independent: each job takes the next, writing only that track's entry.
    detail::parallel_items(own.size(), options.jobs, [&](std::size_t k) {
      const std::size_t i = own[k];
      out[i] = compress_one(i, tols[static_cast<std::size_t>(anim.rotations[i].node)].angle_rad);
    });
    if (!shared.empty()) {
      run_shared(shared, tols, out);
    } else if (options.reduce) {
      share_source_times(out);
    }
    if (options.drop_rest) keep_duration_and_channels(anim, out, cleaned);
    return out;
  }

  // Reduced keys carry their own time input (4 bytes a key), while tracks that keep their
  // source keys share one input (the writer stores identical inputs once). Per group of tracks
  // with the same source times, keep a track's every key (quantized the same way) where that
  // is smaller, counting the group's shared input once.
  void share_source_times(std::vector<Candidate>& out) const {
    std::map<std::vector<float>, std::vector<std::size_t>> groups;
    for (std::size_t i = 0; i < cleaned.size(); ++i)
      if (out[i].tolerance_rad > 0.0 && !out[i].dropped &&
          cleaned[i].interpolation == Interpolation::Linear && cleaned[i].times.size() > 2)
        groups[cleaned[i].times].push_back(i);
    CleanOptions every_key = options;
    every_key.reduce = false;
    for (const auto& [times, members] : groups) {
      const std::size_t n = times.size();
      const std::size_t shared_input = 4 * n;
      bool paid = false;
      std::size_t gain = 0;
      std::vector<std::pair<std::size_t, Candidate>> switches;
      for (std::size_t i : members) {
        const std::size_t k = out[i].write.times.size();
        if (k == n) {
          paid = true;
          continue;
        }
        const std::size_t reduced = encoded_bytes(k, out[i].encoding);  // values + own times
        if (reduced <= encoded_bytes(n, out[i].encoding) - shared_input) continue;
        Candidate full = compress_linear(cleaned[i], out[i].tolerance_rad, false, every_key);
        full.tolerance_rad = out[i].tolerance_rad;
        prefer_stored(i, full);
        const std::size_t values = encoded_bytes(n, full.encoding) - shared_input;
        if (full.write.times.size() != n || values >= reduced) continue;
        gain += reduced - values;
        switches.emplace_back(i, std::move(full));
      }
      if (!paid && gain <= shared_input) continue;
      for (auto& [i, c] : switches) out[i] = std::move(c);
    }
  }

  // --shared-times: every LINEAR track played at the union of their key times (exact for a
  // slerp track: its keys' arcs are subdivided, not changed), reduced to one common set.
  void run_shared(const std::vector<std::size_t>& idx, std::span<const NodeTolerance> tols,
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
      set_keys(c, Interpolation::Linear, kept, q.decoded, q.decoded);
      if (meshopt_allowed(options))
        if (auto m = try_meshopt(src, kept, values[k], tol, options.player, ro.subdivisions)) {
          c.encoding = Encoding::Int16;
          c.meshopt_bits = m->first;
          c.write.values = values[k];
          c.played.values = std::move(m->second);
        }
    }
  }

  // The full pose of `cands` against the source. The final check (grid_hz > 0) also measures
  // local angles: its errors are the report's.
  std::vector<NodeError> measure(const std::vector<Candidate>& cands, double grid_hz) const {
    std::vector<const RotationTrack*> ref, cand;
    for (std::size_t i = 0; i < cands.size(); ++i) {
      ref.push_back(&reference[i]);
      cand.push_back(&cands[i].played);
    }
    MeasureOptions mo;
    mo.shell_mm = options.shell_mm;
    // Refinement only steers (the final check decides): it measures keys and midpoints.
    mo.subdivisions = grid_hz > 0.0 ? std::max(4, options.measure_subdivisions) : 1;
    mo.grid_hz = grid_hz;
    mo.angles = grid_hz > 0.0;
    mo.jobs = options.jobs;
    return measure_for_player(skeleton, anim, ref, cand, mo, options.player);
  }
};

std::vector<double> object_mm(const std::vector<NodeError>& errors) {
  std::vector<double> mm;
  mm.reserve(errors.size());
  for (const NodeError& e : errors) mm.push_back(e.max_object_mm);
  return mm;
}

bool within(const std::vector<double>& measured, const std::vector<double>& bound, double f) {
  for (std::size_t v = 0; v < measured.size() && v < bound.size(); ++v)
    if (measured[v] > f * bound[v]) return false;
  return true;
}

// Per-node loosening after the common scale: that scale stops at the first node to reach its
// bound, but a node whose whole subtree still has slack can take more. Each round scales an
// animated node's chord by (its subtree's smallest bound / measured ratio)^p, evaluates the full
// pose, and keeps the result only when every node stays within kTarget of its bound.
void loosen(const Skeleton& skeleton, const BudgetOptions& bo, const std::vector<double>& bound,
            const Compressor& comp, std::vector<double> mm, std::vector<NodeTolerance>& tols,
            std::vector<Candidate>& cands, int& evaluations) {
  const std::size_t n = skeleton.parent.size();
  double power = 0.75;
  for (int round = 0; round < kLoosenRounds; ++round) {
    std::vector<double> sub(n, kHuge);
    for (std::size_t v = 0; v < n && v < mm.size(); ++v)
      if (mm[v] > 0.0) sub[v] = kTarget * bound[v] / mm[v];
    for (auto it = skeleton.order.rbegin(); it != skeleton.order.rend(); ++it) {
      const int p = skeleton.parent[static_cast<std::size_t>(*it)];
      if (p >= 0)
        sub[static_cast<std::size_t>(p)] =
            std::min(sub[static_cast<std::size_t>(p)], sub[static_cast<std::size_t>(*it)]);
    }
    std::vector<NodeTolerance> next = tols;
    bool changed = false;
    for (std::size_t a = 0; a < n; ++a) {
      if (!bo.animated[a] || sub[a] < 1.05 || next[a].angle_rad >= 3.14) continue;
      const double f = std::min(std::pow(sub[a], power), 4.0);
      const double chord = std::min(2.0, f * 2.0 * std::sin(0.5 * next[a].angle_rad));
      next[a].angle_rad = 2.0 * std::asin(0.5 * chord);
      changed = true;
    }
    if (!changed) return;
    std::vector<Candidate> c = comp.run(next);
    std::vector<double> m = object_mm(comp.measure(c, 0.0));
    ++evaluations;
    if (!within(m, bound, kTarget)) {
      power *= 0.5;  // too far: try a smaller step from the same point
      continue;
    }
    tols = std::move(next);
    cands = std::move(c);
    mm = std::move(m);
  }
}

// One way of spending the budget: the tracks and tolerances refinement and loosening kept.
struct Pass {
  std::vector<Candidate> cands;
  std::vector<NodeTolerance> tols;
  double scale = 1.0;
  int evaluations = 0;
};

// The split bo gives, loosened by one factor (refine_budget) and then node by node (loosen)
// while the full pose stays within kTarget of every bound.
Pass refine_pass(const Skeleton& skeleton, const BudgetOptions& bo,
                 const std::vector<double>& bound, const Compressor& comp) {
  // The refinement's last passing evaluation is the one it keeps: remember its tracks.
  std::vector<Candidate> kept;
  std::vector<double> kept_tols;
  EvaluateBudget evaluate = [&](std::span<const NodeTolerance> tols) {
    std::vector<Candidate> c = comp.run(tols);
    std::vector<double> mm = object_mm(comp.measure(c, 0.0));
    if (within(mm, bound, kTarget)) {
      kept = std::move(c);
      kept_tols.clear();
      for (const NodeTolerance& t : tols) kept_tols.push_back(t.angle_rad);
    }
    return mm;
  };
  const RefinedBudget refined = refine_budget(skeleton, bo, evaluate);
  Pass pass;
  pass.tols = refined.tolerances;
  pass.scale = refined.scale;
  pass.evaluations = refined.evaluations;
  bool same = kept_tols.size() == pass.tols.size();
  for (std::size_t v = 0; same && v < pass.tols.size(); ++v)
    same = kept_tols[v] == pass.tols[v].angle_rad;
  pass.cands = same ? std::move(kept) : comp.run(pass.tols);
  if (!refined.measured_mm.empty())
    loosen(skeleton, bo, bound, comp, refined.measured_mm, pass.tols, pass.cands, pass.evaluations);
  return pass;
}

// Rotation bytes the candidates store as the writer does: each distinct output and each distinct
// time input once (meshopt's compression aside).
std::size_t stored_bytes(const std::vector<Candidate>& cands) {
  std::set<std::vector<float>> inputs, outputs;
  std::size_t bytes = 0;
  for (const Candidate& c : cands) {
    if (c.dropped) continue;
    const std::size_t keys = c.write.times.size();
    std::vector<float> values{float(c.encoding), float(c.meshopt_bits)};
    for (const glm::quat& q : c.write.values) values.insert(values.end(), {q.x, q.y, q.z, q.w});
    if (outputs.insert(std::move(values)).second)
      bytes += encoded_bytes(keys, c.encoding) - 4 * keys;
    if (inputs.insert(c.write.times).second) bytes += 4 * keys;
  }
  return bytes;
}

// Weights for a second split (BudgetOptions::weight): 1/4 for a node whose track stores no more
// bytes with a quarter of the tolerance it was given (its error buys nothing), 1 elsewhere. Empty
// when no node qualifies or every one does.
std::vector<double> donor_weights(const Compressor& comp, const Pass& pass, std::size_t n) {
  const std::span<const RotationTrack> cleaned = comp.cleaned;
  std::vector<char> donor(cleaned.size(), 0);
  detail::parallel_items(cleaned.size(), comp.options.jobs, [&](std::size_t i) {
    const Candidate& c = pass.cands[i];
    const int node = comp.anim.rotations[i].node;
    if (c.tolerance_rad <= 0.0 || c.dropped || node < 0 || static_cast<std::size_t>(node) >= n)
      return;
    const Candidate tight = comp.compress_one(i, 0.25 * c.tolerance_rad);
    donor[i] = encoded_bytes(tight.write.times.size(), tight.encoding) <=
               encoded_bytes(c.write.times.size(), c.encoding);
  });
  std::vector<double> w(n, 1.0);
  std::size_t donors = 0, takers = 0;
  for (std::size_t i = 0; i < cleaned.size(); ++i) {
    if (pass.cands[i].tolerance_rad <= 0.0 || pass.cands[i].dropped) continue;
    const auto node = static_cast<std::size_t>(comp.anim.rotations[i].node);
    if (donor[i]) {
      w[node] = 0.25;
      ++donors;
    } else {
      ++takers;
    }
  }
  if (donors == 0 || takers == 0) return {};
  return w;
}

// Greedy upgrades after the passes, where the shares still leave bytes on the table: a track
// whose bytes fall when its tolerance doubles (a float track just under the 16-bit step, say)
// gets that tolerance alone if the full pose still holds within kTarget of every bound. Tried in
// order of bytes saved, for savings of at least 2 % of the animation, at most kPromotions times.
int promote(const Compressor& comp, const std::vector<double>& bound, Pass& pass) {
  const std::size_t tracks = comp.cleaned.size();
  std::vector<Candidate> looser(tracks);
  std::vector<std::size_t> saving(tracks, 0);
  auto bytes = [](const Candidate& c) { return encoded_bytes(c.write.times.size(), c.encoding); };
  detail::parallel_items(tracks, comp.options.jobs, [&](std::size_t i) {
    const Candidate& c = pass.cands[i];
    if (c.tolerance_rad <= 0.0 || c.dropped) return;
    looser[i] = comp.compress_one(i, 2.0 * c.tolerance_rad);
    if (bytes(looser[i]) < bytes(c)) saving[i] = bytes(c) - bytes(looser[i]);
  });
  std::vector<std::size_t> order;
  const std::size_t total = stored_bytes(pass.cands);
  for (std::size_t i = 0; i < tracks; ++i)
    if (saving[i] > 0 && 50 * saving[i] >= total) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return saving[a] > saving[b]; });
  if (order.size() > kPromotions) order.resize(kPromotions);
  int evaluations = 0;
  for (std::size_t i : order) {
    std::vector<Candidate> trial = pass.cands;
    trial[i] = looser[i];
    if (stored_bytes(trial) >= stored_bytes(pass.cands)) continue;
    ++evaluations;
    if (!within(object_mm(comp.measure(trial, 0.0)), bound, kTarget)) continue;
    pass.tols[static_cast<std::size_t>(comp.anim.rotations[i].node)].angle_rad =
        looser[i].tolerance_rad;
    pass.cands = std::move(trial);
  }
  return evaluations;
}

}  // namespace

double final_grid_hz(const Animation&) { return kFinalGridHz; }

std::string budget_key(const CleanOptions& o) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "max_error_mm=%.9g;shell_mm=%.9g;player=%s;quantize=%s;reduce=%d;meshopt=%d;"
                "shared_times=%d;metric=%d",
                o.max_error_mm, o.shell_mm, to_string(o.player), to_string(o.quantize),
                o.reduce ? 1 : 0, o.write.meshopt ? 1 : 0, o.shared_times ? 1 : 0, kMetricVersion);
  std::string key = buf;
  for (const auto& [name, mm] : o.joint_error_mm) {
    std::snprintf(buf, sizeof buf, "%.9g", mm);
    key += ";joint:" + name + "=" + buf;
  }
  return key;
}

std::vector<double> node_bounds_mm(std::size_t nodes, double max_error_mm,
                                   const std::vector<std::pair<int, double>>& node_error_mm) {
  std::vector<double> b(nodes, max_error_mm);
  for (const auto& [node, mm] : node_error_mm)
    if (node >= 0 && static_cast<std::size_t>(node) < nodes) b[static_cast<std::size_t>(node)] = mm;
  return b;
}

std::vector<NodeError> measure_for_player(const Skeleton& skeleton, const Animation& anim,
                                          std::span<const RotationTrack* const> reference,
                                          std::span<const RotationTrack* const> candidate,
                                          MeasureOptions options, Player player) {
  options.reference_blend = Blend::Slerp;  // the source as a glTF player plays it
  // The players users have: three.js slerps the keys as decoded and never renormalizes, engines
  // that slerp or nlerp renormalize. Each node keeps the worst of those the player names.
  std::vector<CandidatePlay> plays;
  if (player != Player::Nlerp) plays.push_back({Blend::Slerp, true});
  if (player != Player::Nlerp) plays.push_back({Blend::Slerp, false});
  if (player != Player::Slerp) plays.push_back({Blend::Nlerp, false});
  return measure_worst(skeleton, anim, reference, candidate, options, plays);
}

AnimationOutcome compress_animation(const Skeleton& skeleton, Animation& anim,
                                    std::span<const RotationTrack> cleaned,
                                    std::span<const RotationTrack> reference,
                                    std::span<const StoredTrack> stored,
                                    const std::vector<std::pair<int, double>>& node_error_mm,
                                    const CleanOptions& options) {
  const std::size_t n = skeleton.parent.size();
  BudgetOptions bo;
  bo.max_error_mm = options.max_error_mm;
  bo.shell_mm = options.shell_mm;
  bo.node_error_mm = node_error_mm;
  bo.animated.assign(n, false);
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    const int node = anim.rotations[i].node;
    if (node >= 0 && static_cast<std::size_t>(node) < n && compressible(cleaned[i]) &&
        !(i < stored.size() && stored[i].keep))
      bo.animated[static_cast<std::size_t>(node)] = true;
  }
  const std::vector<double> bound = node_bounds_mm(n, options.max_error_mm, node_error_mm);
  const Compressor comp{skeleton, anim, cleaned, reference, stored, options};

  // The equal split first; then, if some tracks store no fewer bytes with a quarter of their
  // error, a split that gives their share to the others. The pass that stores less is kept.
  Pass pass = refine_pass(skeleton, bo, bound, comp);
  int evaluations = pass.evaluations;
  if (options.reduce || options.quantize == QuantizeMode::Auto) {
    bo.weight = donor_weights(comp, pass, n);
    if (!bo.weight.empty()) {
      Pass weighted = refine_pass(skeleton, bo, bound, comp);
      evaluations += weighted.evaluations;
      if (stored_bytes(weighted.cands) < stored_bytes(pass.cands)) {
        pass = std::move(weighted);
      } else {
        bo.weight.clear();  // tighten below applies to the kept pass's split
      }
    }
  }

  evaluations += promote(comp, bound, pass);

  // The final check: the full pose on the dense grid and at 1 kHz.
  AnimationOutcome outcome;
  for (int round = 0;; ++round) {
    outcome.errors = comp.measure(pass.cands, final_grid_hz(anim));
    std::vector<double> mm = object_mm(outcome.errors);
    ++evaluations;
    if (within(mm, bound, 1.0) || round == kTightenRounds) break;
    tighten(skeleton, mm, bo, pass.tols, 0.8);
    pass.cands = comp.run(pass.tols);
  }

  outcome.budget_scale = pass.scale;
  outcome.evaluations = evaluations;
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    RotationChannel& rc = anim.rotations[i];
    Candidate& c = pass.cands[i];
    TrackOutcome t;
    t.constant = c.constant;
    t.dropped = c.dropped;
    t.tolerance_rad = c.tolerance_rad;
    t.played = c.played;
    rc.track = std::move(c.write);
    rc.encoding = c.encoding;
    rc.meshopt_bits = c.meshopt_bits;
    rc.remove = c.dropped;
    const bool kept = i < stored.size() && stored[i].keep;
    rc.compressed_at = c.tolerance_rad > 0.0 || kept ? budget_key(options) : std::string();
    outcome.tracks.push_back(std::move(t));
  }
  return outcome;
}

}  // namespace rotclean::detail
