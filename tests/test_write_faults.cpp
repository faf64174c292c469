// Writes survive faults. rotclean writes atomically (temporary file, then rename), so:
// - SIGKILL at many moments while it writes a large output leaves the destination holding the old
//   file or nothing, never a partial file (for .gltf: never a .gltf whose .bin does not match);
// - a full destination (RLIMIT_FSIZE in the child: writes fail with EFBIG, as on a full disk) and a
//   read-only destination fail with exit 1, one clear message naming the output, and leave
//   nothing behind (an old destination file stays as it was).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <set>
#include <thread>

#include "robust_gltf.hpp"
#include "robust_proc.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "test_util.hpp"

namespace rotclean::test {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

// One joint turning about z with `keys` LINEAR keys: a large, valid file.
Bytes big_rig(std::size_t keys) {
  Bytes bin(keys * 4 + keys * 16);
  for (std::size_t i = 0; i < keys; ++i) {
    float t = static_cast<float>(i) / 30.0f;
    double half = 0.005 * static_cast<double>(i);
    float q[4] = {0.0f, 0.0f, static_cast<float>(std::sin(half)),
                  static_cast<float>(std::cos(half))};
    std::memcpy(bin.data() + i * 4, &t, 4);
    std::memcpy(bin.data() + keys * 4 + i * 16, q, 16);
  }
  json j = {
      {"asset", {{"version", "2.0"}}},
      {"scene", 0},
      {"scenes", {{{"nodes", {0}}}}},
      {"nodes", {{{"name", "joint"}}}},
      {"buffers", {{{"byteLength", bin.size()}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", keys * 4}},
        {{"buffer", 0}, {"byteOffset", keys * 4}, {"byteLength", keys * 16}}}},
      {"accessors",
       {{{"bufferView", 0},
         {"componentType", 5126},
         {"count", keys},
         {"type", "SCALAR"},
         {"min", {0.0}},
         {"max", {static_cast<double>(static_cast<float>(keys - 1) / 30.0f)}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", keys}, {"type", "VEC4"}}}},
      {"animations",
       {{{"samplers", {{{"input", 0}, {"output", 1}, {"interpolation", "LINEAR"}}}},
         {"channels", {{{"sampler", 0}, {"target", {{"node", 0}, {"path", "rotation"}}}}}}}}}};
  return pack_glb(j, bin);
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& f : fs::directory_iterator(dir)) names.insert(f.path().filename().string());
  return names;
}

std::vector<std::string> nonempty_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t at = 0;
  while (at < text.size()) {
    std::size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(at, end - at);
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
    at = end + 1;
  }
  return lines;
}

// The big rig is cleaned keeping every key as float (--no-reduce --quantize float): these tests
// are about the writer, so the output must stay as large as the input (the default compression
// turns this smooth turn into a few keys, and written fast there is nothing to kill mid-write).
std::vector<std::string> big_clean_argv(const fs::path& in, const fs::path& out) {
  return {cli_path().string(), "clean",       in.string(),  "-o",   out.string(),
          "--quiet",           "--no-reduce", "--quantize", "float"};
}

struct KillOutcome {
  bool killed_mid_write = false;  // SIGKILLed while a temporary file existed beside the output
  bool finished = false;          // exited before we killed it
};

// Starts `rotclean clean in -o out`, waits until a new file appears in out's folder (the writer's
// temporary), then `delay` later sends SIGKILL.
KillOutcome kill_while_writing(const fs::path& in, const fs::path& out,
                               std::chrono::microseconds delay) {
  const auto before = listing(out.parent_path());
  pid_t pid = start_child(big_clean_argv(in, out));
  KillOutcome k;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  int status = 0;
  for (;;) {
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      k.finished = true;
      return k;
    }
    if (listing(out.parent_path()) != before) break;
    if (std::chrono::steady_clock::now() > give_up) break;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  std::this_thread::sleep_for(delay);
  bool temp_present = false;
  for (const auto& name : listing(out.parent_path()))
    if (!before.count(name) && name != out.filename().string()) temp_present = true;
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  k.finished = WIFEXITED(status);
  k.killed_mid_write = WIFSIGNALED(status) && temp_present;
  return k;
}

constexpr std::size_t kBigKeys = 300'000;  // about 6 MB in and out: the write takes a while

TEST(WriteFaults, SigkillMidWriteLeavesOldGlbOrNothing) {
  TempDir dir;
  const fs::path in = dir / "big.glb";
  write_bytes(in, big_rig(kBigKeys));
  const fs::path out_dir = dir / "out";
  fs::create_directory(out_dir);
  const fs::path out = out_dir / "big.clean.glb";
  // The old file at the destination: a small valid rig.
  const Bytes old = read_bytes(testdata("AnimatedMorphCube/AnimatedMorphCube.glb"));
  int mid_write = 0;
  for (int us : {0, 300, 1000, 3000, 10000}) {
    write_bytes(out, old);
    KillOutcome k = kill_while_writing(in, out, std::chrono::microseconds(us));
    mid_write += k.killed_mid_write;
    if (fs::exists(out)) {
      const Bytes now = read_bytes(out);
      if (now != old) {
        // Only a complete new file may replace the old one (the kill landed after the rename).
        EXPECT_NO_THROW({
          Document d = load(out);
          ASSERT_EQ(d.animations.size(), 1u);
          EXPECT_EQ(d.animations[0].rotations.at(0).track.times.size(), kBigKeys);
        }) << "delay "
           << us << " us: destination holds a partial file";
      }
    }
  }
  EXPECT_GE(mid_write, 3) << "the kills never landed while the output was being written";
  RecordProperty("killed_mid_write", mid_write);
  // Uninterrupted, it completes.
  ChildResult r = run_child(big_clean_argv(in, out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(load(out).animations.at(0).rotations.at(0).track.times.size(), kBigKeys);
}

TEST(WriteFaults, SigkillMidWriteNeverLeavesMismatchedGltfAndBin) {
  TempDir dir;
  const fs::path in = dir / "big.glb";
  write_bytes(in, big_rig(kBigKeys));
  const fs::path out_dir = dir / "out";
  fs::create_directory(out_dir);
  const fs::path out = out_dir / "big.clean.gltf";
  int mid_write = 0;
  for (int us : {0, 1000, 10000}) {
    // The old pair at the destination: a small rig written as .gltf + .bin under the same name.
    ChildResult old = run_child({cli_path().string(), "clean",
                                 testdata("AnimatedMorphCube/AnimatedMorphCube.glb").string(), "-o",
                                 out.string(), "--quiet"});
    ASSERT_EQ(old.exit_code, 0) << old.err;
    const Bytes old_gltf = read_bytes(out);
    KillOutcome k = kill_while_writing(in, out, std::chrono::microseconds(us));
    mid_write += k.killed_mid_write;
    if (fs::exists(out) && read_bytes(out) != old_gltf) {
      EXPECT_NO_THROW({
        Document d = load(out);
        EXPECT_EQ(d.animations.at(0).rotations.at(0).track.times.size(), kBigKeys);
      }) << "delay "
         << us << " us: a partial or mismatched .gltf / .bin";
    } else if (fs::exists(out)) {
      // The old .gltf must still have its own .bin.
      EXPECT_NO_THROW(load(out)) << "delay " << us << " us: the old .gltf lost its .bin";
    }
  }
  EXPECT_GE(mid_write, 2) << "the kills never landed while the output was being written";
}

// A refusal to write: exit 1, one message naming the output, nothing left in its folder.
void expect_write_refused(const ChildResult& r, const fs::path& out,
                          const std::set<std::string>& before, const std::string& what) {
  EXPECT_EQ(r.signal, 0) << what << ": signal " << r.signal;
  EXPECT_EQ(r.exit_code, 1) << what << ": " << r.err;
  EXPECT_EQ(nonempty_lines(r.err).size(), 1u) << what << ": want one message, stderr:\n" << r.err;
  EXPECT_NE(r.err.find(out.filename().string()), std::string::npos)
      << what << ": the message does not name the output: " << r.err;
  EXPECT_EQ(listing(out.parent_path()), before) << what << ": files left behind";
}

TEST(WriteFaults, FullDestinationFailsCleanly) {
  const fs::path in = testdata("CesiumMan/CesiumMan.glb");  // about 480 KB out
  TempDir dir;
  ::chmod(dir.path.c_str(), 0777);
  ChildSetup full;
  full.file_size_limit = 64 * 1024;  // every file this process writes stops at 64 KB
  for (const char* name : {"out.glb", "out.gltf"}) {
    const fs::path out = dir / name;
    ChildResult r =
        run_child({cli_path().string(), "clean", in.string(), "-o", out.string()}, full);
    expect_write_refused(r, out, {}, std::string("full disk, ") + name);
  }
  // An old destination file survives the failed write untouched.
  const fs::path out = dir / "out.glb";
  const Bytes old = read_bytes(testdata("AnimatedMorphCube/AnimatedMorphCube.glb"));
  write_bytes(out, old);
  ChildResult r = run_child({cli_path().string(), "clean", in.string(), "-o", out.string()}, full);
  expect_write_refused(r, out, {"out.glb"}, "full disk over an old file");
  EXPECT_EQ(read_bytes(out), old) << "the old file was damaged by the failed write";
}

TEST(WriteFaults, ReadOnlyDestinationFailsCleanly) {
  TempDir dir;
  ::chmod(dir.path.c_str(), 0755);
  const fs::path in = dir / "in.glb";
  write_bytes(in, read_bytes(testdata("RiggedSimple/RiggedSimple.glb")));
  ::chmod(in.c_str(), 0644);
  const fs::path ro = dir / "readonly";
  fs::create_directory(ro);
  ::chmod(ro.c_str(), 0555);
  ChildSetup user;
  user.drop_root = true;  // root ignores permissions: run the CLI as nobody
  for (const char* name : {"out.glb", "out.gltf"}) {
    const fs::path out = ro / name;
    ChildResult r =
        run_child({cli_path().string(), "clean", in.string(), "-o", out.string()}, user);
    if (r.exit_code == 126) GTEST_SKIP() << "cannot drop root privileges here";
    expect_write_refused(r, out, {}, std::string("read-only folder, ") + name);
  }
  ::chmod(ro.c_str(), 0755);
}

}  // namespace
}  // namespace rotclean::test
