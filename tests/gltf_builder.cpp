// Synthetic glTF writer for tests (see gltf_builder.hpp). Written independently of the library's
// io module (own quantization, own base64, own GLB framing), so that tests of the loader and
// writer compare against an independent producer.
#include "gltf_builder.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace rotclean::test {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::size_t csize(int ct) {
  switch (ct) {
    case 5120:
    case 5121:
      return 1;
    case 5122:
    case 5123:
      return 2;
    default:
      return 4;
  }
}

// One component in the stored form of `ct` (little-endian).
void put_component(std::uint8_t* p, float c, int ct) {
  switch (ct) {
    case 5120: {
      auto v = std::int8_t(std::clamp(std::lround(c * 127.0f), -127L, 127L));
      std::memcpy(p, &v, 1);
      break;
    }
    case 5121:
      *p = std::uint8_t(std::clamp(std::lround(c * 255.0f), 0L, 255L));
      break;
    case 5122: {
      auto v = std::int16_t(std::clamp(std::lround(c * 32767.0f), -32767L, 32767L));
      std::memcpy(p, &v, 2);
      break;
    }
    case 5123: {
      auto v = std::uint16_t(std::clamp(std::lround(c * 65535.0f), 0L, 65535L));
      std::memcpy(p, &v, 2);
      break;
    }
    default:
      std::memcpy(p, &c, 4);
  }
}

const char* type_name(std::size_t components) {
  switch (components) {
    case 1:
      return "SCALAR";
    case 2:
      return "VEC2";
    case 3:
      return "VEC3";
    case 4:
      return "VEC4";
    default:
      throw std::invalid_argument("gltf_builder: bad component count");
  }
}

struct Writer {
  json j = json::object();
  std::vector<std::uint8_t> bin;

  std::size_t add_view(const std::vector<std::uint8_t>& bytes, std::size_t stride) {
    while (bin.size() % 4) bin.push_back(0);
    json v = {{"buffer", 0}, {"byteOffset", bin.size()}, {"byteLength", bytes.size()}};
    if (stride) v["byteStride"] = stride;
    bin.insert(bin.end(), bytes.begin(), bytes.end());
    j["bufferViews"].push_back(v);
    return j["bufferViews"].size() - 1;
  }

  // Packs `values` (components per element) as `form` says and adds the accessor.
  std::size_t add_accessor(const std::vector<float>& values, std::size_t components,
                           const AccessorForm& form, bool with_min_max) {
    if (components == 0 || values.size() % components != 0)
      throw std::invalid_argument("gltf_builder: values are not a whole number of elements");
    const std::size_t count = values.size() / components;
    const int ct = form.component_type;
    const std::size_t esize = csize(ct) * components;
    const std::size_t stride = form.stride ? form.stride : esize;
    if (stride < esize) throw std::invalid_argument("gltf_builder: stride < element size");
    const bool sparse = form.sparse && count >= 2;
    std::vector<std::uint8_t> bytes(form.byte_offset + (count ? (count - 1) * stride + esize : 0),
                                    0);
    for (std::size_t i = 0; i < count; ++i) {
      if (sparse && i % 2 == 1) continue;  // left zero; the sparse part restores it
      for (std::size_t c = 0; c < components; ++c)
        put_component(bytes.data() + form.byte_offset + i * stride + c * csize(ct),
                      values[i * components + c], ct);
    }
    json a = {{"componentType", ct}, {"count", count}, {"type", type_name(components)}};
    if (ct != 5126) a["normalized"] = true;
    if (!bytes.empty()) a["bufferView"] = add_view(bytes, form.stride);
    if (form.byte_offset) a["byteOffset"] = form.byte_offset;
    if (sparse) {
      const std::size_t n = count / 2;
      const std::size_t isize = csize(form.sparse_index_type);
      std::vector<std::uint8_t> idx(n * isize), val(n * esize);
      for (std::size_t k = 0; k < n; ++k) {
        const std::uint32_t index = std::uint32_t(2 * k + 1);
        std::memcpy(idx.data() + k * isize, &index, isize);  // little-endian low bytes
        for (std::size_t c = 0; c < components; ++c)
          put_component(val.data() + k * esize + c * csize(ct), values[index * components + c], ct);
      }
      a["sparse"] = {
          {"count", n},
          {"indices",
           {{"bufferView", add_view(idx, 0)}, {"componentType", form.sparse_index_type}}},
          {"values", {{"bufferView", add_view(val, 0)}}}};
    }
    if (with_min_max && count > 0) {
      json mn = json::array(), mx = json::array();
      for (std::size_t c = 0; c < components; ++c) {
        float lo = quantized(values[c], ct), hi = lo;
        for (std::size_t i = 0; i < count; ++i) {
          lo = std::min(lo, quantized(values[i * components + c], ct));
          hi = std::max(hi, quantized(values[i * components + c], ct));
        }
        mn.push_back(lo);
        mx.push_back(hi);
      }
      a["min"] = mn;
      a["max"] = mx;
    }
    j["accessors"].push_back(a);
    return j["accessors"].size() - 1;
  }
};

