// `rotclean batch`: clean a whole content library with the options of `clean`.
//
// Contract:
// - Files: every .gltf / .glb (any letter case) found recursively under each input folder, input
//   files named directly, and the paths listed by --files-from. Each file has a relative path (its
//   path below the input folder it was found in; its file name when named directly; its path below
//   `base_dir` when listed) and is written to output_dir / relative path, so the folder tree is
//   mirrored. Anything under output_dir itself is never picked up as an input.
// - The list is sorted by relative path; --shard K/N keeps the files whose stable hash of the
//   relative path (shard_hash) is K-1 modulo N, so N machines given the same library partition it
//   exactly with no coordination.
// - A fixed pool of `jobs` threads takes files from a shared index: at most `jobs` files are in
//   memory at once. Each file is cleaned by clean_file, which is pure per file, so outputs are
//   byte-identical whatever `jobs` and completion order.
// - Fault isolation: an exception while cleaning a file marks it failed with its message; the rest
//   go on. clean_file writes atomically, so a failed file leaves no output.
// - `stop` (set from a signal handler) stops taking new files; files in flight finish, so no
//   partial output is ever left; files never started are reported as not_run.
// - --skip-unchanged: beside each output, `<output>.rotclean.json` records the input content hash
//   (the file plus every external buffer / image it references), the options key, the tool
//   version and the output hash; a file whose sidecar matches all four is skipped.
// - The JSONL report is written once at the end (atomically), one object per file in list order,
//   then one summary object, so it is deterministic too.
#pragma once
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "rotclean/clean.hpp"

namespace rotclean {

// --shard K/N: the K-th (1-based) of N shards.
struct Shard {
  int index = 1;  // K, 1..count
  int count = 1;  // N
};
// Parses "K/N" (1 <= K <= N); throws UsageError otherwise.
Shard parse_shard(const std::string& text);

// 64-bit FNV-1a, then a splitmix64 finalizer so that every bit depends on every input byte.
std::uint64_t stable_hash(std::span<const std::uint8_t> bytes, std::uint64_t seed = 0);
std::uint64_t stable_hash(const std::string& text, std::uint64_t seed = 0);
// The hash a relative path is sharded by: stable_hash of its generic form ('/' separators).
std::uint64_t shard_hash(const std::filesystem::path& relative);
bool in_shard(const std::filesystem::path& relative, const Shard& shard);

// Content hash of a glTF input: its bytes plus, for a .gltf, the URI and bytes of every external
// buffer and image it references (a missing one is hashed as missing). Throws InputError when the
// file cannot be read.
std::uint64_t input_content_hash(const std::filesystem::path& file);

enum class Progress {
  Auto,   // a redrawn bar when the stream is a terminal, else one line per file
  Bar,    // always the redrawn bar
  Lines,  // always one line per file
  Quiet,  // nothing but failures
};

enum class OutputFormat { SameAsInput, Glb, Gltf };

struct BatchOptions {
  std::vector<std::filesystem::path> inputs;  // folders (searched recursively) and files
  std::vector<std::filesystem::path> listed;  // --files-from paths
  std::filesystem::path base_dir;             // listed paths are relative to this (empty: cwd)
  std::filesystem::path output_dir;           // required
  OutputFormat format = OutputFormat::SameAsInput;
  int jobs = 0;  // 0: the number of cores this process may use
  bool skip_unchanged = false;
  Shard shard;
  CleanOptions clean;
  // Identifies the clean options for --skip-unchanged. Empty: built from `clean`'s fields.
  std::string options_key;
  std::filesystem::path report;  // JSONL report; empty for none
  Progress progress = Progress::Auto;
  std::FILE* progress_stream = stderr;
  const std::atomic<bool>* stop = nullptr;  // set asynchronously to stop taking new files
};

struct BatchFile {
  std::filesystem::path input;
  std::filesystem::path relative;
  std::filesystem::path output;
  std::string planning_error;  // non-empty: the file cannot be cleaned (e.g. output collision)
};

// Finds, maps, dedups, sorts and shards the files. Throws UsageError for a missing input or an
// empty output_dir.
std::vector<BatchFile> plan_batch(const BatchOptions& options);

enum class FileStatus { Cleaned, Skipped, Failed, NotRun };
const char* to_string(FileStatus status);  // "cleaned", "skipped", "failed", "not_run"

struct FileResult {
  BatchFile file;
  FileStatus status = FileStatus::NotRun;
  std::string error;
  Totals totals;  // from the clean (or from the sidecar when skipped)
  bool has_totals = false;
  std::vector<std::string> warnings;  // the loader's / pipeline's repairs, one line each
  double seconds = 0.0;
};

struct BatchSummary {
  std::vector<FileResult> files;  // in plan order
  std::size_t cleaned = 0, skipped = 0, failed = 0, not_run = 0;
  bool interrupted = false;  // the stop flag left files not run
  std::string report_error;  // non-empty: the JSONL report could not be written
  int jobs = 1;
  double seconds = 0.0;
};

// Plans and runs the batch, shows progress and writes the report. Throws UsageError for bad
// options; everything that goes wrong with one file is in its FileResult instead.
BatchSummary run_batch(const BatchOptions& options);

// The process exit code for a summary: 130 when interrupted, else 1 when any file failed or the
// report could not be written, else 0.
int batch_exit_code(const BatchSummary& summary);

// The options key built from CleanOptions' fields (used when BatchOptions::options_key is empty).
std::string options_key(const CleanOptions& options, OutputFormat format);

// The number of cores this process may run on (sched affinity), at least 1.
int available_cores();

}  // namespace rotclean
