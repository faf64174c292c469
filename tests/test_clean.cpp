// The clean pipeline on synthetic documents built in memory (and on copies of bundled rigs for
// clean_file). Expectations are hand-computed rotations about z, whose angles add linearly, so
// every played value and every error is known in closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

// The cleaning stage alone: every key kept, stored as float (no compression), so what these
// tests check is normalization, sign continuity and resampling.
CleanOptions exact() {
  CleanOptions o;
  o.reduce = false;
  o.quantize = QuantizeMode::Float;
  return o;
}

constexpr double kPi = 3.14159265358979323846;

// Rotation by `deg` degrees about +z, built by hand: (w, x, y, z) = (cos(a/2), 0, 0, sin(a/2)).
glm::quat about_z(double deg) {
  const double h = deg * kPi / 360.0;
  return glm::quat(float(std::cos(h)), 0.0f, 0.0f, float(std::sin(h)));
}

// The angle about +z of a rotation that is known to be about z (sign-independent, degrees).
double z_angle_deg(const glm::quat& q) {
  const double s = q.w < 0 ? -1.0 : 1.0;
  return 2.0 * std::atan2(s * q.z, s * q.w) * 180.0 / kPi;
}

// Two nodes: a root at the origin and a skin joint one metre above it (its child).
Document two_node_doc() {
  Document doc;
  doc.path = "synthetic.glb";
  Node root;
  root.name = "root";
  root.children = {1};
  root.is_joint = true;
  Node bone;
  bone.name = "bone";
  bone.parent = 0;
  bone.translation = glm::vec3(0.0f, 1.0f, 0.0f);
  bone.is_joint = true;
  doc.nodes = {root, bone};
  Skin skin;
  skin.name = "skin";
  skin.joints = {0, 1};
  doc.skins = {skin};
  return doc;
}

// Adds a node to `doc` as a child of the root.
int add_child_node(Document& doc, const std::string& name) {
  Node n;
  n.name = name;
  n.parent = 0;
  n.translation = glm::vec3(0.0f, 0.5f, 0.0f);
  doc.nodes.push_back(n);
  const int index = int(doc.nodes.size()) - 1;
  doc.nodes[0].children.push_back(index);
  return index;
}

RotationTrack track(Interpolation interp, std::vector<float> times, std::vector<glm::quat> values) {
  RotationTrack t;
  t.interpolation = interp;
  t.times = std::move(times);
  t.values = std::move(values);
  if (interp == Interpolation::CubicSpline) {
    t.in_tangents.assign(t.values.size(), glm::quat(0.0f, 0.0f, 0.0f, 0.0f));
    t.out_tangents.assign(t.values.size(), glm::quat(0.0f, 0.0f, 0.0f, 0.0f));
  }
  return t;
}

void add_rotation(Animation& anim, int node, RotationTrack t) {
  ChannelInfo ci;
  ci.channel = int(anim.channels.size());
  ci.node = node;
  ci.path = Path::Rotation;
  ci.sampler = ci.channel;
  ci.interpolation = t.interpolation;
  ci.keys = t.times.size();
  ci.component_type = 5126;
  RotationChannel rc;
  rc.channel = ci.channel;
  rc.node = node;
  rc.sampler = ci.sampler;
  rc.source_interpolation = t.interpolation;
  rc.source_keys = t.times.size();
  if (anim.channels.empty()) {
    anim.start = t.times.front();
    anim.end = t.times.back();
  }
  anim.start = std::min(anim.start, t.times.front());
  anim.end = std::max(anim.end, t.times.back());
  rc.track = std::move(t);
  anim.channels.push_back(ci);
  anim.rotations.push_back(std::move(rc));
}

Document doc_with(RotationTrack t, const std::string& anim_name = "Walk") {
  Document doc = two_node_doc();
  Animation anim;
  anim.name = anim_name;
  add_rotation(anim, 1, std::move(t));
  doc.animations.push_back(std::move(anim));
  return doc;
}

double dot(const glm::quat& a, const glm::quat& b) {
  return double(a.x) * b.x + double(a.y) * b.y + double(a.z) * b.z + double(a.w) * b.w;
}

