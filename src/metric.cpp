// The error metric (see metric.hpp and DESIGN.md). For every time of the dense grid both versions
// are posed with the same translations and scales, taken through forward kinematics in double,
// and each node's six virtual vertices (+-x, +-y, +-z at the shell distance in model space)
// compared. Four grid times are taken through forward kinematics at once (measure_lanes.hpp, the
// scalar arithmetic lane by lane), then folded in time order. Storage is sized once; the loop
// over time does not allocate.
#include "rotclean/metric.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "measure_lanes.hpp"
#include "measure_subset.hpp"
#include "parallel.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "track_cursor.hpp"

namespace rotclean {
namespace {

const RotationTrack& reference_track(const Animation& anim,
                                     std::span<const RotationTrack* const> reference,
                                     std::size_t i) {
  return i < reference.size() && reference[i] ? *reference[i] : anim.rotations[i].track;
}

const detail::PlayedTrack* candidate_track(std::span<const detail::PlayedTrack> candidate,
                                           std::size_t i) {
  return i < candidate.size() && candidate[i].track ? &candidate[i] : nullptr;
}

// Whether packed keys play as `ref` up to signs: plays_same_up_to_signs over windows that
// overlap by one key (its test looks at each key and the one before), most ending at the first.
bool packed_plays_same(const detail::PackedKeys& packed, const std::vector<glm::quat>& ref) {
  const std::size_t n = ref.size();
  if (packed.size() != n) return false;
  std::array<glm::quat, 256> window;
  for (std::size_t first = 0; first < n;) {
    const std::size_t start = first == 0 ? 0 : first - 1;
    const std::size_t count = std::min(window.size(), n - start);
    const std::span<glm::quat> keys(window.data(), count);
    packed.keys(start, keys);
    if (!plays_same_up_to_signs(keys, std::span<const glm::quat>(ref).subspan(start, count)))
      return false;
    first = start + count;
  }
  return true;
}

// Whether `play` plays candidate track i exactly as the reference's track is played (the same
// keys, blend and normalization): then the reference's value is used and that track adds no
// error to that play (a lossless clean's tracks, for players that renormalize).
bool plays_as_reference(const Animation& anim, std::span<const RotationTrack* const> reference,
                        std::span<const detail::PlayedTrack> candidate, std::size_t i,
                        const CandidatePlay& play, const MeasureOptions& options) {
  if (play.blend != options.reference_blend) return false;
  const detail::PlayedTrack* played = candidate_track(candidate, i);
  if (!played) return true;
  if (play.as_decoded != options.reference_as_decoded) return false;
  const RotationTrack* c = played->track;
  const RotationTrack& r = reference_track(anim, reference, i);
  if (c == &r && !played->packed) return true;
  if (c->interpolation != r.interpolation || c->interpolation == Interpolation::CubicSpline ||
      c->times != r.times)
    return false;
  if (played->packed) return packed_plays_same(*played->packed, r.values);
  return c->values.size() == r.values.size() && plays_same_up_to_signs(c->values, r.values);
}

void normalize_all(std::span<glm::dquat> rotations) {
  for (glm::dquat& q : rotations) {
    const double len2 = glm::dot(q, q);
    if (len2 > 0.0 && len2 != 1.0) q = q * (1.0 / std::sqrt(len2));
  }
}

void add_times(const std::vector<float>& times, float lo, float hi, std::vector<float>& out) {
  for (float t : times)
    if (t >= lo && t <= hi) out.push_back(t);
}

}  // namespace

std::vector<float> dense_grid(const Animation& anim,
                              std::span<const RotationTrack* const> reference,
                              std::span<const RotationTrack* const> candidate,
                              const MeasureOptions& options) {
  const float lo = std::min(anim.start, anim.end), hi = std::max(anim.start, anim.end);
  std::vector<float> keys = {lo, hi};
  // Tracks usually share their times (one input accessor): each distinct list is added once
  // (a differing list usually differs in its size or its first keys, so the check is cheap).
  std::vector<const std::vector<float>*> added;
  auto add_track = [&](const std::vector<float>& times) {
    for (const std::vector<float>* a : added)
      if (a == &times || *a == times) return;
    add_times(times, lo, hi, keys);
    added.push_back(&times);
  };
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    add_track(reference_track(anim, reference, i).times);
    if (i < candidate.size() && candidate[i]) add_track(candidate[i]->times);
  }
  for (const Vec3Channel& ch : anim.translations) add_track(ch.track.times);
  for (const Vec3Channel& ch : anim.scales) add_track(ch.track.times);
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());

  std::vector<float> grid;
  const int sub = std::max(0, options.subdivisions);
  grid.reserve(keys.size() * (sub + 1));
  for (std::size_t i = 0; i < keys.size(); ++i) {
    grid.push_back(keys[i]);
    if (i + 1 == keys.size()) break;
    const double a = keys[i], b = keys[i + 1];
    for (int k = 1; k <= sub; ++k) {
      const float t = static_cast<float>(a + (b - a) * k / (sub + 1));
      if (t > keys[i] && t < keys[i + 1]) grid.push_back(t);
    }
  }
  // Both parts are sorted already (keys and the points between them; the uniform grid):
  // merged, not sorted again.
  if (options.grid_hz > 0) {
    const std::vector<float> uniform = uniform_grid(lo, hi, options.grid_hz);
    const auto middle = static_cast<std::ptrdiff_t>(grid.size());
    grid.insert(grid.end(), uniform.begin(), uniform.end());
    std::inplace_merge(grid.begin(), grid.begin() + middle, grid.end());
  }
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  return grid;
}

