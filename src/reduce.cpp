// Keyframe reduction: breadth-first shortest path over admissible segments, pruned by necessary
// conditions in the log map (see reduce.hpp for the argument). Everything runs in double
// precision on a dense grid precomputed once per track.
#include "rotclean/reduce.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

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

// Whether q can be within the tolerance of segment a->b's playback at parameter u, for either
// player: slerp's point lies within 0.017 w^3 (w the angle between a and b on the unit sphere,
// below 1.5) of nlerp's, and w is below 1.6 times the chord |a - b|, so the test allows 0.03
// chord^3 beyond the tolerance (plus rounding, ~1e-15). `chord_tol` is 2 sin(tolerance / 4),
// the chord of half the tolerance, which the admissibility test's dot allows. A necessary
// condition for the point to pass.
bool near_played(const glm::dquat& a, glm::dquat b, double u, const glm::dquat& q,
                 double chord_tol) {
  if (glm::dot(a, b) < 0.0) b = -b;
  const glm::dquat d = a - b;
  const double chord = std::sqrt(glm::dot(d, d));
  if (chord > 1.2) return true;  // too long for the bound: not tested
  const glm::dquat x = a * (1.0 - u) + b * u;
  const glm::dquat p = x * (1.0 / std::sqrt(glm::dot(x, x)));
  const glm::dquat m = p - q, s = p + q;
  const double near = std::sqrt(std::min(glm::dot(m, m), glm::dot(s, s)));
  return near <= chord_tol + 0.03 * chord * chord * chord + 1e-12;
}

// A lower bound on the keys shortest_path() keeps for one track, without testing a segment:
// the search tests no segment from key i beyond i's Feasibility reach (the first key fed that
// closes it), and a short segment whose interior keys are not all near its great circle fails.
// So every admissible segment from i ends at or before reach(i) below, and the fewest hops over
// those intervals (a jump game, solved level by level) bound the path's length. Returns 0 once
// the bound can no longer exceed `limit`: the caller then searches.
std::size_t keys_lower_bound(const Augmented& src, const TrackSearch& track,
                             const ReduceOptions& options, std::size_t limit) {
  constexpr std::size_t kReachCap = 16;   // feeds per start key before "anywhere"
  constexpr std::size_t kCircleSpan = 8;  // segments tested point by point up to this
  const std::size_t n = src.times.size();
  const Grid& grid = *track.grid;
  const auto per = static_cast<std::size_t>(grid.per_key);
  const std::span<const glm::dquat> keys = src.keys[0];
  const Feasibility::Limits limits(track.tolerance, options.min_dot);
  const double chord_tol = 2.0 * std::sin(0.25 * std::min(track.tolerance, kPi));
  const std::size_t cap = options.max_segment_keys == 0 ? n : options.max_segment_keys;
  auto reach = [&](std::size_t i) {
    const std::size_t last = std::min(n - 1, i + cap);
    Feasibility f(keys[i], src.times[i], limits, options.player != Player::Nlerp);
    std::size_t j = i + 1;
    while (j < last && f.feed(grid.t[j * per], grid.q[j * per]))
      if (++j - i > kReachCap) return last;
    if (j - i > kCircleSpan) return j;
    for (std::size_t e = j; e > i + 1; --e) {
      bool ok = std::abs(glm::dot(keys[i], keys[e])) >= options.min_dot;
      const double t0 = src.times[i], dt = src.times[e] - src.times[i];
      for (std::size_t m = i + 1; ok && m < e; ++m)
        ok = near_played(keys[i], keys[e], (grid.t[m * per] - t0) / dt, grid.q[m * per], chord_tol);
      if (ok) return e;
    }
    return i + 1;
  };
  // Level by level: keys [0, hi] are reachable within `levels` segments.
  std::size_t levels = 0, hi = 0, far = 0;
  for (std::size_t i = 0; hi < n - 1; ++levels, hi = far) {
    if (levels + 1 + (n - 1 - hi) <= limit) return 0;  // one segment per key left: no proof
    for (; i <= hi; ++i) far = std::max(far, reach(i));
  }
  return levels + 1;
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
    // A search that must give up is skipped when a cheap bound already shows it would.
    const std::size_t fewest =
        options.max_keys > 0 ? keys_lower_bound(src, tracks[0], options, options.max_keys) : 0;
    const std::vector<std::size_t> path =
        fewest > options.max_keys ? std::vector<std::size_t>{}
                                  : shortest_path(src, tracks, options, result.segments_tested);
    if (path.empty()) {
      result.gave_up = true;
      result.fewest_keys = std::max(fewest, options.max_keys + 1);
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

}  // namespace rotclean
