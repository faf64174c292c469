// The `clean` pipeline (see clean.hpp). Per rotation channel:
//   1. keep the source as the loader decoded it, and normalize its keys in double precision
//      (the reference: what a glTF player plays, signs untouched);
//   2. LINEAR / STEP at the source rate: make the keys sign-continuous (exact for short-arc
//      players); CUBICSPLINE at the source rate stays as written (players apply no short-arc rule
//      to it, so negating keys would change its motion);
//   3. with a rate: LINEAR and CUBICSPLINE tracks are resampled on the animation's uniform grid to
//      LINEAR (continuous after resampling); STEP tracks keep their own key times, because
//      resampling a step function could only move its jumps;
//   4. every animation's rewritten tracks are measured against the reference with the
//      object-space metric, on a dense grid.
#include "rotclean/clean.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "clean_compress.hpp"
#include "content_set.hpp"
#include "glb.hpp"
#include "lossless_bound.hpp"
#include "rotclean/error.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/meshopt_quat.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean {
namespace fs = std::filesystem;

namespace {

// |length - 1| above this counts as a repair ("normalized"): 1e-3 for float keys; for
// normalized-integer keys the validator's own tolerance, which covers their rounding (a file
// rotclean quantized must clean again without a warning, and pass --strict).
constexpr double kUnitTolerance = 1e-3;
double unit_tolerance(Encoding stored) {
  return stored == Encoding::Float ? kUnitTolerance : kValidatorUnitLengthTolerance;
}

std::string quoted(const std::string& name) { return "\"" + name + "\""; }

// `animation 0 "Walk", channel 3 (rotation of node 12 "Hip")`: enough to find it in the JSON.
std::string describe(const Document& doc, std::size_t animation, const RotationChannel& rc) {
  std::string s = "animation " + std::to_string(animation);
  const std::string& anim_name = doc.animations[animation].name;
  if (!anim_name.empty()) s += " " + quoted(anim_name);
  s += ", channel " + std::to_string(rc.channel) + " (rotation of node " + std::to_string(rc.node);
  if (rc.node >= 0 && static_cast<std::size_t>(rc.node) < doc.nodes.size() &&
      !doc.nodes[static_cast<std::size_t>(rc.node)].name.empty())
    s += " " + quoted(doc.nodes[static_cast<std::size_t>(rc.node)].name);
  return s + ")";
}

// Index of the first key whose length is off 1 by more than the tolerance (for messages).
std::size_t first_off_unit(const std::vector<glm::quat>& keys, double tolerance) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const glm::quat& q = keys[i];
    double len =
        std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w);
    if (std::abs(len - 1.0) > tolerance) return i;
  }
  return 0;
}

// Number of consecutive keys whose dot product is negative: the flips make_continuous removes.
std::size_t count_flips(std::vector<glm::quat> keys) { return make_continuous(keys); }

void check_options(const CleanOptions& options) {
  if (options.rate_hz && !(std::isfinite(*options.rate_hz) && *options.rate_hz > 0.0))
    throw UsageError("the resampling rate must be a positive number of Hz, not " +
                     std::to_string(*options.rate_hz));
  if (!(std::isfinite(options.shell_mm) && options.shell_mm > 0.0))
    throw UsageError("the shell distance must be a positive number of millimetres, not " +
                     std::to_string(options.shell_mm));
  if (!(std::isfinite(options.max_error_mm) && options.max_error_mm > 0.0))
    throw UsageError("--max-error-mm must be a positive number of millimetres, not " +
                     std::to_string(options.max_error_mm));
  for (const auto& [name, mm] : options.joint_error_mm)
    if (!(std::isfinite(mm) && mm > 0.0))
      throw UsageError("--joint-error " + name + " must be a positive number of millimetres");
}