namespace {

// What one block of the grid found: per node the errors and the sums for the mean angle.
struct BlockResult {
  std::vector<NodeError> errors;
  std::vector<double> angle_sum;
  std::vector<float> worst_angle_time;
};

// Measures one block of grid times; storage is sized once and the loop does not allocate.
struct Measurer {
  const Skeleton& skeleton;
  const Animation& anim;
  std::span<const RotationTrack* const> reference;
  std::span<const detail::PlayedTrack> candidate;
  const MeasureOptions& options;
  std::span<const CandidatePlay> plays;
  std::vector<bool> differs;  // the candidate may play the node's rotation differently
  // Per play and track: played as the reference plays it (plays_as_reference); a play with no
  // other track adds nothing and is skipped.
  std::vector<std::vector<char>> same;
  std::vector<char> play_differs;
  // Nodes measured (empty: all) and nodes posed: those and their ancestors (empty: all).
  std::span<const char> nodes;
  std::vector<char> active;

  bool measured(std::size_t j) const { return nodes.empty() || nodes[j]; }
  bool posed(int node) const { return active.empty() || active[static_cast<std::size_t>(node)]; }

  // The cursors of one block: the reference's, and per play the candidate's (a null entry:
  // the reference's track, played that way; nullopt where the reference's value is used).
  struct Cursors {
    std::vector<detail::TrackCursor> ref;
    std::vector<std::vector<std::optional<detail::TrackCursor>>> cand;
    std::vector<std::size_t> translation, scale;  // sample()'s hints per channel
    std::vector<detail::DecodedKeys> decoded;     // per track, shared by its plays' cursors
    // The cursors point into `decoded`: moved, its buffer stays; a copy would point into this.
    Cursors() = default;
    Cursors(Cursors&&) = default;
    Cursors(const Cursors&) = delete;
    Cursors& operator=(const Cursors&) = delete;
  };

  Cursors cursors() const {
    Cursors c;
    c.translation.assign(anim.translations.size(), 0);
    c.scale.assign(anim.scales.size(), 0);
    const std::size_t tracks = anim.rotations.size();
    c.decoded.resize(tracks);  // sized once: the cursors point into it
    for (std::size_t i = 0; i < tracks; ++i)
      c.ref.emplace_back(reference_track(anim, reference, i), options.reference_blend,
                         options.reference_as_decoded);
    for (const CandidatePlay& play : plays) {
      c.cand.emplace_back(tracks);
      for (std::size_t i = 0; i < tracks; ++i) {
        const detail::PlayedTrack* track = candidate_track(candidate, i);
        if (same[c.cand.size() - 1][i]) continue;
        if (track)
          c.cand.back()[i].emplace(*track->track, play.blend, play.as_decoded, track->packed,
                                   &c.decoded[i]);
        else
          c.cand.back()[i].emplace(reference_track(anim, reference, i), play.blend,
                                   play.as_decoded);
      }
    }
    return c;
  }

  // `ref` holds the rest pose (lanes()) wherever no channel animates it: only the animated
  // entries are written.
  void pose_reference(float t, Cursors& cur, Pose& ref) const {
    const std::size_t n = skeleton.parent.size();
    for (std::size_t c = 0; c < anim.translations.size(); ++c) {
      const Vec3Channel& ch = anim.translations[c];
      if (ch.node >= 0 && std::size_t(ch.node) < n)
        ref.translation[ch.node] = glm::dvec3(sample(ch.track, t, cur.translation[c]));
    }
    for (std::size_t c = 0; c < anim.scales.size(); ++c) {
      const Vec3Channel& ch = anim.scales[c];
      if (ch.node >= 0 && std::size_t(ch.node) < n)
        ref.scale[ch.node] = glm::dvec3(sample(ch.track, t, cur.scale[c]));
    }
    for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
      const int node = anim.rotations[i].node;
      if (node < 0 || std::size_t(node) >= n || !posed(node)) continue;
      glm::dquat& q = ref.rotation[static_cast<std::size_t>(node)];
      q = cur.ref[i].at(t);
      // The source as the spec means it: unit rotations (the rest ones were made so once).
      if (!options.reference_as_decoded) normalize_all(std::span<glm::dquat>(&q, 1));
    }
  }

