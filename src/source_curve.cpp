// The source curve of a LINEAR rotation track (source_curve.hpp) and the angle error of a
// candidate played against it (max_angle_error, reduce.hpp): both sample the source on the same
// dense grid, so a curve built once serves every reduction and every check of the track.
#include "source_curve.hpp"

#include <algorithm>
#include <cmath>
#include <functional>

#include "reduce_math.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {

using namespace reduce_detail;
using detail::Augmented;
using detail::Grid;
using detail::SourceCurve;

Grid detail::make_grid(std::span<const double> times, std::span<const glm::dquat> keys, int sub) {
  Grid g;
  g.per_key = sub + 1;
  const std::size_t n = keys.size();
  const std::size_t size = n == 0 ? 0 : (n - 1) * static_cast<std::size_t>(g.per_key) + 1;
  g.t.reserve(size);
  g.q.reserve(size);
  // Each point is computed as max_angle_error's playback of the source computes it (the time
  // first, then its weight within the interval), so measuring against the grid gives exactly
  // what sampling the source there gives: every key played against itself measures 0.
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Arc arc(keys[k], keys[k + 1]);
    const double ta = times[k], dt = times[k + 1] - times[k];
    for (int m = 0; m < g.per_key; ++m) {
      const double t = m == 0 ? ta : ta + dt * m / static_cast<double>(g.per_key);
      g.t.push_back(t);
      g.q.push_back(k == 0 && m == 0 ? keys[0] : arc.slerp((t - ta) / dt));
    }
  }
  if (n > 0) {
    g.t.push_back(times[n - 1]);
    g.q.push_back(keys[n - 1]);
  }
  return g;
}

Augmented detail::augment(std::span<const float> times,
                          std::span<const std::span<const glm::quat>> tracks, double min_dot) {
  Augmented out;
  const std::size_t n = times.size();
  out.keys.resize(tracks.size());
  const double max_half = std::acos(std::clamp(min_dot, 0.0, 1.0)) * 0.9;
  std::vector<glm::dquat> q(tracks.size());
  for (std::size_t k = 0; k < n; ++k) {
    int pieces = 1;
    for (std::size_t c = 0; c < tracks.size(); ++c) {
      q[c] = normalized(to_d(tracks[c][k]));
      if (k == 0 || max_half <= 0.0) continue;
      const Arc arc(out.keys[c].back(), q[c]);
      if (arc.dot < min_dot)
        pieces = std::max(pieces, static_cast<int>(std::ceil(arc.theta / max_half)));
    }
    if (k > 0 && pieces > 1) {
      const float ta = times[k - 1], tb = times[k];
      std::vector<Arc> arcs;
      for (std::size_t c = 0; c < tracks.size(); ++c) arcs.emplace_back(out.keys[c].back(), q[c]);
      for (int m = 1; m < pieces; ++m) {
        const float t = ta + (tb - ta) * static_cast<float>(m) / static_cast<float>(pieces);
        if (!(t > static_cast<float>(out.times.back()) && t < tb)) continue;
        const double u = (static_cast<double>(t) - ta) / (static_cast<double>(tb) - ta);
        out.times.push_back(t);
        for (std::size_t c = 0; c < tracks.size(); ++c) out.keys[c].push_back(arcs[c].slerp(u));
        out.source_index.push_back(ReduceResult::npos);
        ++out.inserted;
      }
    }
    out.times.push_back(times[k]);
    for (std::size_t c = 0; c < tracks.size(); ++c) out.keys[c].push_back(q[c]);
    out.source_index.push_back(k);
  }
  return out;
}

SourceCurve detail::source_curve(std::span<const float> times, std::span<const glm::quat> values,
                                 double min_dot, int subdivisions) {
  SourceCurve c;
  c.min_dot = min_dot;
  c.subdivisions = std::max(0, subdivisions);
  const std::size_t n = std::min(times.size(), values.size());
  const std::span<const glm::quat> one[1] = {values.first(n)};
  c.keys = augment(times.first(n), one, min_dot);
  c.grid = make_grid(c.keys.times, c.keys.keys[0], c.subdivisions);
  return c;
}

std::size_t detail::source_curve_bytes(std::size_t keys, int subdivisions) {
  const std::size_t points = keys == 0 ? 0 : (keys - 1) * (std::max(0, subdivisions) + 1) + 1;
  return keys * (sizeof(double) + sizeof(glm::dquat) + sizeof(std::size_t)) +
         points * (sizeof(double) + sizeof(glm::dquat));
}

namespace {

// Plays a track at increasing times (a cursor walks the keys), as a glTF player would: clamped
// outside, short-arc blend inside, keys normalized. The current segment's arc is built once.
class Playback {
 public:
  Playback(std::span<const float> times, std::span<const glm::quat> values, Player player)
      : times_(times), player_(player), arc_(glm::dquat(1, 0, 0, 0), glm::dquat(1, 0, 0, 0)) {
    keys_.reserve(values.size());
    for (const glm::quat& q : values) keys_.push_back(normalized(to_d(q)));
  }
  glm::dquat at(double t) {
    const std::size_t n = keys_.size();
    if (n == 1 || t <= times_[0]) return keys_[0];
    if (t >= times_[n - 1]) return keys_[n - 1];
    while (k_ + 2 < n && t >= times_[k_ + 1]) ++k_;
    if (arc_k_ != k_) {
      arc_ = Arc(keys_[k_], keys_[k_ + 1]);
      arc_k_ = k_;
    }
    const double ta = times_[k_], tb = times_[k_ + 1];
    const double u = (t - ta) / (tb - ta);
    return player_ == Player::Nlerp ? arc_.nlerp(u) : arc_.slerp(u);
  }

