// The loader: accessor decoding against hand-computed values, every accessor form the spec
// allows, the repairs (with their warnings and strict refusals), and one test per class of
// malformed input (InputError naming the file and the problem, never a crash).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "accessor.hpp"
#include "gltf_builder.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

using namespace rotclean::test;
using detail::AccessorDesc;
using detail::decode_floats;
using nlohmann::json;
namespace fs = std::filesystem;

template <class T>
std::vector<std::uint8_t> bytes_of(std::initializer_list<T> values) {
  std::vector<std::uint8_t> out(values.size() * sizeof(T));
  std::size_t i = 0;
  for (T v : values) std::memcpy(out.data() + sizeof(T) * i++, &v, sizeof(T));
  return out;
}

AccessorDesc dense(const std::vector<std::uint8_t>& view, int ct, bool normalized,
                   std::size_t components, std::size_t count) {
  AccessorDesc d;
  d.component_type = ct;
  d.normalized = normalized;
  d.components = components;
  d.count = count;
  d.view = view;
  return d;
}

// ---- accessor decoding ----------------------------------------------------------------------

TEST(AccessorDecode, SignedByteNormalizedClampsMinus128) {
  auto view = bytes_of<std::int8_t>({-128, -127, 0, 64, 127});
  auto v = decode_floats(dense(view, 5120, true, 1, 5));
  EXPECT_EQ(v, (std::vector<float>{-1.0f, -1.0f, 0.0f, 64.0f / 127.0f, 1.0f}));
}

TEST(AccessorDecode, UnsignedByteNormalized) {
  auto view = bytes_of<std::uint8_t>({0, 51, 255});
  EXPECT_EQ(decode_floats(dense(view, 5121, true, 1, 3)), (std::vector<float>{0.0f, 0.2f, 1.0f}));
}

TEST(AccessorDecode, SignedShortNormalizedClampsMinus32768) {
  auto view = bytes_of<std::int16_t>({-32768, -32767, 16384, 32767});
  EXPECT_EQ(decode_floats(dense(view, 5122, true, 2, 2)),
            (std::vector<float>{-1.0f, -1.0f, 16384.0f / 32767.0f, 1.0f}));
}

TEST(AccessorDecode, UnsignedShortNormalized) {
  auto view = bytes_of<std::uint16_t>({0, 13107, 65535});
  EXPECT_EQ(decode_floats(dense(view, 5123, true, 1, 3)), (std::vector<float>{0.0f, 0.2f, 1.0f}));
}

TEST(AccessorDecode, IntegersNotNormalizedArePlainValues) {
  EXPECT_EQ(decode_floats(dense(bytes_of<std::int8_t>({-5, 7}), 5120, false, 1, 2)),
            (std::vector<float>{-5.0f, 7.0f}));
  EXPECT_EQ(decode_floats(dense(bytes_of<std::uint32_t>({0, 4000000000u}), 5125, false, 1, 2)),
            (std::vector<float>{0.0f, 4.0e9f}));
}

TEST(AccessorDecode, FloatOffsetAndStride) {
  // Elements of 2 floats every 12 bytes, starting 4 bytes into the view.
  auto view = bytes_of<float>({99, 1, 2, 99, 3, 4, 99, 5, 6});
  AccessorDesc d = dense(view, 5126, false, 2, 3);
  d.byte_offset = 4;
  d.byte_stride = 12;
  EXPECT_EQ(decode_floats(d), (std::vector<float>{1, 2, 3, 4, 5, 6}));
  d.count = 4;  // one more element does not fit
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
}

