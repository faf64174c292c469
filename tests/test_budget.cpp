// The hierarchy-aware budget against independent forward kinematics written here (GLM matrices
// and quaternions, no rotclean skeleton code): a 10-joint chain whose joints all hold a local
// tolerance while the tip breaks the object-space bound, which the split fixes; the bound's
// guarantee under random errors on random scaled trees; scale invariance; --joint-error.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/ext/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <random>
#include <vector>

#include "reduce_reference.hpp"
#include "rotclean/budget.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {
namespace {

using test::kPi;
using test::RefPlayer;
using test::to_dq;

Skeleton make(const std::vector<int>& parent, const std::vector<glm::dvec3>& translation) {
  Skeleton s;
  const std::size_t n = parent.size();
  s.parent = parent;
  for (std::size_t i = 0; i < n; ++i) s.order.push_back(int(i));  // parents come first here
  s.has_matrix.assign(n, false);
  s.matrix.assign(n, glm::dmat4(1.0));
  s.rest_rotation.assign(n, glm::dquat(1.0, 0.0, 0.0, 0.0));
  s.rest_translation = translation;
  s.rest_scale.assign(n, glm::dvec3(1.0));
  return s;
}

// Model-space virtual vertices of every node (6 per node at `shell` in model space, along the
// node's local axes), for local rotations `rot`: world = parent * T * R * S.
std::vector<glm::dvec3> vertices(const Skeleton& s, const std::vector<glm::dquat>& rot,
                                 double shell) {
  const std::size_t n = s.parent.size();
  std::vector<glm::dmat4> world(n);
  std::vector<glm::dvec3> out;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dmat4 local = glm::translate(glm::dmat4(1.0), s.rest_translation[i]) *
                             glm::mat4_cast(rot[i]) * glm::scale(glm::dmat4(1.0), s.rest_scale[i]);
    world[i] = s.parent[i] < 0 ? local : world[s.parent[i]] * local;
    for (int axis = 0; axis < 3; ++axis) {
      glm::dvec4 e(0.0);
      e[axis] = 1.0;
      const double len = glm::length(glm::dvec3(world[i] * e));
      for (double sign : {-1.0, 1.0}) {
        glm::dvec4 p(0.0, 0.0, 0.0, 1.0);
        p[axis] = sign * shell / len;
        out.push_back(glm::dvec3(world[i] * p));
      }
    }
  }
  return out;
}

// Max displacement (m) of each node's vertices between two poses.
std::vector<double> displacement(const Skeleton& s, const std::vector<glm::dquat>& a,
                                 const std::vector<glm::dquat>& b, double shell) {
  const std::vector<glm::dvec3> va = vertices(s, a, shell), vb = vertices(s, b, shell);
  std::vector<double> out(s.parent.size(), 0.0);
  for (std::size_t k = 0; k < va.size(); ++k)
    out[k / 6] = std::max(out[k / 6], glm::length(va[k] - vb[k]));
  return out;
}

struct Reduced {
  std::vector<double> worst_mm;  // per node, on the grid asked
  std::size_t keys = 0;
};

// Reduces each node's track with its own tolerance and measures every node's object error by
// forward kinematics at every time of `grid`.
Reduced reduce_and_measure(const Skeleton& s, const std::vector<test::SmoothTrack>& tracks,
                           const std::vector<double>& tol, double shell,
                           const std::vector<double>& grid) {
  const std::size_t n = s.parent.size();
  std::vector<ReduceResult> red(n);
  Reduced out;
  for (std::size_t i = 0; i < n; ++i) {
    ReduceOptions o;
    o.tolerance_rad = tol[i];
    red[i] = reduce(tracks[i].times, tracks[i].values, o);
    out.keys += red[i].times.size();
  }
  out.worst_mm.assign(n, 0.0);
  for (double t : grid) {
    std::vector<glm::dquat> a(n), b(n);
    for (std::size_t i = 0; i < n; ++i) {
      a[i] = test::ref_play(tracks[i].times, tracks[i].values, t, RefPlayer::Slerp);
      b[i] = test::ref_play(red[i].times, red[i].values, t, RefPlayer::Slerp);
    }
    const std::vector<double> d = displacement(s, a, b, shell);
    for (std::size_t i = 0; i < n; ++i) out.worst_mm[i] = std::max(out.worst_mm[i], d[i] * 1e3);
  }
  return out;
}

