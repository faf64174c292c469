// Inputs that cost stack or memory out of proportion to their size (docs/robustness.md,
// "Resource limits"): JSON nested 100,000 deep, 10 million empty nodes, a sparse accessor of
// count 2^31 with no data, thousands of channels sharing one big output, a 100,000-node chain
// and cycle, a huge name. Each is refused before it is built, with a message that names the
// limit (or, for chains, read in linear time) -- in process and through every command, where the
// child's peak memory must stay within the malformed suite's budget. Inputs are generated here
// (nothing multi-megabyte is committed).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <functional>

#include "gltf_builder.hpp"
#include "robust_gltf.hpp"
#include "robust_proc.hpp"
#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/skeleton.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

using namespace rotclean::test;
using nlohmann::json;
namespace fs = std::filesystem;

const std::vector<float> kTimes = {0.0f, 0.5f, 1.0f, 1.25f};

Built good(int nodes = 3) {
  Rig rig = chain(nodes);
  ChannelSpec r;
  r.node = 1;
  r.times = kTimes;
  r.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90), rot_xyzw({1, 1, 0}, 170),
                   rot_xyzw({0, 1, 0}, -45)});
  rig.animations = {{"anim", {r}}};
  return build(rig);
}

// `b` with `member` (JSON text) added at the top level, as .glb or as .gltf (data: URI).
Bytes with_member(const Built& b, const std::string& member, bool glb) {
  json j = b.json;
  if (!glb) {
    TempDir dir;
    const Bytes text = read_bytes(save(b, dir / "x.gltf", true));
    j = json::parse(text.begin(), text.end());
  }
  std::string text = j.dump();
  text.pop_back();  // the closing brace
  text += "," + member + "}";
  if (!glb) return {text.begin(), text.end()};
  return pack_glb_text(text, b.bin);
}

std::string nested_arrays(std::size_t depth) {
  return std::string(depth, '[') + std::string(depth, ']');
}

