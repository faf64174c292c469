// The compression stage of `clean` (see clean_compress.hpp): how one animation's budget is
// spent. Per-track compression is clean_tracks.cpp's; here, per animation:
//   1. the guaranteed split turns the model-space bounds into a local angle tolerance per node;
//   2. refine_budget loosens all tolerances by one factor while the full pose holds (bisecting
//      only while the interval could still save bytes), and loosen goes on node by node where
//      a subtree has slack and the looser tracks store less (a pass);
//   3. a second pass weighs down the nodes whose error buys no bytes, and the smaller pass is
//      kept; greedy promotions then double single tracks' tolerances where that saves bytes,
//      and float tracks just under the integer step are rescued (given the tolerance their
//      integer keys need, the chains that go over tightened to pay for it: clean_rescue.cpp);
//   4. the final full pose (dense grid plus a 1 kHz grid) is checked: nodes over their bound
//      tighten their chains and everything is compressed again; float tracks left whose
//      every-key 16-bit codes store less then get them where the full pose still holds.
#include "clean_compress.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <set>

#include "clean_steering.hpp"
#include "clean_tracks.hpp"
#include "content_set.hpp"
#include "measure_subset.hpp"
#include "parallel.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/quantize.hpp"
#include "source_curve.hpp"

namespace rotclean::detail {

namespace {

constexpr double kMaxScale = 64.0;  // refine_budget's common scale: doubled up to this
constexpr int kBisections = 3;      // then bisected at most this often
// ... while the interval could still save this share of the stored bytes (the passing end's
// bytes less the failing end's: on dense noisy capture every key stays and the ends differ by
// a few bytes, and each bisection step costs a full evaluation).
constexpr double kBisectGain = 0.005;
constexpr int kTightenRounds = 4;
constexpr int kLoosenRounds = 2;
constexpr std::size_t kPromotions = 4;
constexpr double kMinTakerGain = 2.5;  // weighted over equal split tolerance, for some taker
// A tolerance set whose full pose went this far over some bound (measured / bound) stands for
// every looser set in loosening (Pass::over). Only far: near the bound a looser set's other
// path can land under it (Fox's Survey, --player both, went over at 0.98 and a looser set held).
constexpr double kFarOver = 1.25;
constexpr std::size_t kCurveCacheBytes = std::size_t{64} << 20;
// The metric the budget mark was measured with: 2 plays decoded keys as three.js does (length
// errors count). Files marked under an older metric are compressed again, not kept.
constexpr int kMetricVersion = 2;

}  // namespace

std::vector<double> object_mm(const std::vector<NodeError>& errors) {
  std::vector<double> mm;
  mm.reserve(errors.size());
  for (const NodeError& e : errors) mm.push_back(e.max_object_mm);
  return mm;
}

double worst_ratio(const std::vector<double>& measured, const std::vector<double>& bound) {
  double r = 0.0;
  for (std::size_t v = 0; v < measured.size() && v < bound.size(); ++v)
    r = std::max(r, measured[v] / bound[v]);
  return r;
}

bool within(const std::vector<double>& measured, const std::vector<double>& bound, double f) {
  for (std::size_t v = 0; v < measured.size() && v < bound.size(); ++v)
    if (measured[v] > f * bound[v]) return false;
  return true;
}

// Keys first, first + 1, ... of a written track (packed keys decoded).
void read_keys(const WrittenTrack& w, std::size_t first, std::span<glm::quat> out) {
  if (w.packed())
    w.packed()->keys(first, out);
  else
    std::copy_n(w->values.begin() + static_cast<std::ptrdiff_t>(first), out.size(), out.begin());
}

// Two written tracks' keys bit for bit, read in windows (no packed track is decoded whole).
bool same_keys(const WrittenTrack& a, const WrittenTrack& b) {
  const std::size_t n = a.keys();
  if (b.keys() != n) return false;
  if (!a.packed() && !b.packed()) return same_bytes(a->values, b->values);
  std::array<glm::quat, 256> wa, wb;
  for (std::size_t k = 0; k < n; k += wa.size()) {
    const std::size_t count = std::min(wa.size(), n - k);
    read_keys(a, k, std::span(wa.data(), count));
    read_keys(b, k, std::span(wb.data(), count));
    if (!same_bytes(std::span<const glm::quat>(wa.data(), count),
                    std::span<const glm::quat>(wb.data(), count)))
      return false;
  }
  return true;
}

// Rotation bytes the candidates store as the writer does: each distinct output and each distinct
// time input once (meshopt's compression aside).
std::size_t stored_bytes(const std::vector<Candidate>& cands) {
  ContentSet inputs;
  // Outputs by header and a fingerprint of their keys and tangents, confirmed key by key.
  std::map<std::string, std::vector<const Candidate*>> outputs;
  std::size_t bytes = 0;
  for (const Candidate& c : cands) {
    if (c.dropped) continue;
    const RotationTrack& w = *c.write;
    const std::size_t keys = w.times.size();
    Fingerprint f = c.write.packed() ? c.write.packed()->values : values_fingerprint(w.values);
    f.add(w.in_tangents.size());
    f.add(w.in_tangents.data(), w.in_tangents.size() * sizeof(glm::quat));
    f.add(w.out_tangents.size());
    f.add(w.out_tangents.data(), w.out_tangents.size() * sizeof(glm::quat));
    const std::string key = std::to_string(int(c.encoding)) + "/" + std::to_string(c.meshopt_bits) +
                            "/" + std::to_string(int(w.interpolation)) + "/" + f.bytes();
    std::vector<const Candidate*>& same = outputs[key];
    const bool seen = std::any_of(same.begin(), same.end(), [&](const Candidate* o) {
      return same_bytes(o->write->in_tangents, w.in_tangents) &&
             same_bytes(o->write->out_tangents, w.out_tangents) && same_keys(o->write, c.write);
    });
    if (!seen) {
      same.push_back(&c);
      bytes += candidate_bytes(c) - 4 * keys;
    }
    if (inputs.insert("", {bytes_of(w.times), {}, {}})) bytes += 4 * keys;
  }
  return bytes;
}

namespace {

std::vector<double> angles(std::span<const NodeTolerance> tols) {
  std::vector<double> a;
  a.reserve(tols.size());
  for (const NodeTolerance& t : tols) a.push_back(t.angle_rad);
  return a;
}

}  // namespace

bool looser_than_over(const BudgetOptions& bo, std::span<const NodeTolerance> tols,
                      const std::vector<std::vector<double>>& over) {
  return std::any_of(over.begin(), over.end(), [&](const std::vector<double>& o) {
    for (std::size_t v = 0; v < tols.size() && v < bo.animated.size(); ++v)
      if (bo.animated[v] && (v >= o.size() || tols[v].angle_rad < o[v])) return false;
    return true;
  });
}

// Per-node loosening after the common scale: that scale stops at the first node to reach its
// bound, but a node whose whole subtree still has slack can take more. Each round scales an
// animated node's chord by (its subtree's smallest bound / measured ratio)^p, evaluates the full
// pose, and keeps the result only when every node stays within kTarget of its bound.
void loosen(const Skeleton& skeleton, const BudgetOptions& bo, const std::vector<double>& bound,
            const Compressor& comp, std::vector<double> mm, std::vector<NodeTolerance>& tols,
            std::vector<Candidate>& cands, int& evaluations,
            std::vector<std::vector<double>>& over) {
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
    if (looser_than_over(bo, next, over)) {
      power *= 0.5;  // as if it had gone over: try a smaller step
      continue;
    }
    std::vector<Candidate> c = comp.run(next);
    // Bytes only fall as tolerances grow: a looser set that stores no less has nothing to buy,
    // and a smaller step from the same point would not either.
    if (stored_bytes(c) >= stored_bytes(cands)) return;
    std::vector<double> m = object_mm(comp.measure(c, 0.0));
    ++evaluations;
    if (!within(m, bound, kTarget)) {
      if (worst_ratio(m, bound) >= kFarOver) over.push_back(angles(next));
      power *= 0.5;  // too far: try a smaller step from the same point
      continue;
    }
    tols = std::move(next);
    cands = std::move(c);
    mm = std::move(m);
  }
}

