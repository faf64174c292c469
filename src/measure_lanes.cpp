// See measure_lanes.hpp. Each kernel repeats its scalar counterpart's expressions in the same
// order (glm's mat3_cast, skeleton.cpp's affine product, metric.cpp's vertex axes and error), so
// every lane rounds exactly as the scalar code does.
#include "measure_lanes.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <glm/geometric.hpp>

#include "reduce_math.hpp"
#include "vector_kernel.hpp"

namespace rotclean::detail {
namespace {

struct TrsLanes {
  double q[4][kLanes];  // x, y, z, w
  double s[3][kLanes];
  double t[3][kLanes];
};

// T * R * S of each lane: glm::mat3_cast(q) with its columns scaled, translation last.
ROTCLEAN_VECTOR_KERNEL void local_lanes(const TrsLanes& in, AffineLanes& out) {
  for (std::size_t l = 0; l < kLanes; ++l) {
    const double x = in.q[0][l], y = in.q[1][l], z = in.q[2][l], w = in.q[3][l];
    const double qxx = x * x, qyy = y * y, qzz = z * z;
    const double qxz = x * z, qxy = x * y, qyz = y * z;
    const double qwx = w * x, qwy = w * y, qwz = w * z;
    const double sx = in.s[0][l], sy = in.s[1][l], sz = in.s[2][l];
    out.m[0][l] = (1.0 - 2.0 * (qyy + qzz)) * sx;
    out.m[1][l] = (2.0 * (qxy + qwz)) * sx;
    out.m[2][l] = (2.0 * (qxz - qwy)) * sx;
    out.m[3][l] = (2.0 * (qxy - qwz)) * sy;
    out.m[4][l] = (1.0 - 2.0 * (qxx + qzz)) * sy;
    out.m[5][l] = (2.0 * (qyz + qwx)) * sy;
    out.m[6][l] = (2.0 * (qxz + qwy)) * sz;
    out.m[7][l] = (2.0 * (qyz - qwx)) * sz;
    out.m[8][l] = (1.0 - 2.0 * (qxx + qyy)) * sz;
    out.m[9][l] = in.t[0][l];
    out.m[10][l] = in.t[1][l];
    out.m[11][l] = in.t[2][l];
  }
}

// a * b for affine matrices, rows 0-2: r[c] = a[0] b[c][0] + a[1] b[c][1] + a[2] b[c][2], then
// r[3] += a[3].
ROTCLEAN_VECTOR_KERNEL void product_lanes(const AffineLanes& a, const AffineLanes& b,
                                          AffineLanes& r) {
  for (std::size_t c = 0; c < 4; ++c)
    for (std::size_t row = 0; row < 3; ++row)
      for (std::size_t l = 0; l < kLanes; ++l)
        r.m[3 * c + row][l] = a.m[row][l] * b.m[3 * c][l] + a.m[3 + row][l] * b.m[3 * c + 1][l] +
                              a.m[6 + row][l] * b.m[3 * c + 2][l];
  for (std::size_t row = 0; row < 3; ++row)
    for (std::size_t l = 0; l < kLanes; ++l) r.m[9 + row][l] += a.m[9 + row][l];
}

void broadcast(const glm::dmat4& m, AffineLanes& out) {
  for (std::size_t c = 0; c < 4; ++c)
    for (std::size_t row = 0; row < 3; ++row)
      for (std::size_t l = 0; l < kLanes; ++l) out.m[3 * c + row][l] = m[int(c)][int(row)];
}

}  // namespace

void world_lanes(const Skeleton& skeleton, const std::array<const Pose*, kLanes>& poses,
                 std::span<const char> active, std::vector<AffineLanes>& world) {
  world.resize(skeleton.parent.size());
  TrsLanes trs;
  AffineLanes local;
  for (int j : skeleton.order) {
    const auto u = static_cast<std::size_t>(j);
    if (!active.empty() && !active[u]) continue;
    if (skeleton.has_matrix[u]) {
      broadcast(skeleton.matrix[u], local);
    } else {
      for (std::size_t l = 0; l < kLanes; ++l) {
        const glm::dquat& q = poses[l]->rotation[u];
        const glm::dvec3& s = poses[l]->scale[u];
        const glm::dvec3& t = poses[l]->translation[u];
        trs.q[0][l] = q.x;
        trs.q[1][l] = q.y;
        trs.q[2][l] = q.z;
        trs.q[3][l] = q.w;
        for (int a = 0; a < 3; ++a) {
          trs.s[a][l] = s[a];
          trs.t[a][l] = t[a];
        }
      }
      local_lanes(trs, local);
    }
    const int p = skeleton.parent[u];
    if (p < 0)
      world[u] = local;
    else
      product_lanes(world[static_cast<std::size_t>(p)], local, world[u]);
  }
}

ROTCLEAN_VECTOR_KERNEL void vertex_axes_lanes(const AffineLanes& a, double shell, AxesLanes& out) {
  for (std::size_t k = 0; k < 3; ++k)
#pragma GCC unroll 1  // unrolled first, the lanes would reach the vectorizer as branches
    for (std::size_t l = 0; l < kLanes; ++l) {
      const double x = a.m[3 * k][l], y = a.m[3 * k + 1][l], z = a.m[3 * k + 2][l];
      const double column = std::sqrt(x * x + y * y + z * z);
      // The reference's "column > 0 and finite": shell / inf is +0 (its 0), a NaN fails. A
      // select GCC does not vectorize here (the comparison could trap): a mask of the bits.
      const double factor = shell / column;
      const std::uint64_t keep = -std::uint64_t(column > 0.0);
      out.factor[k][l] = std::bit_cast<double>(std::bit_cast<std::uint64_t>(factor) & keep);
    }
}

ROTCLEAN_VECTOR_KERNEL void vertex_error_mm_lanes(const AffineLanes& a, const AffineLanes& b,
                                                  const AxesLanes& axes, double (&mm)[kLanes]) {
  double d[3][kLanes], worst[kLanes];
  for (std::size_t l = 0; l < kLanes; ++l) {
    for (std::size_t r = 0; r < 3; ++r) d[r][l] = a.m[9 + r][l] - b.m[9 + r][l];
    worst[l] = d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l];
  }
  for (std::size_t k = 0; k < 3; ++k)
#pragma GCC unroll 1  // as above
    for (std::size_t l = 0; l < kLanes; ++l) {
      const double f = axes.factor[k][l];
      const double kx = (a.m[3 * k][l] - b.m[3 * k][l]) * f,
                   ky = (a.m[3 * k + 1][l] - b.m[3 * k + 1][l]) * f,
                   kz = (a.m[3 * k + 2][l] - b.m[3 * k + 2][l]) * f;
      const double px = kx + d[0][l], py = ky + d[1][l], pz = kz + d[2][l];
      const double nx = kx - d[0][l], ny = ky - d[1][l], nz = kz - d[2][l];
      const double plus = px * px + py * py + pz * pz, minus = nx * nx + ny * ny + nz * nz;
      // std::max({worst, plus, minus}) where the axis has a vertex.
      const bool vertex = f != 0.0;
      double w = worst[l];
      w = (vertex & (w < plus)) ? plus : w;
      w = (vertex & (w < minus)) ? minus : w;
      worst[l] = w;
    }
  for (std::size_t l = 0; l < kLanes; ++l) mm[l] = 1000.0 * std::sqrt(worst[l]);
}

