// Round-trip invariants on every testdata rig, judged by an independent reader (robust_gltf.hpp,
// nlohmann JSON; not rotclean's io module):
// - clean(clean(x)) equals clean(x): same key times and rotation values within float noise (1e-6),
//   and the same everything else;
// - everything outside the rotation tracks is semantically identical to the input: scenes, nodes,
//   meshes, materials, textures, samplers, images' bytes, skins, cameras, names, extras and
//   extensions, and every non-rotation channel's keys. Accessors are compared by content (type,
//   component type, count, decoded bytes) after mapping indices, since the writer renumbers them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>

#include "malformed_cases.hpp"
#include "robust_gltf.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Loaded {
  json j;
  std::vector<Bytes> buffers;
  fs::path base;
};

Loaded from_bytes(const Bytes& bytes, const fs::path& base) {
  Loaded l;
  l.base = base;
  Bytes bin;
  if (auto glb = parse_glb(bytes)) {
    l.j = glb->json;
    bin = glb->bin;
  } else {
    l.j = json::parse(bytes.begin(), bytes.end());
  }
  l.buffers = resolve_buffers(l.j, bin, base);
  return l;
}

// An accessor by content: what it means, not where it lives.
json canon_accessor(const Loaded& l, int a, bool with_min_max) {
  const json& acc = l.j["accessors"].at(a);
  json c = {{"type", acc["type"]},
            {"componentType", acc["componentType"]},
            {"normalized", acc.value("normalized", false)},
            {"count", acc["count"]},
            {"data", fnv_hex(accessor_bytes(l.j, l.buffers, a))}};
  for (const char* key : {"name", "extras", "extensions"})
    if (acc.contains(key)) c[key] = acc[key];
  if (with_min_max) {
    for (const char* key : {"min", "max"})
      if (acc.contains(key)) c[key] = acc[key];
  }
  return c;
}