std::size_t components_of(const ChannelSpec& ch, const Rig& rig) {
  if (ch.path == "rotation") return 4;
  if (ch.path == "weights") return 1;
  (void)rig;
  return 3;
}

std::string base64(const std::vector<std::uint8_t>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8 | in[i + 2];
    for (int k = 3; k >= 0; --k) out += t[(v >> (6 * k)) & 63];
  }
  if (i + 1 == in.size()) {
    std::uint32_t v = std::uint32_t(in[i]) << 16;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    std::uint32_t v = std::uint32_t(in[i]) << 16 | std::uint32_t(in[i + 1]) << 8;
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += t[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
}

}  // namespace

float quantized(float c, int ct) {
  switch (ct) {
    case 5120:
      return std::max(float(std::clamp(std::lround(c * 127.0f), -127L, 127L)) / 127.0f, -1.0f);
    case 5121:
      return float(std::clamp(std::lround(c * 255.0f), 0L, 255L)) / 255.0f;
    case 5122:
      return std::max(float(std::clamp(std::lround(c * 32767.0f), -32767L, 32767L)) / 32767.0f,
                      -1.0f);
    case 5123:
      return float(std::clamp(std::lround(c * 65535.0f), 0L, 65535L)) / 65535.0f;
    default:
      return c;
  }
}

