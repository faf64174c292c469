// diff on documents built in memory, with answers computed by hand: nlerp against slerp between
// two keys (closed form of nlerp's angle), step against slerp on a constant-speed rotation, a
// parent rotated by theta moving a vertex at distance d by 2 d sin(theta / 2); structural
// differences between two files; a file against itself; and diff's figures against
// rotclean::measure and clean's report on bundled rigs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "rotclean/clean.hpp"
#include "rotclean/diff.hpp"
#include "rotclean/diff_svg.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/skeleton.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Rotation by `deg` about +z, by hand: (w, x, y, z) = (cos(a/2), 0, 0, sin(a/2)).
glm::quat about_z(double deg) {
  const double h = deg * kPi / 360.0;
  return glm::quat(float(std::cos(h)), 0.0f, 0.0f, float(std::sin(h)));
}

// nlerp's angle between identity and a rotation by theta about one axis, at parameter t:
// the normalized (1 - t) q0 + t q1 has half-angle atan2(t sin(theta/2), 1 - t + t cos(theta/2)).
double nlerp_angle_deg(double theta_deg, double t) {
  const double h = theta_deg * kPi / 360.0;
  return 2.0 * std::atan2(t * std::sin(h), 1.0 - t + t * std::cos(h)) * 180.0 / kPi;
}

struct Builder {
  Document doc;
  Builder() { doc.path = "synthetic.glb"; }
  int node(const std::string& name, int parent, glm::vec3 translation = glm::vec3(0.0f)) {
    Node n;
    n.name = name;
    n.parent = parent;
    n.translation = translation;
    n.is_joint = true;
    doc.nodes.push_back(n);
    const int i = int(doc.nodes.size()) - 1;
    if (parent >= 0) doc.nodes[std::size_t(parent)].children.push_back(i);
    return i;
  }
  Animation& animation(const std::string& name) {
    doc.animations.emplace_back();
    doc.animations.back().name = name;
    return doc.animations.back();
  }
  static void rotation(Animation& anim, int node, Interpolation interp, std::vector<float> times,
                       std::vector<glm::quat> values) {
    ChannelInfo ci;
    ci.channel = int(anim.channels.size());
    ci.node = node;
    ci.path = Path::Rotation;
    ci.sampler = ci.channel;
    ci.interpolation = interp;
    ci.keys = times.size();
    anim.channels.push_back(ci);
    RotationChannel rc;
    rc.channel = ci.channel;
    rc.node = node;
    rc.sampler = ci.sampler;
    rc.source_interpolation = interp;
    rc.source_keys = times.size();
    rc.track.interpolation = interp;
    rc.track.times = std::move(times);
    rc.track.values = std::move(values);
    if (anim.rotations.empty() && anim.translations.empty()) {
      anim.start = rc.track.times.front();
      anim.end = rc.track.times.back();
    }
    anim.start = std::min(anim.start, rc.track.times.front());
    anim.end = std::max(anim.end, rc.track.times.back());
    anim.rotations.push_back(std::move(rc));
  }
};

// One node at the origin turning by theta about z between t = 0 and t = 1.
Document two_keys(double theta_deg) {
  Builder b;
  const int n = b.node("joint", -1);
  Builder::rotation(b.animation("turn"), n, Interpolation::Linear, {0.0f, 1.0f},
                    {about_z(0), about_z(theta_deg)});
  return b.doc;
}

const ModeDiff& mode_of(const DiffResult& r, const std::string& name, std::size_t anim = 0) {
  const auto it = std::find(r.modes.begin(), r.modes.end(), name);
  EXPECT_NE(it, r.modes.end());
  return r.animations.at(anim).modes.at(std::size_t(it - r.modes.begin()));
}

TEST(Diff, ParsesModes) {
  const auto m = parse_diff_modes("squad,step,slerp,nlerp,step");
  ASSERT_EQ(m.size(), 4u);
  EXPECT_EQ(m[0], DiffMode::Squad);
  EXPECT_EQ(m[3], DiffMode::Nlerp);
  EXPECT_THROW(parse_diff_modes("slerp,cubic"), UsageError);
  EXPECT_THROW(parse_diff_modes(""), UsageError);
}

