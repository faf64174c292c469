// The malformed-file suite: broken files derived from every testdata rig (malformed_cases.hpp).
// In process, every case goes through load -> clean -> write -> reload: a malformed file must be
// refused with an InputError naming the file (and the problem), never anything else; a random flip
// that leaves a valid file must clean and reload. Through the command line, a representative subset
// of every class: exit code 1, exactly one message on stderr naming the file and the problem, no
// output file (nor any other file left behind), no signal, and peak memory bounded by a small
// multiple of the file size. Repairable rule breaks: repaired with a warning, refused by --strict.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <sstream>

#include "fuzz/fuzz_one.hpp"
#include "malformed_cases.hpp"
#include "robust_proc.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool names_problem(const std::string& message, const std::vector<std::string>& keywords) {
  if (keywords.empty()) return true;
  const std::string m = lower(message);
  return std::any_of(keywords.begin(), keywords.end(),
                     [&](const std::string& k) { return m.find(lower(k)) != std::string::npos; });
}

std::vector<std::string> nonempty_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  return lines;
}

std::string rig_id(const fs::path& rig) { return rig_param_name(rig); }

const std::string kBadName = "bad";
std::string bad_file(const BadCase& c) { return kBadName + (c.gltf_text ? ".gltf" : ".glb"); }

// In-process: the refusal must be an InputError that names the file. Returns "" when the case
// behaved, else what went wrong.
std::string check_in_process(const BadCase& c, const fs::path& base_dir) {
  if (c.may_succeed) {
    // Same invariants as the fuzzer (load -> clean -> write -> strict reload).
    fuzz::Result r = fuzz::run_one(c.bytes.data(), c.bytes.size(), base_dir);
    return r.bug;
  }
  const std::string name = bad_file(c);
  try {
    Document doc = load_from_memory(c.bytes, name, base_dir);
    clean_document(doc, CleanOptions{});
  } catch (const InputError& e) {
    const std::string m = e.what();
    if (m.find(name) == std::string::npos) return "message does not name the file: " + m;
    if (!names_problem(m, c.keywords)) return "message does not name the problem: " + m;
    return "";
  } catch (const std::exception& e) {
    return std::string("not an InputError: ") + e.what();
  }
  return "accepted";
}

class MalformedSuite : public ::testing::TestWithParam<fs::path> {};

TEST_P(MalformedSuite, InProcessEveryCaseRefusedOrCleaned) {
  const fs::path rig = GetParam();
  const auto cases = malformed_cases(rig);
  std::map<std::string, int> per_class;
  for (const BadCase& c : cases) {
    ++per_class[c.cls];
    std::string problem = check_in_process(c, rig.parent_path());
    // ROTCLEAN_MALFORMED_DUMP=DIR saves every failing case there, e.g. for tests/regress/.
    if (const char* dump = std::getenv("ROTCLEAN_MALFORMED_DUMP"); dump && !problem.empty())
      write_bytes(
          fs::path(dump) / (rig.stem().string() + "-" + c.name + (c.gltf_text ? ".gltf" : ".glb")),
          c.bytes);
    EXPECT_EQ(problem, "") << rig.filename() << " case " << c.name << " (" << c.cls << ")";
  }
  std::ostringstream summary;
  for (const auto& [cls, n] : per_class) summary << " " << cls << "=" << n;
  std::cout << "[ malformed ] " << rig.filename().string() << ": " << cases.size()
            << " cases:" << summary.str() << "\n";
  RecordProperty("cases", static_cast<int>(cases.size()));
}

// A folder holding the bad file, plus links to the rig's external files for a .gltf case.
struct Workspace {
  TempDir dir;
  fs::path input;
  std::set<std::string> before;
  Workspace(const BadCase& c, const fs::path& rig) {
    ::chmod(dir.path.c_str(), 0777);
    input = dir / bad_file(c);
    write_bytes(input, c.bytes);
    if (c.gltf_text) {
      for (const auto& f : fs::directory_iterator(rig.parent_path()))
        if (f.path() != rig) fs::create_symlink(f.path(), dir / f.path().filename().string());
    }
    before = listing();
  }
  std::set<std::string> listing() const {
    std::set<std::string> names;
    for (const auto& f : fs::directory_iterator(dir.path))
      names.insert(f.path().filename().string());
    return names;
  }
};

