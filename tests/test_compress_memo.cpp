// compress_track's memo (compress_memo.hpp) must change nothing: the same track compressed at a
// sequence of tolerances like the budget refinement's gives bit-identical results with and
// without it, on smooth, noisy (nothing to reduce) and constant tracks, in every quantize mode,
// with and without reduction. And it must actually skip work, or it is dead weight.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "reduce_reference.hpp"
#include "rotclean/compress_memo.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {
namespace {

using test::kPi;

// A smooth track plus per-key noise of `noise_rad` (as motion capture has), signs continuous.
test::SmoothTrack noisy_track(unsigned seed, double noise_rad) {
  test::SmoothTrack t = test::smooth_track(seed, 2.0, 120.0, 40.0);
  std::mt19937 rng(seed + 100);
  std::normal_distribution<double> n(0.0, noise_rad);
  for (std::size_t k = 0; k < t.values.size(); ++k) {
    const glm::dquat d(1.0, n(rng), n(rng), n(rng));
    glm::quat q = glm::normalize(t.values[k] * glm::quat(glm::normalize(d)));
    if (k > 0 && glm::dot(t.values[k - 1], q) < 0.0f) q = -q;
    t.values[k] = q;
  }
  return t;
}

// A fixed 150-degree turn times a small smooth motion (a root: an up-axis change or a facing).
test::SmoothTrack root_like_track(unsigned seed) {
  test::SmoothTrack t = test::smooth_track(seed, 2.0, 120.0, 20.0);
  const glm::quat base =
      glm::angleAxis(float(150.0 * kPi / 180), glm::normalize(glm::vec3(1, 2, 3)));
  for (glm::quat& q : t.values) q = glm::normalize(base * q);
  return t;
}

void expect_same(const CompressedTrack& a, const CompressedTrack& b, const std::string& what) {
  EXPECT_EQ(a.encoding, b.encoding) << what;
  EXPECT_EQ(a.times, b.times) << what;
  ASSERT_EQ(a.values.size(), b.values.size()) << what;
  for (std::size_t k = 0; k < a.values.size(); ++k)
    EXPECT_TRUE(a.values[k] == b.values[k]) << what << " key " << k;
  EXPECT_EQ(a.codes, b.codes) << what;
  EXPECT_EQ(a.constant, b.constant) << what;
  EXPECT_EQ(a.max_angle_rad, b.max_angle_rad) << what;
  EXPECT_EQ(a.bytes, b.bytes) << what;
}

// The refinement's pattern: up by doubling, bisection, loosening, a quarter and a double.
const double kScales[] = {1, 2, 4, 8, 5.66, 4.76, 5.19, 5.19, 16, 0.25, 2, 3.1, 0.5, 64, 1};

TEST(CompressMemo, SameResultsAsWithoutAtEveryToleranceOfARefinement) {
  struct Case {
    const char* name;
    test::SmoothTrack track;
    double base_rad;
  };
  const test::SmoothTrack constant{
      {0.0f, 0.5f, 1.0f}, {glm::quat(1, 0, 0, 0), glm::quat(1, 0, 0, 0), glm::quat(1, 0, 0, 0)}};
  const Case cases[] = {
      {"smooth", test::smooth_track(3, 2.0, 30.0), 0.05 * kPi / 180},
      {"noisy", noisy_track(5, 0.002), 2e-5},
      {"noisy-coarse", noisy_track(6, 0.002), 2e-3},
      {"constant", constant, 1e-4},
      {"smooth-bytes", test::smooth_track(4, 2.0, 30.0), 0.004},  // crosses the 8-bit keys' angles
      {"noisy-bytes", noisy_track(7, 0.002), 0.003},
      // A large fixed turn: shorts' length distortion refuses reduced sets where every key fits
      // (compress_track's second reduction and every-key fallback).
      {"root-like", root_like_track(3), 0.007 * kPi / 180},
  };
  for (const Case& c : cases)
    for (QuantizeMode mode :
         {QuantizeMode::Auto, QuantizeMode::Float, QuantizeMode::Int16, QuantizeMode::Int8})
      for (bool reduce_keys : {true, false}) {
        CompressMemo memo;
        for (double s : kScales) {
          CompressOptions co;
          co.reduce.tolerance_rad = s * c.base_rad;
          co.mode = mode;
          co.reduce_keys = reduce_keys;
          const CompressedTrack plain = compress_track(c.track.times, c.track.values, co);
          co.memo = &memo;
          const CompressedTrack memoized = compress_track(c.track.times, c.track.values, co);
          expect_same(plain, memoized,
                      std::string(c.name) + " mode " + to_string(mode) + " reduce " +
                          std::to_string(reduce_keys) + " scale " + std::to_string(s));
        }
      }
}

// The pipeline's pattern: one memo serves the track reduced and with every key (the stage's
// every-key candidates). Where the two searches of an encoding run over the same keys (a noisy
// track keeps every key), the second takes the first's result and shares its codes; results
// stay those of no memo, whichever order they come in.
TEST(CompressMemo, ReducedAndEveryKeySearchesShareCodesOverTheSameKeys) {
  for (int variant = 0; variant < 4; ++variant) {
    const bool every_key_first = variant % 2 == 0, unit = variant < 2;
    test::SmoothTrack t = noisy_track(9, 0.002);
    // As the clean's tracks are: reduction's every key (made unit) is then the source's. Raw
    // keys a few ulps off unit are other keys: nothing may be shared then.
    if (unit) normalize_keys(t.values);
    CompressMemo memo;
    for (int round = 0; round < 6; ++round)
      for (bool reduce_keys : {every_key_first ? false : true, every_key_first ? true : false}) {
        CompressOptions co;
        co.reduce.tolerance_rad = 2e-3 * (1.0 + 0.5 * round);
        co.mode = QuantizeMode::Int16;
        co.reduce_keys = reduce_keys;
        const CompressedTrack plain = compress_track(t.times, t.values, co);
        co.memo = &memo;
        const CompressedTrack memoized = compress_track(t.times, t.values, co);
        expect_same(plain, memoized,
                    "round " + std::to_string(round) + " reduce " + std::to_string(reduce_keys));
      }
    ASSERT_TRUE(memo.int16.done && memo.plain16.done);
    EXPECT_EQ(memo.int16.keys == memo.plain16.keys, unit) << variant;
    EXPECT_EQ(memo.int16.codes == memo.plain16.codes, unit) << variant;  // one copy of the codes
  }
}

// Budgets a few percent apart, up and then down across the range where 8-bit keys start to
// fit: the remembered failures must refuse exactly the budgets that fail.
TEST(CompressMemo, FineSweepAcrossWhereBytesStartToFit) {
  for (unsigned seed : {4u, 8u})
    for (bool reduce_keys : {true, false}) {
      // Noise of 2 degrees a key: reduction keeps every key, so the memo's searches decide.
      const test::SmoothTrack t = noisy_track(seed, 0.035);
      CompressMemo memo;
      std::vector<double> budgets;
      for (double b = 0.01; b < 0.08; b *= 1.03) budgets.push_back(b);
      for (double b = 0.08; b > 0.01; b /= 1.04) budgets.push_back(b);
      int bytes = 0;
      for (double b : budgets) {
        CompressOptions co;
        co.reduce.tolerance_rad = b;
        co.mode = QuantizeMode::Int8;
        co.reduce_keys = reduce_keys;
        const CompressedTrack plain = compress_track(t.times, t.values, co);
        co.memo = &memo;
        expect_same(plain, compress_track(t.times, t.values, co),
                    "seed " + std::to_string(seed) + " budget " + std::to_string(b));
        bytes += plain.encoding == Encoding::Int8;
      }
      EXPECT_GT(bytes, 0);
      EXPECT_LT(bytes, static_cast<int>(budgets.size()));
    }
}

// Byte limits (CompressOptions::max_bytes) change nothing but whether the result is reported:
// Within exactly when the unlimited result is within its encoding's limit, and then that very
// result; Over otherwise, with a lower bound on its bytes. Limits the pipeline sets (share's
// per encoding, promote's and donor's uniform ones) and ones at the result's own size, across
// the refinement's tolerances, with and without a memo.
TEST(CompressLimits, WithinIsTheUnlimitedResultAndOverIsOver) {
  const test::SmoothTrack tracks[] = {test::smooth_track(3, 2.0, 30.0),
                                      noisy_track(5, 0.002),
                                      noisy_track(6, 0.0005),
                                      noisy_track(7, 0.002),
                                      root_like_track(3),
                                      noisy_track(8, 0.01),
                                      root_like_track(4)};
  const double bases[] = {0.05 * kPi / 180, 2e-5, 2e-4, 2e-3, 0.007 * kPi / 180, 0.01, 0.02};
  int within = 0, over = 0;
  for (std::size_t c = 0; c < std::size(tracks); ++c) {
    const test::SmoothTrack& t = tracks[c];
    const std::size_t n = t.times.size();
    CompressMemo memo;
    for (double s : kScales) {
      CompressOptions co;
      co.reduce.tolerance_rad = s * bases[c];
      const CompressedTrack free = compress_track(t.times, t.values, co);
      std::vector<std::array<std::size_t, 3>> limits;
      for (std::size_t b : {free.bytes - 1, free.bytes, free.bytes + 1, free.bytes / 2, 8 * n})
        limits.push_back({b, b, b});
      for (std::size_t v : {4 * n, 8 * n, 16 * n})  // share_source_times': every key's values
        limits.push_back({std::max(16 * n, v), std::max(8 * n, v), std::max(4 * n, v)});
      for (const auto& limit : limits) {
        co.max_bytes = limit;
        for (CompressMemo* m : {static_cast<CompressMemo*>(nullptr), &memo}) {
          co.memo = m;
          const CompressedTrack r = compress_track(t.times, t.values, co);
          const std::string what = "track " + std::to_string(c) + " scale " + std::to_string(s) +
                                   " limit " + std::to_string(limit[1]);
          const bool fits = free.bytes <= limit[static_cast<std::size_t>(free.encoding)];
          ASSERT_EQ(r.limit == LimitOutcome::Within, fits) << what;
          if (fits) {
            expect_same(free, r, what);
            ++within;
          } else {
            EXPECT_LE(r.bytes, free.bytes) << what;
            EXPECT_GT(r.bytes, 0u) << what;
            ++over;
          }
        }
      }
    }
  }
  EXPECT_GT(within, 200);
  EXPECT_GT(over, 200);
}

TEST(CompressMemo, NoisyCaptureReusesTheEveryKeyReductionAndSearch) {
  const test::SmoothTrack t = noisy_track(9, 0.002);
  CompressMemo memo;
  CompressOptions co;
  co.memo = &memo;
  for (double s : {1.0, 0.9, 0.95}) {
    co.reduce.tolerance_rad = s * 3e-4;
    const CompressedTrack c = compress_track(t.times, t.values, co);
    EXPECT_EQ(c.times.size(), t.times.size());
    EXPECT_EQ(c.encoding, Encoding::Int16);
  }
  EXPECT_GE(memo.every_key_tol, 0.0);      // reduction kept every key and was remembered
  EXPECT_TRUE(memo.int16.done);            // the 16-bit search ran once over every key
  EXPECT_GT(memo.int8.fails_below, 3e-4);  // bytes fail at the first key, for good
  EXPECT_FALSE(memo.needs.empty());        // Float's reduction was cut short
  EXPECT_GT(memo.keys_needed(3e-4), (12 * t.times.size() - 1) / 20);
}

TEST(Reduce, MaxKeysGivesUpExactlyWhenTheOptimumNeedsMore) {
  const test::SmoothTrack t = test::smooth_track(4, 3.0, 30.0);
  ReduceOptions ro;
  ro.tolerance_rad = 2.0 * kPi / 180;
  const ReduceResult full = reduce(t.times, t.values, ro);
  ASSERT_GT(full.times.size(), 3u);
  ASSERT_LT(full.times.size(), t.times.size());
  ro.max_keys = full.times.size();
  const ReduceResult at = reduce(t.times, t.values, ro);
  EXPECT_FALSE(at.gave_up);
  EXPECT_EQ(at.times, full.times);
  EXPECT_EQ(at.max_angle_rad, full.max_angle_rad);
  ro.max_keys = full.times.size() - 1;
  const ReduceResult below = reduce(t.times, t.values, ro);
  EXPECT_TRUE(below.gave_up);
  EXPECT_TRUE(below.times.empty());
}

}  // namespace
}  // namespace rotclean
