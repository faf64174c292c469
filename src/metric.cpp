// The error metric (see metric.hpp and DESIGN.md). For every time of the dense grid both versions
// are posed with the same translations and scales, taken through forward kinematics in double,
// and each node's six virtual vertices (+-x, +-y, +-z at the shell distance in model space)
// compared. Storage is sized once; the loop over time does not allocate.
#include "rotclean/metric.hpp"

#include <algorithm>
#include <cmath>

#include "rotclean/playback.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"

namespace rotclean {
namespace {

const RotationTrack& reference_track(const Animation& anim,
                                     std::span<const RotationTrack* const> reference,
                                     std::size_t i) {
  return i < reference.size() && reference[i] ? *reference[i] : anim.rotations[i].track;
}

const RotationTrack* candidate_track(std::span<const RotationTrack* const> candidate,
                                     std::size_t i) {
  return i < candidate.size() ? candidate[i] : nullptr;
}

// Largest displacement of a node's virtual vertices between the world matrices a and b, in
// scene units. The vertex along local axis k sits at shell / |column k of a|, so it is `shell`
// away from the joint in model space whatever the accumulated scale; a vertex at +-o along k
// moves by |D_k o +- D_3| with D = a - b (3x4 part).
double vertex_error(const glm::dmat4& a, const glm::dmat4& b, double shell) {
  const glm::dvec3 d3 = glm::dvec3(a[3]) - glm::dvec3(b[3]);
  double worst = glm::length(d3);
  for (int k = 0; k < 3; ++k) {
    const double column = glm::length(glm::dvec3(a[k]));
    if (!(column > 0.0) || !std::isfinite(column)) continue;  // degenerate axis: joint only
    const glm::dvec3 dk = (glm::dvec3(a[k]) - glm::dvec3(b[k])) * (shell / column);
    worst = std::max({worst, glm::length(dk + d3), glm::length(dk - d3)});
  }
  return worst;
}

void normalize_all(std::vector<glm::dquat>& rotations) {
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
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    add_times(reference_track(anim, reference, i).times, lo, hi, keys);
    if (const RotationTrack* c = candidate_track(candidate, i)) add_times(c->times, lo, hi, keys);
  }
  for (const Vec3Channel& ch : anim.translations) add_times(ch.track.times, lo, hi, keys);
  for (const Vec3Channel& ch : anim.scales) add_times(ch.track.times, lo, hi, keys);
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
  if (options.grid_hz > 0) {
    const std::vector<float> uniform = uniform_grid(lo, hi, options.grid_hz);
    grid.insert(grid.end(), uniform.begin(), uniform.end());
  }
  std::sort(grid.begin(), grid.end());
  grid.erase(std::unique(grid.begin(), grid.end()), grid.end());
  return grid;
}

std::vector<NodeError> measure(const Skeleton& skeleton, const Animation& anim,
                               std::span<const RotationTrack* const> reference,
                               std::span<const RotationTrack* const> candidate,
                               const MeasureOptions& options) {
  const std::size_t n = skeleton.parent.size();
  std::vector<NodeError> errors(n);
  const std::vector<float> grid = dense_grid(anim, reference, candidate, options);
  const double shell = options.shell_mm / 1000.0;  // scene units are metres

  const bool same_blend = options.reference_blend == options.candidate_blend;
  // has_rotation: the node has a rotation channel (its local angle is reported); differs: the
  // candidate may play it differently (otherwise its angle is 0 and need not be computed).
  std::vector<bool> has_rotation(n, false), differs(n, false);
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    const int node = anim.rotations[i].node;
    if (node < 0 || std::size_t(node) >= n) continue;
    has_rotation[node] = true;
    if (candidate_track(candidate, i) || !same_blend) differs[node] = true;
  }
  std::vector<double> angle_sum(n, 0.0);
  std::vector<double> worst_angle_time(n, 0.0);

  Pose ref = rest_pose(skeleton), cand = ref;
  std::vector<glm::dmat4> world_ref(n), world_cand(n);
  const bool as_decoded = options.candidate_as_decoded;
  for (float t : grid) {
    pose_at(skeleton, anim, reference, t, options.reference_blend, ref);
    if (options.reference_as_decoded) {
      for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
        const int node = anim.rotations[i].node;
        if (node >= 0 && std::size_t(node) < n)
          ref.rotation[node] =
              sample_as_decoded(reference_track(anim, reference, i), t, options.reference_blend);
      }
    } else {
      normalize_all(ref.rotation);  // the source as the spec means it (rest rotations included)
    }
    cand.rotation = ref.rotation;  // same sizes: copies without allocating
    cand.translation = ref.translation;
    cand.scale = ref.scale;
    for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
      const int node = anim.rotations[i].node;
      if (node < 0 || std::size_t(node) >= n) continue;
      const RotationTrack* c = candidate_track(candidate, i);
      if (!c) {
        if (same_blend) continue;  // the reference's value, already in place
        c = &reference_track(anim, reference, i);
      }
      if (as_decoded) {
        cand.rotation[node] = sample_as_decoded(*c, t, options.candidate_blend);
      } else {
        cand.rotation[node] = glm::normalize(glm::dquat(sample(*c, t, options.candidate_blend)));
      }
    }
    world_matrices(skeleton, ref, world_ref, false);
    world_matrices(skeleton, cand, world_cand, false);
    for (std::size_t j = 0; j < n; ++j) {
      NodeError& e = errors[j];
      const double mm = 1000.0 * vertex_error(world_ref[j], world_cand[j], shell);
      if (mm > e.max_object_mm) {
        e.max_object_mm = mm;
        e.worst_time = t;
      }
      if (differs[j]) {
        const double deg = angle_deg(glm::quat(ref.rotation[j]), glm::quat(cand.rotation[j]));
        angle_sum[j] += deg;
        if (deg > e.max_angle_deg) {
          e.max_angle_deg = deg;
          worst_angle_time[j] = t;
        }
      }
    }
  }
  for (std::size_t j = 0; j < n; ++j) {
    if (has_rotation[j] && !grid.empty()) errors[j].mean_angle_deg = angle_sum[j] / grid.size();
    if (errors[j].max_object_mm == 0.0) errors[j].worst_time = float(worst_angle_time[j]);
  }
  return errors;
}

}  // namespace rotclean
