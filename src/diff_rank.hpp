// Joints of a diff ranked by their worst comparison (private to diff_report.cpp and
// diff_svg.cpp): the table's "worst joints" rows and the SVG's panels come from one ranking.
#pragma once
#include <cstddef>
#include <vector>

#include "rotclean/diff.hpp"

namespace rotclean::detail {

struct RankedJoint {
  std::size_t animation, channel;
  double mm, deg;    // the largest over the comparisons
  std::size_t mode;  // the comparison with the largest mm
};

// Every (animation, channel), by mm then degrees, largest first (stable).
std::vector<RankedJoint> rank_joints(const DiffResult& r);

}  // namespace rotclean::detail