// --joint-error NAME=MM: every node of that name. A name no node has is a mistake worth
// stopping for (a typo would silently leave a foot at the default budget), except in batch,
// where rigs differ.
std::vector<std::pair<int, double>> resolve_joints(const Document& doc, const CleanOptions& options,
                                                   std::vector<std::string>& warnings) {
  std::vector<std::pair<int, double>> out;
  for (const auto& [name, mm] : options.joint_error_mm) {
    bool found = false;
    for (std::size_t n = 0; n < doc.nodes.size(); ++n)
      if (doc.nodes[n].name == name) {
        out.emplace_back(static_cast<int>(n), mm);
        found = true;
      }
    if (found) continue;
    const std::string msg = "--joint-error names \"" + name + "\", but no node has that name";
    if (!options.ignore_unknown_joints) throw UsageError(doc.path.string() + ": " + msg);
    warnings.push_back(msg + "; ignored");
  }
  return out;
}

// Bytes of a rotation output accessor: keys (x3 for CUBICSPLINE) of 4 components.
std::size_t output_bytes(std::size_t keys, Interpolation interp, Encoding encoding) {
  const std::size_t per = encoding == Encoding::Int8 ? 4 : encoding == Encoding::Int16 ? 8 : 16;
  return keys * per * (interp == Interpolation::CubicSpline ? 3 : 1);
}

// Content key of a time array (the writer shares identical time inputs between samplers).
std::string time_key(const std::vector<float>& times) {
  return std::string(reinterpret_cast<const char*>(times.data()), times.size() * sizeof(float));
}

using detail::bytes_of;
using detail::ContentSet;

// A written output accessor: its encoding, filter bits and interpolation, then its content.
std::pair<std::string, ContentSet::Parts> values_content(const RotationChannel& rc,
                                                         int meshopt_bits) {
  return {
      "v" + std::string(to_string(rc.encoding)) + "/" + std::to_string(meshopt_bits) + "/" +
          to_string(rc.track.interpolation),
      {bytes_of(rc.track.values), bytes_of(rc.track.in_tangents), bytes_of(rc.track.out_tangents)}};
}

}  // namespace

bool compresses(const CleanOptions& o) {
  return o.reduce || o.quantize != QuantizeMode::Float || o.drop_rest || o.shared_times ||
         o.write.meshopt;
}

