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
#include <chrono>
#include <cmath>
#include <string>
#include <system_error>

#include "rotclean/error.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"
#include "rotclean/skeleton.hpp"

namespace rotclean {
namespace fs = std::filesystem;

namespace {

constexpr double kUnitTolerance = 1e-3;  // |length - 1| above this counts as "normalized"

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
std::size_t first_off_unit(const std::vector<glm::quat>& keys) {
  for (std::size_t i = 0; i < keys.size(); ++i) {
    const glm::quat& q = keys[i];
    double len =
        std::sqrt(double(q.x) * q.x + double(q.y) * q.y + double(q.z) * q.z + double(q.w) * q.w);
    if (std::abs(len - 1.0) > kUnitTolerance) return i;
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
}

}  // namespace

CleanReport clean_document(Document& doc, const CleanOptions& options) {
  check_options(options);
  CleanReport report;
  report.input = doc.path.string();
  report.options = options;
  report.repairs = doc.repairs;
  report.warnings = doc.warnings;

  const Skeleton skeleton = make_skeleton(doc);
  MeasureOptions measure_options;
  measure_options.shell_mm = options.shell_mm;
  measure_options.subdivisions = std::max(4, options.measure_subdivisions);
  measure_options.reference_blend = Blend::Slerp;  // the source as a glTF player plays it
  measure_options.candidate_blend = Blend::Slerp;  // and so is the output played

  for (std::size_t ai = 0; ai < doc.animations.size(); ++ai) {
    Animation& anim = doc.animations[ai];
    AnimationReport ar;
    ar.index = static_cast<int>(ai);
    ar.name = anim.name;
    ar.duration = anim.end - anim.start;

    // reference[i]: channel i's source keys normalized, signs as written.
    std::vector<RotationTrack> reference(anim.rotations.size());
    std::vector<float> grid;
    if (options.rate_hz) grid = uniform_grid(anim.start, anim.end, *options.rate_hz);

    for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri) {
      RotationChannel& rc = anim.rotations[ri];
      RotationTrack& source = reference[ri];
      source = rc.track;

      ChannelReport cr;
      cr.animation = static_cast<int>(ai);
      cr.channel = rc.channel;
      cr.node = rc.node;
      if (rc.node >= 0 && static_cast<std::size_t>(rc.node) < doc.nodes.size()) {
        cr.node_name = doc.nodes[static_cast<std::size_t>(rc.node)].name;
        cr.is_joint = doc.nodes[static_cast<std::size_t>(rc.node)].is_joint;
      }
      cr.interpolation_in = source.interpolation;
      cr.keys_in = source.times.size();

      const std::size_t first_bad = first_off_unit(source.values);
      NormalizeResult nr = normalize_keys(source.values);
      if (nr.bad_key) {
        const std::size_t k = *nr.bad_key;
        std::string when =
            k < source.times.size() ? " (t = " + std::to_string(source.times[k]) + " s)" : "";
        throw InputError(doc.path.string() + ": " + describe(doc, ai, rc) + ": rotation key " +
                         std::to_string(k) + when +
                         " is all zero or not finite, so it is no rotation at all");
      }
      if (nr.off_unit > 0) {
        if (options.strict)
          throw InputError(doc.path.string() + ": " + describe(doc, ai, rc) + ": " +
                           std::to_string(nr.off_unit) +
                           " rotation key(s) off unit length by more than 1e-3 (first: key " +
                           std::to_string(first_bad) + "); --strict refuses to normalize them");
        report.warnings.push_back(describe(doc, ai, rc) + ": normalized " +
                                  std::to_string(nr.off_unit) +
                                  " rotation key(s) off unit length by more than 1e-3");
      }
      cr.normalized = nr.off_unit;

      const bool short_arc = source.interpolation != Interpolation::CubicSpline;
      if (short_arc) cr.flips_fixed = count_flips(source.values);

      if (options.rate_hz && source.interpolation != Interpolation::Step) {
        rc.track = resample(source, grid, options.interp);
        make_continuous(rc.track.values);  // resample promises it; cheap to be sure
      } else {
        rc.track = source;
        if (short_arc) make_continuous(rc.track.values);
      }
      // Written as float: the report measures exactly what is written (quantized storage is
      // the compression work's choice, made after cleaning).
      rc.encoding = Encoding::Float;
      cr.interpolation_out = rc.track.interpolation;
      cr.keys_out = rc.track.times.size();
      ar.channels.push_back(std::move(cr));
    }

    if (!anim.rotations.empty()) {
      std::vector<const RotationTrack*> ref_ptrs, out_ptrs;
      for (std::size_t ri = 0; ri < anim.rotations.size(); ++ri) {
        ref_ptrs.push_back(&reference[ri]);
        out_ptrs.push_back(&anim.rotations[ri].track);
      }
      const std::vector<NodeError> errors =
          measure(skeleton, anim, ref_ptrs, out_ptrs, measure_options);
      for (ChannelReport& cr : ar.channels) {
        if (cr.node < 0 || static_cast<std::size_t>(cr.node) >= errors.size()) continue;
        cr.max_angle_deg = errors[static_cast<std::size_t>(cr.node)].max_angle_deg;
        cr.max_object_mm = errors[static_cast<std::size_t>(cr.node)].max_object_mm;
      }
      for (const NodeError& e : errors) {
        report.totals.max_angle_deg = std::max(report.totals.max_angle_deg, e.max_angle_deg);
        report.totals.max_object_mm = std::max(report.totals.max_object_mm, e.max_object_mm);
      }
    }

    for (const ChannelReport& cr : ar.channels) {
      report.totals.channels += 1;
      report.totals.keys_in += cr.keys_in;
      report.totals.keys_out += cr.keys_out;
      report.totals.flips_fixed += cr.flips_fixed;
      report.totals.normalized += cr.normalized;
    }
    report.animations.push_back(std::move(ar));
  }
  report.totals.animations = report.animations.size();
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
  Document doc = load(in, load_options);
  CleanReport report = clean_document(doc, options);
  write(doc, out, options.write);
  report.input = in.string();
  report.output = out.string();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace rotclean
