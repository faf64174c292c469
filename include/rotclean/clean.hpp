// The `clean` pipeline on a loaded document: normalize every rotation key, make LINEAR / STEP
// tracks sign-continuous, optionally resample on a uniform grid, then measure every rewritten
// track against the source as a short-arc slerp player plays it. clean_file adds loading and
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

namespace rotclean {

struct CleanOptions {
  std::optional<double> rate_hz;      // resample at this rate; nullopt keeps the source key times
  Blend interp = Blend::Slerp;        // how the resampler blends LINEAR source keys
  bool strict = false;                // refuse repairable rule breaks
  double shell_mm = 30.0;             // virtual vertex distance for the object-space metric (30 mm)
  int measure_subdivisions = 4;       // points between keys when measuring
  WriteOptions write;
};

struct ChannelReport {
  int animation = -1;
  int channel = -1;
  int node = -1;
  std::string node_name;
  bool is_joint = false;
  Interpolation interpolation_in = Interpolation::Linear;
  Interpolation interpolation_out = Interpolation::Linear;
  std::size_t keys_in = 0;
  std::size_t keys_out = 0;
  std::size_t flips_fixed = 0;
  std::size_t normalized = 0;  // keys off unit length by more than 1e-3
  double max_angle_deg = 0.0;
  double max_object_mm = 0.0;
};

struct AnimationReport {
  int index = -1;
  std::string name;
  float duration = 0.0f;
  std::vector<ChannelReport> channels;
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
