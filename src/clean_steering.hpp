// What the compression stage's steps share (private to the library): clean_compress.cpp spends
// an animation's budget (refinement, loosening, promotions, the final check) and
// clean_rescue.cpp moves float tracks to integers where the full pose allows it; both work on a
// Pass and measure through a Compressor (clean_tracks.hpp).
#pragma once
#include <cstddef>
#include <span>
#include <vector>

#include "clean_tracks.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean::detail {

inline constexpr double kTarget = 0.95;       // steering keeps the full pose within 95 % of a bound
inline constexpr double kFinalGridHz = 1000;  // the final check also samples on a 1 kHz grid
inline constexpr double kHuge = 1e30;

// One way of spending the budget: the tracks and tolerances refinement and loosening kept.
struct Pass {
  std::vector<Candidate> cands;
  std::vector<NodeTolerance> tols;
  double scale = 1.0;
  int evaluations = 0;
  // Per-node angles of tolerance sets whose full pose went far over some bound. A set at least
  // as loose at every animated node is taken to go over too (the refinement's bisection assumes
  // as much: error grows with tolerance), so loosening does not try it.
  std::vector<std::vector<double>> over;
};

// Each node's largest object-space error in mm.
std::vector<double> object_mm(const std::vector<NodeError>& errors);
// The largest measured / bound over the nodes.
double worst_ratio(const std::vector<double>& measured, const std::vector<double>& bound);
// Whether every node's measured error is within f times its bound.
bool within(const std::vector<double>& measured, const std::vector<double>& bound, double f);

// Rotation bytes the candidates store as the writer does: each distinct output and each
// distinct time input once (meshopt's compression aside).
std::size_t stored_bytes(const std::vector<Candidate>& cands);

// Whether `tols` is at least as loose as one of the sets in `over` at every animated node.
bool looser_than_over(const BudgetOptions& bo, std::span<const NodeTolerance> tols,
                      const std::vector<std::vector<double>>& over);

// Per-node loosening of `tols` where a subtree has slack (see clean_compress.cpp); `mm` is the
// evaluation of `cands`. Sets looser than one in `over` are not tried; those that go over join
// it.
void loosen(const Skeleton& skeleton, const BudgetOptions& bo, const std::vector<double>& bound,
            const Compressor& comp, std::vector<double> mm, std::vector<NodeTolerance>& tols,
            std::vector<Candidate>& cands, int& evaluations,
            std::vector<std::vector<double>>& over);

// Float tracks just under the integer step given their rescue tolerance, the chains that go
// over tightened to pay for it (before the final check). Returns the evaluations made.
int rescue_floats(const Skeleton& skeleton, const BudgetOptions& bo,
                  const std::vector<double>& bound, const Compressor& comp, Pass& pass);

// After a final check that held (`errors`): float tracks whose every-key 16-bit codes store
// fewer bytes get them where the full pose still holds; `errors` follows. Returns the
// evaluations made.
int integer_fallback(const Compressor& comp, const std::vector<double>& bound, Pass& pass,
                     std::vector<NodeError>& errors);

}  // namespace rotclean::detail
