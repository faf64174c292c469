// The bound as three.js plays the file, on the rig that breaks it for a metric that normalizes:
// a 2 m chain whose rotations sit at quarter and half turns, with STEP and LINEAR tracks. A
// normalized-byte quarter turn decodes to length 1.0022 and three.js applies it as it is (the
// matrix I + |q|^2 (R - I)), so a metric that normalizes keys misses millimetres at the tip.
// Every encoding is forced in turn, from float and from byte sources, and three.js
// (tools/threejs/compare.mjs, never renormalizing the cleaned file) is the judge.
#include <gtest/gtest.h>

#include <fstream>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include "gltf_builder.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {

namespace fs = std::filesystem;

constexpr int kJoints = 11;        // 10 bones of 0.2 m: the tip is 2 m from the root
constexpr double kBudgetMm = 0.1;  // clean's default --max-error-mm

glm::quat from_xyzw(const std::array<float, 4>& q) { return glm::quat(q[3], q[0], q[1], q[2]); }
std::array<float, 4> to_xyzw(const glm::quat& q) { return {q.x, q.y, q.z, q.w}; }

// Rest rotations that quantize badly: quarter turns about z and x, and half turns about x.
glm::quat rest_of(int joint) {
  switch (joint % 3) {
    case 0:
      return from_xyzw(rot_xyzw({0, 0, 1}, 90));
    case 1:
      return from_xyzw(rot_xyzw({1, 0, 0}, 180));
    default:
      return from_xyzw(rot_xyzw({1, 0, 0}, 90));
  }
}

// Even joints: LINEAR, 30 Hz for 1 s, a 10-degree sway about the rest. Odd joints: STEP, six
// holds alternating between the rest and a 5-degree offset from it.
ChannelSpec track_of(int joint, int component_type) {
  ChannelSpec ch;
  ch.node = joint;
  ch.output.component_type = component_type;
  const glm::quat rest = rest_of(joint);
  std::vector<std::array<float, 4>> keys;
  if (joint % 2 == 0) {
    for (int k = 0; k <= 30; ++k) {
      const float t = float(k) / 30.0f;
      ch.times.push_back(t);
      const float deg = 10.0f * std::sin(6.2831853f * t + float(joint));
      keys.push_back(to_xyzw(rest * from_xyzw(rot_xyzw({0, 1, 1}, deg))));
    }
  } else {
    ch.interpolation = "STEP";
    for (int k = 0; k < 6; ++k) {
      ch.times.push_back(0.2f * float(k));
      keys.push_back(to_xyzw(k % 2 ? rest * from_xyzw(rot_xyzw({1, 1, 0}, 5)) : rest));
    }
    ch.times.back() = 1.0f;
  }
  ch.values = flat(keys);
  return ch;
}

fs::path tall_chain(const fs::path& dir, int component_type) {
  Rig rig;
  RigAnimation anim{.name = "sway", .channels = {}};
  for (int i = 0; i < kJoints; ++i) {
    RigNode node;
    node.name = "joint" + std::to_string(i);
    node.parent = i - 1;
    if (i > 0) node.translation = {0, 0.2f, 0};
    node.rotation = to_xyzw(rest_of(i));
    rig.nodes.push_back(node);
    anim.channels.push_back(track_of(i, component_type));
  }
  rig.animations = {anim};
  fs::create_directories(dir);
  return save(build(rig), dir / "tall.glb");
}

nlohmann::json three_compare(const fs::path& a, const fs::path& b) {
  const fs::path script =
      fs::path(ROTCLEAN_VALIDATOR).parent_path().parent_path() / "threejs" / "compare.mjs";
  RunResult r = run(
      {"node", script.string(), a.string(), b.string(), "--rate", "1000", "--normalize-original"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out, nullptr, false);
}

struct Case {
  const char* name;
  int source_type;                 // how the source file stores its rotations
  std::vector<std::string> flags;  // clean's compression flags
};

const Case kCases[] = {
    {"FloatAuto", kFloatComponent, {}},
    {"FloatForce16", kFloatComponent, {"--quantize", "16"}},
    {"FloatForce8", kFloatComponent, {"--quantize", "8"}},
    {"FloatNoReduce8", kFloatComponent, {"--no-reduce", "--quantize", "8"}},
    {"FloatMeshopt", kFloatComponent, {"--meshopt"}},
    {"FloatBothPlayers", kFloatComponent, {"--player", "both", "--quantize", "8"}},
    {"BytesAuto", kByteNormalized, {}},
    {"BytesForce8", kByteNormalized, {"--quantize", "8"}},
    {"ShortsAuto", kShortNormalized, {}},
    {"BytesLossless", kByteNormalized, {"--no-reduce", "--quantize", "float"}},
};

class ThreeLengths : public ::testing::TestWithParam<Case> {};

// three.js plays the cleaned file within the budget, and the report states what it sees.
TEST_P(ThreeLengths, TallChainHoldsTheBudgetInThreeJs) {
  TempDir tmp;
  const fs::path in = tall_chain(tmp.path, GetParam().source_type);
  ASSERT_EQ(validate(in).errors, 0);
  const fs::path out = tmp / "out.glb", report = tmp / "report.json";
  std::vector<std::string> args = {"clean",    in.string(),     "-o",     out.string(),
                                   "--report", report.string(), "--quiet"};
  args.insert(args.end(), GetParam().flags.begin(), GetParam().flags.end());
  RunResult r = run_cli(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(validate(out).errors, 0);

  const nlohmann::json three = three_compare(in, out);
  ASSERT_FALSE(three.is_discarded());
  std::ifstream rf(report);
  const nlohmann::json rep = nlohmann::json::parse(rf, nullptr, false);
  ASSERT_FALSE(rep.is_discarded());
  const double claimed = rep["totals"]["max_object_mm"].get<double>();
  const double seen = three["max_object_mm"].get<double>();
  EXPECT_LE(claimed, kBudgetMm);
  // three.js computes in float32 matrices: a few 1e-4 mm of its own noise at 2 m.
  EXPECT_LE(seen, kBudgetMm * 1.02) << three.dump();
  EXPECT_NEAR(claimed, seen, std::max(0.003, 0.05 * seen)) << three.dump();
}

INSTANTIATE_TEST_SUITE_P(Encodings, ThreeLengths, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

// The rig really is the trap: its byte keys, applied as decoded, move the tip by millimetres
// although every one points within 0.5 degrees of its float original. (Without this, the test
// above could pass on a rig where length errors do not matter.)
TEST(ThreeLengths, ByteQuarterTurnsMoveTheTipByMillimetres) {
  TempDir tmp;
  const fs::path floats = tall_chain(tmp.path / "f", kFloatComponent);
  const fs::path bytes = tall_chain(tmp.path / "b", kByteNormalized);
  const nlohmann::json three = three_compare(floats, bytes);
  ASSERT_FALSE(three.is_discarded());
  EXPECT_GT(three["max_object_mm"].get<double>(), 5.0) << three.dump();
  EXPECT_LT(three["max_angle_deg"].get<double>(), 1.0) << three.dump();
}

}  // namespace
}  // namespace rotclean::test
