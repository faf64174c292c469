// Keyframe reduction against independent facts: tracks built from known slerp segments, errors
// measured on a 1 kHz grid with GLM's slerp and Eigen's angles, key counts against greedy,
// Ramer-Douglas-Peucker and an exhaustive shortest path, nlerp timing, and the 180-degree sign
// trap.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "reduce_reference.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {
namespace {

using test::eigen_angle;
using test::error_1khz;
using test::kPi;
using test::RefPlayer;
using test::to_dq;

constexpr double kDeg = kPi / 180.0;

glm::quat axis_angle(double deg, double ax, double ay, double az) {
  const double len = std::sqrt(ax * ax + ay * ay + az * az);
  const double h = 0.5 * deg * kDeg, s = std::sin(h) / len;
  glm::quat q;
  q.x = float(s * ax), q.y = float(s * ay), q.z = float(s * az), q.w = float(std::cos(h));
  return q;
}

TEST(Reduce, KnownSlerpSegmentsReduceToExactlyTheirEndKeys) {
  // Five corners with sharp turns between them; each segment sampled with GLM's slerp.
  const std::vector<glm::quat> corners = {axis_angle(0, 1, 0, 0), axis_angle(50, 0, 0, 1),
                                          axis_angle(70, 1, 1, 0), axis_angle(20, 0, 1, 0),
                                          axis_angle(80, 1, 0, 1)};
  const std::vector<float> corner_times = {0.0f, 1.0f, 2.5f, 3.0f, 4.25f};
  std::vector<float> times;
  std::vector<glm::quat> values;
  for (std::size_t c = 0; c + 1 < corners.size(); ++c) {
    const int steps = 17 + int(c) * 5;
    for (int m = 0; m < steps; ++m) {
      const double u = double(m) / steps;
      times.push_back(corner_times[c] + float(u) * (corner_times[c + 1] - corner_times[c]));
      values.push_back(m == 0
                           ? corners[c]
                           : test::to_fq(glm::slerp(to_dq(corners[c]), to_dq(corners[c + 1]), u)));
    }
  }
  times.push_back(corner_times.back());
  values.push_back(corners.back());

  ReduceOptions options;
  options.tolerance_rad = 1e-4;
  const ReduceResult r = reduce(times, values, options);
  ASSERT_EQ(r.times, corner_times);
  for (std::size_t c = 0; c < corners.size(); ++c)
    EXPECT_LT(eigen_angle(to_dq(r.values[c]), to_dq(corners[c])), 1e-6) << c;
  EXPECT_FALSE(r.constant);
  EXPECT_EQ(r.inserted, 0u);
  EXPECT_LE(error_1khz(times, values, r.times, r.values, RefPlayer::Slerp), 1e-4);
}

// Many seeds, several tolerances: the measured error on a 1 kHz grid stays within tolerance, and
// the key count equals the exhaustive optimum and never exceeds greedy or RDP.
TEST(Reduce, RandomSmoothTracksAreOptimalAndWithinToleranceOn1kHzGrid) {
  int strictly_better_than_greedy = 0, strictly_better_than_rdp = 0, cases = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const test::SmoothTrack track = test::smooth_track(seed, 2.5, 30.0);
    for (double tol_deg : {0.05, 0.3, 2.0}) {
      ReduceOptions options;
      options.tolerance_rad = tol_deg * kDeg;
      const ReduceResult r = reduce(track.times, track.values, options);
      const double err = error_1khz(track.times, track.values, r.times, r.values, RefPlayer::Slerp);
      EXPECT_LE(err, options.tolerance_rad) << "seed " << seed << " tol " << tol_deg;
      EXPECT_NEAR(r.max_angle_rad, err, 0.05 * options.tolerance_rad);

      const test::RefAdmissible ok{track.times, track.values, options.tolerance_rad};
      const std::size_t optimum = test::optimal_keys(ok);
      const std::size_t greedy = test::greedy_keys(ok), rdp = test::rdp_keys(ok);
      EXPECT_EQ(r.times.size(), optimum) << "seed " << seed << " tol " << tol_deg;
      EXPECT_LE(r.times.size(), greedy);
      EXPECT_LE(r.times.size(), rdp);
      strictly_better_than_greedy += r.times.size() < greedy;
      strictly_better_than_rdp += r.times.size() < rdp;
      ++cases;
    }
  }
  // The comparison is not vacuous: on some tracks the optimum beats both classic passes.
  EXPECT_GT(strictly_better_than_greedy, 0);
  EXPECT_GT(strictly_better_than_rdp, 0);
  std::printf("optimal < greedy in %d of %d cases, < RDP in %d\n", strictly_better_than_greedy,
              cases, strictly_better_than_rdp);
}