TEST(Clean, SignFlipsAreAllFixedAndPlaybackIsUnchanged) {
  // Keys every 40 degrees about z; keys 2, 3 and 6 stored with the opposite sign (same rotation).
  std::vector<float> times;
  std::vector<glm::quat> canonical, stored;
  for (int k = 0; k < 9; ++k) {
    times.push_back(0.25f * float(k));
    canonical.push_back(about_z(40.0 * k));
    const bool negate = k == 2 || k == 3 || k == 6;
    stored.push_back(negate ? -canonical.back() : canonical.back());
  }
  Document doc = doc_with(track(Interpolation::Linear, times, stored));
  const CleanReport report = clean_document(doc, exact());

  ASSERT_EQ(report.animations.size(), 1u);
  ASSERT_EQ(report.animations[0].channels.size(), 1u);
  const ChannelReport& c = report.animations[0].channels[0];
  EXPECT_EQ(c.flips_fixed, 3u);
  EXPECT_EQ(c.normalized, 0u);
  EXPECT_EQ(c.keys_in, 9u);
  EXPECT_EQ(c.keys_out, 9u);
  EXPECT_EQ(c.interpolation_out, Interpolation::Linear);
  EXPECT_EQ(c.node, 1);
  EXPECT_EQ(c.node_name, "bone");
  EXPECT_TRUE(c.is_joint);

  const RotationTrack& out = doc.animations[0].rotations[0].track;
  ASSERT_EQ(out.values.size(), 9u);
  EXPECT_EQ(out.times, times);
  for (std::size_t k = 0; k < out.values.size(); ++k) {
    EXPECT_NEAR(dot(out.values[k], canonical[k]), 1.0, 1e-6) << "key " << k;
    if (k > 0) {
      EXPECT_GT(dot(out.values[k - 1], out.values[k]), 0.0) << "key " << k;
    }
  }
  // Played by a short-arc player, source and output are the same motion.
  EXPECT_LE(c.max_angle_deg, 1e-3);
  EXPECT_LE(c.max_object_mm, 1e-3);
  EXPECT_LE(report.totals.max_angle_deg, 1e-3);
  EXPECT_EQ(report.totals.flips_fixed, 3u);
  EXPECT_EQ(report.totals.channels, 1u);
  EXPECT_EQ(report.totals.animations, 1u);
}

TEST(Clean, NonUnitKeysAreCountedNormalizedAndWarned) {
  std::vector<glm::quat> values = {about_z(0) * 1.5f, about_z(30), about_z(60) * 0.5f,
                                   about_z(90) * 1.0005f};  // the last is within 1e-3: not counted
  Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1.0f, 2.0f, 3.0f}, values));
  const CleanReport report = clean_document(doc, exact());
  const ChannelReport& c = report.animations[0].channels[0];
  EXPECT_EQ(c.normalized, 2u);
  EXPECT_EQ(report.totals.normalized, 2u);
  ASSERT_EQ(report.warnings.size(), 1u);
  EXPECT_NE(report.warnings[0].find("normalized 2"), std::string::npos) << report.warnings[0];
  EXPECT_NE(report.warnings[0].find("channel 0"), std::string::npos) << report.warnings[0];
  const RotationTrack& out = doc.animations[0].rotations[0].track;
  for (std::size_t k = 0; k < out.values.size(); ++k) {
    EXPECT_NEAR(std::sqrt(dot(out.values[k], out.values[k])), 1.0, 1e-6) << "key " << k;
    EXPECT_NEAR(z_angle_deg(out.values[k]), 30.0 * double(k), 1e-4) << "key " << k;
  }
  EXPECT_LE(c.max_angle_deg, 1e-3);  // measured against the normalized source
}

TEST(Clean, StrictRefusesNonUnitKeys) {
  Document doc = doc_with(
      track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(30) * 1.01f}), "Run");
  CleanOptions options = exact();
  options.strict = true;
  try {
    clean_document(doc, options);
    FAIL() << "expected an InputError";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("synthetic.glb"), std::string::npos) << what;
    EXPECT_NE(what.find("\"Run\""), std::string::npos) << what;
    EXPECT_NE(what.find("key 1"), std::string::npos) << what;
    EXPECT_NE(what.find("strict"), std::string::npos) << what;
  }
  // Within tolerance is no repair, so --strict accepts it.
  Document ok = doc_with(
      track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(30) * 1.0005f}), "Run");
  EXPECT_NO_THROW(clean_document(ok, options));
}

