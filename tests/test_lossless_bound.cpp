// The lossless clean's proven bound (src/lossless_bound.hpp, README "Lossless cleans: a proven
// bound") against what it bounds, measured independently:
// - one segment: three.js's slerpFlat of raw keys (playback.hpp, itself tested against the
//   formula) against Eigen's slerp of the normalized keys, with Eigen's matrices and SVD, on a
//   fine grid of the segment, for lengths from float rounding to 0.2 and angles up to ~180 deg;
// - the constant the proof rests on, checked on a grid;
// - the whole pose: the metric on a 10 kHz grid (plus every key) on a synthetic rig with
//   off-unit keys, non-uniform and animated scales, a fixed matrix, cubic translations and every
//   rotation interpolation; on every testdata rig and a generated clip after a lossless clean.
// Each also checks the bound is not loose beyond a stated factor, so a bound inflated into
// uselessness fails as surely as one that does not hold.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <numbers>
#include <random>

#include "lossless_bound.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/playback.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {
namespace fs = std::filesystem;

Eigen::Quaterniond eig(const glm::dquat& q) { return Eigen::Quaterniond(q.w, q.x, q.y, q.z); }

// A key turning by up to `max_angle` from `from`, stored as float with length^2 1 + e.
glm::quat key_near(const glm::dquat& from, double max_angle, double e, std::mt19937& rng) {
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::Vector3d axis(n(rng), n(rng), n(rng));
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(max_angle * u(rng), axis.normalized()));
  const Eigen::Quaterniond q = eig(from) * turn;
  const double s = std::sqrt(1.0 + e) * (u(rng) < 0.5 ? -1.0 : 1.0);  // either sign
  return glm::quat(float(q.w() * s), float(q.x() * s), float(q.y() * s), float(q.z() * s));
}

glm::dquat random_unit(std::mt19937& rng) {
  std::normal_distribution<double> n;
  glm::dquat q(n(rng), n(rng), n(rng), n(rng));
  return q * (1.0 / std::sqrt(glm::dot(q, q)));
}

// |C - R|, C = I + |p|^2 (R(p^) - I) as three's compose builds it, R = R(r), by Eigen's SVD.
double matrix_gap(const glm::dquat& p, const Eigen::Quaterniond& r) {
  const Eigen::Quaterniond ep = eig(p);
  const Eigen::Matrix3d c =
      Eigen::Matrix3d::Identity() +
      ep.squaredNorm() * (ep.normalized().toRotationMatrix() - Eigen::Matrix3d::Identity());
  const Eigen::Matrix3d d = c - r.toRotationMatrix();
  return Eigen::JacobiSVD<Eigen::Matrix3d>(d).singularValues()(0);
}

TEST(LosslessBound, SegmentBoundsWhatThreeJsPlaysAgainstEigenSlerp) {
  std::mt19937 rng(11);
  const double lengths[] = {0.0, 1e-7, 1e-5, 1e-3, 1e-2, 0.2};
  const double angles[] = {1e-9, 1e-6, 1e-3, 0.05, 0.5, 1.5, 2.8, 3.1};  // rotation, radians
  int checked = 0;
  double worst_use = 0.0;  // the largest measured / bound of the matrix gap
  for (int trial = 0; trial < 1500; ++trial) {
    const double ea = lengths[trial % 6] * (trial % 2 ? 1 : -1);
    const double eb = lengths[(trial / 6) % 6] * (trial % 3 ? 1 : -1);
    const glm::dquat base = random_unit(rng);
    const glm::quat a = key_near(base, 0.0, ea, rng);
    const glm::quat b = key_near(base, angles[(trial / 36) % 8], eb, rng);
    const std::optional<detail::SegmentBound> bound = detail::segment_bound(a, b);
    if (!bound) continue;  // within 1e-9 of a half turn: outside the proof, measured instead
    const glm::dquat da(a.w, a.x, a.y, a.z), db(b.w, b.x, b.y, b.z);
    const Eigen::Quaterniond na = eig(da).normalized(), nb = eig(db).normalized();
    for (int k = 1; k < 200; ++k) {
      const double s = k < 190 ? k / 190.0 : 1.0 - std::pow(10.0, -(k - 188));
      const glm::dquat p = three_slerp(da, db, s);
      const Eigen::Quaterniond r = na.slerp(s, nb);  // Eigen takes the short arc
      const double len = std::abs(glm::dot(p, p) - 1.0);
      const double angle = eig(p).normalized().angularDistance(r);
      const double gap = matrix_gap(p, r);
      ASSERT_LE(len, bound->length + 1e-15) << trial << " s " << s;
      ASSERT_LE(angle, bound->angle + 1e-12) << trial << " s " << s;
      ASSERT_LE(gap, bound->matrix + 1e-12) << trial << " s " << s;
      if (bound->matrix > 1e-9) worst_use = std::max(worst_use, gap / bound->matrix);
      ++checked;
    }
  }
  EXPECT_GT(checked, 250000);
  // The length part is attained at the keys, so some segment uses most of its bound.
  EXPECT_GT(worst_use, 0.3);
}

