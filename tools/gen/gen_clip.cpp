// Synthetic motion-capture clips (see gen_clip.hpp).
#include "gen_clip.hpp"

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace rotclean::gen {
namespace {

constexpr double kPi = 3.14159265358979323846;

// splitmix64: a tiny generator whose output is fixed by its definition on every platform.
struct Rng {
  std::uint64_t state;
  std::uint64_t next() {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform(double lo, double hi) {  // [lo, hi)
    return lo + (hi - lo) * double(next() >> 11) * 0x1.0p-53;
  }
};

// One joint's motion: three sinusoids per rotation-vector axis.
struct Motion {
  double amp[3][3], freq[3][3], phase[3][3];  // [axis][term]
};

Motion random_motion(Rng& rng, int depth) {
  Motion m;
  // About 60 degrees per axis at the root, shrinking towards the leaves.
  const double budget = 60.0 * kPi / 180.0 * std::pow(0.72, depth);
  for (int a = 0; a < 3; ++a)
    for (int t = 0; t < 3; ++t) {
      m.amp[a][t] = budget / 3.0 * rng.uniform(0.3, 1.0);
      m.freq[a][t] = rng.uniform(0.1, 3.0);
      m.phase[a][t] = rng.uniform(0.0, 2.0 * kPi);
    }
  return m;
}

// exp of half the rotation vector v: the unit quaternion x, y, z, w.
std::array<double, 4> quat_from_rotation_vector(const double v[3]) {
  const double angle = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double s = angle > 1e-12 ? std::sin(0.5 * angle) / angle : 0.5;
  return {s * v[0], s * v[1], s * v[2], std::cos(0.5 * angle)};
}

void make_skeleton(GenClip& clip, int joints, Rng& rng, std::vector<int>& depth) {
  clip.joints.resize(std::size_t(joints));
  depth.assign(std::size_t(joints), 0);
  clip.joints[0] = {"hips", -1, {0.0f, 0.95f, 0.0f}};
  for (int i = 1; i < joints; ++i) {
    GenJoint& j = clip.joints[std::size_t(i)];
    j.name = "joint_" + std::to_string(i);
    j.parent = (i - 1) / 2;  // a binary tree: depth log2(joints)
    depth[std::size_t(i)] = depth[std::size_t(j.parent)] + 1;
    // A bone of 5-15 cm, mostly up or down the body, spread sideways.
    const double len = rng.uniform(0.05, 0.15);
    double d[3] = {rng.uniform(-0.6, 0.6), (i % 2 ? 1.0 : -1.0) * rng.uniform(0.5, 1.0),
                   rng.uniform(-0.4, 0.4)};
    const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (int a = 0; a < 3; ++a) j.translation[std::size_t(a)] = float(len * d[a] / n);
  }
}

std::array<float, 4> key_at(const Motion& m, double t, Rng& rng, double noise) {
  double v[3];
  for (int a = 0; a < 3; ++a) {
    v[a] = rng.uniform(-noise, noise) * std::sqrt(3.0);  // uniform noise of std `noise`
    for (int k = 0; k < 3; ++k)
      v[a] += m.amp[a][k] * std::sin(2 * kPi * m.freq[a][k] * t + m.phase[a][k]);
  }
  const std::array<double, 4> q = quat_from_rotation_vector(v);
  return {float(q[0]), float(q[1]), float(q[2]), float(q[3])};
}

}  // namespace

GenClip generate_clip(const GenOptions& o) {
  if (o.joints < 1 || o.joints > 100000) throw std::invalid_argument("--joints must be 1..100000");
  if (!(o.rate_hz > 0) || !std::isfinite(o.rate_hz) || !(o.seconds > 0) ||
      !std::isfinite(o.seconds))
    throw std::invalid_argument("--rate and --seconds must be positive numbers");
  const double keys_d = std::floor(o.seconds * o.rate_hz) + 1;
  // A GLB's length is a 32-bit field: 16 bytes a key, so at most 2e8 rotation keys.
  if (keys_d * o.joints > 2e8)
    throw std::invalid_argument("the clip would exceed 2e8 rotation keys");
  const std::size_t keys = std::size_t(keys_d);
  GenClip clip;
  clip.skin = o.skin;
  Rng rng{o.seed};
  std::vector<int> depth;
  make_skeleton(clip, o.joints, rng, depth);
  clip.times.resize(keys);
  for (std::size_t k = 0; k < keys; ++k) clip.times[k] = float(double(k) / o.rate_hz);
  clip.rotations.resize(std::size_t(o.joints));
  for (int j = 0; j < o.joints; ++j) {
    const Motion m = random_motion(rng, depth[std::size_t(j)]);
    auto& track = clip.rotations[std::size_t(j)];
    track.resize(keys);
    for (std::size_t k = 0; k < keys; ++k) {
      std::array<float, 4> q = key_at(m, double(k) / o.rate_hz, rng, o.noise_rad);
      // Every ~1000th key slightly off unit length, as exporters' rounding leaves them.
      if ((k + 31 * std::size_t(j)) % 1009 == 500) {
        const float scale = float(1.0 + (k % 2 ? 1e-4 : -1e-4));
        for (float& c : q) c *= scale;
      }
      // Sign flips: q and -q are the same rotation, but a short-arc player turns the other way.
      if (o.flip_every > 0 && (k + 7 * std::size_t(j)) % std::size_t(o.flip_every) == 0 && k > 0)
        for (float& c : q) c = -c;
      track[k] = q;
    }
  }
  clip.root_translation.resize(keys);
  for (std::size_t k = 0; k < keys; ++k) {
    const double t = double(k) / o.rate_hz;
    clip.root_translation[k] = {float(0.8 * t), float(0.95 + 0.02 * std::sin(2 * kPi * 1.7 * t)),
                                float(0.1 * std::sin(2 * kPi * 0.3 * t))};
  }
  return clip;
}

std::size_t rotation_key_count(const GenClip& clip) {
  std::size_t n = 0;
  for (const auto& r : clip.rotations) n += r.size();
  return n;
}

namespace {

using nlohmann::json;

// Appends `bytes` as a new bufferView + accessor; returns the accessor index.
int add_accessor(json& gltf, std::vector<std::uint8_t>& bin, const void* data, std::size_t bytes,
                 std::size_t count, const char* type) {
  while (bin.size() % 4) bin.push_back(0);
  const std::size_t offset = bin.size();
  bin.resize(offset + bytes);
  std::memcpy(bin.data() + offset, data, bytes);
  gltf["bufferViews"].push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
  const int view = int(gltf["bufferViews"].size()) - 1;
  gltf["accessors"].push_back(
      {{"bufferView", view}, {"componentType", 5126}, {"count", count}, {"type", type}});
  return int(gltf["accessors"].size()) - 1;
}

json nodes_json(const GenClip& clip) {
  json nodes = json::array();
  for (const GenJoint& j : clip.joints) {
    json n = {{"name", j.name}};
    if (j.parent >= 0) n["translation"] = j.translation;  // the root's comes from its track
    nodes.push_back(n);
  }
  for (std::size_t i = 1; i < clip.joints.size(); ++i)
    nodes[std::size_t(clip.joints[i].parent)]["children"].push_back(i);
  nodes[0]["translation"] = clip.joints[0].translation;
  return nodes;
}

void add_channel(json& anim, int input, int output, int node, const char* path) {
  anim["samplers"].push_back({{"input", input}, {"output", output}, {"interpolation", "LINEAR"}});
  anim["channels"].push_back({{"sampler", int(anim["samplers"].size()) - 1},
                              {"target", {{"node", node}, {"path", path}}}});
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
}

}  // namespace

std::vector<std::uint8_t> clip_to_glb(const GenClip& clip) {
  json gltf = {{"asset", {{"version", "2.0"}, {"generator", "rotclean_gen"}}},
               {"scene", 0},
               {"scenes", {{{"nodes", {0}}}}},
               {"nodes", nodes_json(clip)}};
  std::vector<std::uint8_t> bin;
  const std::size_t keys = clip.times.size();
  const int input = add_accessor(gltf, bin, clip.times.data(), keys * 4, keys, "SCALAR");
  gltf["accessors"][std::size_t(input)]["min"] = {clip.times.front()};
  gltf["accessors"][std::size_t(input)]["max"] = {clip.times.back()};
  json anim = {{"name", "mocap"}};
  for (std::size_t j = 0; j < clip.rotations.size(); ++j) {
    const int out = add_accessor(gltf, bin, clip.rotations[j].data(), keys * 16, keys, "VEC4");
    add_channel(anim, input, out, int(j), "rotation");
  }
  const int tr = add_accessor(gltf, bin, clip.root_translation.data(), keys * 12, keys, "VEC3");
  add_channel(anim, input, tr, 0, "translation");
  gltf["animations"] = {anim};
  if (clip.skin) {
    json joints = json::array();
    for (std::size_t i = 0; i < clip.joints.size(); ++i) joints.push_back(i);
    gltf["skins"] = {{{"name", "skeleton"}, {"skeleton", 0}, {"joints", joints}}};
  }
  while (bin.size() % 4) bin.push_back(0);
  gltf["buffers"] = {{{"byteLength", bin.size()}}};
  std::string text = gltf.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<std::uint8_t> glb;
  glb.reserve(12 + 8 + text.size() + 8 + bin.size());
  put_u32(glb, 0x46546C67u);  // "glTF"
  put_u32(glb, 2);
  put_u32(glb, std::uint32_t(12 + 8 + text.size() + 8 + bin.size()));
  put_u32(glb, std::uint32_t(text.size()));
  put_u32(glb, 0x4E4F534Au);  // "JSON"
  glb.insert(glb.end(), text.begin(), text.end());
  put_u32(glb, std::uint32_t(bin.size()));
  put_u32(glb, 0x004E4942u);  // "BIN\0"
  glb.insert(glb.end(), bin.begin(), bin.end());
  return glb;
}

}  // namespace rotclean::gen
