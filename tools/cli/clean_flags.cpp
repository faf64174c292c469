#include "clean_flags.hpp"

#include "flag_checks.hpp"
#include "rotclean/error.hpp"

namespace rotclean::cli {

std::optional<double> parse_rate(const std::string& text) {
  if (text == "source") return std::nullopt;
  return parse_positive(text, "Hz or 'source'");
}

CLI::Validator rate_validator() { return validator_from(parse_rate); }

void add_clean_flags(CLI::App* cmd, CleanFlags& flags, bool with_budget) {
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
      ->check(positive_number("millimetres"));

  if (with_budget)
    cmd->add_option("--max-error-mm", flags.max_error_mm,
                    "Error budget: no node's virtual vertices move more than this many "
                    "millimetres from the source, in model space, anywhere in the animation")
        ->default_str("0.1")
        ->check(positive_number("millimetres"));
  cmd->add_option("--joint-error", flags.joint_error,
                  "NAME=MM: a budget for one node (e.g. a foot that touches the ground); a "
                  "tighter node tightens its ancestors. Repeatable")
      ->type_name("NAME=MM")
      ->check(validator_from(parse_joint_error));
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
  try {
    if (eq != std::string::npos && eq > 0)
      return {text.substr(0, eq), parse_positive(text.substr(eq + 1), "millimetres")};
  } catch (const UsageError&) {
  }
  throw UsageError("must be NAME=MM, a node's name and a positive number of millimetres" +
                   got(text));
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