namespace {

// What every animation's stages share: the document, the options and what follows from them,
// and the report with its totals. Rotation data is counted as the files hold it: the writer
// stores accessors of identical content once, across animations too, and so the totals count
// each once (seen_in, seen_out).
struct CleanRun {
  const Document& doc;
  const CleanOptions& options;
  CleanReport& report;
  Skeleton skeleton;
  bool compress = false;
  std::string budget;  // the mark compressed tracks carry (budget_key)
  std::vector<std::pair<int, double>> node_errors;
  std::set<std::string> seen_in;
  ContentSet seen_out;
};

// One animation's state between its stages.
struct AnimationRun {
  std::size_t index = 0;
  AnimationReport ar;
  // Channel i's source keys normalized, signs as written; left empty where the cleaned track
  // plays exactly as those keys do (reference_is_track[i]): that track is then the reference.
  std::vector<RotationTrack> reference;
  std::vector<char> reference_is_track;
  std::vector<detail::StoredTrack> stored;
  SharedArray<float> grid;        // --rate's uniform grid, shared by the tracks resampled on it
  std::set<std::string> anim_in;  // source accessors counted for this animation
  std::vector<std::optional<RotationTrack>> played;  // what a player reads if not rc.track
  std::vector<NodeError> errors;  // the final check's, when compression measured it
};

// The source's own storage of channel ri, and whether it is kept as stored (it carries this
// very budget's mark).
void read_stored(CleanRun& run, AnimationRun& a, std::size_t ri, const RotationChannel& rc) {
  const RotationTrack& source = a.reference[ri];
  const auto& o = run.options;
  detail::StoredTrack& st = a.stored[ri];
  st.encoding = rc.encoding;
  st.usable = rc.encoding != Encoding::Float &&
              source.interpolation != Interpolation::CubicSpline &&
              (!o.rate_hz || source.interpolation == Interpolation::Step);
  if (st.usable) {
    st.track = rc.track;  // decoded codes, not normalized: they re-encode to themselves
    make_continuous(st.track.values);
  }
  st.keep = run.compress && !rc.compressed_at.empty() && rc.compressed_at == run.budget &&
            source.interpolation != Interpolation::CubicSpline &&
            (st.usable || rc.encoding == Encoding::Float) &&
            (!o.rate_hz || source.interpolation == Interpolation::Step);
}

// The channel's report as read: node, interpolation, keys, storage and bytes (each source
// accessor counted once: by index, or by content when the document was not loaded from a file).
ChannelReport report_source(CleanRun& run, AnimationRun& a, std::size_t ri,
                            const RotationChannel& rc) {
  auto count_in = [&](std::string key, std::size_t bytes) {
    if (a.anim_in.insert(key).second) a.ar.rotation_bytes_in += bytes;
    if (run.seen_in.insert(std::move(key)).second) run.report.totals.rotation_bytes_in += bytes;
  };
  ChannelReport cr;
  cr.animation = static_cast<int>(a.index);
  cr.channel = rc.channel;
  cr.node = rc.node;
  cr.pointer = rc.pointer;
  if (rc.node >= 0 && static_cast<std::size_t>(rc.node) < run.doc.nodes.size()) {
    cr.node_name = run.doc.nodes[static_cast<std::size_t>(rc.node)].name;
    cr.is_joint = run.doc.nodes[static_cast<std::size_t>(rc.node)].is_joint;
  }
  cr.interpolation_in = rc.track.interpolation;
  cr.keys_in = rc.track.times.size();
  cr.encoding_in = rc.encoding;
  const std::size_t values = output_bytes(cr.keys_in, cr.interpolation_in, cr.encoding_in);
  cr.bytes_in = values + 4 * cr.keys_in;
  count_in(rc.input_accessor >= 0 ? "#" + std::to_string(rc.input_accessor)
                                  : "t" + time_key(rc.track.times),
           4 * cr.keys_in);
  count_in(
      rc.output_accessor >= 0 ? "o" + std::to_string(rc.output_accessor) : "v" + std::to_string(ri),
      values);
  return cr;
}

// Normalizes the reference's keys in place; returns how many were off unit length beyond the
// stored encoding's rounding (warned, or refused with --strict). A zero or non-finite key is
// no rotation at all: an input error.
std::size_t normalize_source(CleanRun& run, AnimationRun& a, const RotationChannel& rc,
                             RotationTrack& source) {
  const Document& doc = run.doc;
  const double unit_tol = unit_tolerance(rc.encoding);
  const std::size_t first_bad = first_off_unit(source.values, unit_tol);
  const NormalizeResult nr = normalize_keys(source.values);
  std::size_t off_unit = 0;
  for (std::size_t k = first_bad; k < rc.track.values.size(); ++k) {
    const glm::quat& q = rc.track.values[k];
    const double len =
        std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w);
    if (std::abs(len - 1.0) > unit_tol) ++off_unit;
  }
  const std::string where = doc.path.string() + ": " + describe(doc, a.index, rc);
  if (nr.bad_key) {
    const std::size_t k = *nr.bad_key;
    std::string when =
        k < source.times.size() ? " (t = " + std::to_string(source.times[k]) + " s)" : "";
    throw InputError(where + ": rotation key " + std::to_string(k) + when +
                     " is all zero or not finite, so it is no rotation at all");
  }
  if (off_unit > 0) {
    if (run.options.strict)
      throw InputError(where + ": " + std::to_string(off_unit) +
                       " rotation key(s) off unit length by more than 1e-3 (first: key " +
                       std::to_string(first_bad) + "); --strict refuses to normalize them");
    run.report.warnings.push_back(describe(doc, a.index, rc) + ": normalized " +
                                  std::to_string(off_unit) +
                                  " rotation key(s) off unit length by more than 1e-3");
  }
  return off_unit;
}