TEST(AccessorDecode, SparseWithEveryIndexType) {
  auto base = bytes_of<float>({1, 2, 3, 4});
  auto values = bytes_of<float>({20, 40});
  for (int it : {5121, 5123, 5125}) {
    std::vector<std::uint8_t> idx = it == 5121   ? bytes_of<std::uint8_t>({1, 3})
                                    : it == 5123 ? bytes_of<std::uint16_t>({1, 3})
                                                 : bytes_of<std::uint32_t>({1, 3});
    AccessorDesc d = dense(base, 5126, false, 1, 4);
    d.sparse = detail::SparseDesc{2, it, idx, values};
    EXPECT_EQ(decode_floats(d), (std::vector<float>{1, 20, 3, 40})) << it;
    d.has_view = false;  // sparse-only accessor: zeros elsewhere
    EXPECT_EQ(decode_floats(d), (std::vector<float>{0, 20, 0, 40})) << it;
  }
}

TEST(AccessorDecode, SparseIndexOutOfRangeOrUnsorted) {
  auto base = bytes_of<float>({1, 2, 3, 4});
  auto values = bytes_of<float>({20, 40});
  auto bad = bytes_of<std::uint16_t>({1, 4});
  AccessorDesc d = dense(base, 5126, false, 1, 4);
  d.sparse = detail::SparseDesc{2, 5123, bad, values};
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
  auto unsorted = bytes_of<std::uint16_t>({3, 1});
  d.sparse = detail::SparseDesc{2, 5123, unsorted, values};
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
}

TEST(AccessorDecode, AbsurdCountIsRefusedBeforeAllocating) {
  auto view = bytes_of<float>({1, 2, 3, 4});
  AccessorDesc d = dense(view, 5126, false, 4, std::size_t(1) << 40);
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
  d.count = std::numeric_limits<std::size_t>::max() / 2;  // count * size overflows
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
  d.count = 1;
  d.has_view = false;
  d.sparse = detail::SparseDesc{std::size_t(1) << 40, 5125, view, view};
  EXPECT_THROW(decode_floats(d), detail::AccessorError);
}

// ---- loading synthetic files ----------------------------------------------------------------

Rig one_channel_rig(const ChannelSpec& ch) {
  Rig rig = chain(3);
  rig.animations = {{"anim", {ch}}};
  return rig;
}

Document load_rig(const Rig& rig, const LoadOptions& options = {}) {
  return load_from_memory(to_glb(build(rig)), "test.glb", ".", options);
}

const std::vector<std::array<float, 4>> kKeys = {rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90),
                                                 rot_xyzw({1, 1, 0}, 170),
                                                 rot_xyzw({0, 1, 0}, -45)};
const std::vector<float> kTimes = {0.0f, 0.5f, 1.0f, 1.25f};

void expect_keys(const RotationTrack& track, const std::vector<std::array<float, 4>>& keys,
                 int component_type) {
  ASSERT_EQ(track.values.size(), keys.size());
  for (std::size_t k = 0; k < keys.size(); ++k) {
    // glTF x, y, z, w -> glm (w, x, y, z).
    EXPECT_EQ(track.values[k].x, quantized(keys[k][0], component_type)) << k;
    EXPECT_EQ(track.values[k].y, quantized(keys[k][1], component_type)) << k;
    EXPECT_EQ(track.values[k].z, quantized(keys[k][2], component_type)) << k;
    EXPECT_EQ(track.values[k].w, quantized(keys[k][3], component_type)) << k;
  }
}

TEST(GltfRead, RotationOutputsInEveryComponentType) {
  for (int ct :
       {kFloatComponent, kShortNormalized, kByteNormalized, kUShortNormalized, kUByteNormalized}) {
    ChannelSpec ch = rotation_channel(1, kTimes, kKeys);
    if (ct == kUShortNormalized || ct == kUByteNormalized)
      for (auto& k : ch.values) k = std::abs(k);  // unsigned can only hold non-negative values
    ch.output.component_type = ct;
    Document doc = load_rig(one_channel_rig(ch));
    ASSERT_EQ(doc.animations.size(), 1u);
    const Animation& anim = doc.animations[0];
    ASSERT_EQ(anim.rotations.size(), 1u);
    const RotationChannel& r = anim.rotations[0];
    EXPECT_EQ(r.node, 1);
    EXPECT_EQ(r.track.times, kTimes);
    std::vector<std::array<float, 4>> expected;
    for (std::size_t k = 0; k < kKeys.size(); ++k)
      expected.push_back(
          {ch.values[4 * k], ch.values[4 * k + 1], ch.values[4 * k + 2], ch.values[4 * k + 3]});
    expect_keys(r.track, expected, ct);
    EXPECT_EQ(anim.channels[0].component_type, ct);
    EXPECT_EQ(anim.channels[0].normalized, ct != kFloatComponent);
    EXPECT_EQ(r.encoding, ct == kShortNormalized  ? Encoding::Int16
                          : ct == kByteNormalized ? Encoding::Int8
                                                  : Encoding::Float);
    EXPECT_TRUE(doc.warnings.empty());
  }
}

