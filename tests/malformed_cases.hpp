// Broken files derived from a testdata rig at test time, for the malformed-file suite
// (test_malformed.cpp). Each case says what is broken, whether a still-valid file may come out of
// it (random byte flips), and words of which the error message should contain at least one.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "robust_gltf.hpp"

namespace rotclean::test {

struct BadCase {
  std::string name;  // e.g. "truncate@20", "sampler.input=count"
  std::string cls;   // truncation, header, flip, index, type, times, values, huge, missing,
                     // spec (a MUST of the glTF 2.0 spec), limit (a resource limit)
  Bytes bytes;
  bool gltf_text = false;             // a .gltf (JSON text) rather than a .glb
  bool may_succeed = false;           // random flips may leave a valid file
  std::vector<std::string> keywords;  // the message names the problem with one of these (any case)
};

// Every broken variant of `rig` (a .glb or .gltf file). Deterministic (fixed seeds).
std::vector<BadCase> malformed_cases(const std::filesystem::path& rig);

// Repairable rule breaks: exit 0 with a warning, refused under --strict.
std::vector<BadCase> repairable_cases(const std::filesystem::path& rig);

// Every .glb / .gltf under testdata/, sorted.
std::vector<std::filesystem::path> testdata_rigs();

}  // namespace rotclean::test
