// See lossless_bound.hpp; the proof is README "Lossless cleans: a proven bound". Notation: a
// stored key q = lambda q^ (q^ unit), x = |lambda^2 - 1|; three.js builds the local matrix
// C = I + |c|^2 (R(c^) - I) from the quaternion c it plays, the reference R(r) from the unit r.
#include "lossless_bound.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

#include "parallel.hpp"
#include "reduce_math.hpp"
#include "vector_kernel.hpp"

namespace rotclean::detail {

namespace {

constexpr double kRounding = 1e-14;  // what double arithmetic adds to each quantity, generously

double length2(const glm::dquat& q) { return q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z; }

// What a rotation track can change: sup |C - R|, sup ||c|^2 - 1| and the sup angle.
struct TrackBound {
  double matrix = 0.0, length = 0.0, angle = 0.0;
};

// A key as the segment bound needs it.
struct KeyFacts {
  glm::dquat q{1, 0, 0, 0};
  double x = 0.0;        // |lambda^2 - 1| (rounding included)
  double d = 0.0;        // >= |lambda - 1| = x / (1 + lambda)
  double l = 0.0;        // >= |ln lambda| = |ln(1 +- x)| / 2
  double inv_len = 1.0;  // 1 / lambda
  double axis2 = 0.0;    // |vec(q^)|^2
};

// |q|^2 in double is the exact sum of exact products up to 3 roundings. For x <= 1/2:
// x / (2 - x) <= x (1 + x) / 2 and x / (2 (1 - x)) <= x (1 + 2x) / 2.
KeyFacts key_facts(const glm::quat& k) {
  KeyFacts f;
  f.q = reduce_detail::to_d(k);
  const double len2 = length2(f.q);
  f.x = std::abs(len2 - 1.0) + 4e-16;
  f.d = 0.5 * f.x * (1.0 + f.x);
  f.l = 0.5 * f.x * (1.0 + 2.0 * f.x);
  f.inv_len = 1.0 / std::sqrt(len2);
  f.axis2 = (f.q.x * f.q.x + f.q.y * f.q.y + f.q.z * f.q.z) * f.inv_len * f.inv_len;
  return f;
}

std::optional<SegmentBound> segment_bound(const KeyFacts& a, const KeyFacts& b);

// The LINEAR segments between keys [0, count] of one chunk, laid out for the vectorizer: per
// segment s (keys s and s + 1) segment_bound's arithmetic, with both keys' facts recomputed (they
// are cheap next to the segment's roots) and the key bound of key s + 1. Equal keys (three then
// returns the key) add nothing; `outside` is nonzero where segment_bound gives nullopt.
constexpr std::size_t kChunk = 256;
struct SegmentChunk {
  double matrix[kChunk], length[kChunk], angle[kChunk];
  std::uint64_t outside[kChunk];
};

ROTCLEAN_VECTOR_KERNEL ROTCLEAN_NO_TREE_PRE void segment_chunk(const glm::quat* keys,
                                                               std::size_t count,
                                                               SegmentChunk& out) {
  for (std::size_t s = 0; s < count; ++s) {
    const glm::quat& fa = keys[s];
    const glm::quat& fb = keys[s + 1];
    const double ax = fa.x, ay = fa.y, az = fa.z, aw = fa.w;
    const double bx = fb.x, by = fb.y, bz = fb.z, bw = fb.w;
    const double av2 = ax * ax + ay * ay + az * az, bv2 = bx * bx + by * by + bz * bz;
    const double alen2 = aw * aw + ax * ax + ay * ay + az * az;  // length2's order
    const double blen2 = bw * bw + bx * bx + by * by + bz * bz;
    const double xa = std::abs(alen2 - 1.0) + 4e-16, xb = std::abs(blen2 - 1.0) + 4e-16;
    const double da = 0.5 * xa * (1.0 + xa), db = 0.5 * xb * (1.0 + xb);
    const double la = 0.5 * xa * (1.0 + 2.0 * xa), lb = 0.5 * xb * (1.0 + 2.0 * xb);
    const double ia = 1.0 / std::sqrt(alen2), ib = 1.0 / std::sqrt(blen2);
    const double axis2 = std::max(av2 * ia * ia, bv2 * ib * ib);
    const double raw = aw * bw + ax * bx + ay * by + az * bz;
    const double sb = raw < 0.0 ? -ib : ib;  // the short arc's sign, and b's normalization
    const double dw = aw * ia - bw * sb, dx = ax * ia - bx * sb, dy = ay * ia - by * sb,
                 dz = az * ia - bz * sb;
    const double chord2 = dw * dw + dx * dx + dy * dy + dz * dz;
    const double sin_half = 0.5 * std::sqrt(chord2) + 1e-16;
    const double c = 1.0 - 2.0 * sin_half * sin_half;
    const double rho = da + db + da * db;
    const double most = (1.0 + rho) * c;
    const double lerp_term = (1.0 - most * most <= 4e-16) ? 1.0 - c : 0.0;
    const double gamma = 1.01 * std::max(rho, lerp_term) + 1e-15;
    const double inv_cos_half = 1.0 / std::sqrt(std::max(0.5, 1.0 - sin_half * sin_half));
    const double tan_half = sin_half * inv_cos_half;
    const double turn = 0.5 * tan_half * (la + lb + 2.0 * gamma);
    const double length = std::max(xa, xb);
    const double axis = std::min(1.0, std::sqrt(axis2) * inv_cos_half + turn);
    const bool same = (ax == bx) & (ay == by) & (az == bz) & (aw == bw);
    const bool bad = !(std::abs(raw) >= 1e-9) | !(xa < 0.25) | !(xb < 0.25);
    const double key = 2.0 * xb * std::sqrt(bv2 * ib * ib) + kRounding;  // key s + 1
    out.matrix[s] = std::max(key, same ? 0.0 : 2.0 * turn + 2.0 * length * axis + kRounding);
    out.length[s] = std::max(xb, same ? 0.0 : length + kRounding);
    out.angle[s] = same ? 0.0 : 2.0 * turn + kRounding;
    out.outside[s] = std::uint64_t(bad & !same) | std::uint64_t(!(xb < 0.25));
  }
}

std::optional<TrackBound> track_bound(const RotationTrack& track) {
  TrackBound tb;
  // CUBICSPLINE: both plays normalize the same spline (three's interpolant does), so nothing.
  if (track.interpolation == Interpolation::CubicSpline || track.values.empty()) return tb;
  // At key times, for STEP and clamped times, three plays the key as stored: C - R is
  // (lambda^2 - 1)(R - I), of norm x 2 sin(theta / 2) exactly.
  auto key = [&tb](const glm::quat& q) {
    const KeyFacts f = key_facts(q);
    tb.length = std::max(tb.length, f.x);
    tb.matrix = std::max(tb.matrix, 2.0 * f.x * std::sqrt(f.axis2) + kRounding);
    return f.x < 0.25;  // also catches NaN
  };
  if (!key(track.values.front())) return std::nullopt;
  const std::size_t n = std::min(track.times.size(), track.values.size());
  if (track.interpolation != Interpolation::Linear || n < 2) {
    for (const glm::quat& q : track.values)
      if (!key(q)) return std::nullopt;
    return tb;
  }
  for (std::size_t k = n; k < track.values.size(); ++k)  // keys without a time
    if (!key(track.values[k])) return std::nullopt;
  SegmentChunk chunk;
  for (std::size_t first = 0; first + 1 < n; first += kChunk) {
    const std::size_t count = std::min(kChunk, n - 1 - first);
    segment_chunk(track.values.data() + first, count, chunk);
    for (std::size_t s = 0; s < count; ++s) {
      if (chunk.outside[s]) return std::nullopt;
      tb.matrix = std::max(tb.matrix, chunk.matrix[s]);
      tb.length = std::max(tb.length, chunk.length[s]);
      tb.angle = std::max(tb.angle, chunk.angle[s]);
    }
  }
  return tb;
}

// What a node's local transform can do over the animation (the reference's; rotations unit):
// |L p| <= stretch |p|, |L p| >= shrink |p| for its linear part L, |translation| <= reach.
struct LocalBound {
  double stretch = 1.0, shrink = 1.0, reach = 0.0;
};

// sup |v(t)| of a translation track. LINEAR and STEP stay in the keys' convex hull; a cubic
// segment is the convex pair h00 p0 + h01 p1 plus dt (h10 b0 + h11 a1), |h10|, |h11| <= 4/27.
std::optional<double> max_norm(const Vec3Track& t) {
  if (t.values.empty()) return std::nullopt;
  double m = 0.0;
  for (const glm::vec3& v : t.values) m = std::max(m, double(glm::length(glm::dvec3(v))));
  if (t.interpolation == Interpolation::CubicSpline) {
    if (t.in_tangents.size() != t.values.size() || t.out_tangents.size() != t.values.size() ||
        t.times.size() < t.values.size())
      return std::nullopt;
    for (std::size_t k = 0; k + 1 < t.values.size(); ++k) {
      const double dt = double(t.times[k + 1]) - double(t.times[k]);
      const double lift = 4.0 / 27.0 * dt *
                          (glm::length(glm::dvec3(t.out_tangents[k])) +
                           glm::length(glm::dvec3(t.in_tangents[k + 1])));
      m = std::max(m, std::max(glm::length(glm::dvec3(t.values[k])),
                               glm::length(glm::dvec3(t.values[k + 1]))) +
                          lift);
    }
  }
  return std::isfinite(m) ? std::optional<double>(m) : std::nullopt;
}

// The largest and smallest |component| a scale reaches: LINEAR and STEP keys with one sign per
// component stay between their keys. Anything else (or a zero) is outside the proof.
bool scale_bounds(std::span<const glm::vec3> keys, LocalBound& lb) {
  double stretch = 0.0, shrink = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 3; ++c) {
    const bool positive = keys.front()[c] > 0.0f;
    for (const glm::vec3& s : keys) {
      const double v = s[c];
      if (!(std::abs(v) > 0.0) || (v > 0.0) != positive || !std::isfinite(v)) return false;
      stretch = std::max(stretch, std::abs(v));
      shrink = std::min(shrink, std::abs(v));
    }
  }
  lb.stretch = stretch;
  lb.shrink = shrink;
  return true;
}

// The fixed matrix's 3x3 part A: |A| <= its Frobenius norm, and sigma_min >= 2 |det A| / |A|_F^2
// (sigma_1 sigma_2 <= (sigma_1^2 + sigma_2^2) / 2).
bool matrix_bounds(const glm::dmat4& m, LocalBound& lb) {
  const glm::dmat3 a(m);
  double f2 = 0.0;
  for (int c = 0; c < 3; ++c) f2 += glm::dot(a[c], a[c]);
  lb.stretch = std::sqrt(f2);
  lb.shrink = 2.0 * std::abs(glm::determinant(a)) / f2;
  lb.reach = glm::length(glm::dvec3(m[3]));
  return std::isfinite(lb.stretch) && std::isfinite(lb.reach) && lb.shrink > 0.0;
}

struct NodeInputs {
  std::vector<LocalBound> local;
  std::vector<TrackBound> rotation;
  std::vector<char> rotated;
};

// Per node, the local bounds and the rotation track's bounds; nullopt outside the proof.
std::optional<NodeInputs> node_inputs(const Skeleton& skeleton, const Animation& anim,
                                      std::span<const RotationTrack* const> tracks, int jobs) {
  const std::size_t n = skeleton.parent.size();
  NodeInputs in{std::vector<LocalBound>(n), std::vector<TrackBound>(n), std::vector<char>(n, 0)};
  std::vector<char> translated(n, 0), scaled(n, 0);
  auto target = [&](int node, std::vector<char>& seen) {
    if (node < 0 || std::size_t(node) >= n) return -1;  // the metric ignores it too
    if (seen[std::size_t(node)] || skeleton.has_matrix[std::size_t(node)]) return -2;
    seen[std::size_t(node)] = 1;
    return node;
  };
  std::vector<int> rotation_node(anim.rotations.size());
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    rotation_node[i] = target(anim.rotations[i].node, in.rotated);
    if (rotation_node[i] == -2) return std::nullopt;
  }
  // The tracks one per item (each writes only its own node's entry).
  std::atomic<bool> outside{false};
  parallel_items(anim.rotations.size(), jobs, [&](std::size_t i) {
    if (rotation_node[i] < 0 || outside) return;
    const RotationTrack& t = i < tracks.size() && tracks[i] ? *tracks[i] : anim.rotations[i].track;
    const std::optional<TrackBound> tb = track_bound(t);
    if (tb)
      in.rotation[std::size_t(rotation_node[i])] = *tb;
    else
      outside = true;
  });
  if (outside) return std::nullopt;
  for (std::size_t j = 0; j < n; ++j) {
    LocalBound& lb = in.local[j];
    if (skeleton.has_matrix[j]) {
      if (!matrix_bounds(skeleton.matrix[j], lb)) return std::nullopt;
      continue;
    }
    const glm::vec3 rest_scale(skeleton.rest_scale[j]);
    if (!scale_bounds(std::span<const glm::vec3>(&rest_scale, 1), lb)) {
      // A zero (or sign-changing) scale: nodes below it are outside the proof.
      lb.stretch =
          std::max({std::abs(rest_scale.x), std::abs(rest_scale.y), std::abs(rest_scale.z)});
      lb.shrink = 0.0;
    }
    lb.reach = glm::length(skeleton.rest_translation[j]);
  }
  for (const Vec3Channel& ch : anim.translations) {
    const int j = target(ch.node, translated);
    if (j == -2) return std::nullopt;
    if (j < 0) continue;
    const std::optional<double> m = max_norm(ch.track);
    if (!m) return std::nullopt;
    in.local[std::size_t(j)].reach = *m;
  }
  for (const Vec3Channel& ch : anim.scales) {
    const int j = target(ch.node, scaled);
    if (j == -2) return std::nullopt;
    if (j < 0) continue;
    if (ch.track.interpolation == Interpolation::CubicSpline || ch.track.values.empty() ||
        !scale_bounds(ch.track.values, in.local[std::size_t(j)]))
      return std::nullopt;
  }
  return in;
}

}  // namespace

