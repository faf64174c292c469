// `rotclean diff` from the command line: every mode and output on every bundled rig, the JSON
// names scripts read, agreement with `clean --report`, a file against itself, the table, and the
// exit codes of bad input (1) and bad usage (2).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "test_util.hpp"

namespace rotclean {
namespace {

using test::run_cli;
using test::testdata;

std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json read_json(const std::filesystem::path& p) {
  return nlohmann::json::parse(read_text(p));
}

const char* const kRigs[] = {"AnimatedCube/AnimatedCube.gltf",
                             "AnimatedMorphCube/AnimatedMorphCube.glb",
                             "AnimatedTriangle/AnimatedTriangle.gltf",
                             "BoxAnimated/BoxAnimated.gltf",
                             "CesiumMan/CesiumMan.glb",
                             "Fox/Fox.glb",
                             "InterpolationTest/InterpolationTest.glb",
                             "RecursiveSkeletons/RecursiveSkeletons.glb",
                             "RiggedFigure/RiggedFigure.glb",
                             "RiggedSimple/RiggedSimple.glb",
                             "SimpleSkin/SimpleSkin.gltf",
                             "SimpleSparseAccessor/SimpleSparseAccessor.gltf"};

TEST(DiffCli, EveryModeAndOutputOnEveryRig) {
  test::TempDir dir;
  for (const char* rig : kRigs) {
    for (const bool rate : {false, true}) {
      std::vector<std::string> args = {
          "diff",   testdata(rig).string(),    "--modes", "slerp,nlerp,step,squad",
          "--json", (dir / "d.json").string(), "--csv",   (dir / "d.csv").string(),
          "--svg",  (dir / "d.svg").string()};
      if (rate) args.insert(args.end(), {"--rate", "30"});
      const auto res = run_cli(args);
      ASSERT_EQ(res.exit_code, 0) << rig << "\n" << res.err;
      const auto j = read_json(dir / "d.json");
      for (const char* m : {"slerp", "nlerp", "step", "squad"}) {
        ASSERT_TRUE(j["modes"].contains(m)) << rig;
        EXPECT_GE(j["modes"][m]["max_angle_deg"].get<double>(), 0.0);
        EXPECT_GE(j["modes"][m]["max_object_mm"].get<double>(), 0.0);
      }
      // Played with their own keys, LINEAR channels lose nothing under slerp.
      if (!rate)
        for (const auto& a : j["animations"])
          for (const auto& ch : a["modes"]["slerp"]["channels"])
            if (ch["interpolation"] == "LINEAR") {
              EXPECT_EQ(ch["max_angle_deg"].get<double>(), 0.0) << rig;
            }
      const std::string csv = read_text(dir / "d.csv");
      EXPECT_EQ(csv.rfind("time,animation,node,mode,angle_deg,object_mm\n", 0), 0u) << rig;
      const std::string svg = read_text(dir / "d.svg");
      EXPECT_NE(svg.find("</svg>"), std::string::npos) << rig;
      if (std::filesystem::exists("/usr/bin/xmllint")) {  // well-formed XML
        const auto lint = test::run({"/usr/bin/xmllint", "--noout", (dir / "d.svg").string()});
        EXPECT_EQ(lint.exit_code, 0) << rig << "\n" << lint.err;
      }
      EXPECT_NE(res.out.find("worst node"), std::string::npos) << rig;
    }
  }
}

TEST(DiffCli, AgreesWithCleanReport) {
  test::TempDir dir;
  const auto src = testdata("Fox/Fox.glb").string();
  const auto out = (dir / "fox30.glb").string();
  const auto report = (dir / "r.json").string();
  auto res = run_cli({"clean", src, "-o", out, "--rate", "30", "--report", report, "--quiet"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto r = read_json(report);
  const double mm = r["totals"]["max_object_mm"].get<double>();
  const double deg = r["totals"]["max_angle_deg"].get<double>();
  ASSERT_GT(mm, 0.0);

  res = run_cli({"diff", src, out, "--json", (dir / "d.json").string(), "--quiet"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_TRUE(res.out.empty());
  const auto d = read_json(dir / "d.json");
  EXPECT_NEAR(d["overall"]["max_object_mm"].get<double>(), mm, 0.01 * mm);
  EXPECT_NEAR(d["overall"]["max_angle_deg"].get<double>(), deg, 0.01 * deg);

  res = run_cli({"diff", src, "--rate", "30", "--modes", "slerp", "--json",
                 (dir / "m.json").string(), "--quiet"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto m = read_json(dir / "m.json");
  EXPECT_NEAR(m["modes"]["slerp"]["max_object_mm"].get<double>(), mm, 0.01 * mm);
}

TEST(DiffCli, FileAgainstItselfIsZero) {
  test::TempDir dir;
  const auto src = testdata("RiggedFigure/RiggedFigure.glb").string();
  const auto res = run_cli({"diff", src, src, "--json", (dir / "d.json").string()});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  const auto d = read_json(dir / "d.json");
  EXPECT_EQ(d["overall"]["max_angle_deg"].get<double>(), 0.0);
  EXPECT_EQ(d["overall"]["max_object_mm"].get<double>(), 0.0);
  EXPECT_TRUE(d["structural"].empty());
  EXPECT_EQ(res.out.find("structural"), std::string::npos);
}

TEST(DiffCli, TopLimitsTheTable) {
  const auto src = testdata("Fox/Fox.glb").string();
  const auto res = run_cli({"diff", src, "--top", "3"});
  ASSERT_EQ(res.exit_code, 0) << res.err;
  EXPECT_NE(res.out.find("worst joints (3 of "), std::string::npos) << res.out;
  const auto pos = res.out.find("worst joints (");
  const std::string rows = res.out.substr(pos);
  EXPECT_EQ(std::count(rows.begin(), rows.end(), '\n'), 5);  // title, header, three rows
}

TEST(DiffCli, BadInputAndUsage) {
  test::TempDir dir;
  const auto rig = testdata("CesiumMan/CesiumMan.glb").string();
  auto res = run_cli({"diff", (dir / "missing.glb").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("missing.glb"), std::string::npos) << res.err;
  test::write_bytes(dir / "garbage.glb", {'g', 'l', 'T', 'F', 1, 2, 3});
  res = run_cli({"diff", rig, (dir / "garbage.glb").string()});
  EXPECT_EQ(res.exit_code, 1);
  EXPECT_NE(res.err.find("garbage.glb"), std::string::npos) << res.err;
  EXPECT_EQ(run_cli({"diff"}).exit_code, 2);
  EXPECT_EQ(run_cli({"diff", rig, "--modes", "slerp,cubic"}).exit_code, 2);
  EXPECT_EQ(run_cli({"diff", rig, "--rate", "-3"}).exit_code, 2);
  EXPECT_EQ(run_cli({"diff", rig, "--shell-mm", "0"}).exit_code, 2);
  res = run_cli({"diff", rig, rig, "--modes", "nlerp"});
  EXPECT_EQ(res.exit_code, 2);
  EXPECT_NE(res.err.find("--modes"), std::string::npos) << res.err;
  EXPECT_EQ(run_cli({"diff", rig, "--json", rig}).exit_code, 2);  // would overwrite the input
  EXPECT_EQ(run_cli({"diff", "--help"}).exit_code, 0);
}

}  // namespace
}  // namespace rotclean