Built build(const Rig& rig) {
  Writer w;
  w.j["asset"] = {{"version", "2.0"}, {"generator", "rotclean test gltf_builder"}};
  w.j["nodes"] = json::array();
  json roots = json::array();
  json joints = json::array();
  for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
    const RigNode& n = rig.nodes[i];
    json o = json::object();
    if (!n.name.empty()) o["name"] = n.name;
    if (n.translation != std::array<float, 3>{0, 0, 0}) o["translation"] = n.translation;
    if (n.rotation != std::array<float, 4>{0, 0, 0, 1}) o["rotation"] = n.rotation;
    if (n.scale != std::array<float, 3>{1, 1, 1}) o["scale"] = n.scale;
    w.j["nodes"].push_back(o);
    if (n.parent < 0) roots.push_back(i);
    if (n.joint) joints.push_back(i);
  }
  for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
    int p = rig.nodes[i].parent;
    if (p >= 0) w.j["nodes"][std::size_t(p)]["children"].push_back(i);
  }
  for (std::size_t i = 0; i < rig.nodes.size(); ++i) {
    const int targets = rig.nodes[i].morph_targets;
    if (targets <= 0) continue;
    const std::vector<float> tri = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    json prim = {{"attributes", {{"POSITION", w.add_accessor(tri, 3, {}, true)}}}};
    json weights = json::array();
    for (int t = 0; t < targets; ++t) {
      std::vector<float> d = {0, 0, 0.1f * float(t + 1), 0, 0, 0, 0, 0, 0};
      prim["targets"].push_back({{"POSITION", w.add_accessor(d, 3, {}, true)}});
      weights.push_back(0.0);
    }
    w.j["meshes"].push_back({{"primitives", {prim}}, {"weights", weights}});
    w.j["nodes"][i]["mesh"] = w.j["meshes"].size() - 1;
  }
  if (!joints.empty()) w.j["skins"] = {{{"joints", joints}}};
  w.j["scenes"] = {{{"nodes", roots}}};
  w.j["scene"] = 0;
  for (const RigAnimation& anim : rig.animations) {
    json a = {{"channels", json::array()}, {"samplers", json::array()}};
    if (!anim.name.empty()) a["name"] = anim.name;
    std::vector<std::size_t> inputs;
    for (std::size_t c = 0; c < anim.channels.size(); ++c) {
      const ChannelSpec& ch = anim.channels[c];
      std::size_t input;
      if (ch.shared_input >= 0) {
        if (std::size_t(ch.shared_input) >= c)
          throw std::invalid_argument("gltf_builder: shared_input must name an earlier channel");
        input = inputs[std::size_t(ch.shared_input)];
      } else {
        input = w.add_accessor(ch.times, 1, ch.input, ch.input.min_max);
      }
      inputs.push_back(input);
      const std::size_t output =
          w.add_accessor(ch.values, components_of(ch, rig), ch.output, false);
      a["samplers"].push_back(
          {{"input", input}, {"output", output}, {"interpolation", ch.interpolation}});
      a["channels"].push_back({{"sampler", c}, {"target", {{"node", ch.node}, {"path", ch.path}}}});
    }
    w.j["animations"].push_back(a);
  }
  while (w.bin.size() % 4) w.bin.push_back(0);
  if (!w.bin.empty()) w.j["buffers"] = {{{"byteLength", w.bin.size()}}};
  return {w.j, w.bin};
}