// The segment's proof (README): with alpha = |a|, beta = |b|, Omega the angle between a^ and
// b^ (short arc, cos >= 0) and L three's angle (cos L = alpha beta cos Omega), three plays
// p = w0(L) alpha a^ + w1(L) beta b^, the reference r = w0(Omega) a^ + w1(Omega) b^, both in
// one plane. g = ln w has |g'(theta)| <= 4 theta / pi^2 on [0, pi/2], so |g(L) - g(Omega)| <=
// |cos L - cos Omega| <= |alpha beta - 1| (and, for three's lerp, |g(0) - g(Omega)| <= 1 - cos).
// The direction depends on the weights' log ratio with slope at most tan(Omega / 2) / 2. The
// length: A^2 + B^2 + 2AB cos L = 1 for three's weights A, B, so |p|^2 - 1 = e_a A^2 + e_b B^2
// (alpha^2 = 1 + e_a, ...) with A^2 + B^2 <= 1: at most max(x_a, x_b), as at the keys.
namespace {

std::optional<SegmentBound> segment_bound(const KeyFacts& a, const KeyFacts& b) {
  const double raw = a.q.w * b.q.w + a.q.x * b.q.x + a.q.y * b.q.y + a.q.z * b.q.z;
  // Near a half turn the two plays could take different arcs: outside the proof.
  if (!(std::abs(raw) >= 1e-9) || !(a.x < 0.25) || !(b.x < 0.25)) return std::nullopt;
  // sin(Omega / 2) from the chord |a^ - b^| / 2: 1 - cos cannot resolve a small Omega.
  const double sb = raw < 0.0 ? -b.inv_len : b.inv_len;
  const glm::dquat d = a.q * a.inv_len - b.q * sb;
  const double sin_half = 0.5 * std::sqrt(length2(d)) + 1e-16;
  const double c = 1.0 - 2.0 * sin_half * sin_half;
  const double rho = a.d + b.d + a.d * b.d;  // |alpha beta - 1|
  // three lerps when 1 - cos^2 <= DBL_EPSILON for its raw cos = alpha beta c.
  const double most = (1.0 + rho) * c;
  const bool may_lerp = 1.0 - most * most <= 4e-16;
  const double gamma = 1.01 * std::max(rho, may_lerp ? 1.0 - c : 0.0) + 1e-15;
  // Omega <= pi / 2 (the short arc), so cos(Omega / 2)^2 >= 1 / 2.
  const double inv_cos_half = 1.0 / std::sqrt(std::max(0.5, 1.0 - sin_half * sin_half));
  const double tan_half = sin_half * inv_cos_half;
  const double turn = 0.5 * tan_half * (a.l + b.l + 2.0 * gamma);  // 4-D angle of c^ and r
  const double length = std::max(a.x, b.x);
  const double axis =  // |vec c^|
      std::min(1.0, std::sqrt(std::max(a.axis2, b.axis2)) * inv_cos_half + turn);
  SegmentBound s;
  s.angle = 2.0 * turn + kRounding;
  s.length = length + kRounding;
  s.matrix = 2.0 * turn + 2.0 * length * axis + kRounding;
  return s;
}

}  // namespace

