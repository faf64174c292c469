// The compression flags of `rotclean clean` end to end, on bundled rigs: each output is checked
// by the validator, loaded back and measured here against the source (independently of the
// report), so what is asserted is what the written file does.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "rotclean/gltf_io.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/reduce.hpp"
#include "rotclean/skeleton.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

namespace fs = std::filesystem;
using test::run_cli;
using test::TempDir;
using test::testdata;

// Per node, the worst object-space error of `out` against `src` (source keys normalized, as
// the report defines the reference), for one player, on a 1 kHz grid.
std::vector<double> node_errors_mm(const Document& src, const Document& out, Blend player,
                                   bool as_decoded = false) {
  const Skeleton skeleton = make_skeleton(src);
  std::vector<double> worst(src.nodes.size(), 0.0);
  for (std::size_t a = 0; a < src.animations.size(); ++a) {
    const Animation& s = src.animations[a];
    const Animation& c = out.animations.at(a);
    std::vector<RotationTrack> normalized;
    for (const RotationChannel& rc : s.rotations) {
      normalized.push_back(rc.track);
      normalize_keys(normalized.back().values);
    }
    // Channels the output dropped play the node's rest rotation.
    std::vector<RotationTrack> rest;
    rest.reserve(s.rotations.size());
    std::vector<const RotationTrack*> ref, cand;
    for (std::size_t k = 0; k < s.rotations.size(); ++k) {
      ref.push_back(&normalized[k]);
      auto it = std::find_if(c.rotations.begin(), c.rotations.end(), [&](const RotationChannel& r) {
        return r.node == s.rotations[k].node;
      });
      if (it != c.rotations.end()) {
        cand.push_back(&it->track);
      } else {
        RotationTrack t;
        t.times = {s.start};
        t.values = {src.nodes[static_cast<std::size_t>(s.rotations[k].node)].rotation};
        rest.push_back(t);
        cand.push_back(&rest.back());
      }
    }
    MeasureOptions mo;
    mo.grid_hz = 1000.0;
    mo.candidate_blend = player;
    mo.candidate_as_decoded = as_decoded;
    const std::vector<NodeError> e = measure(skeleton, s, ref, cand, mo);
    for (std::size_t v = 0; v < e.size(); ++v) worst[v] = std::max(worst[v], e[v].max_object_mm);
  }
  return worst;
}

double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

fs::path clean(const TempDir& dir, const std::string& rig, std::vector<std::string> flags,
               const std::string& name = "out.glb") {
  const fs::path out = dir / name;
  std::vector<std::string> args = {"clean", testdata(rig).string(), "-o", out.string(), "-q"};
  args.insert(args.end(), flags.begin(), flags.end());
  const auto r = run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const auto v = test::validate(out);
  EXPECT_EQ(v.errors, 0) << v.codes_json;
  return out;
}

TEST(CompressCli, JointErrorHoldsTheTighterBoundAtThatJoint) {
  TempDir dir;
  const Document src = load(testdata("CesiumMan/CesiumMan.glb"));
  int foot = -1;
  for (std::size_t n = 0; n < src.nodes.size(); ++n)
    if (src.nodes[n].name == "leg_joint_L_5") foot = static_cast<int>(n);
  ASSERT_GE(foot, 0);
  const fs::path loose = clean(dir, "CesiumMan/CesiumMan.glb", {"--max-error-mm", "0.5"}, "a.glb");
  const fs::path tight =
      clean(dir, "CesiumMan/CesiumMan.glb",
            {"--max-error-mm", "0.5", "--joint-error", "leg_joint_L_5=0.02"}, "b.glb");
  const std::vector<double> e_loose = node_errors_mm(src, load(loose), Blend::Slerp);
  const std::vector<double> e_tight = node_errors_mm(src, load(tight), Blend::Slerp);
  EXPECT_LE(max_of(e_loose), 0.5);
  EXPECT_LE(max_of(e_tight), 0.5);
  EXPECT_GT(e_loose[static_cast<std::size_t>(foot)], 0.02) << "the test needs a loose foot";
  EXPECT_LE(e_tight[static_cast<std::size_t>(foot)], 0.02);
}