TEST(GltfRead, NodesSkinsAndAnimationRange) {
  Rig rig = chain(3);
  rig.nodes[2].joint = false;
  rig.nodes[1].rotation = rot_xyzw({1, 0, 0}, 30);
  rig.nodes[2].scale = {2, 3, 4};
  ChannelSpec a = rotation_channel(1, {0.25f, 1.0f}, {kKeys[0], kKeys[1]});
  ChannelSpec b;
  b.node = 2;
  b.path = "translation";
  b.times = {0.5f, 2.0f};
  b.values = flat3({{0, 1, 2}, {3, 4, 5}});
  rig.animations = {{"walk", {a, b}}};
  Document doc = load_rig(rig);
  ASSERT_EQ(doc.nodes.size(), 3u);
  EXPECT_EQ(doc.nodes[0].name, "joint0");
  EXPECT_EQ(doc.nodes[1].parent, 0);
  EXPECT_EQ(doc.nodes[0].children, std::vector<int>{1});
  EXPECT_FLOAT_EQ(doc.nodes[1].translation.y, 0.1f);
  EXPECT_EQ(doc.nodes[1].rotation.w, rig.nodes[1].rotation[3]);
  EXPECT_EQ(doc.nodes[1].rotation.x, rig.nodes[1].rotation[0]);
  EXPECT_EQ(doc.nodes[2].scale, glm::vec3(2, 3, 4));
  EXPECT_TRUE(doc.nodes[1].is_joint);
  EXPECT_FALSE(doc.nodes[2].is_joint);
  ASSERT_EQ(doc.skins.size(), 1u);
  EXPECT_EQ(doc.skins[0].joints, (std::vector<int>{0, 1}));
  const Animation& anim = doc.animations[0];
  EXPECT_EQ(anim.name, "walk");
  EXPECT_EQ(anim.start, 0.25f);
  EXPECT_EQ(anim.end, 2.0f);
  ASSERT_EQ(anim.channels.size(), 2u);
  EXPECT_EQ(anim.channels[1].path, Path::Translation);
  ASSERT_EQ(anim.translations.size(), 1u);
  EXPECT_EQ(anim.translations[0].track.values[1], glm::vec3(3, 4, 5));
}

TEST(GltfRead, CubicSplineKeepsTangentsInOrder) {
  ChannelSpec ch;
  ch.node = 0;
  ch.interpolation = "CUBICSPLINE";
  ch.times = {0, 1};
  // (in, value, out) per key; tangents are arbitrary numbers, kept as stored.
  ch.values = {0.1f,  0.2f,  0.3f,  0.4f,  0, 0, 0, 1, 0.5f, 0.6f, 0.7f, 0.8f,
               -0.1f, -0.2f, -0.3f, -0.4f, 0, 1, 0, 0, 2,    3,    4,    5};
  Document doc = load_rig(one_channel_rig(ch));
  const RotationTrack& t = doc.animations[0].rotations[0].track;
  EXPECT_EQ(t.interpolation, Interpolation::CubicSpline);
  ASSERT_EQ(t.values.size(), 2u);
  ASSERT_EQ(t.in_tangents.size(), 2u);
  ASSERT_EQ(t.out_tangents.size(), 2u);
  EXPECT_EQ(t.in_tangents[0], glm::quat(0.4f, 0.1f, 0.2f, 0.3f));
  EXPECT_EQ(t.values[0], glm::quat(1, 0, 0, 0));
  EXPECT_EQ(t.out_tangents[0], glm::quat(0.8f, 0.5f, 0.6f, 0.7f));
  EXPECT_EQ(t.values[1], glm::quat(0, 0, 1, 0));
  EXPECT_EQ(t.out_tangents[1], glm::quat(5, 2, 3, 4));
}

