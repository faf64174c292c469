// A parallel loop for the library's independent work items (tracks of an animation, blocks of a
// time grid): fn(block, begin, end) over [0, n) split into at most `jobs` contiguous blocks, one
// thread each (the caller runs the first). Blocks are fixed by n and jobs alone, so a caller that
// merges per-block results in block order gets the same answer on every run. The first exception
// a block throws is rethrown once all have finished.
#pragma once
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace rotclean::detail {

// The number of blocks parallel_blocks uses: min(jobs, n / min_per_block), at least 1.
inline std::size_t block_count(std::size_t n, int jobs, std::size_t min_per_block = 1) {
  const std::size_t by_size = std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_per_block));
  return std::max<std::size_t>(1, std::min<std::size_t>(std::max(1, jobs), by_size));
}

template <class Fn>
void parallel_blocks(std::size_t n, std::size_t blocks, Fn&& fn) {
  if (n == 0) return;
  blocks = std::clamp<std::size_t>(blocks, 1, n);
  auto range = [&](std::size_t b) { return std::pair{n * b / blocks, n * (b + 1) / blocks}; };
  if (blocks == 1) {
    fn(std::size_t{0}, std::size_t{0}, n);
    return;
  }
  std::exception_ptr error;
  std::mutex mutex;
  auto run = [&](std::size_t b) {
    try {
      const auto [begin, end] = range(b);
      fn(b, begin, end);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(mutex);
      if (!error) error = std::current_exception();
    }
  };
  std::vector<std::thread> threads;
  threads.reserve(blocks - 1);
  for (std::size_t b = 1; b < blocks; ++b) threads.emplace_back(run, b);
  run(0);
  for (std::thread& t : threads) t.join();
  if (error) std::rethrow_exception(error);
}

// fn(i) for every i in [0, n) on up to `jobs` threads, each taking the next unclaimed item (items
// of uneven cost balance themselves). fn must write only what item i owns.
template <class Fn>
void parallel_items(std::size_t n, int jobs, Fn&& fn) {
  std::atomic<std::size_t> next{0};
  parallel_blocks(block_count(n, jobs), block_count(n, jobs),
                  [&](std::size_t, std::size_t, std::size_t) {
                    for (std::size_t i = next++; i < n; i = next++) fn(i);
                  });
}

}  // namespace rotclean::detail
