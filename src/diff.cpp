// `rotclean diff`: the comparisons (see diff.hpp). Each comparison is a reference and a candidate
// per rotation channel; both are evaluated at every time of metric.hpp's dense grid and the
// errors at that time come from rotclean::measure on a one-instant copy of the animation (every
// track reduced to its value at that time). That keeps the metric and the forward kinematics in
// metric.cpp / skeleton.cpp only, and lets a candidate be any curve (squad is not a glTF
// interpolation) without approximating it by a dense track.
#include "rotclean/diff.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <sstream>

#include "diff_eval.hpp"
#include "rotclean/error.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/skeleton.hpp"
#include "rotclean/squad.hpp"

namespace rotclean {

const char* to_string(DiffMode mode) {
  switch (mode) {
    case DiffMode::Slerp:
      return "slerp";
    case DiffMode::Nlerp:
      return "nlerp";
    case DiffMode::Step:
      return "step";
    case DiffMode::Squad:
      return "squad";
  }
  return "?";
}

std::vector<DiffMode> parse_diff_modes(std::string_view list) {
  std::vector<DiffMode> modes;
  std::size_t pos = 0;
  while (pos <= list.size()) {
    const std::size_t comma = std::min(list.find(',', pos), list.size());
    const std::string_view word = list.substr(pos, comma - pos);
    DiffMode mode;
    if (word == "slerp")
      mode = DiffMode::Slerp;
    else if (word == "nlerp")
      mode = DiffMode::Nlerp;
    else if (word == "step")
      mode = DiffMode::Step;
    else if (word == "squad")
      mode = DiffMode::Squad;
    else
      throw UsageError("unknown mode '" + std::string(word) +
                       "' (modes: slerp, nlerp, step, squad)");
    if (std::find(modes.begin(), modes.end(), mode) == modes.end()) modes.push_back(mode);
    pos = comma + 1;
  }
  return modes;
}

namespace detail::diff_eval {

// The track as a player sees it: LINEAR / STEP keys normalized (sign classes kept, so the turn
// direction is the source's); CUBICSPLINE exactly as stored (its result is normalized anyway).
RotationTrack as_played(const RotationTrack& track) {
  RotationTrack t = track;
  if (t.interpolation != Interpolation::CubicSpline) normalize_keys(t.values);
  return t;
}

// The key values alone, to be played with `interpolation`.
RotationTrack keys_only(const RotationTrack& ref, Interpolation interpolation) {
  RotationTrack t;
  t.interpolation = interpolation;
  t.times = ref.times;
  t.values = ref.values;
  if (ref.interpolation == Interpolation::CubicSpline) normalize_keys(t.values);
  return t;
}

Candidate make_candidate(const RotationTrack& ref, DiffMode mode,
                         const std::vector<float>* rate_grid) {
  Candidate c;
  if (!rate_grid) {  // the same keys, played with the mode
    switch (mode) {
      case DiffMode::Slerp:
        c.track = keys_only(ref, Interpolation::Linear);
        break;
      case DiffMode::Nlerp:
        c.track = keys_only(ref, Interpolation::Linear);
        c.blend = Blend::Nlerp;
        break;
      case DiffMode::Step:
        c.track = keys_only(ref, Interpolation::Step);
        break;
      case DiffMode::Squad:
        c.track = keys_only(ref, Interpolation::Linear);
        c.squad = make_squad(c.track.times, c.track.values);
        break;
    }
    return c;
  }
  // Resampled on the grid: LINEAR source keys blended with the mode (step bakes the slerp
  // values and holds them), CUBICSPLINE with its own interpolation; then played as glTF would.
  const std::vector<float>& grid = *rate_grid;
  if (ref.interpolation == Interpolation::Step) {  // clean --rate keeps STEP tracks too
    c.track = ref;
    return c;
  }
  switch (mode) {
    case DiffMode::Slerp:
      c.track = resample(ref, grid, Blend::Slerp);
      break;
    case DiffMode::Nlerp:
      c.track = resample(ref, grid, Blend::Nlerp);
      break;
    case DiffMode::Step:
      c.track = resample(ref, grid, Blend::Slerp);
      c.track.interpolation = Interpolation::Step;
      break;
    case DiffMode::Squad: {
      if (ref.interpolation != Interpolation::Linear) {
        c.track = resample(ref, grid, Blend::Slerp);
        break;
      }
      const SquadCurve curve = make_squad(ref.times, ref.values);
      c.track.interpolation = Interpolation::Linear;
      c.track.times = grid;
      c.track.values.reserve(grid.size());
      for (float t : grid) c.track.values.push_back(sample(curve, t));
      normalize_keys(c.track.values);
      make_continuous(c.track.values);
      break;
    }
  }
  return c;
}

// A constant track (a channel missing in B: its node stays at rest).
Candidate constant_candidate(const glm::quat& q, float time) {
  Candidate c;
  c.track.interpolation = Interpolation::Linear;
  c.track.times = {time};
  c.track.values = {q};
  return c;
}

std::string node_label(const Document& doc, int node) {
  if (node >= 0 && node < int(doc.nodes.size()) && !doc.nodes[node].name.empty())
    return doc.nodes[node].name;
  // Appended, not "#" + string: GCC 12 warns falsely (-Wrestrict) on that operator+ inlined.
  std::string label = "#";
  label += std::to_string(node);
  return label;
}

std::string animation_label(const Animation& anim, int index) {
  std::string label = anim.name.empty() ? "#" : "'";
  label += anim.name.empty() ? std::to_string(index) : anim.name + "'";
  return label;
}

// The animation reduced to one instant: every track holds one key, its value at that time.
// as_decoded: the reference's keys are a file's as decoded, played as three.js plays them.
class Instant {
 public:
  explicit Instant(const Animation& anim, bool as_decoded = false)
      : source_(anim), as_decoded_(as_decoded) {
    anim_.name = anim.name;
    anim_.channels = anim.channels;
    for (const RotationChannel& r : anim.rotations) {
      RotationChannel c;
      c.channel = r.channel;
      c.node = r.node;
      c.sampler = r.sampler;
      c.source_interpolation = Interpolation::Linear;
      c.source_keys = 1;
      c.track = one_key();
      anim_.rotations.push_back(std::move(c));
    }
    for (const Vec3Channel& v : anim.translations) anim_.translations.push_back(one_key3(v));
    for (const Vec3Channel& v : anim.scales) anim_.scales.push_back(one_key3(v));
    ref_.assign(anim.rotations.size(), one_key());
    cand_.assign(anim.rotations.size(), one_key());
    for (std::size_t i = 0; i < ref_.size(); ++i) {
      ref_ptr_.push_back(&ref_[i]);
      cand_ptr_.push_back(&cand_[i]);
    }
  }

