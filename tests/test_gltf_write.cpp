// The writer: load -> write -> load keeps every track (exact for float and for the integer
// encodings), non-rotation outputs and mesh data byte-identical, shared inputs shared, dropped
// channels gone; every output of the bundled rigs passes the Khronos validator with no error
// code the input did not have; external images travel with a .gltf and are embedded in a .glb;
// writes are atomic and fail cleanly.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstring>

#include "accessor.hpp"
#include "gltf_accessor.hpp"
#include "gltf_builder.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "source_file.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

using namespace rotclean::test;
using nlohmann::json;
namespace fs = std::filesystem;

std::vector<std::uint8_t> accessor_bytes(const Document& doc, int accessor) {
  return detail::gather(detail::describe_accessor(doc.source->model, accessor));
}

bool same_bits(const glm::quat& a, const glm::quat& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

// Everything the writer must keep: tracks (bit-exact), other outputs and mesh data (bytes).
void expect_same_animation_data(const Document& a, const Document& b) {
  ASSERT_EQ(a.animations.size(), b.animations.size());
  for (std::size_t i = 0; i < a.animations.size(); ++i) {
    const Animation& x = a.animations[i];
    const Animation& y = b.animations[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.end, y.end);
    ASSERT_EQ(x.channels.size(), y.channels.size());
    for (std::size_t c = 0; c < x.channels.size(); ++c) {
      SCOPED_TRACE("animation " + std::to_string(i) + " channel " + std::to_string(c));
      const ChannelInfo& p = x.channels[c];
      const ChannelInfo& q = y.channels[c];
      EXPECT_EQ(p.node, q.node);
      EXPECT_EQ(p.path, q.path);
      EXPECT_EQ(p.interpolation, q.interpolation);
      EXPECT_EQ(p.keys, q.keys);
      if (p.path != Path::Rotation) {
        EXPECT_EQ(p.component_type, q.component_type);
        EXPECT_EQ(p.normalized, q.normalized);
        EXPECT_EQ(accessor_bytes(a, p.output_accessor), accessor_bytes(b, q.output_accessor));
        EXPECT_EQ(accessor_bytes(a, p.input_accessor), accessor_bytes(b, q.input_accessor));
      }
    }
    ASSERT_EQ(x.rotations.size(), y.rotations.size());
    for (std::size_t r = 0; r < x.rotations.size(); ++r) {
      const RotationTrack& s = x.rotations[r].track;
      const RotationTrack& t = y.rotations[r].track;
      EXPECT_EQ(s.times, t.times);
      EXPECT_EQ(x.rotations[r].encoding, y.rotations[r].encoding);
      ASSERT_EQ(s.values.size(), t.values.size());
      ASSERT_EQ(s.in_tangents.size(), t.in_tangents.size());
      for (std::size_t k = 0; k < s.values.size(); ++k) {
        EXPECT_TRUE(same_bits(s.values[k], t.values[k])) << "key " << k;
        if (!s.in_tangents.empty()) {
          EXPECT_TRUE(same_bits(s.in_tangents[k], t.in_tangents[k])) << "key " << k;
          EXPECT_TRUE(same_bits(s.out_tangents[k], t.out_tangents[k])) << "key " << k;
        }
      }
    }
  }
}

void expect_same_meshes(const Document& a, const Document& b) {
  const auto& ma = a.source->model.meshes;
  const auto& mb = b.source->model.meshes;
  ASSERT_EQ(ma.size(), mb.size());
  for (std::size_t m = 0; m < ma.size(); ++m) {
    ASSERT_EQ(ma[m].primitives.size(), mb[m].primitives.size());
    for (std::size_t p = 0; p < ma[m].primitives.size(); ++p) {
      const auto& pa = ma[m].primitives[p];
      const auto& pb = mb[m].primitives[p];
      if (pa.extensions.count("KHR_draco_mesh_compression")) continue;
      ASSERT_EQ(pa.attributes.size(), pb.attributes.size());
      for (const auto& [name, index] : pa.attributes)
        EXPECT_EQ(accessor_bytes(a, index), accessor_bytes(b, pb.attributes.at(name)))
            << "mesh " << m << " " << name;
      if (pa.indices >= 0) {
        EXPECT_EQ(accessor_bytes(a, pa.indices), accessor_bytes(b, pb.indices));
      }
      ASSERT_EQ(pa.targets.size(), pb.targets.size());
    }
  }
  const auto& sa = a.source->model.skins;
  const auto& sb = b.source->model.skins;
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t s = 0; s < sa.size(); ++s) {
    if (sa[s].inverseBindMatrices >= 0) {
      EXPECT_EQ(accessor_bytes(a, sa[s].inverseBindMatrices),
                accessor_bytes(b, sb[s].inverseBindMatrices));
    }
  }
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t n = 0; n < a.nodes.size(); ++n) {
    EXPECT_EQ(a.nodes[n].name, b.nodes[n].name);
    EXPECT_EQ(a.nodes[n].parent, b.nodes[n].parent);
    EXPECT_EQ(a.nodes[n].is_joint, b.nodes[n].is_joint);
  }
}

