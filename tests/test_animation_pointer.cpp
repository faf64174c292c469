// KHR_animation_pointer: a channel whose pointer is /nodes/<i>/rotation animates node i's rotation
// exactly as path "rotation" does (the extension's README, "Node Rotation" example), so rotclean
// reads, cleans, compresses and measures it as one, and writes it back in pointer form; pointers
// to /nodes/<i>/translation and /scale feed forward kinematics; other pointers pass through.
// Judged against the same file spelled with plain node + path targets (which rotclean handles
// already), the Khronos validator, and RFC 6901 for the pointer syntax. three.js r171's
// GLTFLoader skips every channel without target.node, so it plays none of these tracks and
// cannot judge them (see README).
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "gltf_pointer.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "source_file.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

TEST(AnimationPointer, NodePointersFollowRfc6901AndTheObjectModel) {
  using detail::parse_node_pointer;
  auto node_of = [](const char* p) { return parse_node_pointer(p).value().node; };
  EXPECT_EQ(node_of("/nodes/3/rotation"), 3);
  EXPECT_EQ(node_of("/nodes/0/rotation"), 0);
  EXPECT_EQ(node_of("/nodes/120/rotation"), 120);
  EXPECT_EQ(parse_node_pointer("/nodes/3/rotation")->path, Path::Rotation);
  EXPECT_EQ(parse_node_pointer("/nodes/2/translation")->path, Path::Translation);
  EXPECT_EQ(parse_node_pointer("/nodes/2/scale")->path, Path::Scale);
  EXPECT_EQ(parse_node_pointer("/nodes/2/weights")->path, Path::Weights);
  // Not a node TRS: passed through.
  for (const char* p : {"/materials/0/pbrMetallicRoughness/baseColorFactor",
                        "/nodes/3/extensions/KHR_node_visibility/visible", "/nodes/3/weights/1",
                        "/nodes/3/rot~1ation", "/nodes~13/rotation", "/cameras/0/perspective/yfov",
                        "", "/nodes", "/nodes/3"})
    EXPECT_FALSE(parse_node_pointer(p).has_value()) << p;
  // Invalid pointers: leading zeros, signs and non-digits are no RFC 6901 array index; '~' must
  // be ~0 or ~1; a pointer starts with '/'; parts of a rotation are not animatable.
  for (const char* p :
       {"/nodes/03/rotation", "/nodes/00/rotation", "/nodes/-1/rotation", "/nodes/+1/rotation",
        "/nodes/x/rotation", "/nodes//rotation", "/nodes/3/rotation/0", "/nodes/3/rotation/",
        "/nodes/3/ro~2tation", "/nodes/3/rotation~", "nodes/3/rotation", "#/nodes/3/rotation"})
    EXPECT_THROW(parse_node_pointer(p), detail::PointerError) << p;
  EXPECT_EQ(detail::pointer_tokens("/a~1b/c~0d/~01"),
            (std::vector<std::string>{"a/b", "c~d", "~1"}));
}

json pointer_target(const std::string& pointer) {
  return {{"path", "pointer"}, {"extensions", {{"KHR_animation_pointer", {{"pointer", pointer}}}}}};
}

// A chain of 3 nodes: node 1's rotation with sign flips, node 2's rotation, node 0's scale (x10,
// which scales every child's object-space error), and a material colour animated by pointer
// (through a copy of node 2's rotation sampler). With `as_pointer`, node 1's rotation and node
// 0's scale are spelled as KHR_animation_pointer targets; otherwise as node + path.
Built pointer_rig(bool as_pointer) {
  Rig rig = chain(3);
  ChannelSpec r1;
  r1.node = 1;
  r1.times = {0, 0.25f, 0.5f, 0.75f, 1};
  std::vector<std::array<float, 4>> k;
  for (int i = 0; i < 5; ++i) {
    std::array<float, 4> q = rot_xyzw({0, 0, 1}, 20.0f * float(i));
    if (i % 2) q = {-q[0], -q[1], -q[2], -q[3]};  // the same rotation, the far hemisphere
    k.push_back(q);
  }
  r1.values = flat(k);
  ChannelSpec r2;
  r2.node = 2;
  r2.shared_input = 0;
  r2.values = flat({rot_xyzw({1, 0, 0}, 0), rot_xyzw({1, 0, 0}, 10), rot_xyzw({1, 0, 0}, 20),
                    rot_xyzw({1, 0, 0}, 30), rot_xyzw({1, 0, 0}, 40)});
  ChannelSpec s0;
  s0.node = 0;
  s0.path = "scale";
  s0.times = {0, 1};
  s0.values = flat3({{10, 10, 10}, {10, 10, 10}});
  rig.animations = {{"wave", {r1, r2, s0}}};
  Built b = build(rig);
  json& anim = b.json["animations"][0];
  if (as_pointer) {
    anim["channels"][0]["target"] = pointer_target("/nodes/1/rotation");
    anim["channels"][2]["target"] = pointer_target("/nodes/0/scale");
  }
  json sampler = anim["samplers"][anim["channels"][1]["sampler"].get<std::size_t>()];
  anim["samplers"].push_back(sampler);
  anim["channels"].push_back({{"sampler", anim["samplers"].size() - 1},
                              {"target", pointer_target("/materials/0/pbrMetallicRoughness/"
                                                        "baseColorFactor")}});
  b.json["materials"] = {{{"pbrMetallicRoughness", {{"baseColorFactor", {1, 1, 1, 1}}}}}};
  b.json["extensionsUsed"] = {"KHR_animation_pointer"};
  return b;
}