TEST(GltfRead, SparseInputAndOutput) {
  for (int it : {5121, 5123, 5125}) {
    ChannelSpec ch = rotation_channel(1, kTimes, kKeys);
    ch.input.sparse = true;
    ch.output.sparse = true;
    ch.input.sparse_index_type = it;
    ch.output.sparse_index_type = it;
    Document doc = load_rig(one_channel_rig(ch));
    const RotationChannel& r = doc.animations[0].rotations[0];
    EXPECT_EQ(r.track.times, kTimes);
    expect_keys(r.track, kKeys, kFloatComponent);
  }
}

TEST(GltfRead, SharedInputAndDataUriAndExternalBin) {
  ChannelSpec a = rotation_channel(1, kTimes, kKeys);
  ChannelSpec b = rotation_channel(2, {}, kKeys);
  b.shared_input = 0;
  Rig rig = chain(3);
  rig.animations = {{"anim", {a, b}}};
  TempDir dir;
  for (bool embed : {false, true}) {
    fs::path file = save(build(rig), dir / (embed ? "embedded.gltf" : "external.gltf"), embed);
    Document doc = load(file);
    const Animation& anim = doc.animations[0];
    ASSERT_EQ(anim.rotations.size(), 2u);
    EXPECT_EQ(anim.rotations[0].input_accessor, anim.rotations[1].input_accessor);
    EXPECT_EQ(anim.rotations[1].track.times, kTimes);
    expect_keys(anim.rotations[1].track, kKeys, kFloatComponent);
    EXPECT_EQ(doc.path, file);
  }
}

// ---- repairs --------------------------------------------------------------------------------