TEST(Reduce, NinetyDegreesBetweenKeysIsRefusedByNlerpAndAcceptedBySlerp) {
  // 90 degrees about z in 12 slerp steps: one slerp segment. nlerp over 90 degrees lags by about
  // 0.9 degrees (closed form below), beyond a 0.1 degree tolerance.
  const glm::quat a = axis_angle(0, 0, 0, 1), b = axis_angle(90, 0, 0, 1);
  std::vector<float> times;
  std::vector<glm::quat> values;
  for (int m = 0; m <= 12; ++m) {
    times.push_back(m / 12.0f);
    values.push_back(test::to_fq(glm::slerp(to_dq(a), to_dq(b), m / 12.0)));
  }
  // Closed form of the nlerp lag at u = 1/4 over a 90 degree arc (45 degrees on the sphere).
  const double lag =
      2 * (0.25 * kPi / 4 - std::atan2(0.25 * std::sin(kPi / 4), 0.75 + 0.25 * std::cos(kPi / 4)));
  EXPECT_GT(lag, 0.8 * kDeg);

  ReduceOptions options;
  options.tolerance_rad = 0.1 * kDeg;
  options.player = Player::Slerp;
  const ReduceResult slerp = reduce(times, values, options);
  EXPECT_EQ(slerp.times.size(), 2u);
  EXPECT_GT(error_1khz(times, values, slerp.times, slerp.values, RefPlayer::Nlerp), lag * 0.9);

  options.player = Player::Nlerp;
  const ReduceResult nlerp = reduce(times, values, options);
  EXPECT_GT(nlerp.times.size(), 2u);
  EXPECT_LE(error_1khz(times, values, nlerp.times, nlerp.values, RefPlayer::Nlerp),
            options.tolerance_rad);

  options.player = Player::Both;
  const ReduceResult both = reduce(times, values, options);
  EXPECT_GE(both.times.size(), nlerp.times.size());
  EXPECT_LE(error_1khz(times, values, both.times, both.values, RefPlayer::Nlerp),
            options.tolerance_rad);
  EXPECT_LE(error_1khz(times, values, both.times, both.values, RefPlayer::Slerp),
            options.tolerance_rad);
}

TEST(Reduce, NlerpPlayerRandomTracksStayWithinTolerance) {
  for (unsigned seed = 100; seed < 110; ++seed) {
    const test::SmoothTrack track = test::smooth_track(seed, 2.0, 30.0);
    ReduceOptions options;
    options.tolerance_rad = 0.2 * kDeg;
    options.player = Player::Nlerp;
    const ReduceResult r = reduce(track.times, track.values, options);
    EXPECT_LE(error_1khz(track.times, track.values, r.times, r.values, RefPlayer::Nlerp),
              options.tolerance_rad)
        << seed;
    const test::RefAdmissible ok{track.times, track.values, options.tolerance_rad, 4,
                                 RefPlayer::Nlerp};
    EXPECT_EQ(r.times.size(), test::optimal_keys(ok)) << seed;
  }
}

// Khronos's AnimatedCube: identity, 180 degrees about y, 360 degrees, whose consecutive dot
// products are +-4.4e-8 in float. Made continuous (as the engine does) the dots are +4.4e-8:
// a player turns about -y twice. The reducer must keep that direction.
TEST(Reduce, HalfTurnKeysKeepTheirDirection) {
  glm::quat k0, k1, k2;
  k0.x = 0, k0.y = 0, k0.z = 0, k0.w = 1;
  k1.x = 0, k1.y = -1, k1.z = 0, k1.w = 4.371139e-8f;
  k2.x = 0, k2.y = -8.742278e-8f, k2.z = 0, k2.w = -1;
  ASSERT_GT(glm::dot(to_dq(k0), to_dq(k1)), 0.0);
  ASSERT_GT(glm::dot(to_dq(k1), to_dq(k2)), 0.0);
  const std::vector<float> times = {0.0f, 1.0f, 2.0f};
  const std::vector<glm::quat> values = {k0, k1, k2};
  ReduceOptions options;
  options.tolerance_rad = 0.01 * kDeg;
  const ReduceResult r = reduce(times, values, options);
  EXPECT_EQ(r.inserted, 2u);  // one midpoint in each half turn
  ASSERT_EQ(r.times.size(), 5u);
  for (std::size_t k = 1; k < r.values.size(); ++k)
    EXPECT_GT(glm::dot(r.values[k - 1], r.values[k]), 0.5f) << k;
  // At t = 0.5 the source has turned 90 degrees about -y: (0, -sin 45, 0, cos 45).
  const glm::dquat mid = test::ref_play(r.times, r.values, 0.5, RefPlayer::Slerp);
  EXPECT_NEAR(mid.y * (mid.w > 0 ? 1 : -1), -std::sqrt(0.5), 1e-6);
  EXPECT_LE(error_1khz(times, values, r.times, r.values, RefPlayer::Slerp), options.tolerance_rad);
  // An nlerp player turns the same way too: it lags by its timing error over 90 degree segments
  // (0.9 degrees), where the wrong direction would be off by up to 180 degrees.
  EXPECT_LT(error_1khz(times, values, r.times, r.values, RefPlayer::Nlerp), 1.0 * kDeg);
}