Bytes image_bytes(const Loaded& l, const json& img) {
  if (img.contains("bufferView")) return view_bytes(l.j, l.buffers, img["bufferView"]);
  std::string uri = img.at("uri");
  if (uri.rfind("data:", 0) == 0) return base64_decode(uri.substr(uri.find(',') + 1));
  std::ifstream in(l.base / uri, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

bool is_value(const json& v, const json& def) { return v == def; }

// Drops values equal to the spec's defaults (a writer may spell them out or leave them out).
void strip_defaults(json& obj, const std::vector<std::pair<std::string, json>>& defaults) {
  for (const auto& [key, def] : defaults)
    if (obj.contains(key) && is_value(obj[key], def)) obj.erase(key);
}

// Recursively removes nulls and empty objects / arrays.
void prune(json& v) {
  if (v.is_object()) {
    for (auto it = v.begin(); it != v.end();) {
      prune(*it);
      if (it->is_null() || ((it->is_object() || it->is_array()) && it->empty()))
        it = v.erase(it);
      else
        ++it;
    }
  } else if (v.is_array()) {
    for (auto& e : v) prune(e);
  }
}

void strip_texture_info(json& m) {
  for (auto& [key, val] : m.items()) {
    if (!val.is_object()) continue;
    if (val.contains("index"))
      strip_defaults(val, {{"texCoord", 0}, {"scale", 1.0}, {"strength", 1.0}});
    strip_texture_info(val);
  }
}

json canonical(const Loaded& l) {
  const json& j = l.j;
  json c = json::object();
  for (const char* key : {"scene", "scenes", "nodes", "materials", "textures", "samplers",
                          "cameras", "extensions", "extras"})
    if (j.contains(key)) c[key] = j[key];
  json asset = j.value("asset", json::object());
  asset.erase("generator");
  c["asset"] = asset;
  for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
    if (!j.contains(key)) continue;
    std::vector<std::string> names = j[key];
    std::sort(names.begin(), names.end());
    c[key] = names;
  }
  if (c.contains("nodes")) {
    for (auto& n : c["nodes"])
      strip_defaults(
          n, {{"translation", {0.0, 0.0, 0.0}},
              {"rotation", {0.0, 0.0, 0.0, 1.0}},
              {"scale", {1.0, 1.0, 1.0}},
              {"matrix",
               {1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0}}});
  }
  if (c.contains("materials")) {
    for (auto& m : c["materials"]) {
      strip_defaults(m, {{"emissiveFactor", {0.0, 0.0, 0.0}},
                         {"alphaMode", "OPAQUE"},
                         {"alphaCutoff", 0.5},
                         {"doubleSided", false}});
      if (m.contains("pbrMetallicRoughness"))
        strip_defaults(m["pbrMetallicRoughness"], {{"baseColorFactor", {1.0, 1.0, 1.0, 1.0}},
                                                   {"metallicFactor", 1.0},
                                                   {"roughnessFactor", 1.0}});
      strip_texture_info(m);
    }
  }
  if (c.contains("samplers"))
    for (auto& s : c["samplers"]) strip_defaults(s, {{"wrapS", 10497}, {"wrapT", 10497}});
  if (j.contains("meshes")) {
    json meshes = j["meshes"];
    for (auto& m : meshes) {
      for (auto& p : m["primitives"]) {
        strip_defaults(p, {{"mode", 4}});
        for (auto& [name, a] : p["attributes"].items()) a = canon_accessor(l, a, true);
        if (p.contains("indices")) p["indices"] = canon_accessor(l, p["indices"], true);
        if (p.contains("targets"))
          for (auto& t : p["targets"])
            for (auto& [name, a] : t.items()) a = canon_accessor(l, a, true);
      }
    }
    c["meshes"] = meshes;
  }
  if (j.contains("skins")) {
    json skins = j["skins"];
    for (auto& s : skins)
      if (s.contains("inverseBindMatrices"))
        s["inverseBindMatrices"] = canon_accessor(l, s["inverseBindMatrices"], true);
    c["skins"] = skins;
  }
  if (j.contains("images")) {
    json images = json::array();
    for (const auto& img : j["images"]) {
      json ci = {{"bytes", fnv_hex(image_bytes(l, img))}};
      for (const char* key : {"name", "extras", "extensions"})
        if (img.contains(key)) ci[key] = img[key];
      images.push_back(ci);
    }
    c["images"] = images;
  }
  if (j.contains("animations")) {
    json anims = json::array();
    for (const auto& a : j["animations"]) {
      json ca = json::object();
      for (const char* key : {"name", "extras", "extensions"})
        if (a.contains(key)) ca[key] = a[key];
      ca["channels"] = json::array();
      // The animation's time range (its duration never changes, whatever compression does).
      double first = 1e30, last = -1e30;
      for (const auto& ch : a["channels"]) {
        const json& acc =
            l.j["accessors"][a["samplers"].at(ch["sampler"].get<int>())["input"].get<int>()];
        if (acc.contains("min")) first = std::min(first, acc["min"][0].get<double>());
        if (acc.contains("max")) last = std::max(last, acc["max"][0].get<double>());
      }
      // (to 1e-4 s: some sources' min/max are rounded, and the loader repairs them)
      ca["range"] = {std::round(first * 1e4) / 1e4, std::round(last * 1e4) / 1e4};
      for (const auto& ch : a["channels"]) {
        const json& s = a["samplers"].at(ch["sampler"].get<int>());
        const bool rotation = ch["target"].value("path", "") == "rotation";
        json cs = {{"interpolation", s.value("interpolation", "LINEAR")}};
        // Rotation tracks are rewritten (normalized, sign-continuous, reduced, quantized) into
        // fresh accessors (DESIGN.md): their keys are compared numerically elsewhere.
        if (!rotation) {
          cs["input"] = canon_accessor(l, s["input"], false);
          cs["output"] = canon_accessor(l, s["output"], false);
        }
        json cc = {{"target", ch["target"]}, {"sampler", cs}};
        for (const char* key : {"extras", "extensions"})
          if (ch.contains(key)) cc[key] = ch[key];
        ca["channels"].push_back(cc);
      }
      anims.push_back(ca);
    }
    c["animations"] = anims;
  }
  prune(c);
  return c;
}

// The first differing path between two JSON values, for a readable failure.
std::string first_difference(const json& a, const json& b) {
  json patch = json::diff(a, b);
  if (patch.empty()) return "";
  std::string s = patch[0].dump();
  if (s.size() > 400) s = s.substr(0, 400) + "...";
  return s + " (" + std::to_string(patch.size()) + " differences)";
}

Bytes clean_to_glb(const Bytes& input, const std::string& name, const fs::path& base) {
  Document doc = load_from_memory(input, name, base);
  clean_document(doc, CleanOptions{});
  return write_glb_to_memory(doc);
}

class RoundTrip : public ::testing::TestWithParam<fs::path> {};

TEST_P(RoundTrip, EverythingOutsideRotationsIsPreserved) {
  const fs::path rig = GetParam();
  const Bytes input = read_bytes(rig);
  const Bytes once = clean_to_glb(input, rig.filename().string(), rig.parent_path());
  const json want = canonical(from_bytes(input, rig.parent_path()));
  const json got = canonical(from_bytes(once, rig.parent_path()));
  EXPECT_EQ(first_difference(want, got), "") << rig.filename();
}

TEST_P(RoundTrip, CleaningTwiceChangesNothing) {
  const fs::path rig = GetParam();
  const Bytes input = read_bytes(rig);
  const Bytes once = clean_to_glb(input, rig.filename().string(), rig.parent_path());
  const Bytes twice = clean_to_glb(once, "once.glb", rig.parent_path());
  EXPECT_EQ(first_difference(canonical(from_bytes(once, rig.parent_path())),
                             canonical(from_bytes(twice, rig.parent_path()))),
            "")
      << rig.filename();
  Document a = load_from_memory(once, "once.glb", rig.parent_path());
  Document b = load_from_memory(twice, "twice.glb", rig.parent_path());
  ASSERT_EQ(a.animations.size(), b.animations.size());
  std::size_t keys = 0;
  for (std::size_t i = 0; i < a.animations.size(); ++i) {
    const auto& ra = a.animations[i].rotations;
    const auto& rb = b.animations[i].rotations;
    ASSERT_EQ(ra.size(), rb.size()) << "animation " << i;
    for (std::size_t k = 0; k < ra.size(); ++k) {
      const RotationTrack& ta = ra[k].track;
      const RotationTrack& tb = rb[k].track;
      const std::string where = "animation " + std::to_string(i) + " rotation " + std::to_string(k);
      EXPECT_EQ(ra[k].node, rb[k].node) << where;
      EXPECT_EQ(ta.interpolation, tb.interpolation) << where;
      ASSERT_EQ(ta.times.size(), tb.times.size()) << where;
      ASSERT_EQ(ta.values.size(), tb.values.size()) << where;
      for (std::size_t t = 0; t < ta.times.size(); ++t)
        EXPECT_NEAR(ta.times[t], tb.times[t], 1e-6) << where << " key " << t;
      for (std::size_t v = 0; v < ta.values.size(); ++v) {
        for (int c = 0; c < 4; ++c)
          EXPECT_NEAR(ta.values[v][c], tb.values[v][c], 1e-6) << where << " key " << v;
        ++keys;
      }
      ASSERT_EQ(ta.in_tangents.size(), tb.in_tangents.size()) << where;
      for (std::size_t v = 0; v < ta.in_tangents.size(); ++v)
        for (int c = 0; c < 4; ++c) {
          EXPECT_NEAR(ta.in_tangents[v][c], tb.in_tangents[v][c], 1e-6) << where;
          EXPECT_NEAR(ta.out_tangents[v][c], tb.out_tangents[v][c], 1e-6) << where;
        }
    }
  }
  RecordProperty("rotation_keys", static_cast<int>(keys));
}

std::string rig_name(const ::testing::TestParamInfo<fs::path>& info) {
  return rig_param_name(info.param);
}

INSTANTIATE_TEST_SUITE_P(Rigs, RoundTrip, ::testing::ValuesIn(testdata_rigs()), rig_name);

}  // namespace
}  // namespace rotclean::test