TEST(Clean, AllZeroOrNonFiniteKeyIsAnInputErrorNamingFileAnimationChannelAndKey) {
  const glm::quat bad_keys[] = {glm::quat(0.0f, 0.0f, 0.0f, 0.0f),
                                glm::quat(std::nanf(""), 0.0f, 0.0f, 1.0f),
                                glm::quat(1.0f, INFINITY, 0.0f, 0.0f)};
  for (const glm::quat& bad : bad_keys) {
    Document doc = doc_with(
        track(Interpolation::Linear, {0.0f, 1.0f, 2.0f}, {about_z(0), about_z(10), bad}), "Jump");
    try {
      clean_document(doc, exact());
      FAIL() << "expected an InputError";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("synthetic.glb"), std::string::npos) << what;
      EXPECT_NE(what.find("animation 0 \"Jump\""), std::string::npos) << what;
      EXPECT_NE(what.find("channel 0"), std::string::npos) << what;
      EXPECT_NE(what.find("key 2"), std::string::npos) << what;
    }
  }
}

TEST(Clean, CubicSplineAtSourceRateKeepsItsSigns) {
  // A player applies no short-arc rule to CUBICSPLINE: the negated middle key is part of the
  // motion (it swings through the far hemisphere) and must stay as written.
  std::vector<glm::quat> values = {about_z(0), -about_z(40), about_z(80)};
  RotationTrack t = track(Interpolation::CubicSpline, {0.0f, 0.5f, 1.0f}, values);
  t.in_tangents[1] = glm::quat(0.1f, 0.2f, 0.3f, 0.4f);  // tangents are kept as stored
  t.out_tangents[2] = glm::quat(-0.5f, 0.0f, 0.25f, 0.0f);
  const RotationTrack source = t;
  Document doc = doc_with(t);
  const CleanReport report = clean_document(doc, exact());
  const ChannelReport& c = report.animations[0].channels[0];
  EXPECT_EQ(c.interpolation_in, Interpolation::CubicSpline);
  EXPECT_EQ(c.interpolation_out, Interpolation::CubicSpline);
  EXPECT_EQ(c.flips_fixed, 0u);
  EXPECT_EQ(c.keys_out, 3u);
  const RotationTrack& out = doc.animations[0].rotations[0].track;
  EXPECT_EQ(out.interpolation, Interpolation::CubicSpline);
  ASSERT_EQ(out.values.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_NEAR(dot(out.values[k], source.values[k]), 1.0, 1e-6) << "key " << k;  // same sign
    EXPECT_EQ(out.in_tangents[k], source.in_tangents[k]);
    EXPECT_EQ(out.out_tangents[k], source.out_tangents[k]);
  }
  EXPECT_LE(c.max_angle_deg, 1e-3);
}

// The spec's cubic Hermite of a CUBICSPLINE rotation track at time t (3.11, written out here as
// an independent check), normalized.
glm::dquat hermite_at(const RotationTrack& t, double time) {
  std::size_t k = 0;
  while (k + 2 < t.times.size() && time >= t.times[k + 1]) ++k;
  const double dt = t.times[k + 1] - t.times[k];
  const double s = std::clamp((time - t.times[k]) / dt, 0.0, 1.0), s2 = s * s, s3 = s2 * s;
  const double a = 2 * s3 - 3 * s2 + 1, b = (s3 - 2 * s2 + s) * dt, c = -2 * s3 + 3 * s2,
               d = (s3 - s2) * dt;
  auto dq = [](const glm::quat& q) { return glm::dquat(q.w, q.x, q.y, q.z); };
  const glm::dquat q = a * dq(t.values[k]) + b * dq(t.out_tangents[k]) + c * dq(t.values[k + 1]) +
                       d * dq(t.in_tangents[k + 1]);
  return q * (1.0 / std::sqrt(glm::dot(q, q)));
}