// Through the command line: exit 1, one message naming the file and the problem, nothing written.
void expect_cli_refusal(const BadCase& c, const fs::path& rig,
                        const std::vector<std::string>& extra = {}) {
  Workspace ws(c, rig);
  std::vector<std::string> argv{cli_path().string(), "clean", ws.input.string(), "-o",
                                (ws.dir / "out.glb").string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  ChildResult r = run_child(argv);
  const std::string where = rig.filename().string() + " case " + c.name;
  EXPECT_EQ(r.signal, 0) << where << ": killed by signal " << r.signal << "\n" << r.err;
  EXPECT_EQ(r.exit_code, 1) << where << "\nstderr: " << r.err;
  auto lines = nonempty_lines(r.err);
  EXPECT_EQ(lines.size(), 1u) << where << ": want exactly one message, stderr:\n" << r.err;
  EXPECT_NE(r.err.find(bad_file(c)), std::string::npos) << where << ": no file name in: " << r.err;
  EXPECT_TRUE(names_problem(r.err, c.keywords)) << where << ": problem not named in: " << r.err;
  EXPECT_EQ(ws.listing(), ws.before) << where << ": files left behind";
  EXPECT_LE(r.max_rss_kb, rss_budget_kb(c.bytes.size()))
      << where << ": peak RSS " << r.max_rss_kb << " kB for a " << c.bytes.size() << " byte file";
}

// A flip may leave a valid file: exit 0 with an output that has no validator error the input did
// not have, or a clean refusal.
void expect_cli_survives(const BadCase& c, const fs::path& rig, bool validate_output) {
  Workspace ws(c, rig);
  const fs::path out = ws.dir / "out.glb";
  ChildResult r = run_child({cli_path().string(), "clean", ws.input.string(), "-o", out.string()});
  const std::string where = rig.filename().string() + " case " + c.name;
  ASSERT_EQ(r.signal, 0) << where << ": killed by signal " << r.signal << "\n" << r.err;
  ASSERT_TRUE(r.exit_code == 0 || r.exit_code == 1) << where << ": exit " << r.exit_code << "\n"
                                                    << r.err;
  EXPECT_LE(r.max_rss_kb, rss_budget_kb(c.bytes.size())) << where;
  if (r.exit_code == 1) {
    EXPECT_EQ(nonempty_lines(r.err).size(), 1u) << where << ": stderr:\n" << r.err;
    EXPECT_EQ(ws.listing(), ws.before) << where << ": files left behind";
    return;
  }
  ASSERT_TRUE(fs::exists(out)) << where;
  if (!validate_output) return;
  ValidatorResult in = validate(ws.input), got = validate(out);
  auto in_codes = nlohmann::json::parse(in.codes_json.empty() ? "{}" : in.codes_json);
  auto out_codes = nlohmann::json::parse(got.codes_json.empty() ? "{}" : got.codes_json);
  for (const auto& [code, n] : out_codes.items())
    EXPECT_TRUE(in_codes.contains(code)) << where << ": output has validator error " << code
                                         << " the input did not have: " << got.raw;
}

TEST_P(MalformedSuite, CliRepresentativeSubset) {
  const fs::path rig = GetParam();
  std::map<std::string, int> taken;
  int flips_validated = 0;
  for (const BadCase& c : malformed_cases(rig)) {
    // Two of every class per rig (every header lie and every index field: they are cheap and
    // each takes a different path through the loader).
    const int limit =
        (c.cls == "index" || c.cls == "header" || c.cls == "huge" || c.cls == "spec") ? 100 : 2;
    if (taken[c.cls + (c.gltf_text ? "-text" : "")]++ >= limit) continue;
    if (c.may_succeed) {
      expect_cli_survives(c, rig, flips_validated++ < 1);
    } else {
      expect_cli_refusal(c, rig);
    }
  }
}

class RepairSuite : public ::testing::TestWithParam<fs::path> {};

TEST_P(RepairSuite, RepairedWithWarningRefusedWhenStrict) {
  const fs::path rig = GetParam();
  const auto cases = repairable_cases(rig);
  if (cases.empty()) GTEST_SKIP() << "no float rotation track with 4 keys";
  // The reference: the untouched rig, cleaned.
  Document reference = load(rig);
  clean_document(reference, CleanOptions{});
  for (const BadCase& c : cases) {
    const std::string where = rig.filename().string() + " case " + c.name;
    // In process, repaired: load and clean succeed with a warning.
    Document doc = load_from_memory(c.bytes, "bad.glb", rig.parent_path());
    CleanReport report = clean_document(doc, CleanOptions{});
    EXPECT_FALSE(doc.warnings.empty() && report.warnings.empty()) << where << ": no warning";
    if (c.name == "byteStride-on-animation-views") {
      // Read honouring the stride: the same keys as the untouched rig.
      ASSERT_EQ(doc.animations.size(), reference.animations.size()) << where;
      for (std::size_t a = 0; a < doc.animations.size(); ++a) {
        ASSERT_EQ(doc.animations[a].rotations.size(), reference.animations[a].rotations.size());
        for (std::size_t k = 0; k < doc.animations[a].rotations.size(); ++k) {
          const auto& got = doc.animations[a].rotations[k].track;
          const auto& want = reference.animations[a].rotations[k].track;
          EXPECT_EQ(got.times, want.times) << where;
          ASSERT_EQ(got.values.size(), want.values.size()) << where;
          for (std::size_t i = 0; i < got.values.size(); ++i)
            EXPECT_TRUE(got.values[i] == want.values[i]) << where << " key " << i;
        }
      }
    }
    // In process, strict: refused by the loader or by clean.
    bool refused = false;
    try {
      LoadOptions lo;
      lo.strict = true;
      Document strict_doc = load_from_memory(c.bytes, "bad.glb", rig.parent_path(), lo);
      CleanOptions co;
      co.strict = true;
      clean_document(strict_doc, co);
    } catch (const InputError& e) {
      refused = true;
      EXPECT_NE(std::string(e.what()).find("bad.glb"), std::string::npos)
          << where << ": " << e.what();
    }
    EXPECT_TRUE(refused) << where << ": --strict accepted a repairable rule break";

    // Through the command line: exit 0, a warning naming the repair (not --quiet, which silences
    // warnings), a validator-clean output.
    Workspace ws(c, rig);
    const fs::path out = ws.dir / "out.glb";
    ChildResult r =
        run_child({cli_path().string(), "clean", ws.input.string(), "-o", out.string()});
    EXPECT_EQ(r.signal, 0) << where;
    EXPECT_EQ(r.exit_code, 0) << where << "\n" << r.err;
    EXPECT_NE(lower(r.err).find("warning"), std::string::npos) << where << ": stderr: " << r.err;
    EXPECT_TRUE(names_problem(r.err, c.keywords)) << where << ": repair not named in: " << r.err;
    if (fs::exists(out)) {
      ValidatorResult v = validate(out);
      EXPECT_EQ(v.errors, 0) << where << ": " << v.raw;
    }
    // --strict: exit 1, one message, nothing written.
    fs::remove(out);
    expect_cli_refusal(c, rig, {"--strict"});
  }
}

std::string param_name(const ::testing::TestParamInfo<fs::path>& info) {
  return rig_id(info.param);
}

INSTANTIATE_TEST_SUITE_P(Rigs, MalformedSuite, ::testing::ValuesIn(testdata_rigs()), param_name);
INSTANTIATE_TEST_SUITE_P(Rigs, RepairSuite, ::testing::ValuesIn(testdata_rigs()), param_name);

}  // namespace
}  // namespace rotclean::test
