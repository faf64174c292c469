// Small helpers shared by the rotclean subcommands: printing loader / pipeline warnings the same
// way everywhere, and writing a text file atomically.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace rotclean::cli {

// "warning: <file>: <what>" on stderr, one line per warning.
void print_warnings(const std::filesystem::path& file, const std::vector<std::string>& warnings);

// Writes `text` to a temporary file beside `path`, then renames it over `path`, so a reader never
// sees a partial file. Throws OutputError naming the file when it cannot.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace rotclean::cli
