// Transaction (atomic_files.hpp): POSIX mkstemp, write, fsync, rename, and an fsync of the folder
// so that the renames themselves survive a crash.
#include "atomic_files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "rotclean/error.hpp"

namespace rotclean::detail {

namespace fs = std::filesystem;

Transaction::~Transaction() {
  if (done) return;
  std::error_code ec;
  for (const Entry& e : entries) fs::remove(e.temp, ec);
}

void Transaction::fail(const fs::path& p, const std::string& what, int err) {
  throw OutputError(out_name + ": cannot write " + p.string() + ": " + what +
                    (err ? std::string(" (") + std::strerror(err) + ")" : ""));
}

int Transaction::create_beside(const fs::path& final, const char* tag, fs::path& made) {
  const fs::path dir = final.parent_path().empty() ? fs::path(".") : final.parent_path();
  // Appended piece by piece: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string.
  std::string hidden = ".";
  hidden += final.filename().string();
  hidden += tag;
  hidden += "XXXXXX";
  std::string tmpl = (dir / hidden).string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) fail(final, "cannot create a file in " + dir.string(), errno);
  made = name.data();
  return fd;
}

void Transaction::add(const fs::path& final, std::span<const std::uint8_t> bytes) {
  const std::span<const std::uint8_t> one[1] = {bytes};
  add(final, one);
}

void Transaction::add(const fs::path& final,
                      std::span<const std::span<const std::uint8_t>> pieces) {
  fs::path temp;
  const int fd = create_beside(final, ".rotclean-", temp);
  entries.push_back({temp, final});
  ::fchmod(fd, 0644);
  for (std::span<const std::uint8_t> bytes : pieces) {
    const std::uint8_t* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, p, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int err = n < 0 ? errno : ENOSPC;
        ::close(fd);
        fail(final, "write failed", err);
      }
      p += n;
      left -= std::size_t(n);
    }
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail(final, "fsync failed", err);
  }
  if (::close(fd) != 0) fail(final, "close failed", errno);
}

void Transaction::commit() {
  fs::path aside;
  std::error_code ec;
  if (entries.size() > 1 && fs::exists(entries.back().final, ec)) {
    const fs::path& main = entries.back().final;
    ::close(create_beside(main, ".rotclean-old-", aside));
    if (::rename(main.c_str(), aside.c_str()) != 0) {
      const int err = errno;
      fs::remove(aside, ec);
      fail(main, "rename failed", err);
    }
  }
  for (const Entry& e : entries)
    if (::rename(e.temp.c_str(), e.final.c_str()) != 0) {
      const int err = errno;
      if (!aside.empty()) ::rename(aside.c_str(), entries.back().final.c_str());  // put it back
      fail(e.final, "rename failed", err);
    }
  done = true;
  if (!aside.empty()) fs::remove(aside, ec);
  const fs::path dir = entries.empty() || entries.back().final.parent_path().empty()
                           ? fs::path(".")
                           : entries.back().final.parent_path();
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace rotclean::detail
