// `batch --shard K/N` through a real job runner, as the README documents it: GNU parallel runs
// four shards at once over a tree of every testdata rig into ONE output folder, and the union of
// the shards is exactly one unsharded run: the same files, byte for byte, and the same report
// lines (timing fields aside). GNU parallel is a test dependency (tools/setup.sh installs it);
// without it this test fails, saying so, rather than skipping.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kShards = 4;

std::set<std::string> files_below(const fs::path& root) {
  std::set<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files.insert(e.path().lexically_relative(root).generic_string());
  return files;
}

std::vector<json> jsonl(const fs::path& file) {
  std::vector<json> lines;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) lines.push_back(json::parse(line));
  return lines;
}

// A report's file lines by relative path, without timing, outputs relative to `out_root`.
std::map<std::string, json> file_lines(const std::vector<json>& lines, const fs::path& out_root) {
  std::map<std::string, json> m;
  for (json l : lines) {
    if (l["type"] != "file") continue;
    l.erase("seconds");
    l["output"] =
        fs::path(l["output"].get<std::string>()).lexically_relative(out_root).generic_string();
    const std::string rel = l["relative"];
    EXPECT_TRUE(m.emplace(rel, l).second) << rel << " reported twice";
  }
  return m;
}

TEST(BatchParallel, FourShardsThroughGnuParallelEqualOneRun) {
  RunResult version;
  try {
    version = run({"parallel", "--version"});
  } catch (const std::exception&) {
    version.exit_code = -1;
  }
  ASSERT_EQ(version.exit_code, 0)
      << "GNU parallel is needed by this test and is not installed: run tools/setup.sh "
         "(Debian package 'parallel')";
  ASSERT_NE(version.out.find("GNU parallel"), std::string::npos)
      << "'parallel' is not GNU parallel (moreutils ships another one): " << version.out;

  TempDir t;
  fs::copy(testdata(""), t / "lib", fs::copy_options::recursive);
  const RunResult single = run_cli({"batch", (t / "lib").string(), "-o", (t / "one").string(), "-j",
                                    "1", "-q", "--report", (t / "one.jsonl").string()});
  ASSERT_EQ(single.exit_code, 0) << single.err;

  // As the README's recipe: one job per shard, every shard into the same folder.
  const RunResult par = run({"parallel",
                             "--will-cite",
                             "--jobs",
                             std::to_string(kShards),
                             "--halt",
                             "never",
                             cli_path().string(),
                             "batch",
                             (t / "lib").string(),
                             "-o",
                             (t / "out").string(),
                             "--shard",
                             "{}/" + std::to_string(kShards),
                             "-j",
                             "1",
                             "-q",
                             "--report",
                             (t / "shard-{}.jsonl").string(),
                             ":::",
                             "1",
                             "2",
                             "3",
                             "4"});
  ASSERT_EQ(par.exit_code, 0) << "parallel: " << par.err;

  // Files: the same set, the same bytes.
  const std::set<std::string> want = files_below(t / "one");
  ASSERT_GE(want.size(), 12u) << "every testdata rig is cleaned";
  EXPECT_EQ(files_below(t / "out"), want);
  for (const std::string& f : want)
    EXPECT_EQ(read_bytes(t / "out" / f), read_bytes(t / "one" / f)) << f;

  // Reports: the shards' file lines partition the single run's; their summaries add up to it.
  const std::vector<json> one = jsonl(t / "one.jsonl");
  ASSERT_FALSE(one.empty());
  const std::map<std::string, json> want_lines = file_lines(one, t / "one");
  std::map<std::string, json> got_lines;
  std::map<std::string, std::size_t> sums;
  std::set<std::string> shards_seen;
  for (int k = 1; k <= kShards; ++k) {
    const std::vector<json> lines = jsonl(t / ("shard-" + std::to_string(k) + ".jsonl"));
    ASSERT_FALSE(lines.empty()) << "shard " << k << " wrote no report";
    const json& summary = lines.back();
    ASSERT_EQ(summary["type"], "summary") << "shard " << k;
    EXPECT_GT(summary["files"].get<std::size_t>(), 0u) << "shard " << k << " got no file";
    shards_seen.insert(summary["shard"].get<std::string>());
    for (const char* key : {"files", "cleaned", "failed", "skipped", "keys_in", "keys_out",
                            "rotation_bytes_in", "rotation_bytes_out"})
      sums[key] += summary[key].get<std::size_t>();
    for (auto& [rel, line] : file_lines(lines, t / "out"))
      EXPECT_TRUE(got_lines.emplace(rel, line).second) << rel << " in two shards";
  }
  EXPECT_EQ(shards_seen.size(), std::size_t(kShards));
  ASSERT_EQ(got_lines.size(), want_lines.size());
  for (const auto& [rel, line] : want_lines) {
    ASSERT_TRUE(got_lines.count(rel)) << rel << " in no shard";
    EXPECT_EQ(got_lines[rel], line) << rel;
  }
  const json& summary = one.back();
  for (const auto& [key, sum] : sums) EXPECT_EQ(sum, summary[key].get<std::size_t>()) << key;
}

}  // namespace
}  // namespace rotclean::test
