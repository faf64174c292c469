// EXT_meshopt_compression in the glTF io module. Written files: the Khronos validator finds no
// error, the extension's rules hold (checked here from its README, since the pinned validator does
// not know the extension), rotclean reads back exactly the keys the QUATERNION filter decodes to
// (meshopt_quat_roundtrip) with bit-exact times, and three.js (its own WebAssembly meshopt
// decoder) plays them like an uncompressed file holding the same keys. Read: a file gltfpack made
// (testdata/peers/Fox-meshopt, see its LICENSE.md) decodes to the source rig's keys within
// gltfpack's 12-bit quantization; its compressed mesh data travels through unchanged. Malformed
// extension data is an input error (exit 1) naming the file and the problem.
#include <gtest/gtest.h>

#include <cstring>
#include <glm/glm.hpp>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "gltf_meshopt.hpp"
#include "robust_proc.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"
#include "source_file.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr const char* kExt = "EXT_meshopt_compression";
constexpr int kBits = 12;

// ---- GLB plumbing (the test's own, so the checks do not trust the code under test) ----------

std::uint32_t get32(const std::vector<std::uint8_t>& b, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

struct Glb {
  json j;
  std::vector<std::uint8_t> bin;
};

Glb parse_glb(const std::vector<std::uint8_t>& b) {
  Glb g;
  const std::uint32_t json_len = get32(b, 12);
  g.j = json::parse(b.begin() + 20, b.begin() + 20 + json_len);
  const std::size_t bin_at = 20 + json_len;
  if (bin_at + 8 <= b.size()) {
    const std::uint32_t bin_len = get32(b, bin_at);
    g.bin.assign(b.begin() + long(bin_at + 8), b.begin() + long(bin_at + 8 + bin_len));
  }
  return g;
}

std::vector<std::uint8_t> pack_glb(const Glb& g) {
  std::string text = g.j.dump();
  while (text.size() % 4) text += ' ';
  std::vector<std::uint8_t> bin = g.bin;
  while (bin.size() % 4) bin.push_back(0);
  std::vector<std::uint8_t> out;
  auto put32 = [&](std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(std::uint8_t(v >> (8 * i)));
  };
  put32(0x46546C67);
  put32(2);
  put32(std::uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  put32(std::uint32_t(text.size()));
  put32(0x4E4F534A);
  out.insert(out.end(), text.begin(), text.end());
  if (!bin.empty()) {
    put32(std::uint32_t(bin.size()));
    put32(0x004E4942);
    out.insert(out.end(), bin.begin(), bin.end());
  }
  return out;
}

Glb read_glb(const fs::path& p) { return parse_glb(read_bytes(p)); }

// Every bufferView that animation samplers read (their accessors' views).
std::set<std::size_t> animation_views(const json& j) {
  std::set<std::size_t> views;
  for (const json& a : j.value("animations", json::array()))
    for (const json& s : a["samplers"])
      for (const char* k : {"input", "output"})
        views.insert(j["accessors"][s[k].get<std::size_t>()]["bufferView"].get<std::size_t>());
  return views;
}

// Bytes the animation data takes in the file: compressed length where compressed.
std::size_t animation_bytes(const json& j) {
  std::size_t n = 0;
  for (std::size_t v : animation_views(j)) {
    const json& view = j["bufferViews"][v];
    n += view.contains("extensions") ? view["extensions"][kExt]["byteLength"].get<std::size_t>()
                                     : view["byteLength"].get<std::size_t>();
  }
  return n;
}

bool lists(const json& j, const char* key, const char* ext) {
  if (!j.contains(key)) return false;
  for (const json& e : j[key])
    if (e == ext) return true;
  return false;
}

void use_filter(Document& doc, int bits) {
  for (Animation& a : doc.animations)
    for (RotationChannel& r : a.rotations) {
      r.encoding = Encoding::Int16;
      r.meshopt_bits = bits;
    }
}

fs::path peer_file() { return testdata("peers/Fox-meshopt/Fox.glb"); }

fs::path compare_script() {
  return fs::path(ROTCLEAN_VALIDATOR).parent_path().parent_path() / "threejs" / "compare.mjs";
}

json three_compare(const fs::path& a, const fs::path& b) {
  RunResult r = run({"node", compare_script().string(), a.string(), b.string(), "--rate", "240"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return json::parse(r.out, nullptr, false);
}

// ---- writing --------------------------------------------------------------------------------

class MeshoptWrite : public ::testing::TestWithParam<const char*> {};

// Structure by the extension's rules, validator, reload to the filtered keys, measured bytes.
TEST_P(MeshoptWrite, FilteredRotationsValidateAndReloadToTheDecodedKeys) {
  TempDir tmp;
  const Document src = load(testdata(GetParam()));
  Document doc = src;
  use_filter(doc, kBits);
  const fs::path out = tmp / "meshopt.glb";
  write(doc, out, WriteOptions{.meshopt = true});
  const ValidatorResult v = validate(out);
  EXPECT_EQ(v.errors, 0) << v.raw;

  const Glb g = read_glb(out);
  EXPECT_TRUE(lists(g.j, "extensionsUsed", kExt));
  EXPECT_TRUE(lists(g.j, "extensionsRequired", kExt));
  // Buffer 0 is the BIN chunk; the fallback has no data, is tagged, and holds every parent range.
  ASSERT_EQ(g.j["buffers"].size(), 2u);
  const json& fallback = g.j["buffers"][1];
  EXPECT_FALSE(fallback.contains("uri"));
  EXPECT_EQ(fallback["extensions"][kExt]["fallback"], true);
  for (const json& view : g.j["bufferViews"]) {
    if (!view.contains("extensions")) continue;
    const json& e = view["extensions"][kExt];
    EXPECT_EQ(view["buffer"], 1);
    EXPECT_EQ(e["buffer"], 0);
    EXPECT_EQ(e["mode"], "ATTRIBUTES");
    EXPECT_EQ(view["byteLength"].get<std::size_t>(),
              e["byteStride"].get<std::size_t>() * e["count"].get<std::size_t>());
    EXPECT_LE(view.value("byteOffset", 0u) + view["byteLength"].get<std::size_t>(),
              fallback["byteLength"].get<std::size_t>());
    EXPECT_LE(e.value("byteOffset", 0u) + e["byteLength"].get<std::size_t>(), g.bin.size());
    EXPECT_FALSE(view.contains("byteStride"));  // animation data: no vertex stride
  }
  // Every sampler is compressed: times NONE stride 4, rotations QUATERNION stride 8 SHORT norm.
  const Animation& a0 = src.animations[0];
  for (const json& anim : g.j["animations"])
    for (const json& ch : anim["channels"]) {
      const json& s = anim["samplers"][ch["sampler"].get<std::size_t>()];
      const json& in = g.j["accessors"][s["input"].get<std::size_t>()];
      const json& out_acc = g.j["accessors"][s["output"].get<std::size_t>()];
      const json& ein = g.j["bufferViews"][in["bufferView"].get<std::size_t>()]["extensions"][kExt];
      EXPECT_EQ(ein["byteStride"], 4);
      EXPECT_EQ(ein.value("filter", "NONE"), "NONE");
      const json& eout =
          g.j["bufferViews"][out_acc["bufferView"].get<std::size_t>()]["extensions"][kExt];
      if (ch["target"]["path"] == "rotation") {
        EXPECT_EQ(eout["byteStride"], 8);
        EXPECT_EQ(eout["filter"], "QUATERNION");
        EXPECT_EQ(out_acc["componentType"], 5122);
        EXPECT_EQ(out_acc["normalized"], true);
      } else {
        EXPECT_EQ(eout.value("filter", "NONE"), "NONE");
      }
    }
  (void)a0;

  // The stored shorts are exactly meshopt_quat_encode (the contract of meshopt_quat.hpp).
  {
    const json& anim = g.j["animations"][0];
    const RotationChannel& r = src.animations[0].rotations[0];
    const json* ch = nullptr;
    for (const json& c : anim["channels"])
      if (c["target"]["path"] == "rotation" && c["target"]["node"] == r.node) ch = &c;
    ASSERT_NE(ch, nullptr);
    const json& acc =
        g.j["accessors"]
           [anim["samplers"][(*ch)["sampler"].get<std::size_t>()]["output"].get<std::size_t>()];
    const json& view = g.j["bufferViews"][acc["bufferView"].get<std::size_t>()];
    detail::MeshoptView m;
    const json& e = view["extensions"][kExt];
    m.byte_offset = e.value("byteOffset", 0u);
    m.byte_length = e["byteLength"];
    m.byte_stride = 8;
    m.count = e["count"];
    m.filter = detail::MeshoptFilter::None;  // undo the codec only: the filtered shorts remain
    const auto raw = detail::meshopt_decode(
        m, std::span<const std::uint8_t>(g.bin.data() + m.byte_offset, m.byte_length));
    const auto expected = meshopt_quat_encode(r.track.values, kBits);
    const std::size_t at = acc.value("byteOffset", 0u);
    ASSERT_EQ(acc["count"].get<std::size_t>() * 8, expected.size() * 2);
    ASSERT_LE(at + expected.size() * 2, raw.size());
    EXPECT_EQ(0, std::memcmp(raw.data() + at, expected.data(), expected.size() * 2));
  }

  const Document back = load(out);
  ASSERT_EQ(back.animations.size(), src.animations.size());
  for (std::size_t a = 0; a < src.animations.size(); ++a) {
    const auto& rs = src.animations[a].rotations;
    const auto& rb = back.animations[a].rotations;
    ASSERT_EQ(rs.size(), rb.size());
    for (std::size_t i = 0; i < rs.size(); ++i) {
      EXPECT_EQ(rb[i].node, rs[i].node);
      EXPECT_EQ(rb[i].track.times, rs[i].track.times);  // bit-exact
      const auto expect = meshopt_quat_roundtrip(rs[i].track.values, kBits);
      ASSERT_EQ(rb[i].track.values.size(), expect.size());
      for (std::size_t k = 0; k < expect.size(); ++k)
        EXPECT_TRUE(rb[i].track.values[k] == expect[k])
            << "animation " << a << " track " << i << " key " << k;
    }
    const auto& ts = src.animations[a].translations;
    const auto& tb = back.animations[a].translations;
    ASSERT_EQ(ts.size(), tb.size());
    for (std::size_t i = 0; i < ts.size(); ++i) {
      EXPECT_EQ(tb[i].track.times, ts[i].track.times);
      EXPECT_TRUE(tb[i].track.values == ts[i].track.values);
    }
  }

  // The same keys uncompressed (plain Int16 of the filter's decoded keys, the pipeline's other
  // choice) for the size comparison; and a .gltf with meshopt validates too.
  Document plain = src;
  for (Animation& a : plain.animations)
    for (RotationChannel& r : a.rotations) r.encoding = Encoding::Int16;
  const fs::path plain_out = tmp / "plain.glb";
  write(plain, plain_out);
  const std::size_t plain_bytes = animation_bytes(read_glb(plain_out).j);
  const std::size_t meshopt_bytes = animation_bytes(g.j);
  std::cout << "[ measured ] " << GetParam() << ": animation data " << plain_bytes
            << " bytes as Int16, " << meshopt_bytes << " bytes with EXT_meshopt_compression ("
            << double(meshopt_bytes) / double(plain_bytes) << "x)\n";
  RecordProperty("animation_bytes_int16", int(plain_bytes));
  RecordProperty("animation_bytes_meshopt", int(meshopt_bytes));
  EXPECT_LT(meshopt_bytes, plain_bytes / 2);

  const fs::path text_out = tmp / "meshopt.gltf";
  write(doc, text_out, WriteOptions{.meshopt = true});
  const ValidatorResult vt = validate(text_out);
  EXPECT_EQ(vt.errors, 0) << vt.raw;
  const Document back_text = load(text_out);
  EXPECT_TRUE(back_text.animations[0].rotations[0].track.values ==
              back.animations[0].rotations[0].track.values);
}

// three.js, with its own decoder, plays the compressed file like a float file of the same keys.
TEST_P(MeshoptWrite, ThreeJsPlaysItLikeTheUncompressedKeys) {
  TempDir tmp;
  const Document src = load(testdata(GetParam()));
  Document filtered = src;
  use_filter(filtered, kBits);
  Document same_keys = src;
  for (Animation& a : same_keys.animations)
    for (RotationChannel& r : a.rotations) {
      r.track.values = meshopt_quat_roundtrip(r.track.values, kBits);
      r.encoding = Encoding::Float;
    }
  write(filtered, tmp / "meshopt.glb", WriteOptions{.meshopt = true});
  write(same_keys, tmp / "float.glb");
  const json three = three_compare(tmp / "float.glb", tmp / "meshopt.glb");
  EXPECT_LT(three.value("max_angle_deg", 1.0), 1e-3) << three.dump();
  EXPECT_LT(three.value("max_object_mm", 1.0), 1e-3) << three.dump();
  // And against the source, the filter's own error (bounded by meshopt_quat_error_bound).
  const json vs_source = three_compare(testdata(GetParam()), tmp / "meshopt.glb");
  EXPECT_GT(vs_source.value("max_angle_deg", 0.0), 0.0);
  EXPECT_LT(vs_source.value("max_angle_deg", 1.0),
            glm::degrees(meshopt_quat_error_bound(kBits)) * 1.01);
}

INSTANTIATE_TEST_SUITE_P(Rigs, MeshoptWrite,
                         ::testing::Values("CesiumMan/CesiumMan.glb", "Fox/Fox.glb"));

// Float, Int16 without bits and Int8 rotations: filter NONE with strides 16, 8, 4; bits without
// WriteOptions::meshopt: plain shorts of the values, and no extension in the file at all.
TEST(MeshoptWriteEncodings, OtherEncodingsUseNoFilterAndBitsAloneWritePlainShorts) {
  TempDir tmp;
  const Document src = load(testdata("Fox/Fox.glb"));
  Document doc = src;
  auto& rots = doc.animations[0].rotations;
  ASSERT_GE(rots.size(), 3u);
  rots[0].encoding = Encoding::Float;
  rots[1].encoding = Encoding::Int16;
  rots[2].encoding = Encoding::Int8;
  const fs::path out = tmp / "mixed.glb";
  write(doc, out, WriteOptions{.meshopt = true});
  EXPECT_EQ(validate(out).errors, 0);
  const Glb g = read_glb(out);
  const json& anim = g.j["animations"][0];
  std::map<int, const json*> ext_by_node;
  for (const json& ch : anim["channels"])
    if (ch["target"]["path"] == "rotation") {
      const json& acc =
          g.j["accessors"]
             [anim["samplers"][ch["sampler"].get<std::size_t>()]["output"].get<std::size_t>()];
      ext_by_node[ch["target"]["node"]] =
          &g.j["bufferViews"][acc["bufferView"].get<std::size_t>()]["extensions"][kExt];
    }
  const int strides[] = {16, 8, 4};
  for (int i = 0; i < 3; ++i) {
    const json& e = *ext_by_node.at(rots[std::size_t(i)].node);
    EXPECT_EQ(e["byteStride"], strides[i]);
    EXPECT_EQ(e.value("filter", "NONE"), "NONE");
  }
  const Document back = load(out);
  auto snorm16 = [](float v) { return std::max(float(std::lround(v * 32767.0)) / 32767.0f, -1.f); };
  auto snorm8 = [](float v) { return std::max(float(std::lround(v * 127.0)) / 127.0f, -1.f); };
  const auto& b = back.animations[0].rotations;
  const auto& s = src.animations[0].rotations;
  for (std::size_t k = 0; k < s[0].track.values.size(); ++k) {
    EXPECT_TRUE(b[0].track.values[k] == s[0].track.values[k]);
    for (int c = 0; c < 4; ++c) {
      EXPECT_EQ(b[1].track.values[k][c], snorm16(s[1].track.values[k][c]));
      EXPECT_EQ(b[2].track.values[k][c], snorm8(s[2].track.values[k][c]));
    }
  }

  Document bits_only = src;
  use_filter(bits_only, kBits);
  const fs::path plain = tmp / "bits_only.glb";
  write(bits_only, plain);
  const std::vector<std::uint8_t> bytes = read_bytes(plain);
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()).find(kExt), std::string::npos);
  const Document plain_back = load(plain);
  const auto& pb = plain_back.animations[1].rotations[3].track.values;
  const auto& ps = src.animations[1].rotations[3].track.values;
  for (std::size_t k = 0; k < ps.size(); ++k)
    for (int c = 0; c < 4; ++c) EXPECT_EQ(pb[k][c], snorm16(ps[k][c]));
}

// A compressed file rewritten without the option: nothing compressed remains, so the extension
// and its fallback buffer go.
TEST(MeshoptWriteEncodings, NothingCompressedLeftDropsTheExtension) {
  TempDir tmp;
  Document doc = load(testdata("Fox/Fox.glb"));
  use_filter(doc, kBits);
  write(doc, tmp / "meshopt.glb", WriteOptions{.meshopt = true});
  const Document back = load(tmp / "meshopt.glb");
  write(back, tmp / "plain.glb");
  const std::vector<std::uint8_t> bytes = read_bytes(tmp / "plain.glb");
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()).find(kExt), std::string::npos);
  EXPECT_EQ(read_glb(tmp / "plain.glb").j["buffers"].size(), 1u);
  EXPECT_EQ(validate(tmp / "plain.glb").errors, 0);
  const Document again = load(tmp / "plain.glb");
  EXPECT_TRUE(again.animations[2].rotations[5].track.values ==
              back.animations[2].rotations[5].track.values);
}

