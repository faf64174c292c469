// The metric's lane kernels (measure_lanes.hpp) against their scalar references, bit for bit:
// world_lanes against world_matrices on a random hierarchy with matrix nodes, non-unit, zero and
// huge rotations, negative, zero and non-uniform scales; the vertex axes and error against the
// scalar arithmetic metric.cpp used before, with degenerate, infinite and NaN columns; the local
// angles against local_angle_deg_reference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "measure_lanes.hpp"

namespace rotclean::detail {
namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// A random forest of `n` nodes: parents before children, every fifth node a fixed affine matrix.
Skeleton random_skeleton(std::size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  Skeleton sk;
  for (std::size_t j = 0; j < n; ++j) {
    const int parent = j == 0 || j % 11 == 0 ? -1 : int(rng() % j);
    sk.parent.push_back(parent);
    sk.order.push_back(int(j));
    const bool matrix = j % 5 == 3;
    sk.has_matrix.push_back(matrix);
    glm::dmat4 m(1.0);
    if (matrix)
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) m[c][r] = u(rng);
    sk.matrix.push_back(m);
    sk.rest_rotation.emplace_back(1.0, 0.0, 0.0, 0.0);
    sk.rest_translation.emplace_back(0.0);
    sk.rest_scale.emplace_back(1.0);
  }
  return sk;
}

Pose random_pose(const Skeleton& sk, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Pose p{sk.rest_rotation, sk.rest_translation, sk.rest_scale};
  for (std::size_t j = 0; j < sk.parent.size(); ++j) {
    const double len = j % 7 == 1   ? 0.0
                       : j % 7 == 2 ? 1e3
                       : j % 7 == 4 ? 1e-3
                                    : 1.0 + 0.01 * u(rng);
    glm::dquat q(u(rng), u(rng), u(rng), u(rng));
    q = q * (len / std::sqrt(glm::dot(q, q)));
    p.rotation[j] = q;
    p.translation[j] = glm::dvec3(u(rng), u(rng), u(rng));
    p.scale[j] = j % 6 == 5 ? glm::dvec3(0.0, 1.0, -2.0) : glm::dvec3(1.0 + u(rng), 1.0, -0.5);
  }
  return p;
}

TEST(MeasureLanes, WorldLanesAreWorldMatricesBitForBit) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Skeleton sk = random_skeleton(40, rng);
    std::array<Pose, kLanes> poses;
    std::array<const Pose*, kLanes> ptr{};
    for (std::size_t l = 0; l < kLanes; ++l) {
      poses[l] = random_pose(sk, rng);
      ptr[l] = &poses[l];
    }
    std::vector<AffineLanes> lanes;
    world_lanes(sk, ptr, {}, lanes);
    ASSERT_EQ(lanes.size(), sk.parent.size());
    for (std::size_t l = 0; l < kLanes; ++l) {
      std::vector<glm::dmat4> world;
      world_matrices(sk, poses[l], world, false);
      for (std::size_t j = 0; j < world.size(); ++j)
        for (int c = 0; c < 4; ++c)
          for (int r = 0; r < 3; ++r)
            ASSERT_TRUE(same_bits(lanes[j].m[3 * c + r][l], world[j][c][r]))
                << "trial " << trial << " lane " << l << " node " << j << " [" << c << "][" << r
                << "]: " << lanes[j].m[3 * c + r][l] << " vs " << world[j][c][r];
    }
  }
}

