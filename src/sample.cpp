// Evaluation and resampling of tracks as a glTF player plays them (see sample.hpp). A single
// sample finds its segment by binary search; resampling walks the segments forward along the
// grid and blends LINEAR slerp keys with the batched kernel (slerp_batch.hpp: within 1e-6 rad of
// exact slerp, exact at the keys). Blend weights and Hermite bases are computed in double.
#include "rotclean/sample.hpp"

#include <algorithm>
#include <cmath>
#include <glm/ext/vector_double3.hpp>
#include <string>

#include "rotclean/error.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/slerp_batch.hpp"

namespace rotclean {
namespace {

// Where t falls: `clamped` when it is at or outside an end of the track (or the track has a
// single key), with `k` the key to return; otherwise times[k] <= t < times[k + 1] and `s` the
// segment fraction in [0, 1), `dt` the segment duration.
struct Segment {
  bool clamped = false;
  std::size_t k = 0;
  double s = 0.0;
  double dt = 0.0;
};

// locate() from a guess of the segment: a few steps forward from `hint` when that key is at or
// before t, else the binary search; the segment found is the same.
Segment locate(const std::vector<float>& times, float t, std::size_t& hint);

Segment locate(const std::vector<float>& times, float t) {
  std::size_t hint = 0;
  return locate(times, t, hint);
}

Segment locate(const std::vector<float>& times, float t, std::size_t& hint) {
  Segment seg;
  const std::size_t n = times.size();
  if (!(t > times.front())) {  // also catches NaN
    seg.clamped = true;
    return seg;
  }
  if (t >= times.back()) {
    seg.clamped = true;
    seg.k = n - 1;
    return seg;
  }
  // times[0] < t < times[n - 1]: the segment is the last key at or before t.
  std::size_t k = hint < n - 1 && times[hint] <= t ? hint : 0;
  for (int step = 0; step < 4 && !(t < times[k + 1]); ++step) ++k;  // k + 1 < n - 1 here
  if (!(t < times[k + 1]))
    k = std::size_t(std::upper_bound(times.begin() + std::ptrdiff_t(k), times.end(), t) -
                    times.begin()) -
        1;
  seg.k = hint = k;
  const double t0 = times[seg.k], t1 = times[seg.k + 1];
  seg.dt = t1 - t0;
  seg.s = (double(t) - t0) / seg.dt;
  return seg;
}

struct Hermite {
  double v0, m0, v1, m1;  // weights of value k, out-tangent k, value k+1, in-tangent k+1
};

// The glTF spec's cubic Hermite basis, tangent weights already scaled by the segment duration.
Hermite hermite(double s, double dt) {
  const double s2 = s * s, s3 = s2 * s;
  return {2 * s3 - 3 * s2 + 1, (s3 - 2 * s2 + s) * dt, -2 * s3 + 3 * s2, (s3 - s2) * dt};
}

template <class T>
T tangent_or_zero(const std::vector<T>& tangents, std::size_t k) {
  return k < tangents.size() ? tangents[k] : T{};
}

glm::quat zero_quat() { return glm::quat(0.0f, 0.0f, 0.0f, 0.0f); }

}  // namespace

glm::quat sample(const RotationTrack& track, float t, Blend blend) {
  if (track.values.empty() || track.times.empty()) return glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
  const Segment seg = locate(track.times, t);
  const std::size_t k = seg.k;
  if (seg.clamped || track.interpolation == Interpolation::Step) return track.values[k];
  if (track.interpolation == Interpolation::Linear) {
    const float s = static_cast<float>(seg.s);
    return blend == Blend::Slerp ? slerp(track.values[k], track.values[k + 1], s)
                                 : nlerp(track.values[k], track.values[k + 1], s);
  }
  // CUBICSPLINE: per component, as written (no short-arc rule), then normalized.
  const Hermite h = hermite(seg.s, seg.dt);
  const glm::quat v0 = track.values[k], v1 = track.values[k + 1];
  const glm::quat m0 = k < track.out_tangents.size() ? track.out_tangents[k] : zero_quat();
  const glm::quat m1 = k + 1 < track.in_tangents.size() ? track.in_tangents[k + 1] : zero_quat();
  double c[4];
  for (int i = 0; i < 4; ++i) c[i] = h.v0 * v0[i] + h.m0 * m0[i] + h.v1 * v1[i] + h.m1 * m1[i];
  glm::quat q = quat_from_xyzw(float(c[0]), float(c[1]), float(c[2]), float(c[3]));
  // A curve through zero has no direction there; the nearer key is the least surprising answer.
  if (!normalize_exact(q)) {
    q = seg.s < 0.5 ? v0 : v1;
    normalize_exact(q);
  }
  return q;
}

glm::vec3 sample(const Vec3Track& track, float t) {
  std::size_t hint = 0;
  return sample(track, t, hint);
}

glm::vec3 sample(const Vec3Track& track, float t, std::size_t& hint) {
  if (track.values.empty() || track.times.empty()) return glm::vec3(0.0f);
  const Segment seg = locate(track.times, t, hint);
  const std::size_t k = seg.k;
  if (seg.clamped || track.interpolation == Interpolation::Step) return track.values[k];
  const glm::dvec3 v0(track.values[k]), v1(track.values[k + 1]);
  if (track.interpolation == Interpolation::Linear) return glm::vec3(v0 + (v1 - v0) * seg.s);
  const Hermite h = hermite(seg.s, seg.dt);
  const glm::dvec3 m0(tangent_or_zero(track.out_tangents, k));
  const glm::dvec3 m1(tangent_or_zero(track.in_tangents, k + 1));
  return glm::vec3(h.v0 * v0 + h.m0 * m0 + h.v1 * v1 + h.m1 * m1);
}

std::vector<float> uniform_grid(float start, float end, double rate_hz) {
  if (!(rate_hz > 0) || !std::isfinite(rate_hz))
    throw UsageError("resampling rate must be a positive number of Hz, got " +
                     std::to_string(rate_hz));
  std::vector<float> grid;
  if (!(end > start)) {
    grid.push_back(start);
    return grid;
  }
  const double duration = double(end) - double(start);
  const double steps = duration * rate_hz;
  if (steps > 1e8)
    throw UsageError("resampling at " + std::to_string(rate_hz) + " Hz over " +
                     std::to_string(duration) + " s would make more than 1e8 keys");
  const double step = 1.0 / rate_hz;
  grid.reserve(std::size_t(steps) + 2);
  // start + i / rate, computed in double (no accumulated drift); points within 1% of a step of
  // `end` are dropped so the exact `end` does not follow a near-duplicate.
  for (std::size_t i = 0;; ++i) {
    const double ti = double(start) + double(i) / rate_hz;
    if (ti >= double(end) - 0.01 * step) break;
    const float f = static_cast<float>(ti);
    if (grid.empty() || f > grid.back()) grid.push_back(f);
  }
  while (!grid.empty() && grid.back() >= end) grid.pop_back();
  grid.push_back(end);
  return grid;
}

namespace {

// `sample` of a LINEAR slerp track at every grid time: the segment is found by walking forward
// (back to the start if the grid ever decreases), and each run of grid times inside one segment
// is one arc for the batched kernel.
void resample_linear_slerp(const RotationTrack& track, std::span<const float> grid,
                           std::vector<glm::quat>& out) {
  const std::vector<float>& times = track.times;
  const std::size_t n = times.size();
  out.resize(grid.size());
  std::vector<float> fractions;
  std::size_t k = 0;
  for (std::size_t i = 0; i < grid.size();) {
    const float t = grid[i];
    if (!(t > times.front()) || t >= times.back()) {  // clamped, as locate() decides
      out[i++] = track.values[t >= times.back() ? n - 1 : 0];
      continue;
    }
    if (t < times[k]) k = 0;
    while (times[k + 1] <= t) ++k;  // times[k] <= t < times[k + 1], as upper_bound finds
    const double t0 = times[k], t1 = times[k + 1];
    fractions.clear();
    std::size_t j = i;
    for (; j < grid.size() && grid[j] >= times[k] && grid[j] < times[k + 1]; ++j)
      fractions.push_back(static_cast<float>((double(grid[j]) - t0) / (t1 - t0)));
    slerp_batch(slerp_arc(track.values[k], track.values[k + 1]), fractions,
                std::span(out).subspan(i, j - i));
    i = j;
  }
}

}  // namespace

RotationTrack resample(const RotationTrack& track, std::span<const float> grid, Blend blend) {
  RotationTrack out;
  out.interpolation = Interpolation::Linear;
  out.times.assign(grid.begin(), grid.end());
  out.values.reserve(grid.size());
  const bool batched = track.interpolation == Interpolation::Linear && blend == Blend::Slerp &&
                       track.times.size() > 1 && track.values.size() >= track.times.size();
  if (batched)
    resample_linear_slerp(track, grid, out.values);
  else
    for (float t : grid) out.values.push_back(sample(track, t, blend));
  normalize_keys(out.values);
  make_continuous(out.values);
  return out;
}

}  // namespace rotclean