std::vector<double> grid_1khz(double end) {
  std::vector<double> g;
  for (double t = 0.0; t <= end; t += 1e-3) g.push_back(t);
  g.push_back(end);
  return g;
}

std::vector<double> angles(std::span<const NodeTolerance> tol) {
  std::vector<double> out;
  for (const NodeTolerance& nt : tol) out.push_back(nt.angle_rad);
  return out;
}

TEST(Budget, TenJointChainTipHoldsOnlyWithTheSplit) {
  std::vector<int> parent;
  std::vector<glm::dvec3> t;
  for (int i = 0; i < 10; ++i) {
    parent.push_back(i - 1);
    t.push_back(i == 0 ? glm::dvec3(0.0) : glm::dvec3(0.0, 0.1, 0.0));  // 10 cm bones
  }
  const Skeleton s = make(parent, t);
  // Slow, densely sampled motion (60 Hz, up to 8 degrees), as a resampled clip looks.
  std::vector<test::SmoothTrack> tracks;
  for (unsigned i = 0; i < 10; ++i) tracks.push_back(test::smooth_track(40 + i, 2.0, 60.0, 8.0));
  const std::size_t keys_in = 10 * tracks[0].times.size();
  BudgetOptions options;  // 0.1 mm at 30 mm
  const double shell = options.shell_mm * 1e-3, bound_mm = options.max_error_mm;
  const std::vector<double> fine = grid_1khz(tracks[0].times.back());

  // Naive: every joint gets the angle that keeps its own vertices within 0.1 mm, and holds it
  // locally; the tip breaks the bound.
  const double local = angle_for_displacement(bound_mm * 1e-3, shell);
  const Reduced naive = reduce_and_measure(s, tracks, std::vector<double>(10, local), shell, fine);
  for (unsigned i = 0; i < 10; ++i) {
    ReduceOptions o;
    o.tolerance_rad = local;
    const ReduceResult r = reduce(tracks[i].times, tracks[i].values, o);
    EXPECT_LE(
        test::error_1khz(tracks[i].times, tracks[i].values, r.times, r.values, RefPlayer::Slerp),
        local);
  }
  EXPECT_GT(naive.worst_mm[9], 2 * bound_mm);

  // The guaranteed split: every node's vertices hold.
  const std::vector<NodeTolerance> split = split_budget(s, options);
  const Reduced sum = reduce_and_measure(s, tracks, angles(split), shell, fine);
  for (int i = 0; i < 10; ++i) EXPECT_LE(sum.worst_mm[i], bound_mm) << "node " << i;
  EXPECT_GT(sum.keys, naive.keys);
  // The root is bound by the tip, on the longest lever: 0.9 m of bones plus the shell.
  EXPECT_EQ(split[0].binding_node, 9);
  EXPECT_NEAR(split[0].lever_m, 0.93, 1e-12);
  EXPECT_NEAR(split[0].angle_rad, angle_for_displacement(bound_mm * 1e-3 / 10, 0.93), 1e-15);

  // Verify-and-loosen, measuring the full pose on the reducer's own grid (keys + 4 between);
  // the result holds on the 1 kHz grid too, with fewer keys than the guaranteed split.
  std::vector<double> coarse;
  for (std::size_t k = 0; k + 1 < tracks[0].times.size(); ++k)
    for (int m = 0; m < 5; ++m)
      coarse.push_back(tracks[0].times[k] +
                       (tracks[0].times[k + 1] - tracks[0].times[k]) * m / 5.0);
  const RefinedBudget refined = refine_budget(s, options, [&](std::span<const NodeTolerance> tol) {
    return reduce_and_measure(s, tracks, angles(tol), shell, coarse).worst_mm;
  });
  const Reduced verified = reduce_and_measure(s, tracks, angles(refined.tolerances), shell, fine);
  for (int i = 0; i < 10; ++i) EXPECT_LE(verified.worst_mm[i], bound_mm) << "node " << i;
  EXPECT_LT(verified.keys, sum.keys);
  EXPECT_GT(refined.scale, 1.0);
  std::printf(
      "10-joint chain, %zu keys in: naive tip %.3f mm, %zu keys; sum split tip %.4f mm, "
      "%zu keys; refined (x%.2f, %d evaluations) tip %.4f mm, %zu keys\n",
      keys_in, naive.worst_mm[9], naive.keys, sum.worst_mm[9], sum.keys, refined.scale,
      refined.evaluations, verified.worst_mm[9], verified.keys);
}