 private:
  std::span<const float> times_;
  std::vector<glm::dquat> keys_;
  Player player_;
  std::size_t k_ = 0;
  Arc arc_;
  std::size_t arc_k_ = std::numeric_limits<std::size_t>::max();
};

// The largest of angle_between(a_i, b_i) over many pairs, with one arctangent: the angle
// 4 atan2(|a - b|, |a + b|) grows with |a - b|^2 / |a + b|^2, so the pair maximizing that ratio
// (compared by cross-multiplying) is kept and converted at the end.
struct WorstAngle {
  double dd = 0.0, ss = 1.0;
  void add(const glm::dquat& a, glm::dquat b) {
    if (glm::dot(a, b) < 0.0) b = -b;
    const glm::dquat d = a - b, s = a + b;
    const double d2 = glm::dot(d, d), s2 = glm::dot(s, s);
    if (d2 * ss > dd * s2) {
      dd = d2;
      ss = s2;
    }
  }
  double angle() const { return dd == 0.0 ? 0.0 : 4.0 * atan2_small(std::sqrt(dd), std::sqrt(ss)); }
};

}  // namespace

namespace {

bool strictly_increasing(std::span<const float> times) {
  return std::adjacent_find(times.begin(), times.end(), std::greater_equal<float>()) == times.end();
}

// Whether every candidate time is a source time (both strictly increasing): then the merged
// knots are the source's, and the dense grid is the source curve's own.
bool times_within(std::span<const float> candidate, std::span<const float> source) {
  std::size_t s = 0;
  for (float t : candidate) {
    while (s < source.size() && source[s] < t) ++s;
    if (s == source.size() || source[s] != t) return false;
  }
  return true;
}

// The candidate played against the curve at its own grid points.
double grid_error(const Grid& grid, std::span<const float> candidate_times,
                  std::span<const glm::quat> candidate_values, Player player) {
  if (player == Player::Both)
    return std::max(grid_error(grid, candidate_times, candidate_values, Player::Slerp),
                    grid_error(grid, candidate_times, candidate_values, Player::Nlerp));
  Playback candidate(candidate_times, candidate_values, player);
  WorstAngle worst;
  for (std::size_t g = 0; g < grid.t.size(); ++g) worst.add(grid.q[g], candidate.at(grid.t[g]));
  return worst.angle();
}

bool on_curve_grid(std::span<const float> source_times, std::span<const glm::quat> source_values,
                   std::span<const float> candidate_times,
                   std::span<const glm::quat> candidate_values) {
  return source_times.size() == source_values.size() &&
         candidate_times.size() == candidate_values.size() && strictly_increasing(source_times) &&
         times_within(candidate_times, source_times);
}

}  // namespace

double detail::max_angle_error(const SourceCurve& curve, std::span<const float> source_times,
                               std::span<const glm::quat> source_values,
                               std::span<const float> candidate_times,
                               std::span<const glm::quat> candidate_values, Player player) {
  // With midpoints inserted the curve's grid is not the one max_angle_error samples.
  if (source_values.empty() || candidate_values.empty() || curve.keys.inserted > 0 ||
      !on_curve_grid(source_times, source_values, candidate_times, candidate_values))
    return rotclean::max_angle_error(source_times, source_values, candidate_times, candidate_values,
                                     player, curve.subdivisions);
  return grid_error(curve.grid, candidate_times, candidate_values, player);
}

double max_angle_error(std::span<const float> source_times,
                       std::span<const glm::quat> source_values,
                       std::span<const float> candidate_times,
                       std::span<const glm::quat> candidate_values, Player player,
                       int subdivisions) {
  if (source_values.empty() || candidate_values.empty()) return 0.0;
  if (on_curve_grid(source_times, source_values, candidate_times, candidate_values)) {
    // min_dot 0 inserts no midpoint: the curve's grid is exactly the knots' grid below.
    const SourceCurve curve = detail::source_curve(source_times, source_values, 0.0, subdivisions);
    return grid_error(curve.grid, candidate_times, candidate_values, player);
  }
  if (player == Player::Both) {
    return std::max(max_angle_error(source_times, source_values, candidate_times, candidate_values,
                                    Player::Slerp, subdivisions),
                    max_angle_error(source_times, source_values, candidate_times, candidate_values,
                                    Player::Nlerp, subdivisions));
  }
  std::vector<double> knots(source_times.size() + candidate_times.size());
  if (std::is_sorted(source_times.begin(), source_times.end()) &&
      std::is_sorted(candidate_times.begin(), candidate_times.end())) {
    std::merge(source_times.begin(), source_times.end(), candidate_times.begin(),
               candidate_times.end(), knots.begin());  // key times are sorted: no sort needed
  } else {
    std::copy(source_times.begin(), source_times.end(), knots.begin());
    std::copy(candidate_times.begin(), candidate_times.end(),
              knots.begin() + static_cast<std::ptrdiff_t>(source_times.size()));
    std::sort(knots.begin(), knots.end());
  }
  knots.erase(std::unique(knots.begin(), knots.end()), knots.end());
  Playback source(source_times, source_values, Player::Slerp);
  Playback candidate(candidate_times, candidate_values, player);
  const int per = std::max(0, subdivisions) + 1;
  WorstAngle worst;
  for (std::size_t k = 0; k < knots.size(); ++k) {
    const int steps = k + 1 < knots.size() ? per : 1;
    for (int m = 0; m < steps; ++m) {
      const double t =
          m == 0 ? knots[k] : knots[k] + (knots[k + 1] - knots[k]) * m / static_cast<double>(per);
      worst.add(source.at(t), candidate.at(t));
    }
  }
  return worst.angle();
}

}  // namespace rotclean
