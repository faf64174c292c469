// The hierarchy-aware error budget: how a model-space bound on every node's virtual vertices
// (--max-error-mm at --shell-mm, per-node overrides from --joint-error) becomes a local angle
// tolerance for each node's rotation track.
//
// Why a split: a rotation error at node a rotates everything below a about a's origin, so it
// moves a virtual vertex of a descendant v (or of a itself) by at most 2 sin(theta_a / 2) D_av,
// where D_av is the model-space distance from a's origin to that vertex. Applying the errors
// of v's ancestors one at a time and using the triangle inequality (distances below a are
// unchanged by the errors above it), v's vertices move by at most
//     sum over animated a on v's chain of  2 sin(theta_a / 2) k_a D_av   <=   B_v,
// where k_a = sigma_max / sigma_min of a's parent's accumulated linear part (1 unless scales are
// non-uniform) and D_av <= the model-space path length from a to v plus the shell distance
// (exact for a straight chain, pose-independent). The split gives each of the n_v animated nodes
// on v's chain an equal share B_v / n_v, so every node's tolerance is the smallest share over
// every vertex it moves: a node on a long lever, or above a tight joint, gets a tight angle.
// This is a guarantee, not an estimate; errors that do not peak together leave slack, which the
// pipeline can reclaim with a full-pose check (the final check is always the full pose) and
// `tighten` where it is exceeded.
//
// Lengths use the rest pose and the accumulated rest scale (an armature scaled by 0.01 gets the
// same model-space tolerances as one in metres). Animated scales are not modelled: the full-pose
// check covers them.
#pragma once
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "rotclean/skeleton.hpp"

namespace rotclean {

// Sum: the guaranteed split above. RootSumSquare: shares B_v / sqrt(n_v), as if errors on a
// chain were independent; optimistic, so only with a full-pose check that confirms it.
enum class SplitRule { Sum, RootSumSquare };

struct BudgetOptions {
  SplitRule rule = SplitRule::Sum;
  double max_error_mm = 0.1;  // bound for every node's virtual vertices, model space (0.1 mm)
  double shell_mm = 30.0;     // virtual vertex distance from its node, model space (30 mm)
  // Per-node bounds (node index, mm) replacing max_error_mm for that node's own vertices
  // (--joint-error NAME=MM). A tighter node tightens its ancestors through the split.
  std::vector<std::pair<int, double>> node_error_mm;
  // Nodes whose rotation may err (they have a rotation track that will be rewritten). Empty:
  // every node. Nodes that keep their rotation exactly take no share of anyone's budget.
  std::vector<bool> animated;
  // Per-node weights of the Sum split (empty: all 1): node a's share of a vertex bound B_v is
  // B_v w_a / (sum of w over v's animated chain), so the guarantee holds for any positive
  // weights. A node whose track stores no fewer bytes with less error gets a small weight, and
  // the nodes that can turn error into bytes get the rest.
  std::vector<double> weight;
};

struct NodeTolerance {
  double angle_rad = 0.0;  // local angle tolerance for the node's rotation track
  double bound_mm = 0.0;   // the bound on this node's own vertices
  int binding_node = -1;   // the vertex owner whose bound decides angle_rad
  double lever_m = 0.0;    // D of that binding constraint (model space, metres)
};

// One tolerance per skeleton node.
std::vector<NodeTolerance> split_budget(const Skeleton& skeleton, const BudgetOptions& options);

// The guaranteed bound (mm) on every node's vertices when each node's rotation is off by at most
// angle_rad[node] (0 for nodes without error): the sum above, which split_budget keeps <= B_v.
std::vector<double> object_error_bound_mm(const Skeleton& skeleton,
                                          std::span<const double> angle_rad, double shell_mm);

// Per node a, the largest chord (2 sin(angle / 2), at most 2) node a's rotation could err by
// alone with object_error_bound_mm keeping every node v it moves within slack * bound_mm[v]:
// min over v of slack * bound_mm[v] / (object_error_bound_mm's v for a chord of 1 at a), the
// same figures as one object_error_bound_mm call per node, in one walk of the hierarchy.
std::vector<double> alone_chords(const Skeleton& skeleton, std::span<const double> bound_mm,
                                 double shell_mm, double slack);

// After a full-pose check: for each node whose measured error (mm) exceeds its bound, scales the
// tolerance of every animated node on its chain by safety * bound / measured (never loosening).
// Returns the number of nodes that were over their bound.
std::size_t tighten(const Skeleton& skeleton, std::span<const double> measured_mm,
                    const BudgetOptions& options, std::vector<NodeTolerance>& tolerances,
                    double safety = 0.9);

// Measures a candidate set of tolerances: reduces every track with them and returns each node's
// max object-space error in mm over the full pose (e.g. rotclean::measure on the dense grid).
using EvaluateBudget = std::function<std::vector<double>(std::span<const NodeTolerance>)>;

struct RefinedBudget {
  std::vector<NodeTolerance> tolerances;
  std::vector<double> measured_mm;  // the evaluation of `tolerances` (empty if never evaluated)
  double scale = 1.0;               // chord scale over the Sum split that was kept
  int evaluations = 0;
};

// Verify-and-loosen: the Sum split holds whatever the keys, but errors on a chain rarely peak
// together in the worst direction, so it is pessimistic (on a 10-joint chain its tip stays ~20x
// under the bound). This scales every node's chord 2 sin(theta / 2) by one factor s >= 1,
// doubling s up to max_scale while the evaluated full pose stays within target * bound for
// every node (from s = 4: when that fails, the first bisection step tries 2 and one more step
// follows, as if doubling had started at 2), then bisecting (log scale) up to `bisections` times.
// Before each bisection step `worth_bisecting` (when set) is asked whether the step could still
// pay; it sees only the order of the evaluations (the last one that passed and the last one that
// failed bound the interval). The kept tolerances are either the Sum split itself (s = 1) or were
// evaluated within target * bound.
using WorthBisecting = std::function<bool()>;
RefinedBudget refine_budget(const Skeleton& skeleton, const BudgetOptions& options,
                            const EvaluateBudget& evaluate, double max_scale = 64.0,
                            int bisections = 3, double target = 0.95,
                            const WorthBisecting& worth_bisecting = {});

}  // namespace rotclean
