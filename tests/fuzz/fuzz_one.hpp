// One input through the whole pipeline, the way `rotclean clean` runs it, with every invariant the
// robustness work promises checked: shared by the libFuzzer target (tests/fuzz/fuzz_load_clean.cpp)
// and the regression test that replays tests/regress/ (tests/test_regress.cpp).
//
// load (as .glb when the bytes start with the GLB magic, else as .gltf JSON) -> clean_document ->
// write_glb_to_memory -> load the output (strictly) -> clean it again. An InputError from the first
// load or from cleaning is the expected refusal of a malformed file. Anything else is a bug:
// another exception type escaping (std::bad_alloc for an absurd declared size, std::out_of_range, a
// JSON library exception), an InputError on rotclean's own output, or an output that is not
// strictly valid (it must need no repair: sorted unique times, min/max present, unit quaternions).
#pragma once
#include <cmath>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "rotclean/clean.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"

namespace rotclean::fuzz {

struct Result {
  bool refused = false;  // the input was refused with an InputError (expected for garbage)
  std::string refusal;   // its message
  std::string bug;       // non-empty when an invariant broke: what happened
};

inline bool looks_like_glb(const std::uint8_t* data, std::size_t size) {
  return size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
}

// Resampling at 30 Hz is only a fair request for a sane duration: an absurd one (say 1e30 s of
// keys) is a user asking for 1e31 keys, not a malformed file, so the fuzzer skips it.
inline bool resampling_is_fair(const Document& doc, double rate_hz) {
  for (const Animation& a : doc.animations) {
    double span = static_cast<double>(a.end) - static_cast<double>(a.start);
    if (!std::isfinite(span) || span < 0.0 || span * rate_hz > 20000.0) return false;
  }
  return true;
}

inline Result run_one(const std::uint8_t* data, std::size_t size,
                      const std::filesystem::path& base_dir) {
  Result r;
  std::vector<std::uint8_t> bytes(data, data + size);
  const std::string name = looks_like_glb(data, size) ? "fuzz.glb" : "fuzz.gltf";
  // Odd sizes also exercise resampling, even sizes keep the source key times: deterministic per
  // input, and both code paths get half of the executions.
  const bool resample = (size % 2) == 1;
  std::string stage = "load";
  try {
    LoadOptions as_clean;  // as clean_file loads: the rotation bytes go once decoded
    as_clean.keep_rotation_bytes = false;
    Document doc = load_from_memory(bytes, name, base_dir, as_clean);
    CleanOptions options;
    if (resample && resampling_is_fair(doc, 30.0)) options.rate_hz = 30.0;
    // Compression (the default) on half the inputs; the other half only cleans, which keeps the
    // executions per second up where the full-pose checks of compression dominate.
    if ((size / 2) % 2 == 1) {
      options.reduce = false;
      options.quantize = QuantizeMode::Float;
    }
    stage = "clean";
    clean_document(doc, options);
    stage = "write";
    std::vector<std::uint8_t> out = write_glb_to_memory(doc);
    stage = "reload of rotclean's own output";
    LoadOptions strict;
    strict.strict = true;
    Document again = load_from_memory(out, "fuzz-out.glb", base_dir, strict);
    stage = "clean of rotclean's own output";
    CleanOptions again_options;
    again_options.strict = true;  // rotclean's own output needs no repair, compressed or not
    again_options.reduce = false;
    again_options.quantize = QuantizeMode::Float;
    clean_document(again, again_options);
    stage = "write of rotclean's own output";
    (void)write_glb_to_memory(again);
  } catch (const InputError& e) {
    if (stage == "load" || stage == "clean") {
      r.refused = true;
      r.refusal = e.what();
    } else {
      r.bug = "InputError at " + stage + ": " + e.what();
    }
  } catch (const std::exception& e) {
    r.bug = "unexpected exception at " + stage + ": " + e.what();
  } catch (...) {
    r.bug = "unknown exception at " + stage;
  }
  return r;
}

}  // namespace rotclean::fuzz