// A view meshopt would not make smaller (a stream pays a header and a tail) is written plain, as
// the bytes a player reads after decoding: RiggedSimple's few rotation keys come out plain, with
// the very keys the filter would have decoded to (cut to two keys each here), while its 100-key
// translation stays compressed; every compressed view is smaller than its data.
TEST(MeshoptWriteEncodings, ViewsTheStreamWouldNotShrinkAreStoredPlain) {
  TempDir tmp;
  Document doc = load(testdata("RiggedSimple/RiggedSimple.glb"));
  use_filter(doc, kBits);
  for (RotationChannel& r : doc.animations[0].rotations) {  // two keys: 16 bytes of shorts
    r.track.times.resize(2);
    r.track.values.resize(2);
  }
  write(doc, tmp / "small.glb", WriteOptions{.meshopt = true});
  const json j = read_glb(tmp / "small.glb").j;
  std::size_t compressed = 0, quaternion = 0;
  for (const json& v : j["bufferViews"]) {
    if (!v.contains("extensions")) continue;
    const json& e = v["extensions"][kExt];
    EXPECT_LT(e["byteLength"].get<std::size_t>(), v["byteLength"].get<std::size_t>()) << v;
    ++compressed;
    if (e.value("filter", std::string()) == "QUATERNION") ++quaternion;
  }
  EXPECT_GE(compressed, 1u);  // the translation
  EXPECT_EQ(quaternion, 0u);  // the rotations: a handful of keys each
  EXPECT_EQ(validate(tmp / "small.glb").errors, 0);
  const Document back = load(tmp / "small.glb");
  for (std::size_t r = 0; r < doc.animations[0].rotations.size(); ++r) {
    const RotationTrack& t = doc.animations[0].rotations[r].track;
    EXPECT_TRUE(back.animations[0].rotations[r].track.values ==
                meshopt_quat_roundtrip(t.values, kBits))
        << "rotation " << r;
  }
  // And the filter's decode step alone is what the player reads.
  const std::vector<glm::quat> keys = doc.animations[0].rotations[0].track.values;
  const std::vector<std::int16_t> filtered = meshopt_quat_encode(keys, kBits);
  std::vector<std::uint8_t> raw(filtered.size() * 2);
  std::memcpy(raw.data(), filtered.data(), raw.size());
  const std::vector<std::uint8_t> plain =
      detail::meshopt_unfiltered(raw, 8, detail::MeshoptFilter::Quaternion);
  std::vector<std::int16_t> shorts(plain.size() / 2);
  std::memcpy(shorts.data(), plain.data(), plain.size());
  const std::vector<glm::quat> decoded = meshopt_quat_decode(filtered);
  for (std::size_t k = 0; k < keys.size(); ++k)
    EXPECT_EQ(std::max(shorts[4 * k + 3] / 32767.0f, -1.0f), decoded[k].w) << k;
}

