// Child processes for the robustness tests, with what test_util's run() cannot give: the peak
// resident memory (wait4's rusage), the terminating signal, resource limits set in the child
// (RLIMIT_FSIZE for a "full disk") and dropping root (so a read-only folder is read-only), and
// starting a child without waiting for it (to SIGKILL it mid-write).
#pragma once
#include <sys/types.h>

#include <string>
#include <vector>

namespace rotclean::test {

struct ChildSetup {
  long file_size_limit = -1;  // RLIMIT_FSIZE in bytes (SIGXFSZ ignored, so writes fail EFBIG)
  bool drop_root = false;     // when running as root, become nobody (65534) before exec
};

struct ChildResult {
  int exit_code = -1;  // -1 when killed by a signal
  int signal = 0;      // the signal that killed it, 0 if it exited
  long max_rss_kb = 0;
  std::string out, err;
};

// Runs argv (argv[0] a path) to completion, stdout and stderr captured through files.
ChildResult run_child(const std::vector<std::string>& argv, const ChildSetup& setup = {});

// Starts argv with stdout / stderr sent to /dev/null; the caller waits or kills it.
pid_t start_child(const std::vector<std::string>& argv);

// Peak RSS the CLI may use for an input of `file_bytes`: a fixed allowance for the process plus
// a small multiple of the file size (the CLI alone peaks near 68 MB on an empty file). Sanitizer builds carry shadow memory and quarantine, so
// they get a larger fixed allowance.
long rss_budget_kb(std::size_t file_bytes);

}  // namespace rotclean::test