// Stage 1, per channel: the reference (normalized source), the cleaned track (signs continuous
// where a player takes the short arc; resampled with --rate) written as float unless
// compression picks a smaller storage, and the channel's report as read.
void clean_channel(CleanRun& run, AnimationRun& a, std::size_t ri, RotationChannel& rc) {
  RotationTrack& source = a.reference[ri];
  source = rc.track;
  read_stored(run, a, ri, rc);
  ChannelReport cr = report_source(run, a, ri, rc);
  cr.normalized = normalize_source(run, a, rc, source);
  const bool short_arc = source.interpolation != Interpolation::CubicSpline;
  if (run.options.rate_hz && source.interpolation != Interpolation::Step) {
    if (short_arc) cr.flips_fixed = count_flips(source.values);
    rc.track = resample(source, a.grid, run.options.interp);
    rc.track.times = a.grid;           // the same times: one copy for every track
    make_continuous(rc.track.values);  // resample promises it; cheap to be sure
  } else {
    rc.track = source;
    if (short_arc) cr.flips_fixed = make_continuous(rc.track.values);  // the source's flips
    // A long clip's keys are most of the memory: one copy serves as both where it can.
    if (plays_same_up_to_signs(rc.track.values, source.values)) {
      source = RotationTrack{};
      a.reference_is_track[ri] = 1;
    }
  }
  detail::StoredTrack& st = a.stored[ri];
  if (st.keep && !st.usable) st.track = rc.track;  // float keys: the cleaned ones
  // The report measures exactly what is written; compression marks what it compressed.
  rc.encoding = Encoding::Float;
  rc.meshopt_bits = 0;
  rc.compressed_at.clear();
  a.ar.channels.push_back(std::move(cr));
}

// Stage 2: the compression stage (clean_compress.hpp) over the animation's cleaned tracks. Its
// final check samples the whole animation at 1 kHz; an animation longer than that grid can hold
// (uniform_grid's 1e8 samples: 27.8 hours) cannot be checked, so its file is refused.
void compress_stage(CleanRun& run, AnimationRun& a, Animation& anim) {
  if (!run.compress || anim.rotations.empty()) return;
  const double span = double(anim.end) - double(anim.start);
  if (!(span * detail::final_grid_hz(anim) <= 1e8))
    throw InputError(run.doc.path.string() + ": animation " + std::to_string(a.index) + " spans " +
                     std::to_string(span) +
                     " s; the full-pose check samples it at 1 kHz and covers at most 1e8 "
                     "samples (27.8 hours), so it cannot be compressed within a bound");
  // The cleaned tracks move into the stage, which writes its own back (nothing in it reads
  // rc.track): a long clip holds one copy of them, not two.
  std::vector<RotationTrack> cleaned;
  cleaned.reserve(anim.rotations.size());
  for (RotationChannel& rc : anim.rotations) cleaned.push_back(std::move(rc.track));
  std::vector<const RotationTrack*> reference;
  for (std::size_t ri = 0; ri < cleaned.size(); ++ri)
    reference.push_back(a.reference_is_track[ri] ? &cleaned[ri] : &a.reference[ri]);
  detail::AnimationOutcome outcome = detail::compress_animation(
      run.skeleton, anim, cleaned, reference, a.stored, run.node_errors, run.options);
  a.ar.budget_scale = outcome.budget_scale;
  a.ar.budget_evaluations = outcome.evaluations;
  a.errors = std::move(outcome.errors);
  for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri) {
    ChannelReport& cr = a.ar.channels[ri];
    cr.constant = outcome.tracks[ri].constant;
    cr.dropped = outcome.tracks[ri].dropped;
    cr.tolerance_deg = outcome.tracks[ri].tolerance_rad * 180.0 / std::acos(-1.0);
    a.played.push_back(std::move(outcome.tracks[ri].played));
  }
}

