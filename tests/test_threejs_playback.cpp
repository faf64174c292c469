// A real web player as the judge: three.js's GLTFLoader + AnimationMixer play each cleaned rig
// against its original (tools/threejs/compare.mjs), and the error three.js sees must be what
// rotclean's report claims. Independent of rotclean's own sampling, FK and metric code.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "test_util.hpp"

namespace rotclean::test {
namespace {

namespace fs = std::filesystem;

struct Rig {
  const char* file;
};

const Rig kRigs[] = {
    {"CesiumMan/CesiumMan.glb"},
    {"Fox/Fox.glb"},
    {"RiggedFigure/RiggedFigure.glb"},
    {"RiggedSimple/RiggedSimple.glb"},
    {"InterpolationTest/InterpolationTest.glb"},
    {"RecursiveSkeletons/RecursiveSkeletons.glb"},
    {"SimpleSkin/SimpleSkin.gltf"},
    {"AnimatedCube/AnimatedCube.gltf"},
    {"BoxAnimated/BoxAnimated.gltf"},
};

fs::path compare_script() {
  return fs::path(ROTCLEAN_VALIDATOR).parent_path().parent_path() / "threejs" / "compare.mjs";
}

nlohmann::json three_compare(const fs::path& a, const fs::path& b) {
  // --normalize-original: the source as the spec means it (unit rotations; SimpleSkin has keys
  // a few 1e-4 off). The cleaned file is played exactly as three.js plays it: keys as decoded,
  // never renormalized, so a key's length error is part of the error measured.
  RunResult r = run({"node", compare_script().string(), a.string(), b.string(), "--rate", "1000",
                     "--normalize-original"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out << r.err;
  return j;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in, nullptr, false);
}

class ThreePlayback : public ::testing::TestWithParam<Rig> {};

// --rate source only normalizes and fixes signs: three.js must play the output exactly as the
// original (float noise only), and the report must say so.
TEST_P(ThreePlayback, SourceRateIsInvisibleToThreeJs) {
  TempDir tmp;
  fs::path in = testdata(GetParam().file);
  fs::path out = tmp / ("out" + in.extension().string());
  fs::path report = tmp / "report.json";
  RunResult r =
      run_cli({"clean", in.string(), "-o", out.string(), "--rate", "source", "--no-reduce",
               "--quantize", "float", "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto three = three_compare(in, out);
  // Float noise only, with one caveat: three.js slerps the source's keys as stored, and some rigs
  // (SimpleSkin) have keys a few 1e-4 off unit length, whose interpolated path differs from the
  // slerp of the normalized keys by up to ~0.005 degrees between keys.
  EXPECT_LE(three["max_object_mm"].get<double>(), 0.01) << three.dump();
  EXPECT_LE(three["max_angle_deg"].get<double>(), 0.01) << three.dump();
  auto rep = read_json(report);
  ASSERT_FALSE(rep.is_discarded());
  // The written float keys are played as decoded, so their own lengths count (rounding, |q|^2
  // off 1 by up to ~2.4e-7, and the source's own keys within 1e-3 of unit, which a clean keeps).
  // Where every written track is the source's own, the report's errors are a proven bound
  // (README): never below what three.js shows, and still float noise (Fox's long levers: 0.03 mm).
  // The judge also normalizes the original's rest rotations, which both files store alike (one of
  // InterpolationTest's is 1e-7 off unit: 6e-6 mm): that much is the judge's alone.
  const auto& totals = rep["totals"];
  if (totals["errors_bounded"].get<bool>()) {
    EXPECT_GE(totals["max_object_mm"].get<double>(), three["max_object_mm"].get<double>() - 1e-5);
    EXPECT_GE(totals["max_angle_deg"].get<double>(), three["max_angle_deg"].get<double>() - 1e-9);
  }
  EXPECT_LE(totals["max_object_mm"].get<double>(), 0.05);
}

// Resampled at 30 Hz the output really differs; the report's max object-space error must be the
// one three.js measures on a 1 kHz grid (within 5% or 0.005 mm: the grids differ).
TEST_P(ThreePlayback, ResampledErrorMatchesWhatThreeJsSees) {
  TempDir tmp;
  fs::path in = testdata(GetParam().file);
  fs::path out = tmp / "out.glb";
  fs::path report = tmp / "report.json";
  RunResult r = run_cli({"clean", in.string(), "-o", out.string(), "--rate", "30", "--no-reduce",
                         "--quantize", "float", "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto three = three_compare(in, out);
  auto rep = read_json(report);
  ASSERT_FALSE(rep.is_discarded());
  double claimed = rep["totals"]["max_object_mm"].get<double>();
  double seen = three["max_object_mm"].get<double>();
  EXPECT_NEAR(claimed, seen, std::max(0.005, 0.05 * seen)) << three.dump();
}

// The default (reduce + quantize within 0.1 mm): three.js, playing the compressed file against
// the original on a 1 kHz grid, sees the budget held (up to its own float32 arithmetic) and the
// error the report states.
TEST_P(ThreePlayback, DefaultCompressionHoldsTheBudgetInThreeJs) {
  TempDir tmp;
  fs::path in = testdata(GetParam().file);
  fs::path out = tmp / "out.glb";
  fs::path report = tmp / "report.json";
  RunResult r =
      run_cli({"clean", in.string(), "-o", out.string(), "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto three = three_compare(in, out);
  auto rep = read_json(report);
  ASSERT_FALSE(rep.is_discarded());
  const double claimed = rep["totals"]["max_object_mm"].get<double>();
  const double seen = three["max_object_mm"].get<double>();
  EXPECT_LE(claimed, 0.1);
  EXPECT_LE(seen, 0.105) << three.dump();
  // Issue 11: the judge and the report agree within 5 % (or float noise, 0.003 mm).
  EXPECT_NEAR(claimed, seen, std::max(0.003, 0.05 * seen)) << three.dump();
}

// Issue 11 section 2: at 0.0546 mm (what three.js sees of CesiumMan after `gltfpack -af 0`, which
// stores every key in 16 bits) the equal split gives the torso and hip joints tolerances under
// the 16-bit step, and they stayed float (4 tracks, 9,012 B against gltfpack's 7,488 B). The
// float rescue gives such a track the tolerance its 16-bit keys need, paid by the chains that go
// over: the judge must still see the budget held.
TEST(ThreePlaybackBudget, TightBudgetRescuesFloatTracksAndHoldsInThreeJs) {
  TempDir tmp;
  const fs::path in = testdata("CesiumMan/CesiumMan.glb");
  const fs::path out = tmp / "out.glb";
  const fs::path report = tmp / "report.json";
  RunResult r = run_cli({"clean", in.string(), "-o", out.string(), "--max-error-mm", "0.0546",
                         "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto rep = read_json(report);
  ASSERT_FALSE(rep.is_discarded());
  int floats = 0;
  for (const auto& ch : rep["animations"][0]["channels"])
    floats += ch["encoding_out"].get<std::string>() == "float";
  EXPECT_LE(floats, 1) << "float tracks left under the 16-bit step";
  EXPECT_LT(rep["animations"][0]["rotation_bytes_out"].get<double>(), 8100.0);
  const double seen = three_compare(in, out)["max_object_mm"].get<double>();
  EXPECT_LE(seen, 0.0546 * 1.05);
  EXPECT_NEAR(rep["totals"]["max_object_mm"].get<double>(), seen, std::max(0.003, 0.05 * seen));
}

INSTANTIATE_TEST_SUITE_P(Rigs, ThreePlayback, ::testing::ValuesIn(kRigs), [](const auto& info) {
  std::string n = fs::path(info.param.file).stem().string();
  return n;
});

}  // namespace
}  // namespace rotclean::test