std::optional<SegmentBound> segment_bound(const glm::quat& a, const glm::quat& b) {
  const KeyFacts fa = key_facts(a), fb = key_facts(b);
  SegmentBound s;  // equal keys: three returns the key
  if (!(a == b)) {
    const std::optional<SegmentBound> inside = segment_bound(fa, fb);
    if (!inside) return std::nullopt;
    s = *inside;
  }
  for (const KeyFacts* f : {&fa, &fb}) {
    if (!(f->x < 0.25)) return std::nullopt;
    s.length = std::max(s.length, f->x);
    s.matrix = std::max(s.matrix, 2.0 * f->x * std::sqrt(f->axis2) + kRounding);
  }
  return s;
}

// x' - x = sum over the chain u of L'(above u) (C_u - R_u) S_u z_u, z_u the vertex in u's frame
// by the reference's transforms below u: |z_u| <= reach + stretch |z_child|, and the vertex
// itself is shell / |column| <= shell / (product of shrinks) from its joint.
std::optional<std::vector<NodeError>> bound_decoded_play(
    const Skeleton& skeleton, const Animation& anim, std::span<const RotationTrack* const> tracks,
    double shell_mm, int jobs) {
  const std::optional<NodeInputs> in = node_inputs(skeleton, anim, tracks, jobs);
  if (!in) return std::nullopt;
  const std::size_t n = skeleton.parent.size();
  // Per node, |L'| of the candidate's chain down to it and the shrink of the reference's.
  std::vector<double> stretch(n, 1.0), shrink(n, 1.0);
  for (int j : skeleton.order) {
    const std::size_t u = std::size_t(j);
    const int p = skeleton.parent[u];
    const LocalBound& lb = in->local[u];
    const double own = lb.stretch * (1.0 + 2.0 * in->rotation[u].length);
    stretch[u] = (p < 0 ? 1.0 : stretch[std::size_t(p)]) * own;
    shrink[u] = (p < 0 ? 1.0 : shrink[std::size_t(p)]) * lb.shrink;
  }
  std::vector<NodeError> errors(n);
  const double shell = shell_mm / 1000.0;
  for (std::size_t v = 0; v < n; ++v) {
    if (!(shrink[v] > 0.0)) return std::nullopt;
    double z = shell / shrink[v], sum = 0.0;
    int depth = 0;
    for (int j = int(v); j >= 0; j = skeleton.parent[std::size_t(j)], ++depth) {
      const std::size_t u = std::size_t(j);
      const int p = skeleton.parent[u];
      const LocalBound& lb = in->local[u];
      if (in->rotated[u])
        sum += (p < 0 ? 1.0 : stretch[std::size_t(p)]) * in->rotation[u].matrix * lb.stretch * z;
      z = lb.reach + lb.stretch * z;
    }
    // The metric's own rounding of two forward kinematics: a few ulps of the reach per level.
    sum += 1e-15 * (depth + 1) * z;
    if (!std::isfinite(sum)) return std::nullopt;
    errors[v].max_object_mm = 1000.0 * sum * (1.0 + 1e-12);
    if (in->rotated[v]) {
      errors[v].max_angle_deg = in->rotation[v].angle * 180.0 / std::numbers::pi;
      errors[v].mean_angle_deg = errors[v].max_angle_deg;
    }
  }
  return errors;
}

}  // namespace rotclean::detail
