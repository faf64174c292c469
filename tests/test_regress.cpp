// Replays every input in tests/regress/ (crashes the fuzzer found, kept once fixed) through the
// fuzzer's own harness (fuzz/fuzz_one.hpp: load -> clean -> write -> strict reload) and through
// the command line: no invariant broken, no signal, exit 0 or 1 with a single message.
#include <gtest/gtest.h>

#include <algorithm>

#include "fuzz/fuzz_one.hpp"
#include "robust_proc.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;

fs::path regress_dir() { return fs::path(ROTCLEAN_TESTDATA).parent_path() / "tests" / "regress"; }

std::vector<fs::path> regress_files() {
  std::vector<fs::path> files;
  for (const auto& f : fs::directory_iterator(regress_dir()))
    if (f.is_regular_file() && f.path().extension() != ".md") files.push_back(f.path());
  std::sort(files.begin(), files.end());
  return files;
}

TEST(Regress, EveryFuzzerFindingStaysFixed) {
  const auto files = regress_files();
  ASSERT_FALSE(files.empty()) << "tests/regress/ holds no inputs";
  // The same base folder tools/fuzz.sh gives the fuzzer.
  const fs::path base = testdata("AnimatedCube");
  for (const fs::path& file : files) {
    const std::vector<std::uint8_t> bytes = read_bytes(file);
    fuzz::Result r = fuzz::run_one(bytes.data(), bytes.size(), base);
    EXPECT_EQ(r.bug, "") << file.filename();

    TempDir dir;
    const bool glb = fuzz::looks_like_glb(bytes.data(), bytes.size());
    const fs::path in = dir / (std::string("input") + (glb ? ".glb" : ".gltf"));
    write_bytes(in, bytes);
    ChildResult c = run_child(
        {cli_path().string(), "clean", in.string(), "-o", (dir / "out.glb").string(), "--quiet"});
    EXPECT_EQ(c.signal, 0) << file.filename() << ": " << c.err;
    EXPECT_TRUE(c.exit_code == 0 || c.exit_code == 1)
        << file.filename() << ": exit " << c.exit_code << "\n"
        << c.err;
    if (c.exit_code == 1) {
      EXPECT_EQ(std::count(c.err.begin(), c.err.end(), '\n'), 1)
          << file.filename() << ": " << c.err;
      EXPECT_FALSE(fs::exists(dir / "out.glb")) << file.filename();
    }
    EXPECT_EQ(r.refused, c.exit_code == 1)
        << file.filename() << ": library and CLI disagree: " << r.refusal << " / " << c.err;
  }
  RecordProperty("files", static_cast<int>(files.size()));
}

}  // namespace
}  // namespace rotclean::test