// ---- reading a peer's file --------------------------------------------------------------------

const Node* by_name(const Document& d, const std::string& name) {
  for (const Node& n : d.nodes)
    if (n.name == name) return &n;
  return nullptr;
}

// gltfpack 1.3 -cc -af 0 -ac of Fox: same key times, rotations through the QUATERNION filter at
// gltfpack's default 12 bits. Its nodes and channels are reordered: match by names.
TEST(MeshoptRead, PeerFileDecodesToTheSourceKeysWithinItsQuantization) {
  const Document peer = load(peer_file());
  const Document src = load(testdata("Fox/Fox.glb"));
  ASSERT_EQ(peer.animations.size(), src.animations.size());
  const double bound = glm::degrees(meshopt_quat_error_bound(kBits));
  std::size_t checked = 0;
  double worst = 0.0;
  for (std::size_t a = 0; a < src.animations.size(); ++a) {
    ASSERT_EQ(peer.animations[a].name, src.animations[a].name);
    std::map<std::string, const RotationChannel*> peer_tracks;
    for (const RotationChannel& r : peer.animations[a].rotations)
      peer_tracks[peer.nodes[std::size_t(r.node)].name] = &r;
    for (const RotationChannel& r : src.animations[a].rotations) {
      const std::string& name = src.nodes[std::size_t(r.node)].name;
      ASSERT_TRUE(peer_tracks.count(name)) << name;
      const RotationChannel& p = *peer_tracks[name];
      // gltfpack collapses a constant track to one key (then it holds for every source key).
      const bool collapsed = p.track.times.size() == 1;
      if (!collapsed) {
        ASSERT_EQ(p.track.times.size(), r.track.times.size()) << name;
      }
      for (std::size_t k = 0; k < r.track.times.size(); ++k) {
        const std::size_t pk = collapsed ? 0 : k;
        if (!collapsed) {
          EXPECT_NEAR(p.track.times[k], r.track.times[k], 1e-6) << name;
        }
        const double err = angle_deg(p.track.values[pk], glm::normalize(r.track.values[k]));
        worst = std::max(worst, err);
        EXPECT_LE(err, bound) << name << " key " << k;
        ++checked;
      }
      EXPECT_EQ(p.encoding, Encoding::Int16);
      EXPECT_EQ(p.meshopt_bits, 0);  // unknown on read; written plain unless the pipeline sets it
    }
  }
  EXPECT_GT(checked, 2000u);
  EXPECT_GT(worst, 0.0);  // really quantized (so the file really went through the filter)
  EXPECT_NE(by_name(peer, "b_Root_00"), nullptr);
}

