// The compression stage's steering helpers (clean_steering.hpp) on hand-made tolerance sets.
#include <gtest/gtest.h>

#include "clean_steering.hpp"

namespace {

using rotclean::BudgetOptions;
using rotclean::NodeTolerance;
using rotclean::detail::looser_than_over;

std::vector<NodeTolerance> tols(std::initializer_list<double> angles) {
  std::vector<NodeTolerance> t;
  for (double a : angles) t.push_back(NodeTolerance{a});
  return t;
}

// Nodes 0 and 2 animated, node 1 not (its tolerance is never used).
BudgetOptions three_nodes() {
  BudgetOptions bo;
  bo.animated = {true, false, true};
  return bo;
}

TEST(Steering, ASetLooserAtEveryAnimatedNodeThanOneOverIsOver) {
  const std::vector<std::vector<double>> over = {{0.2, 0.2, 0.3}};
  EXPECT_TRUE(looser_than_over(three_nodes(), tols({0.2, 0.2, 0.3}), over));  // the same set
  EXPECT_TRUE(looser_than_over(three_nodes(), tols({0.25, 0.2, 0.4}), over));
  // Node 1 is not animated: tighter there changes nothing.
  EXPECT_TRUE(looser_than_over(three_nodes(), tols({0.25, 0.01, 0.4}), over));
}

TEST(Steering, ASetTighterAtSomeAnimatedNodeIsNotJudged) {
  const std::vector<std::vector<double>> over = {{0.2, 0.2, 0.3}};
  EXPECT_FALSE(looser_than_over(three_nodes(), tols({0.19, 0.9, 0.9}), over));
  EXPECT_FALSE(looser_than_over(three_nodes(), tols({0.9, 0.9, 0.29}), over));
  EXPECT_FALSE(looser_than_over(three_nodes(), tols({0.9, 0.9, 0.9}), {}));
  // Any one set of several is enough.
  const std::vector<std::vector<double>> two = {{0.5, 0.0, 0.5}, {0.1, 0.0, 0.8}};
  EXPECT_TRUE(looser_than_over(three_nodes(), tols({0.2, 0.0, 0.9}), two));
  EXPECT_FALSE(looser_than_over(three_nodes(), tols({0.2, 0.0, 0.6}), two));
}

}  // namespace