namespace {

// A lane's bits where `keep`, else those of `other` (a select GCC vectorizes).
inline double pick(bool keep, double value, double other) {
  const std::uint64_t m = -std::uint64_t(keep);
  return std::bit_cast<double>((std::bit_cast<std::uint64_t>(value) & m) |
                               (std::bit_cast<std::uint64_t>(other) & ~m));
}

// reduce_detail::normalized of each lane, in place: q / |q|, or the identity for q = 0.
inline void normalize_lane(double& x, double& y, double& z, double& w) {
  const double len = std::sqrt((w * w + x * x) + (y * y + z * z));  // glm's quaternion dot
  const double inv = 1.0 / len;
  const bool ok = len > 0.0;
  x = pick(ok, x * inv, 0.0);
  y = pick(ok, y * inv, 0.0);
  z = pick(ok, z * inv, 0.0);
  w = pick(ok, w * inv, 1.0);
}

}  // namespace

ROTCLEAN_VECTOR_KERNEL void local_angle_deg_lanes(const QuatLanes& a, const QuatLanes& b,
                                                  double (&deg)[kLanes]) {
  double num[kLanes], den[kLanes];
  std::uint64_t small[kLanes];  // 64-bit, as the doubles beside it: one vector shape
  for (std::size_t l = 0; l < kLanes; ++l) {
    double ax = a.c[0][l], ay = a.c[1][l], az = a.c[2][l], aw = a.c[3][l];
    double bx = b.c[0][l], by = b.c[1][l], bz = b.c[2][l], bw = b.c[3][l];
    normalize_lane(ax, ay, az, aw);
    normalize_lane(bx, by, bz, bw);
    const bool flip = (aw * bw + ax * bx) + (ay * by + az * bz) < 0.0;  // b on a's side
    bx = pick(flip, -bx, bx);
    by = pick(flip, -by, by);
    bz = pick(flip, -bz, bz);
    bw = pick(flip, -bw, bw);
    const double dx = ax - bx, dy = ay - by, dz = az - bz, dw = aw - bw;
    const double sx = ax + bx, sy = ay + by, sz = az + bz, sw = aw + bw;
    const double y = std::sqrt((dw * dw + dx * dx) + (dy * dy + dz * dz));
    const double x = std::sqrt((sw * sw + sx * sx) + (sy * sy + sz * sz));
    // reduce_detail::atan2_small's series where it applies; std::atan2 below otherwise.
    small[l] = (x > 0.0) & (y >= 0.0) & (y <= 0.1 * x);
    num[l] = y;
    den[l] = x;
    deg[l] = reduce_detail::atan_series(y / x);
  }
  for (std::size_t l = 0; l < kLanes; ++l) {
    const double atan = small[l] != 0 ? deg[l] : std::atan2(num[l], den[l]);
    deg[l] = 4.0 * atan * (180.0 / reduce_detail::kPi);
  }
}

