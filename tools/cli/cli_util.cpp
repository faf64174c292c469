#include "cli_util.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <system_error>

#include "rotclean/error.hpp"

namespace rotclean::cli {
namespace fs = std::filesystem;

void print_warnings(const fs::path& file, const std::vector<std::string>& warnings) {
  for (const std::string& w : warnings)
    std::cerr << "warning: " << file.string() << ": " << w << "\n";
}

void write_text_atomically(const fs::path& path, const std::string& text) {
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::string hidden = ".";  // appended: GCC 12 warns falsely on "." + std::string
  hidden += path.filename().string();
  hidden += ".tmp-";
  hidden += std::to_string(::getpid());
  const fs::path tmp = dir / hidden;
  auto fail = [&](const std::string& why) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw OutputError("cannot write " + path.string() + ": " + why);
  };
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail(std::strerror(errno));
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int err = errno;
  if (std::fclose(f) != 0 || !wrote) fail(std::strerror(wrote ? errno : err));
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) fail(ec.message());
}

}  // namespace rotclean::cli