TEST(GltfRead, StrideIsHonouredWithAWarningAndRefusedWhenStrict) {
  ChannelSpec ch = rotation_channel(1, kTimes, kKeys);
  ch.output.stride = 20;
  ch.output.byte_offset = 4;
  ch.input.stride = 8;
  Rig rig = one_channel_rig(ch);
  Document doc = load_rig(rig);
  EXPECT_EQ(doc.animations[0].rotations[0].track.times, kTimes);
  expect_keys(doc.animations[0].rotations[0].track, kKeys, kFloatComponent);
  EXPECT_EQ(doc.repairs.strided_accessors, 2u);
  ASSERT_EQ(doc.warnings.size(), 2u);
  EXPECT_NE(doc.warnings[0].find("byteStride"), std::string::npos) << doc.warnings[0];
  try {
    load_rig(rig, {.strict = true});
    FAIL() << "strict load accepted a strided animation accessor";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("test.glb: "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("byteStride"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("strict"), std::string::npos) << e.what();
  }
}

TEST(GltfRead, MissingAndWrongMinMaxAreRepaired) {
  ChannelSpec ch = rotation_channel(1, kTimes, kKeys);
  ch.input.min_max = false;
  Document doc = load_rig(one_channel_rig(ch));
  EXPECT_EQ(doc.repairs.min_max_fixed, 1u);
  ASSERT_EQ(doc.warnings.size(), 1u);
  EXPECT_NE(doc.warnings[0].find("missing min/max"), std::string::npos) << doc.warnings[0];
  EXPECT_THROW(load_rig(one_channel_rig(ch), {.strict = true}), InputError);

  Built b = build(one_channel_rig(rotation_channel(1, kTimes, kKeys)));
  b.json["accessors"][0]["max"] = {1.0};  // the last key is at 1.25
  doc = load_from_memory(to_glb(b), "wrong.glb", ".");
  EXPECT_EQ(doc.repairs.min_max_fixed, 1u);
  ASSERT_EQ(doc.warnings.size(), 1u);
  EXPECT_NE(doc.warnings[0].find("wrong min/max"), std::string::npos) << doc.warnings[0];
}

TEST(GltfRead, DuplicateTimesMoveToTheNextRepresentableTime) {
  const std::vector<float> times = {0.0f, 1.0f, 1.0f, 1.0f, 2.0f};
  ChannelSpec ch = rotation_channel(1, times, {kKeys[0], kKeys[1], kKeys[2], kKeys[3], kKeys[0]});
  Document doc = load_rig(one_channel_rig(ch));
  const float inf = std::numeric_limits<float>::infinity();
  const float t2 = std::nextafter(1.0f, inf), t3 = std::nextafter(t2, inf);
  EXPECT_EQ(doc.animations[0].rotations[0].track.times,
            (std::vector<float>{0.0f, 1.0f, t2, t3, 2.0f}));
  EXPECT_EQ(doc.repairs.duplicate_times, 2u);
  ASSERT_EQ(doc.warnings.size(), 1u);
  EXPECT_NE(doc.warnings[0].find("2 duplicate key time"), std::string::npos) << doc.warnings[0];
  // The values stay with their keys: the jump is kept.
  expect_keys(doc.animations[0].rotations[0].track,
              {kKeys[0], kKeys[1], kKeys[2], kKeys[3], kKeys[0]}, kFloatComponent);
  EXPECT_THROW(load_rig(one_channel_rig(ch), {.strict = true}), InputError);
}

TEST(GltfRead, ChannelsWithoutNodeOrWithPointerAreSkipped) {
  Built b = build(one_channel_rig(rotation_channel(1, kTimes, kKeys)));
  json& channels = b.json["animations"][0]["channels"];
  channels.push_back({{"sampler", 0}, {"target", {{"path", "rotation"}}}});
  channels.push_back({{"sampler", 0}, {"target", {{"path", "pointer"}}}});
  Document doc = load_from_memory(to_glb(b), "skip.glb", ".");
  EXPECT_EQ(doc.animations[0].channels.size(), 1u);
  EXPECT_EQ(doc.animations[0].rotations.size(), 1u);
}

TEST(GltfRead, RealRigsLoad) {
  for (const char* rig :
       {"CesiumMan/CesiumMan.glb", "Fox/Fox.glb", "RiggedFigure/RiggedFigure.glb",
        "RiggedSimple/RiggedSimple.glb", "InterpolationTest/InterpolationTest.glb",
        "RecursiveSkeletons/RecursiveSkeletons.glb", "SimpleSkin/SimpleSkin.gltf",
        "AnimatedCube/AnimatedCube.gltf", "BoxAnimated/BoxAnimated.gltf",
        "AnimatedMorphCube/AnimatedMorphCube.glb", "AnimatedTriangle/AnimatedTriangle.gltf",
        "SimpleSparseAccessor/SimpleSparseAccessor.gltf"}) {
    SCOPED_TRACE(rig);
    Document doc = load(testdata(rig));
    EXPECT_FALSE(doc.nodes.empty());
    EXPECT_TRUE(doc.warnings.empty()) << doc.warnings.front();
  }
  Document fox = load(testdata("Fox/Fox.glb"));
  ASSERT_EQ(fox.animations.size(), 3u);
  EXPECT_EQ(fox.animations[0].name, "Survey");
  EXPECT_FALSE(fox.animations[0].rotations.empty());
  Document interp = load(testdata("InterpolationTest/InterpolationTest.glb"));
  bool cubic = false, step = false;
  for (const Animation& a : interp.animations)
    for (const ChannelInfo& c : a.channels) {
      cubic |= c.interpolation == Interpolation::CubicSpline;
      step |= c.interpolation == Interpolation::Step;
    }
  EXPECT_TRUE(cubic);
  EXPECT_TRUE(step);
}

// ---- malformed input ------------------------------------------------------------------------

// Loads `b` (edited by the test) and expects an InputError naming the file and containing `what`.
void expect_input_error(const Built& b, const std::string& what, bool glb = true) {
  std::vector<std::uint8_t> bytes;
  if (glb) {
    bytes = to_glb(b);
  } else {
    std::string text = b.json.dump();
    bytes.assign(text.begin(), text.end());
  }
  const std::string name = glb ? "bad.glb" : "bad.gltf";
  try {
    load_from_memory(bytes, name, ".");
    ADD_FAILURE() << "no error; expected one about: " << what;
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(name + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(what), std::string::npos) << "message: " << msg << "\nexpected: " << what;
  }
}

Built good() {
  Rig rig = chain(3);
  ChannelSpec t;
  t.node = 2;
  t.path = "translation";
  t.times = kTimes;
  t.values = flat3({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}});
  rig.animations = {{"anim", {rotation_channel(1, kTimes, kKeys), t}}};
  return build(rig);
}