TEST(Diff, NlerpAgainstSlerpBetweenKeys90DegreesApart) {
  DiffOptions o;
  o.subdivisions = 399;  // grid step 1/400 of the segment
  o.keep_series = true;
  const DiffResult r = diff_modes(two_keys(90), o);
  // slerp plays exactly what the reference plays.
  EXPECT_EQ(mode_of(r, "slerp").max_angle_deg, 0.0);
  EXPECT_EQ(mode_of(r, "slerp").max_object_mm, 0.0);
  const ModeDiff& nl = mode_of(r, "nlerp");
  const ChannelDiff& ch = nl.channels.at(0);
  EXPECT_NEAR(ch.max_angle_deg, 0.9188, 0.002);  // closed-form peak 0.91882 deg
  const double t = ch.worst_time;
  EXPECT_TRUE(std::fabs(t - 0.2175) < 0.01 || std::fabs(t - 0.7825) < 0.01) << t;
  // Every point of the series against the closed form, and zero at the middle.
  ASSERT_EQ(ch.angle_deg.size(), nl.times.size());
  for (std::size_t i = 0; i < nl.times.size(); ++i) {
    const double expected = std::fabs(nlerp_angle_deg(90, nl.times[i]) - 90.0 * nl.times[i]);
    EXPECT_NEAR(ch.angle_deg[i], expected, 2e-3) << "t = " << nl.times[i];
    if (nl.times[i] == 0.5f) {
      EXPECT_LT(ch.angle_deg[i], 2e-3);
    }
  }
  // The joint's own vertices at 30 mm move by 2 d sin(angle / 2).
  EXPECT_NEAR(ch.max_object_mm, 2.0 * 30.0 * std::sin(ch.max_angle_deg * kPi / 360.0), 1e-3);
}

TEST(Diff, NlerpPeakAt30And180Degrees) {
  DiffOptions o;
  o.modes = {DiffMode::Nlerp};
  o.subdivisions = 399;
  EXPECT_NEAR(diff_modes(two_keys(30), o).totals.at(0).max_angle_deg, 0.0331, 0.001);
  EXPECT_NEAR(diff_modes(two_keys(180), o).totals.at(0).max_angle_deg, 8.149, 0.01);
}

TEST(Diff, StepAgainstSlerpPeaksJustBeforeEachKey) {
  // 20 degrees per key, a key every 0.5 s: constant angular speed.
  Builder b;
  const int n = b.node("joint", -1);
  std::vector<float> times;
  std::vector<glm::quat> values;
  for (int i = 0; i < 5; ++i) {
    times.push_back(0.5f * float(i));
    values.push_back(about_z(20.0 * i));
  }
  Builder::rotation(b.animation("spin"), n, Interpolation::Linear, times, values);
  DiffOptions o;
  o.modes = {DiffMode::Step};
  o.subdivisions = 99;
  o.keep_series = true;
  const DiffResult r = diff_modes(b.doc, o);
  const ModeDiff& st = r.animations.at(0).modes.at(0);
  const ChannelDiff& ch = st.channels.at(0);
  EXPECT_NEAR(ch.max_angle_deg, 20.0 * 99.0 / 100.0, 1e-3);  // the last grid point before a key
  for (int seg = 0; seg < 4; ++seg) {
    // In each segment the error grows linearly and peaks at its last point before the next key.
    double peak = -1.0;
    float at = -1.0f;
    for (std::size_t i = 0; i < st.times.size(); ++i) {
      if (st.times[i] < times[seg] || st.times[i] >= times[seg + 1]) continue;
      if (ch.angle_deg[i] > peak) peak = ch.angle_deg[i], at = st.times[i];
      if (st.times[i] == times[seg]) {
        EXPECT_LT(ch.angle_deg[i], 1e-3);  // exact at the key
      }
    }
    EXPECT_NEAR(peak, 19.8, 2e-3) << "segment " << seg;
    EXPECT_NEAR(at, times[seg + 1] - 0.005f, 1e-4) << "segment " << seg;
  }
  EXPECT_NEAR(ch.max_object_mm, 2.0 * 30.0 * std::sin(19.8 * kPi / 360.0), 1e-3);
}

