// Numeric flags that answer in words. Every parser here throws UsageError with a message that
// says what the flag wants and what it got ("must be a positive number of millimetres, got
// '-1'"); validator_from() turns such a parser into a CLI11 check, and CLI11 puts the flag's
// name in front ("--max-error-mm: must be ..."). One rule per kind of number, so no command
// spells its own range check (CLI11's own answers print the double range in 300 digits).
#pragma once
#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

#include "rotclean/error.hpp"

namespace rotclean::cli {

// ", got 'TEXT'", the received value cut to 24 characters (a pasted paragraph keeps the message
// on one short line).
std::string got(const std::string& text);

// A finite number > 0 ("a positive number of UNIT").
double parse_positive(const std::string& text, const std::string& unit);
// A finite number >= 0; `zero_means` says what 0 does ("0 (off) or a positive number of UNIT").
double parse_non_negative(const std::string& text, const std::string& unit,
                          const std::string& zero_means);
// A whole number from 0 to 1,000,000,000; `zero_means` as above ("a whole number of UNIT").
int parse_count(const std::string& text, const std::string& unit, const std::string& zero_means);
// Comma-separated positive numbers of UNIT, at least one ("0.1,0.5,1").
std::vector<double> parse_positive_list(const std::string& text, const std::string& unit);

// A CLI11 check that accepts what `parse` accepts and answers with its UsageError's message;
// `description` is what --help prints after the type (empty: nothing).
template <class Parse>
CLI::Validator validator_from(Parse parse, const std::string& description = "") {
  return CLI::Validator(
      [parse](std::string& value) -> std::string {
        try {
          parse(value);
        } catch (const UsageError& e) {
          return e.what();
        }
        return {};
      },
      description);
}

// The checks most flags need, built with validator_from.
CLI::Validator positive_number(const std::string& unit);
CLI::Validator non_negative_number(const std::string& unit, const std::string& zero_means);
CLI::Validator count(const std::string& unit, const std::string& zero_means);

}  // namespace rotclean::cli