// Rewritten without --meshopt: rotations uncompressed (the same shorts), the compressed mesh
// copied through with its extension still required; three.js plays both the same.
TEST(MeshoptRead, PeerFileRewritesWithItsMeshStillCompressed) {
  TempDir tmp;
  const Document peer = load(peer_file());
  const fs::path out = tmp / "rewritten.glb";
  write(peer, out);
  const ValidatorResult v = validate(out);
  EXPECT_EQ(v.errors, 0) << v.raw;
  const Glb in = read_glb(peer_file());
  const Glb g = read_glb(out);
  EXPECT_TRUE(lists(g.j, "extensionsRequired", kExt));
  EXPECT_TRUE(lists(g.j, "extensionsUsed", kExt));
  const std::set<std::size_t> anim = animation_views(g.j);
  std::size_t compressed_mesh = 0, source_mesh = 0;
  for (std::size_t i = 0; i < g.j["bufferViews"].size(); ++i) {
    const bool c = g.j["bufferViews"][i].contains("extensions");
    if (anim.count(i))
      EXPECT_FALSE(c) << "animation bufferView " << i << " is still compressed";
    else
      compressed_mesh += c;
  }
  const std::set<std::size_t> in_anim = animation_views(in.j);
  for (std::size_t i = 0; i < in.j["bufferViews"].size(); ++i)
    source_mesh += !in_anim.count(i) && in.j["bufferViews"][i].contains("extensions");
  EXPECT_EQ(compressed_mesh, source_mesh);
  EXPECT_GT(compressed_mesh, 0u);
  const Document back = load(out);
  for (std::size_t a = 0; a < peer.animations.size(); ++a)
    for (std::size_t i = 0; i < peer.animations[a].rotations.size(); ++i)
      EXPECT_TRUE(back.animations[a].rotations[i].track.values ==
                  peer.animations[a].rotations[i].track.values);
  const json three = three_compare(peer_file(), out);
  EXPECT_LT(three.value("max_angle_deg", 1.0), 1e-4) << three.dump();

  // And with the option: the peer's mesh still compressed, rotations filtered again.
  Document again = peer;
  use_filter(again, kBits);
  write(again, tmp / "again.glb", WriteOptions{.meshopt = true});
  EXPECT_EQ(validate(tmp / "again.glb").errors, 0);
  const Glb ga = read_glb(tmp / "again.glb");
  for (std::size_t i : animation_views(ga.j))
    EXPECT_TRUE(ga.j["bufferViews"][i].contains("extensions"));
  const json three_again = three_compare(peer_file(), tmp / "again.glb");
  EXPECT_LT(three_again.value("max_angle_deg", 1.0),
            glm::degrees(meshopt_quat_error_bound(kBits)) * 1.01);
}