TEST(Reduce, LongTurnIsNeverMergedIntoAShortArcTheOtherWay) {
  // A constant-speed turn of 300 degrees about x in 61 keys: any single segment spanning more
  // than 180 degrees would play the short way round, the wrong direction.
  std::vector<float> times;
  std::vector<glm::quat> values;
  for (int m = 0; m <= 60; ++m) {
    times.push_back(m / 30.0f);
    glm::quat q = axis_angle(5.0 * m, 1, 0, 0);
    if (!values.empty() && glm::dot(values.back(), q) < 0) q = -q;
    values.push_back(q);
  }
  for (Player player : {Player::Slerp, Player::Both}) {
    ReduceOptions options;
    options.tolerance_rad = 0.05 * kDeg;
    options.player = player;
    const ReduceResult r = reduce(times, values, options);
    EXPECT_GE(r.times.size(), 3u);
    for (std::size_t k = 1; k < r.values.size(); ++k)
      EXPECT_GE(glm::dot(r.values[k - 1], r.values[k]), float(options.min_dot));
    EXPECT_LE(error_1khz(times, values, r.times, r.values, RefPlayer::Slerp),
              options.tolerance_rad);
  }
}

TEST(Reduce, SourcePairsStoredOnOppositeSignsArePlayedShortArc) {
  // Not sign-continuous input: every other key negated. A player takes the short arc anyway.
  const test::SmoothTrack track = test::smooth_track(7, 2.0, 30.0);
  std::vector<glm::quat> flipped = track.values;
  for (std::size_t k = 1; k < flipped.size(); k += 2) flipped[k] = -flipped[k];
  ReduceOptions options;
  options.tolerance_rad = 0.3 * kDeg;
  const ReduceResult a = reduce(track.times, track.values, options);
  const ReduceResult b = reduce(track.times, flipped, options);
  EXPECT_EQ(a.times, b.times);
  EXPECT_LE(error_1khz(track.times, track.values, b.times, b.values, RefPlayer::Slerp),
            options.tolerance_rad);
}

TEST(Reduce, ConstantTrackCollapsesToOneKey) {
  // Noise of at most 0.02 degrees around one rotation.
  const glm::quat base = axis_angle(37, 1, 2, 3);
  std::vector<float> times;
  std::vector<glm::quat> values;
  for (int m = 0; m < 40; ++m) {
    times.push_back(0.25f + m / 24.0f);
    values.push_back(base * axis_angle(0.02 * std::sin(m * 1.3), 0, 1, 0));
  }
  ReduceOptions options;
  options.tolerance_rad = 0.1 * kDeg;
  ReduceResult r = reduce(times, values, options);
  EXPECT_TRUE(r.constant);
  ASSERT_EQ(r.times.size(), 1u);
  EXPECT_EQ(r.times[0], times[0]);
  EXPECT_LT(eigen_angle(to_dq(r.values[0]), to_dq(base)), 0.02 * kDeg);
  EXPECT_LE(error_1khz(times, values, r.times, r.values, RefPlayer::Slerp), options.tolerance_rad);

  options.keep_duration = true;
  r = reduce(times, values, options);
  ASSERT_EQ(r.times.size(), 2u);
  EXPECT_EQ(r.times[1], times.back());

  // A 1 degree swing is not constant at 0.1 degrees.
  for (std::size_t m = 0; m < values.size(); ++m)
    values[m] = base * axis_angle(1.0 * std::sin(m * 0.2), 0, 1, 0);
  r = reduce(times, values, options);
  EXPECT_FALSE(r.constant);
  EXPECT_GT(r.times.size(), 2u);
}

