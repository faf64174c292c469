// `rotclean clean IN -o OUT`: normalize, make continuous, optionally resample, compress within
// the error budget, write, report.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "clean_flags.hpp"
#include "cli_util.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "rotclean/batch.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"

namespace rotclean::cli {
namespace {

struct CleanArgs {
  std::string input;
  std::string output;
  CleanFlags clean;
  std::string report;
  bool quiet = false;
  bool in_place = false;
  int jobs = 0;  // 0: the cores this process may use
};

int run_clean(const CleanArgs& args) {
  std::filesystem::path out = args.output;
  if (out.empty()) {
    if (!args.in_place) throw UsageError("clean: -o OUT is required (or --in-place)");
    out = args.input;
  }
  CleanOptions options = to_clean_options(args.clean);
  options.jobs = args.jobs > 0 ? args.jobs : available_cores();
  const bool report_to_stdout = args.report == "-";
  if (!args.report.empty() && !report_to_stdout) {
    std::error_code ec;
    if (std::filesystem::equivalent(args.report, args.input, ec) ||
        std::filesystem::equivalent(args.report, out, ec))
      throw UsageError("--report " + args.report + " would overwrite a glTF file");
  }

  const CleanReport report = clean_file(args.input, out, options, args.in_place);
  if (!args.quiet) print_warnings(args.input, report.warnings);
  if (report_to_stdout) {
    std::cout << report_json(report);  // machine-readable stdout: no table beside it
    return 0;
  }
  if (!args.report.empty()) write_text_atomically(args.report, report_json(report));
  if (!args.quiet) std::cout << report_table(report);
  return 0;
}

}  // namespace

CLI::App* add_clean_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<CleanArgs>();
  auto* cmd = app.add_subcommand(
      "clean",
      "Normalize rotation keys, fix sign flips, optionally resample, compress within an "
      "object-space error budget, and write a new file");
  cmd->add_option("IN", args->input, "Input .glb or .gltf")->required();
  cmd->add_option("-o,--output", args->output,
                  "Output .glb or .gltf (by extension); required unless --in-place");
  add_clean_flags(cmd, args->clean);
  cmd->add_option("--report", args->report,
                  "Write the JSON report to this file ('-': to standard output, instead of the "
                  "table)")
      ->type_name("FILE.json");
  cmd->add_flag("-q,--quiet", args->quiet, "Print neither warnings nor the table");
  cmd->add_flag("--in-place", args->in_place, "Allow the output to be the input (atomic rewrite)");
  cmd->add_option("-j,--jobs", args->jobs,
                  "Threads for this file (0: one per core this process may use); the output is "
                  "the same for every value")
      ->default_str("0")
      ->check(count("threads", "one per core"));
  cmd->callback([&handler, args] { handler = [args] { return run_clean(*args); }; });
  return cmd;
}

}  // namespace rotclean::cli