  // Sets every track to its value at t: the reference and candidate rotations given.
  void set(float t, std::span<const RotationTrack* const> ref,
           std::span<const Candidate* const> cand) {
    anim_.start = anim_.end = t;
    for (std::size_t i = 0; i < ref_.size(); ++i) {
      ref_[i].times.set(0, t);
      cand_[i].times.set(0, t);
      ref_[i].values[0] =
          as_decoded_ ? glm::quat(sample_as_decoded(*ref[i], t)) : sample(*ref[i], t, Blend::Slerp);
      cand_[i].values[0] = cand[i]->at(t);
      anim_.rotations[i].track.times.set(0, t);
      anim_.rotations[i].track.values[0] = ref_[i].values[0];
    }
    for (std::size_t i = 0; i < anim_.translations.size(); ++i) {
      anim_.translations[i].track.times[0] = t;
      anim_.translations[i].track.values[0] = sample(source_.translations[i].track, t);
    }
    for (std::size_t i = 0; i < anim_.scales.size(); ++i) {
      anim_.scales[i].track.times[0] = t;
      anim_.scales[i].track.values[0] = sample(source_.scales[i].track, t);
    }
  }

  const Animation& anim() const { return anim_; }
  std::span<const RotationTrack* const> ref() const { return ref_ptr_; }
  std::span<const RotationTrack* const> cand() const { return cand_ptr_; }

 private:
  static RotationTrack one_key() {
    RotationTrack t;
    t.interpolation = Interpolation::Linear;
    t.times = {0.0f};
    t.values = {glm::quat(1.0f, 0.0f, 0.0f, 0.0f)};
    return t;
  }
  static Vec3Channel one_key3(const Vec3Channel& v) {
    Vec3Channel c;
    c.channel = v.channel;
    c.node = v.node;
    c.track.interpolation = Interpolation::Linear;
    c.track.times = {0.0f};
    c.track.values = {glm::vec3(0.0f)};
    return c;
  }