TEST(Diff, ParentRotatedByThetaMovesVerticesBy2DSinHalfTheta) {
  // A: root and a child 0.2 m along +x, both held at rest. B: the root turned by 40 degrees.
  const double theta = 40.0, d_mm = 30.0, child_mm = 200.0;
  auto make = [&](double root_deg) {
    Builder b;
    const int root = b.node("root", -1);
    const int child = b.node("child", root, glm::vec3(0.2f, 0.0f, 0.0f));
    Animation& a = b.animation("pose");
    Builder::rotation(a, root, Interpolation::Linear, {0.0f, 1.0f},
                      {about_z(root_deg), about_z(root_deg)});
    Builder::rotation(a, child, Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(0)});
    return b.doc;
  };
  const DiffResult r = diff_documents(make(0), make(theta));
  EXPECT_TRUE(r.structural.empty());
  const ModeDiff& md = r.animations.at(0).modes.at(0);
  const double s = std::sin(theta * kPi / 360.0);
  // The root's own vertices sit at d from the pivot.
  EXPECT_NEAR(md.channels.at(0).max_angle_deg, theta, 1e-3);
  EXPECT_NEAR(md.channels.at(0).max_object_mm, 2.0 * d_mm * s, 1e-3);
  // The child's farthest vertex sits at 0.2 m + d from the root's pivot; its local angle is 0.
  EXPECT_LT(md.channels.at(1).max_angle_deg, 1e-6);
  EXPECT_NEAR(md.channels.at(1).max_object_mm, 2.0 * (child_mm + d_mm) * s, 1e-2);
  EXPECT_NEAR(r.totals.at(0).max_object_mm, 2.0 * (child_mm + d_mm) * s, 1e-2);
  EXPECT_EQ(r.animations.at(0).modes.at(0).worst, 1);
}

TEST(Diff, SquadOnAGreatCircleAtConstantSpeedIsTheReference) {
  Builder b;
  const int n = b.node("joint", -1);
  std::vector<float> times = {0.0f, 0.3f, 0.5f, 1.1f, 1.2f};
  std::vector<glm::quat> values;
  for (float t : times) values.push_back(about_z(60.0 * t));
  Builder::rotation(b.animation("spin"), n, Interpolation::Linear, times, values);
  DiffOptions o;
  o.modes = {DiffMode::Squad, DiffMode::Nlerp};
  const DiffResult r = diff_modes(b.doc, o);
  EXPECT_LT(r.totals.at(0).max_angle_deg, 1e-3);
  EXPECT_GT(r.totals.at(1).max_angle_deg, 1e-3);  // nlerp is not (the test can tell)
}

TEST(Diff, RateResamplesWithTheModeAndPlaysAsGltf) {
  DiffOptions o;
  o.modes = {DiffMode::Slerp, DiffMode::Step, DiffMode::Squad};
  o.rate_hz = 4.0;
  const DiffResult r = diff_modes(two_keys(90), o);
  const ChannelDiff& sl = mode_of(r, "slerp").channels.at(0);
  EXPECT_EQ(sl.keys_cand, 5u);  // 0, 0.25, ..., 1
  EXPECT_EQ(sl.interpolation_cand, Interpolation::Linear);
  EXPECT_LT(sl.max_angle_deg, 1e-3);  // slerp of slerp samples on one arc is the arc
  const ChannelDiff& st = mode_of(r, "step").channels.at(0);
  EXPECT_EQ(st.interpolation_cand, Interpolation::Step);
  EXPECT_NEAR(st.max_angle_deg, 22.5 * 4.0 / 5.0, 1e-3);  // 22.5 deg per key, grid at 4/5
}

