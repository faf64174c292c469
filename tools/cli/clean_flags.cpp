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

  cmd->add_option("--max-error-mm", flags.max_error_mm,
                  "Error budget: no node's virtual vertices move more than this many "
                  "millimetres from the source, in model space, anywhere in the animation")
      ->default_str("0.1")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--joint-error", flags.joint_error,
                  "NAME=MM: a budget for one node (e.g. a foot that touches the ground); a "
                  "tighter node tightens its ancestors. Repeatable")
      ->type_name("NAME=MM")
      ->check(CLI::Validator(
          [](std::string& value) -> std::string {
            try {
              parse_joint_error(value);
            } catch (const UsageError& e) {
              return e.what();
            }
            return {};
          },
          "NAME=MM"));
  cmd->add_option("--player", flags.player,
                  "Playback the budget must hold for: slerp (glTF players), nlerp (many game "
                  "runtimes) or both")
      ->default_str("slerp")
      ->check(CLI::IsMember({"slerp", "nlerp", "both"}));
  cmd->add_option("--quantize", flags.quantize,
                  "Rotation output storage: auto (per track, the smallest that fits the "
                  "budget), float, 16 (normalized short) or 8 (normalized byte)")
      ->default_str("auto")
      ->check(CLI::IsMember({"auto", "float", "16", "8"}));
  cmd->add_flag("--no-reduce", flags.no_reduce, "Keep every key (no keyframe reduction)");
  cmd->add_flag("--drop-rest", flags.drop_rest,
                "Remove rotation channels that stay at the node's rest rotation (within budget)");
  cmd->add_flag("--shared-times", flags.shared_times,
                "All rotation tracks of an animation keep the same key times (one input)");
  cmd->add_flag("--meshopt", flags.meshopt,
                "Write animation data with EXT_meshopt_compression (QUATERNION filter for "
                "rotations, within the budget)");
}

std::pair<std::string, double> parse_joint_error(const std::string& text) {
  const std::size_t eq = text.rfind('=');
  if (eq == std::string::npos || eq == 0)
    throw UsageError("--joint-error takes NAME=MM, not '" + text + "'");
  const std::string mm = text.substr(eq + 1);
  char* end = nullptr;
  const double v = std::strtod(mm.c_str(), &end);
  if (mm.empty() || end != mm.c_str() + mm.size() || !std::isfinite(v) || v <= 0.0)
    throw UsageError("--joint-error " + text.substr(0, eq) +
                     " wants a positive number of millimetres after '=', not '" + mm + "'");
  return {text.substr(0, eq), v};
}

CleanOptions to_clean_options(const CleanFlags& flags) {
  CleanOptions options;
  options.rate_hz = parse_rate(flags.rate);
  options.interp = flags.interp == "nlerp" ? Blend::Nlerp : Blend::Slerp;
  options.strict = flags.strict;
  options.shell_mm = flags.shell_mm;
  options.max_error_mm = flags.max_error_mm;
  for (const std::string& j : flags.joint_error)
    options.joint_error_mm.push_back(parse_joint_error(j));
  options.player = flags.player == "nlerp"  ? Player::Nlerp
                   : flags.player == "both" ? Player::Both
                                            : Player::Slerp;
  options.quantize = flags.quantize == "float" ? QuantizeMode::Float
                     : flags.quantize == "16"  ? QuantizeMode::Int16
                     : flags.quantize == "8"   ? QuantizeMode::Int8
                                               : QuantizeMode::Auto;
  options.reduce = !flags.no_reduce;
  options.drop_rest = flags.drop_rest;
  options.shared_times = flags.shared_times;
  options.write.meshopt = flags.meshopt;
  return options;
}

}  // namespace rotclean::cli
