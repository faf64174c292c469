// Keyframe reduction: breadth-first shortest path over admissible segments, pruned by necessary
// conditions in the log map (see reduce.hpp for the argument). Everything runs in double
// precision on a dense grid precomputed once per track.
#include "rotclean/reduce.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>

#include "reduce_math.hpp"
#include "source_curve.hpp"

namespace rotclean {

using namespace reduce_detail;
using detail::augment;
using detail::Augmented;
using detail::Grid;
using detail::make_grid;
using detail::SourceCurve;

double displacement_for_angle(double angle_rad, double lever) {
  return 2.0 * lever * std::sin(0.5 * std::min(std::abs(angle_rad), kPi));
}

double angle_for_displacement(double displacement, double lever) {
  if (lever <= 0.0) return kPi;
  const double chord = displacement / (2.0 * lever);
  if (chord >= 1.0) return kPi;
  return 2.0 * std::asin(std::max(0.0, chord));
}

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

namespace {

// An axis-aligned box in R^3 that only shrinks; empty once any axis has lo > hi.
struct Box {
  double lo[3], hi[3];
  void reset() {
    for (int a = 0; a < 3; ++a) {
      lo[a] = -std::numeric_limits<double>::infinity();
      hi[a] = std::numeric_limits<double>::infinity();
    }
  }
  bool add(const glm::dvec3& c, double half) {  // returns false once empty
    bool ok = true;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(lo[a], c[a] - half);
      hi[a] = std::min(hi[a], c[a] + half);
      ok = ok && lo[a] <= hi[a];
    }
    return ok;
  }
};

// The necessary conditions for segments starting at key i (see reduce.hpp). feed() returns
// false once no segment i->j whose span covers the point fed can be admissible.
class Feasibility {
 public:
  // What every start key shares: half the tolerance, its sine, and the farthest a followed
  // source point can be. Playback of an admissible segment stays within acos(min_dot) (half
  // angle) of the start, so a point farther than that plus the tolerance cannot be followed.
  struct Limits {
    double tol_h, sin_tol_h, rho_limit;
    Limits(double tolerance, double min_dot)
        : tol_h(0.5 * tolerance),
          sin_tol_h(std::sin(tol_h)),
          rho_limit(std::acos(std::clamp(min_dot, 0.0, 1.0)) + tol_h) {}
  };

  Feasibility(const glm::dquat& start, double t_start, const Limits& limits, bool constant_speed)
      : inv_(glm::conjugate(start)), t0_(t_start), constant_speed_(constant_speed) {
    tol_h_ = limits.tol_h;
    sin_tol_h_ = limits.sin_tol_h;
    rho_limit_ = limits.rho_limit;
    direction_.reset();
    velocity_.reset();
  }

  bool feed(double t, const glm::dquat& source) {
    glm::dquat r = inv_ * source;
    if (r.w < 0.0) r = -r;
    const glm::dvec3 v(r.x, r.y, r.z);
    const double s = glm::length(v);         // sin(rho): r is a unit quaternion
    const double rho = atan2_small(s, r.w);  // half angle from the start, in [0, pi/2]
    if (rho > rho_limit_ * (1.0 + kMargin) + kTiny) return false;
    const double tau = t - t0_;
    if (s > sin_tol_h_) {
      const glm::dvec3 dir = v / s;
      // The cone's chord 2 sin(alpha / 2) for sin(alpha) = x, without trigonometry:
      // 2 sin(alpha / 2) = 2x / sqrt(2 (1 + cos alpha)). The margin scales the chord rather
      // than the angle; sin being concave on [0, pi / 2], that is never tighter.
      const double x = std::min(1.0, sin_tol_h_ / s);
      const double chord = 2.0 * x / std::sqrt(2.0 * (1.0 + std::sqrt(1.0 - x * x)));
      if (!direction_.add(dir, chord * (1.0 + kMargin) + kTiny)) return false;
    }
    if (constant_speed_ && tau > 0.0) {
      const double reach = rho + tol_h_;
      if (reach < 0.5 * kPi - 1e-6) {
        const double stretch = reach > 1e-8 ? reach / sin_small(reach) : 1.0;
        const double radius = (stretch * tol_h_ * (1.0 + kMargin) + kTiny) / tau;
        const glm::dvec3 center = s > 0.0 ? (v / s) * (rho / tau) : glm::dvec3(0.0);
        if (!velocity_.add(center, radius)) return false;
      }
    }
    return true;
  }

