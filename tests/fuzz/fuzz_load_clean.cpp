// libFuzzer target `rotclean_fuzz`: arbitrary bytes, as .glb and as .gltf JSON, through
// load -> clean -> write to memory -> load again (see fuzz_one.hpp for the invariants). A broken
// invariant aborts, so libFuzzer saves the input as a crash artifact; tools/fuzz.sh runs it.
//
// External files (.bin, images) named by a .gltf resolve in ROTCLEAN_FUZZ_BASE (tools/fuzz.sh
// points it at testdata/AnimatedCube so that rig's seed loads whole), else the current folder.
#include <cstdio>
#include <cstdlib>

#include "fuzz/fuzz_one.hpp"

namespace {
std::filesystem::path base_dir() {
  const char* base = std::getenv("ROTCLEAN_FUZZ_BASE");
  return base ? std::filesystem::path(base) : std::filesystem::current_path();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path base = base_dir();
  rotclean::fuzz::Result r = rotclean::fuzz::run_one(data, size, base);
  if (!r.bug.empty()) {
    std::fprintf(stderr, "rotclean_fuzz: invariant broken: %s\n", r.bug.c_str());
    std::abort();
  }
  return 0;
}