// The track's vectorized kernel is segment_bound's arithmetic exactly: on a one-node rig the
// angle bound is the largest of the segments' (and the length bound, with the keys', likewise).
TEST(LosslessBound, TrackKernelIsTheScalarSegmentBound) {
  std::mt19937 rng(3);
  Skeleton s;
  s.parent = {-1};
  s.order = {0};
  s.has_matrix = {false};
  s.matrix = {glm::dmat4(1.0)};
  s.rest_rotation = {glm::dquat(1, 0, 0, 0)};
  s.rest_translation = {glm::dvec3(0)};
  s.rest_scale = {glm::dvec3(1)};
  for (double step : {1e-6, 0.01, 0.5, 2.0}) {
    Animation anim;
    RotationChannel c;
    c.node = 0;
    c.track.interpolation = Interpolation::Linear;
    std::uniform_real_distribution<double> e(-1e-3, 1e-3);
    glm::dquat at = random_unit(rng);
    for (int k = 0; k < 700; ++k) {  // chunks of 256 and a partial one
      c.track.times.push_back(0.01f * float(k));
      const glm::quat q = key_near(at, step, e(rng), rng);
      at = glm::dquat(q.w, q.x, q.y, q.z);
      c.track.values.push_back(k % 97 == 5 ? c.track.values.back() : q);  // some equal pairs
    }
    double angle = 0.0;
    for (std::size_t k = 0; k + 1 < c.track.values.size(); ++k)
      angle =
          std::max(angle, detail::segment_bound(c.track.values[k], c.track.values[k + 1])->angle);
    anim.rotations.push_back(c);
    const RotationTrack* t = &anim.rotations[0].track;
    const auto bound = detail::bound_decoded_play(s, anim, std::span(&t, 1), 30.0);
    ASSERT_TRUE(bound.has_value());
    EXPECT_EQ((*bound)[0].max_angle_deg, angle * 180.0 / std::numbers::pi) << step;
  }
}

// The proof's one constant: s cot(s t) - cot t <= (4 / pi^2) t for s in [0, 1], t in (0, pi/2].
TEST(LosslessBound, WeightSlopeConstantHolds) {
  double worst = 0.0;
  for (int i = 1; i <= 400; ++i)
    for (int j = 0; j <= 400; ++j) {
      const double t = std::numbers::pi / 2 * i / 400.0, s = j / 400.0;
      const double st = s * t;
      const double h = (s == 0.0 ? 1.0 / t : s * std::cos(st) / std::sin(st)) - 1.0 / std::tan(t);
      worst = std::max(worst, h / t);
    }
  EXPECT_LE(worst, 4.0 / (std::numbers::pi * std::numbers::pi) + 1e-12);
  EXPECT_GT(worst, 0.40);  // reached at t = pi/2, s -> 0: the constant is not slack
}

// Keys along a random walk of up to `step` radians, each stored with length^2 1 + e, |e| <= 9e-4
// (below the 1e-3 at which a clean normalizes, so the output keeps them).
RotationTrack walk(Interpolation interpolation, std::vector<float> times, double step,
                   std::mt19937& rng) {
  RotationTrack t;
  t.interpolation = interpolation;
  t.times = std::move(times);
  std::uniform_real_distribution<double> e(-9e-4, 9e-4);
  glm::dquat at = random_unit(rng);
  for (std::size_t k = 0; k < t.times.size(); ++k) {
    const glm::quat q = key_near(at, step, e(rng), rng);
    at = glm::normalize(glm::dquat(q.w, q.x, q.y, q.z));
    if (k > 0 && glm::dot(glm::dquat(t.values.back()), at) < 0) at = -at;
    t.values.push_back(glm::quat(at * std::sqrt(1.0 + e(rng))));
  }
  if (interpolation == Interpolation::CubicSpline) {
    t.in_tangents.assign(t.values.size(), glm::quat(0.1f, 0.2f, -0.1f, 0.0f));
    t.out_tangents.assign(t.values.size(), glm::quat(-0.2f, 0.1f, 0.0f, 0.1f));
  }
  return t;
}