  const Animation& source_;
  bool as_decoded_ = false;
  Animation anim_;
  std::vector<RotationTrack> ref_, cand_;
  std::vector<const RotationTrack*> ref_ptr_, cand_ptr_;
};

// Evaluates one comparison on the dense grid. `channels` arrives with its identity fields set.
ModeDiff evaluate(const Document& doc, const Skeleton& skeleton, const Comparison& cmp,
                  std::string mode, std::vector<ChannelDiff> channels, const DiffOptions& options) {
  ModeDiff md;
  md.mode = std::move(mode);
  MeasureOptions grid_options;
  grid_options.shell_mm = options.shell_mm;
  grid_options.subdivisions = options.subdivisions;
  grid_options.grid_hz = options.grid_hz;
  std::vector<const RotationTrack*> cand_keys;
  for (const Candidate* c : cmp.cand) cand_keys.push_back(&c->track);
  const std::vector<float> grid = dense_grid(*cmp.anim, cmp.ref, cand_keys, grid_options);

  MeasureOptions instant_options;
  instant_options.shell_mm = options.shell_mm;
  instant_options.subdivisions = 0;
  instant_options.candidate_as_decoded = cmp.as_decoded;
  instant_options.reference_as_decoded = cmp.as_decoded;
  Instant instant(*cmp.anim, cmp.as_decoded);
  std::vector<double> sum_angle(channels.size(), 0.0);
  for (ChannelDiff& ch : channels) {
    if (options.keep_series) {
      ch.angle_deg.reserve(grid.size());
      ch.object_mm.reserve(grid.size());
    }
  }
  for (float t : grid) {
    instant.set(t, cmp.ref, cmp.cand);
    const std::vector<NodeError> errors =
        measure(skeleton, instant.anim(), instant.ref(), instant.cand(), instant_options);
    for (std::size_t n = 0; n < errors.size(); ++n) {
      if (errors[n].max_object_mm > md.max_object_mm) {
        md.max_object_mm = errors[n].max_object_mm;
        md.worst_node = int(n);
        md.worst_time = t;
      }
    }
    for (std::size_t i = 0; i < channels.size(); ++i) {
      ChannelDiff& ch = channels[i];
      const NodeError& e = errors.at(std::size_t(ch.node));
      sum_angle[i] += e.max_angle_deg;
      if (e.max_object_mm > ch.max_object_mm) {
        ch.max_object_mm = e.max_object_mm;
        ch.worst_time = t;
      }
      if (e.max_angle_deg > ch.max_angle_deg) {
        ch.max_angle_deg = e.max_angle_deg;
        if (ch.max_object_mm == 0.0) ch.worst_time = t;
      }
      if (options.keep_series) {
        ch.angle_deg.push_back(float(e.max_angle_deg));
        ch.object_mm.push_back(float(e.max_object_mm));
      }
    }
  }
  for (std::size_t i = 0; i < channels.size(); ++i) {
    ChannelDiff& ch = channels[i];
    ch.mean_angle_deg = grid.empty() ? 0.0 : sum_angle[i] / double(grid.size());
    md.max_angle_deg = std::max(md.max_angle_deg, ch.max_angle_deg);
    if (md.worst < 0 || ch.max_object_mm > channels[md.worst].max_object_mm ||
        (ch.max_object_mm == channels[md.worst].max_object_mm &&
         ch.max_angle_deg > channels[md.worst].max_angle_deg))
      md.worst = int(i);
  }
  if (md.worst_node < 0 && md.worst >= 0) {  // nothing moved: name the worst channel
    md.worst_node = channels[md.worst].node;
    md.worst_time = channels[md.worst].worst_time;
  }
  if (md.worst_node >= 0) md.worst_node_name = node_label(doc, md.worst_node);
  if (options.keep_series) md.times = grid;
  md.channels = std::move(channels);
  return md;
}

// A long animation's path would be a scribble of loops: keep the 4 seconds around the worst
// error (the picture says which).
std::vector<float> path_window(std::vector<float> times, float worst) {
  constexpr float kHalf = 2.0f;
  if (times.empty() || times.back() - times.front() <= 2.0f * kHalf) return times;
  const float lo = std::clamp(worst - kHalf, times.front(), times.back() - 2.0f * kHalf);
  std::erase_if(times, [&](float t) { return t < lo || t > lo + 2.0f * kHalf; });
  return times;
}

// The six virtual vertex directions of a node, as the metric places them: along its model-space
// axes at the shell distance (the node's accumulated scale divided out).
std::array<glm::dvec3, 6> vertices(const glm::dmat4& world, double shell_m) {
  std::array<glm::dvec3, 6> v;
  const glm::dvec3 origin(world[3]);
  for (int axis = 0; axis < 3; ++axis) {
    glm::dvec3 dir(world[axis]);
    const double len = glm::length(dir);
    dir = len > 0.0 ? dir / len : glm::dvec3(0.0);
    v[2 * axis] = origin + shell_m * dir;
    v[2 * axis + 1] = origin - shell_m * dir;
  }
  return v;
}

// The worst joint's virtual vertex path under the reference and every comparison, on the grid
// of the worst comparison. Of the six vertices, the one the comparisons move most.
VertexPath vertex_path(const Skeleton& skeleton, const Animation& anim,
                       const std::vector<const RotationTrack*>& ref,
                       const std::vector<std::vector<const Candidate*>>& cands, int node,
                       const std::vector<float>& times, double shell_mm) {
  Instant instant(anim);
  Pose pose = rest_pose(skeleton);
  std::vector<glm::dmat4> world;
  const double shell_m = shell_mm / 1000.0;
  std::vector<std::array<glm::dvec3, 6>> ref_v;
  std::vector<std::vector<std::array<glm::dvec3, 6>>> cand_v(cands.size());
  for (float t : times) {
    for (std::size_t m = 0; m < cands.size(); ++m) {
      instant.set(t, ref, cands[m]);
      if (m == 0) {
        pose_at(skeleton, instant.anim(), instant.ref(), t, Blend::Slerp, pose);
        world_matrices(skeleton, pose, world);
        ref_v.push_back(vertices(world[std::size_t(node)], shell_m));
      }
      pose_at(skeleton, instant.anim(), instant.cand(), t, Blend::Slerp, pose);
      world_matrices(skeleton, pose, world);
      cand_v[m].push_back(vertices(world[std::size_t(node)], shell_m));
    }
  }
  int best = 0;
  double best_d = -1.0;
  for (int k = 0; k < 6; ++k) {
    for (const auto& cv : cand_v)
      for (std::size_t i = 0; i < times.size(); ++i) {
        const double d = glm::length(cv[i][k] - ref_v[i][k]);
        if (d > best_d) best_d = d, best = k;
      }
  }
  VertexPath path;
  path.times = times;
  for (const auto& r : ref_v) path.reference.push_back(r[best]);
  for (const auto& cv : cand_v) {
    path.modes.emplace_back();
    for (const auto& c : cv) path.modes.back().push_back(c[best]);
  }
  return path;
}

void fill_totals(DiffResult& r) {
  r.totals.assign(r.modes.size(), {});
  for (std::size_t m = 0; m < r.modes.size(); ++m) {
    DiffTotals& tot = r.totals[m];
    tot.mode = r.modes[m];
    double sum = 0.0;
    std::size_t n = 0;
    for (std::size_t a = 0; a < r.animations.size(); ++a) {
      const ModeDiff& md = r.animations[a].modes[m];
      for (const ChannelDiff& ch : md.channels) sum += ch.mean_angle_deg, ++n;
      if (md.worst_node < 0) continue;
      if (tot.worst_animation < 0 || md.max_object_mm > tot.max_object_mm ||
          (md.max_object_mm == tot.max_object_mm && md.max_angle_deg > tot.max_angle_deg)) {
        tot.worst_animation = int(a);
        tot.worst_node = md.worst_node;
        tot.worst_node_name = md.worst_node_name;
        tot.worst_time = md.worst_time;
        tot.max_object_mm = md.max_object_mm;
      }
      tot.max_angle_deg = std::max(tot.max_angle_deg, md.max_angle_deg);
    }
    tot.mean_angle_deg = n ? sum / double(n) : 0.0;
  }
}

// The comparison with the worst node of all (by mm, then by angle).
int worst_mode(const DiffResult& r) {
  int best = -1;
  for (std::size_t m = 0; m < r.totals.size(); ++m) {
    const DiffTotals& t = r.totals[m];
    if (t.worst_animation < 0) continue;
    if (best < 0 || t.max_object_mm > r.totals[best].max_object_mm ||
        (t.max_object_mm == r.totals[best].max_object_mm &&
         t.max_angle_deg > r.totals[best].max_angle_deg))
      best = int(m);
  }
  return best;
}

ChannelDiff channel_identity(const Document& doc, const Animation& anim, std::size_t i) {
  const RotationChannel& rc = anim.rotations[i];
  ChannelDiff ch;
  ch.rotation = int(i);
  ch.channel = rc.channel;
  ch.node = rc.node;
  ch.node_name = node_label(doc, rc.node);
  ch.is_joint = rc.node >= 0 && rc.node < int(doc.nodes.size()) && doc.nodes[rc.node].is_joint;
  ch.pointer = rc.pointer;
  ch.interpolation_ref = rc.track.interpolation;
  ch.keys_ref = rc.track.times.size();
  return ch;
}

void validate(const DiffOptions& options) {
  if (!(options.shell_mm > 0.0) || !std::isfinite(options.shell_mm))
    throw UsageError("the shell distance must be a positive number of millimetres");
  if (options.rate_hz && (!(*options.rate_hz > 0.0) || !std::isfinite(*options.rate_hz)))
    throw UsageError("the rate must be a positive number of Hz");
  if (options.subdivisions < 0) throw UsageError("subdivisions must be >= 0");
  if (!(std::isfinite(options.grid_hz) && options.grid_hz >= 0.0))
    throw UsageError("--grid-hz must be a non-negative number of Hz");
}

}  // namespace detail::diff_eval

using namespace detail::diff_eval;

namespace {

template <class T>
std::vector<const T*> pointers(const std::vector<T>& v) {
  std::vector<const T*> p;
  for (const auto& x : v) p.push_back(&x);
  return p;
}

// Per animation: the reference tracks as played, then each mode's candidates.
void build_candidates(const Animation& anim, const DiffOptions& options,
                      std::vector<RotationTrack>& refs,
                      std::vector<std::vector<Candidate>>& cands) {
  refs.clear();
  for (const RotationChannel& rc : anim.rotations) refs.push_back(as_played(rc.track));
  std::optional<std::vector<float>> grid;
  if (options.rate_hz) grid = uniform_grid(anim.start, anim.end, *options.rate_hz);
  cands.assign(options.modes.size(), {});
  for (std::size_t m = 0; m < options.modes.size(); ++m)
    for (const RotationTrack& ref : refs)
      cands[m].push_back(make_candidate(ref, options.modes[m], grid ? &*grid : nullptr));
}

AnimationDiff diff_animation(const Document& doc, const Skeleton& skeleton, std::size_t a,
                             const std::vector<std::string>& modes, const DiffOptions& options) {
  const Animation& anim = doc.animations[a];
  AnimationDiff ad;
  ad.index = int(a);
  ad.name = anim.name;
  ad.start = anim.start;
  ad.end = anim.end;
  std::vector<RotationTrack> refs;
  std::vector<std::vector<Candidate>> cands;
  build_candidates(anim, options, refs, cands);
  for (std::size_t m = 0; m < options.modes.size(); ++m) {
    std::vector<ChannelDiff> channels;
    for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
      channels.push_back(channel_identity(doc, anim, i));
      channels.back().interpolation_cand = cands[m][i].track.interpolation;
      channels.back().keys_cand = cands[m][i].track.times.size();
    }
    Comparison cmp{&anim, pointers(refs), pointers(cands[m])};
    ad.modes.push_back(evaluate(doc, skeleton, cmp, modes[m], std::move(channels), options));
  }
  return ad;
}

// The worst node's vertex path, on the grid of comparison `wm` (the one with the worst node).
VertexPath worst_path(const Document& doc, const Skeleton& skeleton, const DiffResult& r, int wm,
                      const DiffOptions& options) {
  const DiffTotals& t = r.totals[wm];
  const Animation& anim = doc.animations[std::size_t(r.animations[t.worst_animation].index)];
  std::vector<RotationTrack> refs;
  std::vector<std::vector<Candidate>> cands;
  build_candidates(anim, options, refs, cands);
  std::vector<std::vector<const Candidate*>> cp;
  for (const auto& c : cands) cp.push_back(pointers(c));
  MeasureOptions go;
  go.subdivisions = std::max(options.subdivisions, kPathSubdivisions);
  std::vector<const RotationTrack*> keys;
  for (const Candidate& c : cands[wm]) keys.push_back(&c.track);
  const std::vector<float> times =
      path_window(dense_grid(anim, pointers(refs), keys, go), t.worst_time);
  VertexPath path =
      vertex_path(skeleton, anim, pointers(refs), cp, t.worst_node, times, options.shell_mm);
  path.animation = t.worst_animation;
  path.node = t.worst_node;
  path.node_name = t.worst_node_name;
  return path;
}

}  // namespace

DiffResult diff_modes(const Document& doc, const DiffOptions& options) {
  validate(options);
  if (options.modes.empty()) throw UsageError("diff: no modes to compare");
  DiffResult r;
  r.file_a = doc.path.string();
  r.rate_hz = options.rate_hz;
  r.shell_mm = options.shell_mm;
  r.warnings = doc.warnings;
  for (DiffMode m : options.modes) r.modes.push_back(to_string(m));
  const Skeleton skeleton = make_skeleton(doc);
  for (std::size_t a = 0; a < doc.animations.size(); ++a)
    r.animations.push_back(diff_animation(doc, skeleton, a, r.modes, options));
  fill_totals(r);

  const int wm = worst_mode(r);
  if (options.keep_path && wm >= 0) r.path = worst_path(doc, skeleton, r, wm, options);
  return r;
}

}  // namespace rotclean
