// The `<output>.rotclean.json` sidecar that --skip-unchanged writes beside each output: what the
// output was made from (input content hash, options key, tool version), the output's own hash
// (so an edited or replaced output is cleaned again) and the clean's totals (so a skipped file
// still reports its numbers).
#pragma once
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "rotclean/clean.hpp"

namespace rotclean::batch_detail {

struct Sidecar {
  std::string version;
  std::string options;
  std::uint64_t input_hash = 0;
  std::uint64_t output_hash = 0;
  Totals totals;
};

std::filesystem::path sidecar_path(const std::filesystem::path& output);
// nullopt when missing or unreadable (which simply means "clean it").
std::optional<Sidecar> read_sidecar(const std::filesystem::path& output);
// Written atomically (temporary file, then rename). Throws OutputError.
void write_sidecar(const std::filesystem::path& output, const Sidecar& sidecar);
void remove_sidecar(const std::filesystem::path& output);

// Writes `text` to `file` atomically: a unique temporary file beside it, then rename. Throws
// OutputError; never leaves the temporary file behind.
void write_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace rotclean::batch_detail
