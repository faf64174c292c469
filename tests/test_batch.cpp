// End-to-end tests of `rotclean batch`, through the command line, on a temporary tree of the
// bundled rigs plus a broken file and a file that is not glTF.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "gltf_canon.hpp"
#include "test_util.hpp"

extern char** environ;

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;

// testdata file -> where it goes in the input tree.
const std::vector<std::pair<std::string, std::string>> kRigs = {
    {"CesiumMan/CesiumMan.glb", "characters/CesiumMan.glb"},
    {"Fox/Fox.glb", "characters/Fox.glb"},
    {"RiggedSimple/RiggedSimple.glb", "characters/deep/er/RiggedSimple.glb"},
    {"RiggedFigure/RiggedFigure.glb", "RiggedFigure.glb"},
    {"InterpolationTest/InterpolationTest.glb", "props/InterpolationTest.glb"},
    {"AnimatedTriangle/AnimatedTriangle.gltf", "props/AnimatedTriangle.gltf"},
    {"BoxAnimated/BoxAnimated.gltf", "props/BoxAnimated.gltf"},
    {"SimpleSkin/SimpleSkin.gltf", "SimpleSkin.gltf"},
};
const std::string kBroken = "broken/Truncated.glb";
const std::string kNotGltf = "props/notes.txt";

// Files below `root`, as sorted relative generic paths.
std::set<std::string> tree(const fs::path& root) {
  std::set<std::string> files;
  if (!fs::exists(root)) return files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files.insert(e.path().lexically_relative(root).generic_string());
  return files;
}

// The input tree: the rigs, a truncated .glb (broken) and a text file (not glTF, ignored).
void make_library(const fs::path& root) {
  for (const auto& [from, to] : kRigs) {
    fs::create_directories((root / to).parent_path());
    fs::copy_file(testdata(from), root / to);
  }
  auto fox = read_bytes(testdata("Fox/Fox.glb"));
  fox.resize(200);
  fs::create_directories((root / kBroken).parent_path());
  write_bytes(root / kBroken, fox);
  std::ofstream(root / kNotGltf) << "not a glTF file\n";
}

std::vector<nlohmann::json> read_jsonl(const fs::path& file) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// Report lines of files (not the summary), by relative path.
std::map<std::string, nlohmann::json> by_relative(const std::vector<nlohmann::json>& lines) {
  std::map<std::string, nlohmann::json> m;
  for (const auto& l : lines)
    if (l["type"] == "file") m[l["relative"].get<std::string>()] = l;
  return m;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::string line;
  for (char c : text) {
    if (c == '\n') {
      lines.push_back(line);
      line.clear();
    } else {
      line += c;
    }
  }
  return lines;
}

