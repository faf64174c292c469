// The loader's animations (gltf_loader.hpp): every channel read from the JSON (tinygltf drops
// channels without a target node), its sampler's input and output accessors decoded and checked
// (meshopt-compressed views decoded first), and the rotation, translation and scale tracks
// built; weights and other pointers are counted and passed through.
#include <cmath>
#include <limits>

#include "content_set.hpp"
#include "fingerprint.hpp"
#include "gltf_accessor.hpp"
#include "gltf_loader.hpp"
#include "gltf_meshopt.hpp"
#include "rotclean/quat.hpp"

namespace rotclean::detail::gltf_read {

std::string Loader::where(std::size_t a, std::size_t s) const {
  std::string w = "animation " + std::to_string(a);
  const std::string& n = src.model.animations[a].name;
  // A name is capped in messages: a 50 MB name must not make a 50 MB error line.
  if (!n.empty()) w += " '" + (n.size() > 64 ? n.substr(0, 60) + "..." : n) + "'";
  return w + " sampler " + std::to_string(s);
}

void Loader::decode_view(int view, const std::string& ctx) {
  const json& views = array("bufferViews");
  if (view < 0 || std::size_t(view) >= views.size() || decoded_views.count(view)) return;
  const json& v = views[std::size_t(view)];
  if (!detail::meshopt_extension(v)) return;
  decoded_views.insert(view);
  const std::string vctx = ctx + ": bufferView " + std::to_string(view);
  try {
    std::vector<std::size_t> lengths;
    for (const tinygltf::Buffer& b : src.model.buffers) lengths.push_back(b.data.size());
    const detail::MeshoptView m = detail::parse_meshopt_view(v, lengths);
    const std::vector<unsigned char>& data = src.model.buffers[m.buffer].data;
    tinygltf::Buffer decoded;
    decoded.data = detail::meshopt_decode(
        m, std::span<const std::uint8_t>(data.data() + m.byte_offset, m.byte_length));
    if (std::size_t(view) >= src.model.bufferViews.size()) fail(vctx + " was lost by tinygltf");
    tinygltf::BufferView& tv = src.model.bufferViews[std::size_t(view)];
    tv.buffer = int(src.model.buffers.size());
    tv.byteOffset = 0;
    tv.byteLength = decoded.data.size();
    src.model.buffers.push_back(std::move(decoded));
  } catch (const detail::MeshoptError& e) {
    fail(vctx + ": " + e.what());
  }
}

void Loader::decode_views_of(int accessor, const std::string& ctx) {
  if (accessor < 0 || std::size_t(accessor) >= src.model.accessors.size()) return;
  const tinygltf::Accessor& a = src.model.accessors[std::size_t(accessor)];
  decode_view(a.bufferView, ctx);
  if (a.sparse.isSparse) {
    decode_view(a.sparse.indices.bufferView, ctx);
    decode_view(a.sparse.values.bufferView, ctx);
  }
}

detail::AccessorDesc Loader::describe(int accessor, const std::string& ctx) {
  decode_views_of(accessor, ctx);
  try {
    detail::AccessorDesc d = detail::describe_accessor(src.model, accessor);
    const tinygltf::Accessor& acc = src.model.accessors[std::size_t(accessor)];
    if (acc.bufferView >= 0 && stride_checked.insert(accessor).second) {
      const json& v = array("bufferViews").at(std::size_t(acc.bufferView));
      if (v.contains("byteStride"))
        repair(ctx + ": accessor " + std::to_string(accessor) + " is read honouring byteStride " +
                   std::to_string(d.byte_stride) + " of bufferView " +
                   std::to_string(acc.bufferView) +
                   " (animation data must be tightly packed; the output is)",
               doc.repairs.strided_accessors);
    }
    return d;
  } catch (const detail::AccessorError& e) {
    fail(ctx + ": accessor " + std::to_string(accessor) + ": " + e.what());
  }
}

std::vector<float> Loader::floats(const detail::AccessorDesc& d, int accessor,
                                  const std::string& ctx) {
  try {
    return detail::decode_floats(d);
  } catch (const detail::AccessorError& e) {
    fail(ctx + ": accessor " + std::to_string(accessor) + ": " + e.what());
  }
}

const SharedArray<float>& Loader::input_times(int accessor, const std::string& ctx) {
  auto found = inputs.find(accessor);
  if (found != inputs.end()) return found->second;
  const std::string actx = ctx + ": input accessor " + std::to_string(accessor);
  detail::AccessorDesc d = describe(accessor, ctx);
  if (d.component_type != detail::kFloat || d.components != 1 || d.normalized)
    fail(actx + " must be SCALAR float (componentType 5126), is " + std::to_string(d.components) +
         " x componentType " + std::to_string(d.component_type));
  if (d.count == 0) fail(actx + " has no keys");
  std::vector<float> t = floats(d, accessor, ctx);
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]))
      fail(actx + ": key " + std::to_string(i) + " time is " + std::to_string(t[i]));
    if (t[i] < 0.0f)
      fail(actx + ": key " + std::to_string(i) + " time " + std::to_string(t[i]) + " is negative");
    if (i > 0 && t[i] < t[i - 1])
      fail(actx + ": key times decrease (key " + std::to_string(i) + " at " + std::to_string(t[i]) +
           " after " + std::to_string(t[i - 1]) + ")");
  }
  const tinygltf::Accessor& acc = src.model.accessors[std::size_t(accessor)];
  const bool min_ok = acc.minValues.size() == 1 && float(acc.minValues[0]) == t.front();
  const bool max_ok = acc.maxValues.size() == 1 && float(acc.maxValues[0]) == t.back();
  if (!min_ok || !max_ok)
    repair(actx + ": " + (acc.minValues.empty() || acc.maxValues.empty() ? "missing" : "wrong") +
               " min/max replaced by the real first and last key times",
           doc.repairs.min_max_fixed);
  std::size_t moved = 0;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] <= t[i - 1]) {
      t[i] = std::nextafter(t[i - 1], std::numeric_limits<float>::infinity());
      ++moved;
    }
  if (moved)
    repair(actx + ": " + std::to_string(moved) +
               " duplicate key time(s) moved to the next representable time (the jump is kept)",
           doc.repairs.duplicate_times, moved);
  return inputs.emplace(accessor, shared_times(std::move(t))).first->second;
}