// glTF allows normalized integers for every rotation output, CUBICSPLINE included: a spline
// whose tangents fit in [-1, 1] is stored in shorts when its decoded curve fits the budget (the
// bone's vertices at 30 mm: 0.1 mm is 0.19 degrees), its keys and signs kept; one whose tangents
// do not fit stays float.
TEST(Clean, CubicSplineTracksAreQuantizedWithinTheBudget) {
  // A turn about z at 30 degrees a second: tangents (d/dt of the key) of 0.26 at most.
  const double rate = 30.0 * kPi / 180.0;
  std::vector<glm::quat> values, tangents;
  for (int k = 0; k < 4; ++k) {
    const double h = k * rate / 2.0;
    values.push_back(about_z(30.0 * k));
    tangents.push_back(
        glm::quat(float(-std::sin(h) * rate / 2), 0.0f, 0.0f, float(std::cos(h) * rate / 2)));
  }
  for (bool large : {false, true}) {
    RotationTrack t = track(Interpolation::CubicSpline, {0.0f, 1.0f, 2.0f, 3.0f}, values);
    t.in_tangents = t.out_tangents = tangents;
    if (large) t.out_tangents[1].z = 1.5f;  // beyond what a normalized integer holds
    const RotationTrack source = t;
    Document doc = doc_with(t);
    const CleanReport report = clean_document(doc, CleanOptions{});
    EXPECT_EQ(report.animations[0].nodes_over_budget, 0u);
    const RotationChannel& rc = doc.animations[0].rotations[0];
    EXPECT_EQ(rc.track.interpolation, Interpolation::CubicSpline);
    ASSERT_EQ(rc.track.times, source.times);
    EXPECT_EQ(rc.encoding, large ? Encoding::Float : Encoding::Int16);
    double worst = 0.0;
    for (double time = 0.0; time <= 3.0; time += 0.001) {
      const glm::dquat a = hermite_at(source, time), b = hermite_at(rc.track, time);
      worst = std::max(worst, 2.0 * std::acos(std::min(1.0, std::abs(glm::dot(a, b)))));
    }
    EXPECT_LE(worst * 180.0 / kPi, 0.19) << (large ? "float" : "shorts");
    if (!large) {
      EXPECT_GT(worst, 0.0) << "quantized";
    }
    for (std::size_t k = 0; k < 4; ++k) EXPECT_GT(dot(rc.track.values[k], source.values[k]), 0.99);
  }
}

TEST(Clean, Rate30PutsKeysOnTheExactGridAndKeepsTheLastKeyTime) {
  // 100 degrees per second about z from t = 0.1 to t = 1.0 (0 -> 30 -> 90 degrees).
  Document doc = doc_with(
      track(Interpolation::Linear, {0.1f, 0.4f, 1.0f}, {about_z(0), about_z(30), about_z(90)}));
  // A STEP track in the same animation keeps its own key times (only its jumps could move).
  const int other = add_child_node(doc, "stepper");
  add_rotation(doc.animations[0], other,
               track(Interpolation::Step, {0.1f, 0.55f}, {about_z(0), -about_z(45)}));
  CleanOptions options = exact();
  options.rate_hz = 30.0;
  const CleanReport report = clean_document(doc, options);

  const RotationTrack& out = doc.animations[0].rotations[0].track;
  EXPECT_EQ(out.interpolation, Interpolation::Linear);
  // 0.9 s at 30 Hz: 27 intervals, 28 keys, the last exactly at the end (no drift).
  ASSERT_EQ(out.times.size(), 28u);
  EXPECT_EQ(out.times.front(), 0.1f);
  EXPECT_EQ(out.times.back(), 1.0f);
  for (std::size_t i = 0; i < out.times.size(); ++i) {
    EXPECT_NEAR(out.times[i], 0.1 + double(i) / 30.0, 1e-6) << "key " << i;
    EXPECT_NEAR(z_angle_deg(out.values[i]), 100.0 * (double(out.times[i]) - 0.1), 1e-3)
        << "key " << i;
    if (i > 0) {
      EXPECT_GT(out.times[i], out.times[i - 1]);
    }
  }
  const ChannelReport& c = report.animations[0].channels[0];
  EXPECT_EQ(c.keys_in, 3u);
  EXPECT_EQ(c.keys_out, 28u);
  EXPECT_LE(c.max_angle_deg, 1e-3);  // constant angular speed: slerp on any grid is exact

  const RotationTrack& step = doc.animations[0].rotations[1].track;
  EXPECT_EQ(step.interpolation, Interpolation::Step);
  EXPECT_EQ(step.times, (std::vector<float>{0.1f, 0.55f}));
  EXPECT_EQ(report.animations[0].channels[1].flips_fixed, 1u);
  EXPECT_GT(dot(step.values[0], step.values[1]), 0.0);
  EXPECT_LE(report.animations[0].channels[1].max_angle_deg, 1e-3);
  EXPECT_EQ(report.totals.keys_out, 30u);
}

