// The metric's forward kinematics and vertex error for kLanes grid times at once (private to the
// library): the same arithmetic as world_matrices() and metric.cpp's scalar vertex error, laid
// out lane by lane so that GCC vectorizes it (vector_kernel.hpp: no FMA, so every value is
// bit-identical to the scalar one on every CPU).
#pragma once
#include <array>
#include <cstddef>
#include <span>
#include <vector>

#include "rotclean/skeleton.hpp"

namespace rotclean::detail {

inline constexpr std::size_t kLanes = 4;

// Rows 0-2 of an affine matrix per lane: m[3 * column + row][lane] (column 3 the translation).
// Row 3 is (0, 0, 0, 1) for every node transform and never enters rows 0-2 of a product.
struct AffineLanes {
  double m[12][kLanes];
};

// Per lane and local axis, the reference's world matrix column k scaled so that a unit column
// reaches the virtual vertex: the vertex along local axis k sits at shell / |column k|, `shell`
// away from the joint in model space whatever the accumulated scale. 0 marks a degenerate axis
// (joint only). Computed once per time, shared by every play of the candidate.
struct AxesLanes {
  double factor[3][kLanes];
};

// world_matrices(skeleton, *poses[l], world, false, active) for each lane l, rows 0-2.
void world_lanes(const Skeleton& skeleton, const std::array<const Pose*, kLanes>& poses,
                 std::span<const char> active, std::vector<AffineLanes>& world);

void vertex_axes_lanes(const AffineLanes& a, double shell, AxesLanes& out);

// Per lane, the largest displacement in mm of a node's virtual vertices between world matrices
// a and b: a vertex at +-o along k moves by |D_k o +- D_3| with D = a - b (3x4 part). Squared
// lengths are compared and one root taken (the root is monotone and correctly rounded, so this
// is the largest of the lengths exactly).
void vertex_error_mm_lanes(const AffineLanes& a, const AffineLanes& b, const AxesLanes& axes,
                           double (&mm)[kLanes]);

// Per lane, the local rotation angle in degrees between rotations a and b (x, y, z, w by lane):
// both normalized in double, the nearer of +-b, 4 atan2(|a - b|, |a + b|) (metric.cpp's
// local_angle_deg_reference).
struct QuatLanes {
  double c[4][kLanes];
};
void local_angle_deg_lanes(const QuatLanes& a, const QuatLanes& b, double (&deg)[kLanes]);

// The scalar references (metric.cpp's arithmetic before the lanes, kept for the tests): the
// vertex axes of world matrix a, and the vertex error in mm between a and b given them.
struct VertexAxes {
  double factor[3];
};
VertexAxes vertex_axes_reference(const glm::dmat4& a, double shell);
double vertex_error_mm_reference(const glm::dmat4& a, const glm::dmat4& b, const VertexAxes& axes);
double local_angle_deg_reference(const glm::dquat& a, const glm::dquat& b);

}  // namespace rotclean::detail