// One array for every input accessor of the same times (exporters often write one per channel).
SharedArray<float> Loader::shared_times(std::vector<float> t) {
  detail::Fingerprint f;
  f.add(t.size());
  f.add(t.data(), t.size() * sizeof(float));
  auto [it, fresh] = distinct_inputs.try_emplace(f.bytes());
  if (!fresh && detail::same_bytes(it->second, t)) return it->second;
  SharedArray<float> shared(std::move(t));
  if (fresh) it->second = shared;
  return shared;
}

std::size_t Loader::morph_targets(int node) const {
  const tinygltf::Node& n = src.model.nodes[std::size_t(node)];
  if (n.mesh < 0 || std::size_t(n.mesh) >= src.model.meshes.size()) return 0;
  const auto& prims = src.model.meshes[std::size_t(n.mesh)].primitives;
  return prims.empty() ? 0 : prims[0].targets.size();
}

std::optional<detail::NodePointer> Loader::node_pointer(const json& target, const std::string& path,
                                                        const std::string& cctx) const {
  if (path != "pointer") return std::nullopt;
  try {
    std::optional<detail::NodePointer> np = detail::channel_node_pointer(target);
    if (np && np->path == Path::Weights) return std::nullopt;
    return np;
  } catch (const detail::PointerError& e) {
    fail(cctx + ": " + e.what());
  }
}

std::optional<Loader::ChannelTarget> Loader::read_channel(const json& jc, std::size_t samplers,
                                                          const std::string& cctx) {
  const json* target = jc.is_object() && jc.contains("target") ? &jc["target"] : nullptr;
  if (!target || !target->is_object()) fail(cctx + " has no target");
  long long sampler_index = -1, target_node = -1;
  if (!get_index(jc, "sampler", sampler_index)) fail(cctx + " has no sampler");
  const bool has_node = get_index(*target, "node", target_node);
  std::string target_path = target->contains("path") && (*target)["path"].is_string()
                                ? (*target)["path"].get<std::string>()
                                : std::string();
  if (target_path.empty()) fail(cctx + " has no target path");
  if (sampler_index < 0 || std::size_t(sampler_index) >= samplers)
    fail(cctx + " uses sampler " + std::to_string(sampler_index) + ", which does not exist");
  // KHR_animation_pointer to a node's translation, rotation or scale: read as that path
  // (marked, so the writer keeps the pointer and the report shows it). Other pointers and
  // node-less (extension) targets: not ours, passed through.
  const std::optional<detail::NodePointer> np = node_pointer(*target, target_path, cctx);
  if (np) {
    target_node = np->node;
    target_path = to_string(np->path);
  } else if (target_path == "pointer" || !has_node) {
    return std::nullopt;
  }
  ChannelTarget ch;
  ch.sampler = int(sampler_index);
  ch.node =
      target_node < 0 || target_node > std::numeric_limits<int>::max() ? -2 : int(target_node);
  ch.pointer = np.has_value();
  if (target_path == "rotation")
    ch.path = Path::Rotation;
  else if (target_path == "translation")
    ch.path = Path::Translation;
  else if (target_path == "scale")
    ch.path = Path::Scale;
  else if (target_path == "weights")
    ch.path = Path::Weights;
  else
    fail(cctx + ": unknown target path '" + target_path + "'");
  if (ch.node < 0 || std::size_t(ch.node) >= doc.nodes.size())
    fail(cctx + " targets node " + std::to_string(target_node) + ", which does not exist");
  return ch;
}

