#include "malformed_cases.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <random>
#include <set>

#include "test_util.hpp"

namespace rotclean::test {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void set32(Bytes& b, std::size_t at, std::uint32_t v) { std::memcpy(b.data() + at, &v, 4); }
std::uint32_t get32(const Bytes& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

struct Builder {
  const Asset& base;
  std::vector<BadCase>& out;
  void add(std::string name, std::string cls, std::vector<std::string> keywords,
           const std::function<void(Asset&)>& edit) {
    Asset a = base;
    edit(a);
    BadCase c;
    c.name = std::move(name);
    c.cls = std::move(cls);
    c.bytes = pack_glb(a);
    c.keywords = std::move(keywords);
    out.push_back(std::move(c));
  }
};

void truncations(const Bytes& glb, std::vector<BadCase>& out) {
  const std::size_t json_end = 20 + get32(glb, 12);
  std::set<std::size_t> at{0, 1, 4, 8, 11, 12, 16, 19, 20, 21, json_end - 1, json_end};
  if (glb.size() > json_end) {
    for (std::size_t k : {std::size_t{4}, std::size_t{7}, std::size_t{8}, std::size_t{9}})
      if (json_end + k < glb.size()) at.insert(json_end + k);
  }
  at.insert(glb.size() - 1);
  std::mt19937 rng(1234);
  for (int k = 0; k < 12; ++k)
    at.insert(std::uniform_int_distribution<std::size_t>(1, glb.size() - 1)(rng));
  for (std::size_t n : at) {
    if (n >= glb.size()) continue;
    BadCase c;
    c.name = "truncate@" + std::to_string(n);
    c.cls = "truncation";
    c.bytes.assign(glb.begin(), glb.begin() + static_cast<long>(n));
    out.push_back(std::move(c));
  }
}

void header_lies(const Bytes& glb, std::vector<BadCase>& out) {
  const std::size_t json_end = 20 + get32(glb, 12);
  auto lie = [&](std::string name, const std::function<void(Bytes&)>& edit) {
    BadCase c;
    c.name = std::move(name);
    c.cls = "header";
    c.bytes = glb;
    edit(c.bytes);
    out.push_back(std::move(c));
  };
  lie("magic=glTf", [](Bytes& b) { b[3] = 'f'; });
  lie("version=1", [](Bytes& b) { set32(b, 4, 1); });
  lie("version=3", [](Bytes& b) { set32(b, 4, 3); });
  lie("length+100", [](Bytes& b) { set32(b, 8, get32(b, 8) + 100); });
  lie("length=0xffffffff", [](Bytes& b) { set32(b, 8, 0xffffffffu); });
  lie("json.length=0xfffffff0", [](Bytes& b) { set32(b, 12, 0xfffffff0u); });
  lie("json.length+4", [](Bytes& b) { set32(b, 12, get32(b, 12) + 4); });
  lie("json.type=JSOM", [](Bytes& b) { b[19] = 'M'; });
  lie("json.length=0", [](Bytes& b) { set32(b, 12, 0); });
  if (json_end + 8 <= glb.size()) {
    lie("bin.length=0xfffffff0", [&](Bytes& b) { set32(b, json_end, 0xfffffff0u); });
    lie("bin.length+64", [&](Bytes& b) { set32(b, json_end, get32(b, json_end) + 64); });
  }
}

void flips(const Bytes& bytes, std::size_t from, std::size_t to, const std::string& where,
           unsigned seed, bool gltf_text, std::vector<BadCase>& out) {
  if (to <= from) return;
  std::mt19937 rng(seed);
  for (int k = 0; k < 30; ++k) {
    std::size_t at = std::uniform_int_distribution<std::size_t>(from, to - 1)(rng);
    auto x = static_cast<std::uint8_t>(std::uniform_int_distribution<int>(1, 255)(rng));
    BadCase c;
    c.name = "flip-" + where + "@" + std::to_string(at) + "^" + std::to_string(x);
    c.cls = "flip";
    c.bytes = bytes;
    c.bytes[at] ^= x;
    c.gltf_text = gltf_text;
    c.may_succeed = true;
    out.push_back(std::move(c));
  }
}

// Out-of-range indices for every index field an animation uses.
void index_cases(Builder& b, int anim, int channel) {
  const json& j = b.base.json;
  const json& ch = j["animations"][anim]["channels"][channel];
  const int sampler = ch["sampler"];
  const json& s = j["animations"][anim]["samplers"][sampler];
  const int input = s["input"], output = s["output"];
  const long n_samplers = static_cast<long>(j["animations"][anim]["samplers"].size());
  const long n_nodes = static_cast<long>(j.value("nodes", json::array()).size());
  const long n_acc = static_cast<long>(j["accessors"].size());
  const long n_views = static_cast<long>(j["bufferViews"].size());
  auto chan = [anim, channel](Asset& a) -> json& {
    return a.json["animations"][anim]["channels"][channel];
  };
  auto samp = [anim, sampler](Asset& a) -> json& {
    return a.json["animations"][anim]["samplers"][sampler];
  };
  for (long v : {n_samplers, -1L, 4294967296L})
    b.add("channel.sampler=" + std::to_string(v), "index", {"sampler"},
          [&](Asset& a) { chan(a)["sampler"] = v; });
  b.add("channel.target.node=" + std::to_string(n_nodes), "index", {"node"},
        [&](Asset& a) { chan(a)["target"]["node"] = n_nodes; });
  // An explicit -1 breaks the schema (minimum 0), but readers commonly take it for "no node"
  // (the spec lets such a channel be ignored): either outcome is fine, a crash is not.
  b.add("channel.target.node=-1", "index", {"node"},
        [&](Asset& a) { chan(a)["target"]["node"] = -1; });
  b.out.back().may_succeed = true;
  for (long v : {n_acc, -1L})
    b.add("sampler.input=" + std::to_string(v), "index", {"accessor", "input"},
          [&](Asset& a) { samp(a)["input"] = v; });
  b.add("sampler.output=" + std::to_string(n_acc), "index", {"accessor", "output"},
        [&](Asset& a) { samp(a)["output"] = n_acc; });
  if (j["accessors"][input].contains("bufferView")) {
    for (long v : {n_views, -1L})
      b.add("input.bufferView=" + std::to_string(v), "index", {"view"},
            [&](Asset& a) { a.json["accessors"][input]["bufferView"] = v; });
    const int view = j["accessors"][input]["bufferView"];
    for (long v : {1L, -1L})
      b.add("input.view.buffer=" + std::to_string(v), "index", {"buffer"},
            [&](Asset& a) { a.json["bufferViews"][view]["buffer"] = v; });
  }
  if (j["accessors"][output].contains("bufferView"))
    b.add("output.bufferView=" + std::to_string(n_views), "index", {"view"},
          [&](Asset& a) { a.json["accessors"][output]["bufferView"] = n_views; });
}

void data_cases(Builder& b, const RotationRef& r) {
  const json& j = b.base.json;
  const std::size_t keys = j["accessors"][r.input]["count"];
  const std::size_t out_count = j["accessors"][r.output]["count"];
  const int in_view = j["accessors"][r.input]["bufferView"];
  const int out_view = j["accessors"][r.output]["bufferView"];
  auto acc = [](Asset& a, int i) -> json& { return a.json["accessors"][i]; };
  auto samp = [r](Asset& a) -> json& {
    return a.json["animations"][r.animation]["samplers"][r.sampler];
  };
  const std::vector<std::string> type_words{"type", "vec", "scalar", "component"};
  // Wrong accessor types and counts.
  b.add("output.type=VEC3", "type", type_words,
        [&](Asset& a) { acc(a, r.output)["type"] = "VEC3"; });
  b.add("output.type=SCALAR", "type", type_words,
        [&](Asset& a) { acc(a, r.output)["type"] = "SCALAR"; });
  b.add("input.type=VEC4", "type", type_words, [&](Asset& a) { acc(a, r.input)["type"] = "VEC4"; });
  b.add("input.componentType=5123", "type", type_words,
        [&](Asset& a) { acc(a, r.input)["componentType"] = 5123; });
  b.add("output.componentType=5125", "type", type_words,
        [&](Asset& a) { acc(a, r.output)["componentType"] = 5125; });
  b.add("output.componentType=5122,unnormalized", "type", {"normaliz", "type", "component"},
        [&](Asset& a) { acc(a, r.output)["componentType"] = 5122; });
  b.add("output.count=count-1", "type", {"count", "elements"},
        [&](Asset& a) { acc(a, r.output)["count"] = out_count - 1; });
  b.add("sampler.interpolation=" +
            std::string(r.interpolation == "CUBICSPLINE" ? "LINEAR" : "CUBICSPLINE"),
        "type", {"count", "elements", "cubic", "linear"}, [&](Asset& a) {
          samp(a)["interpolation"] = r.interpolation == "CUBICSPLINE" ? "LINEAR" : "CUBICSPLINE";
        });
  b.add("sampler.interpolation=SMOOTH", "type", {"interpolation", "smooth"},
        [&](Asset& a) { samp(a)["interpolation"] = "SMOOTH"; });
  // Key times: decreasing, negative, not finite.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::string> time_words{"time", "increas", "decreas", "order", "negative"};
  if (keys >= 3)
    b.add("times[1]<->times[2]", "times", time_words, [&](Asset& a) {
      float t1 = read_float(a, r.input, 1, 0), t2 = read_float(a, r.input, 2, 0);
      write_float(a, r.input, 1, 0, t2);
      write_float(a, r.input, 2, 0, t1);
    });
  b.add("times[0]=-1", "times", time_words, [&](Asset& a) {
    write_float(a, r.input, 0, 0, -1.0f);
    if (acc(a, r.input).contains("min")) acc(a, r.input)["min"] = {-1.0};
  });
  if (keys >= 2)
    b.add("times[1]=NaN", "times", {"nan", "finite", "time"},
          [&](Asset& a) { write_float(a, r.input, 1, 0, nan); });
  b.add("times[last]=Inf", "times", {"inf", "finite", "time"},
        [&](Asset& a) { write_float(a, r.input, keys - 1, 0, inf); });
  // Rotation values.
  const std::size_t k1 = std::min<std::size_t>(1, out_count - 1);
  b.add("key[1].x=NaN", "values", {"nan", "finite"},
        [&](Asset& a) { write_float(a, r.output, k1, 0, nan); });
  b.add("key[1].w=-Inf", "values", {"inf", "finite"},
        [&](Asset& a) { write_float(a, r.output, k1, 3, -inf); });
  // The value of a CUBICSPLINE key is the middle element of its (in, value, out) triple.
  const std::size_t zero_at = r.interpolation == "CUBICSPLINE" ? 3 * k1 + 1 : k1;
  b.add("key[1]=0,0,0,0", "values", {"zero"}, [&](Asset& a) {
    for (int c = 0; c < 4; ++c) write_float(a, r.output, zero_at, c, 0.0f);
  });
  // Huge declared counts and lengths with small buffers.
  const std::vector<std::string> size_words{"count",  "elements", "length", "range",  "size",
                                            "exceed", "large",    "bounds", "beyond", "buffer"};
  for (double v : {2147483647.0, 4294967295.0, 1e15})
    b.add("input.count=" + std::to_string(static_cast<long long>(v)), "huge", size_words,
          [&](Asset& a) { acc(a, r.input)["count"] = static_cast<std::uint64_t>(v); });
  b.add("output.count=4294967295", "huge", size_words,
        [&](Asset& a) { acc(a, r.output)["count"] = 4294967295u; });
  b.add("input.byteOffset=2^40", "huge", size_words,
        [&](Asset& a) { acc(a, r.input)["byteOffset"] = std::uint64_t{1} << 40; });
  b.add("input.view.byteLength=2^31", "huge", size_words,
        [&](Asset& a) { a.json["bufferViews"][in_view]["byteLength"] = std::uint64_t{1} << 31; });
  b.add("output.view.byteLength=2^40", "huge", size_words,
        [&](Asset& a) { a.json["bufferViews"][out_view]["byteLength"] = std::uint64_t{1} << 40; });
  b.add("buffer.byteLength=2^40", "huge", size_words,
        [&](Asset& a) { a.json["buffers"][0]["byteLength"] = std::uint64_t{1} << 40; });
  b.add("output.sparse.count=2^31-1", "huge", size_words, [&](Asset& a) {
    acc(a, r.output)["sparse"] = {{"count", 2147483647},
                                  {"indices", {{"bufferView", in_view}, {"componentType", 5125}}},
                                  {"values", {{"bufferView", out_view}}}};
  });
}

// Rules of the spec rotclean checks (docs/robustness.md): each broken on this rig's first rotation.
void spec_cases(Builder& b, const RotationRef& r) {
  const json& j = b.base.json;
  b.add("output.byteOffset+2", "spec", {"multiple of its component size"}, [&](Asset& a) {
    json& acc = a.json["accessors"][r.output];
    acc["byteOffset"] = acc.value("byteOffset", 0) + 2;
  });
  b.add("channel-duplicated", "spec", {"both target"}, [&](Asset& a) {
    json& channels = a.json["animations"][r.animation]["channels"];
    channels.push_back(channels[r.channel]);
  });
  const int node = j["animations"][r.animation]["channels"][r.channel]["target"]["node"];
  b.add("animated-node-has-matrix", "spec", {"has a matrix"}, [&](Asset& a) {
    a.json["nodes"][node]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  });
  b.add("asset.version=1.0", "spec", {"glTF 1.0 is not supported: rotclean reads glTF 2.0"},
        [&](Asset& a) { a.json["asset"]["version"] = "1.0"; });
  b.add("asset.minVersion=2.1", "spec", {"minVersion"},
        [&](Asset& a) { a.json["asset"]["minVersion"] = "2.1"; });
}

// JSON text with `,"extras": <value>` spliced in before its closing brace.
std::string with_extras(std::string text, const std::string& value) {
  const std::size_t end = text.find_last_of('}');
  return text.substr(0, end) + ",\"extras\":" + value + "}";
}

// Inputs that would cost stack or memory out of proportion (gltf_limits.hpp): nesting 100,000
// deep, as .glb and, for a .gltf rig, in its own text form.
void limit_cases(const Asset& asset, const Bytes* gltf_text, std::vector<BadCase>& out) {
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  BadCase c;
  c.name = "extras-nested-100000";
  c.cls = "limit";
  c.keywords = {"nesting limit of 512"};
  c.bytes = pack_glb_text(with_extras(asset.json.dump(), deep), asset.bin);
  out.push_back(c);
  if (gltf_text) {
    c.name = "gltf-extras-nested-100000";
    c.gltf_text = true;
    const std::string text = with_extras(std::string(gltf_text->begin(), gltf_text->end()), deep);
    c.bytes.assign(text.begin(), text.end());
    out.push_back(c);
  }
}

}  // namespace

std::vector<fs::path> testdata_rigs() {
  std::vector<fs::path> rigs;
  for (const auto& dir : fs::directory_iterator(testdata(""))) {
    if (!dir.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(dir.path())) {
      auto ext = f.path().extension();
      if (ext == ".glb" || ext == ".gltf") rigs.push_back(f.path());
    }
  }
  std::sort(rigs.begin(), rigs.end());
  return rigs;
}

std::vector<BadCase> malformed_cases(const fs::path& rig) {
  std::vector<BadCase> out;
  const Asset asset = read_self_contained(rig);
  const Bytes glb = pack_glb(asset);
  truncations(glb, out);
  header_lies(glb, out);
  const std::size_t json_end = 20 + get32(glb, 12);
  flips(glb, 20, json_end, "json", 77, false, out);
  flips(glb, json_end + 8, glb.size(), "bin", 78, false, out);

  Bytes text;
  if (rig.extension() == ".gltf") {
    std::ifstream in(rig, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  limit_cases(asset, text.empty() ? nullptr : &text, out);
  if (rig.extension() == ".gltf") {
    // The text form as shipped: truncated (any proper prefix of the trimmed JSON is invalid)
    // and flipped; and a missing external file.
    std::size_t trimmed = text.size();
    while (trimmed > 0 && std::isspace(text[trimmed - 1])) --trimmed;
    std::mt19937 rng(4321);
    std::set<std::size_t> at{0, 1, trimmed / 2, trimmed - 1};
    for (int k = 0; k < 8; ++k)
      at.insert(std::uniform_int_distribution<std::size_t>(1, trimmed - 1)(rng));
    for (std::size_t n : at) {
      BadCase c;
      c.name = "gltf-truncate@" + std::to_string(n);
      c.cls = "truncation";
      c.gltf_text = true;
      c.bytes.assign(text.begin(), text.begin() + static_cast<long>(n));
      out.push_back(std::move(c));
    }
    flips(text, 0, trimmed, "gltf", 79, true, out);
    json j = json::parse(text.begin(), text.end());
    bool external = false;
    for (auto& b : j["buffers"]) {
      if (b.contains("uri") && b["uri"].get<std::string>().rfind("data:", 0) != 0) {
        b["uri"] = "missing-file.bin";
        external = true;
      }
    }
    if (external) {
      BadCase c;
      c.name = "buffer.uri=missing-file.bin";
      c.cls = "missing";
      c.gltf_text = true;
      std::string s = j.dump();
      c.bytes.assign(s.begin(), s.end());
      c.keywords = {"missing-file.bin"};
      out.push_back(std::move(c));
    }
  }

  Builder b{asset, out};
  const json& j = asset.json;
  auto r = first_rotation(asset, true, 1);
  if (r) {
    index_cases(b, r->animation, r->channel);
    data_cases(b, *r);
    spec_cases(b, *r);
  } else if (j.contains("animations") && !j["animations"].empty() &&
             !j["animations"][0]["channels"].empty()) {
    index_cases(b, 0, 0);
  }
  return out;
}

std::vector<BadCase> repairable_cases(const fs::path& rig) {
  std::vector<BadCase> out;
  const Asset asset = read_self_contained(rig);
  auto r = first_rotation(asset, true, 4);
  if (!r) return out;
  Builder b{asset, out};
  auto acc = [](Asset& a, int i) -> json& { return a.json["accessors"][i]; };
  b.add("duplicate-time", "repair", {"duplicate", "time"},
        [&](Asset& a) { write_float(a, r->input, 2, 0, read_float(a, r->input, 1, 0)); });
  b.add("byteStride-on-animation-views", "repair", {"stride"}, [&](Asset& a) {
    // Re-lay the input and output accessors into new strided views (data copied, padding
    // between elements), so honouring the stride is the only way to read the same keys.
    for (int which : {r->input, r->output}) {
      json& ac = acc(a, which);
      const std::size_t elem = static_cast<std::size_t>(component_size(ac["componentType"]) *
                                                        component_count(ac["type"]));
      const std::size_t stride = elem + 12, count = ac["count"];
      while (a.bin.size() % 4) a.bin.push_back(0);
      const std::size_t start = a.bin.size();
      Bytes laid(count * stride, 0xAB);
      for (std::size_t i = 0; i < count; ++i)
        std::memcpy(laid.data() + i * stride, a.bin.data() + element_offset(a, which, i), elem);
      a.bin.insert(a.bin.end(), laid.begin(), laid.end());
      ac["bufferView"] = a.json["bufferViews"].size();
      ac.erase("byteOffset");
      a.json["bufferViews"].push_back({{"buffer", 0},
                                       {"byteOffset", start},
                                       {"byteLength", (count - 1) * stride + elem},
                                       {"byteStride", stride}});
    }
    a.json["buffers"][0]["byteLength"] = a.bin.size();
  });
  b.add("input-min-max-missing", "repair", {"min", "max"}, [&](Asset& a) {
    acc(a, r->input).erase("min");
    acc(a, r->input).erase("max");
  });
  b.add("input-max-wrong", "repair", {"min", "max"}, [&](Asset& a) {
    const std::size_t keys = acc(a, r->input)["count"];
    acc(a, r->input)["max"] = {read_float(a, r->input, keys - 1, 0) + 10.0f};
  });
  const std::size_t value = r->interpolation == "CUBICSPLINE" ? 4 : 1;  // key 1's value
  b.add("non-unit-quaternion", "repair", {"normaliz", "unit"}, [&](Asset& a) {
    for (int c = 0; c < 4; ++c)
      write_float(a, r->output, value, c, 2.0f * read_float(a, r->output, value, c));
  });
  return out;
}

}  // namespace rotclean::test