// An extension the writer does not know keeps every old accessor, view and buffer in place
// ("safe mode"): the peer's compressed views and fallback stay valid beside the new data.
TEST(MeshoptRead, PeerFileWithAnUnknownExtensionWritesInSafeMode) {
  TempDir tmp;
  Glb g = read_glb(peer_file());
  g.j["extensionsUsed"].push_back("EXT_rotclean_test_unknown");
  write_bytes(tmp / "unknown.glb", pack_glb(g));
  const Document peer = load(tmp / "unknown.glb");
  for (bool meshopt : {false, true}) {
    Document doc = peer;
    if (meshopt) use_filter(doc, kBits);
    const fs::path out = tmp / (meshopt ? "safe_meshopt.glb" : "safe.glb");
    write(doc, out, WriteOptions{.meshopt = meshopt});
    const ValidatorResult v = validate(out);
    EXPECT_EQ(v.errors, 0) << v.raw;
    const Glb w = read_glb(out);
    EXPECT_TRUE(lists(w.j, "extensionsRequired", kExt));
    EXPECT_EQ(w.j["buffers"].size(), meshopt ? 3u : 2u);  // BIN, the peer's fallback, ours
    for (const json& b : w.j["buffers"]) {
      if (b.contains("extensions")) {
        EXPECT_FALSE(b.contains("uri"));
      }
    }
    const Document back = load(out);
    const auto& got = back.animations[1].rotations[4].track.values;
    const auto& want = peer.animations[1].rotations[4].track.values;
    const auto expect = meshopt ? meshopt_quat_roundtrip(want, kBits) : want;
    EXPECT_TRUE(got == expect);
  }
}

