// See heap_tuning.hpp.
#include "heap_tuning.hpp"

#include <cstddef>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__) && defined(__linux__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <vector>
#endif

namespace rotclean::cli {

void tune_heap() {
#if defined(__GLIBC__) && defined(__linux__)
  constexpr std::size_t kStep = std::size_t{32} << 20;
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  // Every extension of the heap takes kStep more, and up to twice that stays when freed (a
  // batch's next file reuses it instead of faulting it in again).
  mallopt(M_TOP_PAD, static_cast<int>(kStep));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(2 * kStep));
  // Blocks below 2 * kStep come from the heap, to be reused when freed, not from fresh mappings
  // that fault in page by page at every allocation: a long clip's reduction builds each track's
  // source curve (18 MB for ten minutes at 120 Hz) again at every tolerance.
  // glibc documents 32 MiB as the largest threshold on 64-bit systems (2.36 takes more): where
  // 64 MiB is refused, 32 MiB still covers those curves.
  if (mallopt(M_MMAP_THRESHOLD, static_cast<int>(2 * kStep)) == 0)
    mallopt(M_MMAP_THRESHOLD, static_cast<int>(kStep));
  // Extend the heap once now, with small blocks (below the mmap threshold they come from the
  // heap), so that the step exists to be advised; then give them back to the allocator.
  char* const before = static_cast<char*>(sbrk(0));
  std::vector<void*> blocks;
  blocks.reserve(64);
  while (static_cast<char*>(sbrk(0)) == before && blocks.size() < 64)
    blocks.push_back(malloc(std::size_t{64} << 10));
  char* const after = static_cast<char*>(sbrk(0));
  for (void* b : blocks) free(b);
  // Whole huge pages inside the step. The advice only lets the kernel back them with huge
  // pages when first touched; memory never touched costs nothing either way.
  const auto lo = (reinterpret_cast<std::uintptr_t>(before) + kHugePage - 1) & ~(kHugePage - 1);
  const auto hi = reinterpret_cast<std::uintptr_t>(after) & ~(kHugePage - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
}

}  // namespace rotclean::cli
