// `rotclean diff`: what an interpolation mode, a resampling rate or a cleaning pass does to a
// rig, in degrees (local angle) and millimetres (object-space error of the virtual vertices),
// with the metric of metric.hpp, the same one `clean --report` uses.
//
// One file (diff_modes): the reference is the file as a glTF player plays it (short-arc slerp for
// LINEAR, the declared interpolation otherwise). Each mode is a candidate:
//   - without a rate, the same key values played with the mode (slerp, nlerp, step, or squad:
//     Shoemake's spherical cubic through the keys, see squad.hpp). A STEP or CUBICSPLINE track
//     played this way uses its key values only (CUBICSPLINE tangents are dropped);
//   - with a rate, every track is resampled on the uniform grid of clean --rate (LINEAR source
//     keys blended with the mode, other tracks with their own interpolation, as the resampler
//     does) and the result is played as glTF plays it: STEP for `step`, LINEAR for the others.
// Two files (diff_documents): B's rotation tracks against A's, each file played as three.js plays
// it (keys as decoded, never renormalized: a key's length error counts, see playback.hpp), under
// A's hierarchy, translations and scales. Animations match by name (else index), channels by
// node name (else index); every structural difference becomes one line of `structural`.
//
// With a rate, STEP tracks are kept as they are, as clean --rate keeps them.
//
// Errors are evaluated on metric.hpp's dense grid (every key of both versions plus
// `subdivisions` points between consecutive grid times), each grid time through
// rotclean::measure, so the maxima are the ones clean reports for the same comparison.
#pragma once
#include <glm/ext/vector_double3.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rotclean/document.hpp"

namespace rotclean {

enum class DiffMode { Slerp, Nlerp, Step, Squad };
const char* to_string(DiffMode mode);  // "slerp", "nlerp", "step", "squad"
// "slerp,nlerp,..." -> modes, in the order given; throws UsageError naming an unknown mode.
std::vector<DiffMode> parse_diff_modes(std::string_view list);

struct DiffOptions {
  std::vector<DiffMode> modes{DiffMode::Slerp, DiffMode::Nlerp};  // one-file comparisons
  std::optional<double> rate_hz;  // resample each mode at this rate; nullopt plays the keys
  double shell_mm = 30.0;         // virtual vertex distance (30 mm), as clean --shell-mm
  int subdivisions = 4;           // grid points between consecutive keys, as clean measures
  double grid_hz = 0.0;           // also sample a uniform grid at this rate (0 = off)
  bool keep_series = false;       // keep the error time series (for CSV and SVG)
  bool keep_path = false;         // keep the worst joint's virtual vertex path (for SVG)
};

// One rotation channel under one comparison.
struct ChannelDiff {
  int rotation = -1;  // index in the reference animation's `rotations`
  int channel = -1;   // index in the reference animation's channels
  int node = -1;      // reference node
  std::string node_name;
  bool is_joint = false;
  Interpolation interpolation_ref = Interpolation::Linear;
  Interpolation interpolation_cand = Interpolation::Linear;  // how the candidate is played
  std::size_t keys_ref = 0;
  std::size_t keys_cand = 0;
  double max_angle_deg = 0.0;    // local angle
  double mean_angle_deg = 0.0;   // over the grid times
  double max_object_mm = 0.0;    // this node's virtual vertices, model space
  float worst_time = 0.0f;       // time of max_object_mm (of max_angle_deg when no object error)
  std::vector<float> angle_deg;  // per time of ModeDiff::times (keep_series)
  std::vector<float> object_mm;
};

// One comparison (a mode, or file B) within one animation.
struct ModeDiff {
  std::string mode;          // "slerp", ..., or "b" for two files
  std::vector<float> times;  // the grid (keep_series)
  std::vector<ChannelDiff> channels;
  int worst = -1;  // index in `channels` of the worst channel (largest mm, then largest angle)
  double max_angle_deg = 0.0;  // over the channels
  // Over every node, as clean --report counts it: a node without a rotation channel (a leaf
  // bone, a mesh) that its parents move counts too.
  double max_object_mm = 0.0;
  int worst_node = -1;  // the node of max_object_mm (of the worst channel when all are zero)
  std::string worst_node_name;
  float worst_time = 0.0f;
};

struct AnimationDiff {
  int index = -1;    // in A
  int index_b = -1;  // matched animation in B (two files)
  std::string name;
  float start = 0.0f;
  float end = 0.0f;
  std::vector<ModeDiff> modes;  // parallel to DiffResult::modes
};

// Per comparison over the whole file.
struct DiffTotals {
  std::string mode;
  double max_angle_deg = 0.0;
  double max_object_mm = 0.0;   // over every node (see ModeDiff)
  double mean_angle_deg = 0.0;  // mean over channels and grid times
  int worst_animation = -1;     // index in DiffResult::animations of the worst node
  int worst_node = -1;
  std::string worst_node_name;
  float worst_time = 0.0f;
};

// The virtual vertex of the single worst joint, in model space (metres), along the grid of the
// worst animation (at most the 4 s around the worst error): as the reference plays it and under
// every comparison.
struct VertexPath {
  int animation = -1;  // index in DiffResult::animations
  int node = -1;
  std::string node_name;
  std::vector<float> times;
  std::vector<glm::dvec3> reference;
  std::vector<std::vector<glm::dvec3>> modes;  // parallel to DiffResult::modes
};

struct DiffResult {
  std::string file_a;
  std::string file_b;  // empty for one file
  bool two_files = false;
  std::optional<double> rate_hz;
  double shell_mm = 30.0;
  std::vector<std::string> modes;  // comparison names
  std::vector<AnimationDiff> animations;
  std::vector<DiffTotals> totals;       // parallel to modes
  std::vector<std::string> structural;  // two files: one line per structural difference
  std::vector<std::string> warnings;    // loader warnings of the inputs
  std::optional<VertexPath> path;       // keep_path and at least one rotation channel
};

DiffResult diff_modes(const Document& doc, const DiffOptions& options = {});
DiffResult diff_documents(const Document& a, const Document& b, const DiffOptions& options = {});

// Reports (diff_report.cpp). The JSON keeps stable names: for two files a top-level "overall"
// object, for one file a top-level "modes" object keyed by mode name, each with
// "max_angle_deg" and "max_object_mm"; per animation, mode and channel detail below them.
std::string diff_json(const DiffResult& result);
// CSV time series, one row per grid time, animation, channel and comparison:
// time,animation,node,mode,angle_deg,object_mm (needs keep_series).
std::string diff_csv(const DiffResult& result);
// A compact text table, worst joints first, at most `top` joints.
std::string diff_table(const DiffResult& result, int top = 10);

}  // namespace rotclean