// Stage 3: what is written, and its bytes as the writer stores them.
void report_output(CleanRun& run, AnimationRun& a, const Animation& anim) {
  ContentSet anim_out;
  auto count_out = [&](const std::pair<std::string, ContentSet::Parts>& content,
                       std::size_t bytes) {
    const std::string key = ContentSet::key(content.first, content.second);
    if (anim_out.insert(key, content.first, content.second)) a.ar.rotation_bytes_out += bytes;
    if (run.seen_out.insert(key, content.first, content.second))
      run.report.totals.rotation_bytes_out += bytes;
  };
  for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri) {
    const RotationChannel& rc = anim.rotations[ri];
    ChannelReport& cr = a.ar.channels[ri];
    cr.interpolation_out = rc.track.interpolation;
    cr.encoding_out = rc.encoding;
    cr.meshopt_bits = run.options.write.meshopt ? rc.meshopt_bits : 0;
    cr.keys_out = rc.remove ? 0 : rc.track.times.size();
    if (rc.remove) continue;
    const std::size_t values = output_bytes(cr.keys_out, cr.interpolation_out, cr.encoding_out);
    cr.bytes_out = values + 4 * cr.keys_out;
    count_out({"t", {bytes_of(rc.track.times), {}, {}}}, 4 * cr.keys_out);
    count_out(values_content(rc, cr.meshopt_bits), values);
  }
}

// A node over its bound after compression: a warning (the first three per animation).
void warn_over_budget(CleanRun& run, AnimationRun& a, std::size_t v, double mm, double bound) {
  if (++a.ar.nodes_over_budget > 3) return;
  const Document& doc = run.doc;
  run.report.warnings.push_back(
      "animation " + std::to_string(a.index) + ": node " + std::to_string(v) +
      (v < doc.nodes.size() && !doc.nodes[v].name.empty() ? " " + quoted(doc.nodes[v].name) : "") +
      " errs " + std::to_string(mm) + " mm, over its " + std::to_string(bound) +
      " mm budget (resampling, or tracks compression cannot change, exceed it)");
}

// Stage 4: the errors of what is written against the source (the final check's when
// compression ran, measured here otherwise: then every rc.track is still the cleaned track), per
// channel and in the totals.
void report_errors(CleanRun& run, AnimationRun& a, const Animation& anim) {
  if (anim.rotations.empty()) return;
  if (a.errors.empty()) {
    std::vector<const RotationTrack*> ref_ptrs, out_ptrs;
    for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri) {
      ref_ptrs.push_back(a.reference_is_track[ri] ? &anim.rotations[ri].track : &a.reference[ri]);
      out_ptrs.push_back(ri < a.played.size() && a.played[ri] ? &*a.played[ri]
                                                              : &anim.rotations[ri].track);
    }
    // Written tracks that are the reference's own differ only as three.js decodes them (the
    // other players show the reference itself): a proven bound, without sampling.
    const bool own = std::equal(ref_ptrs.begin(), ref_ptrs.end(), out_ptrs.begin());
    std::optional<std::vector<NodeError>> bound;
    if (own && run.options.player == Player::Slerp)
      bound = detail::bound_decoded_play(run.skeleton, anim, out_ptrs, run.options.shell_mm,
                                         run.options.jobs);
    a.ar.errors_bounded = bound.has_value();
    if (bound) {
      a.errors = std::move(*bound);
    } else {
      MeasureOptions mo;
      mo.shell_mm = run.options.shell_mm;
      mo.subdivisions = std::max(4, run.options.measure_subdivisions);
      mo.jobs = run.options.jobs;
      a.errors = detail::measure_for_player(run.skeleton, anim, ref_ptrs, out_ptrs, mo,
                                            run.options.player);
    }
  }
  const std::vector<NodeError>& errors = a.errors;
  const std::vector<double> bound =
      detail::node_bounds_mm(errors.size(), run.options.max_error_mm, run.node_errors);
  for (std::size_t v = 0; run.compress && v < errors.size(); ++v)
    if (errors[v].max_object_mm > bound[v])
      warn_over_budget(run, a, v, errors[v].max_object_mm, bound[v]);
  for (ChannelReport& cr : a.ar.channels) {
    if (cr.node < 0 || static_cast<std::size_t>(cr.node) >= errors.size()) continue;
    cr.max_angle_deg = errors[static_cast<std::size_t>(cr.node)].max_angle_deg;
    cr.max_object_mm = errors[static_cast<std::size_t>(cr.node)].max_object_mm;
  }
  Totals& totals = run.report.totals;
  for (const NodeError& e : errors) {
    totals.max_angle_deg = std::max(totals.max_angle_deg, e.max_angle_deg);
    totals.max_object_mm = std::max(totals.max_object_mm, e.max_object_mm);
  }
}

