// `rotclean diff A B` (diff.hpp: diff_documents): two files compared as a player shows each. Nodes
// and animations are paired by name (unique in both files), the rest by index. Every rotation
// channel of A is compared with B's channel on the paired node, or with B's rest rotation where
// B does not animate it, under A's translations and scales. Everything that does not pair up, or
// differs in a way the measurement does not show, is listed as a structural difference.
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

#include "diff_eval.hpp"
#include "rotclean/metric.hpp"

namespace rotclean {

using namespace detail::diff_eval;

namespace {

// Index of the element of `b` whose name matches `name` (non-empty and unique in both), else -1.
template <typename Named>
int match_by_name(const std::string& name, const std::vector<Named>& b,
                  const std::function<const std::string&(const Named&)>& get) {
  if (name.empty()) return -1;
  int found = -1;
  for (std::size_t i = 0; i < b.size(); ++i) {
    if (get(b[i]) == name) {
      if (found >= 0) return -1;  // ambiguous
      found = int(i);
    }
  }
  return found;
}

bool same_track(const Vec3Track& x, const Vec3Track& y) {
  return x.interpolation == y.interpolation && x.times == y.times && x.values == y.values &&
         x.in_tangents == y.in_tangents && x.out_tangents == y.out_tangents;
}

std::string fmt_seconds(float s) {
  std::ostringstream o;
  o.precision(6);
  o << s << " s";
  return o.str();
}

// What the comparison of two files shares: both documents, the pairing of their nodes and
// animations, and the result being filled.
struct FilePair {
  const Document& a;
  const Document& b;
  const DiffOptions& options;
  Skeleton skeleton;
  DiffResult& r;
  std::vector<int> a_to_b;  // node of A -> node of B (-1: none)
  std::vector<int> anim_b;  // animation of A -> animation of B (-1: none)
};

// Nodes by name (unique in both files), then the rest by index; A's nodes B lacks, and B's
// extra nodes, are listed.
void pair_nodes(FilePair& p) {
  const Document &a = p.a, &b = p.b;
  p.a_to_b.assign(a.nodes.size(), -1);
  std::vector<bool> b_used(b.nodes.size(), false);
  const std::function<const std::string&(const Node&)> node_name =
      [](const Node& x) -> const std::string& { return x.name; };
  for (std::size_t i = 0; i < a.nodes.size(); ++i) {
    if (match_by_name(a.nodes[i].name, a.nodes, node_name) != int(i)) continue;
    const int j = match_by_name(a.nodes[i].name, b.nodes, node_name);
    if (j >= 0) p.a_to_b[i] = j, b_used[std::size_t(j)] = true;
  }
  for (std::size_t i = 0; i < a.nodes.size() && i < b.nodes.size(); ++i)
    if (p.a_to_b[i] < 0 && !b_used[i]) p.a_to_b[i] = int(i), b_used[i] = true;
  for (std::size_t i = 0; i < a.nodes.size(); ++i)
    if (p.a_to_b[i] < 0)
      p.r.structural.push_back("node " + node_label(a, int(i)) + " missing in B");
  for (std::size_t i = 0; i < b.nodes.size(); ++i)
    if (!b_used[i]) p.r.structural.push_back("node " + node_label(b, int(i)) + " only in B");
}

// Animations: by name, else by index among those not matched by name.
void pair_animations(FilePair& p) {
  const Document &a = p.a, &b = p.b;
  p.anim_b.assign(a.animations.size(), -1);
  std::vector<bool> used(b.animations.size(), false);
  const std::function<const std::string&(const Animation&)> anim_name =
      [](const Animation& x) -> const std::string& { return x.name; };
  for (std::size_t i = 0; i < a.animations.size(); ++i) {
    const int j = match_by_name(a.animations[i].name, b.animations, anim_name);
    if (j >= 0 && !used[std::size_t(j)]) p.anim_b[i] = j, used[std::size_t(j)] = true;
  }
  for (std::size_t i = 0; i < a.animations.size(); ++i)
    if (p.anim_b[i] < 0 && i < b.animations.size() && !used[i])
      p.anim_b[i] = int(i), used[i] = true;
  for (std::size_t i = 0; i < b.animations.size(); ++i)
    if (!used[i])
      p.r.structural.push_back("animation " + animation_label(b.animations[i], int(i)) +
                               " only in B (not compared)");
}

// One animation's rotation channels: per channel of A, B's on the paired node (both as
// decoded: what a player shows of each file), or B's rest rotation where B does not animate it.
struct Rotations {
  std::vector<RotationTrack> refs;
  std::vector<Candidate> cands;
  std::vector<ChannelDiff> channels;
};

Rotations pair_rotations(FilePair& p, const Animation& aa, const Animation& ba,
                         const std::string& alabel) {
  Rotations out;
  std::map<int, std::size_t> b_rot_by_node;
  for (std::size_t j = 0; j < ba.rotations.size(); ++j) b_rot_by_node[ba.rotations[j].node] = j;
  std::vector<bool> b_rot_used(ba.rotations.size(), false);
  out.refs.reserve(aa.rotations.size());
  out.cands.reserve(aa.rotations.size());
  for (std::size_t i = 0; i < aa.rotations.size(); ++i) {
    const RotationChannel& rc = aa.rotations[i];
    out.refs.push_back(rc.track);
    ChannelDiff ch = channel_identity(p.a, aa, i);
    const int nb = rc.node >= 0 ? p.a_to_b[std::size_t(rc.node)] : -1;
    auto it = nb >= 0 ? b_rot_by_node.find(nb) : b_rot_by_node.end();
    if (it == b_rot_by_node.end() && nb < 0 && i < ba.rotations.size() && !b_rot_used[i])
      it = b_rot_by_node.find(ba.rotations[i].node);  // node unmatched: fall back to index
    if (it != b_rot_by_node.end() && !b_rot_used[it->second]) {
      const RotationTrack& bt = ba.rotations[it->second].track;
      b_rot_used[it->second] = true;
      Candidate c;
      c.track = bt;  // B as decoded: a player applies its keys as they are
      c.as_decoded = true;
      out.cands.push_back(std::move(c));
      ch.interpolation_cand = bt.interpolation;
      ch.keys_cand = bt.times.size();
      if (bt.interpolation != rc.track.interpolation)
        p.r.structural.push_back(alabel + ": rotation of node " + ch.node_name + " is " +
                                 to_string(rc.track.interpolation) + " in A, " +
                                 to_string(bt.interpolation) + " in B");
    } else {
      // B does not animate this node's rotation: a player holds B's rest rotation.
      glm::quat rest = rc.node >= 0 ? p.a.nodes[std::size_t(rc.node)].rotation
                                    : glm::quat(1.0f, 0.0f, 0.0f, 0.0f);
      if (nb >= 0) rest = p.b.nodes[std::size_t(nb)].rotation;
      out.cands.push_back(constant_candidate(rest, aa.start));
      out.cands.back().as_decoded = true;
      ch.interpolation_cand = Interpolation::Linear;
      ch.keys_cand = 0;
      p.r.structural.push_back(alabel + ": rotation of node " + ch.node_name +
                               " missing in B (compared with B's rest rotation)");
    }
    out.channels.push_back(std::move(ch));
  }
  for (std::size_t j = 0; j < ba.rotations.size(); ++j)
    if (!b_rot_used[j])
      p.r.structural.push_back(alabel + ": rotation of node " +
                               node_label(p.b, ba.rotations[j].node) + " only in B (not compared)");
  return out;
}

// Translations and scales: diff measures under A's; say when B's differ.
void compare_vec3(FilePair& p, const std::vector<Vec3Channel>& xa,
                  const std::vector<Vec3Channel>& xb, const char* what, const std::string& alabel) {
  for (const Vec3Channel& va : xa) {
    const int nb = va.node >= 0 ? p.a_to_b[std::size_t(va.node)] : -1;
    const Vec3Channel* vb = nullptr;
    for (const Vec3Channel& c : xb)
      if (c.node == nb) vb = &c;
    if (!vb)
      p.r.structural.push_back(alabel + ": " + what + " of node " + node_label(p.a, va.node) +
                               " missing in B (diff measures under A's)");
    else if (!same_track(va.track, vb->track))
      p.r.structural.push_back(alabel + ": " + what + " of node " + node_label(p.a, va.node) +
                               " differs in B (diff measures under A's)");
  }
  for (const Vec3Channel& vb : xb) {
    bool found = false;
    for (const Vec3Channel& va : xa)
      if (va.node >= 0 && p.a_to_b[std::size_t(va.node)] == vb.node) found = true;
    if (!found)
      p.r.structural.push_back(alabel + ": " + what + " of node " + node_label(p.b, vb.node) +
                               " only in B (diff measures under A's)");
  }
}

// --svg's vertex path: kept for the animation with the worst node, replaced when a worse one
// comes.
void keep_worst_path(FilePair& p, const Animation& range,
                     const std::vector<const RotationTrack*>& rp,
                     const std::vector<const Candidate*>& cp, const Rotations& rot,
                     const ModeDiff& md) {
  DiffResult& r = p.r;
  if (!p.options.keep_path || md.worst_node < 0) return;
  const ModeDiff* cur = r.path ? &r.animations[std::size_t(r.path->animation)].modes[0] : nullptr;
  if (cur && !(md.max_object_mm > cur->max_object_mm ||
               (md.max_object_mm == cur->max_object_mm && md.max_angle_deg > cur->max_angle_deg)))
    return;
  MeasureOptions go;
  go.subdivisions = std::max(p.options.subdivisions, kPathSubdivisions);
  std::vector<const RotationTrack*> keys;
  for (const Candidate& c : rot.cands) keys.push_back(&c.track);
  const std::vector<float> times = path_window(dense_grid(range, rp, keys, go), md.worst_time);
  r.path = vertex_path(p.skeleton, range, rp, {cp}, md.worst_node, times, p.options.shell_mm);
  r.path->animation = int(r.animations.size());
  r.path->node = md.worst_node;
  r.path->node_name = md.worst_node_name;
}

// Animation ai of A against its pair in B, measured over both files' time ranges.
void compare_animation(FilePair& p, std::size_t ai) {
  const Animation& aa = p.a.animations[ai];
  const std::string alabel = "animation " + animation_label(aa, int(ai));
  if (p.anim_b[ai] < 0) {
    p.r.structural.push_back(alabel + " missing in B (not compared)");
    return;
  }
  const Animation& ba = p.b.animations[std::size_t(p.anim_b[ai])];
  if (aa.name != ba.name)
    p.r.structural.push_back(alabel + " matched by index to B's " +
                             animation_label(ba, p.anim_b[ai]));
  if (std::fabs(double(aa.end - aa.start) - double(ba.end - ba.start)) > 1e-6 ||
      aa.start != ba.start)
    p.r.structural.push_back(alabel + ": time range " + fmt_seconds(aa.start) + " to " +
                             fmt_seconds(aa.end) + " in A, " + fmt_seconds(ba.start) + " to " +
                             fmt_seconds(ba.end) + " in B");
  Rotations rot = pair_rotations(p, aa, ba, alabel);
  compare_vec3(p, aa.translations, ba.translations, "translation", alabel);
  compare_vec3(p, aa.scales, ba.scales, "scale", alabel);

  Animation range = aa;
  range.start = std::min(aa.start, ba.start);
  range.end = std::max(aa.end, ba.end);
  std::vector<const RotationTrack*> rp;
  std::vector<const Candidate*> cp;
  for (const RotationTrack& t : rot.refs) rp.push_back(&t);
  for (const Candidate& c : rot.cands) cp.push_back(&c);
  AnimationDiff ad;
  ad.index = int(ai);
  ad.index_b = p.anim_b[ai];
  ad.name = aa.name;
  ad.start = range.start;
  ad.end = range.end;
  ad.modes.push_back(
      evaluate(p.a, p.skeleton, Comparison{&range, rp, cp, true}, "b", rot.channels, p.options));
  keep_worst_path(p, range, rp, cp, rot, ad.modes[0]);
  p.r.animations.push_back(std::move(ad));
}

}  // namespace

DiffResult diff_documents(const Document& a, const Document& b, const DiffOptions& options) {
  validate(options);
  DiffResult r;
  r.two_files = true;
  r.file_a = a.path.string();
  r.file_b = b.path.string();
  r.shell_mm = options.shell_mm;
  r.modes = {"b"};
  for (const std::string& w : a.warnings) r.warnings.push_back(r.file_a + ": " + w);
  for (const std::string& w : b.warnings) r.warnings.push_back(r.file_b + ": " + w);
  FilePair p{a, b, options, make_skeleton(a), r, {}, {}};
  pair_nodes(p);
  pair_animations(p);
  for (std::size_t ai = 0; ai < a.animations.size(); ++ai) compare_animation(p, ai);
  fill_totals(r);
  return r;
}

}  // namespace rotclean
