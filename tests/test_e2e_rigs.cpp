// End to end on every bundled rig with animations (testdata/*/*.glb|gltf): `rotclean clean`
// through the command line, its output checked by the Khronos validator (every bundled input is
// validator-clean, so every output must be too), by its own report (--rate source changes
// playback by at most 0.001 degrees), and by loading it again (translation and scale channels
// bit-identical to the input's). Every container converts into every other through the command
// line (.glb, .gltf with data: URIs, .gltf with external files -> .glb, .gltf), each output
// validator-clean, with every image's bytes and every non-rotation accessor's data kept.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gltf_canon.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/skeleton.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {
namespace fs = std::filesystem;

// "CesiumMan/CesiumMan.glb", ... : the first glTF file in each folder of testdata/.
std::vector<std::string> bundled_rigs() {
  std::vector<std::string> rigs;
  for (const auto& dir : fs::directory_iterator(ROTCLEAN_TESTDATA)) {
    if (!dir.is_directory()) continue;
    std::vector<std::string> files;
    for (const auto& f : fs::directory_iterator(dir.path())) {
      const auto ext = f.path().extension();
      if (ext == ".glb" || ext == ".gltf")
        files.push_back(dir.path().filename().string() + "/" + f.path().filename().string());
    }
    std::sort(files.begin(), files.end());
    if (!files.empty()) rigs.push_back(files.front());
  }
  std::sort(rigs.begin(), rigs.end());
  return rigs;
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

void expect_same_vec3_tracks(const std::vector<Vec3Channel>& a, const std::vector<Vec3Channel>& b,
                             const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].node, b[i].node) << what << " " << i;
    EXPECT_EQ(a[i].track.interpolation, b[i].track.interpolation) << what << " " << i;
    EXPECT_EQ(a[i].track.times, b[i].track.times) << what << " " << i;
    EXPECT_TRUE(a[i].track.values == b[i].track.values) << what << " " << i;
    EXPECT_TRUE(a[i].track.in_tangents == b[i].track.in_tangents) << what << " " << i;
    EXPECT_TRUE(a[i].track.out_tangents == b[i].track.out_tangents) << what << " " << i;
  }
}

class Rig : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    input_ = test::testdata(GetParam());
    source_ = load(input_);
    if (source_.animations.empty()) GTEST_SKIP() << GetParam() << " has no animation";
  }
  // Runs `rotclean clean` with extra flags; returns its report.
  nlohmann::json clean(const fs::path& out, std::vector<std::string> flags) {
    const fs::path report = dir_ / (out.stem().string() + ".json");
    std::vector<std::string> args = {"clean",    input_.string(), "-o",     out.string(),
                                     "--report", report.string(), "--quiet"};
    args.insert(args.end(), flags.begin(), flags.end());
    const auto r = test::run_cli(args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_TRUE(fs::exists(report)) << r.err;
    if (!fs::exists(report)) return {};
    return read_json(report);
  }
  void expect_valid(const fs::path& out) {
    const auto v = test::validate(out);
    EXPECT_EQ(v.errors, 0) << out << ": " << v.codes_json << "\n" << v.raw;
  }

  test::TempDir dir_;
  fs::path input_;
  Document source_;
};

