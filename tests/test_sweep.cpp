// `rotclean sweep`: the curve of rotation bytes against the error budget, on the bundled rigs.
// Facts asserted: each point is what a plain `clean --max-error-mm E` reports (byte for byte),
// every point's final check holds its budget, bytes fall as the budget grows, the JSON carries
// its stable names, the SVG parses as XML (Python's minidom, an independent parser), and nothing
// but the files asked for is written.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/sweep.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {
namespace fs = std::filesystem;
using test::run_cli;
using test::testdata;

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

const std::vector<double> kBudgets = {0.05, 0.1, 0.5, 2.0};

// The animated bundled rigs (AnimatedMorphCube has no rotation channel, SimpleSparseAccessor no
// animation: their curves are flat zeros, checked by SweepCli.RigWithoutRotationsIsAllZero).
const std::vector<std::string> kRigs = {"AnimatedCube/AnimatedCube.gltf",
                                        "AnimatedTriangle/AnimatedTriangle.gltf",
                                        "BoxAnimated/BoxAnimated.gltf",
                                        "CesiumMan/CesiumMan.glb",
                                        "Fox/Fox.glb",
                                        "InterpolationTest/InterpolationTest.glb",
                                        "RecursiveSkeletons/RecursiveSkeletons.glb",
                                        "RiggedFigure/RiggedFigure.glb",
                                        "RiggedSimple/RiggedSimple.glb",
                                        "SimpleSkin/SimpleSkin.gltf"};

class SweepRig : public ::testing::TestWithParam<std::string> {};

