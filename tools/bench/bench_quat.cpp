// Normalize + continuity (quaternions/s) against memcpy of the same bytes, on the generated
// clip's keys (sign flips every 97 keys, a few non-unit keys): `of_memcpy` is the fraction of
// memcpy's bandwidth reached (issue 10 asks >= 0.5). Each iteration restores the source keys
// untimed, then runs normalize_keys and make_continuous in place (the Fused row: both in one
// pass). The reference rows run the exact scalar routines the fast paths replace.
#include <benchmark/benchmark.h>

#include <cstring>

#include "../../src/quat_exact.hpp"  // the scalar reference (library-internal)
#include "bench_util.hpp"
#include "rotclean/quat.hpp"

namespace {

using rotclean::bench::best_seconds;

std::vector<glm::quat> source_keys(std::size_t n) {
  const std::vector<glm::quat> all = rotclean::bench::clip_keys(60);
  std::vector<glm::quat> keys(n);
  for (std::size_t i = 0; i < n; ++i) keys[i] = all[i % all.size()];
  return keys;
}

double memcpy_seconds(const std::vector<glm::quat>& src, std::vector<glm::quat>& dst) {
  return best_seconds([&] {
    std::memcpy(dst.data(), src.data(), src.size() * sizeof(glm::quat));
    benchmark::ClobberMemory();
  });
}

template <class Fn>
void run(benchmark::State& state, Fn&& normalize_and_fix) {
  const std::vector<glm::quat> src = source_keys(std::size_t(state.range(0)));
  std::vector<glm::quat> work(src.size());
  const double copy = memcpy_seconds(src, work);
  double best = 1e300;
  for (auto _ : state) {
    state.PauseTiming();
    std::memcpy(work.data(), src.data(), src.size() * sizeof(glm::quat));
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    normalize_and_fix(work);
    benchmark::ClobberMemory();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.SetBytesProcessed(state.iterations() * state.range(0) * std::int64_t(sizeof(glm::quat)));
  state.counters["of_memcpy"] = copy / best;  // best times of both
}

void BM_Memcpy(benchmark::State& state) {
  const std::vector<glm::quat> src = source_keys(std::size_t(state.range(0)));
  std::vector<glm::quat> dst(src.size());
  for (auto _ : state) {
    std::memcpy(dst.data(), src.data(), src.size() * sizeof(glm::quat));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  state.SetBytesProcessed(state.iterations() * state.range(0) * std::int64_t(sizeof(glm::quat)));
}

void BM_NormalizeContinuity(benchmark::State& state) {
  run(state, [](std::vector<glm::quat>& k) {
    rotclean::normalize_keys(k);
    rotclean::make_continuous(k);
  });
}

// The same work in one pass over the keys (normalize_and_make_continuous).
void BM_NormalizeContinuityFused(benchmark::State& state) {
  run(state, [](std::vector<glm::quat>& k) { rotclean::normalize_and_make_continuous(k); });
}

void BM_NormalizeContinuityReference(benchmark::State& state) {
  run(state, [](std::vector<glm::quat>& k) {
    rotclean::detail::normalize_keys_reference(k);
    rotclean::detail::make_continuous_reference(k);
  });
}

// 16k keys stay in L2; 432,060 are the 60 s clip's (6.9 MB).
BENCHMARK(BM_Memcpy)->Arg(16384)->Arg(432060);
BENCHMARK(BM_NormalizeContinuity)->Arg(16384)->Arg(432060);
BENCHMARK(BM_NormalizeContinuityFused)->Arg(16384)->Arg(432060);
BENCHMARK(BM_NormalizeContinuityReference)->Arg(16384)->Arg(432060);

}  // namespace