 private:
  static constexpr double kMargin = 1e-6;  // relative safety margin (only ever loosens)
  static constexpr double kTiny = 1e-12;
  glm::dquat inv_;
  double t0_;
  bool constant_speed_;
  double tol_h_ = 0.0, sin_tol_h_ = 0.0, rho_limit_ = 0.0;
  Box direction_, velocity_;
};

struct Checker {
  const Grid& grid;
  std::span<const double> times;
  std::span<const glm::dquat> keys;
  const ReduceOptions& options;
  double cos_half_tol;

  // Whether every grid point strictly inside segment i->j passes. `hint` is the grid index that
  // failed last for this start key: tried first, since failures cluster.
  bool admissible(std::size_t i, std::size_t j, std::size_t& hint) const {
    const Arc arc(keys[i], keys[j]);
    if (j > i + 1 && arc.dot < options.min_dot) return false;
    const std::size_t g0 = grid.key(i) + 1, g1 = grid.key(j);
    const double t0 = times[i], dt = times[j] - times[i];
    auto passes = [&](std::size_t g) {
      const double u = (grid.t[g] - t0) / dt;
      const glm::dquat& src = grid.q[g];
      if (options.player != Player::Nlerp) {
        const glm::dquat p = arc.slerp(u);
        if (std::abs(glm::dot(p, src)) < cos_half_tol) return false;
        if (options.check && options.check(static_cast<float>(grid.t[g]), src, p) > 1.0)
          return false;
      }
      if (options.player != Player::Slerp) {
        const glm::dquat p = arc.nlerp(u);
        if (std::abs(glm::dot(p, src)) < cos_half_tol) return false;
        if (options.check && options.check(static_cast<float>(grid.t[g]), src, p) > 1.0)
          return false;
      }
      return true;
    };
    if (hint >= g0 && hint < g1 && !passes(hint)) return false;
    for (std::size_t g = g0; g < g1; ++g) {
      if (g == hint) continue;
      if (!passes(g)) {
        hint = g;
        return false;
      }
    }
    return true;
  }
};

// One track's data for the search.
struct TrackSearch {
  const Grid* grid = nullptr;
  double tolerance = 0.0;
  double cos_half_tol = 1.0;
};

// Breadth-first search over keys: the shortest path from the first to the last key over
// segments admissible for every track, pruned by each track's Feasibility. Returns the kept key
// indices; empty when options.max_keys is set and the path needs more keys (nodes leave the
// queue in order of depth, so once one is too deep to end within the limit, all are).
std::vector<std::size_t> shortest_path(const Augmented& src, const std::vector<TrackSearch>& tracks,
                                       const ReduceOptions& options, std::size_t& tested) {
  const std::size_t n = src.times.size();
  std::vector<std::size_t> parent(n, ReduceResult::npos);
  std::vector<std::size_t> depth(options.max_keys > 0 ? n : 0, 0);  // segments from key 0
  std::vector<std::size_t> hint(n * tracks.size(), 0);
  parent[0] = 0;
  std::deque<std::size_t> queue{0};
  std::vector<Checker> checkers;
  for (std::size_t c = 0; c < tracks.size(); ++c)
    checkers.push_back(
        Checker{*tracks[c].grid, src.times, src.keys[c], options, tracks[c].cos_half_tol});
  const std::size_t cap = options.max_segment_keys == 0 ? n : options.max_segment_keys;
  const std::size_t per = tracks.empty() ? 1 : static_cast<std::size_t>(tracks[0].grid->per_key);
  std::vector<Feasibility> feasible;
  std::vector<Feasibility::Limits> limits;
  for (const TrackSearch& t : tracks) limits.emplace_back(t.tolerance, options.min_dot);
  while (!queue.empty() && parent[n - 1] == ReduceResult::npos) {
    const std::size_t i = queue.front();
    queue.pop_front();
    if (options.max_keys > 0 && depth[i] + 2 > options.max_keys) return {};
    feasible.clear();
    for (std::size_t c = 0; c < tracks.size(); ++c)
      feasible.emplace_back(src.keys[c][i], src.times[i], limits[c],
                            options.player != Player::Nlerp);
    // Feeds the key points among the grid points [g0, g1) of every track; false once any track
    // closes. Each point's conditions are necessary on their own, so feeding the keys alone is
    // a weaker but still sound pruning: the search finds the same path. It is cheaper because
    // the admissibility test that follows fails at its first (hinted) point on dense data.
    auto feed = [&](std::size_t g0, std::size_t g1) {
      for (std::size_t c = 0; c < tracks.size(); ++c)
        for (std::size_t g = (g0 + per - 1) / per * per; g < g1; g += per)
          if (!feasible[c].feed(tracks[c].grid->t[g], tracks[c].grid->q[g])) return false;
      return true;
    };
    for (std::size_t j = i + 1; j < n && j - i <= cap; ++j) {
      const bool open = feed((j - 1) * per + 1, j * per);
      if (!open && j > i + 1) break;
      if (parent[j] == ReduceResult::npos) {
        ++tested;
        bool ok = true;
        for (std::size_t c = 0; ok && j > i + 1 && c < tracks.size(); ++c)
          ok = checkers[c].admissible(i, j, hint[i * tracks.size() + c]);
        if (ok) {
          parent[j] = i;
          if (!depth.empty()) depth[j] = depth[i] + 1;
          queue.push_back(j);
          if (j == n - 1) break;
        }
      }
      if (!open || !feed(j * per, j * per + 1)) break;
    }
  }
  std::vector<std::size_t> path;
  for (std::size_t k = n - 1;; k = parent[k]) {
    path.push_back(k);
    if (k == 0) break;
  }
  std::reverse(path.begin(), path.end());
  return path;
}

// Makes every consecutive pair's dot non-negative: every kept pair is played short-arc, so
// aligning signs changes nothing and makes the direction explicit.
void make_signs_continuous(std::vector<glm::quat>& values) {
  for (std::size_t k = 1; k < values.size(); ++k)
    if (glm::dot(values[k - 1], values[k]) < 0.0f) values[k] = -values[k];
}

// The best single value for the whole curve, if one is within tolerance everywhere.
bool find_constant(const Grid& grid, const ReduceOptions& options, double cos_half_tol,
                   glm::dquat& value) {
  glm::dquat sum(0.0, 0.0, 0.0, 0.0);
  const glm::dquat& first = grid.q.front();
  for (const glm::dquat& q : grid.q) sum += glm::dot(q, first) < 0.0 ? -q : q;
  const glm::dquat candidates[2] = {normalized(sum), first};
  for (const glm::dquat& c : candidates) {
    bool ok = true;
    for (std::size_t g = 0; ok && g < grid.q.size(); ++g) {
      ok = std::abs(glm::dot(c, grid.q[g])) >= cos_half_tol &&
           !(options.check && options.check(static_cast<float>(grid.t[g]), grid.q[g], c) > 1.0);
    }
    if (ok) {
      value = glm::dot(c, first) < 0.0 ? -c : c;
      return true;
    }
  }
  return false;
}

}  // namespace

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