// Every error code of `out` also occurs in `in`.
void expect_no_new_errors(const ValidatorResult& in, const ValidatorResult& out) {
  ASSERT_GE(out.errors, 0) << out.raw;
  json ci = json::parse(in.codes_json.empty() ? "{}" : in.codes_json);
  json co = json::parse(out.codes_json.empty() ? "{}" : out.codes_json);
  for (auto& [code, n] : co.items())
    EXPECT_TRUE(ci.contains(code)) << "new validator error " << code << ": " << out.raw;
}

TEST(GltfWrite, RoundTripKeepsEveryFormExactly) {
  TempDir dir;
  for (bool strided : {false, true}) {
    fs::path in = save(build(every_form(strided)), dir / (strided ? "strided.glb" : "plain.glb"));
    Document doc = load(in);
    EXPECT_EQ(doc.repairs.strided_accessors, strided ? 3u : 0u);
    for (const char* name : {"out.glb", "out.gltf"}) {
      SCOPED_TRACE(std::string(name) + (strided ? " strided" : ""));
      fs::path out = dir / name;
      write(doc, out);
      Document back = load(out);
      EXPECT_TRUE(back.warnings.empty()) << back.warnings.front();  // stride gone, min/max set
      expect_same_animation_data(doc, back);
      expect_same_meshes(doc, back);
      ValidatorResult v = validate(out);
      EXPECT_EQ(v.errors, 0) << v.raw;
    }
  }
}

TEST(GltfWrite, SharedInputsStaySharedAndOldAccessorsAreDropped) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  write(doc, dir / "out.glb");
  Document back = load(dir / "out.glb");
  const Animation& a = back.animations[0];
  // Channels 0, 1 (rotations) and 3 (translation) shared one input in the source.
  EXPECT_EQ(a.channels[0].input_accessor, a.channels[1].input_accessor);
  EXPECT_EQ(a.channels[0].input_accessor, a.channels[3].input_accessor);
  EXPECT_NE(a.channels[0].input_accessor, a.channels[2].input_accessor);
  // The sparse source outputs are dense now.
  for (const auto& acc : back.source->model.accessors) EXPECT_FALSE(acc.sparse.isSparse);
  // Same number of distinct accessors as the source had data: mesh (1 + 2 targets), and the
  // animation accessors (5 + 4 inputs/outputs, one input shared by three channels).
  EXPECT_EQ(back.source->model.accessors.size(), doc.source->model.accessors.size());
  ASSERT_EQ(back.source->model.buffers.size(), 1u);
  EXPECT_TRUE(back.source->json["buffers"][0].value("uri", "").empty());  // GLB BIN chunk
}