TEST(MeasureLanes, VertexAxesAndErrorAreTheScalarReferencesBitForBit) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::size_t degenerate = 0, positive = 0;
  for (int trial = 0; trial < 500; ++trial) {
    AffineLanes a{}, b{};
    glm::dmat4 ma[kLanes], mb[kLanes];
    for (std::size_t l = 0; l < kLanes; ++l) {
      ma[l] = mb[l] = glm::dmat4(1.0);
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) {
          ma[l][c][r] = u(rng);
          mb[l][c][r] = ma[l][c][r] + 1e-4 * u(rng);
        }
      // Some columns of the reference degenerate, infinite or NaN.
      const int k = int(rng() % 3);
      switch (rng() % 8) {
        case 0:
          ma[l][k] = glm::dvec4(0.0);
          break;
        case 1:
          ma[l][k][0] = inf;
          break;
        case 2:
          ma[l][k][1] = nan;
          break;
        case 3:
          ma[l][k] = glm::dvec4(1e-300, 0.0, 0.0, 0.0);
          break;
        default:
          break;
      }
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 3; ++r) {
          a.m[3 * c + r][l] = ma[l][c][r];
          b.m[3 * c + r][l] = mb[l][c][r];
        }
    }
    const double shell = 0.03;
    AxesLanes axes;
    vertex_axes_lanes(a, shell, axes);
    double mm[kLanes];
    vertex_error_mm_lanes(a, b, axes, mm);
    for (std::size_t l = 0; l < kLanes; ++l) {
      const VertexAxes ref = vertex_axes_reference(ma[l], shell);
      for (int k = 0; k < 3; ++k) {
        ASSERT_TRUE(same_bits(axes.factor[k][l], ref.factor[k]))
            << "trial " << trial << " lane " << l << " axis " << k << ": " << axes.factor[k][l]
            << " vs " << ref.factor[k];
        (ref.factor[k] == 0.0 ? degenerate : positive) += 1;
      }
      const double e = vertex_error_mm_reference(ma[l], mb[l], ref);
      ASSERT_TRUE(same_bits(mm[l], e) || (std::isnan(mm[l]) && std::isnan(e)))
          << "trial " << trial << " lane " << l << ": " << mm[l] << " vs " << e;
    }
  }
  EXPECT_GT(degenerate, 100u);  // the degenerate cases were reached
  EXPECT_GT(positive, 3000u);
}

TEST(MeasureLanes, LocalAnglesAreTheScalarReferenceBitForBit) {
  // Pairs from identical to opposite (the series and atan2's side of the kernel), with negated,
  // non-unit and zero rotations among them.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::size_t series = 0, wide = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    QuatLanes a, b;
    glm::dquat qa[kLanes], qb[kLanes];
    for (std::size_t l = 0; l < kLanes; ++l) {
      qa[l] = glm::dquat(u(rng), u(rng), u(rng), u(rng));
      const double spread = std::pow(10.0, -8.0 * (0.5 + 0.5 * u(rng)));  // 1e-8 .. 1
      qb[l] = qa[l] + glm::dquat(u(rng), u(rng), u(rng), u(rng)) * spread;
      if (trial % 3 == 0) qb[l] = -qb[l] * 1.7;
      if (trial % 97 == 0) qa[l] = glm::dquat(0.0, 0.0, 0.0, 0.0);
      a.c[0][l] = qa[l].x, a.c[1][l] = qa[l].y, a.c[2][l] = qa[l].z, a.c[3][l] = qa[l].w;
      b.c[0][l] = qb[l].x, b.c[1][l] = qb[l].y, b.c[2][l] = qb[l].z, b.c[3][l] = qb[l].w;
    }
    double deg[kLanes];
    local_angle_deg_lanes(a, b, deg);
    for (std::size_t l = 0; l < kLanes; ++l) {
      const double ref = local_angle_deg_reference(qa[l], qb[l]);
      ASSERT_TRUE(same_bits(deg[l], ref))
          << "trial " << trial << " lane " << l << ": " << deg[l] << " vs " << ref;
      (ref < 22.0 ? series : wide) += 1;  // the series covers up to 4 atan(0.1) = 22.8 degrees
    }
  }
  EXPECT_GT(series, 1000u);  // both sides of the kernel were reached
  EXPECT_GT(wide, 500u);
}

}  // namespace
}  // namespace rotclean::detail
