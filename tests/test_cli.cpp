// The rotclean command line as a user meets it: exit codes (0 ok, 1 bad input / failed output,
// 2 usage), messages on stderr naming the file, no output file after a failure, the input never
// touched, and the JSON report's stable names.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "gltf_builder.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/version.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {
namespace fs = std::filesystem;
using test::run_cli;

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

// A 30 Hz LINEAR rotation track, 30 degrees per key about z, with keys 2 and 3 stored negated
// (2 sign flips: into and out of the negated pair) and key 5 of length 1.2.
fs::path flipped_rig(const fs::path& file) {
  test::Rig rig = test::chain(2);
  test::ChannelSpec ch;
  ch.node = 1;
  std::vector<std::array<float, 4>> keys;
  for (int k = 0; k < 6; ++k) {
    ch.times.push_back(float(k) / 30.0f);
    auto q = test::rot_xyzw({0, 0, 1}, 30.0f * float(k));
    if (k == 2 || k == 3)
      for (float& c : q) c = -c;
    if (k == 5)
      for (float& c : q) c *= 1.2f;
    keys.push_back(q);
  }
  ch.values = test::flat(keys);
  rig.animations = {{.name = "wave", .channels = {ch}}};
  return test::save(test::build(rig), file);
}

TEST(Cli, VersionPrintsTheVersion) {
  const auto r = run_cli({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out, std::string("rotclean ") + kVersion + "\n");
  EXPECT_EQ(std::string(kVersion), "0.1.0");
}

TEST(Cli, HelpListsEveryCommandAndExitsZero) {
  const auto r = run_cli({"--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* cmd : {"clean", "info", "diff", "batch", "--version"})
    EXPECT_TRUE(contains(r.out, cmd)) << cmd << "\n" << r.out;
}

TEST(Cli, CommandHelpListsItsFlagsAndExitsZero) {
  const auto r = run_cli({"clean", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* flag : {"--output", "--rate", "--interp", "--report", "--quiet", "--strict",
                           "--shell-mm", "--in-place"})
    EXPECT_TRUE(contains(r.out, flag)) << flag << "\n" << r.out;
  const auto info = run_cli({"info", "--help"});
  EXPECT_EQ(info.exit_code, 0);
  EXPECT_TRUE(contains(info.out, "--json")) << info.out;
}

TEST(Cli, NoCommandPrintsHelpAndExitsTwo) {
  const auto r = run_cli({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.out + r.err, "clean")) << r.out << r.err;
}

TEST(Cli, UsageErrorsExitTwo) {
  test::TempDir dir;
  const std::string in = test::testdata("CesiumMan/CesiumMan.glb").string();
  const std::string out = (dir / "out.glb").string();
  const std::vector<std::vector<std::string>> cases = {
      {"--bogus"},
      {"frobnicate"},
      {"clean", in, "-o", out, "--bogus"},
      {"clean", in},  // no -o and no --in-place
      {"clean", "-o", out},
      {"clean", in, "-o", out, "--rate", "abc"},
      {"clean", in, "-o", out, "--rate", "0"},
      {"clean", in, "-o", out, "--rate", "-30"},
      {"clean", in, "-o", out, "--rate", "nan"},
      {"clean", in, "-o", out, "--interp", "cubic"},
      {"clean", in, "-o", out, "--shell-mm", "0"},
      {"info"},
  };
  for (const auto& args : cases) {
    const auto r = run_cli(args);
    std::string joined;
    for (const auto& a : args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << joined;
    EXPECT_FALSE(fs::exists(out)) << joined;
  }
}

// Every numeric flag of every command answers a bad value in words, on one short line that names
// the flag and the unit (CLI11's own answer printed the range of a double in 300 digits).
TEST(Cli, NumericFlagsSayWhatTheyWantInWords) {
  test::TempDir dir;
  const std::string in = test::testdata("RiggedSimple/RiggedSimple.glb").string();
  const std::string out = (dir / "out.glb").string();
  struct Case {
    std::vector<std::string> args;
    std::string flag, words;
  };
  const std::vector<std::string> clean = {"clean", in, "-o", out};
  const std::vector<std::string> diff = {"diff", in};
  const std::vector<std::string> batch = {"batch", in, "-o", (dir / "b").string()};
  const std::vector<std::string> sweep = {"sweep", in};
  auto with = [](std::vector<std::string> base, std::vector<std::string> more) {
    base.insert(base.end(), more.begin(), more.end());
    return base;
  };
  std::vector<Case> cases;
  for (const auto& base : {clean, batch, sweep}) {
    cases.push_back(
        {with(base, {"--shell-mm", "0"}), "--shell-mm", "positive number of millimetres"});
    cases.push_back({with(base, {"--rate", "-30"}), "--rate", "positive number of Hz"});
    cases.push_back({with(base, {"--joint-error", "foot=-1"}), "--joint-error", "millimetres"});
  }
  for (const auto& base : {clean, batch})
    for (const char* v : {"-1", "0", "abc", "nan", "1e999", "0.1mm"})
      cases.push_back({with(base, {"--max-error-mm", v}), "--max-error-mm",
                       "must be a positive number of millimetres"});
  cases.push_back({with(diff, {"--shell-mm", "-2"}), "--shell-mm", "millimetres"});
  cases.push_back({with(diff, {"--rate", "fast"}), "--rate", "Hz"});
  cases.push_back({with(diff, {"--grid-hz", "-1"}), "--grid-hz", "positive number of Hz"});
  cases.push_back({with(diff, {"--top", "1.5"}), "--top", "whole number of joints"});
  cases.push_back({with(diff, {"--top", "-1"}), "--top", "whole number of joints"});
  cases.push_back({with(clean, {"--joint-error", std::string(300, 'x') + "=-1"}), "--joint-error",
                   "millimetres"});  // a long value is cut, the line stays short
  cases.push_back({with(batch, {"--jobs", "two"}), "--jobs", "whole number of files"});
  cases.push_back({with(batch, {"--shard", "0/4"}), "--shard", "K/N with 1 <= K <= N"});
  cases.push_back(
      {with(sweep, {"--errors", "0.1,-1"}), "--errors", "positive numbers of millimetres"});
  cases.push_back({with(sweep, {"--errors", "0.1,,1"}), "--errors", "millimetres"});
  cases.push_back({with(sweep, {"--max-error-mm", "0.1"}), "--max-error-mm", ""});  // not a flag
  for (const Case& c : cases) {
    const auto r = run_cli(c.args);
    std::string joined;
    for (const auto& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.err;
    const std::string first = r.err.substr(0, r.err.find('\n'));
    EXPECT_LT(first.size(), 120u) << joined << "\n" << first;
    EXPECT_TRUE(contains(first, c.flag)) << joined << "\n" << first;
    EXPECT_TRUE(contains(first, c.words)) << joined << "\n" << first;
    EXPECT_FALSE(fs::exists(out)) << joined;
  }
}

TEST(Cli, OutputEqualToInputIsRefusedAndTheInputIsUnchanged) {
  test::TempDir dir;
  fs::create_directory(dir / "sub");
  const fs::path in = dir / "sub" / "CesiumMan.glb";
  fs::copy_file(test::testdata("CesiumMan/CesiumMan.glb"), in);
  const auto before = test::read_bytes(in);
  for (const fs::path& out : {in, dir.path / "sub" / ".." / "sub" / "CesiumMan.glb"}) {
    const auto r = run_cli({"clean", in.string(), "-o", out.string()});
    EXPECT_EQ(r.exit_code, 2) << out;
    EXPECT_TRUE(contains(r.err, "rotclean: error: ")) << r.err;
    EXPECT_TRUE(contains(r.err, "--in-place")) << r.err;
  }
  EXPECT_EQ(test::read_bytes(in), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir / "sub"), fs::directory_iterator{}), 1);

  const auto r = run_cli({"clean", in.string(), "--in-place", "--quiet"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NO_THROW(load(in));
}

TEST(Cli, BadInputExitsOneNamesTheFileAndWritesNothing) {
  test::TempDir dir;
  const fs::path garbage = dir / "garbage.glb";
  test::write_bytes(garbage,
                    {'g', 'l', 'T', 'F', 2, 0, 0, 0, 0xff, 0xff, 0, 0, 'n', 'o', 'p', 'e'});
  const fs::path truncated = dir / "truncated.glb";
  auto bytes = test::read_bytes(test::testdata("CesiumMan/CesiumMan.glb"));
  bytes.resize(bytes.size() / 3);
  test::write_bytes(truncated, bytes);
  const fs::path missing = dir / "missing.glb";
  for (const fs::path& in : {garbage, truncated, missing}) {
    const fs::path out = dir / ("out-" + in.filename().string());
    const auto r = run_cli({"clean", in.string(), "-o", out.string()});
    EXPECT_EQ(r.exit_code, 1) << in << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("rotclean: error: ", 0), 0u) << r.err;
    EXPECT_TRUE(contains(r.err, in.string())) << r.err;
    EXPECT_FALSE(fs::exists(out)) << out;
    EXPECT_TRUE(r.out.empty()) << r.out;
    const auto info = run_cli({"info", in.string()});
    EXPECT_EQ(info.exit_code, 1) << in;
    EXPECT_TRUE(contains(info.err, in.string())) << info.err;
  }
  // Only the inputs remain: no temporary files left behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 2);
}

TEST(Cli, ReportJsonHasTheStableTotals) {
  test::TempDir dir;
  const fs::path in = test::testdata("CesiumMan/CesiumMan.glb");
  const fs::path out = dir / "clean.glb", report = dir / "report.json";
  const auto r =
      run_cli({"clean", in.string(), "-o", out.string(), "--report", report.string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;  // --quiet
  EXPECT_TRUE(r.err.empty()) << r.err;
  const auto j = read_json(report);
  const auto& t = j.at("totals");
  for (const char* key :
       {"keys_in", "keys_out", "flips_fixed", "normalized", "max_angle_deg", "max_object_mm"})
    EXPECT_TRUE(t.contains(key)) << key;

  // Totals agree with the file itself and with the per-channel rows.
  const Document doc = load(in);
  std::size_t keys = 0, channels = 0;
  for (const Animation& a : doc.animations)
    for (const RotationChannel& rc : a.rotations) keys += rc.source_keys, channels += 1;
  EXPECT_EQ(t["keys_in"], keys);
  EXPECT_EQ(t["channels"], channels);
  // The default compresses: the output file holds the keys and bytes the report counts
  // (rotation outputs plus their time inputs, each accessor once), within the budget.
  const Document written = load(out);
  auto rotation_data = [](const Document& d, std::size_t& keys_out) {
    std::size_t bytes = 0;
    std::set<int> inputs;
    for (const Animation& a : d.animations)
      for (const ChannelInfo& c : a.channels) {
        if (c.path != Path::Rotation) continue;
        keys_out += c.keys;
        const std::size_t size = c.component_type == 5126 ? 4 : c.component_type == 5122 ? 2 : 1;
        bytes += c.keys * 4 * size * (c.interpolation == Interpolation::CubicSpline ? 3 : 1);
        if (inputs.insert(c.input_accessor).second) bytes += 4 * c.keys;
      }
    return bytes;
  };
  std::size_t keys_src = 0, keys_out = 0;
  EXPECT_EQ(t["rotation_bytes_in"], rotation_data(doc, keys_src));
  EXPECT_EQ(t["rotation_bytes_out"], rotation_data(written, keys_out));
  EXPECT_EQ(t["keys_out"], keys_out);
  EXPECT_LT(t["rotation_bytes_out"].get<std::size_t>(), t["rotation_bytes_in"].get<std::size_t>());
  EXPECT_LE(t["max_object_mm"].get<double>(), 0.1);
  EXPECT_EQ(t["animations"], doc.animations.size());
  std::size_t row_keys = 0;
  for (const auto& a : j["animations"])
    for (const auto& c : a["channels"]) row_keys += c["keys_in"].get<std::size_t>();
  EXPECT_EQ(row_keys, keys);
  EXPECT_EQ(j["input"], in.string());
  EXPECT_EQ(j["output"], out.string());
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
  // Written atomically: nothing but the two outputs in the folder.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 2);
}

TEST(Cli, TableWarningsQuietAndStrict) {
  test::TempDir dir;
  const fs::path in = flipped_rig(dir / "flipped.glb");
  const fs::path out = dir / "out.glb";
  const auto r = run_cli({"clean", in.string(), "-o", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "total:")) << r.out;
  EXPECT_TRUE(contains(r.out, "2 flips fixed")) << r.out;
  EXPECT_TRUE(contains(r.out, "1 normalized")) << r.out;
  EXPECT_TRUE(contains(r.err, "warning: " + in.string() + ": ")) << r.err;
  EXPECT_TRUE(contains(r.err, "normalized 1")) << r.err;
  EXPECT_TRUE(fs::exists(out));

  const auto quiet = run_cli({"clean", in.string(), "-o", (dir / "q.glb").string(), "-q"});
  EXPECT_EQ(quiet.exit_code, 0);
  EXPECT_TRUE(quiet.out.empty() && quiet.err.empty()) << quiet.out << quiet.err;

  const fs::path strict_out = dir / "strict.glb";
  const auto strict = run_cli({"clean", in.string(), "-o", strict_out.string(), "--strict"});
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_TRUE(contains(strict.err, in.string())) << strict.err;
  EXPECT_FALSE(fs::exists(strict_out));
}

TEST(Cli, InfoReportsFlipsNonUnitKeysAndRate) {
  test::TempDir dir;
  const fs::path in = flipped_rig(dir / "flipped.glb");
  const auto text = run_cli({"info", in.string()});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_TRUE(contains(text.out, "30 Hz")) << text.out;
  EXPECT_TRUE(contains(text.out, "sign flips: 2")) << text.out;
  EXPECT_TRUE(contains(text.out, "non-unit keys: 1")) << text.out;

  const auto r = run_cli({"info", in.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["animations"].size(), 1u);
  const auto& a = j["animations"][0];
  EXPECT_EQ(a["name"], "wave");
  EXPECT_EQ(a["sign_flips"], 2);
  EXPECT_EQ(a["non_unit_keys"], 1);
  EXPECT_NEAR(a["key_rate_hz"].get<double>(), 30.0, 1e-3);
  EXPECT_EQ(a["uniform"], true);
  EXPECT_NEAR(a["duration"].get<double>(), 5.0 / 30.0, 1e-6);
  EXPECT_EQ(a["paths"]["rotation"]["channels"], 1);
  EXPECT_EQ(a["paths"]["rotation"]["keys"], 6);
  EXPECT_EQ(a["channels"][0]["component_type"], "float");
  EXPECT_EQ(j["skins"].size(), 1u);
  EXPECT_EQ(j["skins"][0]["joints"], 2);
}

TEST(Cli, InfoOnARealRig) {
  const fs::path in = test::testdata("CesiumMan/CesiumMan.glb");
  const auto r = run_cli({"info", in.string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const Document doc = load(in);
  ASSERT_EQ(j["animations"].size(), doc.animations.size());
  ASSERT_EQ(j["skins"].size(), doc.skins.size());
  for (std::size_t i = 0; i < doc.skins.size(); ++i)
    EXPECT_EQ(j["skins"][i]["joints"], doc.skins[i].joints.size());
  EXPECT_EQ(j["animations"][0]["paths"]["rotation"]["channels"],
            doc.animations[0].rotations.size());
}

}  // namespace
}  // namespace rotclean