Interpolation Loader::read_interpolation(const tinygltf::AnimationSampler& sampler,
                                         const std::string& sctx) const {
  if (sampler.interpolation == "LINEAR") return Interpolation::Linear;
  if (sampler.interpolation == "STEP") return Interpolation::Step;
  if (sampler.interpolation == "CUBICSPLINE") return Interpolation::CubicSpline;
  fail(sctx + ": unknown interpolation '" + sampler.interpolation + "'");
}

std::vector<float> Loader::read_output(const ChannelTarget& ch, Interpolation interp, int output,
                                       std::size_t keys, const std::string& sctx,
                                       const std::string& cctx, detail::AccessorDesc& d) {
  const std::string octx = sctx + ": output accessor " + std::to_string(output);
  d = describe(output, sctx);
  const Path path = ch.path;
  const bool norm_int = d.normalized && d.component_type != detail::kFloat &&
                        d.component_type != detail::kUnsignedInt;
  const bool float_ok = d.component_type == detail::kFloat && !d.normalized;
  const std::size_t want_components = path == Path::Rotation ? 4 : path == Path::Weights ? 1 : 3;
  const bool type_ok =
      path == Path::Rotation || path == Path::Weights ? float_ok || norm_int : float_ok;
  if (d.components != want_components || !type_ok)
    fail(octx + " has the wrong type for a " + to_string(path) +
         " output: " + std::to_string(d.components) + " x componentType " +
         std::to_string(d.component_type) + (d.normalized ? " normalized" : "") +
         (path == Path::Rotation  ? " (must be VEC4 float or normalized byte/short)"
          : path == Path::Weights ? " (must be SCALAR float or normalized byte/short)"
                                  : " (must be VEC3 float)"));
  std::size_t elements = interp == Interpolation::CubicSpline ? 3 : 1;
  if (path == Path::Weights) {
    const std::size_t targets = morph_targets(ch.node);
    if (targets == 0)
      fail(cctx + ": weights channel targets node " + std::to_string(ch.node) +
           ", which has no morph targets");
    elements *= targets;
  }
  if (d.count / elements != keys || d.count % elements != 0)
    fail(octx + " has " + std::to_string(d.count) + " elements for " + std::to_string(keys) +
         " key times (expected " + std::to_string(keys * elements) + ")");
  std::vector<float> v = floats(d, output, sctx);
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      fail(octx + ": element " + std::to_string(i / want_components) + " is not finite (" +
           std::to_string(v[i]) + ")");
  return v;
}

namespace {

// Key k's element in a sampler output: CUBICSPLINE stores (in-tangent, value, out-tangent).
std::size_t element(std::size_t k, std::size_t slot, Interpolation interp) {
  return interp == Interpolation::CubicSpline ? 3 * k + slot : k;
}

template <class T, class Get>
void fill_track(T& track, Interpolation interp, const SharedArray<float>& times, Get get) {
  track.interpolation = interp;
  track.times = times;  // a rotation track shares them; a Vec3Track copies
  const bool cubic = interp == Interpolation::CubicSpline;
  track.values.reserve(times.size());  // exactly: a long clip's keys are most of the memory
  if (cubic) {
    track.in_tangents.reserve(times.size());
    track.out_tangents.reserve(times.size());
  }
  for (std::size_t k = 0; k < times.size(); ++k) {
    track.values.push_back(get(element(k, 1, interp)));
    if (cubic) {
      track.in_tangents.push_back(get(element(k, 0, interp)));
      track.out_tangents.push_back(get(element(k, 2, interp)));
    }
  }
}

}  // namespace