TEST(Batch, MirrorsTreeValidatorCleanAndIsolatesTheBrokenFile) {
  TempDir t;
  make_library(t / "in");
  auto r = run_cli({"batch", (t / "in").string(), "-o", (t / "out").string(), "-j", "2", "--report",
                    (t / "report.jsonl").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  // The broken file is named with its message; it is one of two things that went wrong at most.
  EXPECT_NE(r.err.find("failed broken/Truncated.glb: "), std::string::npos) << r.err;

  std::set<std::string> outputs = tree(t / "out");
  for (const auto& [from, to] : kRigs) {
    ASSERT_TRUE(outputs.count(to)) << to << " missing; stderr: " << r.err;
    auto v = validate(t / "out" / to);
    EXPECT_EQ(v.errors, 0) << to << ": " << v.raw;
  }
  EXPECT_FALSE(outputs.count(kBroken)) << "no output for the broken file";
  EXPECT_FALSE(outputs.count(kNotGltf)) << "a file that is not glTF is not picked up";
  for (const auto& f : outputs) {
    // Only outputs and the .bin files of .gltf outputs: no temporary or stray files.
    auto ext = fs::path(f).extension();
    EXPECT_TRUE(ext == ".glb" || ext == ".gltf" || ext == ".bin") << f;
  }

  auto lines = read_jsonl(t / "report.jsonl");
  ASSERT_EQ(lines.size(), kRigs.size() + 2);  // every rig, the broken file, the summary
  auto files = by_relative(lines);
  ASSERT_TRUE(files.count(kBroken));
  EXPECT_EQ(files[kBroken]["status"], "failed");
  EXPECT_NE(files[kBroken]["error"].get<std::string>().find("Truncated.glb"), std::string::npos)
      << files[kBroken];
  for (const auto& [from, to] : kRigs) {
    const auto& l = files[to];
    EXPECT_EQ(l["status"], "cleaned") << l;
    EXPECT_TRUE(l["error"].is_null());
    EXPECT_EQ(l["output"], (t / "out" / to).generic_string());
    EXPECT_GT(l["keys_in"].get<std::size_t>(), 0u) << to;
    // The default compresses within the 0.1 mm budget, in fewer bytes (near-half-turn pairs,
    // as in BoxAnimated, may gain a midpoint key that keeps their direction).
    EXPECT_GT(l["keys_out"].get<std::size_t>(), 0u) << to;
    EXPECT_LE(l["rotation_bytes_out"].get<std::size_t>(), l["rotation_bytes_in"].get<std::size_t>())
        << to;
    EXPECT_LE(l["max_object_mm"].get<double>(), 0.1) << to;
    EXPECT_FALSE(l["errors_bounded"].get<bool>()) << to;  // compressed: measured, not bounded
    EXPECT_GE(l["seconds"].get<double>(), 0.0);
  }
  // Plan order: sorted by relative path.
  std::vector<std::string> order;
  for (const auto& l : lines)
    if (l["type"] == "file") order.push_back(l["relative"]);
  EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
  const auto& summary = lines.back();
  EXPECT_EQ(summary["type"], "summary");
  EXPECT_EQ(summary["files"], kRigs.size() + 1);
  EXPECT_EQ(summary["cleaned"], kRigs.size());
  EXPECT_EQ(summary["failed"], 1);
  EXPECT_EQ(summary["skipped"], 0);
  EXPECT_EQ(summary["interrupted"], false);
}

TEST(Batch, OutputsAreByteIdenticalWhateverJobsAndOrder) {
  TempDir t;
  make_library(t / "in");
  auto a = run_cli({"batch", (t / "in").string(), "-o", (t / "j1").string(), "-j", "1", "-q"});
  auto b = run_cli({"batch", (t / "in").string(), "-o", (t / "j2").string(), "-j", "2", "-q"});
  // The same files again, listed in reverse order and given one at a time.
  {
    std::ofstream list(t / "list.txt");
    for (auto it = kRigs.rbegin(); it != kRigs.rend(); ++it)
      list << (t / "in" / it->second).string() << "\n";
  }
  auto c = run_cli({"batch", "--files-from", (t / "list.txt").string(), "--base",
                    (t / "in").string(), "-o", (t / "rev").string(), "-j", "2", "-q"});
  EXPECT_EQ(a.exit_code, 1) << a.err;
  EXPECT_EQ(b.exit_code, 1) << b.err;
  EXPECT_EQ(c.exit_code, 0) << c.err;
  auto files = tree(t / "j1");
  ASSERT_GE(files.size(), kRigs.size());
  EXPECT_EQ(files, tree(t / "j2"));
  EXPECT_EQ(files, tree(t / "rev"));
  for (const auto& f : files) {
    auto bytes = read_bytes(t / "j1" / f);
    EXPECT_EQ(bytes, read_bytes(t / "j2" / f)) << f;
    EXPECT_EQ(bytes, read_bytes(t / "rev" / f)) << f;
  }
}

TEST(Batch, SkipUnchangedSkipsEverythingThenRecleansWhatChanged) {
  TempDir t;
  make_library(t / "in");
  auto batch = [&](const std::string& report, std::vector<std::string> extra = {}) {
    std::vector<std::string> args{
        "batch",    (t / "in").string(),  "-o", (t / "out").string(), "--skip-unchanged", "-q",
        "--report", (t / report).string()};
    args.insert(args.end(), extra.begin(), extra.end());
    auto r = run_cli(args);
    EXPECT_EQ(r.exit_code, 1) << r.err;  // the broken file fails every time
    return by_relative(read_jsonl(t / report));
  };
  auto first = batch("1.jsonl");
  for (const auto& [from, to] : kRigs) EXPECT_EQ(first[to]["status"], "cleaned") << to;
  for (const auto& [from, to] : kRigs)
    EXPECT_TRUE(fs::exists(t / "out" / (to + ".rotclean.json"))) << to;

  auto second = batch("2.jsonl");
  for (const auto& [from, to] : kRigs) {
    EXPECT_EQ(second[to]["status"], "skipped") << to;
    // A skipped file still reports the numbers of the clean that made its output.
    EXPECT_EQ(second[to]["keys_out"], first[to]["keys_out"]) << to;
  }
  EXPECT_EQ(second[kBroken]["status"], "failed");

  // Change one input's bytes, one output, and delete another output.
  fs::copy_file(testdata("RiggedFigure/RiggedFigure.glb"),
                t / "in" / "characters/deep/er/RiggedSimple.glb",
                fs::copy_options::overwrite_existing);
  write_bytes(t / "out" / "characters/Fox.glb", {'x'});
  fs::remove(t / "out" / "props/InterpolationTest.glb");
  auto third = batch("3.jsonl");
  std::set<std::string> recleaned{"characters/deep/er/RiggedSimple.glb", "characters/Fox.glb",
                                  "props/InterpolationTest.glb"};
  for (const auto& [from, to] : kRigs)
    EXPECT_EQ(third[to]["status"], recleaned.count(to) ? "cleaned" : "skipped") << to;
  // The re-cleaned file is the clean of its new content.
  auto single = run_cli({"clean", (t / "in" / "characters/deep/er/RiggedSimple.glb").string(), "-o",
                         (t / "single.glb").string(), "-q"});
  ASSERT_EQ(single.exit_code, 0) << single.err;
  EXPECT_EQ(read_bytes(t / "out" / "characters/deep/er/RiggedSimple.glb"),
            read_bytes(t / "single.glb"));
  EXPECT_EQ(validate(t / "out" / "characters/Fox.glb").errors, 0);

  // Other options: every file is cleaned again.
  auto fourth = batch("4.jsonl", {"--rate", "30"});
  for (const auto& [from, to] : kRigs) EXPECT_EQ(fourth[to]["status"], "cleaned") << to;
}

TEST(Batch, ShardsPartitionTheListExactly) {
  TempDir t;
  make_library(t / "in");
  // More files, so that three shards all have some.
  fs::create_directories(t / "in" / "copies");
  for (int i = 0; i < 12; ++i)
    fs::copy_file(testdata("RiggedSimple/RiggedSimple.glb"),
                  t / "in" / ("copies/c" + std::to_string(i) + ".glb"), fs::copy_options::none);
  auto list = [&](const fs::path& root, const std::string& shard) {
    auto r =
        run_cli({"batch", root.string(), "-o", (t / "out").string(), "--list", "--shard", shard});
    EXPECT_EQ(r.exit_code, 0) << r.err;
    std::set<std::string> rel;
    for (const auto& line : lines_of(r.out))
      rel.insert(fs::path(line).lexically_relative(root).generic_string());
    return rel;
  };
  const auto all = list(t / "in", "1/1");
  EXPECT_EQ(all.size(), kRigs.size() + 1 + 12);
  std::set<std::string> seen;
  std::size_t total = 0;
  for (int k = 1; k <= 3; ++k) {
    auto shard = list(t / "in", std::to_string(k) + "/3");
    EXPECT_FALSE(shard.empty()) << k;
    total += shard.size();
    seen.insert(shard.begin(), shard.end());
    // The shard depends on the relative path only: the same library elsewhere splits the same.
    if (k == 2) {
      fs::create_directories(t / "elsewhere");
      fs::copy(t / "in", t / "elsewhere" / "lib", fs::copy_options::recursive);
      EXPECT_EQ(list(t / "elsewhere" / "lib", "2/3"), shard);
    }
  }
  EXPECT_EQ(total, all.size()) << "no file in two shards";
  EXPECT_EQ(seen, all) << "none in none";

  // A real run of one shard cleans exactly its list.
  auto shard3 = list(t / "in", "3/3");
  auto r = run_cli({"batch", (t / "in").string(), "-o", (t / "out").string(), "--shard", "3/3",
                    "-q", "--report", (t / "s3.jsonl").string()});
  std::set<std::string> reported;
  for (const auto& [rel, line] : by_relative(read_jsonl(t / "s3.jsonl"))) reported.insert(rel);
  EXPECT_EQ(reported, shard3);
  EXPECT_EQ(read_jsonl(t / "s3.jsonl").back()["shard"], "3/3");
}

// `--format glb|gltf` converts every container (a textured rig as .glb, as .gltf with data: URIs,
// as .gltf with external files; AnimatedCube's own external textures) keeping every image's bytes
// and every non-rotation accessor's data, validator-clean.
TEST(Batch, FormatConvertsEveryContainerKeepingImagesAndData) {
  TempDir t;
  std::map<std::string, fs::path> sources;  // input relative path (no extension) -> source rig
  for (Form form : kForms) {
    const fs::path in =
        write_in_form(testdata("CesiumMan/CesiumMan.glb"), form, t / "in" / to_string(form));
    sources[in.parent_path().filename().string() + "/CesiumMan"] =
        testdata("CesiumMan/CesiumMan.glb");
  }
  fs::create_directories(t / "in" / "cube");
  for (const char* f : {"AnimatedCube.gltf", "AnimatedCube.bin", "AnimatedCube_BaseColor.png",
                        "AnimatedCube_MetallicRoughness.png"})
    fs::copy_file(testdata(std::string("AnimatedCube/") + f), t / "in" / "cube" / f);
  sources["cube/AnimatedCube"] = testdata("AnimatedCube/AnimatedCube.gltf");
  for (const std::string format : {"glb", "gltf"}) {
    SCOPED_TRACE(format);
    const fs::path out = t / ("out-" + format);
    auto r = run_cli({"batch", (t / "in").string(), "-o", out.string(), "--format", format, "-q"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const auto& [rel, rig] : sources) {
      const fs::path file = out / (rel + "." + format);
      ASSERT_TRUE(fs::exists(file)) << file;
      EXPECT_EQ(
          first_difference(canonical(load_independent(rig)), canonical(load_independent(file))), "")
          << file;
      const auto v = validate(file);
      EXPECT_EQ(v.errors, 0) << file << ": " << v.raw;
    }
  }
}

// A lossless batch reports, per file, whether its errors are the proven bound, as `clean
// --report` of that file says, and its progress line says "at most" for those.
TEST(Batch, LosslessFilesSayTheirErrorsAreBounds) {
  TempDir t;
  make_library(t / "in");
  auto r = run_cli({"batch", (t / "in").string(), "-o", (t / "out").string(), "--no-reduce",
                    "--quantize", "float", "--progress", "lines", "--report",
                    (t / "report.jsonl").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;  // the broken file
  auto files = by_relative(read_jsonl(t / "report.jsonl"));
  int bounded = 0;
  for (const auto& [from, to] : kRigs) {
    const auto& l = files[to];
    ASSERT_EQ(l["status"], "cleaned") << l;
    const fs::path report = t / "one.json";
    ASSERT_EQ(run_cli({"clean", testdata(from).string(), "-o", (t / "one.glb").string(),
                       "--no-reduce", "--quantize", "float", "--report", report.string(), "-q"})
                  .exit_code,
              0);
    std::ifstream in(report);
    const auto one = nlohmann::json::parse(in);
    EXPECT_EQ(l["errors_bounded"], one["totals"]["errors_bounded"]) << to;
    EXPECT_EQ(l["max_object_mm"], one["totals"]["max_object_mm"]) << to;
    const bool says = r.err.find("cleaned  " + to) != std::string::npos &&
                      r.err.find("at most", r.err.find("cleaned  " + to)) <
                          r.err.find('\n', r.err.find("cleaned  " + to));
    EXPECT_EQ(says, l["errors_bounded"].get<bool>()) << to << "\n" << r.err;
    bounded += l["errors_bounded"].get<bool>();
  }
  EXPECT_GE(bounded, 5);  // BoxAnimated's half turn, for one, is measured
}

TEST(Batch, UsageErrorsExitTwo) {
  TempDir t;
  make_library(t / "in");
  const std::string in = (t / "in").string(), out = (t / "out").string();
  EXPECT_EQ(run_cli({"batch", in}).exit_code, 2);         // no -o
  EXPECT_EQ(run_cli({"batch", "-o", out}).exit_code, 2);  // no inputs
  EXPECT_EQ(run_cli({"batch", in, "-o", out, "--shard", "0/3"}).exit_code, 2);
  EXPECT_EQ(run_cli({"batch", in, "-o", out, "--shard", "4/3"}).exit_code, 2);
  EXPECT_EQ(run_cli({"batch", in, "-o", out, "--shard", "x"}).exit_code, 2);
  EXPECT_EQ(run_cli({"batch", in, "-o", out, "--rate", "-1"}).exit_code, 2);
  EXPECT_EQ(run_cli({"batch", (t / "nope").string(), "-o", out}).exit_code, 2);
  EXPECT_EQ(run_cli({"batch", in, "-o", in}).exit_code, 2);
  EXPECT_FALSE(fs::exists(t / "out"));
}

// Starts the CLI with stderr on a pipe; returns the pid and the pipe's read end.
pid_t spawn_cli(const std::vector<std::string>& args, int& err_fd) {
  int fds[2];
  if (::pipe(fds) != 0) return -1;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  std::vector<std::string> argv{cli_path().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargs;
  for (auto& a : argv) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawn(&pid, cargs[0], &actions, nullptr, cargs.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  ::close(fds[1]);
  err_fd = fds[0];
  return pid;
}

TEST(Batch, InterruptLeavesNoPartialFile) {
  TempDir t;
  // A library large enough to still be running when the signal arrives: hard links to a few
  // .glb rigs, so it costs no disk.
  const std::vector<std::string> rigs = {"CesiumMan/CesiumMan.glb", "Fox/Fox.glb",
                                         "RiggedFigure/RiggedFigure.glb"};
  std::map<std::string, std::string> rig_of;  // relative output path -> rig
  for (int i = 0; i < 400; ++i) {
    const auto& rig = rigs[i % rigs.size()];
    std::string rel = "d";  // appended: GCC 12 warns falsely on "d" + std::string
    rel += std::to_string(i % 7);
    rel += "/f";
    rel += std::to_string(i);
    rel += ".glb";
    fs::create_directories((t / "in" / rel).parent_path());
    std::error_code ec;
    fs::create_hard_link(testdata(rig), t / "in" / rel, ec);
    if (ec) fs::copy_file(testdata(rig), t / "in" / rel);
    rig_of[rel] = rig;
  }
  // What each rig's output must be, byte for byte.
  std::map<std::string, std::vector<std::uint8_t>> expected;
  for (const auto& rig : rigs) {
    auto out = t / ("ref-" + fs::path(rig).filename().string());
    ASSERT_EQ(run_cli({"clean", testdata(rig).string(), "-o", out.string(), "-q"}).exit_code, 0);
    expected[rig] = read_bytes(out);
  }

  int err_fd = -1;
  pid_t pid = spawn_cli({"batch", (t / "in").string(), "-o", (t / "out").string(), "-j", "2",
                         "--progress", "lines", "--report", (t / "r.jsonl").string()},
                        err_fd);
  ASSERT_GT(pid, 0);
  // Wait for the first progress line, then interrupt.
  std::string err;
  char c;
  while (err.find('\n') == std::string::npos && ::read(err_fd, &c, 1) == 1) err += c;
  ::kill(pid, SIGINT);
  char buf[4096];
  for (ssize_t n; (n = ::read(err_fd, buf, sizeof buf)) > 0;) err.append(buf, n);
  ::close(err_fd);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), 130) << err;
  EXPECT_NE(err.find("interrupted"), std::string::npos) << err;

  // Every file present is a complete output, identical to a clean of its rig: nothing partial,
  // no temporary files.
  auto outputs = tree(t / "out");
  EXPECT_FALSE(outputs.empty());
  EXPECT_LT(outputs.size(), rig_of.size()) << "the run stopped early";
  for (const auto& f : outputs) {
    ASSERT_TRUE(rig_of.count(f)) << "stray file " << f;
    EXPECT_EQ(read_bytes(t / "out" / f), expected[rig_of[f]]) << f;
  }
  // The report says what was done and what was not.
  auto lines = read_jsonl(t / "r.jsonl");
  ASSERT_EQ(lines.size(), rig_of.size() + 1);
  const auto& summary = lines.back();
  EXPECT_EQ(summary["interrupted"], true);
  EXPECT_EQ(summary["cleaned"].get<std::size_t>(), outputs.size());
  EXPECT_EQ(summary["not_run"].get<std::size_t>(), rig_of.size() - outputs.size());
}

}  // namespace
}  // namespace rotclean::test