// A rig the bound must get right in every part: nodes 0 (scaled root) > 1 (fixed matrix) >
// 2 (LINEAR, cubic translation) > 3 (STEP, animated non-uniform scale) > 4 (CUBICSPLINE) > 5
// (leaf, no channel); 6 a second root with large LINEAR steps.
struct SyntheticRig {
  Skeleton skeleton;
  Animation anim;
};

SyntheticRig synthetic_rig() {
  std::mt19937 rng(5);
  SyntheticRig r;
  Skeleton& s = r.skeleton;
  s.parent = {-1, 0, 1, 2, 3, 4, -1};
  s.order = {0, 1, 2, 3, 4, 5, 6};
  s.has_matrix.assign(7, false);
  s.matrix.assign(7, glm::dmat4(1.0));
  s.rest_rotation.assign(7, glm::dquat(1, 0, 0, 0));
  s.rest_translation = {{0, 1, 0},     {0.2, 0.3, 0}, {0, 0.4, 0.1}, {0, 0.5, 0},
                        {0.1, 0.3, 0}, {0, 0.25, 0},  {2, 0, 0}};
  s.rest_scale = {{1.5, 1.5, 1.5}, {1, 1, 1},     {1, 1, 1}, {1, 1, 1},
                  {1, 1, 1},       {0.8, 1.2, 1}, {1, 1, 1}};
  s.has_matrix[1] = true;
  s.matrix[1] =
      glm::translate(glm::dmat4(1.0), glm::dvec3(0.2, 0.3, 0)) *
      glm::dmat4(glm::mat3_cast(glm::angleAxis(0.7, glm::normalize(glm::dvec3(1, 2, 3))))) *
      glm::scale(glm::dmat4(1.0), glm::dvec3(1.1, 0.9, 1.3));
  std::vector<float> times;
  for (int k = 0; k <= 40; ++k) times.push_back(0.05f * k + (k % 3 == 1 ? 0.013f : 0.0f));
  auto rotation = [&](int node, RotationTrack t) {
    RotationChannel c;
    c.node = node;
    c.track = std::move(t);
    r.anim.rotations.push_back(std::move(c));
  };
  rotation(2, walk(Interpolation::Linear, times, 0.6, rng));
  rotation(3, walk(Interpolation::Step, times, 0.6, rng));
  rotation(4, walk(Interpolation::CubicSpline, times, 0.3, rng));
  rotation(6, walk(Interpolation::Linear, times, 2.5, rng));
  Vec3Channel tr;
  tr.node = 2;
  tr.track.interpolation = Interpolation::CubicSpline;
  tr.track.times = times;
  for (std::size_t k = 0; k < times.size(); ++k) {
    tr.track.values.push_back(glm::vec3(0.1f * std::sin(float(k)), 0.4f, 0.1f));
    tr.track.in_tangents.push_back(glm::vec3(0.5f, -0.3f, 0.2f));
    tr.track.out_tangents.push_back(glm::vec3(-0.4f, 0.6f, 0.1f));
  }
  r.anim.translations.push_back(tr);
  Vec3Channel sc;
  sc.node = 3;
  sc.track.interpolation = Interpolation::Linear;
  sc.track.times = times;
  for (std::size_t k = 0; k < times.size(); ++k)
    sc.track.values.push_back(glm::vec3(1.0f + 0.3f * std::sin(float(k)), 0.7f, 1.4f));
  r.anim.scales.push_back(sc);
  r.anim.start = times.front();
  r.anim.end = times.back();
  return r;
}