TEST(Clean, CubicSplineWithARateBecomesContinuousLinear) {
  Document doc = doc_with(track(Interpolation::CubicSpline, {0.0f, 0.5f, 1.0f},
                                {about_z(0), about_z(40), -about_z(80)}));
  CleanOptions options = exact();
  options.rate_hz = 30.0;
  const CleanReport report = clean_document(doc, options);
  const RotationTrack& out = doc.animations[0].rotations[0].track;
  EXPECT_EQ(out.interpolation, Interpolation::Linear);
  EXPECT_EQ(report.animations[0].channels[0].interpolation_out, Interpolation::Linear);
  ASSERT_EQ(out.times.size(), 31u);
  EXPECT_EQ(out.times.back(), 1.0f);
  for (std::size_t i = 1; i < out.values.size(); ++i)
    EXPECT_GE(dot(out.values[i - 1], out.values[i]), 0.0) << "key " << i;
}

TEST(Clean, NlerpResamplingErrorMatchesTheClosedForm) {
  // One 90-degree LINEAR segment over 1 s resampled at 4 Hz with nlerp. The keys at t = 1/4 and
  // 3/4 lag the slerp a player would play by 22.5 - 2 atan2(sin 45 / 4, 3/4 + cos 45 / 4)
  // degrees; between keys both rotate about z, so the error is linear and peaks at those keys.
  const double expected_deg =
      22.5 -
      2.0 * std::atan2(0.25 * std::sin(kPi / 4), 0.75 + 0.25 * std::cos(kPi / 4)) * 180 / kPi;
  ASSERT_NEAR(expected_deg, 0.9019, 1e-3);  // the "about 0.9 degrees at 90 degrees" of DESIGN.md
  for (double shell : {30.0, 60.0}) {
    Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(90)}));
    CleanOptions options = exact();
    options.rate_hz = 4.0;
    options.interp = Blend::Nlerp;
    options.shell_mm = shell;
    const CleanReport report = clean_document(doc, options);
    const ChannelReport& c = report.animations[0].channels[0];
    EXPECT_EQ(c.keys_out, 5u);
    EXPECT_NEAR(c.max_angle_deg, expected_deg, 2e-3);
    // The joint's virtual vertices perpendicular to z move along a chord of that angle.
    const double chord_mm = 2.0 * shell * std::sin(expected_deg * kPi / 360.0);
    EXPECT_NEAR(c.max_object_mm, chord_mm, 2e-3 * chord_mm) << "shell " << shell;
    EXPECT_DOUBLE_EQ(report.totals.max_angle_deg, c.max_angle_deg);
    EXPECT_DOUBLE_EQ(report.totals.max_object_mm, c.max_object_mm);
  }
  // The same resampling with slerp is exact.
  Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(90)}));
  CleanOptions options = exact();
  options.rate_hz = 4.0;
  EXPECT_LE(clean_document(doc, options).totals.max_angle_deg, 1e-3);
}