TEST(AnimationPointer, NodeRotationPointersAreRotationTracks) {
  TempDir dir;
  const Document doc = load(save(pointer_rig(true), dir / "p.glb"));
  ASSERT_EQ(doc.animations.size(), 1u);
  const Animation& a = doc.animations[0];
  ASSERT_EQ(a.rotations.size(), 2u);
  EXPECT_TRUE(a.rotations[0].pointer);
  EXPECT_EQ(a.rotations[0].node, 1);
  EXPECT_EQ(a.rotations[0].track.values.size(), 5u);
  EXPECT_FALSE(a.rotations[1].pointer);
  ASSERT_EQ(a.scales.size(), 1u);  // forward kinematics sees the pointer scale
  EXPECT_TRUE(a.scales[0].pointer);
  EXPECT_EQ(a.scales[0].node, 0);
  // Every node channel, either spelling, exposes its node and path (a check for two channels on
  // one property covers both); the material channel is not a node channel.
  ASSERT_EQ(a.channels.size(), 3u);
  EXPECT_EQ(a.channels[0].node, 1);
  EXPECT_EQ(a.channels[0].path, Path::Rotation);
  EXPECT_TRUE(a.channels[0].pointer);
  EXPECT_EQ(a.channels[2].path, Path::Scale);
  EXPECT_TRUE(a.channels[2].pointer);
}

json read_json(const fs::path& file) {
  std::ifstream in(file);
  return json::parse(in);
}

// Cleans `in` by the command line; returns the report.
json clean(const fs::path& in, const fs::path& out, std::string* table = nullptr) {
  const fs::path report = out.parent_path() / (out.stem().string() + ".json");
  const auto r = run_cli({"clean", in.string(), "-o", out.string(), "--report", report.string()});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  if (table) *table = r.out;
  return read_json(report);
}

TEST(AnimationPointer, CleanedMeasuredAndWrittenExactlyAsPathTracks) {
  TempDir dir;
  const Built pb = pointer_rig(true);
  const fs::path pin = save(pb, dir / "p.glb"), qin = save(pointer_rig(false), dir / "q.glb");
  std::string table;
  const json p = clean(pin, dir / "p_out.glb", &table), q = clean(qin, dir / "q_out.glb");
  // Same figures as the plain spelling: the sign flips fixed, the keys kept or dropped alike, the
  // error measured through the (pointer) x10 scale alike.
  EXPECT_EQ(p["totals"], q["totals"]);
  EXPECT_GE(p["totals"]["flips_fixed"].get<int>(), 2);
  const json& pc = p["animations"][0]["channels"];
  ASSERT_EQ(pc.size(), 2u);
  EXPECT_EQ(pc[0]["pointer"], true);
  EXPECT_EQ(pc[1]["pointer"], false);
  EXPECT_EQ(q["animations"][0]["channels"][0]["pointer"], false);
  EXPECT_NE(table.find("0 ptr"), std::string::npos) << table;
  EXPECT_NE(table.find("KHR_animation_pointer"), std::string::npos) << table;

  const Document po = load(dir / "p_out.glb"), qo = load(dir / "q_out.glb");
  ASSERT_EQ(po.animations[0].rotations.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const RotationTrack &a = po.animations[0].rotations[i].track,
                        &b = qo.animations[0].rotations[i].track;
    EXPECT_EQ(a.times, b.times) << i;
    EXPECT_TRUE(a.values == b.values) << i;
    for (std::size_t k = 1; k < a.values.size(); ++k)
      EXPECT_GE(glm::dot(a.values[k - 1], a.values[k]), 0.0f) << "continuous, key " << k;
  }
  EXPECT_TRUE(po.animations[0].rotations[0].pointer);
  // Written back in the same form; the material channel and its data untouched.
  const json& src = pb.json["animations"][0];
  const json& out = po.source->json["animations"][0];
  ASSERT_EQ(out["channels"].size(), 4u);
  for (std::size_t c = 0; c < 4; ++c)
    EXPECT_EQ(out["channels"][c]["target"], src["channels"][c]["target"]) << c;
  const Document pd = load(pin);
  const auto& om = out["samplers"][out["channels"][3]["sampler"].get<std::size_t>()];
  const auto& sm = src["samplers"][src["channels"][3]["sampler"].get<std::size_t>()];
  auto bytes = [](const Document& d, const json& sampler, const char* k) {
    return detail::gather(detail::describe_accessor(d.source->model, sampler[k].get<int>()));
  };
  for (const char* k : {"input", "output"}) EXPECT_EQ(bytes(po, om, k), bytes(pd, sm, k)) << k;
}