std::vector<std::uint8_t> to_glb(const Built& b) {
  std::string text = b.json.dump();
  while (text.size() % 4) text += ' ';
  std::vector<std::uint8_t> bin = b.bin;
  while (bin.size() % 4) bin.push_back(0);
  std::vector<std::uint8_t> out = {'g', 'l', 'T', 'F'};
  put_u32(out, 2);
  put_u32(out, std::uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put_u32(out, std::uint32_t(text.size()));
  put_u32(out, 0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    put_u32(out, std::uint32_t(bin.size()));
    put_u32(out, 0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

fs::path save(const Built& b, const fs::path& file, bool embed) {
  auto put = [](const fs::path& p, const void* data, std::size_t n) {
    std::ofstream out(p, std::ios::binary);
    out.write(static_cast<const char*>(data), std::streamsize(n));
    if (!out) throw std::runtime_error("gltf_builder: cannot write " + p.string());
  };
  if (file.extension() == ".glb") {
    std::vector<std::uint8_t> glb = to_glb(b);
    put(file, glb.data(), glb.size());
    return file;
  }
  json j = b.json;
  if (!b.bin.empty() && j.contains("buffers") && !j["buffers"].empty()) {
    if (embed) {
      j["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(b.bin);
    } else {
      fs::path bin = file;
      bin.replace_extension(".bin");
      put(bin, b.bin.data(), b.bin.size());
      j["buffers"][0]["uri"] = bin.filename().string();
    }
  }
  std::string text = j.dump(1);
  put(file, text.data(), text.size());
  return file;
}

Rig chain(int n) {
  Rig rig;
  for (int i = 0; i < n; ++i) {
    RigNode node;
    node.name = "joint" + std::to_string(i);
    node.parent = i - 1;
    if (i > 0) node.translation = {0, 0.1f, 0};
    rig.nodes.push_back(node);
  }
  return rig;
}

std::array<float, 4> rot_xyzw(std::array<float, 3> axis, float degrees) {
  const double len =
      std::sqrt(double(axis[0]) * axis[0] + double(axis[1]) * axis[1] + double(axis[2]) * axis[2]);
  const double half = degrees * 3.14159265358979323846 / 360.0;
  const double s = std::sin(half) / len;
  return {float(axis[0] * s), float(axis[1] * s), float(axis[2] * s), float(std::cos(half))};
}

std::vector<float> flat(const std::vector<std::array<float, 4>>& v) {
  std::vector<float> out;
  for (const auto& a : v) out.insert(out.end(), a.begin(), a.end());
  return out;
}

std::vector<float> flat3(const std::vector<std::array<float, 3>>& v) {
  std::vector<float> out;
  for (const auto& a : v) out.insert(out.end(), a.begin(), a.end());
  return out;
}

ChannelSpec rotation_channel(int node, std::vector<float> times,
                             std::vector<std::array<float, 4>> keys) {
  ChannelSpec ch;
  ch.node = node;
  ch.times = std::move(times);
  ch.values = flat(keys);
  return ch;
}

Rig every_form(bool strided) {
  Rig rig = chain(4);
  rig.nodes[3].morph_targets = 2;
  rig.nodes[3].joint = false;
  const std::vector<float> t = {0, 0.25f, 0.5f, 1};
  const std::vector<std::array<float, 4>> k = {rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 100),
                                               rot_xyzw({1, 0, 1}, -170), rot_xyzw({0, 1, 0}, 30)};
  ChannelSpec a = rotation_channel(0, t, k);
  ChannelSpec b = rotation_channel(1, {}, k);
  b.shared_input = 0;
  b.output.component_type = kShortNormalized;
  b.output.sparse = true;
  ChannelSpec c = rotation_channel(2, {0.1f, 0.7f}, {k[1], k[2]});
  c.output.component_type = kByteNormalized;
  ChannelSpec cubic;
  cubic.node = 1;
  cubic.interpolation = "CUBICSPLINE";
  cubic.times = {0, 2};
  cubic.values = {0, 0, 0, 0, 0, 0, 0, 1, 0.5f, 0, 0, 0, -0.5f, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0};
  ChannelSpec tr;
  tr.node = 2;
  tr.path = "translation";
  tr.times = {};
  tr.shared_input = 0;
  tr.values = flat3({{0, 0, 0}, {0.1f, 0, 0}, {0.2f, 0.3f, 0}, {0, 0, 1}});
  tr.output.sparse = true;
  ChannelSpec sc;
  sc.node = 2;
  sc.path = "scale";
  sc.interpolation = "STEP";
  sc.times = {0.5f, 1.5f};
  sc.values = flat3({{1, 1, 1}, {2, 2, 2}});
  ChannelSpec w;
  w.node = 3;
  w.path = "weights";
  w.times = {0, 1, 2};
  w.values = {0, 0, 1, 0, 0.5f, 0.5f};
  w.output.component_type = kUByteNormalized;
  if (strided) {
    a.output.stride = 20;
    a.input.stride = 8;
    tr.output.stride = 16;
    tr.output.byte_offset = 4;
  }
  rig.animations = {{"first", {a, b, c, tr, w}}, {"second", {cubic, sc}}};
  return rig;
}

void add_colour_pointer_channel(Built& b, std::size_t animation, std::size_t sampler) {
  b.json["animations"][animation]["channels"].push_back(
      {{"sampler", sampler},
       {"target",
        {{"path", "pointer"},
         {"extensions",
          {{"KHR_animation_pointer",
            {{"pointer", "/materials/0/pbrMetallicRoughness/baseColorFactor"}}}}}}}});
  b.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}}}}};
  b.json["extensionsUsed"] = {"KHR_animation_pointer"};
}

}  // namespace rotclean::test