RotationChannel Loader::rotation_channel(const ChannelTarget& ch, int channel, int sampler_index,
                                         const tinygltf::AnimationSampler& sampler,
                                         Interpolation interp, const SharedArray<float>& times,
                                         const std::vector<float>& v,
                                         const detail::AccessorDesc& d) const {
  RotationChannel r;
  r.channel = channel;
  r.node = ch.node;
  r.sampler = sampler_index;
  r.input_accessor = sampler.input;
  r.output_accessor = sampler.output;
  r.source_interpolation = interp;
  r.source_keys = times.size();
  r.pointer = ch.pointer;
  fill_track(r.track, interp, times, [&](std::size_t e) { return quat_from_xyzw(&v[4 * e]); });
  if (d.normalized && d.component_type == detail::kShort)
    r.encoding = Encoding::Int16;
  else if (d.normalized && d.component_type == detail::kByte)
    r.encoding = Encoding::Int8;
  else
    r.encoding = Encoding::Float;
  // rotclean's own mark: the budget this output was compressed at (see document.hpp).
  if (const json& acc = array("accessors")[std::size_t(sampler.output)]; acc.is_object()) {
    auto ex = acc.find("extras");
    if (ex != acc.end() && ex->is_object()) {
      auto mark = ex->find("rotclean_budget");
      if (mark != ex->end() && mark->is_string()) r.compressed_at = mark->get<std::string>();
    }
  }
  return r;
}

void Loader::load_channel(std::size_t a, std::size_t c, const json& jc, Animation& out, bool& any) {
  const tinygltf::Animation& anim = src.model.animations[a];
  const std::string cctx = "animation " + std::to_string(a) + " channel " + std::to_string(c);
  const std::optional<ChannelTarget> ch = read_channel(jc, anim.samplers.size(), cctx);
  if (!ch) {
    src.skipped_channel[a][c] = true;
    return;
  }
  const std::size_t s = std::size_t(ch->sampler);
  const tinygltf::AnimationSampler& sampler = anim.samplers[s];
  const std::string sctx = where(a, s);
  const Interpolation interp = read_interpolation(sampler, sctx);
  const SharedArray<float>& times = input_times(sampler.input, sctx);
  if (interp == Interpolation::CubicSpline && times.size() < 2)
    fail(sctx + ": a CUBICSPLINE sampler needs at least 2 keyframes, input accessor " +
         std::to_string(sampler.input) + " has " + std::to_string(times.size()));
  // The writer copies the times of samplers it keeps as they are (rotation samplers are
  // written from their cleaned tracks, so a copy of their times would only cost memory).
  if (ch->path != Path::Rotation) src.sampler_times[a][s] = times;
  detail::AccessorDesc d;
  const std::vector<float> v =
      read_output(*ch, interp, sampler.output, times.size(), sctx, cctx, d);

  ChannelInfo info;
  info.channel = int(c);
  info.node = ch->node;
  info.path = ch->path;
  info.sampler = int(s);
  info.input_accessor = sampler.input;
  info.output_accessor = sampler.output;
  info.interpolation = interp;
  info.keys = times.size();
  info.component_type = d.component_type;
  info.normalized = d.normalized;
  info.pointer = ch->pointer;
  out.channels.push_back(info);
  if (!any || times.front() < out.start) out.start = times.front();
  if (!any || times.back() > out.end) out.end = times.back();
  any = true;

  if (ch->path == Path::Rotation) {
    out.rotations.push_back(rotation_channel(*ch, int(c), int(s), sampler, interp, times, v, d));
  } else if (ch->path != Path::Weights) {
    Vec3Channel t;
    t.channel = int(c);
    t.node = ch->node;
    t.pointer = ch->pointer;
    fill_track(t.track, interp, times,
               [&](std::size_t e) { return glm::vec3(v[3 * e], v[3 * e + 1], v[3 * e + 2]); });
    (ch->path == Path::Translation ? out.translations : out.scales).push_back(std::move(t));
  }
}

void Loader::load_animations() {
  const auto& anims = src.model.animations;
  if (anims.size() != array("animations").size()) fail("tinygltf lost animations");
  src.skipped_channel.resize(anims.size());
  src.sampler_times.resize(anims.size());
  for (std::size_t a = 0; a < anims.size(); ++a) {
    Animation out;
    out.name = anims[a].name;
    // Channels come from the JSON: tinygltf silently drops channels without a target node
    // (allowed by the spec, e.g. KHR_animation_pointer), which would shift the indices.
    const json& janim = array("animations")[a];
    const json* jchannels =
        janim.is_object() && janim.contains("channels") ? &janim["channels"] : nullptr;
    if (!jchannels || !jchannels->is_array())
      fail("animation " + std::to_string(a) + " has no channels array");
    src.skipped_channel[a].assign(jchannels->size(), false);
    src.sampler_times[a].resize(anims[a].samplers.size());
    bool any = false;
    for (std::size_t c = 0; c < jchannels->size(); ++c)
      load_channel(a, c, (*jchannels)[c], out, any);
    doc.animations.push_back(std::move(out));
  }
}

}  // namespace rotclean::detail::gltf_read