// A random tree of n nodes (each a child of one of the three before it, bones of 2-30 cm in
// random directions) with random rest rotations and uniform scales of 0.5 to 2, or non-uniform.
Skeleton random_scaled_tree(std::mt19937& rng, int n, bool non_uniform) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0), len(0.02, 0.3), sc(0.5, 2.0);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<int> parent{-1};
  std::vector<glm::dvec3> t{glm::dvec3(0.0)};
  for (int i = 1; i < n; ++i) {
    parent.push_back(std::uniform_int_distribution<int>(std::max(0, i - 3), i - 1)(rng));
    t.push_back(glm::normalize(glm::dvec3(uni(rng), uni(rng), uni(rng))) * len(rng));
  }
  Skeleton s = make(parent, t);
  for (int i = 0; i < n; ++i) {
    s.rest_rotation[i] = glm::normalize(glm::dquat(g(rng), g(rng), g(rng), g(rng)));
    const double u = sc(rng);
    s.rest_scale[i] = non_uniform ? glm::dvec3(sc(rng), sc(rng), sc(rng)) : glm::dvec3(u);
  }
  return s;
}

TEST(Budget, GuaranteeHoldsForRandomErrorsOnRandomScaledTrees) {
  std::mt19937 rng(17);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 14;
    const Skeleton s = random_scaled_tree(rng, n, trial % 3 == 0);  // one in three non-uniform
    BudgetOptions options;
    options.node_error_mm = {{n - 1, 0.02}};
    const std::vector<NodeTolerance> split = split_budget(s, options);
    const std::vector<double> angle = angles(split);
    const std::vector<double> bound = object_error_bound_mm(s, angle, options.shell_mm);
    for (int v = 0; v < n; ++v) EXPECT_LE(bound[v], split[v].bound_mm * (1 + 1e-9));
    // Every node off by exactly its tolerance, about a random axis: no vertex moves too far.
    for (int draw = 0; draw < 50; ++draw) {
      std::vector<glm::dquat> err(s.rest_rotation);
      for (int i = 0; i < n; ++i) {
        const glm::dvec3 axis = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        err[i] = s.rest_rotation[i] * glm::angleAxis(angle[i], axis);
      }
      const std::vector<double> d = displacement(s, s.rest_rotation, err, options.shell_mm * 1e-3);
      for (int v = 0; v < n; ++v) EXPECT_LE(d[v] * 1e3, split[v].bound_mm * (1 + 1e-9));
    }
  }
}