namespace {

// The split bo gives, loosened by one factor (refine_budget) and then node by node (loosen)
// while the full pose stays within kTarget of every bound.
Pass refine_pass(const Skeleton& skeleton, const BudgetOptions& bo,
                 const std::vector<double>& bound, const Compressor& comp) {
  // The refinement's last passing evaluation is the one it keeps: remember its tracks.
  std::vector<Candidate> kept;
  std::vector<double> kept_tols;
  std::vector<std::vector<double>> over;
  // Stored bytes of the last evaluation that passed and of the last that failed: the bytes of
  // any scale between them lie between those (bytes only fall as tolerances grow).
  std::size_t pass_bytes = 0, fail_bytes = 0;
  EvaluateBudget evaluate = [&](std::span<const NodeTolerance> tols) {
    std::vector<Candidate> c = comp.run(tols);
    std::vector<double> mm = object_mm(comp.measure(c, 0.0));
    const bool holds = within(mm, bound, kTarget);
    (holds ? pass_bytes : fail_bytes) = stored_bytes(c);
    if (holds) {
      kept = std::move(c);
      kept_tols = angles(tols);
    } else if (worst_ratio(mm, bound) >= kFarOver) {
      over.push_back(angles(tols));
    }
    return mm;
  };
  const WorthBisecting worth = [&] {
    return pass_bytes == 0 || fail_bytes == 0 ||
           static_cast<double>(pass_bytes - std::min(pass_bytes, fail_bytes)) >
               kBisectGain * static_cast<double>(pass_bytes);
  };
  const RefinedBudget refined =
      refine_budget(skeleton, bo, evaluate, kMaxScale, kBisections, kTarget, worth);
  Pass pass;
  pass.tols = refined.tolerances;
  pass.scale = refined.scale;
  pass.evaluations = refined.evaluations;
  bool same = kept_tols.size() == pass.tols.size();
  for (std::size_t v = 0; same && v < pass.tols.size(); ++v)
    same = kept_tols[v] == pass.tols[v].angle_rad;
  pass.cands = same ? std::move(kept) : comp.run(pass.tols);
  pass.over = std::move(over);
  if (!refined.measured_mm.empty())
    loosen(skeleton, bo, bound, comp, refined.measured_mm, pass.tols, pass.cands, pass.evaluations,
           pass.over);
  return pass;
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
    // Only whether it stores no more is asked.
    std::size_t at_least = 0;
    const std::optional<Candidate> tight =
        comp.compress_within(i, 0.25 * c.tolerance_rad, candidate_bytes(c), at_least);
    donor[i] = tight && candidate_bytes(*tight) <= candidate_bytes(c);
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

// The largest factor by which the weighted split raises an animated, full-weight node's
// tolerance over the equal split.
double max_taker_gain(const Skeleton& skeleton, const BudgetOptions& weighted) {
  BudgetOptions equal = weighted;
  equal.weight.clear();
  const std::vector<NodeTolerance> a = split_budget(skeleton, equal);
  const std::vector<NodeTolerance> b = split_budget(skeleton, weighted);
  double gain = 1.0;
  for (std::size_t v = 0; v < a.size() && v < weighted.weight.size(); ++v)
    if (weighted.weight[v] >= 1.0 && v < weighted.animated.size() && weighted.animated[v] &&
        a[v].angle_rad > 0.0)
      gain = std::max(gain, b[v].angle_rad / a[v].angle_rad);
  return gain;
}

// Greedy upgrades after the passes, where the shares still leave bytes on the table: a track
// whose bytes fall when its tolerance doubles (a float track just under the 16-bit step, say)
// gets that tolerance alone if the full pose still holds within kTarget of every bound. Tried in
// order of bytes saved, for savings of at least 2 % of the animation, at most kPromotions times.
int promote(const Compressor& comp, const std::vector<double>& bound, Pass& pass) {
  const std::size_t tracks = comp.cleaned.size();
  std::vector<Candidate> looser(tracks);
  std::vector<std::size_t> saving(tracks, 0);
  const std::size_t total = stored_bytes(pass.cands);
  detail::parallel_items(tracks, comp.options.jobs, [&](std::size_t i) {
    const Candidate& c = pass.cands[i];
    if (c.tolerance_rad <= 0.0 || c.dropped) return;
    // Only a candidate that saves enough to be tried is asked for.
    const std::size_t need = std::max<std::size_t>(1, (total + 49) / 50);
    if (candidate_bytes(c) <= need) return;
    std::size_t at_least = 0;
    std::optional<Candidate> l =
        comp.compress_within(i, 2.0 * c.tolerance_rad, candidate_bytes(c) - need, at_least);
    if (!l) return;
    looser[i] = std::move(*l);
    if (candidate_bytes(looser[i]) < candidate_bytes(c))
      saving[i] = candidate_bytes(c) - candidate_bytes(looser[i]);
    if (saving[i] == 0 || 50 * saving[i] < total) looser[i] = Candidate{};  // not tried: free it
  });
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < tracks; ++i)
    if (saving[i] > 0 && 50 * saving[i] >= total) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return saving[a] > saving[b]; });
  if (order.size() > kPromotions) order.resize(kPromotions);
  int evaluations = 0;
  for (std::size_t i : order) {
    std::vector<Candidate> trial = pass.cands;
    trial[i] = looser[i];
    comp.finish(trial, !comp.options.shared_times);
    if (stored_bytes(trial) >= stored_bytes(pass.cands)) continue;
    ++evaluations;
    if (!within(object_mm(comp.measure(trial, 0.0)), bound, kTarget)) continue;
    pass.tols[static_cast<std::size_t>(comp.anim.rotations[i].node)].angle_rad =
        looser[i].tolerance_rad;
    pass.cands = std::move(trial);
  }
  return evaluations;
}