VertexAxes vertex_axes_reference(const glm::dmat4& a, double shell) {
  VertexAxes v{};
  for (int k = 0; k < 3; ++k) {
    const double column = glm::length(glm::dvec3(a[k]));
    v.factor[k] = column > 0.0 && std::isfinite(column) ? shell / column : 0.0;
  }
  return v;
}

double vertex_error_mm_reference(const glm::dmat4& a, const glm::dmat4& b, const VertexAxes& axes) {
  const glm::dvec3 d3 = glm::dvec3(a[3]) - glm::dvec3(b[3]);
  double worst = glm::dot(d3, d3);
  for (int k = 0; k < 3; ++k) {
    if (axes.factor[k] == 0.0) continue;
    const glm::dvec3 dk = (glm::dvec3(a[k]) - glm::dvec3(b[k])) * axes.factor[k];
    const glm::dvec3 plus = dk + d3, minus = dk - d3;
    worst = std::max({worst, glm::dot(plus, plus), glm::dot(minus, minus)});
  }
  return 1000.0 * std::sqrt(worst);
}

double local_angle_deg_reference(const glm::dquat& a, const glm::dquat& b) {
  return reduce_detail::angle_between(reduce_detail::normalized(a), reduce_detail::normalized(b)) *
         (180.0 / reduce_detail::kPi);
}

}  // namespace rotclean::detail