// The 10 kHz grid (plus every key and 8 points between keys) of the candidate played as decoded
// against the same tracks normalized: what bound_decoded_play promises to bound.
std::vector<NodeError> measured_10khz(const Skeleton& skeleton, const Animation& anim,
                                      std::span<const RotationTrack* const> reference,
                                      std::span<const RotationTrack* const> written) {
  MeasureOptions mo;
  mo.grid_hz = 10000.0;
  mo.subdivisions = 8;
  mo.candidate_as_decoded = true;
  mo.jobs = 2;
  return measure(skeleton, anim, reference, written, mo);
}

// Per node: measured <= bound. And the bound not loose beyond `slack`: at the animation's worst
// node (the figure the report prints) and at every node measuring at least 1 % of it (within
// `node_slack`: a chain's bound sums its joints' worst keys, loosest where all is float rounding).
void expect_bounds(const std::vector<NodeError>& bound, const std::vector<NodeError>& measured,
                   double slack, double node_slack, const std::string& what) {
  ASSERT_EQ(bound.size(), measured.size()) << what;
  double largest = 0.0, largest_bound = 0.0;
  for (std::size_t v = 0; v < bound.size(); ++v) {
    largest = std::max(largest, measured[v].max_object_mm);
    largest_bound = std::max(largest_bound, bound[v].max_object_mm);
  }
  double worst_ratio = 0.0;
  for (std::size_t v = 0; v < bound.size(); ++v) {
    EXPECT_LE(measured[v].max_object_mm, bound[v].max_object_mm + 1e-12) << what << " node " << v;
    EXPECT_LE(measured[v].max_angle_deg, bound[v].max_angle_deg + 1e-12) << what << " node " << v;
    if (measured[v].max_object_mm >= 0.01 * largest && measured[v].max_object_mm > 1e-9)
      worst_ratio = std::max(worst_ratio, bound[v].max_object_mm / measured[v].max_object_mm);
  }
  if (largest > 1e-9) {
    EXPECT_LE(largest_bound, slack * largest) << what;
  }
  EXPECT_LE(worst_ratio, node_slack) << what;
}

TEST(LosslessBound, WholePoseHoldsOnASyntheticRigAt10kHz) {
  const SyntheticRig rig = synthetic_rig();
  std::vector<const RotationTrack*> tracks;
  for (const RotationChannel& c : rig.anim.rotations) tracks.push_back(&c.track);
  const auto bound = detail::bound_decoded_play(rig.skeleton, rig.anim, tracks, 30.0);
  ASSERT_TRUE(bound.has_value());
  const std::vector<NodeError> measured = measured_10khz(rig.skeleton, rig.anim, tracks, tracks);
  EXPECT_GT(measured[5].max_object_mm, 0.05);  // keys 9e-4 off unit move the leaf visibly
  expect_bounds(*bound, measured, 8.0, 8.0, "synthetic");
}

TEST(LosslessBound, OutsideTheProofIsMeasuredInstead) {
  SyntheticRig rig = synthetic_rig();
  std::vector<const RotationTrack*> tracks;
  for (const RotationChannel& c : rig.anim.rotations) tracks.push_back(&c.track);
  SyntheticRig cubic_scale = rig;
  cubic_scale.anim.scales[0].track.interpolation = Interpolation::CubicSpline;
  cubic_scale.anim.scales[0].track.in_tangents.assign(41, glm::vec3(0));
  cubic_scale.anim.scales[0].track.out_tangents.assign(41, glm::vec3(0));
  EXPECT_FALSE(detail::bound_decoded_play(cubic_scale.skeleton, cubic_scale.anim, tracks, 30.0));
  SyntheticRig zero = rig;
  zero.skeleton.rest_scale[5] = glm::dvec3(1, 0, 1);
  EXPECT_FALSE(detail::bound_decoded_play(zero.skeleton, zero.anim, tracks, 30.0));
  SyntheticRig on_matrix = rig;
  on_matrix.anim.rotations[0].node = 1;
  EXPECT_FALSE(detail::bound_decoded_play(on_matrix.skeleton, on_matrix.anim, tracks, 30.0));
  RotationTrack half = rig.anim.rotations[0].track;
  half.values[1] = glm::quat(-half.values[0].x, half.values[0].w, -half.values[0].z,
                             half.values[0].y);  // orthogonal to key 0: a half turn
  tracks[0] = &half;
  EXPECT_FALSE(detail::bound_decoded_play(rig.skeleton, rig.anim, tracks, 30.0));
}

