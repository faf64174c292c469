#include "flag_checks.hpp"

#include <cmath>
#include <cstdlib>
#include <optional>

namespace rotclean::cli {
namespace {

// The whole text as a finite number, else nullopt (no trailing characters, no nan / inf).
std::optional<double> finite_number(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::string got(const std::string& text) {
  const std::size_t max = 24;
  return ", got '" + (text.size() <= max ? text : text.substr(0, max) + "...") + "'";
}

double parse_positive(const std::string& text, const std::string& unit) {
  const auto v = finite_number(text);
  if (!v || *v <= 0.0) throw UsageError("must be a positive number of " + unit + got(text));
  return *v;
}

double parse_non_negative(const std::string& text, const std::string& unit,
                          const std::string& zero_means) {
  const auto v = finite_number(text);
  if (!v || *v < 0.0)
    throw UsageError("must be 0 (" + zero_means + ") or a positive number of " + unit + got(text));
  return *v;
}

int parse_count(const std::string& text, const std::string& unit, const std::string& zero_means) {
  const bool digits = !text.empty() && text.size() <= 10 &&
                      text.find_first_not_of("0123456789") == std::string::npos;
  const double v = digits ? std::strtod(text.c_str(), nullptr) : -1.0;
  if (v < 0.0 || v > 1e9)
    throw UsageError("must be a whole number of " + unit + " (0: " + zero_means + ")" + got(text));
  return static_cast<int>(v);
}

std::vector<double> parse_positive_list(const std::string& text, const std::string& unit) {
  std::vector<double> values;
  std::size_t begin = 0;
  while (true) {
    const std::size_t comma = text.find(',', begin);
    const std::string item = text.substr(begin, comma - begin);
    const auto v = finite_number(item);
    if (!v || *v <= 0.0)
      throw UsageError("must be comma-separated positive numbers of " + unit + got(text));
    values.push_back(*v);
    if (comma == std::string::npos) return values;
    begin = comma + 1;
  }
}

CLI::Validator positive_number(const std::string& unit) {
  return validator_from([unit](const std::string& v) { parse_positive(v, unit); }, "POSITIVE");
}

CLI::Validator non_negative_number(const std::string& unit, const std::string& zero_means) {
  return validator_from(
      [unit, zero_means](const std::string& v) { parse_non_negative(v, unit, zero_means); },
      "NONNEGATIVE");
}

CLI::Validator count(const std::string& unit, const std::string& zero_means) {
  return validator_from(
      [unit, zero_means](const std::string& v) { parse_count(v, unit, zero_means); }, "COUNT");
}

}  // namespace rotclean::cli