// Constant tracks: one key each where another channel keeps the animation's duration; where
// none does, exactly one keeps its pair, so the clip's length (a player's longest input) stays.
// The poses are the source's (the constant value is held at every time either way).
TEST(Clean, ConstantTracksKeepOneKeyWhileTheDurationStays) {
  const glm::quat still = glm::angleAxis(0.3f, glm::vec3(0, 0, 1));
  const glm::quat moved = glm::angleAxis(0.9f, glm::vec3(0, 0, 1));
  for (bool moving : {true, false}) {
    Document doc = two_node_doc();
    Animation anim;
    const int a = add_child_node(doc, "a"), b = add_child_node(doc, "b");
    add_rotation(anim, a, track(Interpolation::Linear, {0.0f, 1.0f, 2.0f}, {still, still, still}));
    add_rotation(anim, b, track(Interpolation::Linear, {0.0f, 2.0f}, {still, still}));
    if (moving) add_rotation(anim, 1, track(Interpolation::Linear, {0.0f, 2.0f}, {still, moved}));
    doc.animations.push_back(std::move(anim));
    CleanOptions options;
    const CleanReport report = clean_document(doc, options);
    EXPECT_EQ(report.animations[0].nodes_over_budget, 0u);
    const Animation& out = doc.animations[0];
    std::size_t pairs = 0;
    float end = 0.0f;
    for (const RotationChannel& rc : out.rotations) {
      end = std::max(end, rc.track.times.back());
      if (rc.node == 1) continue;
      EXPECT_LE(rc.track.times.size(), 2u);
      pairs += rc.track.times.size() == 2;
      for (const glm::quat& q : rc.track.values) EXPECT_GT(std::abs(dot(q, still)), 0.99999);
    }
    EXPECT_EQ(end, 2.0f) << "the duration";
    EXPECT_EQ(pairs, moving ? 0u : 1u) << (moving ? "a moving track spans it" : "one keeps it");
  }
}

// The final check samples every compressed animation at 1 kHz; a key time a day away (a broken
// exporter, a fuzzed file) is an input error naming the file and the span, not an unexpected
// exception from the grid.
TEST(Clean, AnimationTooLongForTheFinalCheckIsAnInputError) {
  Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1e9f}, {about_z(0), about_z(30)}));
  try {
    clean_document(doc, CleanOptions{});
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("synthetic.glb"), std::string::npos) << what;
    EXPECT_NE(what.find("spans"), std::string::npos) << what;
  }
  Document lossless =
      doc_with(track(Interpolation::Linear, {0.0f, 1e9f}, {about_z(0), about_z(30)}));
  EXPECT_NO_THROW(clean_document(lossless, exact()));  // nothing to bound: no 1 kHz check
}

TEST(Clean, BadOptionsAreUsageErrors) {
  Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(9)}));
  CleanOptions options = exact();
  options.rate_hz = 0.0;
  EXPECT_THROW(clean_document(doc, options), UsageError);
  options.rate_hz = -30.0;
  EXPECT_THROW(clean_document(doc, options), UsageError);
  options.rate_hz = std::nullopt;
  options.shell_mm = 0.0;
  EXPECT_THROW(clean_document(doc, options), UsageError);
}