  // `cand` equals `ref` wherever no channel animates (lanes()): the animated entries are
  // copied from `ref`, then the play's own tracks overwrite theirs.
  void pose_candidate(float t, const CandidatePlay& play,
                      std::vector<std::optional<detail::TrackCursor>>& cur, const Pose& ref,
                      Pose& cand) const {
    const std::size_t n = skeleton.parent.size();
    for (const Vec3Channel& ch : anim.translations)
      if (ch.node >= 0 && std::size_t(ch.node) < n)
        cand.translation[ch.node] = ref.translation[ch.node];
    for (const Vec3Channel& ch : anim.scales)
      if (ch.node >= 0 && std::size_t(ch.node) < n) cand.scale[ch.node] = ref.scale[ch.node];
    for (const RotationChannel& ch : anim.rotations)
      if (ch.node >= 0 && std::size_t(ch.node) < n) cand.rotation[ch.node] = ref.rotation[ch.node];
    for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
      const int node = anim.rotations[i].node;
      if (node < 0 || std::size_t(node) >= n || !cur[i] || !posed(node)) continue;
      const glm::dquat q = cur[i]->at(t);
      cand.rotation[node] = play.as_decoded ? q : glm::normalize(q);
    }
  }

  // Storage of one block, sized once: kLanes grid times are posed and taken through forward
  // kinematics together (measure_lanes.hpp), then folded in time order.
  struct Lanes {
    std::array<Pose, detail::kLanes> ref;
    std::vector<std::array<Pose, detail::kLanes>> cand;  // per play
    std::vector<detail::AffineLanes> world_ref;
    std::vector<std::vector<detail::AffineLanes>> world_cand;  // per play
    std::vector<detail::AxesLanes> axes;
    std::size_t nodes = 0;
    std::vector<double> mm;   // per play, node and lane
    std::vector<double> deg;  // local angles (options.angles), the same way
    // Where play p's lanes of node j start in mm and deg.
    std::size_t slot(std::size_t p, std::size_t j) const {
      return (p * nodes + j) * detail::kLanes;
    }
  };

  Lanes lanes() const {
    const std::size_t n = skeleton.parent.size();
    Lanes s;
    // The rest pose, rotations unit unless played as decoded: what posing leaves wherever no
    // channel animates.
    Pose rest = rest_pose(skeleton);
    if (!options.reference_as_decoded) normalize_all(rest.rotation);
    s.ref.fill(rest);
    s.cand.assign(plays.size(), s.ref);
    s.world_ref.resize(n);
    s.world_cand.assign(plays.size(), std::vector<detail::AffineLanes>(n));
    s.axes.resize(n);
    s.nodes = n;
    s.mm.assign(plays.size() * n * detail::kLanes, 0.0);
    s.deg.assign(s.mm.size(), 0.0);
    return s;
  }

  // Poses and world matrices of times [0, count) (count <= kLanes; unused lanes repeat the
  // last time's poses), the axes and every play's vertex errors.
  void measure_lanes(std::span<const float> times, Cursors& cur, Lanes& s) const {
    const std::size_t n = skeleton.parent.size(), count = times.size();
    const double shell = options.shell_mm / 1000.0;  // scene units are metres
    std::array<const Pose*, detail::kLanes> pose{};
    for (std::size_t l = 0; l < detail::kLanes; ++l) {
      if (l < count) pose_reference(times[l], cur, s.ref[l]);
      pose[l] = &s.ref[std::min(l, count - 1)];
    }
    detail::world_lanes(skeleton, pose, active, s.world_ref);
    for (std::size_t j = 0; j < n; ++j)
      if (measured(j)) detail::vertex_axes_lanes(s.world_ref[j], shell, s.axes[j]);
    for (std::size_t p = 0; p < plays.size(); ++p) {
      if (!play_differs[p]) continue;
      for (std::size_t l = 0; l < detail::kLanes; ++l) {
        Pose& cand = s.cand[p][l];
        if (l < count) pose_candidate(times[l], plays[p], cur.cand[p], s.ref[l], cand);
        pose[l] = &s.cand[p][std::min(l, count - 1)];
      }
      detail::world_lanes(skeleton, pose, active, s.world_cand[p]);
      for (std::size_t j = 0; j < n; ++j)
        if (measured(j)) {
          double mm[detail::kLanes];
          detail::vertex_error_mm_lanes(s.world_ref[j], s.world_cand[p][j], s.axes[j], mm);
          std::copy(mm, mm + detail::kLanes, &s.mm[s.slot(p, j)]);
          if (options.angles && differs[j]) angles_lanes(s, p, j);
        }
    }
  }

  // Play p's local angles of node j, per lane.
  void angles_lanes(Lanes& s, std::size_t p, std::size_t j) const {
    detail::QuatLanes a, b;
    for (std::size_t l = 0; l < detail::kLanes; ++l) {
      const glm::dquat& r = s.ref[l].rotation[j];
      const glm::dquat& c = s.cand[p][l].rotation[j];
      a.c[0][l] = r.x;
      a.c[1][l] = r.y;
      a.c[2][l] = r.z;
      a.c[3][l] = r.w;
      b.c[0][l] = c.x;
      b.c[1][l] = c.y;
      b.c[2][l] = c.z;
      b.c[3][l] = c.w;
    }
    double deg[detail::kLanes];
    detail::local_angle_deg_lanes(a, b, deg);
    std::copy(deg, deg + detail::kLanes, &s.deg[s.slot(p, j)]);
  }

  // Folds the lanes into `out` time by time, play by play, node by node: the order a scalar
  // walk takes (maxima keep their first time on ties).
  void fold_lanes(std::span<const float> times, const Lanes& s, std::vector<double>& worst_deg,
                  BlockResult& out) const {
    const std::size_t n = skeleton.parent.size();
    for (std::size_t l = 0; l < times.size(); ++l) {
      std::fill(worst_deg.begin(), worst_deg.end(), 0.0);
      for (std::size_t p = 0; p < plays.size(); ++p) {
        if (!play_differs[p]) continue;
        for (std::size_t j = 0; j < n; ++j) {
          if (!measured(j)) continue;
          NodeError& e = out.errors[j];
          const double mm = s.mm[s.slot(p, j) + l];
          if (mm > e.max_object_mm) {
            e.max_object_mm = mm;
            e.worst_time = times[l];
          }
          if (options.angles && differs[j])
            worst_deg[j] = std::max(worst_deg[j], s.deg[s.slot(p, j) + l]);
        }
      }
      if (!options.angles) continue;
      for (std::size_t j = 0; j < n; ++j) {
        out.angle_sum[j] += worst_deg[j];
        if (worst_deg[j] > out.errors[j].max_angle_deg) {
          out.errors[j].max_angle_deg = worst_deg[j];
          out.worst_angle_time[j] = times[l];
        }
      }
    }
  }

  BlockResult run(std::span<const float> times) const {
    const std::size_t n = skeleton.parent.size();
    BlockResult out{std::vector<NodeError>(n), std::vector<double>(n, 0.0),
                    std::vector<float>(n, 0.0f)};
    std::vector<double> worst_deg(n);
    Cursors cur = cursors();
    Lanes s = lanes();
    for (std::size_t b = 0; b < times.size(); b += detail::kLanes) {
      const std::span<const float> batch =
          times.subspan(b, std::min(detail::kLanes, times.size() - b));
      measure_lanes(batch, cur, s);
      fold_lanes(batch, s, worst_deg, out);
    }
    return out;
  }
};

}  // namespace

