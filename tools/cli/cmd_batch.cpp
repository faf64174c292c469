// `rotclean batch IN... -o DIR`: clean a whole library in parallel (see rotclean/batch.hpp). This
// file only parses flags, reads --files-from, and turns SIGINT / SIGTERM into the stop flag.
#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "clean_flags.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "rotclean/batch.hpp"
#include "rotclean/error.hpp"

namespace rotclean::cli {
namespace {

// Set by the signal handler; only lock-free atomics may be touched there.
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void on_stop_signal(int) { g_stop.store(true); }

// Installs the handler for the life of the object; the previous handlers come back afterwards.
struct StopSignals {
  struct sigaction old_int {
  }, old_term{};
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }
};

struct BatchArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string files_from;
  bool null_separated = false;
  std::string base;
  int jobs = 0;
  bool skip_unchanged = false;
  std::string shard = "1/1";
  std::string report;
  bool quiet = false;
  bool list = false;
  std::string progress = "auto";
  std::string format = "same";
  CleanFlags clean;  // the options of `rotclean clean`, applied to every file
};

std::vector<std::filesystem::path> read_list(const std::string& source, bool null_separated) {
  std::ifstream file;
  std::istream* in = &std::cin;
  if (source != "-") {
    file.open(source, std::ios::binary);
    if (!file) throw UsageError("--files-from " + source + ": cannot read the file");
    in = &file;
  }
  std::vector<std::filesystem::path> paths;
  std::string line;
  while (std::getline(*in, line, null_separated ? '\0' : '\n')) {
    if (!null_separated && !line.empty() && line.back() == '\r') line.pop_back();
    if (!line.empty()) paths.emplace_back(line);
  }
  return paths;
}

int run_batch_command(const BatchArgs& args) {
  BatchOptions options;
  for (const auto& in : args.inputs) options.inputs.emplace_back(in);
  if (!args.files_from.empty()) options.listed = read_list(args.files_from, args.null_separated);
  options.base_dir = args.base;
  options.output_dir = args.output;
  options.format = args.format == "glb"    ? OutputFormat::Glb
                   : args.format == "gltf" ? OutputFormat::Gltf
                                           : OutputFormat::SameAsInput;
  options.jobs = args.jobs;
  options.skip_unchanged = args.skip_unchanged;
  options.shard = parse_shard(args.shard);
  options.clean = to_clean_options(args.clean);
  options.clean.ignore_unknown_joints = true;  // rigs differ: a name some lack only warns
  options.report = args.report;
  options.progress = args.quiet                 ? Progress::Quiet
                     : args.progress == "bar"   ? Progress::Bar
                     : args.progress == "lines" ? Progress::Lines
                                                : Progress::Auto;
  options.stop = &g_stop;

  if (args.list) {
    for (const auto& file : plan_batch(options)) std::cout << file.input.string() << "\n";
    return 0;
  }

  g_stop.store(false);
  StopSignals signals;
  return batch_exit_code(run_batch(options));
}

}  // namespace

CLI::App* add_batch_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<BatchArgs>();
  auto* cmd = app.add_subcommand(
      "batch",
      "Clean every .gltf / .glb under folders (or listed files) in parallel, mirroring the tree");
  cmd->footer(
      "Exit code: 0 all cleaned or skipped, 1 any file failed, 2 usage error, 130 interrupted\n"
      "(SIGINT / SIGTERM: no new files are started, running ones finish, no partial files).");
  cmd->add_option("IN", args->inputs, "Input folders (searched recursively) and files");
  cmd->add_option("-o,--output", args->output, "Output folder; the input tree is mirrored in it")
      ->required()
      ->type_name("DIR");
  cmd->add_option("--files-from", args->files_from,
                  "Also clean the files listed in FILE, one per line ('-': standard input)")
      ->type_name("FILE|-");
  cmd->add_flag("-0,--null", args->null_separated,
                "--files-from entries are separated by NUL bytes (find -print0)");
  cmd->add_option("--base", args->base,
                  "Listed files are mirrored by their path below this folder (default: the "
                  "current folder), unless they lie in an input folder")
      ->type_name("DIR");
  cmd->add_option("-j,--jobs", args->jobs,
                  "Files cleaned at once (0: one per core this process may use)")
      ->default_str("0")
      ->check(count("files at once", "one per core"));
  cmd->add_flag("--skip-unchanged", args->skip_unchanged,
                "Skip files whose output was made from the same input bytes, options and "
                "version (recorded in OUTPUT.rotclean.json beside each output)");
  cmd->add_option("--shard", args->shard,
                  "Clean only shard K of N (1-based), chosen by a stable hash of each file's "
                  "relative path")
      ->type_name("K/N");
  cmd->add_option("--report", args->report,
                  "Write a JSON Lines report: one object per file, then a summary")
      ->type_name("FILE.jsonl");
  cmd->add_flag("-q,--quiet", args->quiet, "Print nothing but failures");
  cmd->add_flag("--list", args->list,
                "Print the input files this run (and shard) would clean, one per line, and exit");
  cmd->add_option("--progress", args->progress,
                  "Progress on stderr: a redrawn bar, one line per file, or auto (bar on a "
                  "terminal)")
      ->default_str("auto")
      ->check(CLI::IsMember({"auto", "bar", "lines"}));
  cmd->add_option("--format", args->format,
                  "Output format: same as each input, or always glb / gltf")
      ->default_str("same")
      ->check(CLI::IsMember({"same", "glb", "gltf"}));

  // The options of `rotclean clean`, applied to every file.
  add_clean_flags(cmd, args->clean);

  cmd->callback([&handler, args] { handler = [args] { return run_batch_command(*args); }; });
  return cmd;
}

}  // namespace rotclean::cli