// No track is left in floats where every key in shorts would store fewer bytes and still hold
// the budget for both slerp players (keys as decoded, as three.js plays them, and normalized):
// after the final check the compression stage tries those shorts. Fox at 2 mm left two such
// tracks in floats before it did (animation 0, channels 14 and 17: 1.86 mm in shorts). Each
// float track of animation 0 is replaced here by the source's keys rounded to shorts and
// measured on the final check's grid; it must go over the budget (the remaining ones err 3.2 mm
// and more). Not asserted for the other animations: animation 2's channel 4 holds 1.93 mm with
// plain rounding but 2.24 mm with the codes the code search picks (it minimizes each key's
// angle, not the length error a player that does not renormalize adds), so it stays float.
TEST(CompressCli, NoFloatTrackLeftWhereEveryKeyShortsHoldTheBudget) {
  TempDir dir;
  const double budget = 2.0;
  const Document src = load(testdata("Fox/Fox.glb"));
  const Document out = load(clean(dir, "Fox/Fox.glb", {"--max-error-mm", "2"}));
  auto shorts = [](glm::quat q) {
    auto r = [](float c) { return decode_snorm16(encode_snorm16(c)); };
    return glm::quat(r(q.w), r(q.x), r(q.y), r(q.z));
  };
  int checked = 0;
  for (std::size_t a = 0; a < 1; ++a) {
    const Animation& sa = src.animations.at(a);
    for (std::size_t i = 0; i < out.animations[a].rotations.size(); ++i) {
      const RotationChannel& rc = out.animations[a].rotations[i];
      auto s = std::find_if(sa.rotations.begin(), sa.rotations.end(),
                            [&](const RotationChannel& r) { return r.node == rc.node; });
      ASSERT_NE(s, sa.rotations.end());
      const std::size_t n = s->track.times.size(), k = rc.track.times.size();
      // Values and times of each: shorts at every key must store less than the floats do.
      if (rc.encoding != Encoding::Float || k < 2 || 12 * n >= 20 * k) continue;
      Document trial = out;
      RotationTrack t = s->track;
      normalize_keys(t.values);
      make_continuous(t.values);
      for (glm::quat& q : t.values) q = shorts(q);
      trial.animations[a].rotations[i].track = t;
      const double err = std::max(max_of(node_errors_mm(src, trial, Blend::Slerp, false)),
                                  max_of(node_errors_mm(src, trial, Blend::Slerp, true)));
      EXPECT_GT(err, budget) << "animation " << a << " channel " << i << " fits in shorts";
      ++checked;
    }
  }
  std::printf("%d float track(s) that shorts would store smaller, each over the budget\n", checked);
}

