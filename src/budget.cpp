// The hierarchy-aware budget split (see budget.hpp for the bound it keeps).
#include "rotclean/budget.hpp"

#include <algorithm>
#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <limits>

#include "reduce_math.hpp"

namespace rotclean {

using reduce_detail::kPi;

namespace {

// Upper bound on the largest singular value: sqrt of the max absolute row sum of L^T L (exact
// for a rotation times a diagonal scale, the common case).
double sigma_max(const glm::dmat3& l) {
  const glm::dmat3 m = glm::transpose(l) * l;
  double worst = 0.0;
  for (int r = 0; r < 3; ++r)
    worst = std::max(worst, std::abs(m[0][r]) + std::abs(m[1][r]) + std::abs(m[2][r]));
  return std::sqrt(worst);
}

// Model-space facts of the rest pose that the bound needs, per node.
struct Levers {
  std::vector<double> edge_m;  // model-space length of the node's translation (parent to node)
  std::vector<double> kappa;   // sigma_max / sigma_min of the parent's accumulated linear part
};

Levers rest_levers(const Skeleton& s) {
  const std::size_t n = s.parent.size();
  Levers out{std::vector<double>(n, 0.0), std::vector<double>(n, 1.0)};
  std::vector<glm::dmat3> world(n, glm::dmat3(1.0));
  for (int i : s.order) {
    const int p = s.parent[i];
    const glm::dmat3 lp = p < 0 ? glm::dmat3(1.0) : world[p];
    glm::dmat3 local;
    glm::dvec3 t;
    if (s.has_matrix[i]) {
      local = glm::dmat3(s.matrix[i]);
      t = glm::dvec3(s.matrix[i][3]);
    } else {
      local = glm::mat3_cast(s.rest_rotation[i]);
      for (int c = 0; c < 3; ++c) local[c] *= s.rest_scale[i][c];
      t = s.rest_translation[i];
    }
    world[i] = lp * local;
    const double smax = sigma_max(lp);
    out.edge_m[i] = smax * glm::length(t);
    const double det = std::abs(glm::determinant(lp));
    const double smin = det > 1e-300 ? 1.0 / sigma_max(glm::inverse(lp)) : 0.0;
    out.kappa[i] = smin > 0.0 ? smax / smin : std::numeric_limits<double>::infinity();
  }
  return out;
}

// Calls f(a, D_av) for v and each of its ancestors a, D_av being the path-length bound from a's
// origin to v's virtual vertices.
template <class F>
void for_chain(const Skeleton& s, const Levers& levers, int v, double shell_m, F&& f) {
  double d = shell_m;
  for (int a = v; a >= 0; a = s.parent[a]) {
    f(a, d);
    d += levers.edge_m[a];
  }
}

std::vector<double> node_bounds_m(std::size_t n, const BudgetOptions& options) {
  std::vector<double> b(n, options.max_error_mm * 1e-3);
  for (const auto& [node, mm] : options.node_error_mm)
    if (node >= 0 && static_cast<std::size_t>(node) < n) b[node] = mm * 1e-3;
  return b;
}

bool is_animated(const BudgetOptions& options, int node) {
  return options.animated.empty() ||
         (static_cast<std::size_t>(node) < options.animated.size() && options.animated[node]);
}

double weight_of(const BudgetOptions& options, int node) {
  const auto a = static_cast<std::size_t>(node);
  return a < options.weight.size() && options.weight[a] > 0.0 ? options.weight[a] : 1.0;
}

}  // namespace

std::vector<NodeTolerance> split_budget(const Skeleton& skeleton, const BudgetOptions& options) {
  const std::size_t n = skeleton.parent.size();
  const Levers levers = rest_levers(skeleton);
  const std::vector<double> bound = node_bounds_m(n, options);
  const double shell_m = options.shell_mm * 1e-3;
  // chord[a] = 2 sin(theta_a / 2): displacement per metre of lever.
  std::vector<double> chord(n, 2.0);
  std::vector<NodeTolerance> out(n);
  for (std::size_t v = 0; v < n; ++v) {
    out[v].bound_mm = bound[v] * 1e3;
    int shares = 0;
    double weights = 0.0;
    for_chain(skeleton, levers, static_cast<int>(v), shell_m, [&](int a, double) {
      shares += is_animated(options, a);
      if (is_animated(options, a)) weights += weight_of(options, a);
    });
    const bool sum = options.rule == SplitRule::Sum;
    for_chain(skeleton, levers, static_cast<int>(v), shell_m, [&](int a, double d) {
      // Sum: the share w_a / sum w (1 / n with equal weights); RootSumSquare: 1 / sqrt(n).
      const double share = sum ? (weights > 0.0 ? weight_of(options, a) / weights : 1.0)
                               : 1.0 / std::sqrt(std::max(shares, 1));
      const double c = bound[v] * share / (levers.kappa[a] * d);
      if (c < chord[a]) {
        chord[a] = c;
        out[a].binding_node = static_cast<int>(v);
        out[a].lever_m = d;
      }
    });
  }
  for (std::size_t a = 0; a < n; ++a)
    out[a].angle_rad = chord[a] >= 2.0 ? kPi : 2.0 * std::asin(0.5 * chord[a]);
  return out;
}

std::vector<double> object_error_bound_mm(const Skeleton& skeleton,
                                          std::span<const double> angle_rad, double shell_mm) {
  const std::size_t n = skeleton.parent.size();
  const Levers levers = rest_levers(skeleton);
  std::vector<double> out(n, 0.0);
  for (std::size_t v = 0; v < n; ++v) {
    double sum = 0.0;
    for_chain(skeleton, levers, static_cast<int>(v), shell_mm * 1e-3, [&](int a, double d) {
      const double theta = static_cast<std::size_t>(a) < angle_rad.size() ? angle_rad[a] : 0.0;
      if (theta > 0.0) sum += 2.0 * std::sin(0.5 * std::min(theta, kPi)) * levers.kappa[a] * d;
    });
    out[v] = sum * 1e3;
  }
  return out;
}

std::vector<double> alone_chords(const Skeleton& skeleton, std::span<const double> bound_mm,
                                 double shell_mm, double slack) {
  const std::size_t n = skeleton.parent.size();
  const Levers levers = rest_levers(skeleton);
  // object_error_bound_mm's one term for a rotation of pi / 3 (a chord of 1, up to rounding).
  const double unit_chord = 2.0 * std::sin(0.5 * std::min(kPi / 3.0, kPi));
  std::vector<double> chord(n, 2.0);
  for (std::size_t v = 0; v < n && v < bound_mm.size(); ++v)
    for_chain(skeleton, levers, static_cast<int>(v), shell_mm * 1e-3, [&](int a, double d) {
      const double unit = unit_chord * levers.kappa[a] * d * 1e3;
      if (unit > 0.0) chord[a] = std::min(chord[a], slack * bound_mm[v] / unit);
    });
  return chord;
}

std::size_t tighten(const Skeleton& skeleton, std::span<const double> measured_mm,
                    const BudgetOptions& options, std::vector<NodeTolerance>& tolerances,
                    double safety) {
  const std::size_t n = std::min(skeleton.parent.size(), tolerances.size());
  const std::vector<double> bound = node_bounds_m(n, options);
  std::vector<double> factor(n, 1.0);
  std::size_t over = 0;
  for (std::size_t v = 0; v < n && v < measured_mm.size(); ++v) {
    const double b = bound[v] * 1e3;
    if (!(measured_mm[v] > b)) continue;
    ++over;
    const double f = safety * b / measured_mm[v];
    for (int a = static_cast<int>(v); a >= 0; a = skeleton.parent[a])
      if (is_animated(options, a)) factor[a] = std::min(factor[a], f);
  }
  for (std::size_t a = 0; a < n; ++a) tolerances[a].angle_rad *= factor[a];
  return over;
}

namespace {

bool within(const std::vector<double>& measured, const std::vector<double>& bound_m, double target,
            std::vector<bool>* over) {
  bool ok = true;
  for (std::size_t v = 0; v < bound_m.size() && v < measured.size(); ++v) {
    const bool bad = measured[v] > target * bound_m[v] * 1e3;
    if (over) (*over)[v] = bad;
    ok = ok && !bad;
  }
  return ok;
}

}  // namespace

RefinedBudget refine_budget(const Skeleton& skeleton, const BudgetOptions& options,
                            const EvaluateBudget& evaluate, double max_scale, int bisections,
                            double target, const WorthBisecting& worth_bisecting) {
  const std::size_t n = skeleton.parent.size();
  const std::vector<double> bound = node_bounds_m(n, options);
  BudgetOptions sure = options;
  sure.rule = SplitRule::Sum;
  const std::vector<NodeTolerance> base = split_budget(skeleton, sure);
  auto scaled = [&](double s) {
    std::vector<NodeTolerance> t = base;
    for (NodeTolerance& nt : t) {
      const double chord = std::min(2.0, s * 2.0 * std::sin(0.5 * nt.angle_rad));
      nt.angle_rad = chord >= 2.0 ? kPi : 2.0 * std::asin(0.5 * chord);
    }
    return t;
  };
  RefinedBudget out;
  out.tolerances = base;
  auto passes = [&](double s) {
    std::vector<NodeTolerance> t = scaled(s);
    std::vector<double> measured = evaluate(t);
    ++out.evaluations;
    if (!within(measured, bound, target, nullptr)) return false;
    out.tolerances = std::move(t);
    out.measured_mm = std::move(measured);
    out.scale = s;
    return true;
  };
  double good = 1.0, bad = 0.0;
  // Doubling starts at 4, which most rigs pass (their scales end between 4 and 8): a trial of 2
  // that 4 would supersede is saved. When 4 already fails, the first bisection step tries 2 and
  // one more step follows, so the trials after it are exactly those doubling from 2 makes.
  const double first = max_scale >= 4.0 ? 4.0 : 2.0;
  int steps = bisections;
  // Powers of two times `first`, counted in integers (exact either way; a float counter is not).
  for (int k = 0; std::ldexp(first, k) <= max_scale; ++k) {
    const double s = std::ldexp(first, k);
    if (!passes(s)) {
      bad = s;
      if (s == first && first > 2.0) ++steps;
      break;
    }
    good = s;
  }
  for (int i = 0; bad > 0.0 && i < steps; ++i) {
    if (worth_bisecting && !worth_bisecting()) break;
    const double mid = std::sqrt(good * bad);
    if (passes(mid)) {
      good = mid;
    } else {
      bad = mid;
    }
  }
  return out;
}

}  // namespace rotclean