// Every testdata rig, and a generated mocap-like clip, after a lossless clean: the report's
// errors are the bound, and the bound holds for the written tracks at 10 kHz. (They are the
// clean's reference too, its normalized source; test_threejs_playback holds the report against
// three.js playing the written file against the original.)
void check_lossless_clean(const fs::path& file, double slack, double node_slack) {
  Document doc = load(file);
  CleanOptions o;
  o.reduce = false;
  o.quantize = QuantizeMode::Float;
  const CleanReport report = clean_document(doc, o);
  const Skeleton skeleton = make_skeleton(doc);
  for (std::size_t a = 0; a < doc.animations.size(); ++a) {
    const Animation& anim = doc.animations[a];
    if (anim.rotations.empty()) continue;
    std::vector<const RotationTrack*> written;
    for (const RotationChannel& c : anim.rotations) written.push_back(&c.track);
    const auto bound = detail::bound_decoded_play(skeleton, anim, written, 30.0);
    EXPECT_EQ(bound.has_value(), report.animations[a].errors_bounded) << file << " " << a;
    if (!bound) continue;
    double worst = 0.0;
    for (const NodeError& e : *bound) worst = std::max(worst, e.max_object_mm);
    for (const ChannelReport& c : report.animations[a].channels)
      EXPECT_EQ(c.max_object_mm, (*bound)[std::size_t(c.node)].max_object_mm) << file;
    EXPECT_LE(worst, report.totals.max_object_mm) << file;
    expect_bounds(*bound, measured_10khz(skeleton, anim, written, written), slack, node_slack,
                  file.filename().string() + " animation " + std::to_string(a));
  }
}

TEST(LosslessBound, HoldsAfterALosslessCleanOfEveryTestdataRig) {
  int rigs = 0;
  for (const auto& dir : fs::directory_iterator(ROTCLEAN_TESTDATA)) {
    if (!dir.is_directory()) continue;
    for (const auto& f : fs::directory_iterator(dir.path())) {
      const auto ext = f.path().extension();
      if (ext != ".glb" && ext != ".gltf") continue;
      SCOPED_TRACE(f.path().string());
      // Mostly float rounding (|q|^2 - 1 ~ 1e-7): worst-case sums are loosest there.
      check_lossless_clean(f.path(), 25.0, 200.0);
      ++rigs;
    }
  }
  EXPECT_GE(rigs, 10);
}

// The totals are a bound only when every animation's are: Fox with one animation given a half
// turn (outside the proof, so measured) reports that one measured and its totals as "max".
TEST(LosslessBound, TotalsAreABoundOnlyWhenEveryAnimationIs) {
  Document doc = load(test::testdata("Fox/Fox.glb"));
  ASSERT_EQ(doc.animations.size(), 3u);
  RotationTrack& t = doc.animations[1].rotations[0].track;
  const glm::quat q = t.values[0];
  t.values[1] = glm::quat(-q.x, q.w, -q.z, q.y);  // (w, x, y, z): orthogonal to key 0
  CleanOptions o;
  o.reduce = false;
  o.quantize = QuantizeMode::Float;
  const CleanReport report = clean_document(doc, o);
  EXPECT_TRUE(report.animations[0].errors_bounded);
  EXPECT_FALSE(report.animations[1].errors_bounded);
  EXPECT_TRUE(report.animations[2].errors_bounded);
  EXPECT_FALSE(report.totals.errors_bounded);
  EXPECT_NE(report_table(report).find(" normalized, max "), std::string::npos);
  Document whole = load(test::testdata("Fox/Fox.glb"));
  const CleanReport all = clean_document(whole, o);
  EXPECT_TRUE(all.totals.errors_bounded);
  EXPECT_NE(report_table(all).find(" normalized, at most "), std::string::npos);
}

TEST(LosslessBound, HoldsAfterALosslessCleanOfAGeneratedClip) {
  test::TempDir dir;
  const fs::path clip = dir / "g.glb";
  const auto r =
      test::run({(test::cli_path().parent_path() / "rotclean_gen").string(), "--joints", "20",
                 "--rate", "120", "--seconds", "2", "--seed", "9", "-o", clip.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  check_lossless_clean(clip, 8.0, 20.0);
}

}  // namespace
}  // namespace rotclean
