// Float tracks moved to integers (clean_steering.hpp): the rescue before the final check, where a
// float track just under the integer step gets the tolerance its integer keys need and the
// chains that go over pay for it, and the fallback after it, where a float track's every-key
// 16-bit codes are tried as they are.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <set>

#include "clean_steering.hpp"
#include "parallel.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/quantize.hpp"

namespace rotclean::detail {

namespace {

constexpr int kRescueSteps = 10;  // rescue tolerances up to 2^5 = 32 times a float track's own
constexpr std::size_t kRescueSingles = 3;
constexpr std::size_t kRescueLeaveOneOut = 6;
constexpr double kRescueSlack = 2.0;
constexpr double kRescueGain = 0.98;  // a tighter f must cut the worst ratio by 2 % to go on
constexpr int kRescueRounds = 4;
constexpr double kRescueSafety = 0.93;        // tighten to 93 % of a bound, under kTarget
constexpr int kRescueIdleRounds = 6;          // extra rounds whose tightening changed nothing
constexpr std::size_t kFallbackSingles = 16;  // integer_fallback's tracks tried one by one

// Float tracks whose stored bytes would halve at a looser tolerance (the integer encodings need
// a track-specific tolerance: the code search's worst key, length error included). Per such
// track, the first tolerance on a grid of steps of sqrt(2) (up to kRescueSpan times its own)
// that stores it in integers with fewer bytes, and that candidate.
struct Rescue {
  std::size_t track = 0;
  Candidate looser;
  std::size_t saving = 0;
};

// Per node, the largest tolerance it could take if it alone erred, the split's guaranteed bound
// allowing kRescueSlack times every vertex bound (the bound is a sum over the chain, exact for a
// straight chain; a rescue beyond it cannot hold however the others are tightened).
std::vector<double> alone_limits_rad(const Skeleton& skeleton, const std::vector<double>& bound,
                                     double shell_mm) {
  std::vector<double> limit = alone_chords(skeleton, bound, shell_mm, kRescueSlack);
  for (double& l : limit) l = 2.0 * std::asin(0.5 * l);
  return limit;
}

std::vector<Rescue> find_rescues(const Compressor& comp, const Pass& pass,
                                 const std::vector<double>& bound) {
  const std::size_t tracks = comp.cleaned.size();
  std::vector<Rescue> found(tracks);
  const std::vector<double> limits = alone_limits_rad(comp.skeleton, bound, comp.options.shell_mm);
  detail::parallel_items(tracks, comp.options.jobs, [&](std::size_t i) {
    const Candidate& c = pass.cands[i];
    if (c.encoding != Encoding::Float || c.tolerance_rad <= 0.0 || c.dropped || c.constant) return;
    const double limit = limits[static_cast<std::size_t>(comp.anim.rotations[i].node)];
    for (int k = 1; k <= kRescueSteps; ++k) {
      const double tol = c.tolerance_rad * std::pow(2.0, 0.5 * k);
      if (tol > std::sqrt(2.0) * limit) return;  // the step before it failed
      Candidate l = comp.compress_one(i, tol);
      if (l.encoding == Encoding::Float || candidate_bytes(l) >= candidate_bytes(c)) continue;
      const std::size_t saving = candidate_bytes(c) - candidate_bytes(l);
      found[i] = Rescue{i, std::move(l), saving};
      return;
    }
  });
  std::vector<Rescue> out;
  for (Rescue& r : found)
    if (r.saving > 0) out.push_back(std::move(r));
  std::stable_sort(out.begin(), out.end(),
                   [](const Rescue& a, const Rescue& b) { return a.saving > b.saving; });
  return out;
}

// The pass's tolerances with the nodes of `set` at least at their rescue tolerance.
std::vector<NodeTolerance> with_rescues(const Compressor& comp, std::vector<NodeTolerance> tols,
                                        const std::vector<const Rescue*>& set) {
  for (const Rescue* r : set) {
    const auto node = static_cast<std::size_t>(comp.anim.rotations[r->track].node);
    tols[node].angle_rad = std::max(tols[node].angle_rad, r->looser.tolerance_rad);
  }
  return tols;
}

// The sets of rescues tried, in order: every one at once; then all but one (the one left out may
// be the one whose own error the others cannot pay for), for a few rescues; then one at a time.
std::vector<std::vector<const Rescue*>> rescue_sets(const std::vector<Rescue>& rescues) {
  std::vector<std::vector<const Rescue*>> sets(1);
  for (const Rescue& r : rescues) sets[0].push_back(&r);
  if (rescues.size() > 2 && rescues.size() <= kRescueLeaveOneOut)
    for (std::size_t out = rescues.size(); out-- > 0;) {
      sets.emplace_back();
      for (std::size_t k = 0; k < rescues.size(); ++k)
        if (k != out) sets.back().push_back(&rescues[k]);
    }
  if (rescues.size() > 1)
    for (std::size_t k = 0; k < rescues.size() && k < kRescueSingles; ++k)
      sets.push_back({&rescues[k]});
  return sets;
}

}  // namespace

// Joint reallocation at the integer step: a float track just under it cannot be promoted alone
// when the full pose has no slack, so it is given its rescue tolerance and the chains of the
// nodes that go over their bound are tightened (the rescued nodes excepted) until the full pose
// holds within kTarget, the trial stops storing fewer bytes, or tightening stops paying (the
// worst ratio falls by less than 2 %). First every rescuable track at once, then one by one; a
// kept trial is loosened again.
int rescue_floats(const Skeleton& skeleton, const BudgetOptions& bo,
                  const std::vector<double>& bound, const Compressor& comp, Pass& pass) {
  const std::vector<Rescue> rescues = find_rescues(comp, pass, bound);
  if (rescues.empty()) return 0;
  const std::vector<std::vector<const Rescue*>> sets = rescue_sets(rescues);
  int evaluations = 0;
  std::set<std::size_t> done;
  for (const auto& set : sets) {
    if (std::any_of(set.begin(), set.end(), [&](const Rescue* r) { return done.count(r->track); }))
      continue;
    const std::size_t before = stored_bytes(pass.cands);
    std::vector<NodeTolerance> tols = with_rescues(comp, pass.tols, set);
    double last = kHuge;
    for (int round = 0, idle = 0; round < kRescueRounds + idle; ++round) {
      std::vector<Candidate> trial = comp.run(tols);
      if (stored_bytes(trial) >= before) break;
      ++evaluations;
      std::vector<double> mm = object_mm(comp.measure(trial, 0.0));
      const double ratio = worst_ratio(mm, bound);
      // Within kTarget it is kept and loosened; between kTarget and the bound, the final check's
      // own grid decides, and it is kept as it is.
      const bool holds = ratio <= kTarget;
      bool final_holds = false;
      if (!holds && ratio <= 1.0) {
        ++evaluations;
        final_holds = within(object_mm(comp.measure(trial, kFinalGridHz)), bound, 1.0);
      }
      if (holds || final_holds) {
        pass.tols = std::move(tols);
        pass.cands = std::move(trial);
        for (const Rescue* r : set) done.insert(r->track);
        if (holds)
          loosen(skeleton, bo, bound, comp, std::move(mm), pass.tols, pass.cands, evaluations,
                 pass.over);
        break;
      }
      // Tightening that changed no track's storage (tracks at their encoding's floor, which only
      // a further step pushes over) is not a round that failed to pay: it goes on, a few times.
      if (ratio == last && idle < kRescueIdleRounds) {
        ++idle;
      } else if (ratio > kRescueGain * last) {
        break;
      }
      last = ratio;
      tighten(skeleton, mm, bo, tols, kRescueSafety);
      tols = with_rescues(comp, std::move(tols), set);
    }
  }
  return evaluations;
}

// After the final check: its tightening rounds (and a split that gives a node less than the
// 16-bit step) can leave a track in floats whose every-key 16-bit codes store fewer bytes, which
// makes a looser budget store more than a tighter one. Such tracks get those codes, all at once
// and then (up to kFallbackSingles) one by one from the largest saving, where the full pose still
// holds on the final grid.
// A track whose codes err more than it could take alone (alone_limits_rad) is not tried.
int integer_fallback(const Compressor& comp, const std::vector<double>& bound, Pass& pass,
                     std::vector<NodeError>& errors) {
  const std::size_t tracks = comp.cleaned.size();
  std::vector<std::optional<Candidate>> alt(tracks);
  std::vector<std::size_t> saving(tracks, 0);
  const std::vector<double> limits = alone_limits_rad(comp.skeleton, bound, comp.options.shell_mm);
  detail::parallel_items(tracks, comp.options.jobs, [&](std::size_t i) {
    const Candidate& c = pass.cands[i];
    if (c.encoding != Encoding::Float || c.constant || c.dropped || c.tolerance_rad <= 0.0 ||
        (i < comp.stored.size() && comp.stored[i].keep))
      return;
    auto found = comp.every_key_int16(i);
    if (!found || candidate_bytes(found->first) >= candidate_bytes(c)) return;
    if (found->second > limits[static_cast<std::size_t>(comp.anim.rotations[i].node)]) return;
    found->first.tolerance_rad = c.tolerance_rad;
    saving[i] = candidate_bytes(c) - candidate_bytes(found->first);
    alt[i] = std::move(found->first);
  });
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < tracks; ++i)
    if (alt[i]) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return saving[a] > saving[b]; });
  std::vector<std::vector<std::size_t>> sets;
  if (!order.empty()) sets.push_back(order);
  for (std::size_t k = 0; order.size() > 1 && k < order.size() && k < kFallbackSingles; ++k)
    sets.push_back({order[k]});
  int evaluations = 0;
  for (const std::vector<std::size_t>& set : sets) {
    std::vector<Candidate> trial = pass.cands;
    for (std::size_t i : set)
      if (trial[i].encoding == Encoding::Float) trial[i] = *alt[i];
    comp.finish(trial, !comp.options.shared_times);
    if (stored_bytes(trial) >= stored_bytes(pass.cands)) continue;
    ++evaluations;
    std::vector<NodeError> e = comp.measure(trial, kFinalGridHz);
    if (!within(object_mm(e), bound, 1.0)) continue;
    pass.cands = std::move(trial);
    errors = std::move(e);
  }
  return evaluations;
}

}  // namespace rotclean::detail