void add_totals(Totals& totals, const AnimationReport& ar) {
  totals.nodes_over_budget += ar.nodes_over_budget;
  for (const ChannelReport& cr : ar.channels) {
    totals.channels += 1;
    totals.keys_in += cr.keys_in;
    totals.keys_out += cr.keys_out;
    totals.flips_fixed += cr.flips_fixed;
    totals.normalized += cr.normalized;
  }
}

}  // namespace

CleanReport clean_document(Document& doc, const CleanOptions& options) {
  check_options(options);
  CleanReport report;
  report.input = doc.path.string();
  report.options = options;
  report.repairs = doc.repairs;
  report.warnings = doc.warnings;
  CleanRun run{doc, options, report, make_skeleton(doc), false, {}, {}, {}, {}};
  run.compress = compresses(options);
  if (run.compress) {
    run.budget = detail::budget_key(options);
    run.node_errors = resolve_joints(doc, options, report.warnings);
  }
  for (std::size_t ai = 0; ai < doc.animations.size(); ++ai) {
    Animation& anim = doc.animations[ai];
    AnimationRun a;
    a.index = ai;
    a.ar.index = static_cast<int>(ai);
    a.ar.name = anim.name;
    a.ar.duration = anim.end - anim.start;
    a.reference.resize(anim.rotations.size());
    a.reference_is_track.assign(anim.rotations.size(), 0);
    a.stored.resize(anim.rotations.size());
    if (options.rate_hz) a.grid = uniform_grid(anim.start, anim.end, *options.rate_hz);
    for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri)
      clean_channel(run, a, ri, anim.rotations[ri]);
    compress_stage(run, a, anim);
    report_output(run, a, anim);
    report_errors(run, a, anim);
    add_totals(report.totals, a.ar);
    report.animations.push_back(std::move(a.ar));
  }
  report.totals.animations = report.animations.size();
  // The totals are a bound only when every animation's are (a measured maximum is a grid's).
  bool any = false, all = true;
  for (const AnimationReport& ar : report.animations) {
    if (ar.channels.empty()) continue;
    any = any || ar.errors_bounded;
    all = all && ar.errors_bounded;
  }
  report.totals.errors_bounded = any && all;
  return report;
}

namespace {

// True when `a` and `b` name the same file (or would, once `b` is created).
bool same_file(const fs::path& a, const fs::path& b) {
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) {
    bool eq = fs::equivalent(a, b, ec);
    if (!ec) return eq;
  }
  fs::path ca = fs::weakly_canonical(a, ec);
  if (ec) ca = fs::absolute(a).lexically_normal();
  fs::path cb = fs::weakly_canonical(b, ec);
  if (ec) cb = fs::absolute(b).lexically_normal();
  return ca == cb;
}

// Whether the JSON of a GLB the writer made names EXT_meshopt_compression (it declares the
// extension only where some stream shrank).
bool glb_uses_meshopt(const std::vector<std::uint8_t>& glb) {
  return detail::parse_glb(glb).json.find("\"EXT_meshopt_compression\"") != std::string_view::npos;
}

