// `rotclean sweep IN [--errors LIST]`: the clean pipeline at several error budgets, one load, one
// table (and JSON / SVG on request) of rotation bytes, keys, storage and measured error per
// budget. Writes no glTF file.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "clean_flags.hpp"
#include "cli_util.hpp"
#include "commands.hpp"
#include "flag_checks.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/sweep.hpp"

namespace rotclean::cli {
namespace {

struct SweepArgs {
  std::string input;
  std::string errors = "0.02,0.05,0.1,0.2,0.5,1,2,5";
  CleanFlags clean;  // the options of `rotclean clean` but --max-error-mm
  std::string json;
  std::string svg;
  std::string title;
  bool quiet = false;
};

std::vector<double> parse_errors(const std::string& text) {
  return parse_positive_list(text, "millimetres");
}

int run_sweep(const SweepArgs& args) {
  for (const auto& [out, flag] : {std::pair{args.json, "--json"}, std::pair{args.svg, "--svg"}}) {
    std::error_code ec;
    if (!out.empty() && std::filesystem::equivalent(out, args.input, ec))
      throw UsageError(std::string(flag) + " " + out + " would overwrite the input file");
  }
  const CleanOptions options = to_clean_options(args.clean);
  LoadOptions load_options;
  load_options.strict = options.strict;
  const Document doc = load(args.input, load_options);
  const std::vector<double> errors = parse_errors(args.errors);
  const SweepResult result = sweep(doc, options, errors);
  if (!args.quiet) print_warnings(args.input, result.warnings);
  if (!args.json.empty()) write_text_atomically(args.json, sweep_json(result));
  if (!args.svg.empty()) write_text_atomically(args.svg, sweep_svg(result, {args.title}));
  if (!args.quiet) std::cout << sweep_table(result);
  return 0;
}

}  // namespace

CLI::App* add_sweep_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<SweepArgs>();
  auto* cmd = app.add_subcommand(
      "sweep",
      "Run clean at several error budgets (nothing is written): rotation bytes, keys, storage "
      "and measured error per budget, to choose a budget");
  cmd->add_option("IN", args->input, "Input .glb or .gltf")->required();
  cmd->add_option("--errors", args->errors,
                  "Comma-separated error budgets in millimetres (each as clean --max-error-mm)")
      ->default_str(args->errors)
      ->type_name("MM,MM,...")
      ->check(validator_from(parse_errors));
  add_clean_flags(cmd, args->clean, /*with_budget=*/false);
  cmd->add_option("--json", args->json, "Write every point as JSON")->type_name("FILE.json");
  cmd->add_option("--svg", args->svg,
                  "Draw rotation bytes against the budget (both axes logarithmic)")
      ->type_name("FILE.svg");
  cmd->add_option("--title", args->title, "The SVG's title (default: rotclean sweep: IN)");
  cmd->add_flag("-q,--quiet", args->quiet, "Print neither warnings nor the table");
  cmd->callback([&handler, args] { handler = [args] { return run_sweep(*args); }; });
  return cmd;
}

}  // namespace rotclean::cli