TEST(GltfReadMalformed, BrokenJson) {
  std::string text = good().json.dump();
  text.resize(text.size() / 2);
  std::vector<std::uint8_t> bytes(text.begin(), text.end());
  try {
    load_from_memory(bytes, "half.gltf", ".");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("half.gltf: broken JSON", 0), 0u) << e.what();
  }
  EXPECT_THROW(load_from_memory({}, "empty.gltf", "."), InputError);
  EXPECT_THROW(load_from_memory({'[', ']'}, "array.gltf", "."), InputError);
}

TEST(GltfReadMalformed, EveryTruncationOfAGlbIsACleanError) {
  std::vector<std::uint8_t> glb = to_glb(good());
  for (std::size_t n = 0; n < glb.size(); ++n) {
    std::vector<std::uint8_t> cut(glb.begin(), glb.begin() + std::ptrdiff_t(n));
    EXPECT_THROW(load_from_memory(cut, "cut.glb", "."), InputError) << n;
  }
  EXPECT_NO_THROW(load_from_memory(glb, "whole.glb", "."));
}

TEST(GltfReadMalformed, GarbledGlbChunkLengths) {
  std::vector<std::uint8_t> glb = to_glb(good());
  auto put = [](std::vector<std::uint8_t>& b, std::size_t at, std::uint32_t v) {
    std::memcpy(b.data() + at, &v, 4);
  };
  std::uint32_t json_len;
  std::memcpy(&json_len, glb.data() + 12, 4);
  for (std::uint32_t bad : {0u, 3u, 0xFFFFFFF0u, 0x7FFFFFFFu}) {
    auto b = glb;
    put(b, 12, bad);  // JSON chunk length
    EXPECT_THROW(load_from_memory(b, "g.glb", "."), InputError) << bad;
    b = glb;
    put(b, 20 + json_len, bad);  // BIN chunk length
    EXPECT_THROW(load_from_memory(b, "g.glb", "."), InputError) << bad;
    b = glb;
    put(b, 8, bad);  // total length
    EXPECT_THROW(load_from_memory(b, "g.glb", "."), InputError) << bad;
  }
  auto b = glb;
  b[16] = 'X';  // chunk type
  EXPECT_THROW(load_from_memory(b, "g.glb", "."), InputError);
  b = glb;
  b[4] = 1;  // version 1
  EXPECT_THROW(load_from_memory(b, "g.glb", "."), InputError);
}

