// rotclean_gen (tools/gen): the synthetic mocap clips that the benchmarks and peers.sh time must
// be valid glTF (the Khronos validator), have exactly the key count their options ask for, carry
// the defects they promise (sign flips, slightly non-unit keys), and be byte-identical for a seed.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace rotclean;

namespace {

fs::path gen_path() { return test::cli_path().parent_path() / "rotclean_gen"; }

test::RunResult gen(std::vector<std::string> args) {
  args.insert(args.begin(), gen_path().string());
  return test::run(args);
}

float dot4(const glm::quat& a, const glm::quat& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
}

}  // namespace

TEST(Gen, WritesAValidClipWithTheAskedKeyCount) {
  test::TempDir dir;
  const fs::path out = dir / "g.glb";
  const auto r =
      gen({"--joints", "7", "--rate", "30", "--seconds", "2", "--seed", "3", "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("7 joints, 427 rotation keys"), std::string::npos) << r.out;  // 7 * 61
  const auto v = test::validate(out);
  EXPECT_EQ(v.errors, 0) << v.raw;
  EXPECT_EQ(v.warnings, 0) << v.raw;

  const Document doc = load(out);
  ASSERT_EQ(doc.nodes.size(), 7u);
  EXPECT_EQ(doc.nodes[3].parent, 1);  // a binary tree: parent (i - 1) / 2
  ASSERT_EQ(doc.animations.size(), 1u);
  const Animation& a = doc.animations[0];
  ASSERT_EQ(a.rotations.size(), 7u);
  EXPECT_FLOAT_EQ(a.end, 2.0f);
  for (const auto& rc : a.rotations) EXPECT_EQ(rc.source_keys, 61u);
  // Bones of 5-15 cm (the root's offset is its height above the ground).
  EXPECT_NEAR(doc.nodes[0].translation.y, 0.95f, 1e-6);
  for (std::size_t i = 1; i < doc.nodes.size(); ++i) {
    const float len = glm::length(doc.nodes[i].translation);
    EXPECT_GE(len, 0.05f - 1e-6f);
    EXPECT_LE(len, 0.15f + 1e-6f);
  }
  // The root walks at 0.8 m/s along x, as a LINEAR track.
  ASSERT_EQ(a.translations.size(), 1u);
  const Vec3Track& tr = a.translations[0].track;
  EXPECT_EQ(tr.interpolation, Interpolation::Linear);
  EXPECT_NEAR(tr.values.back().x, 1.6f, 1e-5);
  EXPECT_NEAR(tr.values[30].x, 0.8f, 1e-5);
}

TEST(Gen, KeysHaveSignFlipsAndSlightlyNonUnitLengths) {
  test::TempDir dir;
  const fs::path out = dir / "g.glb";
  ASSERT_EQ(
      gen({"--joints", "4", "--rate", "120", "--seconds", "10", "-o", out.string()}).exit_code, 0);
  const Document doc = load(out);
  std::size_t flips = 0, off_unit = 0, keys = 0;
  for (const auto& rc : doc.animations.at(0).rotations) {
    const auto& v = rc.track.values;
    for (std::size_t k = 0; k < v.size(); ++k) {
      ++keys;
      const double len = std::sqrt(double(dot4(v[k], v[k])));
      EXPECT_NEAR(len, 1.0, 1.5e-4);
      if (std::fabs(len - 1.0) > 5e-5) ++off_unit;
      if (k > 0 && dot4(v[k - 1], v[k]) < 0) ++flips;
    }
  }
  EXPECT_EQ(keys, 4u * 1201u);
  // A flip every 97 keys makes two negative dots (into and out of the flipped key).
  EXPECT_NEAR(double(flips), 2.0 * keys / 97.0, 12.0);
  EXPECT_GE(off_unit, 4u);  // about one key in 1009
  EXPECT_LE(off_unit, 8u);
}

TEST(Gen, SameSeedSameBytesOtherSeedOtherBytes) {
  test::TempDir dir;
  const std::vector<std::string> base = {"--joints", "9", "--rate", "60", "--seconds", "1.5"};
  auto make = [&](const std::string& name, const std::string& seed) {
    std::vector<std::string> args = base;
    args.insert(args.end(), {"--seed", seed, "-o", (dir / name).string()});
    EXPECT_EQ(gen(args).exit_code, 0);
    return test::read_bytes(dir / name);
  };
  const auto a = make("a.glb", "5"), b = make("b.glb", "5"), c = make("c.glb", "6");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(Gen, BadOptionsFailWithAMessageAndWriteNothing) {
  test::TempDir dir;
  const fs::path out = dir / "g.glb";
  const auto r = gen({"--joints", "0", "-o", out.string()});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--joints"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  const auto big =
      gen({"--joints", "1000", "--rate", "1000", "--seconds", "1000", "-o", out.string()});
  EXPECT_NE(big.exit_code, 0);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Gen, RoundtripLoadsAndWritesThroughTheLibrary) {
  test::TempDir dir;
  const fs::path in = dir / "g.glb", out = dir / "rt.glb";
  ASSERT_EQ(gen({"--joints", "3", "--seconds", "1", "-o", in.string()}).exit_code, 0);
  const auto r = gen({"--roundtrip", in.string(), out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Document a = load(in), b = load(out);
  ASSERT_EQ(b.animations.at(0).rotations.size(), 3u);
  EXPECT_EQ(a.animations[0].rotations[2].track.values, b.animations[0].rotations[2].track.values);
  EXPECT_EQ(test::validate(out).errors, 0);
  const auto missing = gen({"--roundtrip", (dir / "none.glb").string(), (dir / "x.glb").string()});
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("none.glb"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
}
