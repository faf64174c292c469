// glTF 2.0 MUST rules that rotclean relies on (docs/robustness.md, "Spec rules"), one test per
// rule: a file that breaks it, built from a valid one, is refused with an InputError naming the
// file, the object and the rule (or repaired, for the rules on the documented repair list).
// The valid starting file passes the Khronos validator (GltfBuilder's promise), so each break is
// the only thing wrong.
#include <gtest/gtest.h>

#include <cstring>

#include "gltf_builder.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

using namespace rotclean::test;
using nlohmann::json;

const std::vector<float> kTimes = {0.0f, 0.5f, 1.0f, 1.25f};

// A 3-node chain whose node 1 has a 4-key LINEAR rotation channel and node 2 a translation.
Built good() {
  Rig rig = chain(3);
  ChannelSpec r;
  r.node = 1;
  r.times = kTimes;
  r.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90), rot_xyzw({1, 1, 0}, 170),
                   rot_xyzw({0, 1, 0}, -45)});
  ChannelSpec t;
  t.node = 2;
  t.path = "translation";
  t.times = kTimes;
  t.values = flat3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  rig.animations = {{"anim", {r, t}}};
  return build(rig);
}

// Refused, as .glb and as .gltf, with a message starting with the file and containing `what`.
void expect_refused(const Built& b, const std::string& what) {
  for (bool glb : {true, false}) {
    const std::string name = glb ? "bad.glb" : "bad.gltf";
    std::vector<std::uint8_t> bytes;
    if (glb) {
      bytes = to_glb(b);
    } else {
      TempDir dir;
      bytes = read_bytes(save(b, dir / "bad.gltf", true));
    }
    try {
      Document doc = load_from_memory(bytes, name, ".");
      clean_document(doc, CleanOptions{});
      ADD_FAILURE() << name << ": accepted; expected a refusal about: " << what;
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_EQ(m.rfind(name + ": ", 0), 0u) << m;
      EXPECT_NE(m.find(what), std::string::npos) << name << ": " << m << "\nexpected: " << what;
    }
  }
}

TEST(SpecRules, TheStartingFileIsValidAndLoads) {
  TempDir dir;
  const auto file = save(good(), dir / "good.glb");
  EXPECT_EQ(validate(file).errors, 0);
  EXPECT_NO_THROW(load(file));
}

TEST(SpecRules, AccessorOffsetMustBeAMultipleOfTheComponentSize) {
  Built b = good();
  // Rotation output (accessor 1): 2 bytes into its view, the view 2 bytes longer.
  const int view = b.json["accessors"][1]["bufferView"];
  b.json["accessors"][1]["byteOffset"] = 2;
  b.json["bufferViews"][view]["byteLength"] =
      b.json["bufferViews"][view]["byteLength"].get<int>() + 2;
  expect_refused(b, "accessor 1: accessor byteOffset 2 plus bufferView " + std::to_string(view) +
                        "'s byteOffset");
  // The accessor aligned in its view, the view misaligned in the buffer.
  b = good();
  const int in_view = b.json["accessors"][0]["bufferView"];
  b.json["bufferViews"][in_view]["byteOffset"] =
      b.json["bufferViews"][in_view]["byteOffset"].get<int>() + 2;
  b.json["bufferViews"][in_view]["byteLength"] =
      b.json["bufferViews"][in_view]["byteLength"].get<int>() - 4;
  b.json["accessors"][0]["count"] = 3;
  expect_refused(b, "is not a multiple of its component size 4");
}

TEST(SpecRules, SparseViewsMustHaveNoStrideAndAlignedOffsets) {
  Rig rig = chain(3);
  ChannelSpec r;
  r.node = 1;
  r.times = kTimes;
  r.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90), rot_xyzw({1, 1, 0}, 170),
                   rot_xyzw({0, 1, 0}, -45)});
  r.output.sparse = true;
  rig.animations = {{"anim", {r}}};
  const Built sparse = build(rig);
  ASSERT_NO_THROW(load_from_memory(to_glb(sparse), "ok.glb", "."));
  Built b = sparse;
  const int iv = b.json["accessors"][1]["sparse"]["indices"]["bufferView"];
  b.json["bufferViews"][iv]["byteStride"] = 4;
  expect_refused(b, "sparse indices bufferView " + std::to_string(iv) + " has a byteStride");
  b = sparse;
  b.json["bufferViews"][iv]["target"] = 34962;
  expect_refused(b, "has a target");
  b = sparse;
  b.json["accessors"][1]["sparse"]["indices"]["byteOffset"] = 1;  // 2-byte indices
  b.json["bufferViews"][iv]["byteLength"] = b.json["bufferViews"][iv]["byteLength"].get<int>() + 1;
  expect_refused(b, "sparse indices byteOffset 1");
}