ReduceResult reduce(std::span<const float> times, std::span<const glm::quat> values,
                    const ReduceOptions& options) {
  const std::size_t n0 = std::min(times.size(), values.size());
  if (n0 == 0) return {};
  return detail::reduce(detail::source_curve(times, values, options.min_dot, options.subdivisions),
                        times, values, options);
}

ReduceResult detail::reduce(const SourceCurve& curve, std::span<const float> times,
                            std::span<const glm::quat> values, const ReduceOptions& options) {
  ReduceResult result;
  const std::size_t n0 = std::min(times.size(), values.size());
  if (n0 == 0) return result;
  const auto src_t = times.first(n0);
  const auto src_q = values.first(n0);
  const Augmented& src = curve.keys;
  result.inserted = src.inserted;
  const std::size_t n = src.times.size();
  std::vector<TrackSearch> tracks(1);
  tracks[0].grid = &curve.grid;
  tracks[0].tolerance = std::max(0.0, options.tolerance_rad);
  tracks[0].cos_half_tol = std::cos(0.5 * std::min(tracks[0].tolerance, kPi));

  auto emit = [&](std::size_t k, const glm::dquat& q, std::size_t index) {
    result.times.push_back(static_cast<float>(src.times[k]));
    result.values.push_back(to_f(q));
    result.source_index.push_back(index);
  };
  glm::dquat constant_value = src.keys[0][0];
  if (n == 1 || (options.detect_constant &&
                 find_constant(curve.grid, options, tracks[0].cos_half_tol, constant_value))) {
    result.constant = true;
    emit(0, constant_value, n == 1 ? src.source_index[0] : ReduceResult::npos);
    if (options.keep_duration && n > 1) emit(n - 1, constant_value, ReduceResult::npos);
  } else {
    const std::vector<std::size_t> path =
        shortest_path(src, tracks, options, result.segments_tested);
    if (path.empty()) {
      result.gave_up = true;
      return result;
    }
    for (std::size_t k : path) emit(k, src.keys[0][k], src.source_index[k]);
  }
  make_signs_continuous(result.values);
  if (options.measure)
    result.max_angle_rad =
        max_angle_error(curve, src_t, src_q, result.times, result.values, options.player);
  return result;
}