// The default clean never stores more rotation bytes than every LINEAR track with every key
// rounded to shorts (8 bytes a key, each distinct time input once) wherever that rounding holds
// the 0.1 mm budget for both slerp players. Not asked of a rig with two consecutive keys that
// turn past reduce.hpp's min_dot: a reducing clean inserts midpoints there so that every
// player turns the same way (BoxAnimated's half turn: 36 bytes, where its two keys alone in
// shorts would store 24 with a dot of 3e-5 between them).
TEST(CompressCli, NeverMoreBytesThanEveryKeyInShortsWhereTheyHold) {
  int compared = 0;
  for (const char* rig : {"BoxAnimated/BoxAnimated.gltf", "AnimatedTriangle/AnimatedTriangle.gltf",
                          "SimpleSkin/SimpleSkin.gltf", "RiggedSimple/RiggedSimple.glb",
                          "RiggedFigure/RiggedFigure.glb", "CesiumMan/CesiumMan.glb",
                          "InterpolationTest/InterpolationTest.glb", "Fox/Fox.glb"}) {
    TempDir dir;
    const Document src = load(testdata(rig));
    Document trial = src;
    std::size_t bytes = 0;
    std::vector<std::vector<float>> inputs;
    bool all_linear = true, turns_past = false;
    for (Animation& a : trial.animations)
      for (RotationChannel& rc : a.rotations) {
        all_linear = all_linear && rc.track.interpolation == Interpolation::Linear;
        normalize_keys(rc.track.values);
        make_continuous(rc.track.values);
        for (std::size_t k = 1; k < rc.track.values.size(); ++k)
          turns_past =
              turns_past || std::abs(glm::dot(rc.track.values[k - 1], rc.track.values[k])) <
                                ReduceOptions{}.min_dot;
        for (glm::quat& q : rc.track.values)
          for (int c = 0; c < 4; ++c) q[c] = decode_snorm16(encode_snorm16(q[c]));
        bytes += 8 * rc.track.values.size();
        if (std::find(inputs.begin(), inputs.end(), rc.track.times) == inputs.end()) {
          inputs.push_back(rc.track.times);
          bytes += 4 * rc.track.times.size();
        }
      }
    if (!all_linear || turns_past) continue;
    const double err = std::max(max_of(node_errors_mm(src, trial, Blend::Slerp, false)),
                                max_of(node_errors_mm(src, trial, Blend::Slerp, true)));
    if (err > 0.1) continue;
    const fs::path report = dir / "r.json";
    clean(dir, rig, {"--report", report.string()});
    const auto j = nlohmann::json::parse(test::read_bytes(report));
    EXPECT_LE(j["totals"]["rotation_bytes_out"].get<std::size_t>(), bytes)
        << rig << ": every key in shorts errs " << err << " mm";
    ++compared;
  }
  EXPECT_GE(compared, 3);
}