TEST(Diff, TwoFilesReportStructuralDifferences) {
  Builder b;
  const int root = b.node("root", -1);
  const int arm = b.node("arm", root, glm::vec3(0.0f, 0.1f, 0.0f));
  Animation& walk = b.animation("walk");
  Builder::rotation(walk, root, Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(10)});
  Builder::rotation(walk, arm, Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(30)});
  Builder::rotation(b.animation("run"), root, Interpolation::Linear, {0.0f, 2.0f},
                    {about_z(0), about_z(5)});
  const Document a = b.doc;
  Document c = a;
  c.path = "other.glb";
  c.animations[0].rotations[1].track.interpolation = Interpolation::Step;  // arm: STEP
  c.animations[0].rotations.erase(c.animations[0].rotations.begin());      // root: gone
  c.animations[1].name = "sprint";                                         // matched by index
  c.animations[1].end = 2.5f;
  c.animations[1].rotations[0].track.times.mut().back() = 2.5f;
  const DiffResult r = diff_documents(a, c);
  auto has = [&](const std::string& needle) {
    return std::any_of(r.structural.begin(), r.structural.end(),
                       [&](const std::string& s) { return s.find(needle) != std::string::npos; });
  };
  EXPECT_TRUE(has("rotation of node root missing in B")) << testing::PrintToString(r.structural);
  EXPECT_TRUE(has("rotation of node arm is LINEAR in A, STEP in B"));
  EXPECT_TRUE(has("'run' matched by index to B's 'sprint'"));
  EXPECT_TRUE(has("time range"));
  // The missing root rotation is compared with B's rest (identity): 10 degrees at t = 1.
  const ModeDiff& walk_diff = r.animations.at(0).modes.at(0);
  EXPECT_NEAR(walk_diff.channels.at(0).max_angle_deg, 10.0, 1e-3);
  // STEP arm against LINEAR arm: up to the full 30 degrees just before t = 1.
  EXPECT_GT(walk_diff.channels.at(1).max_angle_deg, 20.0);
  // A missing animation is a line too.
  Document d = a;
  d.animations.pop_back();
  const DiffResult r2 = diff_documents(a, d);
  EXPECT_NE(std::find(r2.structural.begin(), r2.structural.end(),
                      "animation 'run' missing in B (not compared)"),
            r2.structural.end());
}

TEST(Diff, RigAgainstItselfIsExactlyZero) {
  for (const char* rig : {"CesiumMan/CesiumMan.glb", "Fox/Fox.glb"}) {
    const Document a = load(test::testdata(rig));
    const Document b = load(test::testdata(rig));
    const DiffResult r = diff_documents(a, b);
    EXPECT_TRUE(r.structural.empty()) << rig;
    EXPECT_EQ(r.totals.at(0).max_angle_deg, 0.0) << rig;
    EXPECT_EQ(r.totals.at(0).max_object_mm, 0.0) << rig;
    ASSERT_FALSE(r.animations.empty());
    EXPECT_FALSE(r.animations[0].modes[0].channels.empty());
  }
}

TEST(Diff, FiguresAreThoseOfMeasure) {
  // nlerp playback of CesiumMan's keys: diff evaluates measure instant by instant on the dense
  // grid; measure over the whole animation must find the same maxima (up to float rounding of
  // the sampled keys: 1e-4 deg / mm absolute).
  const Document doc = load(test::testdata("CesiumMan/CesiumMan.glb"));
  DiffOptions o;
  o.modes = {DiffMode::Nlerp};
  const DiffResult r = diff_modes(doc, o);
  const Skeleton skeleton = make_skeleton(doc);
  for (std::size_t a = 0; a < doc.animations.size(); ++a) {
    const Animation& anim = doc.animations[a];
    std::vector<const RotationTrack*> tracks;
    for (const RotationChannel& rc : anim.rotations) tracks.push_back(&rc.track);
    MeasureOptions mo;
    mo.candidate_blend = Blend::Nlerp;
    const std::vector<NodeError> errors = measure(skeleton, anim, tracks, tracks, mo);
    const ModeDiff& md = r.animations.at(a).modes.at(0);
    double any = 0.0;
    for (const ChannelDiff& ch : md.channels) {
      const NodeError& e = errors.at(std::size_t(ch.node));
      EXPECT_NEAR(ch.max_angle_deg, e.max_angle_deg, 1e-4 + 1e-4 * e.max_angle_deg) << ch.node_name;
      EXPECT_NEAR(ch.max_object_mm, e.max_object_mm, 1e-4 + 1e-4 * e.max_object_mm) << ch.node_name;
      any = std::max(any, ch.max_object_mm);
    }
    EXPECT_GT(any, 0.0);  // nlerp does differ on this rig
  }
}

