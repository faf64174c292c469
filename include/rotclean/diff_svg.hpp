// The picture of a `rotclean diff`: object-space error over time for the worst joints (one line
// per comparison, labelled axes with units, a legend), and the path of the single worst joint's
// virtual vertex under each comparison, projected onto the plane where it moves most (the two
// principal axes of its points). Plain SVG 1.1 that browsers render as is; only the top joints
// are drawn, so it stays readable for rigs of any size.
#pragma once
#include <string>

#include "rotclean/diff.hpp"

namespace rotclean {

struct SvgOptions {
  int joints = 6;  // error-over-time panels, worst joints first
};

// Needs a result computed with keep_series (and keep_path for the path panel).
std::string diff_svg(const DiffResult& result, const SvgOptions& options = {});

}  // namespace rotclean