TEST(CompressCli, UnknownJointNameIsAUsageError) {
  TempDir dir;
  const auto r = run_cli({"clean", testdata("CesiumMan/CesiumMan.glb").string(), "-o",
                          (dir / "x.glb").string(), "--joint-error", "NoSuchFoot=0.1"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("NoSuchFoot"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
  EXPECT_EQ(run_cli({"clean", testdata("CesiumMan/CesiumMan.glb").string(), "-o",
                     (dir / "x.glb").string(), "--joint-error", "Foot"})
                .exit_code,
            2);
}

TEST(CompressCli, PlayerBothHoldsForSlerpAndNlerpPlayback) {
  TempDir dir;
  const Document src = load(testdata("CesiumMan/CesiumMan.glb"));
  const Document out = load(clean(dir, "CesiumMan/CesiumMan.glb", {"--player", "both"}));
  EXPECT_LE(max_of(node_errors_mm(src, out, Blend::Slerp)), 0.1);
  EXPECT_LE(max_of(node_errors_mm(src, out, Blend::Nlerp)), 0.1);
}

TEST(CompressCli, SharedTimesGiveEachAnimationOneRotationInput) {
  TempDir dir;
  const Document src = load(testdata("Fox/Fox.glb"));
  const Document out = load(clean(dir, "Fox/Fox.glb", {"--shared-times"}));
  for (const Animation& a : out.animations) {
    std::set<int> inputs;
    for (const ChannelInfo& c : a.channels)
      if (c.path == Path::Rotation && c.interpolation == Interpolation::Linear)
        inputs.insert(c.input_accessor);
    EXPECT_EQ(inputs.size(), 1u) << a.name;
  }
  EXPECT_LE(max_of(node_errors_mm(src, out, Blend::Slerp)), 0.1);
}

TEST(CompressCli, DropRestRemovesOnlyTracksAtRestAndKeepsTheDuration) {
  TempDir dir;
  const Document src = load(testdata("RiggedFigure/RiggedFigure.glb"));
  const Document out = load(clean(dir, "RiggedFigure/RiggedFigure.glb", {"--drop-rest"}));
  ASSERT_EQ(out.animations.size(), src.animations.size());
  std::size_t before = 0, after = 0;
  for (std::size_t a = 0; a < src.animations.size(); ++a) {
    before += src.animations[a].rotations.size();
    after += out.animations[a].rotations.size();
    EXPECT_EQ(out.animations[a].start, src.animations[a].start);
    EXPECT_EQ(out.animations[a].end, src.animations[a].end);
    EXPECT_FALSE(out.animations[a].channels.empty());
  }
  EXPECT_LT(after, before) << "RiggedFigure has tracks that never leave their rest rotation";
  EXPECT_LE(max_of(node_errors_mm(src, out, Blend::Slerp)), 0.1);
}

TEST(CompressCli, MeshoptOutputDecodesWithinTheBudget) {
  TempDir dir;
  for (const char* rig : {"CesiumMan/CesiumMan.glb", "Fox/Fox.glb"}) {
    const Document src = load(testdata(rig));
    const fs::path path = clean(dir, rig, {"--meshopt"});
    const std::vector<std::uint8_t> bytes = test::read_bytes(path);
    const std::string text(bytes.begin(), bytes.end());
    EXPECT_NE(text.find("EXT_meshopt_compression"), std::string::npos) << rig;
    // Loaded back, the keys are what players decode: within the budget.
    EXPECT_LE(max_of(node_errors_mm(src, load(path), Blend::Slerp)), 0.1) << rig;
  }
}

TEST(CompressCli, ForcedQuantizationAndNoReduce) {
  TempDir dir;
  const Document src = load(testdata("CesiumMan/CesiumMan.glb"));
  const Document out =
      load(clean(dir, "CesiumMan/CesiumMan.glb", {"--no-reduce", "--quantize", "16"}));
  std::size_t keys_src = 0, keys_out = 0;
  for (const Animation& a : src.animations)
    for (const RotationChannel& rc : a.rotations) keys_src += rc.track.times.size();
  for (const Animation& a : out.animations)
    for (const RotationChannel& rc : a.rotations) {
      keys_out += rc.track.times.size();
      EXPECT_NE(rc.encoding, Encoding::Int8) << "a forced type only ever widens";
    }
  EXPECT_EQ(keys_out, keys_src);
  EXPECT_LE(max_of(node_errors_mm(src, out, Blend::Slerp)), 0.1);
}

}  // namespace
}  // namespace rotclean

namespace rotclean {
namespace {

// clean --jobs splits one file's tracks and measuring grid over threads: the written file is
// byte for byte the same for every count (issue 10), on rigs with many tracks and long grids.
TEST(CompressCli, JobsDoNotChangeTheOutput) {
  TempDir tmp;
  for (const char* rig : {"CesiumMan/CesiumMan.glb", "Fox/Fox.glb"}) {
    std::vector<std::vector<std::uint8_t>> outs;
    for (const char* jobs : {"1", "2", "3"}) {
      const fs::path out = tmp / (std::string("j") + jobs + ".glb");
      const test::RunResult r =
          run_cli({"clean", testdata(rig).string(), "-o", out.string(), "--jobs", jobs, "--quiet"});
      ASSERT_EQ(r.exit_code, 0) << rig << ": " << r.err;
      outs.push_back(test::read_bytes(out));
    }
    EXPECT_EQ(outs[0], outs[1]) << rig;
    EXPECT_EQ(outs[0], outs[2]) << rig;
  }
  const test::RunResult bad = run_cli({"clean", testdata("CesiumMan/CesiumMan.glb").string(), "-o",
                                       (tmp / "x.glb").string(), "--jobs", "-1"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--jobs"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(tmp / "x.glb"));
}

}  // namespace
}  // namespace rotclean
