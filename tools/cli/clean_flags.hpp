// The `clean` options as command-line flags, registered once and shared by every command that
// cleans (`clean`, `batch`) or resamples (`diff --rate`), so their spelling, defaults, checks and
// help text cannot drift apart.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

#include "rotclean/clean.hpp"

namespace rotclean::cli {

struct CleanFlags {
  std::string rate = "source";
  std::string interp = "slerp";
  bool strict = false;
  double shell_mm = 30.0;  // 30 mm
  // Compression.
  double max_error_mm = 0.1;
  std::vector<std::string> joint_error;  // NAME=MM, repeatable
  std::string player = "slerp";
  std::string quantize = "auto";
  bool no_reduce = false;
  bool drop_rest = false;
  bool shared_times = false;
  bool meshopt = false;
};

// "source" -> nullopt; a positive finite number of Hz -> that number; else UsageError (in words,
// without the flag's name: CLI11 puts it in front).
std::optional<double> parse_rate(const std::string& text);

// "NAME=MM" (the name may itself hold '=': the last one splits) -> (NAME, MM); else UsageError.
std::pair<std::string, double> parse_joint_error(const std::string& text);

// A CLI11 check that accepts what parse_rate accepts.
CLI::Validator rate_validator();

// --rate, --interp, --strict, --shell-mm and the compression flags (--max-error-mm,
// --joint-error, --player, --quantize, --no-reduce, --drop-rest, --shared-times, --meshopt).
// Without with_budget, --max-error-mm is left out (sweep sets the budget itself).
void add_clean_flags(CLI::App* cmd, CleanFlags& flags, bool with_budget = true);

// The CleanOptions those flags describe (other fields keep their defaults).
CleanOptions to_clean_options(const CleanFlags& flags);

}  // namespace rotclean::cli