TEST(GltfWrite, RewrittenTracksGetNewAccessorsAndRemovedChannelsGo) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  Animation& a = doc.animations[0];
  // "Resample" the first rotation; it no longer shares its input with channels 1 and 3.
  a.rotations[0].track.times = {0, 0.5f, 1};
  a.rotations[0].track.values = {glm::quat(1, 0, 0, 0), glm::quat(0, 1, 0, 0),
                                 glm::quat(0, 0, 1, 0)};
  a.rotations[0].encoding = Encoding::Int16;
  a.rotations[2].remove = true;  // channel 2
  write(doc, dir / "out.gltf");
  ValidatorResult v = validate(dir / "out.gltf");
  EXPECT_EQ(v.errors, 0) << v.raw;
  Document back = load(dir / "out.gltf");
  const Animation& b = back.animations[0];
  ASSERT_EQ(b.channels.size(), 4u);
  ASSERT_EQ(b.rotations.size(), 2u);
  EXPECT_EQ(b.rotations[0].track.times, (std::vector<float>{0, 0.5f, 1}));
  EXPECT_EQ(b.rotations[0].encoding, Encoding::Int16);
  EXPECT_EQ(b.rotations[0].track.values[1], glm::quat(0, 1, 0, 0));       // exact in Int16
  EXPECT_EQ(b.channels[1].input_accessor, b.channels[2].input_accessor);  // 1 and old 3
  EXPECT_NE(b.channels[0].input_accessor, b.channels[1].input_accessor);
  EXPECT_EQ(back.source->json["animations"][0]["samplers"].size(), 4u);
  EXPECT_TRUE(fs::exists(dir / "out.bin"));
}

TEST(GltfWrite, IntegerEncodingsRoundTripAndLargeTangentsFallBackToFloat) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  // Int8: the source keys of channel 2 were bytes; re-encoding gives the same bytes.
  ASSERT_EQ(doc.animations[0].rotations[2].encoding, Encoding::Int8);
  // A CUBICSPLINE track asked to be Int16 whose tangents exceed 1 cannot be normalized.
  RotationChannel& cubic = doc.animations[1].rotations[0];
  cubic.encoding = Encoding::Int16;
  cubic.track.out_tangents[0] = glm::quat(0, 2.5f, 0, 0);
  write(doc, dir / "out.glb");
  Document back = load(dir / "out.glb");
  EXPECT_EQ(back.animations[0].rotations[2].encoding, Encoding::Int8);
  EXPECT_EQ(back.animations[0].rotations[2].track.values,
            doc.animations[0].rotations[2].track.values);
  EXPECT_EQ(back.animations[1].rotations[0].encoding, Encoding::Float);
  EXPECT_EQ(back.animations[1].rotations[0].track.out_tangents[0], glm::quat(0, 2.5f, 0, 0));
  // Int16 with in-range tangents stays Int16 and decodes to round(c * 32767) / 32767.
  cubic.track.out_tangents[0] = glm::quat(0, 0.25f, 0, 0);
  write(doc, dir / "out.glb");
  back = load(dir / "out.glb");
  EXPECT_EQ(back.animations[1].rotations[0].encoding, Encoding::Int16);
  EXPECT_EQ(back.animations[1].rotations[0].track.out_tangents[0].x, 8192.0f / 32767.0f);
  ValidatorResult v = validate(dir / "out.glb");
  EXPECT_EQ(v.errors, 0) << v.raw;
}

// The bundled rigs: validator-clean outputs (no error code the input lacked), data kept.
class RealRig : public ::testing::TestWithParam<const char*> {};

