// The `clean` options as command-line flags, registered once and shared by every command that
// cleans (`clean`, `batch`) or resamples (`diff --rate`), so their spelling, defaults, checks and
// help text cannot drift apart.
#pragma once
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "rotclean/clean.hpp"

namespace rotclean::cli {

struct CleanFlags {
  std::string rate = "source";
  std::string interp = "slerp";
  bool strict = false;
  double shell_mm = 30.0;  // 30 mm
};

// "source" -> nullopt; a positive finite number of Hz -> that number; else UsageError.
std::optional<double> parse_rate(const std::string& text);

// A CLI11 check that accepts what parse_rate accepts.
CLI::Validator rate_validator();

// --rate, --interp, --strict, --shell-mm.
void add_clean_flags(CLI::App* cmd, CleanFlags& flags);

// The CleanOptions those flags describe (other fields keep their defaults).
CleanOptions to_clean_options(const CleanFlags& flags);

}  // namespace rotclean::cli