ReduceResult keep_every_key(std::span<const float> times, std::span<const glm::quat> values) {
  ReduceResult result;
  const std::size_t n = std::min(times.size(), values.size());
  result.times.assign(times.begin(), times.begin() + static_cast<std::ptrdiff_t>(n));
  result.values.reserve(n);
  for (std::size_t k = 0; k < n; ++k) result.values.push_back(to_f(normalized(to_d(values[k]))));
  make_signs_continuous(result.values);
  return result;
}

SharedReduceResult reduce_shared(std::span<const float> times,
                                 std::span<const std::span<const glm::quat>> tracks,
                                 std::span<const double> tolerance_rad,
                                 const ReduceOptions& options) {
  SharedReduceResult result;
  const std::size_t n0 = times.size();
  if (n0 == 0 || tracks.empty()) return result;
  const Augmented src = augment(times, tracks, options.min_dot);
  result.inserted = src.inserted;
  const int sub = std::max(0, options.subdivisions);
  std::vector<TrackSearch> search(tracks.size());
  std::vector<Grid> grids;
  grids.reserve(tracks.size());
  for (std::size_t c = 0; c < tracks.size(); ++c) {
    search[c].grid = &grids.emplace_back(make_grid(src.times, src.keys[c], sub));
    search[c].tolerance =
        std::max(0.0, c < tolerance_rad.size() ? tolerance_rad[c] : options.tolerance_rad);
    search[c].cos_half_tol = std::cos(0.5 * std::min(search[c].tolerance, kPi));
  }
  ReduceOptions opts = options;
  opts.check = nullptr;  // per-point checks are per track; not used for shared times
  opts.max_keys = 0;
  const std::vector<std::size_t> path =
      src.times.size() == 1 ? std::vector<std::size_t>{0}
                            : shortest_path(src, search, opts, result.segments_tested);
  result.values.resize(tracks.size());
  for (std::size_t k : path) {
    result.times.push_back(static_cast<float>(src.times[k]));
    result.source_index.push_back(src.source_index[k]);
  }
  for (std::size_t c = 0; c < tracks.size(); ++c) {
    for (std::size_t k : path) result.values[c].push_back(to_f(src.keys[c][k]));
    make_signs_continuous(result.values[c]);
    result.max_angle_rad.push_back(max_angle_error(times, tracks[c].first(n0), result.times,
                                                   result.values[c], options.player, sub));
  }
  return result;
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
