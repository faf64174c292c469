// Shared by the stage benchmarks: generated clips in memory (tools/gen, no file), and timing of a
// baseline inside a benchmark so a ratio prints next to the rate (Google Benchmark reports each
// benchmark alone; a counter such as `of_memcpy` or `vs_glm` carries the comparison).
#pragma once
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "gen_clip.hpp"
#include "rotclean/gltf_io.hpp"

namespace rotclean::bench {

// The 60-joint, 120 Hz clip of `seconds` (seed 1), as GLB bytes and as a loaded document.
inline const std::vector<std::uint8_t>& clip_glb(double seconds) {
  static std::map<double, std::vector<std::uint8_t>> cache;
  auto it = cache.find(seconds);
  if (it == cache.end()) {
    gen::GenOptions o;
    o.seconds = seconds;
    it = cache.emplace(seconds, gen::clip_to_glb(gen::generate_clip(o))).first;
  }
  return it->second;
}

inline const Document& clip_document(double seconds) {
  static std::map<double, Document> cache;
  auto it = cache.find(seconds);
  if (it == cache.end())
    it = cache.emplace(seconds, load_from_memory(clip_glb(seconds), "gen.glb", ".")).first;
  return it->second;
}

// Every rotation key of the clip, all tracks one after another, as stored (flips, non-unit keys).
inline std::vector<glm::quat> clip_keys(double seconds) {
  std::vector<glm::quat> keys;
  for (const auto& rc : clip_document(seconds).animations.at(0).rotations)
    keys.insert(keys.end(), rc.track.values.begin(), rc.track.values.end());
  return keys;
}

// The best of `reps` wall times of f(), in seconds.
template <class F>
double best_seconds(F&& f, int reps = 15) {
  double best = 1e300;
  for (int r = 0; r < reps; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double>(t1 - t0).count());
  }
  return best;
}

}  // namespace rotclean::bench
