// Slerp throughput (samples/s) on the generated clip's consecutive key pairs, 8 samples per
// segment (a 120 Hz clip played at ~1 kHz): glm::slerp per sample (the baseline), the engine's
// exact rotclean::slerp, and the batched kernel (slerp_batch.hpp, arc setup included). `vs_glm`
// is the speed over glm::slerp on the same samples (issue 10 asks >= 5 for the batched kernel).
// Resampling rows: rotclean::resample of the clip's tracks to a 1 kHz grid, slerp and nlerp
// (segment walk, blending, then normalize + continuity of the result).
#include <benchmark/benchmark.h>

#include <glm/gtc/quaternion.hpp>

#include "bench_util.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/slerp_batch.hpp"

namespace {

using rotclean::bench::best_seconds;
constexpr int kPerSegment = 8;

struct Workload {
  std::vector<glm::quat> keys;  // normalized and continuous, as players see them
  float t[kPerSegment];
  std::vector<glm::quat> out;
};

const Workload& workload() {
  static Workload w = [] {
    Workload w;
    w.keys = rotclean::bench::clip_keys(10);
    rotclean::normalize_keys(w.keys);
    rotclean::make_continuous(w.keys);
    for (int s = 0; s < kPerSegment; ++s) w.t[s] = (float(s) + 0.5f) / kPerSegment;
    w.out.resize((w.keys.size() - 1) * kPerSegment);
    return w;
  }();
  return w;
}

void glm_pass(Workload& w) {
  for (std::size_t k = 0; k + 1 < w.keys.size(); ++k)
    for (int s = 0; s < kPerSegment; ++s)
      w.out[k * kPerSegment + s] = glm::slerp(w.keys[k], w.keys[k + 1], w.t[s]);
  benchmark::ClobberMemory();
}

void engine_pass(Workload& w) {
  for (std::size_t k = 0; k + 1 < w.keys.size(); ++k)
    for (int s = 0; s < kPerSegment; ++s)
      w.out[k * kPerSegment + s] = rotclean::slerp(w.keys[k], w.keys[k + 1], w.t[s]);
  benchmark::ClobberMemory();
}

void batch_pass(Workload& w) {
  for (std::size_t k = 0; k + 1 < w.keys.size(); ++k)
    rotclean::slerp_batch(rotclean::slerp_arc(w.keys[k], w.keys[k + 1]), w.t,
                          std::span(w.out).subspan(k * kPerSegment, kPerSegment));
  benchmark::ClobberMemory();
}

template <class Pass>
void run(benchmark::State& state, Pass pass) {
  Workload& w = const_cast<Workload&>(workload());
  const double glm_time = best_seconds([&] { glm_pass(w); }, 5);
  const double own = best_seconds([&] { pass(w); }, 5);
  for (auto _ : state) pass(w);
  state.SetItemsProcessed(state.iterations() * std::int64_t(w.out.size()));
  state.counters["vs_glm"] = glm_time / own;
}

void BM_GlmSlerp(benchmark::State& s) { run(s, glm_pass); }
void BM_EngineSlerp(benchmark::State& s) { run(s, engine_pass); }
void BM_SlerpBatch(benchmark::State& s) { run(s, batch_pass); }

// One arc, many samples: the per-sample cost alone.
void BM_SlerpBatchOneArc(benchmark::State& state) {
  const Workload& w = workload();
  std::vector<float> t(4096);
  for (std::size_t i = 0; i < t.size(); ++i) t[i] = float(i) / float(t.size());
  std::vector<glm::quat> out(t.size());
  const glm::quat a = w.keys[0], b = w.keys[60];
  const double glm_time = best_seconds([&] {
    for (std::size_t i = 0; i < t.size(); ++i) out[i] = glm::slerp(a, b, t[i]);
    benchmark::ClobberMemory();
  });
  const rotclean::SlerpArc arc = rotclean::slerp_arc(a, b);
  const double own = best_seconds([&] {
    rotclean::slerp_batch(arc, t, out);
    benchmark::ClobberMemory();
  });
  for (auto _ : state) {
    rotclean::slerp_batch(arc, t, out);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(t.size()));
  state.counters["vs_glm"] = glm_time / own;
}

// `vs_glm`: time per output sample against glm::slerp's per sample (BM_GlmSlerp's workload).
void resample_run(benchmark::State& state, rotclean::Blend blend) {
  const rotclean::Document& doc = rotclean::bench::clip_document(10);
  const auto& anim = doc.animations.at(0);
  const std::vector<float> grid = rotclean::uniform_grid(anim.start, anim.end, 1000.0);
  const auto pass = [&] {
    for (const auto& rc : anim.rotations) {
      const rotclean::RotationTrack r = rotclean::resample(rc.track, grid, blend);
      benchmark::DoNotOptimize(r.values.data());
    }
  };
  Workload& w = const_cast<Workload&>(workload());
  const double glm_per_sample = best_seconds([&] { glm_pass(w); }, 5) / double(w.out.size());
  const double per_grid = double(grid.size() * anim.rotations.size());
  const double own_per_sample = best_seconds(pass, 3) / per_grid;
  for (auto _ : state) pass();
  state.SetItemsProcessed(state.iterations() * std::int64_t(per_grid));
  state.counters["vs_glm"] = glm_per_sample / own_per_sample;
}

void BM_ResampleSlerp(benchmark::State& s) { resample_run(s, rotclean::Blend::Slerp); }
void BM_ResampleNlerp(benchmark::State& s) { resample_run(s, rotclean::Blend::Nlerp); }

BENCHMARK(BM_GlmSlerp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EngineSlerp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SlerpBatch)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SlerpBatchOneArc);
BENCHMARK(BM_ResampleSlerp)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ResampleNlerp)->Unit(benchmark::kMillisecond);

}  // namespace
