// `rotclean batch`: the worker pool and the per-file step (skip check, clean, sidecar). See
// include/rotclean/batch.hpp for the contract; discovery is in batch_plan.cpp, hashing in
// batch_hash.cpp, progress, sidecars and the report beside them.
#include "rotclean/batch.hpp"

#include <pthread.h>
#include <sched.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <thread>

#include "batch_progress.hpp"
#include "batch_report.hpp"
#include "batch_sidecar.hpp"
#include "rotclean/error.hpp"
#include "rotclean/version.hpp"

namespace rotclean {
namespace fs = std::filesystem;
using namespace batch_detail;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

FileResult process_one(const BatchFile& file, const BatchOptions& options, const std::string& key) {
  auto t0 = std::chrono::steady_clock::now();
  FileResult r;
  r.file = file;
  if (!file.planning_error.empty()) {
    r.status = FileStatus::Failed;
    r.error = file.planning_error;
    return r;
  }
  try {
    std::uint64_t input_hash = 0;
    if (options.skip_unchanged) {
      input_hash = input_content_hash(file.input);
      std::error_code ec;
      auto sidecar = read_sidecar(file.output);
      if (sidecar && sidecar->version == kVersion && sidecar->options == key &&
          sidecar->input_hash == input_hash && fs::is_regular_file(file.output, ec) &&
          input_content_hash(file.output) == sidecar->output_hash) {
        r.status = FileStatus::Skipped;
        r.totals = sidecar->totals;
        r.has_totals = true;
        r.seconds = seconds_since(t0);
        return r;
      }
      // The output is about to change: a stale sidecar must never vouch for it.
      remove_sidecar(file.output);
    }
    std::error_code ec;
    fs::create_directories(file.output.parent_path(), ec);
    CleanReport report = clean_file(file.input, file.output, options.clean);
    r.totals = report.totals;
    r.has_totals = true;
    r.warnings = report.warnings;
    if (options.skip_unchanged)
      write_sidecar(file.output,
                    {kVersion, key, input_hash, input_content_hash(file.output), report.totals});
    r.status = FileStatus::Cleaned;
  } catch (const std::exception& e) {
    r.status = FileStatus::Failed;
    r.error = e.what();
  } catch (...) {
    r.status = FileStatus::Failed;
    r.error = file.input.string() + ": unknown error";
  }
  r.seconds = seconds_since(t0);
  return r;
}

// Workers block SIGINT and SIGTERM, so the signal handler always runs on the waiting main thread
// and no worker's system call is ever interrupted. Restores the caller's mask when destroyed.
struct BlockStopSignals {
  sigset_t old;
  BlockStopSignals() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, &old);
  }
  ~BlockStopSignals() { pthread_sigmask(SIG_SETMASK, &old, nullptr); }
};

// Cleans the files on summary.jobs workers, each result into summary.files; files left when
// options.stop is set stay not run.
void run_workers(const std::vector<BatchFile>& files, const BatchOptions& options,
                 const std::string& key, ProgressDisplay& progress, BatchSummary& summary) {
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (;;) {
      if (options.stop && options.stop->load()) return;
      std::size_t i = next.fetch_add(1);
      if (i >= files.size()) return;
      progress.started(files[i]);
      // Each index is written by exactly one worker; join() publishes the results.
      summary.files[i] = process_one(files[i], options, key);
      progress.finished(summary.files[i]);
    }
  };
  std::size_t threads = std::min<std::size_t>(static_cast<std::size_t>(summary.jobs), files.size());
  std::vector<std::thread> pool;
  {
    BlockStopSignals blocked;  // inherited by the workers only
    for (std::size_t t = 0; t < threads; ++t) pool.emplace_back(worker);
  }
  for (auto& t : pool) t.join();
}

void count_statuses(BatchSummary& summary) {
  for (const auto& f : summary.files) {
    switch (f.status) {
      case FileStatus::Cleaned:
        ++summary.cleaned;
        break;
      case FileStatus::Skipped:
        ++summary.skipped;
        break;
      case FileStatus::Failed:
        ++summary.failed;
        break;
      case FileStatus::NotRun:
        ++summary.not_run;
        break;
    }
  }
}

}  // namespace

const char* to_string(FileStatus status) {
  switch (status) {
    case FileStatus::Cleaned:
      return "cleaned";
    case FileStatus::Skipped:
      return "skipped";
    case FileStatus::Failed:
      return "failed";
    case FileStatus::NotRun:
      return "not_run";
  }
  return "?";
}

int available_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string options_key(const CleanOptions& o, OutputFormat format) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "rate=%s;interp=%s;strict=%d;shell_mm=%.17g;subdiv=%d;meshopt=%d;reduce=%d;"
                "quantize=%s;max_error_mm=%.17g;player=%s;drop_rest=%d;shared_times=%d",
                o.rate_hz ? std::to_string(*o.rate_hz).c_str() : "source", to_string(o.interp),
                o.strict ? 1 : 0, o.shell_mm, o.measure_subdivisions, o.write.meshopt ? 1 : 0,
                o.reduce ? 1 : 0, to_string(o.quantize), o.max_error_mm, to_string(o.player),
                o.drop_rest ? 1 : 0, o.shared_times ? 1 : 0);
  std::string key = buf;
  for (const auto& [name, mm] : o.joint_error_mm) {
    char v[32];
    std::snprintf(v, sizeof v, "%.17g", mm);
    key += ";joint=" + std::to_string(name.size()) + ":" + name + "=" + v;
  }
  const char* formats[] = {"same", "glb", "gltf"};
  return key + ";format=" + formats[static_cast<int>(format)];
}

int batch_exit_code(const BatchSummary& s) {
  if (s.interrupted) return 130;
  if (s.failed > 0 || !s.report_error.empty()) return 1;
  return 0;
}

BatchSummary run_batch(const BatchOptions& options) {
  auto t0 = std::chrono::steady_clock::now();
  if (options.jobs < 0) throw UsageError("-j wants a positive number of jobs");
  std::vector<BatchFile> files = plan_batch(options);
  const std::string key = options.options_key.empty() ? options_key(options.clean, options.format)
                                                      : options.options_key;

  BatchSummary summary;
  summary.jobs = options.jobs > 0 ? options.jobs : available_cores();
  summary.files.resize(files.size());
  for (std::size_t i = 0; i < files.size(); ++i) summary.files[i].file = files[i];

  ProgressDisplay progress(options.progress, options.progress_stream, files.size());
  run_workers(files, options, key, progress, summary);
  count_statuses(summary);
  summary.interrupted = summary.not_run > 0;
  summary.seconds = seconds_since(t0);
  if (!options.report.empty()) {
    try {
      write_report(options.report, summary, options.shard);
    } catch (const std::exception& e) {
      summary.report_error = e.what();
      std::fprintf(options.progress_stream, "rotclean batch: %s\n", e.what());
    }
  }
  progress.done(summary);
  return summary;
}

}  // namespace rotclean