TEST(SpecRules, CubicSplineNeedsTwoKeyframes) {
  Rig rig = chain(3);
  ChannelSpec r;
  r.node = 1;
  r.interpolation = "CUBICSPLINE";
  r.times = {0.5f};
  r.values = flat({{0, 0, 0, 0}, rot_xyzw({0, 0, 1}, 30), {0, 0, 0, 0}});
  rig.animations = {{"anim", {r}}};
  expect_refused(build(rig), "a CUBICSPLINE sampler needs at least 2 keyframes");
  // A single LINEAR / STEP keyframe is valid (a constant).
  rig.animations[0].channels[0].interpolation = "LINEAR";
  rig.animations[0].channels[0].values = flat({rot_xyzw({0, 0, 1}, 30)});
  EXPECT_NO_THROW(load_from_memory(to_glb(build(rig)), "one-key.glb", "."));
}

TEST(SpecRules, OneChannelPerTargetWithinAnAnimation) {
  Built b = good();
  json dup = b.json["animations"][0]["channels"][0];
  b.json["animations"][0]["channels"].push_back(dup);
  expect_refused(b, "animation 0: channels 0 and 2 both target node 1 rotation");
  // The same node, another path; or the same target in another animation: both valid.
  b = good();
  b.json["animations"][0]["channels"][1]["target"]["node"] = 1;
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "ok.glb", "."));
  b = good();
  b.json["animations"].push_back(b.json["animations"][0]);
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "ok.glb", "."));
  // Two KHR_animation_pointer channels with one pointer.
  b = good();
  json p = {{"sampler", 0},
            {"target",
             {{"path", "pointer"},
              {"extensions", {{"KHR_animation_pointer", {{"pointer", "/nodes/0/rotation"}}}}}}}};
  b.json["animations"][0]["channels"].push_back(p);
  b.json["animations"][0]["channels"].push_back(p);
  expect_refused(b, "channels 2 and 3 both target node 0 rotation");
  // A pointer to a node's rotation and a path channel on the same node: one target, two spellings.
  b = good();
  p["target"]["extensions"]["KHR_animation_pointer"]["pointer"] = "/nodes/1/rotation";
  b.json["animations"][0]["channels"].push_back(p);
  expect_refused(b, "animation 0: channels 0 and 2 both target node 1 rotation");
  // Pointers to anything but a node's TRS / weights are keyed by their text: distinct is valid.
  b = good();
  p["target"]["extensions"]["KHR_animation_pointer"]["pointer"] =
      "/materials/0/pbrMetallicRoughness/baseColorFactor";
  b.json["animations"][0]["channels"].push_back(p);
  p["target"]["extensions"]["KHR_animation_pointer"]["pointer"] = "/materials/0/emissiveFactor";
  b.json["animations"][0]["channels"].push_back(p);
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "ok.glb", "."));
}

TEST(SpecRules, AnimatedNodesHaveNoMatrix) {
  Built b = good();
  b.json["nodes"][1].erase("translation");
  b.json["nodes"][1]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0.1, 0, 1};
  expect_refused(b, "animation 0 channel 0 animates node 1, which has a matrix");
  // A matrix on a node no channel targets is fine.
  b = good();
  b.json["nodes"][0].erase("translation");
  b.json["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "ok.glb", "."));
}

TEST(SpecRules, ANodeHasAMatrixOrTrsNotBoth) {
  Built b = good();
  b.json["nodes"][0]["rotation"] = {0, 0, 0, 1};  // node 0 is not animated
  b.json["nodes"][0]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  expect_refused(b, "node 0 has both a matrix and a rotation");
}

TEST(SpecRules, GlbLengthAndChunkPaddingAreExact) {
  const std::vector<std::uint8_t> glb = to_glb(good());
  ASSERT_NO_THROW(load_from_memory(glb, "ok.glb", "."));
  // Bytes after the declared length (a concatenated or damaged download).
  std::vector<std::uint8_t> longer = glb;
  longer.insert(longer.end(), 4, 0);
  try {
    load_from_memory(longer, "long.glb", ".");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("the length must equal the file's"), std::string::npos)
        << e.what();
  }
  // The final BIN chunk without its padding: length and file both 1 byte short of 4-aligned.
  std::vector<std::uint8_t> unpadded = glb;
  std::uint32_t json_len = 0, bin_len = 0, total = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  std::memcpy(&bin_len, glb.data() + 20 + json_len, 4);
  unpadded.pop_back();
  bin_len -= 1;
  total = std::uint32_t(unpadded.size());
  std::memcpy(unpadded.data() + 20 + json_len, &bin_len, 4);
  std::memcpy(unpadded.data() + 8, &total, 4);
  try {
    load_from_memory(unpadded, "unpadded.glb", ".");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a multiple of 4"), std::string::npos) << e.what();
  }
}

