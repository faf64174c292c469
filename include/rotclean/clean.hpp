// The `clean` pipeline on a loaded document: normalize every rotation key, make LINEAR / STEP
// tracks sign-continuous, optionally resample on a uniform grid, compress (keyframe reduction,
// constant tracks, quantization) within an object-space error budget, then measure every
// rewritten track against the source as a glTF player plays it. clean_file adds loading and
// writing around it.
#pragma once
#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rotclean/document.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/metric.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/reduce.hpp"

namespace rotclean {

struct CleanOptions {
  std::optional<double> rate_hz;  // resample at this rate; nullopt keeps the source key times
  Blend interp = Blend::Slerp;    // how the resampler blends LINEAR source keys
  bool strict = false;            // refuse repairable rule breaks
  double shell_mm = 30.0;         // virtual vertex distance for the object-space metric (30 mm)
  int measure_subdivisions = 4;   // points between keys when measuring
  // Threads for one file (tracks, blocks of the measuring grid); the output does not depend on
  // it. The CLI's `clean` defaults to the cores this process may use, `batch` to 1 per file.
  int jobs = 1;
  WriteOptions write;  // write.meshopt: EXT_meshopt_compression (--meshopt)

  // Compression within the budget: every node's virtual vertices (at shell_mm) stay within
  // max_error_mm of the source in model space, for the player asked. reduce = false and
  // quantize = Float (with the other two off) keep every key exactly as cleaned.
  bool reduce = true;                                          // --no-reduce keeps every key
  QuantizeMode quantize = QuantizeMode::Auto;                  // --quantize
  double max_error_mm = 0.1;                                   // --max-error-mm
  std::vector<std::pair<std::string, double>> joint_error_mm;  // --joint-error NAME=MM
  bool ignore_unknown_joints = false;  // batch: a name some rigs lack only warns
  Player player = Player::Slerp;       // --player: playback the bound holds for
  bool drop_rest = false;              // --drop-rest: remove tracks constant at rest
  bool shared_times = false;           // --shared-times: one time input per animation
};

// True when `options` asks for any compression (otherwise tracks are written as cleaned).
bool compresses(const CleanOptions& options);

struct ChannelReport {
  int animation = -1;
  int channel = -1;
  int node = -1;
  std::string node_name;
  bool is_joint = false;
  bool pointer = false;  // animated through KHR_animation_pointer (/nodes/<node>/rotation)
  Interpolation interpolation_in = Interpolation::Linear;
  Interpolation interpolation_out = Interpolation::Linear;
  std::size_t keys_in = 0;
  std::size_t keys_out = 0;
  std::size_t flips_fixed = 0;
  std::size_t normalized = 0;  // keys off unit length beyond the tolerance (see README)
  double max_angle_deg = 0.0;
  double max_object_mm = 0.0;
  // Compression: how the outputs are stored, and the rotation data's size (output values plus
  // their time input, as stored; meshopt-filtered outputs count their uncompressed shorts).
  Encoding encoding_in = Encoding::Float;
  Encoding encoding_out = Encoding::Float;
  int meshopt_bits = 0;        // QUATERNION filter bits (0: none)
  bool constant = false;       // collapsed to one value
  bool dropped = false;        // removed (--drop-rest)
  double tolerance_deg = 0.0;  // local angle tolerance the budget gave this track (0: none)
  std::size_t bytes_in = 0;
  std::size_t bytes_out = 0;
};

struct AnimationReport {
  int index = -1;
  std::string name;
  float duration = 0.0f;
  std::vector<ChannelReport> channels;
  std::size_t rotation_bytes_in = 0;   // each accessor counted once
  std::size_t rotation_bytes_out = 0;  // each distinct time array counted once (as written)
  double budget_scale = 1.0;           // the refined budget's scale over the guaranteed split
  int budget_evaluations = 0;          // full-pose evaluations the refinement ran
  std::size_t nodes_over_budget = 0;   // nodes whose measured error exceeds their bound
  // The errors are a proven bound, not measured: every written track is the source's own keys
  // (but for signs and float rounding), which only three.js plays differently (README).
  bool errors_bounded = false;
};

struct Totals {
  std::size_t animations = 0;
  std::size_t channels = 0;
  std::size_t keys_in = 0;
  std::size_t keys_out = 0;
  std::size_t flips_fixed = 0;
  std::size_t normalized = 0;
  double max_angle_deg = 0.0;
  double max_object_mm = 0.0;
  std::size_t rotation_bytes_in = 0;
  std::size_t rotation_bytes_out = 0;
  std::size_t nodes_over_budget = 0;
  bool errors_bounded = false;  // every animation's errors are a bound (AnimationReport)
};

struct CleanReport {
  std::string input;
  std::string output;
  CleanOptions options;  // what was asked (echoed in the JSON report)
  std::vector<AnimationReport> animations;
  Totals totals;
  Repairs repairs;
  std::vector<std::string> warnings;
  double seconds = 0.0;  // wall time of the whole clean (load to write)
};

// Rewrites doc's rotation tracks in place and reports what changed.
CleanReport clean_document(Document& doc, const CleanOptions& options);

// load -> clean_document -> write. `out` equal to `in` is refused unless in_place.
CleanReport clean_file(const std::filesystem::path& in, const std::filesystem::path& out,
                       const CleanOptions& options, bool in_place = false);

// The report as JSON (stable names; see README) and as a short text table.
std::string report_json(const CleanReport& report);
std::string report_table(const CleanReport& report);

}  // namespace rotclean
