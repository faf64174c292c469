// The three.js judge's --pair-by-name (tools/threejs/compare.mjs), which tools/peers relies on to
// measure gltfpack's outputs: gltfpack adds, drops and reorders nodes, so pairing by traversal
// order compares different joints. Facts: a file against a copy with a node added in front is
// exactly 0 mm by name and not 0 by traversal order; a node the copy lacks is listed unpaired.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "gltf_builder.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;

fs::path judge_script() {
  return fs::path(ROTCLEAN_VALIDATOR).parent_path().parent_path() / "threejs" / "compare.mjs";
}

nlohmann::json judge(const fs::path& a, const fs::path& b, bool by_name) {
  std::vector<std::string> argv = {
      "node", judge_script().string(), a.string(), b.string(), "--rate", "100"};
  if (by_name) argv.push_back("--pair-by-name");
  const RunResult r = run(argv);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out, nullptr, false);
}

// root -> arm -> hand (0.1 apart along +y), the arm turning 90 degrees about z in 1 s; `extra`
// puts an unanimated node in front of them (as gltfpack's added root shifts the traversal),
// `hand` = false leaves the hand out.
fs::path arm(const fs::path& file, bool extra, bool hand) {
  Rig rig;
  if (extra) rig.nodes.push_back({.name = "extra", .translation = {1, 0, 0}, .joint = false});
  const int base = extra ? 1 : 0;
  rig.nodes.push_back({.name = "root", .joint = false});
  rig.nodes.push_back({.name = "arm", .parent = base, .translation = {0, 0.1f, 0}, .joint = false});
  if (hand)
    rig.nodes.push_back(
        {.name = "hand", .parent = base + 1, .translation = {0, 0.1f, 0}, .joint = false});
  ChannelSpec ch;
  ch.node = base + 1;
  ch.times = {0, 1};
  ch.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90)});
  rig.animations = {{.name = "wave", .channels = {ch}}};
  return save(build(rig), file);
}

TEST(ThreePairing, ByNameFindsMovedNodesAndListsMissingOnes) {
  TempDir dir;
  const fs::path a = arm(dir / "a.glb", false, true);
  const fs::path shifted = arm(dir / "shifted.glb", true, true);
  const nlohmann::json by_name = judge(a, shifted, true);
  ASSERT_TRUE(by_name.is_object());
  EXPECT_EQ(by_name["max_object_mm"].get<double>(), 0.0) << by_name.dump();
  EXPECT_TRUE(by_name["unpaired"].empty()) << by_name.dump();
  const nlohmann::json by_order = judge(a, shifted, false);
  ASSERT_TRUE(by_order.is_object());
  EXPECT_GT(by_order["max_object_mm"].get<double>(), 1.0) << "traversal pairs root with extra";

  const fs::path handless = arm(dir / "handless.glb", false, false);
  const nlohmann::json missing = judge(a, handless, true);
  ASSERT_TRUE(missing.is_object());
  EXPECT_EQ(missing["unpaired"], nlohmann::json::array({"hand"})) << missing.dump();
  EXPECT_EQ(missing["max_object_mm"].get<double>(), 0.0) << "the nodes both have agree";
}

}  // namespace
}  // namespace rotclean::test