// alone_chords: node a erring alone by the angle of its chord keeps every vertex within slack
// times its bound, by independent forward kinematics; and its figures are exactly those of one
// object_error_bound_mm per node (the rescue's limits before they were computed in one walk).
TEST(Budget, AloneChordsHoldAloneAndMatchThePerNodeBound) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int trial = 0; trial < 12; ++trial) {
    const int n = 12;
    const Skeleton s = random_scaled_tree(rng, n, trial % 3 == 0);
    std::vector<double> bound(n);
    for (double& b : bound) b = 0.01 + 0.1 * std::abs(uni(rng));
    const double slack = trial % 2 ? 2.0 : 1.0;
    const std::vector<double> chords = alone_chords(s, bound, 30.0, slack);
    for (int a = 0; a < n; ++a) {
      std::vector<double> angle(n, 0.0);
      angle[a] = kPi / 3.0;
      const std::vector<double> unit = object_error_bound_mm(s, angle, 30.0);
      double chord = 2.0;
      for (int v = 0; v < n; ++v)
        if (unit[v] > 0.0) chord = std::min(chord, slack * bound[v] / unit[v]);
      EXPECT_EQ(chords[a], chord) << trial << " " << a;
      for (int draw = 0; draw < 20; ++draw) {
        std::vector<glm::dquat> err(s.rest_rotation);
        const glm::dvec3 axis = glm::normalize(glm::dvec3(g(rng), g(rng), g(rng)));
        err[a] = s.rest_rotation[a] * glm::angleAxis(2.0 * std::asin(0.5 * chords[a]), axis);
        const std::vector<double> d = displacement(s, s.rest_rotation, err, 0.03);
        for (int v = 0; v < n; ++v) EXPECT_LE(d[v] * 1e3, slack * bound[v] * (1 + 1e-9));
      }
    }
  }
}

TEST(Budget, ScaledArmatureGetsTheSameModelSpaceTolerances) {
  // The same chain in metres, and in centimetres under a 0.01 root scale.
  std::vector<int> parent{-1, 0, 1, 2};
  Skeleton m = make(parent, {glm::dvec3(0.0), {0, 0.2, 0}, {0, 0.25, 0}, {0.1, 0, 0}});
  Skeleton cm = make(parent, {glm::dvec3(0.0), {0, 20, 0}, {0, 25, 0}, {10, 0, 0}});
  cm.rest_scale[0] = glm::dvec3(0.01);
  const std::vector<NodeTolerance> a = split_budget(m, {}), b = split_budget(cm, {});
  for (std::size_t i = 0; i < parent.size(); ++i) {
    EXPECT_NEAR(a[i].angle_rad, b[i].angle_rad, 1e-12 * a[i].angle_rad) << i;
    EXPECT_NEAR(a[i].lever_m, b[i].lever_m, 1e-12);
  }
}

TEST(Budget, JointErrorTightensTheJointAndItsAncestorsOnly) {
  // 0 -> 1 -> 2 (left) and 1 -> 3 -> 4 (right).
  const Skeleton s = make({-1, 0, 1, 1, 3},
                          {glm::dvec3(0.0), {0, 0.3, 0}, {-0.2, 0, 0}, {0.2, 0, 0}, {0.2, 0, 0}});
  const std::vector<NodeTolerance> base = split_budget(s, {});
  BudgetOptions tight;
  tight.node_error_mm = {{4, 0.01}};
  const std::vector<NodeTolerance> t = split_budget(s, tight);
  for (int i : {0, 1, 3, 4}) EXPECT_LT(t[i].angle_rad, base[i].angle_rad) << i;
  EXPECT_EQ(t[2].angle_rad, base[2].angle_rad);
  EXPECT_EQ(t[4].bound_mm, 0.01);
  EXPECT_EQ(t[2].bound_mm, 0.1);
}

TEST(Budget, NodesThatKeepTheirRotationTakeNoShare) {
  const Skeleton s = make({-1, 0, 1}, {glm::dvec3(0.0), {0, 0.5, 0}, {0, 0.5, 0}});
  BudgetOptions options;
  options.animated = {false, false, true};
  const std::vector<NodeTolerance> t = split_budget(s, options);
  // The tip alone may err: its own vertices at 30 mm get the whole 0.1 mm.
  EXPECT_NEAR(t[2].angle_rad, angle_for_displacement(1e-4, 0.03), 1e-15);
}