std::vector<NodeError> measure_worst(const Skeleton& skeleton, const Animation& anim,
                                     std::span<const RotationTrack* const> reference,
                                     std::span<const RotationTrack* const> candidate,
                                     const MeasureOptions& options,
                                     std::span<const CandidatePlay> plays) {
  return detail::measure_worst(skeleton, anim, reference, candidate, options, plays, {});
}

namespace {

// The nodes marked and every ancestor of one.
std::vector<char> with_ancestors(const Skeleton& skeleton, std::span<const char> nodes) {
  std::vector<char> active(nodes.begin(), nodes.end());
  for (std::size_t j = 0; j < active.size(); ++j) {
    if (!nodes[j]) continue;
    for (int p = skeleton.parent[j]; p >= 0 && !active[static_cast<std::size_t>(p)];
         p = skeleton.parent[static_cast<std::size_t>(p)])
      active[static_cast<std::size_t>(p)] = 1;
  }
  return active;
}

// The blocks' results merged in time order: maxima (first time on ties) and sums come out the
// same whatever the number of jobs (sums up to their rounding).
std::vector<NodeError> merge_blocks(const std::vector<BlockResult>& parts,
                                    const std::vector<bool>& has_rotation, std::size_t grid_size) {
  const std::size_t n = has_rotation.size();
  std::vector<NodeError> errors(n);
  std::vector<double> angle_sum(n, 0.0);
  std::vector<float> worst_angle_time(n, 0.0f);
  for (const BlockResult& part : parts)
    for (std::size_t j = 0; j < n; ++j) {
      const NodeError& e = part.errors[j];
      if (e.max_object_mm > errors[j].max_object_mm) {
        errors[j].max_object_mm = e.max_object_mm;
        errors[j].worst_time = e.worst_time;
      }
      if (e.max_angle_deg > errors[j].max_angle_deg) {
        errors[j].max_angle_deg = e.max_angle_deg;
        worst_angle_time[j] = part.worst_angle_time[j];
      }
      angle_sum[j] += part.angle_sum[j];
    }
  for (std::size_t j = 0; j < n; ++j) {
    if (has_rotation[j] && grid_size > 0) errors[j].mean_angle_deg = angle_sum[j] / grid_size;
    if (errors[j].max_object_mm == 0.0) errors[j].worst_time = worst_angle_time[j];
  }
  return errors;
}

}  // namespace

