// Errors rotclean reports. Every message names the file and the problem; the command line maps
// InputError and OutputError to exit code 1 and UsageError to exit code 2.
#pragma once
#include <stdexcept>
#include <string>

namespace rotclean {

// The input file is malformed, or breaks a rule that cannot be repaired (or --strict is on).
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The output could not be written (read-only folder, full disk, output equals input, ...).
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The caller asked for something that makes no sense (bad flag value, unknown mode).
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace rotclean