// One memo per track. The tracks' source curves stay in them between tolerances while all of
// them together hold at most kCurveCacheBytes (a long clip builds them again at every call:
// about 200 bytes a key).
std::vector<CompressMemo> make_memos(std::span<const RotationTrack> cleaned,
                                     const CleanOptions& options) {
  std::vector<CompressMemo> memos(cleaned.size());
  const int sub = std::max(4, options.measure_subdivisions);
  std::size_t bytes = 0;
  for (const RotationTrack& t : cleaned)
    if (t.interpolation == Interpolation::Linear) bytes += source_curve_bytes(t.times.size(), sub);
  for (CompressMemo& m : memos) m.keep_curve = bytes <= kCurveCacheBytes;
  return memos;
}

// The final check: the full pose on the dense grid and at 1 kHz; nodes over their bound tighten
// their chains and everything is compressed again, up to kTightenRounds times. `errors` holds
// the last measurement. Returns the evaluations made.
int final_check(const Skeleton& skeleton, const BudgetOptions& bo, const std::vector<double>& bound,
                const Compressor& comp, Pass& pass, std::vector<NodeError>& errors) {
  int evaluations = 0;
  for (int round = 0;; ++round) {
    errors = comp.measure(pass.cands, kFinalGridHz);
    std::vector<double> mm = object_mm(errors);
    ++evaluations;
    if (within(mm, bound, 1.0) || round == kTightenRounds) return evaluations;
    tighten(skeleton, mm, bo, pass.tols, 0.8);
    pass.cands = comp.run(pass.tols);
  }
}