std::string refusal(const Bytes& bytes, const std::string& name) {
  try {
    Document doc = load_from_memory(bytes, name, ".");
    clean_document(doc, CleanOptions{});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

void expect_refused(const Bytes& bytes, const std::string& name, const std::string& what) {
  const std::string m = refusal(bytes, name);
  ASSERT_FALSE(m.empty()) << name << " was accepted; expected: " << what;
  EXPECT_EQ(m.rfind(name + ": ", 0), 0u) << m;
  EXPECT_NE(m.find(what), std::string::npos) << m << "\nexpected: " << what;
  EXPECT_LT(m.size(), 600u) << "an overlong message";
}

TEST(Limits, DeepNestingIsRefusedBeforeParsingInEveryForm) {
  const Built b = good();
  for (bool glb : {true, false}) {
    const std::string name = glb ? "deep.glb" : "deep.gltf";
    expect_refused(with_member(b, "\"extras\":" + nested_arrays(100000), glb), name,
                   "JSON nested deeper than rotclean's nesting limit of 512 levels");
    std::string objects;
    for (int i = 0; i < 100000; ++i) objects += "{\"a\":";
    objects += "0" + std::string(100000, '}');
    expect_refused(with_member(b, "\"extras\":" + objects, glb), name, "nesting limit of 512");
    // One level past the limit (the top-level object is level 1).
    expect_refused(with_member(b, "\"extras\":" + nested_arrays(512), glb), name,
                   "nesting limit of 512");
  }
}

TEST(Limits, NestingWithinTheLimitIsReadAndItsExtrasKept) {
  const Built b = good();
  // 511 levels of extras under the top-level object: exactly the limit; and brackets, quotes
  // and backslashes inside strings, which are not nesting.
  const std::string inside = "\"" + std::string(100000, '[') + "\\\"\\\\" + "{{{\"";
  const std::string extras = "\"extras\":[" + inside + "," + nested_arrays(510) + "]";
  for (bool glb : {true, false}) {
    const Bytes bytes = with_member(b, extras, glb);
    Document doc = load_from_memory(bytes, glb ? "ok.glb" : "ok.gltf", ".");
    clean_document(doc, CleanOptions{});
    const Bytes out = write_glb_to_memory(doc);
    std::uint32_t len = 0;
    std::memcpy(&len, out.data() + 12, 4);
    const json written = json::parse(out.begin() + 20, out.begin() + 20 + len);
    const json want = json::parse("{" + extras + "}")["extras"];
    EXPECT_EQ(written["extras"], want) << "the extras are not kept";
  }
}

TEST(Limits, HugeArraysOfTinyObjectsAreRefusedBeforeTheyAreBuilt) {
  const Built b = good();
  auto many = [](std::size_t n) {
    std::string s = "[{}";
    s.reserve(3 * n);
    for (std::size_t i = 1; i < n; ++i) s += ",{}";
    return s + "]";
  };
  // 10 million empty objects (30 MB): refused by the byte scan, before the JSON is parsed.
  expect_refused(with_member(b, "\"materials\":" + many(10000000), true), "many.glb",
                 "values, which would take more memory than rotclean's limit of 916 MiB");
  // 1 million empty nodes (3 MB): tinygltf and rotclean would spend ~800 MB on them.
  json j = b.json;
  for (int i = 0; i < 1000000; ++i) j["nodes"].push_back(json::object());
  expect_refused(pack_glb_text(j.dump(), b.bin), "nodes.glb",
                 "its 1000003 nodes and the rest of its JSON would take about");
  // 1 million primitives in one mesh (17 MB): ~870 MB in tinygltf; the nested array is costed.
  j = b.json;
  j["meshes"] = json::array({{{"primitives", json::array()}}});
  for (int i = 0; i < 1000000; ++i)
    j["meshes"][0]["primitives"].push_back({{"attributes", json::object()}});
  expect_refused(pack_glb_text(j.dump(), b.bin), "prims.glb",
                 "its 1 meshes (with 1000000 primitives) and the rest of its JSON");
  // 100,000 nodes in a 1 MB file are within the limit.
  j = b.json;
  for (int i = 0; i < 100000; ++i) j["nodes"].push_back(json::object());
  EXPECT_NO_THROW(load_from_memory(pack_glb_text(j.dump(), b.bin), "fine.glb", "."));
}

// A translation channel on node 2 whose input and output are sparse accessors with no bufferView
// (all zero but one element: legal) of `count` elements.
Built sparse_only(std::size_t count) {
  Built b = good();
  json& acc = b.json["accessors"];
  const int in_view = acc[0]["bufferView"];
  const int out_view = acc[1]["bufferView"];
  auto sparse = [&](const char* type, int values_view) {
    return json{{"componentType", 5126},
                {"count", count},
                {"type", type},
                {"sparse",
                 {{"count", 1},
                  {"indices", {{"bufferView", in_view}, {"componentType", 5125}}},
                  {"values", {{"bufferView", values_view}}}}}};
  };
  acc.push_back(sparse("SCALAR", in_view));
  acc.push_back(sparse("VEC3", out_view));
  const std::size_t n = acc.size();
  b.json["animations"][0]["samplers"].push_back({{"input", n - 2}, {"output", n - 1}});
  b.json["animations"][0]["channels"].push_back(
      {{"sampler", 1}, {"target", {{"node", 2}, {"path", "translation"}}}});
  return b;
}

TEST(Limits, SparseAccessorsWithAHugeCountAreRefusedBeforeDecoding) {
  expect_refused(to_glb(sparse_only(2147483647)), "sparse.glb",
                 "animation 0 channel 1: its input accessor 2 (count 2147483647) with the channels "
                 "before it decodes to more than rotclean's limit of 512 MiB");
  EXPECT_NO_THROW(load_from_memory(to_glb(sparse_only(1000)), "small.glb", "."))
      << "a sparse accessor of a sane count is read";
}

// `channels` rotation channels on as many nodes, all playing one sampler of `keys` keys.
Built shared_output(int channels, std::size_t keys) {
  Rig rig = chain(channels + 1);
  ChannelSpec r;
  r.node = 1;
  for (std::size_t k = 0; k < keys; ++k) {
    r.times.push_back(float(k) / 30.0f);
    const auto q = rot_xyzw({0, 0, 1}, float(k % 90));
    r.values.insert(r.values.end(), q.begin(), q.end());
  }
  rig.animations = {{"anim", {r}}};
  Built b = build(rig);
  for (int c = 1; c < channels; ++c)
    b.json["animations"][0]["channels"].push_back(
        {{"sampler", 0}, {"target", {{"node", c + 1}, {"path", "rotation"}}}});
  return b;
}

TEST(Limits, ChannelsSharingOneBigOutputAreBounded) {
  // 2 MB of keys played by 3000 channels would decode to 6 GB.
  expect_refused(to_glb(shared_output(3000, 100000)), "shared.glb",
                 "with the channels before it decodes to more than rotclean's limit of 512 MiB");
  // Sharing within the limit loads (20 channels, 40 MB decoded).
  Document doc = load_from_memory(to_glb(shared_output(20, 100000)), "ok.glb", ".");
  ASSERT_EQ(doc.animations.size(), 1u);
  EXPECT_EQ(doc.animations[0].rotations.size(), 20u);
}

TEST(Limits, LongChainsAndCyclesCostLinearTime) {
  // A 100,000-node chain: loaded, and ordered parents first, without recursion.
  constexpr int kNodes = 100000;
  Built b = good(3);
  json& nodes = b.json["nodes"];
  nodes[2]["children"] = {3};
  for (int i = 3; i < kNodes; ++i) nodes.push_back({{"children", {i + 1}}});
  nodes.push_back(json::object());
  Document doc = load_from_memory(to_glb(b), "chain.glb", ".");
  ASSERT_EQ(doc.nodes.size(), std::size_t(kNodes + 1));
  const Skeleton sk = make_skeleton(doc);
  std::vector<int> position(sk.order.size());
  for (std::size_t k = 0; k < sk.order.size(); ++k) position[std::size_t(sk.order[k])] = int(k);
  for (int i = 1; i <= kNodes; ++i) ASSERT_LT(position[sk.parent[i]], position[i]) << i;
  // A cycle through 100,000 nodes hanging off nothing: refused.
  nodes[kNodes]["children"] = {3};
  nodes[2].erase("children");
  expect_refused(to_glb(b), "cycle.glb", "the node hierarchy has a cycle");
}

TEST(Limits, HugeNamesStayOutOfMessages) {
  Built b = good();
  b.json["animations"][0]["name"] = std::string(1 << 20, 'n');
  b.json["animations"][0]["samplers"][0]["interpolation"] = "BEZIER";
  expect_refused(to_glb(b), "name.glb", "...' sampler 0: unknown interpolation 'BEZIER'");
}

// ---- through the command line ----

struct CliCase {
  std::string file;
  std::size_t size = 0;
  std::string what;
};

// Runs `make` in a child process and waits for it: the big inputs a test writes must never
// live in this process, whose size a CLI child forked from it counts in its own peak RSS (exec
// keeps the high-water mark; under ASan freed memory also stays in quarantine).
void in_child(const std::function<void()>& make) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    make();
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the input was not written";
}

// Writes case `k` (of kCliCases) into `dir`, from a child process (see in_child).
constexpr int kCliCases = 4;
CliCase write_cli_case(int k, const fs::path& dir) {
  static const char* const kFiles[] = {"deep.glb", "deep.gltf", "objects.glb", "sparse.glb"};
  CliCase c{kFiles[k], 0, k < 2 ? "nesting limit of 512" : "rotclean's limit"};
  in_child([&] {
    const Built b = good();
    Bytes bytes;
    if (k < 2) {
      bytes = with_member(b, "\"extras\":" + nested_arrays(100000), k == 0);
    } else if (k == 2) {
      std::string many = "[{}";
      for (int i = 1; i < 10000000; ++i) many += ",{}";
      bytes = with_member(b, "\"extensions\":{\"x\":" + many + "]}", true);
    } else {
      bytes = to_glb(sparse_only(2147483647));
    }
    write_bytes(dir / c.file, bytes);
  });
  c.size = fs::file_size(dir / c.file);
  return c;
}

void expect_clean_refusal(const ChildResult& r, const CliCase& c, const std::string& command,
                          const fs::path& dir, std::size_t files_before) {
  const std::string where = command + " " + c.file;
  EXPECT_EQ(r.signal, 0) << where << ": killed by signal " << r.signal;
  EXPECT_EQ(r.exit_code, 1) << where << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << where << ": " << r.err;
  EXPECT_NE(r.err.find(c.file), std::string::npos) << where << ": " << r.err;
  EXPECT_NE(r.err.find(c.what), std::string::npos) << where << ": " << r.err;
  EXPECT_EQ(std::size_t(std::distance(fs::directory_iterator(dir), {})), files_before)
      << where << ": something was written";
  EXPECT_LE(r.max_rss_kb, rss_budget_kb(c.size))
      << where << ": peak RSS " << r.max_rss_kb << " kB for " << c.size << " bytes";
}

TEST(Limits, CleanInfoAndDiffRefuseEveryCaseCleanly) {
  for (int k = 0; k < kCliCases; ++k) {
    TempDir dir;
    const CliCase c = write_cli_case(k, dir.path);
    const std::string in = (dir / c.file).string(), cli = cli_path().string();
    for (const std::vector<std::string>& argv :
         {std::vector<std::string>{cli, "clean", in, "-o", (dir / "out.glb").string()},
          std::vector<std::string>{cli, "info", in}, std::vector<std::string>{cli, "diff", in}})
      expect_clean_refusal(run_child(argv), c, argv[1], dir.path, 1);
  }
}

TEST(Limits, LongStringsCostMemoryInProportion) {
  // A 16 MB name is read, cleaned and kept, within the malformed suite's memory budget (a fixed
  // allowance plus 8 times the file): strings cost a small multiple of their size.
  TempDir dir;
  in_child([&] {
    Built b = good();
    b.json["nodes"][2]["name"] = std::string(16 << 20, 'x');
    write_bytes(dir / "name.glb", to_glb(b));
  });
  const std::size_t size = fs::file_size(dir / "name.glb");
  const fs::path out = dir / "out.glb";
  ChildResult r =
      run_child({cli_path().string(), "clean", (dir / "name.glb").string(), "-o", out.string()});
  EXPECT_EQ(r.signal, 0);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LE(r.max_rss_kb, rss_budget_kb(size)) << "peak RSS " << r.max_rss_kb << " kB";
  EXPECT_EQ(load(out).nodes.at(2).name.size(), std::size_t(16 << 20));
}

TEST(Limits, BatchFailsOnlyTheDeepFile) {
  TempDir dir;
  fs::create_directories(dir / "in");
  const CliCase deep = write_cli_case(0, dir / "in");
  save(good(), dir / "in" / "good.glb");
  ChildResult r = run_child(
      {cli_path().string(), "batch", (dir / "in").string(), "-o", (dir / "out").string(), "-q"});
  EXPECT_EQ(r.signal, 0) << r.err;
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("failed " + deep.file + ": "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("nesting limit of 512"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::exists(dir / "out" / "good.glb")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out" / deep.file));
}

}  // namespace
}  // namespace rotclean