TEST(AnimationPointer, ValidatorAcceptsInputAndOutput) {
  TempDir dir;
  const fs::path in = save(pointer_rig(true), dir / "p.glb");
  clean(in, dir / "p_out.glb");
  clean(in, dir / "p_out.gltf");
  for (const fs::path& f : {in, dir / "p_out.glb", dir / "p_out.gltf"}) {
    const auto v = validate(f);
    EXPECT_EQ(v.errors, 0) << f << ": " << v.raw;
    EXPECT_EQ(v.warnings, 0) << f << ": " << v.raw;
    // The validator's own note on the extension: INCOMPLETE_EXTENSION_SUPPORT, an info.
    const json line = json::parse(v.raw.substr(0, v.raw.find('\n')), nullptr, false);
    EXPECT_GE(line.value("infos", 0), 1) << v.raw;
  }
}

TEST(AnimationPointer, InfoAndDiffCountThem) {
  TempDir dir;
  const fs::path in = save(pointer_rig(true), dir / "p.glb");
  clean(in, dir / "out.glb");
  const auto info = run_cli({"info", in.string(), "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const json j = json::parse(info.out);
  const json& paths = j["animations"][0]["paths"];
  EXPECT_EQ(paths["rotation"]["channels"], 2);
  EXPECT_EQ(paths["rotation"]["pointer_channels"], 1);
  EXPECT_EQ(paths["scale"]["pointer_channels"], 1);
  EXPECT_EQ(j["animations"][0]["channels"][0]["pointer"], true);
  EXPECT_EQ(j["animations"][0]["sign_flips"].get<int>(), 4);
  const auto text = run_cli({"info", in.string()});
  EXPECT_NE(text.out.find("2 channels (1 through KHR_animation_pointer)"), std::string::npos)
      << text.out;

  const fs::path dj = dir / "diff.json";
  const auto d =
      run_cli({"diff", in.string(), (dir / "out.glb").string(), "--json", dj.string(), "-q"});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  const json diff = read_json(dj);
  const json& ch = diff["animations"][0]["channels"];  // two files: one comparison
  ASSERT_EQ(ch.size(), 2u) << diff.dump();
  EXPECT_EQ(ch[0]["pointer"], true);
  EXPECT_EQ(ch[0]["node"], 1);
  EXPECT_LE(ch[0]["max_object_mm"].get<double>(), 0.1);
}

TEST(AnimationPointer, InvalidNodePointersAreErrorsNamingTheRule) {
  TempDir dir;
  struct Case {
    json target;
    std::string says;
  };
  json with_node = pointer_target("/nodes/1/rotation");
  with_node["node"] = 1;
  const std::vector<Case> cases = {
      {pointer_target("/nodes/01/rotation"), "leading zero"},
      {pointer_target("/nodes/7/rotation"), "node 7, which does not exist"},
      {pointer_target("/nodes/1/rotation/3"), "Object Model"},
      {pointer_target("/nodes/1/ro~tation"), "~0 and ~1"},
      {with_node, "must not also set 'node'"}};
  for (const Case& c : cases) {
    Built b = pointer_rig(false);
    b.json["animations"][0]["channels"][0]["target"] = c.target;
    const fs::path in = save(b, dir / "bad.glb");
    try {
      load(in);
      ADD_FAILURE() << c.target.dump() << " loaded";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("bad.glb: animation 0 channel 0"), std::string::npos) << what;
      EXPECT_NE(what.find(c.says), std::string::npos) << what;
    }
    const auto r = run_cli({"clean", in.string(), "-o", (dir / "out.glb").string()});
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out.glb"));
  }
}

}  // namespace
}  // namespace rotclean::test