// The pass's tracks into anim.rotations (tracks, encodings, meshopt bits, remove flags and the
// budget mark) and their outcomes into `outcome`.
void write_back(Animation& anim, Pass& pass, std::span<const StoredTrack> stored,
                const CleanOptions& options, AnimationOutcome& outcome) {
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    RotationChannel& rc = anim.rotations[i];
    Candidate& c = pass.cands[i];
    TrackOutcome t;
    t.constant = c.constant;
    t.dropped = c.dropped;
    t.tolerance_rad = c.tolerance_rad;
    t.played = std::move(c.decoded);  // no copy of the written track, a long clip's keys
    rc.track = c.write.take();
    rc.encoding = c.encoding;
    rc.meshopt_bits = c.meshopt_bits;
    rc.remove = c.dropped;
    const bool kept = i < stored.size() && stored[i].keep;
    rc.compressed_at = c.tolerance_rad > 0.0 || kept ? budget_key(options) : std::string();
    outcome.tracks.push_back(std::move(t));
  }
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
                                          MeasureOptions options, Player player,
                                          std::span<const char> nodes) {
  return measure_for_player(skeleton, anim, reference, played_tracks(candidate), options, player,
                            nodes);
}

std::vector<NodeError> measure_for_player(const Skeleton& skeleton, const Animation& anim,
                                          std::span<const RotationTrack* const> reference,
                                          std::span<const PlayedTrack> candidate,
                                          MeasureOptions options, Player player,
                                          std::span<const char> nodes) {
  options.reference_blend = Blend::Slerp;  // the source as a glTF player plays it
  // The players users have: three.js slerps the keys as decoded and never renormalizes, engines
  // that slerp or nlerp renormalize. Each node keeps the worst of those the player names.
  std::vector<CandidatePlay> plays;
  if (player != Player::Nlerp) plays.push_back({Blend::Slerp, true});
  if (player != Player::Nlerp) plays.push_back({Blend::Slerp, false});
  if (player != Player::Slerp) plays.push_back({Blend::Nlerp, false});
  return detail::measure_worst(skeleton, anim, reference, candidate, options, plays, nodes);
}