// ---- malformed extension data ------------------------------------------------------------------

struct Bad {
  const char* name;
  const char* problem;  // a word the message must contain
  void (*edit)(Glb&, std::size_t rotation_view, std::size_t time_view);
};

const Bad kBad[] = {
    {"truncated", "EXT_meshopt_compression",
     [](Glb& g, std::size_t v, std::size_t) {
       json& e = g.j["bufferViews"][v]["extensions"][kExt];
       e["byteLength"] = e["byteLength"].get<std::size_t>() - 7;
     }},
    {"bad_header", "decode",
     [](Glb& g, std::size_t v, std::size_t) {
       const json& e = g.j["bufferViews"][v]["extensions"][kExt];
       g.bin[e.value("byteOffset", 0u)] = 0x00;  // the stream's version byte
     }},
    {"count_mismatch", "byteLength",
     [](Glb& g, std::size_t v, std::size_t) {
       json& e = g.j["bufferViews"][v]["extensions"][kExt];
       e["count"] = e["count"].get<std::size_t>() + 1;
     }},
    {"count_overflow", "overflow",
     [](Glb& g, std::size_t v, std::size_t) {
       g.j["bufferViews"][v]["extensions"][kExt]["count"] = 1ull << 61;
     }},
    {"huge_count", "cannot come from",
     [](Glb& g, std::size_t v, std::size_t) {
       // Consistent JSON (parent and fallback grown) claiming 2 GB from a few hundred bytes:
       // must be refused before anything is allocated.
       const std::size_t n = std::size_t(1) << 28;
       g.j["bufferViews"][v]["extensions"][kExt]["count"] = n;
       g.j["bufferViews"][v]["byteLength"] = n * 8;
       g.j["bufferViews"][v]["byteOffset"] = 0;
       g.j["buffers"][1]["byteLength"] = n * 8;
     }},
    {"offset_outside", "outside",
     [](Glb& g, std::size_t v, std::size_t) {
       g.j["bufferViews"][v]["extensions"][kExt]["byteOffset"] = g.bin.size();
     }},
    {"from_fallback", "fallback",
     [](Glb& g, std::size_t v, std::size_t) {
       g.j["bufferViews"][v]["extensions"][kExt]["buffer"] = 1;
     }},
    {"quaternion_stride", "QUATERNION",
     [](Glb& g, std::size_t, std::size_t t) {
       g.j["bufferViews"][t]["extensions"][kExt]["filter"] = "QUATERNION";
     }},
    {"unknown_mode", "mode",
     [](Glb& g, std::size_t v, std::size_t) {
       g.j["bufferViews"][v]["extensions"][kExt]["mode"] = "DELTAS";
     }},
    {"no_count", "count",
     [](Glb& g, std::size_t v, std::size_t) {
       g.j["bufferViews"][v]["extensions"][kExt].erase("count");
     }},
};

