// `rotclean diff A [B]`: interpolation modes on one file, or two files against each other, in
// degrees and millimetres; a table on stdout, and JSON, CSV and SVG on request.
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
#include "rotclean/diff.hpp"
#include "rotclean/diff_svg.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"

namespace rotclean::cli {
namespace {

struct DiffArgs {
  std::string a;
  std::string b;
  std::string modes = "slerp,nlerp";
  std::string rate = "source";
  double shell_mm = 30.0;
  double grid_hz = 0.0;
  int top = 10;
  std::string json;
  std::string csv;
  std::string svg;
  bool quiet = false;
};

// An output that would overwrite an input is a usage error, not a silent loss.
void refuse_overwrite(const std::string& out, const DiffArgs& args, const char* flag) {
  if (out.empty()) return;
  std::error_code ec;
  for (const std::string& in : {args.a, args.b})
    if (!in.empty() && std::filesystem::equivalent(out, in, ec))
      throw UsageError(std::string(flag) + " " + out + " would overwrite an input file");
}

int run_diff(const DiffArgs& args, bool modes_given, bool rate_given) {
  DiffOptions options;
  options.modes = parse_diff_modes(args.modes);
  options.rate_hz = parse_rate(args.rate);
  options.shell_mm = args.shell_mm;
  options.grid_hz = args.grid_hz;
  options.keep_series = !args.csv.empty() || !args.svg.empty();
  options.keep_path = !args.svg.empty();
  if (!args.b.empty() && (modes_given || rate_given))
    throw UsageError(
        "diff A B compares two files as glTF plays them; --modes and --rate "
        "apply to one file (rotclean diff A --modes ...)");
  refuse_overwrite(args.json, args, "--json");
  refuse_overwrite(args.csv, args, "--csv");
  refuse_overwrite(args.svg, args, "--svg");

  DiffResult result;
  if (args.b.empty()) {
    const Document doc = load(args.a);
    if (!args.quiet) print_warnings(args.a, doc.warnings);
    result = diff_modes(doc, options);
  } else {
    const Document a = load(args.a);
    const Document b = load(args.b);
    if (!args.quiet) {
      print_warnings(args.a, a.warnings);
      print_warnings(args.b, b.warnings);
    }
    result = diff_documents(a, b, options);
  }
  if (!args.json.empty()) write_text_atomically(args.json, diff_json(result));
  if (!args.csv.empty()) write_text_atomically(args.csv, diff_csv(result));
  if (!args.svg.empty()) {
    SvgOptions svg;
    svg.joints = std::min(args.top, 6);
    write_text_atomically(args.svg, diff_svg(result, svg));
  }
  if (!args.quiet) std::cout << diff_table(result, args.top);
  return 0;
}

}  // namespace

CLI::App* add_diff_command(CLI::App& app, Handler& handler) {
  auto args = std::make_shared<DiffArgs>();
  auto* cmd = app.add_subcommand(
      "diff",
      "What an interpolation mode, a resampling rate or a cleaning pass does to a rig: local "
      "angle (deg) and object-space error (mm) per joint, against the file as glTF plays it");
  cmd->add_option("A", args->a, "The .glb or .gltf file (the reference)")->required();
  cmd->add_option("B", args->b,
                  "A second file to compare with A (e.g. A after rotclean clean); without it, "
                  "the modes of --modes are compared on A");
  auto* modes = cmd->add_option("--modes", args->modes,
                                "Comma-separated modes to play A's keys with: slerp, nlerp, "
                                "step, squad (Shoemake's spherical cubic)")
                    ->default_str("slerp,nlerp")
                    ->type_name("LIST")
                    ->check(validator_from(parse_diff_modes));
  auto* rate = cmd->add_option("--rate", args->rate,
                               "Resample A with each mode at HZ keys per second (as clean "
                               "--rate) and play the result as glTF would (STEP for step); "
                               "'source' plays A's own keys")
                   ->default_str("source")
                   ->type_name("HZ|source")
                   ->check(rate_validator());
  cmd->add_option("--grid-hz", args->grid_hz,
                  "Also measure on a uniform grid at HZ (e.g. 1000), beside every key and the "
                  "points between keys")
      ->check(non_negative_number("Hz", "off"));
  cmd->add_option("--shell-mm", args->shell_mm,
                  "Virtual vertex distance for the object-space error, in millimetres")
      ->default_str("30")
      ->check(positive_number("millimetres"));
  cmd->add_option("--top", args->top, "Joints in the table (worst first)")
      ->default_str("10")
      ->check(count("joints", "no joint rows"));
  cmd->add_option("--json", args->json,
                  "Write every figure, per animation, channel and mode, as JSON")
      ->type_name("FILE.json");
  cmd->add_option("--csv", args->csv,
                  "Write the error time series: time,animation,node,mode,angle_deg,object_mm")
      ->type_name("FILE.csv");
  cmd->add_option("--svg", args->svg,
                  "Draw error over time for the worst joints and the worst joint's virtual "
                  "vertex path under each mode")
      ->type_name("FILE.svg");
  cmd->add_flag("-q,--quiet", args->quiet, "Print neither warnings nor the table");
  cmd->callback([&handler, args, modes, rate] {
    const bool modes_given = modes->count() > 0, rate_given = rate->count() > 0;
    handler = [args, modes_given, rate_given] { return run_diff(*args, modes_given, rate_given); };
  });
  return cmd;
}

}  // namespace rotclean::cli
