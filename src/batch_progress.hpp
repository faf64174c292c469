// Progress of a batch on a stream (stderr): on a terminal one line redrawn in place (a bar with
// files done / total, rate, ETA and the file most recently started), otherwise one line per
// finished file. Failures are always printed, even when quiet. Safe to call from every worker.
#pragma once
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

#include "rotclean/batch.hpp"

namespace rotclean::batch_detail {

class ProgressDisplay {
 public:
  ProgressDisplay(Progress mode, std::FILE* stream, std::size_t total);
  void started(const BatchFile& file);
  void finished(const FileResult& result);
  // Ends the bar's line and prints the one-line summary (unless quiet).
  void done(const BatchSummary& summary);

 private:
  void redraw_locked();
  void clear_bar_locked();
  std::string eta_locked() const;

  std::mutex mutex_;
  Progress mode_;
  std::FILE* stream_;
  std::size_t total_;
  std::size_t done_ = 0;
  std::string current_;
  bool bar_drawn_ = false;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace rotclean::batch_detail
