#include "batch_progress.hpp"

#include <sys/ioctl.h>
#include <unistd.h>

#include <algorithm>

namespace rotclean::batch_detail {

namespace {

int terminal_width(std::FILE* stream) {
  winsize ws{};
  if (::ioctl(::fileno(stream), TIOCGWINSZ, &ws) == 0 && ws.ws_col > 20) return ws.ws_col;
  return 80;
}

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string clock_text(double seconds) {
  long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600) return format("%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return format("%ld:%02ld", s / 60, s % 60);
}

}  // namespace

ProgressDisplay::ProgressDisplay(Progress mode, std::FILE* stream, std::size_t total)
    : mode_(mode), stream_(stream), total_(total), start_(std::chrono::steady_clock::now()) {
  if (mode_ == Progress::Auto)
    mode_ = ::isatty(::fileno(stream_)) ? Progress::Bar : Progress::Lines;
}

std::string ProgressDisplay::eta_locked() const {
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (done_ == 0 || elapsed <= 0.0) return "ETA --:--";
  double rate = static_cast<double>(done_) / elapsed;
  return format("%.1f files/s  ETA %s", rate,
                clock_text(static_cast<double>(total_ - done_) / rate).c_str());
}

void ProgressDisplay::clear_bar_locked() {
  if (!bar_drawn_) return;
  std::fputs("\r\x1b[K", stream_);
  bar_drawn_ = false;
}

void ProgressDisplay::redraw_locked() {
  constexpr int kBar = 24;
  int filled = total_ == 0 ? kBar : static_cast<int>(kBar * done_ / total_);
  std::string line = "\r[" + std::string(filled, '#') + std::string(kBar - filled, '.') + "] " +
                     format("%zu/%zu  ", done_, total_) + eta_locked() + "  ";
  // The current file gets what is left of the line, cut from the left (its name matters most).
  int room = terminal_width(stream_) - 1 - static_cast<int>(line.size() - 1);
  std::string name = current_;
  if (room <= 3) {
    name.clear();
  } else if (static_cast<int>(name.size()) > room) {
    name = "..." + name.substr(name.size() - (room - 3));
  }
  line += name + "\x1b[K";
  std::fputs(line.c_str(), stream_);
  std::fflush(stream_);
  bar_drawn_ = true;
}

void ProgressDisplay::started(const BatchFile& file) {
  std::lock_guard lock(mutex_);
  current_ = file.relative.generic_string();
  if (mode_ == Progress::Bar) redraw_locked();
}

void ProgressDisplay::finished(const FileResult& r) {
  std::lock_guard lock(mutex_);
  ++done_;
  std::string rel = r.file.relative.generic_string();
  if (r.status == FileStatus::Failed) {
    clear_bar_locked();
    std::fprintf(stream_, "rotclean batch: failed %s: %s\n", rel.c_str(), r.error.c_str());
    if (mode_ == Progress::Bar) redraw_locked();
    std::fflush(stream_);
    return;
  }
  if (mode_ == Progress::Bar) {
    redraw_locked();
  } else if (mode_ == Progress::Lines) {
    int width = static_cast<int>(std::to_string(total_).size());
    std::string head = format("[%*zu/%zu] ", width, done_, total_);
    if (r.status == FileStatus::Skipped) {
      std::fprintf(stream_, "%sskipped  %s (unchanged)\n", head.c_str(), rel.c_str());
    } else {
      std::fprintf(stream_, "%scleaned  %s  %.2f s  keys %zu -> %zu  %s %.4g deg %.4g mm\n",
                   head.c_str(), rel.c_str(), r.seconds, r.totals.keys_in, r.totals.keys_out,
                   r.totals.errors_bounded ? "at most" : "max", r.totals.max_angle_deg,
                   r.totals.max_object_mm);
      for (const auto& w : r.warnings) std::fprintf(stream_, "  warning: %s\n", w.c_str());
    }
    std::fflush(stream_);
  }
}

void ProgressDisplay::done(const BatchSummary& s) {
  std::lock_guard lock(mutex_);
  clear_bar_locked();
  if (s.interrupted)
    std::fprintf(stream_, "rotclean batch: interrupted; %zu files not started\n", s.not_run);
  if (mode_ == Progress::Quiet) return;
  std::fprintf(stream_,
               "rotclean batch: %zu cleaned, %zu skipped, %zu failed, %zu not run in %.2f s "
               "(-j %d)\n",
               s.cleaned, s.skipped, s.failed, s.not_run, s.seconds, s.jobs);
  std::fflush(stream_);
}

}  // namespace rotclean::batch_detail