// --meshopt where the extension does not pay: the file written without it, from the same keys
// (a filtered track stored as the 16-bit keys a player decodes from it, so what was measured
// is what is stored), is compared with the file written with it, and the smaller one kept. On
// small files the extension's own JSON and the streams' headers can outweigh what they save.
// `bytes` receives the size (as a GLB) of what the returned options write.
WriteOptions smaller_of_meshopt_or_plain(Document& doc, CleanReport& report, WriteOptions wo,
                                         std::size_t& bytes) {
  const std::size_t with = write_glb_to_memory(doc, wo).size();
  struct Filtered {
    RotationChannel* channel;
    RotationTrack written;
    int bits;
  };
  std::vector<Filtered> filtered;
  for (Animation& anim : doc.animations)
    for (RotationChannel& rc : anim.rotations)
      if (rc.meshopt_bits > 0 && !rc.remove) {
        filtered.push_back({&rc, rc.track, rc.meshopt_bits});
        rc.track.values = meshopt_quat_roundtrip(rc.track.values, rc.meshopt_bits);
        rc.meshopt_bits = 0;
      }
  WriteOptions plain = wo;
  plain.meshopt = false;
  const std::size_t without = write_glb_to_memory(doc, plain).size();
  if (without < with) {
    for (AnimationReport& ar : report.animations)
      for (ChannelReport& cr : ar.channels) cr.meshopt_bits = 0;
    report.warnings.push_back("--meshopt: the file is smaller without EXT_meshopt_compression (" +
                              std::to_string(without) + " bytes against " + std::to_string(with) +
                              "): written without it, from the same keys");
    bytes = without;
    return plain;
  }
  for (Filtered& f : filtered) {  // the extension pays: as it was
    f.channel->track = std::move(f.written);
    f.channel->meshopt_bits = f.bits;
  }
  bytes = with;
  return wo;
}

}  // namespace

CleanReport clean_file(const fs::path& in, const fs::path& out, const CleanOptions& options,
                       bool in_place) {
  const auto start = std::chrono::steady_clock::now();
  check_options(options);
  if (!in_place && same_file(in, out))
    throw UsageError("the output " + out.string() +
                     " is the input file: choose another -o, or pass --in-place to rewrite it");
  LoadOptions load_options;
  load_options.strict = options.strict;
  load_options.keep_rotation_bytes = false;  // the tracks hold them; only the writer reads on
  Document doc = load(in, load_options);
  // --meshopt chooses keys for the filter; a plain clean may still store fewer bytes in all
  // (the extension's JSON and stream headers, keys chosen by their uncompressed size): both are
  // made, the plain one written with and without the extension, and the smallest file written.
  std::optional<Document> plain_doc;
  if (options.write.meshopt) plain_doc = doc;
  CleanReport report = clean_document(doc, options);
  WriteOptions wo = options.write;
  if (plain_doc) {
    std::size_t chosen = 0;
    wo = smaller_of_meshopt_or_plain(doc, report, wo, chosen);
    CleanOptions po = options;
    po.write.meshopt = false;
    CleanReport plain_report = clean_document(*plain_doc, po);
    const std::size_t plain = write_glb_to_memory(*plain_doc, po.write).size();
    // The plain clean's keys may still gain from the extension on the rest of the animation
    // data (its streams without a filter are lossless): three files, the smallest written.
    const std::vector<std::uint8_t> packed_glb = write_glb_to_memory(*plain_doc, options.write);
    const std::size_t packed = packed_glb.size();
    if (std::min(plain, packed) < chosen) {
      const bool packed_wins = packed < plain;
      doc = std::move(*plain_doc);
      report = std::move(plain_report);
      wo = packed_wins ? options.write : po.write;
      // The writer drops the extension when no stream shrinks (the views stay laid out as for
      // it, which can still save JSON).
      const char* how = packed_wins && glb_uses_meshopt(packed_glb)
                            ? "): its keys written with EXT_meshopt_compression, unfiltered"
                            : "): written without EXT_meshopt_compression";
      report.warnings.push_back(
          std::string("--meshopt: a clean without the QUATERNION filter stores less (") +
          std::to_string(std::min(plain, packed)) + " bytes against " + std::to_string(chosen) +
          how);
    }
  }
  write(doc, out, wo);
  report.input = in.string();
  report.output = out.string();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace rotclean