TEST(Reduce, ExtraPointCheckTightensTheBound) {
  // A check that allows only half the angle tolerance behaves like the tighter tolerance.
  const test::SmoothTrack track = test::smooth_track(3, 3.0, 30.0);
  ReduceOptions loose;
  loose.tolerance_rad = 0.4 * kDeg;
  ReduceOptions checked = loose;
  std::size_t calls = 0;
  checked.check = [&](float, const glm::dquat& src, const glm::dquat& played) {
    ++calls;
    return eigen_angle(src, played) / (0.2 * kDeg);
  };
  ReduceOptions tight = loose;
  tight.tolerance_rad = 0.2 * kDeg;
  const ReduceResult a = reduce(track.times, track.values, loose);
  const ReduceResult b = reduce(track.times, track.values, checked);
  const ReduceResult c = reduce(track.times, track.values, tight);
  EXPECT_GT(calls, 0u);
  EXPECT_GT(b.times.size(), a.times.size());
  EXPECT_EQ(b.times.size(), c.times.size());
  EXPECT_LE(error_1khz(track.times, track.values, b.times, b.values, RefPlayer::Slerp), 0.2 * kDeg);
}

TEST(Reduce, PruningKeepsTestsNearLinearInKeyCount) {
  // Segment tests per key stay bounded as the clip grows (a count, not a timing).
  double per_key_short = 0, per_key_long = 0;
  for (double seconds : {10.0, 80.0}) {
    const test::SmoothTrack track = test::smooth_track(11, seconds, 60.0, 40.0);
    ReduceOptions options;
    options.tolerance_rad = 0.1 * kDeg;
    const ReduceResult r = reduce(track.times, track.values, options);
    const double per_key = double(r.segments_tested) / track.times.size();
    (seconds < 20 ? per_key_short : per_key_long) = per_key;
    EXPECT_LT(per_key, 40.0);
  }
  EXPECT_LT(per_key_long, 1.5 * per_key_short);
}

// A key limit changes nothing but whether the search gives up: it gives up exactly when the
// unlimited search keeps more keys than the limit (reduce skips searches a lower bound shows to
// be hopeless; a bound that overshoots would give up on a track that fits). Tracks from smooth to
// noise-dominated (capture-like: a key's noise well above the tolerance), both players.
TEST(Reduce, KeyLimitGivesUpExactlyWhenTheFewestKeysExceedIt) {
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::size_t gave_up = 0, kept = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    for (double noise_deg : {0.0, 0.02, 0.1}) {
      test::SmoothTrack track = test::smooth_track(seed, 2.0, 120.0, 30.0);
      for (glm::quat& q : track.values) {
        glm::dquat d = to_dq(q);
        d.x += noise(rng) * noise_deg * kDeg * 0.5;
        d.y += noise(rng) * noise_deg * kDeg * 0.5;
        d.z += noise(rng) * noise_deg * kDeg * 0.5;
        q = test::to_fq(glm::normalize(d));
      }
      for (double tol_deg : {0.01, 0.05, 0.2}) {
        for (Player player : {Player::Slerp, Player::Nlerp}) {
          ReduceOptions o;
          o.tolerance_rad = tol_deg * kDeg;
          o.player = player;
          const ReduceResult free = reduce(track.times, track.values, o);
          ASSERT_FALSE(free.gave_up);
          const std::size_t k = free.times.size();
          for (std::size_t limit : {k - 1, k, k + 1, k / 2, (3 * k) / 4}) {
            if (limit == 0) continue;
            o.max_keys = limit;
            const ReduceResult r = reduce(track.times, track.values, o);
            EXPECT_EQ(r.gave_up, k > limit) << seed << " " << noise_deg << " " << tol_deg;
            (r.gave_up ? gave_up : kept) += 1;
            if (!r.gave_up) {
              EXPECT_EQ(r.times, free.times);
            }
          }
        }
      }
    }
  }
  EXPECT_GT(gave_up, 100u);
  EXPECT_GT(kept, 100u);
}