TEST_P(SweepRig, EachPointHoldsItsBudgetBytesFallAndTheTenthMatchesClean) {
  test::TempDir dir;
  const std::string rig = testdata(GetParam()).string();
  const fs::path json = dir / "sweep.json";
  const auto r = run_cli({"sweep", rig, "--errors", "2,0.5,0.1,0.05", "--json", json.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("budget mm"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(json);
  for (const char* key :
       {"input", "options", "channels", "rotation_bytes_in", "keys_in", "warnings", "points"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_FALSE(j["options"].contains("max_error_mm")) << "each point has its own";
  EXPECT_EQ(j["options"]["player"], "slerp");
  ASSERT_EQ(j["points"].size(), kBudgets.size());

  // RecursiveSkeletons repeats one animation over many skeletons: the writer stores identical
  // accessors once, and the per-track choice of storage does not see that sharing, so a looser
  // budget can pick different storages for tracks that were identical and store more (228 B at
  // 0.1 mm, 240 B at 0.5 mm, 264 B at 2 mm). Everywhere else the curve never rises.
  const bool shared = GetParam().starts_with("RecursiveSkeletons");
  std::size_t previous = 0;
  for (std::size_t i = 0; i < kBudgets.size(); ++i) {
    const nlohmann::json& p = j["points"][i];
    for (const char* key : {"max_error_mm", "rotation_bytes_out", "ratio", "keys_out", "encodings",
                            "constant", "dropped", "max_object_mm", "nodes_over_budget", "seconds"})
      EXPECT_TRUE(p.contains(key)) << key;
    const double budget = p["max_error_mm"].get<double>();
    EXPECT_DOUBLE_EQ(budget, kBudgets[i]) << "sorted ascending";
    EXPECT_LE(p["max_object_mm"].get<double>(), budget) << budget;
    EXPECT_EQ(p["nodes_over_budget"], 0) << budget;
    std::size_t stored = p["dropped"].get<std::size_t>();
    for (const auto& [name, n] : p["encodings"].items()) stored += n.get<std::size_t>();
    EXPECT_EQ(stored, j["channels"].get<std::size_t>()) << "every channel stored one way";
    const auto bytes = p["rotation_bytes_out"].get<std::size_t>();
    if (i > 0 && !shared) {
      EXPECT_LE(bytes, previous) << "at " << budget << " mm";
    } else if (i > 0) {
      EXPECT_LE(double(bytes), 1.2 * double(previous)) << "at " << budget << " mm";
    }
    previous = bytes;
  }

  // The 0.1 mm point is what `rotclean clean` (default budget) reports, byte for byte.
  const auto c = run_cli({"clean", rig, "-o", (dir / "out.glb").string(), "--report", "-"});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const nlohmann::json totals = nlohmann::json::parse(c.out)["totals"];
  const nlohmann::json& tenth = j["points"][1];
  EXPECT_EQ(tenth["rotation_bytes_out"], totals["rotation_bytes_out"]);
  EXPECT_EQ(tenth["keys_out"], totals["keys_out"]);
  EXPECT_EQ(tenth["max_object_mm"], totals["max_object_mm"]);
  EXPECT_EQ(j["rotation_bytes_in"], totals["rotation_bytes_in"]);
  EXPECT_EQ(j["keys_in"], totals["keys_in"]);
}

INSTANTIATE_TEST_SUITE_P(Bundled, SweepRig, ::testing::ValuesIn(kRigs),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return test::rig_param_name(info.param);
                         });

TEST(SweepCli, SvgIsWellFormedXmlWithOneMarkerPerBudgetAndTheTitle) {
  test::TempDir dir;
  const fs::path svg = dir / "curve.svg";
  const auto r = run_cli({"sweep", testdata("CesiumMan/CesiumMan.glb").string(), "-q", "--svg",
                          svg.string(), "--title", "Walk <cycle> & more"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << "-q prints no table";
  // Python's minidom parses it (an XML parser independent of the writer), and counts markers.
  const auto py = test::run(
      {"python3", "-c",
       "import sys, xml.dom.minidom as m\n"
       "d = m.parse(sys.argv[1])\n"
       "assert d.documentElement.tagName == 'svg'\n"
       "print(len(d.getElementsByTagName('circle')), len(d.getElementsByTagName('polyline')))\n"
       "print(''.join(t.firstChild.data for t in d.getElementsByTagName('text')[:1]))\n",
       svg.string()});
  ASSERT_EQ(py.exit_code, 0) << py.err;
  EXPECT_EQ(py.out, "8 1\nWalk <cycle> & more\n") << "8 default budgets, one curve";
}

TEST(SweepCli, WritesNothingButTheFilesAskedForAndLeavesTheInput) {
  test::TempDir dir;
  const fs::path in = dir / "CesiumMan.glb";
  fs::copy_file(testdata("CesiumMan/CesiumMan.glb"), in);
  const auto before = test::read_bytes(in);
  auto r = run_cli({"sweep", in.string(), "--errors", "0.1,1", "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 1);
  r = run_cli({"sweep", in.string(), "--errors", "1", "--json", (dir / "s.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 2);
  r = run_cli({"sweep", in.string(), "--svg", in.string()});
  EXPECT_EQ(r.exit_code, 2) << "an output over the input is a usage error";
  EXPECT_EQ(test::read_bytes(in), before);
}

TEST(SweepCli, RigWithoutRotationsIsAllZero) {
  test::TempDir dir;
  const fs::path json = dir / "s.json";
  const auto r = run_cli({"sweep", testdata("AnimatedMorphCube/AnimatedMorphCube.glb").string(),
                          "--errors", "0.1,1", "--json", json.string(), "-q"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = read_json(json);
  EXPECT_EQ(j["channels"], 0);
  for (const auto& p : j["points"]) EXPECT_EQ(p["rotation_bytes_out"], 0);
}

TEST(Sweep, BudgetsAreSortedOnceAndMustBePositive) {
  const Document doc = load(testdata("RiggedSimple/RiggedSimple.glb"));
  const std::vector<double> budgets = {1.0, 0.1, 1.0};
  const SweepResult r = sweep(doc, CleanOptions{}, budgets);
  ASSERT_EQ(r.points.size(), 2u);
  EXPECT_EQ(r.points[0].max_error_mm, 0.1);
  EXPECT_EQ(r.points[1].max_error_mm, 1.0);
  EXPECT_GE(r.points[0].rotation_bytes_out, r.points[1].rotation_bytes_out);
  EXPECT_EQ(doc.animations[0].rotations[0].encoding, Encoding::Float) << "the input is a copy";
  for (const std::vector<double>& bad : {std::vector<double>{}, {0.1, 0.0}, {-1.0}})
    EXPECT_THROW(sweep(doc, CleanOptions{}, bad), UsageError);
}

}  // namespace
}  // namespace rotclean