TEST(Budget, TightenScalesTheChainOfEveryNodeOverItsBound) {
  const Skeleton s = make({-1, 0, 1, 0}, {glm::dvec3(0.0), {0, 0.3, 0}, {0, 0.3, 0}, {0.3, 0, 0}});
  const BudgetOptions options;
  std::vector<NodeTolerance> t = split_budget(s, options);
  const std::vector<NodeTolerance> before = t;
  const std::vector<double> measured = {0.05, 0.08, 0.2, 0.09};  // node 2 is over 0.1 mm
  EXPECT_EQ(tighten(s, measured, options, t), 1u);
  for (int i : {0, 1, 2}) EXPECT_NEAR(t[i].angle_rad, before[i].angle_rad * 0.9 * 0.1 / 0.2, 1e-15);
  EXPECT_EQ(t[3].angle_rad, before[3].angle_rad);
  EXPECT_EQ(tighten(s, std::vector<double>{0.01, 0.01, 0.01, 0.01}, options, t), 0u);
}

// The bisection asks before every step whether it could still pay, and stops when told not to:
// a full pose whose error grows with the scale passes up to 9.5 (0.01 mm per unit of scale,
// bound 0.1 mm, target 0.95), so doubling passes 4 and 8 and fails 16, then bisects.
TEST(Budget, RefineStopsBisectingWhenItCannotPay) {
  const Skeleton s = make({-1, 0}, {glm::dvec3(0.0), {0, 0.3, 0}});
  const BudgetOptions options;
  const double base = 2.0 * std::sin(0.5 * split_budget(s, options)[1].angle_rad);
  const EvaluateBudget evaluate = [&](std::span<const NodeTolerance> tol) {
    const double scale = 2.0 * std::sin(0.5 * tol[1].angle_rad) / base;
    return std::vector<double>{0.01 * scale, 0.01 * scale};
  };
  const RefinedBudget all = refine_budget(s, options, evaluate);
  EXPECT_EQ(all.evaluations, 6);  // 4, 8, 16, then three bisections
  EXPECT_GT(all.scale, 8.0);
  EXPECT_LE(all.scale, 9.5);
  int asked = 0;
  const RefinedBudget one = refine_budget(s, options, evaluate, 64.0, 3, 0.95, [&] {
    return ++asked <= 1;  // one step, then no more
  });
  EXPECT_EQ(asked, 2);
  EXPECT_EQ(one.evaluations, 4);
  const RefinedBudget none =
      refine_budget(s, options, evaluate, 64.0, 3, 0.95, [] { return false; });
  EXPECT_EQ(none.evaluations, 3);
  EXPECT_NEAR(none.scale, 8.0, 1e-12);
}

// Doubling from 4 tries what doubling from 2 would have once 4 fails: a pose that holds up to
// scale 3 is tried at 4 (fails), 2, 2.83 (pass), 3.36 and 3.08 (fail), and keeps 2 sqrt(2).
TEST(Budget, RefineThatFailsAtFourBisectsAsFromTwo) {
  const Skeleton s = make({-1, 0}, {glm::dvec3(0.0), {0, 0.3, 0}});
  const BudgetOptions options;
  const double base = 2.0 * std::sin(0.5 * split_budget(s, options)[1].angle_rad);
  std::vector<double> tried;
  const RefinedBudget r = refine_budget(s, options, [&](std::span<const NodeTolerance> tol) {
    const double scale = 2.0 * std::sin(0.5 * tol[1].angle_rad) / base;
    tried.push_back(scale);
    const double mm = scale <= 3.0 ? 0.05 : 0.2;  // within 0.95 * 0.1 mm up to scale 3
    return std::vector<double>{mm, mm};
  });
  ASSERT_EQ(tried.size(), 5u);
  const double expect[5] = {4.0, 2.0, std::sqrt(8.0), std::sqrt(std::sqrt(8.0) * 4.0),
                            std::sqrt(std::sqrt(8.0) * std::sqrt(std::sqrt(8.0) * 4.0))};
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(tried[i], expect[i], 1e-9) << i;
  EXPECT_NEAR(r.scale, std::sqrt(8.0), 1e-12);
  EXPECT_EQ(r.evaluations, 5);
}

}  // namespace
}  // namespace rotclean