TEST(ReduceShared, OneSetOfTimesHoldsEveryTrackOptimally) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::vector<test::SmoothTrack> tracks;
    for (unsigned c = 0; c < 3; ++c)
      tracks.push_back(test::smooth_track(seed * 10 + c, 1.5, 40.0, 8.0));
    const std::vector<double> tol = {0.3 * kDeg, 0.8 * kDeg, 0.2 * kDeg};
    std::vector<std::span<const glm::quat>> spans;
    for (const auto& t : tracks) spans.emplace_back(t.values);
    const SharedReduceResult r = reduce_shared(tracks[0].times, spans, tol, {});
    ASSERT_EQ(r.values.size(), 3u);
    std::size_t separate = 0, most = 0;
    for (unsigned c = 0; c < 3; ++c) {
      ASSERT_EQ(r.values[c].size(), r.times.size());
      EXPECT_LE(
          error_1khz(tracks[c].times, tracks[c].values, r.times, r.values[c], RefPlayer::Slerp),
          tol[c]);
      ReduceOptions o;
      o.tolerance_rad = tol[c];
      const std::size_t own = reduce(tracks[c].times, tracks[c].values, o).times.size();
      separate += own;
      most = std::max(most, own);
    }
    EXPECT_GE(r.times.size(), most);
    EXPECT_LT(r.times.size(), tracks[0].times.size());  // a real reduction
    // The exhaustive optimum over segments admissible for all three tracks.
    const test::RefAdmissible ok0{tracks[0].times, tracks[0].values, tol[0]},
        ok1{tracks[1].times, tracks[1].values, tol[1]},
        ok2{tracks[2].times, tracks[2].values, tol[2]};
    const std::size_t n = tracks[0].times.size();
    std::vector<std::size_t> best(n, n + 1);
    best[0] = 1;
    for (std::size_t j = 1; j < n; ++j)
      for (std::size_t i = 0; i < j; ++i)
        if (best[i] + 1 < best[j] && ok0(i, j) && ok1(i, j) && ok2(i, j)) best[j] = best[i] + 1;
    EXPECT_EQ(r.times.size(), best[n - 1]) << seed;
    std::printf("shared times: %zu keys x 3 tracks (separately %zu keys in all)\n", r.times.size(),
                separate);
  }
}

TEST(ReduceShared, AHalfTurnInOneTrackSplitsTheTimesOfAll) {
  const std::vector<float> times = {0.0f, 1.0f};
  const std::vector<glm::quat> turn = {axis_angle(0, 0, 1, 0), axis_angle(179.99, 0, 1, 0)};
  const std::vector<glm::quat> still = {axis_angle(10, 1, 0, 0), axis_angle(10, 1, 0, 0)};
  const std::span<const glm::quat> spans[2] = {turn, still};
  const double tol[2] = {0.1 * kDeg, 0.1 * kDeg};
  const SharedReduceResult r = reduce_shared(times, spans, tol, {});
  EXPECT_EQ(r.inserted, 1u);
  ASSERT_EQ(r.times.size(), 3u);
  EXPECT_EQ(r.times[1], 0.5f);
  EXPECT_LT(eigen_angle(to_dq(r.values[0][1]), to_dq(axis_angle(89.995, 0, 1, 0))), 1e-5);
  EXPECT_LT(eigen_angle(to_dq(r.values[1][1]), to_dq(still[0])), 1e-6);
}

TEST(Reduce, DisplacementAndAngleConvert) {
  // A 60 degree error at 1 m moves a point by the chord 2 sin(30 deg) = 1 m.
  EXPECT_NEAR(displacement_for_angle(60 * kDeg, 1.0), 1.0, 1e-12);
  EXPECT_NEAR(angle_for_displacement(1.0, 1.0), 60 * kDeg, 1e-12);
  EXPECT_NEAR(angle_for_displacement(1e-4, 0.03), 2 * std::asin(1e-4 / 0.06), 1e-15);
  EXPECT_NEAR(angle_for_displacement(5.0, 1.0), kPi, 0);
}

TEST(Reduce, TinyTracks) {
  const std::vector<float> t1 = {0.5f};
  const std::vector<glm::quat> q1 = {axis_angle(10, 0, 1, 0)};
  ReduceResult r = reduce(t1, q1, {});
  EXPECT_EQ(r.times, t1);
  EXPECT_TRUE(r.constant);
  r = reduce(std::span<const float>(), std::span<const glm::quat>(), {});
  EXPECT_TRUE(r.times.empty());
  const std::vector<float> t2 = {0.0f, 1.0f};
  const std::vector<glm::quat> q2 = {axis_angle(0, 0, 1, 0), axis_angle(30, 0, 1, 0)};
  r = reduce(t2, q2, {});
  EXPECT_EQ(r.times, t2);
}

}  // namespace
}  // namespace rotclean