TEST(SpecRules, UnknownGlbChunksAreSkipped) {
  const std::vector<std::uint8_t> glb = to_glb(good());
  std::vector<std::uint8_t> more = glb;
  const std::uint8_t chunk[12] = {4, 0, 0, 0, 'X', 'T', 'R', 'A', 1, 2, 3, 4};
  more.insert(more.end(), chunk, chunk + 12);
  const std::uint32_t total = std::uint32_t(more.size());
  std::memcpy(more.data() + 8, &total, 4);
  Document doc = load_from_memory(more, "extra-chunk.glb", ".");
  EXPECT_EQ(doc.animations.at(0).rotations.size(), 1u);
}

TEST(SpecRules, ViewsAreAtLeastOneByteAndWeightsNeedMorphTargets) {
  Built b = good();
  const int view = b.json["accessors"][0]["bufferView"];
  b.json["bufferViews"][view]["byteLength"] = 0;
  expect_refused(b, "bufferView " + std::to_string(view) + " (byteOffset");
  b = good();
  // The translation channel read as weights: 12 SCALAR floats for 4 keys, on a node without
  // a mesh (the type is right, so only the missing morph targets are wrong).
  b.json["animations"][0]["channels"][1]["target"]["path"] = "weights";
  const int out = b.json["animations"][0]["samplers"][1]["output"];
  b.json["accessors"][out]["type"] = "SCALAR";
  b.json["accessors"][out]["count"] = 12;
  expect_refused(b, "weights channel targets node 2, which has no morph targets");
}

TEST(SpecRules, AssetVersionIsTwoPointSomething) {
  Built b = good();
  b.json["asset"]["version"] = "1.0";
  expect_refused(b,
                 "glTF 1.0 is not supported: rotclean reads glTF 2.0 (asset.version is \"1.0\")");
  b = good();
  b.json.erase("asset");
  expect_refused(b, "asset.version is missing");
  b = good();
  b.json["asset"].erase("version");
  expect_refused(b, "asset.version is missing");
  b = good();
  b.json["asset"]["version"] = 2;
  expect_refused(b, "asset.version is not a string");
  b = good();
  b.json["asset"]["version"] = "3.0";
  expect_refused(b, "asset.version is \"3.0\": rotclean reads glTF 2.0 only");
  b = good();
  b.json["asset"]["version"] = "2";
  expect_refused(b, "not of the form MAJOR.MINOR");
  b = good();
  b.json["asset"]["minVersion"] = "2.1";
  b.json["asset"]["version"] = "2.1";
  expect_refused(b, "asset.minVersion is \"2.1\": the file needs a glTF newer than 2.0");
  b = good();
  b.json["asset"]["minVersion"] = "2.1";
  expect_refused(b, "asset.minVersion \"2.1\" is newer than asset.version \"2.0\"");
  // A later 2.x with minVersion 2.0 is readable (the spec's forward compatibility).
  b = good();
  b.json["asset"]["version"] = "2.1";
  b.json["asset"]["minVersion"] = "2.0";
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "ok.glb", "."));
}

TEST(SpecRules, GltfOneFilesAreNamedAsSuch) {
  // glTF 1.0 as exporters wrote it: objects in dictionaries, asset.version "1.0" (or no asset).
  json one = {{"asset", {{"version", "1.0"}}},
              {"nodes", {{"node_0", {{"name", "root"}}}}},
              {"scenes", {{"scene_0", {{"nodes", {"node_0"}}}}}},
              {"scene", "scene_0"}};
  const std::string kWant = "glTF 1.0 is not supported: rotclean reads glTF 2.0";
  for (bool with_asset : {true, false}) {
    if (!with_asset) one.erase("asset");
    const std::string s = one.dump();
    try {
      load_from_memory({s.begin(), s.end()}, "old.gltf", ".");
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(kWant), std::string::npos) << e.what();
    }
  }
  // A binary glTF 1.0 (KHR_binary_glTF): GLB header version 1.
  std::vector<std::uint8_t> glb = to_glb(good());
  glb[4] = 1;
  try {
    load_from_memory(glb, "old.glb", ".");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(kWant), std::string::npos) << e.what();
  }
}

TEST(SpecRules, ByteStrideOutsideFourTo252IsRefused) {
  for (int stride : {6, 256}) {
    Built b = good();
    const int view = b.json["accessors"][0]["bufferView"];
    b.json["bufferViews"][view]["byteStride"] = stride;
    expect_refused(b, "byteStride");
  }
}

}  // namespace
}  // namespace rotclean