TEST_P(RealRig, WritesValidGlbAndGltfKeepingAllData) {
  const fs::path in = testdata(GetParam());
  Document doc = load(in);
  ValidatorResult vin = validate(in);
  TempDir dir;
  for (const char* ext : {".glb", ".gltf"}) {
    SCOPED_TRACE(ext);
    const fs::path out = dir / (in.stem().string() + "_out" + ext);
    write(doc, out);
    ValidatorResult vout = validate(out);
    EXPECT_EQ(vout.errors, 0) << vout.raw;
    expect_no_new_errors(vin, vout);
    Document back = load(out);
    expect_same_animation_data(doc, back);
    expect_same_meshes(doc, back);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Testdata, RealRig,
    ::testing::Values("CesiumMan/CesiumMan.glb", "Fox/Fox.glb", "RiggedFigure/RiggedFigure.glb",
                      "RiggedSimple/RiggedSimple.glb", "InterpolationTest/InterpolationTest.glb",
                      "RecursiveSkeletons/RecursiveSkeletons.glb", "SimpleSkin/SimpleSkin.gltf",
                      "AnimatedCube/AnimatedCube.gltf", "BoxAnimated/BoxAnimated.gltf",
                      "AnimatedMorphCube/AnimatedMorphCube.glb",
                      "AnimatedTriangle/AnimatedTriangle.gltf",
                      "SimpleSparseAccessor/SimpleSparseAccessor.gltf"),
    [](const auto& info) {
      std::string s = fs::path(info.param).stem().string();
      return s;
    });

TEST(GltfWrite, ExternalImagesTravelWithGltfAndAreEmbeddedInGlb) {
  Document doc = load(testdata("AnimatedCube/AnimatedCube.gltf"));
  TempDir dir;
  fs::create_directory(dir / "sub");
  write(doc, dir / "sub" / "cube.gltf");
  EXPECT_TRUE(fs::exists(dir / "sub" / "cube.bin"));
  EXPECT_TRUE(fs::exists(dir / "sub" / "AnimatedCube_BaseColor.png"));
  EXPECT_EQ(read_bytes(dir / "sub" / "AnimatedCube_BaseColor.png"),
            read_bytes(testdata("AnimatedCube/AnimatedCube_BaseColor.png")));
  write(doc, dir / "cube.glb");
  Document glb = load(dir / "cube.glb");
  const json& images = glb.source->json["images"];
  ASSERT_FALSE(images.empty());
  for (const json& image : images) {
    EXPECT_FALSE(image.contains("uri"));
    EXPECT_EQ(image.value("mimeType", ""), "image/png");
  }
  // The embedded bytes are the PNG file, untouched.
  const int view = images[0]["bufferView"].get<int>();
  auto bytes = detail::view_bytes(glb.source->model, view);
  std::vector<std::uint8_t> embedded(bytes.begin(), bytes.end());
  const std::string first = doc.source->json["images"][0]["uri"].get<std::string>();
  EXPECT_EQ(embedded, read_bytes(testdata("AnimatedCube/" + first)));
  // Only the .glb and the .gltf's folder were written: no temporary files left behind.
  for (const auto& e : fs::recursive_directory_iterator(dir.path))
    EXPECT_EQ(e.path().filename().string().find(".rotclean-"), std::string::npos) << e.path();
}

TEST(GltfWrite, DracoFileSurvivesUntouched) {
  const fs::path brain = "/work/shared/rigs/BrainStem/BrainStem_draco.glb";
  if (!fs::exists(brain)) GTEST_SKIP() << brain << " is not present";
  Document doc = load(brain);
  TempDir dir;
  write(doc, dir / "out.glb");
  ValidatorResult vin = validate(brain), vout = validate(dir / "out.glb");
  EXPECT_EQ(vout.errors, vin.errors) << vout.raw;
  expect_no_new_errors(vin, vout);
  Document back = load(dir / "out.glb");
  expect_same_animation_data(doc, back);
  // The Draco payloads are byte-identical.
  const auto& ma = doc.source->model.meshes;
  const auto& mb = back.source->model.meshes;
  ASSERT_EQ(ma.size(), mb.size());
  std::size_t compared = 0;
  for (std::size_t m = 0; m < ma.size(); ++m)
    for (std::size_t p = 0; p < ma[m].primitives.size(); ++p) {
      const json& ja = doc.source->json["meshes"][m]["primitives"][p];
      const json& jb = back.source->json["meshes"][m]["primitives"][p];
      const json* da = &ja["extensions"]["KHR_draco_mesh_compression"];
      const json* db = &jb["extensions"]["KHR_draco_mesh_compression"];
      if (da->is_null()) continue;
      auto x = detail::view_bytes(doc.source->model, (*da)["bufferView"].get<int>());
      auto y = detail::view_bytes(back.source->model, (*db)["bufferView"].get<int>());
      EXPECT_TRUE(std::equal(x.begin(), x.end(), y.begin(), y.end()));
      EXPECT_EQ((*da)["attributes"], (*db)["attributes"]);
      ++compared;
    }
  EXPECT_GT(compared, 0u);
}

TEST(GltfWrite, UnknownExtensionSwitchesToAppendOnly) {
  TempDir dir;
  Built b = build(every_form(false));
  b.json["extensionsUsed"] = {"VENDOR_mystery"};
  b.json["extensions"]["VENDOR_mystery"] = {{"accessor", 1}};  // an index we cannot see
  Document doc = load(save(b, dir / "in.glb"));
  write(doc, dir / "out.glb");
  Document back = load(dir / "out.glb");
  const json& old_acc = doc.source->json["accessors"];
  const json& new_acc = back.source->json["accessors"];
  ASSERT_GT(new_acc.size(), old_acc.size());  // nothing dropped, new ones appended
  for (std::size_t i = 0; i < old_acc.size(); ++i)
    EXPECT_EQ(accessor_bytes(doc, int(i)), accessor_bytes(back, int(i))) << i;
  EXPECT_EQ(back.source->json["extensions"], b.json["extensions"]);
  expect_same_animation_data(doc, back);
}

TEST(GltfWrite, UnknownJsonIsPreserved) {
  TempDir dir;
  Built b = build(every_form(false));
  b.json["extras"] = {{"note", "keep me"}};
  b.json["nodes"][1]["extras"] = {{"bone", true}};
  b.json["animations"][0]["extras"] = {{"take", 3}};
  b.json["animations"][0]["samplers"][1]["extras"] = {{"s", 1}};
  b.json["asset"]["copyright"] = "someone";
  Document doc = load(save(b, dir / "in.gltf"));
  write(doc, dir / "out.gltf");
  Document back = load(dir / "out.gltf");
  const json& j = back.source->json;
  EXPECT_EQ(j["extras"], b.json["extras"]);
  EXPECT_EQ(j["nodes"][1]["extras"], b.json["nodes"][1]["extras"]);
  EXPECT_EQ(j["animations"][0]["extras"], b.json["animations"][0]["extras"]);
  EXPECT_EQ(j["asset"], b.json["asset"]);
  EXPECT_EQ(j["nodes"], b.json["nodes"]);
  EXPECT_EQ(j["skins"], b.json["skins"]);
  // Sampler 1 was shared by nobody; its extras go with it.
  EXPECT_EQ(j["animations"][0]["samplers"][1]["extras"],
            b.json["animations"][0]["samplers"][1]["extras"]);
}

TEST(GltfWrite, SkippedChannelsAreKeptWithTheirData) {
  TempDir dir;
  Built b = build(every_form(false));
  // A KHR_animation_pointer channel to a material's colour (not a node's rotation, which would be
  // read as a rotation track) on its own sampler (a copy of sampler 2's VEC4 accessors).
  json& anim = b.json["animations"][0];
  json sampler = anim["samplers"][2];
  anim["samplers"].push_back(sampler);
  add_colour_pointer_channel(b, 0, anim["samplers"].size() - 1);
  Document doc = load(save(b, dir / "in.glb"));
  ASSERT_EQ(doc.animations[0].channels.size(), 5u);  // the pointer channel is not ours
  write(doc, dir / "out.glb");
  Document back = load(dir / "out.glb");
  const json& ch = back.source->json["animations"][0]["channels"].back();
  EXPECT_EQ(ch["target"], anim["channels"].back()["target"]);
  const json& s = back.source->json["animations"][0]["samplers"][ch["sampler"].get<std::size_t>()];
  EXPECT_EQ(accessor_bytes(back, s["output"].get<int>()),
            accessor_bytes(doc, sampler["output"].get<int>()));
  EXPECT_EQ(accessor_bytes(back, s["input"].get<int>()),
            accessor_bytes(doc, sampler["input"].get<int>()));
  expect_same_animation_data(doc, back);
}

TEST(GltfWrite, RepairedInputsAreWrittenCorrectly) {
  TempDir dir;
  Rig rig = chain(2);
  ChannelSpec r = rotation_channel(1, {0, 1, 1, 2},
                                   {rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 10),
                                    rot_xyzw({0, 0, 1}, 80), rot_xyzw({0, 0, 1}, 90)});
  r.input.min_max = false;
  r.input.stride = 8;
  ChannelSpec t;
  t.node = 0;
  t.path = "translation";
  t.shared_input = 0;
  t.values = flat3({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
  rig.animations = {{"jump", {r, t}}};
  Document doc = load(save(build(rig), dir / "in.gltf"));
  EXPECT_EQ(doc.repairs.duplicate_times, 1u);
  EXPECT_EQ(doc.repairs.min_max_fixed, 1u);
  EXPECT_EQ(doc.repairs.strided_accessors, 1u);
  write(doc, dir / "out.glb");
  ValidatorResult v = validate(dir / "out.glb");
  EXPECT_EQ(v.errors, 0) << v.raw;
  Document back = load(dir / "out.glb");
  EXPECT_TRUE(back.warnings.empty());
  const Animation& a = back.animations[0];
  EXPECT_EQ(a.rotations[0].track.times, doc.animations[0].rotations[0].track.times);
  EXPECT_EQ(a.translations[0].track.times, doc.animations[0].rotations[0].track.times);
  EXPECT_EQ(a.channels[0].input_accessor, a.channels[1].input_accessor);  // still shared
}

TEST(GltfWrite, FailuresAreCleanAndLeaveNothing) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  EXPECT_THROW(write(doc, dir / "out.fbx"), UsageError);
  EXPECT_THROW(write(doc, dir / "no" / "such" / "folder" / "out.glb"), OutputError);
  // A folder nobody can create files in, not even root.
  EXPECT_THROW(write(doc, "/proc/rotclean-test.glb"), OutputError);
  EXPECT_THROW(write(doc, "/proc/rotclean-test.gltf"), OutputError);
}

TEST(GltfWrite, ReadOnlyFolderIsACleanOutputError) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  fs::create_directory(dir / "ro");
  ::chmod((dir / "ro").c_str(), 0555);
  if (::access((dir / "ro").c_str(), W_OK) == 0) {
    ::chmod((dir / "ro").c_str(), 0755);
    GTEST_SKIP() << "running as a user who can write anywhere";
  }
  for (const char* name : {"out.glb", "out.gltf"}) {
    try {
      write(doc, dir / "ro" / name);
      ADD_FAILURE() << "wrote into a read-only folder";
    } catch (const OutputError& e) {
      EXPECT_NE(std::string(e.what()).find((dir / "ro" / name).string()), std::string::npos)
          << e.what();
    }
  }
  EXPECT_TRUE(fs::is_empty(dir / "ro"));
  ::chmod((dir / "ro").c_str(), 0755);
}

TEST(GltfWrite, OverwritesAtomicallyAndMemoryMatchesFile) {
  TempDir dir;
  Document doc = load(save(build(every_form(false)), dir / "in.glb"));
  write_bytes(dir / "out.glb", {1, 2, 3});
  write(doc, dir / "out.glb");
  EXPECT_EQ(read_bytes(dir / "out.glb"), write_glb_to_memory(doc));
  Document back = load_from_memory(write_glb_to_memory(doc), "mem.glb", dir.path);
  expect_same_animation_data(doc, back);
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir.path)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);  // in.glb, out.glb: no temporary left
}

}  // namespace
}  // namespace rotclean