std::vector<NodeError> detail::measure_worst(const Skeleton& skeleton, const Animation& anim,
                                             std::span<const RotationTrack* const> reference,
                                             std::span<const RotationTrack* const> candidate,
                                             const MeasureOptions& options,
                                             std::span<const CandidatePlay> plays,
                                             std::span<const char> nodes) {
  return measure_worst(skeleton, anim, reference, played_tracks(candidate), options, plays, nodes);
}

std::vector<float> detail::dense_grid(const Animation& anim,
                                      std::span<const RotationTrack* const> reference,
                                      std::span<const PlayedTrack> candidate,
                                      const MeasureOptions& options) {
  std::vector<const RotationTrack*> tracks;
  tracks.reserve(candidate.size());
  for (const PlayedTrack& t : candidate) tracks.push_back(t.track);
  return rotclean::dense_grid(anim, reference, tracks, options);
}

std::vector<NodeError> detail::measure_worst(const Skeleton& skeleton, const Animation& anim,
                                             std::span<const RotationTrack* const> reference,
                                             std::span<const PlayedTrack> candidate,
                                             const MeasureOptions& options,
                                             std::span<const CandidatePlay> plays,
                                             std::span<const char> nodes) {
  const std::size_t n = skeleton.parent.size();
  if (!nodes.empty() && nodes.size() != n) nodes = {};
  const std::vector<float> grid = dense_grid(anim, reference, candidate, options);
  Measurer m{skeleton,
             anim,
             reference,
             candidate,
             options,
             plays,
             std::vector<bool>(n, false),
             {},
             std::vector<char>(plays.size(), 0),
             nodes,
             nodes.empty() ? std::vector<char>{} : with_ancestors(skeleton, nodes)};
  for (const CandidatePlay& play : plays) {
    m.same.emplace_back(anim.rotations.size(), 0);
    for (std::size_t i = 0; i < anim.rotations.size(); ++i)
      m.same.back()[i] = plays_as_reference(anim, reference, candidate, i, play, options);
  }
  std::vector<bool> has_rotation(n, false);
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    const int node = anim.rotations[i].node;
    if (node < 0 || std::size_t(node) >= n) continue;
    has_rotation[node] = true;
    for (std::size_t p = 0; p < plays.size(); ++p)
      if (!m.same[p][i]) {
        m.differs[node] = true;
        m.play_differs[p] = 1;
      }
  }
  // Blocks of the grid in time order, merged in that order (merge_blocks).
  const std::size_t blocks = detail::block_count(grid.size(), options.jobs, 512);
  std::vector<BlockResult> parts(blocks);
  detail::parallel_blocks(grid.size(), blocks, [&](std::size_t b, std::size_t lo, std::size_t hi) {
    parts[b] = m.run(std::span<const float>(grid).subspan(lo, hi - lo));
  });
  return merge_blocks(parts, has_rotation, grid.size());
}

std::vector<NodeError> measure(const Skeleton& skeleton, const Animation& anim,
                               std::span<const RotationTrack* const> reference,
                               std::span<const RotationTrack* const> candidate,
                               const MeasureOptions& options) {
  const CandidatePlay play{options.candidate_blend, options.candidate_as_decoded};
  return measure_worst(skeleton, anim, reference, candidate, options,
                       std::span<const CandidatePlay>(&play, 1));
}

}  // namespace rotclean
