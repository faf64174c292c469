// Keyframe reduction cost against key count: a smooth clip (sum of sinusoids, 60 Hz) of growing
// length, at a few tolerances and players. Near-linear scaling shows as a flat time per key
// (the `per_key` counter and Google Benchmark's complexity fit, reported as O(N)), and as a flat
// count of segment tests per key (`tests_per_key`).
#include <benchmark/benchmark.h>

#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <vector>

#include "rotclean/reduce.hpp"

namespace {

struct Clip {
  std::vector<float> times;
  std::vector<glm::quat> values;
};

// Deterministic smooth motion: the rotation vector is a sum of three sinusoids per axis.
Clip smooth_clip(std::size_t keys, double rate_hz = 60.0) {
  Clip c;
  c.times.reserve(keys);
  c.values.reserve(keys);
  const double amp[3] = {0.5, 0.15, 0.04}, freq[3] = {0.25, 0.6, 1.3};  // rad, Hz: body-like
  for (std::size_t k = 0; k < keys; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    double v[3];
    for (int a = 0; a < 3; ++a) {
      v[a] = 0.0;
      for (int m = 0; m < 3; ++m) v[a] += amp[m] * std::sin(2 * 3.14159265 * freq[m] * t + a + m);
    }
    const double angle = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double s = angle > 0 ? std::sin(0.5 * angle) / angle : 0.0;
    glm::quat q;
    q.x = static_cast<float>(s * v[0]);
    q.y = static_cast<float>(s * v[1]);
    q.z = static_cast<float>(s * v[2]);
    q.w = static_cast<float>(std::cos(0.5 * angle));
    if (!c.values.empty() && glm::dot(c.values.back(), q) < 0.0f) q = -q;
    c.times.push_back(static_cast<float>(t));
    c.values.push_back(q);
  }
  return c;
}

void run(benchmark::State& state, double tolerance_deg, rotclean::Player player) {
  const Clip clip = smooth_clip(static_cast<std::size_t>(state.range(0)));
  rotclean::ReduceOptions options;
  options.tolerance_rad = tolerance_deg * 3.14159265358979 / 180.0;
  options.player = player;
  rotclean::ReduceResult r;
  for (auto _ : state) {
    r = rotclean::reduce(clip.times, clip.values, options);
    benchmark::DoNotOptimize(r.times.data());
  }
  const double n = static_cast<double>(clip.times.size());
  state.SetComplexityN(state.range(0));
  state.counters["keys_out"] = static_cast<double>(r.times.size());
  state.counters["tests_per_key"] = static_cast<double>(r.segments_tested) / n;
  state.counters["per_key"] = benchmark::Counter(
      n, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_ReduceSlerp_0_01deg(benchmark::State& s) { run(s, 0.01, rotclean::Player::Slerp); }
void BM_ReduceSlerp_0_1deg(benchmark::State& s) { run(s, 0.1, rotclean::Player::Slerp); }
void BM_ReduceSlerp_1deg(benchmark::State& s) { run(s, 1.0, rotclean::Player::Slerp); }
void BM_ReduceNlerp_0_1deg(benchmark::State& s) { run(s, 0.1, rotclean::Player::Nlerp); }
void BM_ReduceBoth_0_1deg(benchmark::State& s) { run(s, 0.1, rotclean::Player::Both); }

#define ROTCLEAN_KEYS RangeMultiplier(4)->Range(256, 65536)->Complexity(benchmark::oN)
BENCHMARK(BM_ReduceSlerp_0_01deg)->ROTCLEAN_KEYS;
BENCHMARK(BM_ReduceSlerp_0_1deg)->ROTCLEAN_KEYS;
BENCHMARK(BM_ReduceSlerp_1deg)->ROTCLEAN_KEYS;
BENCHMARK(BM_ReduceNlerp_0_1deg)->ROTCLEAN_KEYS;
BENCHMARK(BM_ReduceBoth_0_1deg)->ROTCLEAN_KEYS;

}  // namespace
