// Every pipeline stage alone, on the generated 60-joint, 120 Hz clip (tools/gen, in memory):
// forward kinematics + the object-space metric (rotclean::measure, joint-samples/s), keyframe
// reduction and quantization (keys/s), load and save (MB/s), and clean_document end to end
// (default: reduce + quantize; lossless: --no-reduce --quantize float), in keys/s.
#include <benchmark/benchmark.h>

#include "bench_util.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/reduce.hpp"
#include "rotclean/skeleton.hpp"

namespace {

using rotclean::bench::clip_document;
using rotclean::bench::clip_glb;

std::int64_t rotation_keys(const rotclean::Document& doc) {
  std::int64_t n = 0;
  for (const auto& rc : doc.animations.at(0).rotations) n += std::int64_t(rc.track.values.size());
  return n;
}

// Reference: the clip's tracks; candidate: the same keys turned 0.01 degrees about x.
void BM_Measure(benchmark::State& state) {
  const rotclean::Document& doc = clip_document(double(state.range(0)));
  const auto& anim = doc.animations.at(0);
  const rotclean::Skeleton skeleton = rotclean::make_skeleton(doc);
  std::vector<rotclean::RotationTrack> moved;
  std::vector<const rotclean::RotationTrack*> ref, cand;
  const glm::quat turn = glm::angleAxis(glm::radians(0.01f), glm::vec3(1, 0, 0));
  for (const auto& rc : anim.rotations) {
    moved.push_back(rc.track);
    for (auto& q : moved.back().values) q = q * turn;
  }
  for (std::size_t i = 0; i < moved.size(); ++i) {
    ref.push_back(&anim.rotations[i].track);
    cand.push_back(&moved[i]);
  }
  const std::size_t grid = rotclean::dense_grid(anim, ref, cand, {}).size();
  for (auto _ : state) {
    auto e = rotclean::measure(skeleton, anim, ref, cand);
    benchmark::DoNotOptimize(e.data());
  }
  state.SetItemsProcessed(state.iterations() * std::int64_t(grid * doc.nodes.size()));
  state.counters["grid"] = double(grid);
}

void BM_ReduceClip(benchmark::State& state) {
  const rotclean::Document& doc = clip_document(10);
  rotclean::ReduceOptions o;
  o.tolerance_rad = 0.1 * 3.14159265358979 / 180;
  for (auto _ : state)
    for (const auto& rc : doc.animations.at(0).rotations) {
      std::vector<glm::quat> v = rc.track.values;
      rotclean::normalize_keys(v);
      rotclean::make_continuous(v);
      auto r = rotclean::reduce(rc.track.times, v, o);
      benchmark::DoNotOptimize(r.times.data());
    }
  state.SetItemsProcessed(state.iterations() * rotation_keys(doc));
}

void BM_Quantize16(benchmark::State& state) {
  const rotclean::Document& doc = clip_document(10);
  std::vector<std::vector<glm::quat>> tracks;
  for (const auto& rc : doc.animations.at(0).rotations) {
    tracks.push_back(rc.track.values);
    rotclean::normalize_keys(tracks.back());
    rotclean::make_continuous(tracks.back());
  }
  for (auto _ : state)
    for (const auto& v : tracks) {
      auto q = rotclean::quantize_keys(v, rotclean::Encoding::Int16, {});
      benchmark::DoNotOptimize(q);
    }
  state.SetItemsProcessed(state.iterations() * rotation_keys(doc));
}

void BM_Load(benchmark::State& state) {
  const auto& bytes = clip_glb(double(state.range(0)));
  for (auto _ : state) {
    auto doc = rotclean::load_from_memory(bytes, "gen.glb", ".");
    benchmark::DoNotOptimize(doc.nodes.data());
  }
  state.SetBytesProcessed(state.iterations() * std::int64_t(bytes.size()));
}

void BM_Save(benchmark::State& state) {
  const rotclean::Document& doc = clip_document(double(state.range(0)));
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto out = rotclean::write_glb_to_memory(doc);
    bytes = out.size();
    benchmark::DoNotOptimize(out.data());
  }
  state.SetBytesProcessed(state.iterations() * std::int64_t(bytes));
}

void clean_run(benchmark::State& state, const rotclean::CleanOptions& options) {
  const rotclean::Document& source = clip_document(double(state.range(0)));
  for (auto _ : state) {
    state.PauseTiming();
    rotclean::Document doc = source;
    state.ResumeTiming();
    auto report = rotclean::clean_document(doc, options);
    benchmark::DoNotOptimize(report.totals.keys_out);
  }
  state.SetItemsProcessed(state.iterations() * rotation_keys(source));
}

void BM_CleanDefault(benchmark::State& s) { clean_run(s, {}); }
void BM_CleanLossless(benchmark::State& s) {
  rotclean::CleanOptions o;
  o.reduce = false;
  o.quantize = rotclean::QuantizeMode::Float;
  clean_run(s, o);
}

BENCHMARK(BM_Measure)->Arg(2)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReduceClip)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Quantize16)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Load)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Save)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
// Seconds of clip: the default clean of 10 s takes many seconds before issue 10's rewrite.
BENCHMARK(BM_CleanDefault)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CleanLossless)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);

}  // namespace
