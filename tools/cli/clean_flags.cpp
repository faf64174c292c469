#include "clean_flags.hpp"

#include <cmath>
#include <cstdlib>

#include "rotclean/error.hpp"

namespace rotclean::cli {

std::optional<double> parse_rate(const std::string& text) {
  if (text == "source") return std::nullopt;
  char* end = nullptr;
  const double hz = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(hz) || hz <= 0.0)
    throw UsageError("--rate takes a positive number of Hz or 'source', not '" + text + "'");
  return hz;
}

CLI::Validator rate_validator() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        try {
          parse_rate(value);
        } catch (const UsageError& e) {
          return e.what();
        }
        return {};
      },
      "HZ|source");
}

void add_clean_flags(CLI::App* cmd, CleanFlags& flags) {
  cmd->add_option("--rate", flags.rate,
                  "Resample LINEAR and CUBICSPLINE rotation tracks at HZ keys per second, or "
                  "keep the source key times ('source')")
      ->default_str("source")
      ->type_name("HZ|source")
      ->check(rate_validator());
  cmd->add_option("--interp", flags.interp,
                  "How the resampler blends LINEAR source keys: slerp (what glTF players do) or "
                  "nlerp")
      ->default_str("slerp")
      ->check(CLI::IsMember({"slerp", "nlerp"}));
  cmd->add_flag("--strict", flags.strict,
                "Refuse repairable rule breaks (non-unit keys, byteStride, bad min/max, "
                "duplicate times) instead of repairing them");
  cmd->add_option("--shell-mm", flags.shell_mm,
                  "Virtual vertex distance for the object-space error, in millimetres")
      ->default_str("30")
      ->check(CLI::PositiveNumber);
}

CleanOptions to_clean_options(const CleanFlags& flags) {
  CleanOptions options;
  options.rate_hz = parse_rate(flags.rate);
  options.interp = flags.interp == "nlerp" ? Blend::Nlerp : Blend::Slerp;
  options.strict = flags.strict;
  options.shell_mm = flags.shell_mm;
  return options;
}

}  // namespace rotclean::cli