TEST(GltfReadMalformed, IndicesOutOfRange) {
  Built b = good();
  b.json["animations"][0]["channels"][0]["sampler"] = 7;
  expect_input_error(b, "sampler 7, which does not exist");
  b = good();
  b.json["animations"][0]["channels"][0]["target"]["node"] = 30;
  expect_input_error(b, "node 30, which does not exist");
  b = good();
  b.json["animations"][0]["samplers"][0]["output"] = 99;
  expect_input_error(b, "accessor 99 does not exist");
  b = good();
  b.json["accessors"][0]["bufferView"] = 50;
  expect_input_error(b, "bufferView 50, which does not exist");
  b = good();
  b.json["bufferViews"][0]["buffer"] = 3;
  expect_input_error(b, "buffer 3, which does not exist");
  b = good();
  b.json["nodes"][0]["children"] = {1, 9};
  expect_input_error(b, "child 9, which does not exist");
  b = good();
  b.json["skins"][0]["joints"] = {0, 12};
  expect_input_error(b, "joint 12, which does not exist");
}

TEST(GltfReadMalformed, RangesOutsideTheirBuffers) {
  Built b = good();
  b.json["bufferViews"][0]["byteLength"] = 100000;
  expect_input_error(b, "bufferView 0 (byteOffset 0, byteLength 100000) is outside buffer 0");
  b = good();
  b.json["accessors"][1]["byteOffset"] = 8;  // the 4 keys no longer fit in the view
  expect_input_error(b, "does not fit in its bufferView");
  b = good();
  b.json["buffers"][0]["byteLength"] = 1 << 30;  // more than the BIN chunk holds
  expect_input_error(b, "byteLength");
}

TEST(GltfReadMalformed, AbsurdDeclaredCount) {
  Built b = good();
  b.json["accessors"][0]["count"] = 4000000000ull;  // the input: read before any output
  expect_input_error(b, "count 4000000000");
}

TEST(GltfReadMalformed, CountMismatch) {
  Built b = good();
  b.json["accessors"][1]["count"] = 3;  // 3 rotations for 4 key times
  expect_input_error(b, "has 3 elements for 4 key times");
  b = good();
  b.json["animations"][0]["samplers"][0]["interpolation"] = "CUBICSPLINE";  // needs 12
  expect_input_error(b, "expected 12");
}

TEST(GltfReadMalformed, WrongAccessorTypes) {
  Built b = good();
  b.json["accessors"][1]["type"] = "VEC3";
  expect_input_error(b, "wrong type for a rotation output");
  b = good();
  b.json["animations"][0]["samplers"][0]["input"] = 1;  // a VEC4 as times
  expect_input_error(b, "must be SCALAR float");
  b = good();
  b.json["animations"][0]["samplers"][1]["output"] = 1;  // VEC4 for a translation
  expect_input_error(b, "wrong type for a translation output");
}

TEST(GltfReadMalformed, TimesNegativeOrDecreasingOrNotFinite) {
  for (auto [times, what] : std::vector<std::pair<std::vector<float>, std::string>>{
           {{-1, 0, 1, 2}, "is negative"},
           {{0, 2, 1, 3}, "key times decrease"},
           {{0, 1, std::numeric_limits<float>::quiet_NaN(), 3}, "time is nan"},
           {{0, 1, std::numeric_limits<float>::infinity(), 3}, "time is inf"}}) {
    ChannelSpec ch = rotation_channel(1, times, kKeys);
    ch.input.min_max = false;
    expect_input_error(build(one_channel_rig(ch)), what);
  }
}

TEST(GltfReadMalformed, NonFiniteOutput) {
  auto keys = kKeys;
  keys[2][1] = std::numeric_limits<float>::quiet_NaN();
  expect_input_error(build(one_channel_rig(rotation_channel(1, kTimes, keys))),
                     "element 2 is not finite");
  keys[2][1] = -std::numeric_limits<float>::infinity();
  expect_input_error(build(one_channel_rig(rotation_channel(1, kTimes, keys))),
                     "element 2 is not finite");
}

TEST(GltfReadMalformed, HierarchyCyclesAndTwoParents) {
  Built b = good();
  b.json["nodes"][2]["children"] = {0};  // 0 -> 1 -> 2 -> 0
  b.json["scenes"][0]["nodes"] = json::array();
  expect_input_error(b, "cycle");
  b = good();
  b.json["nodes"][0]["children"] = {1, 2};  // 2 is also 1's child
  expect_input_error(b, "node 2 has two parents");
  b = good();
  b.json["nodes"][1]["children"] = {1, 2};
  expect_input_error(b, "its own child");
}

