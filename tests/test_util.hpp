// Helpers shared by the tests: paths to the bundled rigs, a fresh temporary folder per test,
// running the rotclean command line and the Khronos validator as child processes.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace rotclean::test {

std::filesystem::path testdata(const std::string& relative);  // testdata/<relative>
std::filesystem::path cli_path();

// A folder that exists for the life of the object and is removed afterwards.
struct TempDir {
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::filesystem::path path;
  std::filesystem::path operator/(const std::string& name) const { return path / name; }
};

struct RunResult {
  int exit_code = -1;  // -1 when killed by a signal
  std::string out;
  std::string err;
};

// Runs a program with arguments (no shell), capturing stdout and stderr.
RunResult run(const std::vector<std::string>& argv);
// Runs the rotclean CLI with the given arguments.
RunResult run_cli(const std::vector<std::string>& args);

struct ValidatorResult {
  int errors = -1;
  int warnings = -1;
  std::string codes_json;  // {"CODE": count} of the errors
  std::string raw;
};
// Runs the Khronos validator (tools/validator/validate.mjs) on one file.
ValidatorResult validate(const std::filesystem::path& file);

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& file);

// A gtest parameter name for a testdata rig file, unique across testdata/: its stem and
// extension ("Fox_glb"), prefixed by its folder when the folder names something else
// ("Fox_meshopt_Fox_glb" for Fox-meshopt/Fox.glb).
std::string rig_param_name(const std::filesystem::path& rig);
void write_bytes(const std::filesystem::path& file, const std::vector<std::uint8_t>& bytes);

}  // namespace rotclean::test
