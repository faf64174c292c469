// `rotclean clean IN -o OUT`: normalize, make continuous, optionally resample, write, report.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#include "cli_util.hpp"
#include "commands.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"

namespace rotclean::cli {
namespace {

struct CleanArgs {
  std::string input;
  std::string output;
  std::string rate = "source";
  std::string interp = "slerp";
  std::string report;
  bool quiet = false;
  bool strict = false;
  bool in_place = false;
  double shell_mm = 30.0;
};

// "source" -> nullopt; a positive finite number of Hz -> that number.
std::optional<double> parse_rate(const std::string& text) {
  if (text == "source") return std::nullopt;
  char* end = nullptr;
  const double hz = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(hz) || hz <= 0.0)
    throw UsageError("--rate takes a positive number of Hz or 'source', not '" + text + "'");
  return hz;
}

int run_clean(const CleanArgs& args) {
  std::filesystem::path out = args.output;
  if (out.empty()) {
    if (!args.in_place) throw UsageError("clean: -o OUT is required (or --in-place)");
    out = args.input;
  }
  CleanOptions options;
  options.rate_hz = parse_rate(args.rate);
  options.interp = args.interp == "nlerp" ? Blend::Nlerp : Blend::Slerp;
  options.strict = args.strict;
  options.shell_mm = args.shell_mm;
  if (!args.report.empty()) {
    std::error_code ec;
    if (std::filesystem::equivalent(args.report, args.input, ec) ||
        std::filesystem::equivalent(args.report, out, ec))
      throw UsageError("--report " + args.report + " would overwrite a glTF file");
  }

  const CleanReport report = clean_file(args.input, out, options, args.in_place);
  if (!args.quiet) print_warnings(args.input, report.warnings);
  if (!args.report.empty()) write_text_atomically(args.report, report_json(report));
  if (!args.quiet) std::cout << report_table(report);
  return 0;
}

}  // namespace

CLI::App* add_clean_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<CleanArgs>();
  auto* cmd = app.add_subcommand(
      "clean",
      "Normalize rotation keys, fix sign flips, optionally resample, and write a new file");
  cmd->add_option("IN", args->input, "Input .glb or .gltf")->required();
  cmd->add_option("-o,--output", args->output,
                  "Output .glb or .gltf (by extension); required unless --in-place");
  cmd->add_option("--rate", args->rate,
                  "Resample LINEAR and CUBICSPLINE rotation tracks at HZ keys per second, or "
                  "keep the source key times ('source')")
      ->default_str("source")
      ->type_name("HZ|source")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            try {
              parse_rate(value);
            } catch (const UsageError& e) {
              return e.what();
            }
            return {};
          },
          "HZ|source"));
  cmd->add_option("--interp", args->interp,
                  "How the resampler blends LINEAR source keys: slerp (what glTF players do) or "
                  "nlerp")
      ->default_str("slerp")
      ->check(CLI::IsMember({"slerp", "nlerp"}));
  cmd->add_option("--report", args->report, "Write the JSON report to this file")
      ->type_name("FILE.json");
  cmd->add_flag("-q,--quiet", args->quiet, "Print neither warnings nor the table");
  cmd->add_flag("--strict", args->strict,
                "Refuse repairable rule breaks (non-unit keys, byteStride, bad min/max, "
                "duplicate times) instead of repairing them");
  cmd->add_option("--shell-mm", args->shell_mm,
                  "Virtual vertex distance for the object-space error, in millimetres")
      ->default_str("30")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--in-place", args->in_place, "Allow the output to be the input (atomic rewrite)");
  cmd->callback([&handler, args] { handler = [args] { return run_clean(*args); }; });
  return cmd;
}

}  // namespace rotclean::cli