TEST(GltfReadMalformed, UnknownInterpolationOrPath) {
  Built b = good();
  b.json["animations"][0]["samplers"][0]["interpolation"] = "BEZIER";
  expect_input_error(b, "unknown interpolation 'BEZIER'");
  b = good();
  b.json["animations"][0]["channels"][0]["target"]["path"] = "rotate";
  expect_input_error(b, "unknown target path 'rotate'");
}

TEST(GltfReadMalformed, MissingExternalFile) {
  TempDir dir;
  fs::path file = save(good(), dir / "rig.gltf");
  fs::remove(dir / "rig.bin");
  try {
    load(file);
    FAIL();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(file.string() + ": missing external file", 0), 0u) << msg;
    EXPECT_NE(msg.find("rig.bin"), std::string::npos) << msg;
  }
  EXPECT_THROW(load(dir / "nothing.glb"), InputError);
}

// EXT_meshopt_compression is read now (tests/test_meshopt_io.cpp): requiring it is no refusal.
TEST(GltfRead, MeshoptRequiredLoads) {
  Built b = good();
  b.json["extensionsUsed"] = {"EXT_meshopt_compression"};
  b.json["extensionsRequired"] = {"EXT_meshopt_compression"};
  EXPECT_NO_THROW(load_from_memory(to_glb(b), "meshopt.glb", "."));
}

}  // namespace
}  // namespace rotclean

namespace rotclean {
namespace {

// Thousands of deterministic corruptions of a small GLB (flipped bytes in the header, the JSON
// and the BIN chunk): each loads or throws InputError; nothing crashes or throws anything else.
TEST(GltfReadMalformed, CorruptedBytesNeverCrash) {
  using namespace rotclean::test;
  Rig rig = chain(3);
  ChannelSpec ch;
  ch.node = 1;
  ch.times = {0, 0.5f, 1};
  ch.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90), rot_xyzw({0, 1, 0}, 45)});
  ch.output.sparse = true;
  rig.animations = {{"a", {ch}}};
  const std::vector<std::uint8_t> glb = to_glb(build(rig));
  std::uint32_t state = 12345;
  auto next = [&] { return state = state * 1664525u + 1013904223u; };
  const char* tokens[] = {"-1", "0", "1e9", "4294967296", "\"x\"", "null", "[]", "{}", "99"};
  std::size_t loaded = 0, refused = 0;
  for (int round = 0; round < 3000; ++round) {
    std::vector<std::uint8_t> b = glb;
    if (round % 2 == 0) {
      // Random bytes anywhere.
      for (int k = 0, n = 1 + int(next() % 4); k < n; ++k)
        b[next() % b.size()] = std::uint8_t(next());
    } else {
      // Replace a number in the JSON with a hostile token (keeps the JSON mostly well-formed).
      std::uint32_t json_len;
      std::memcpy(&json_len, b.data() + 12, 4);
      std::string text(b.begin() + 20, b.begin() + 20 + json_len);
      std::size_t at = next() % text.size();
      at = text.find_first_of("0123456789", at);
      if (at == std::string::npos) continue;
      std::size_t end = text.find_first_not_of("0123456789.e-", at);
      text = text.substr(0, at) + tokens[next() % 9] + text.substr(end);
      Built edited;
      edited.json = nlohmann::json::parse(text, nullptr, false);
      if (edited.json.is_discarded()) continue;
      edited.bin.assign(b.begin() + 28 + json_len, b.end());
      b = to_glb(edited);
    }
    try {
      load_from_memory(b, "fuzz.glb", ".");
      ++loaded;
    } catch (const InputError& e) {
      ++refused;
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.glb: ", 0), 0u) << e.what();
    }
  }
  EXPECT_GT(refused, 100u);
  EXPECT_GT(loaded, 10u);
}

}  // namespace
}  // namespace rotclean
