// CI must fail when any step fails (issue 12, part 6): tools/ci_selftest.sh runs the real
// .ci/run in throw-away trees broken at setup, configure, build and test, and in one that is
// not broken, and checks the README's test command is the one .ci/run runs.
#include <gtest/gtest.h>

#include "test_util.hpp"

namespace rotclean::test {
namespace {

TEST(CiSelftest, EveryFailingStepFailsTheRun) {
  const auto root = std::filesystem::path(ROTCLEAN_TESTDATA).parent_path();
  RunResult r = run({"/bin/bash", (root / "tools" / "ci_selftest.sh").string()});
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  // Each broken step was tried and turned the run red.
  for (const char* name : {"setup-fails", "configure-fails", "build-fails", "test-fails"})
    EXPECT_NE(r.out.find(std::string("ci_selftest: ") + name + ": exit "), std::string::npos)
        << name << "\n"
        << r.out;
  EXPECT_NE(r.out.find("all-pass: exit 0, stages run: setup robustness"), std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace rotclean::test