AnimationOutcome compress_animation(const Skeleton& skeleton, Animation& anim,
                                    std::span<const RotationTrack> cleaned,
                                    std::span<const RotationTrack* const> reference,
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
  std::vector<CompressMemo> memos = make_memos(cleaned, options);
  Compressor::MeasureMemo measured;
  const Compressor comp{skeleton, anim, cleaned, reference, stored, options, memos, &measured};

  // The equal split first; then, if some tracks store no fewer bytes with a quarter of their
  // error, a split that gives their share to the others. The pass that stores less is kept.
  Pass pass = refine_pass(skeleton, bo, bound, comp);
  int evaluations = pass.evaluations;
  // Both reallocations compress single tracks on their own, which --shared-times does not.
  const bool reallocate =
      !options.shared_times && (options.reduce || options.quantize == QuantizeMode::Auto);
  if (reallocate) {
    bo.weight = donor_weights(comp, pass, n);
    // The second pass costs as much as the first: run it only where the weights at least
    // double some taker's share (below that it bought nothing on any rig tried).
    if (!bo.weight.empty() && max_taker_gain(skeleton, bo) < kMinTakerGain) bo.weight.clear();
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

  if (reallocate) evaluations += promote(comp, bound, pass);
  if (reallocate && options.quantize == QuantizeMode::Auto)
    evaluations += rescue_floats(skeleton, bo, bound, comp, pass);

  AnimationOutcome outcome;
  evaluations += final_check(skeleton, bo, bound, comp, pass, outcome.errors);
  if (reallocate && options.quantize == QuantizeMode::Auto &&
      within(object_mm(outcome.errors), bound, 1.0))
    evaluations += integer_fallback(comp, bound, pass, outcome.errors);
  outcome.budget_scale = pass.scale;
  outcome.evaluations = evaluations;
  write_back(anim, pass, stored, options, outcome);
  return outcome;
}

}  // namespace rotclean::detail