TEST(Report, JsonHasTheStableNames) {
  Document doc = doc_with(track(Interpolation::Linear, {0.0f, 1.0f, 2.0f},
                                {about_z(0), -about_z(10), about_z(20) * 2.0f}));
  CleanReport report = clean_document(doc, exact());
  report.output = "out.glb";
  const auto j = nlohmann::json::parse(report_json(report));
  for (const char* key :
       {"input", "output", "seconds", "warnings", "repairs", "animations", "totals"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"strided_accessors", "min_max_fixed", "duplicate_times"})
    EXPECT_TRUE(j["repairs"].contains(key)) << key;
  const auto& t = j["totals"];
  EXPECT_EQ(t["animations"], 1);
  EXPECT_EQ(t["channels"], 1);
  EXPECT_EQ(t["keys_in"], 3);
  EXPECT_EQ(t["keys_out"], 3);
  EXPECT_EQ(t["flips_fixed"], 1);  // -q1 after q0; q2 then agrees with the fixed q1
  EXPECT_EQ(t["normalized"], 1);
  EXPECT_TRUE(t["max_angle_deg"].is_number());
  EXPECT_TRUE(t["max_object_mm"].is_number());
  // 3 float keys: 3 x 16 bytes of values + 3 x 4 bytes of times, in and out (nothing compressed).
  EXPECT_EQ(t["rotation_bytes_in"], 60);
  EXPECT_EQ(t["rotation_bytes_out"], 60);
  EXPECT_EQ(t["nodes_over_budget"], 0);
  const auto& a = j["animations"][0];
  EXPECT_EQ(a["index"], 0);
  EXPECT_EQ(a["name"], "Walk");
  EXPECT_NEAR(a["duration"].get<double>(), 2.0, 1e-9);
  const auto& c = a["channels"][0];
  EXPECT_EQ(c["channel"], 0);
  EXPECT_EQ(c["node"], 1);
  EXPECT_EQ(c["node_name"], "bone");
  EXPECT_EQ(c["joint"], true);
  EXPECT_EQ(c["interpolation_in"], "LINEAR");
  EXPECT_EQ(c["interpolation_out"], "LINEAR");
  for (const char* key : {"keys_in", "keys_out", "flips_fixed", "normalized", "max_angle_deg",
                          "max_object_mm", "encoding_in", "encoding_out", "meshopt_bits",
                          "constant", "dropped", "tolerance_deg", "bytes_in", "bytes_out", "ratio"})
    EXPECT_TRUE(c.contains(key)) << key;
  EXPECT_EQ(c["encoding_out"], "float");
  EXPECT_EQ(c["bytes_out"], 60);
  for (const char* key : {"max_error_mm", "player", "quantize", "reduce", "drop_rest",
                          "shared_times", "meshopt", "joint_error_mm"})
    EXPECT_TRUE(j["options"].contains(key)) << key;
  EXPECT_EQ(j["warnings"].size(), 1u);
}

TEST(Report, TableShowsTheTenWorstChannelsAndCountsTheRest) {
  Document doc = two_node_doc();
  Animation anim;
  anim.name = "Many";
  for (int i = 0; i < 12; ++i) {
    std::string name = "n";  // appended: GCC 12 warns falsely on "n" + std::string
    name += std::to_string(i);
    const int node = add_child_node(doc, name);
    // Channel i turns i * 10 degrees in one second: resampled with nlerp, larger turns err more.
    add_rotation(anim, node,
                 track(Interpolation::Linear, {0.0f, 1.0f}, {about_z(0), about_z(10.0 * i)}));
  }
  doc.animations.push_back(anim);
  CleanOptions options = exact();
  options.rate_hz = 3.0;
  options.interp = Blend::Nlerp;
  const CleanReport report = clean_document(doc, options);
  const std::string table = report_table(report);
  EXPECT_NE(table.find("... 2 more"), std::string::npos) << table;
  EXPECT_NE(table.find("n11"), std::string::npos) << table;   // the worst is shown
  EXPECT_EQ(table.find(" n0 "), std::string::npos) << table;  // a zero-error channel is not
  EXPECT_NE(table.find("total:"), std::string::npos) << table;
}

// clean_file needs the glTF io module; these run on a copy of a bundled rig.
TEST(CleanFile, RefusesToOverwriteTheInputUnlessInPlace) {
  test::TempDir dir;
  const auto in = dir / "CesiumMan.glb";
  std::filesystem::copy_file(test::testdata("CesiumMan/CesiumMan.glb"), in);
  const auto before = test::read_bytes(in);
  EXPECT_THROW(clean_file(in, in, {}), UsageError);
  EXPECT_THROW(clean_file(in, dir.path / "." / "CesiumMan.glb", {}), UsageError);
  EXPECT_EQ(test::read_bytes(in), before);
  const CleanReport report = clean_file(in, in, {}, /*in_place=*/true);
  EXPECT_EQ(report.output, in.string());
  EXPECT_NO_THROW(load(in));
}

TEST(CleanFile, MissingInputIsAnInputErrorAndWritesNothing) {
  test::TempDir dir;
  EXPECT_THROW(clean_file(dir / "nope.glb", dir / "out.glb", {}), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.glb"));
}

}  // namespace
}  // namespace rotclean