TEST_P(Rig, SourceRateIsValidExactAndLeavesOtherChannelsAlone) {
  // Keep the container of the input (.gltf outputs take their resources along).
  const fs::path out = dir_ / ("clean" + input_.extension().string());
  const auto report = clean(out, {"--rate", "source", "--no-reduce", "--quantize", "float"});
  ASSERT_TRUE(report.contains("totals"));
  expect_valid(out);
  const auto& t = report["totals"];
  EXPECT_LE(t["max_angle_deg"].get<double>(), 1e-3);
  EXPECT_EQ(t["keys_in"], t["keys_out"]);

  const Document cleaned = load(out);
  ASSERT_EQ(cleaned.animations.size(), source_.animations.size());
  for (std::size_t a = 0; a < source_.animations.size(); ++a) {
    const Animation& s = source_.animations[a];
    const Animation& c = cleaned.animations[a];
    EXPECT_EQ(s.name, c.name);
    expect_same_vec3_tracks(s.translations, c.translations, "translation");
    expect_same_vec3_tracks(s.scales, c.scales, "scale");
    ASSERT_EQ(s.channels.size(), c.channels.size());
    for (std::size_t k = 0; k < s.channels.size(); ++k) {
      EXPECT_EQ(s.channels[k].path, c.channels[k].path) << "channel " << k;
      EXPECT_EQ(s.channels[k].node, c.channels[k].node) << "channel " << k;
      EXPECT_EQ(s.channels[k].keys, c.channels[k].keys) << "channel " << k;
      EXPECT_EQ(s.channels[k].interpolation, c.channels[k].interpolation) << "channel " << k;
    }
    // Rotation key times are kept too, and the keys are now unit length and continuous.
    ASSERT_EQ(s.rotations.size(), c.rotations.size());
    for (std::size_t k = 0; k < s.rotations.size(); ++k) {
      const RotationTrack& rt = c.rotations[k].track;
      EXPECT_EQ(s.rotations[k].track.times, rt.times) << "rotation " << k;
      for (std::size_t i = 0; i < rt.values.size(); ++i) {
        const glm::quat& q = rt.values[i];
        EXPECT_NEAR(glm::dot(q, q), 1.0f, 2e-6f) << "rotation " << k << " key " << i;
        if (i > 0 && rt.interpolation != Interpolation::CubicSpline) {
          EXPECT_GE(glm::dot(rt.values[i - 1], q), 0.0f) << "rotation " << k << " key " << i;
        }
      }
    }
  }
}

TEST_P(Rig, Rate30IsValid) {
  const fs::path out = dir_ / "clean30.glb";
  const auto report = clean(out, {"--rate", "30"});
  ASSERT_TRUE(report.contains("totals"));
  expect_valid(out);
  const Document cleaned = load(out);
  ASSERT_EQ(cleaned.animations.size(), source_.animations.size());
  for (std::size_t a = 0; a < cleaned.animations.size(); ++a) {
    const Animation& c = cleaned.animations[a];
    EXPECT_EQ(c.end, source_.animations[a].end) << "no duration drift";
    for (const RotationChannel& rc : c.rotations) {
      if (rc.track.interpolation == Interpolation::Step) continue;
      EXPECT_EQ(rc.track.interpolation, Interpolation::Linear);
      ASSERT_FALSE(rc.track.times.empty());
      // A constant track may be one key (another channel keeps the duration, checked above);
      // a moving one spans the animation.
      if (rc.track.times.size() > 1) {
        EXPECT_EQ(rc.track.times.back(), source_.animations[a].end);
      }
    }
  }
}

// The default: reduce + quantize within 0.1 mm. The file as written, loaded back and measured
// here (independently of the report), stays within the budget on a 1 kHz grid; the report's
// figure is that measurement; nothing else moves; the file is valid and smaller.
TEST_P(Rig, DefaultCompressionHoldsTheBudgetAsWritten) {
  const fs::path out = dir_ / ("small" + input_.extension().string());
  const auto report = clean(out, {});
  ASSERT_TRUE(report.contains("totals"));
  expect_valid(out);
  const auto& t = report["totals"];
  EXPECT_LE(t["max_object_mm"].get<double>(), 0.1);
  EXPECT_EQ(t["nodes_over_budget"].get<int>(), 0);
  EXPECT_LE(t["rotation_bytes_out"].get<double>(), t["rotation_bytes_in"].get<double>());

  const Document cleaned = load(out);
  const Skeleton skeleton = make_skeleton(source_);
  ASSERT_EQ(cleaned.animations.size(), source_.animations.size());
  double worst = 0.0;
  for (std::size_t a = 0; a < source_.animations.size(); ++a) {
    const Animation& s = source_.animations[a];
    const Animation& c = cleaned.animations[a];
    EXPECT_EQ(s.start, c.start) << "animation " << a;
    EXPECT_EQ(s.end, c.end) << "animation " << a << ": the duration never changes";
    expect_same_vec3_tracks(s.translations, c.translations, "translation");
    expect_same_vec3_tracks(s.scales, c.scales, "scale");
    ASSERT_EQ(s.rotations.size(), c.rotations.size());
    // The reference is the source as the report defines it: keys normalized (a player's view
    // of a key a few 1e-4 off unit length differs by float noise), signs as written.
    std::vector<RotationTrack> normalized;
    for (const RotationChannel& rc : s.rotations) {
      normalized.push_back(rc.track);
      normalize_keys(normalized.back().values);
    }
    std::vector<const RotationTrack*> ref, cand;
    for (std::size_t k = 0; k < s.rotations.size(); ++k) {
      ref.push_back(&normalized[k]);
      cand.push_back(&c.rotations[k].track);
      EXPECT_EQ(s.rotations[k].node, c.rotations[k].node);
    }
    // The default player: three.js (keys as decoded) and slerp engines that renormalize.
    for (bool as_decoded : {true, false}) {
      MeasureOptions mo;
      mo.grid_hz = 1000.0;
      mo.candidate_as_decoded = as_decoded;
      for (const NodeError& e : measure(skeleton, s, ref, cand, mo))
        worst = std::max(worst, e.max_object_mm);
    }
  }
  EXPECT_LE(worst, 0.1) << "measured from the written file";
  EXPECT_NEAR(worst, t["max_object_mm"].get<double>(), 1e-3 + 0.02 * worst)
      << "the report states what the file does";
}

