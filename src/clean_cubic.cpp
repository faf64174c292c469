// CUBICSPLINE rotation tracks in the compression stage (see clean_tracks.hpp): their keys stay
// (a spline's keys are not removed here), and their values and tangents may be stored in
// normalized integers. glTF allows any rotation output type for every interpolation; a tangent
// beyond [-1, 1] cannot be stored normalized, so such a track stays float.
//
// What a player shows of a decoded spline: between keys the Hermite curve of the decoded values
// and tangents, normalized (the spec; three.js's GLTFCubicSplineQuaternionInterpolant); before
// the first key and from the last key on, the stored value itself, not normalized (three.js's
// copySampleValue_), so the length distortion of the first and last values counts there.
#include <algorithm>
#include <cmath>
#include <vector>

#include "clean_tracks.hpp"
#include "rotclean/playback.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/quat.hpp"
#include "rotclean/sample.hpp"

namespace rotclean::detail {
namespace {

constexpr int kCubicSubdivisions = 8;  // points between keys: a spline can peak anywhere

float round_trip(float v, Encoding enc) {
  return enc == Encoding::Int8 ? decode_snorm8(encode_snorm8(v))
                               : decode_snorm16(encode_snorm16(v));
}

glm::quat round_trip(const glm::quat& q, Encoding enc) {
  glm::quat out;
  for (int i = 0; i < 4; ++i) out[i] = round_trip(q[i], enc);
  return out;
}

bool fits_normalized(const std::vector<glm::quat>& qs) {
  for (const glm::quat& q : qs)
    for (int i = 0; i < 4; ++i)
      if (!(std::abs(q[i]) <= 1.0f)) return false;
  return true;
}

// The decoded track, or false when some value would not pass the validator's unit length.
bool quantize_cubic(const RotationTrack& src, Encoding enc, RotationTrack& out) {
  out = src;
  for (std::vector<glm::quat>* v : {&out.values, &out.in_tangents, &out.out_tangents})
    for (glm::quat& q : *v) q = round_trip(q, enc);
  for (const glm::quat& q : out.values) {
    const double len =
        std::sqrt(glm::dot(glm::dvec4(q.x, q.y, q.z, q.w), glm::dvec4(q.x, q.y, q.z, q.w)));
    if (!(std::abs(len - 1.0) <= kValidatorUnitLengthTolerance)) return false;
  }
  return true;
}

// Largest angle between the two splines as a player shows them (every key and
// kCubicSubdivisions points between), plus the end values' length distortion.
double cubic_error(const RotationTrack& src, const RotationTrack& cand) {
  double worst = 0.0;
  auto at = [&](float t) {
    worst = std::max(worst, angle_rad(sample(src, t, Blend::Slerp), sample(cand, t, Blend::Slerp)));
  };
  for (std::size_t k = 0; k < src.times.size(); ++k) {
    at(src.times[k]);
    if (k + 1 == src.times.size()) break;
    const double a = src.times[k], b = src.times[k + 1];
    for (int s = 1; s <= kCubicSubdivisions; ++s)
      at(static_cast<float>(a + (b - a) * s / (kCubicSubdivisions + 1)));
  }
  return worst +
         std::max(length_distortion(cand.values.front()), length_distortion(cand.values.back()));
}

}  // namespace

Candidate compress_cubic(const RotationTrack& src, double tol, const CleanOptions& o) {
  Candidate c;
  c.write = src;
  c.encoding = Encoding::Float;
  if (src.values.empty() || src.values.size() != src.times.size() ||
      src.in_tangents.size() != src.times.size() || src.out_tangents.size() != src.times.size() ||
      !fits_normalized(src.values) || !fits_normalized(src.in_tangents) ||
      !fits_normalized(src.out_tangents))
    return c;
  // Auto tries the smallest encoding first; a forced one stops at the first that fits.
  for (Encoding enc : encodings_to_try(o.quantize)) {
    if (enc == Encoding::Float) break;
    RotationTrack q;
    if (!quantize_cubic(src, enc, q) || !(cubic_error(src, q) <= tol)) continue;
    c.write = std::move(q);
    c.encoding = enc;
    break;
  }
  return c;
}

}  // namespace rotclean::detail