class MeshoptMalformed : public ::testing::TestWithParam<Bad> {};

TEST_P(MeshoptMalformed, IsAnInputErrorNamingTheProblem) {
  TempDir tmp;
  Glb g = read_glb(peer_file());
  // The first rotation output's view and its time input's view.
  const json& anim = g.j["animations"][0];
  std::size_t rot_view = 0, time_view = 0;
  for (const json& ch : anim["channels"])
    if (ch["target"]["path"] == "rotation") {
      const json& s = anim["samplers"][ch["sampler"].get<std::size_t>()];
      rot_view = g.j["accessors"][s["output"].get<std::size_t>()]["bufferView"];
      time_view = g.j["accessors"][s["input"].get<std::size_t>()]["bufferView"];
      break;
    }
  ASSERT_EQ(g.j["bufferViews"][rot_view]["extensions"][kExt]["filter"], "QUATERNION");
  GetParam().edit(g, rot_view, time_view);
  const fs::path bad = tmp / "bad.glb";
  const std::vector<std::uint8_t> bytes = pack_glb(g);
  write_bytes(bad, bytes);
  const ChildResult r = run_child({cli_path().string(), "info", bad.string()});
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  // Memory bounded by the file, however large the decoded size it claims (the malformed suite's
  // allowance).
  EXPECT_LE(r.max_rss_kb, rss_budget_kb(bytes.size()));
  EXPECT_NE(r.err.find("bad.glb"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(GetParam().problem), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bufferView"), std::string::npos) << r.err;
}

INSTANTIATE_TEST_SUITE_P(Cases, MeshoptMalformed, ::testing::ValuesIn(kBad),
                         [](const auto& info) { return std::string(info.param.name); });

// KHR_meshopt_compression (newer bitstreams than libmeshoptimizer 0.18 decodes) is refused by
// name instead of reading its data-less fallback buffer as if it held the keys.
TEST(MeshoptMalformedControl, KhrMeshoptIsRefusedByName) {
  TempDir tmp;
  Glb g = read_glb(peer_file());
  std::string text = g.j.dump();
  for (std::size_t at; (at = text.find(kExt)) != std::string::npos;)
    text.replace(at, std::strlen(kExt), "KHR_meshopt_compression");
  g.j = json::parse(text);
  write_bytes(tmp / "khr.glb", pack_glb(g));
  const RunResult r = run_cli({"info", (tmp / "khr.glb").string()});
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("khr.glb"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("KHR_meshopt_compression"), std::string::npos) << r.err;
}

// The unmodified peer file through the same path loads (so the cases above fail for their edit).
TEST(MeshoptMalformedControl, UnmodifiedRepackLoads) {
  TempDir tmp;
  write_bytes(tmp / "good.glb", pack_glb(read_glb(peer_file())));
  const RunResult r = run_cli({"info", (tmp / "good.glb").string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// `clean --meshopt` never writes a larger file than `clean` without it: on a small rig the
// extension's JSON and stream headers outweigh what the streams save (written plain from the
// same keys: what was measured is stored), and keys chosen for the filter can total more than a
// plain clean's (RecursiveSkeletons), whose keys then go into the extension's unfiltered
// streams where that is smaller still; either way the smallest file is written, with a warning.
// Where the filter pays (CesiumMan) it is kept. Judged by the file sizes and the validator.
TEST(MeshoptClean, NeverLargerThanAPlainClean) {
  TempDir tmp;
  for (const char* rig : {"SimpleSkin/SimpleSkin.gltf", "AnimatedMorphCube/AnimatedMorphCube.glb",
                          "RecursiveSkeletons/RecursiveSkeletons.glb", "CesiumMan/CesiumMan.glb",
                          "Fox/Fox.glb", "RiggedFigure/RiggedFigure.glb"}) {
    const fs::path plain = tmp / "plain.glb", packed = tmp / "packed.glb";
    ASSERT_EQ(run_cli({"clean", testdata(rig).string(), "-o", plain.string(), "-q"}).exit_code, 0);
    const RunResult r =
        run_cli({"clean", testdata(rig).string(), "-o", packed.string(), "--meshopt"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_LE(fs::file_size(packed), fs::file_size(plain)) << rig;
    const std::vector<std::uint8_t> bytes = read_bytes(packed);
    const bool has_ext = std::string(bytes.begin(), bytes.end()).find(kExt) != std::string::npos;
    if (!has_ext) {
      EXPECT_NE(r.err.find("--meshopt: "), std::string::npos) << rig << ": " << r.err;
    }
    if (std::string(rig) == "CesiumMan/CesiumMan.glb") {
      EXPECT_TRUE(has_ext);
      EXPECT_LT(fs::file_size(packed), fs::file_size(plain));
    }
    if (std::string(rig) == "SimpleSkin/SimpleSkin.gltf") {
      EXPECT_FALSE(has_ext);
    }
    if (std::string(rig) == "RecursiveSkeletons/RecursiveSkeletons.glb") {
      // The plain clean's keys, laid out as for the extension (fewer views): smaller than the
      // plain clean's own file.
      EXPECT_LT(fs::file_size(packed), fs::file_size(plain));
      EXPECT_NE(r.err.find("without the QUATERNION filter"), std::string::npos) << r.err;
    }
    EXPECT_EQ(validate(packed).errors, 0) << rig;
  }
}

// A reader that counts rotation bytes by compressed views (tools/peers/rotation_data.mjs) charges
// each view whole: rotation data and other animation data never share one. BrainStem and a
// generated clip have translations beside their rotations, on the rotations' times and on their
// own; a budget that collapses the generated clip's rotations to one key each leaves them a
// 1-key time input beside the translation's 241 keys.
TEST(MeshoptClean, RotationDataHasCompressedViewsOfItsOwn) {
  TempDir tmp;
  const fs::path clip = tmp / "g.glb";
  ASSERT_EQ(run({(cli_path().parent_path() / "rotclean_gen").string(), "--joints", "8", "--seconds",
                 "2", "-o", clip.string()})
                .exit_code,
            0);
  const fs::path brainstem =
      testdata("").parent_path().parent_path() / "../shared/rigs/BrainStem/BrainStem.glb";
  std::vector<std::pair<fs::path, std::string>> cases = {
      {clip, "0.1"}, {clip, "5000"}, {testdata("CesiumMan/CesiumMan.glb"), "0.1"}};
  if (fs::exists(brainstem)) cases.emplace_back(brainstem, "300");
  for (const auto& [in, budget] : cases) {
    SCOPED_TRACE(in.string() + " at " + budget + " mm");
    const fs::path out = tmp / "packed.glb";
    const RunResult r = run_cli(
        {"clean", in.string(), "-o", out.string(), "--meshopt", "--max-error-mm", budget, "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const json j = load(out).source->json;
    std::set<int> rotation, other;
    for (const json& anim : j.value("animations", json::array()))
      for (const json& ch : anim["channels"]) {
        const json& s = anim["samplers"][ch["sampler"].get<std::size_t>()];
        const bool rot = ch["target"].value("path", "") == "rotation";
        for (const char* k : {"input", "output"}) (rot ? rotation : other).insert(s[k].get<int>());
      }
    std::map<int, std::set<bool>> kinds;  // compressed view -> holds rotation data, other data
    bool compressed = false;
    for (std::size_t a = 0; a < j["accessors"].size(); ++a) {
      const json& acc = j["accessors"][a];
      if (!acc.contains("bufferView")) continue;
      const int v = acc["bufferView"].get<int>();
      if (!j["bufferViews"][std::size_t(v)].contains("extensions")) continue;
      compressed = true;
      if (rotation.count(int(a)))
        kinds[v].insert(true);
      else if (other.count(int(a)))
        kinds[v].insert(false);
    }
    EXPECT_TRUE(compressed || r.err.find("--meshopt: ") != std::string::npos);
    for (const auto& [view, k] : kinds) EXPECT_EQ(k.size(), 1u) << "bufferView " << view;
  }
}

}  // namespace
}  // namespace rotclean::test