// Runs the validator once over many files; one parsed JSON line per file, in order.
std::vector<nlohmann::json> validate_all(const std::vector<fs::path>& files) {
  std::vector<std::string> argv = {"node", ROTCLEAN_VALIDATOR};
  for (const fs::path& f : files) argv.push_back(f.string());
  const auto r = test::run(argv);
  std::vector<nlohmann::json> out;
  std::size_t at = 0;
  for (std::size_t nl; (nl = r.out.find('\n', at)) != std::string::npos; at = nl + 1)
    out.push_back(nlohmann::json::parse(r.out.substr(at, nl - at), nullptr, false));
  EXPECT_EQ(out.size(), files.size()) << r.err;
  return out;
}

TEST_P(Rig, EveryContainerConvertsIntoEveryOtherKeepingImagesAndData) {
  const nlohmann::json source = test::canonical(test::load_independent(input_));
  std::vector<fs::path> ins, outs;
  for (test::Form form : test::kForms) {
    const std::string f = test::to_string(form);
    ins.push_back(test::write_in_form(input_, form, dir_ / ("in-" + f)));
    for (const char* ext : {".glb", ".gltf"}) {
      // The default (the issue's .gltf with external files -> .glb, and one into .gltf), and
      // otherwise no reduction with float keys (which is quicker).
      const bool glb = std::string(ext) == ".glb";
      const bool plain =
          !(form == test::Form::GltfExternal && glb) && !(form == test::Form::GltfEmbedded && !glb);
      const fs::path out = dir_ / ("out-" + f + ext) / (std::string("o") + ext);
      fs::create_directories(out.parent_path());
      std::vector<std::string> args = {"clean", ins.back().string(), "-o", out.string(), "-q"};
      if (plain) args.insert(args.end(), {"--no-reduce", "--quantize", "float"});
      const auto r = test::run_cli(args);
      ASSERT_EQ(r.exit_code, 0) << f << " -> " << ext << ": " << r.err;
      EXPECT_EQ(test::first_difference(source, test::canonical(test::load_independent(out))), "")
          << f << " -> " << ext;
      outs.push_back(out);
    }
  }
  std::vector<fs::path> all = ins;
  all.insert(all.end(), outs.begin(), outs.end());
  const auto v = validate_all(all);
  ASSERT_EQ(v.size(), all.size());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(v[i].value("errors", -1), 0) << all[i] << ": " << v[i].dump();
    // An output warns of nothing its input did not (IMAGE_UNRECOGNIZED_FORMAT was a warning).
    const std::size_t from = i < ins.size() ? i : (i - ins.size()) / 2;
    EXPECT_LE(v[i].value("warnings", -1), v[from].value("warnings", -1))
        << all[i] << ": " << v[i].dump();
  }
}

INSTANTIATE_TEST_SUITE_P(Bundled, Rig, ::testing::ValuesIn(bundled_rigs()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param.substr(0, info.param.find('/'));
                           name.erase(
                               std::remove_if(name.begin(), name.end(),
                                              [](unsigned char ch) { return !std::isalnum(ch); }),
                               name.end());
                           return name;
                         });

}  // namespace
}  // namespace rotclean