TEST(Diff, AgreesWithCleanReportOnTheSameResampling) {
  // clean --rate 30 measures its output against the source; diff --rate 30 --modes slerp
  // measures the same resampling, and diff source cleaned compares the written file.
  test::TempDir dir;
  const auto src = test::testdata("CesiumMan/CesiumMan.glb");
  CleanOptions co;
  co.rate_hz = 30.0;
  const CleanReport report = clean_file(src, dir / "clean.glb", co);
  ASSERT_GT(report.totals.max_object_mm, 0.0);

  DiffOptions o;
  o.modes = {DiffMode::Slerp};
  o.rate_hz = 30.0;
  const DiffResult modes = diff_modes(load(src), o);
  EXPECT_NEAR(modes.totals.at(0).max_object_mm, report.totals.max_object_mm,
              0.01 * report.totals.max_object_mm);
  EXPECT_NEAR(modes.totals.at(0).max_angle_deg, report.totals.max_angle_deg,
              0.01 * report.totals.max_angle_deg);

  const DiffResult files = diff_documents(load(src), load(dir / "clean.glb"));
  EXPECT_NEAR(files.totals.at(0).max_object_mm, report.totals.max_object_mm,
              0.01 * report.totals.max_object_mm);
  EXPECT_NEAR(files.totals.at(0).max_angle_deg, report.totals.max_angle_deg,
              0.01 * report.totals.max_angle_deg);
}

TEST(Diff, JsonNamesAreStable) {
  DiffOptions o;
  o.modes = {DiffMode::Slerp, DiffMode::Nlerp};
  const auto one = nlohmann::json::parse(diff_json(diff_modes(two_keys(90), o)));
  for (const char* m : {"slerp", "nlerp"}) {
    ASSERT_TRUE(one["modes"].contains(m));
    EXPECT_TRUE(one["modes"][m]["max_angle_deg"].is_number());
    EXPECT_TRUE(one["modes"][m]["max_object_mm"].is_number());
  }
  EXPECT_NEAR(one["modes"]["nlerp"]["max_angle_deg"].get<double>(), 0.9188, 0.01);
  const auto& ch = one["animations"][0]["modes"]["nlerp"]["channels"][0];
  for (const char* k : {"node", "node_name", "max_angle_deg", "mean_angle_deg", "max_object_mm",
                        "worst_time", "keys", "interpolation"})
    EXPECT_TRUE(ch.contains(k)) << k;
  const auto two = nlohmann::json::parse(diff_json(diff_documents(two_keys(90), two_keys(80))));
  EXPECT_NEAR(two["overall"]["max_angle_deg"].get<double>(), 10.0, 1e-3);
  EXPECT_TRUE(two["overall"]["max_object_mm"].is_number());
  EXPECT_TRUE(two["animations"][0]["channels"][0].contains("max_object_mm"));
}

TEST(Diff, CsvAndSvgCarryTheSeries) {
  DiffOptions o;
  o.keep_series = o.keep_path = true;
  const DiffResult r = diff_modes(two_keys(90), o);
  const std::string csv = diff_csv(r);
  EXPECT_EQ(csv.rfind("time,animation,node,mode,angle_deg,object_mm\n", 0), 0u);
  const std::size_t rows = std::size_t(std::count(csv.begin(), csv.end(), '\n')) - 1;
  EXPECT_EQ(rows, 2 * r.animations[0].modes[0].times.size());  // two modes, one channel
  EXPECT_NE(csv.find("\n0.2,turn,joint,nlerp,"), std::string::npos);
  ASSERT_TRUE(r.path.has_value());
  EXPECT_EQ(r.path->node_name, "joint");
  ASSERT_EQ(r.path->modes.size(), 2u);
  // The joint's vertex runs on a 30 mm circle about z.
  for (const glm::dvec3& p : r.path->reference) EXPECT_NEAR(glm::length(p), 0.030, 1e-6);
  const std::string svg = diff_svg(r);
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find("time (s)"), std::string::npos);
  EXPECT_NE(svg.find("error (mm)"), std::string::npos);
  EXPECT_NE(svg.find(">nlerp<"), std::string::npos);  // legend
  EXPECT_NE(svg.find("Virtual vertex path of joint"), std::string::npos);
}

}  // namespace
}  // namespace rotclean
