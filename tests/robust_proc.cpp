#include "robust_proc.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <stdexcept>

#include "test_util.hpp"

namespace rotclean::test {

namespace {
std::string slurp(const std::string& path) {
  std::string s;
  int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return s;
  char buf[65536];
  for (ssize_t n; (n = ::read(fd, buf, sizeof buf)) > 0;)
    s.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return s;
}

// fork + exec: only async-signal-safe calls between them.
pid_t fork_exec(const std::vector<std::string>& argv, const char* out_path, const char* err_path,
                const ChildSetup& setup) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    int in = ::open("/dev/null", O_RDONLY);
    int out = ::open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    int err = ::open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (in < 0 || out < 0 || err < 0) ::_exit(126);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    if (setup.drop_root && ::geteuid() == 0) {
      if (::setgid(65534) != 0 || ::setuid(65534) != 0) ::_exit(126);
    }
    if (setup.file_size_limit >= 0) {
      ::signal(SIGXFSZ, SIG_IGN);  // stays ignored across exec: writes then fail with EFBIG
      rlimit lim{static_cast<rlim_t>(setup.file_size_limit),
                 static_cast<rlim_t>(setup.file_size_limit)};
      if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(126);
    }
    ::execv(args[0], args.data());
    ::_exit(127);
  }
  return pid;
}
}  // namespace

ChildResult run_child(const std::vector<std::string>& argv, const ChildSetup& setup) {
  TempDir tmp;
  // The child may run as nobody: let it write its output files.
  ::chmod(tmp.path.c_str(), 0777);
  std::string out_path = (tmp.path / "out").string(), err_path = (tmp.path / "err").string();
  pid_t pid = fork_exec(argv, out_path.c_str(), err_path.c_str(), setup);
  int status = 0;
  rusage usage{};
  while (::wait4(pid, &status, 0, &usage) < 0) {
  }
  ChildResult r;
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.max_rss_kb = usage.ru_maxrss;
  r.out = slurp(out_path);
  r.err = slurp(err_path);
  return r;
}

pid_t start_child(const std::vector<std::string>& argv) {
  return fork_exec(argv, "/dev/null", "/dev/null", ChildSetup{});
}

long rss_budget_kb(std::size_t file_bytes) {
#if defined(__SANITIZE_ADDRESS__)
  constexpr long fixed_kb = 512 * 1024;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  constexpr long fixed_kb = 512 * 1024;
#else
  constexpr long fixed_kb = 128 * 1024;
#endif
#else
  constexpr long fixed_kb = 128 * 1024;
#endif
  return fixed_kb + 8 * static_cast<long>(file_bytes / 1024);
}

}  // namespace rotclean::test
