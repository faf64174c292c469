// Quantization of rotation outputs to glTF's normalized integers, and the choice per track of
// the smallest encoding whose error still fits the budget.
//
// Promise: codes decode exactly as glTF 2.0 defines (3.11, animations): signed short
// f = max(c / 32767, -1), signed byte f = max(c / 127, -1); the plain encoder is round(f * s).
// The track quantizer does better than plain rounding: per key it searches the neighbouring
// codes (floor / ceil of each component, one step further for bytes) and keeps the one that
// minimizes the angle of the decoded key, normalized as a player would, to the source key, plus
// what a player that does not normalize (three.js) adds: the matrix of a key q is
// I + |q|^2 (R - I), which moves points ||q|^2 - 1| 2 sin(theta / 2) per unit distance for a key
// turning by theta (playback.hpp: length_distortion). Subject to
//  - unit length within the Khronos validator's tolerance: glTF-Validator reports
//    ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION (an error) when
//    |sqrt(sum of decoded components^2) - 1| > 0.00769 (errors.dart: "slightly greater than
//    the maximum error from signed 8-bit quantization"); plain rounding to bytes can exceed it;
//  - the sign of the dot product of consecutive decoded keys equals the source pair's, with a
//    magnitude a float player cannot misread: that sign alone decides the direction a short-arc
//    player turns, and rounding near 180 degrees could flip it.
// A key with no such code fails the encoding, and choose_encoding moves to a wider one.
// decode(c) * s rounds back to c exactly, so a writer that stores round(v * s) of the decoded
// values reproduces the chosen codes.
#pragma once
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "rotclean/reduce.hpp"
#include "rotclean/track.hpp"

namespace rotclean {

struct CompressMemo;

std::int16_t encode_snorm16(float f);  // round(f * 32767), clamped to [-32767, 32767]
std::int8_t encode_snorm8(float f);    // round(f * 127), clamped to [-127, 127]
float decode_snorm16(std::int16_t c);  // max(c / 32767, -1)
float decode_snorm8(std::int8_t c);    // max(c / 127, -1)

// The validator's unit-length tolerance for rotation outputs (glTF-Validator 2.0.0-dev.3.x).
inline constexpr double kValidatorUnitLengthTolerance = 0.00769;

// Worst rotation angle (radians) between a unit key and its plainly rounded, normalized
// encoding: every component off by half a step, 2 asin(2 * 0.5 / s). 0 for Float. The code
// search never exceeds it either (for shorts, plain rounding is always among its candidates).
double quantization_error_bound(Encoding encoding);

enum class QuantizeMode { Auto, Float, Int16, Int8 };
const char* to_string(QuantizeMode mode);  // "auto", "float", "16", "8"

// The encodings a mode tries, in order: Auto and Int8 from the smallest up, Int16 then Float,
// Float alone. A forced mode keeps the first that fits; Auto keeps the smallest output.
std::vector<Encoding> encodings_to_try(QuantizeMode mode);

struct QuantizeOptions {
  double tolerance_rad = 1e-3;       // max angle between a decoded key and its source key
  double length_tolerance = 0.0075;  // |decoded length - 1|, inside the validator's 0.00769
  double min_dot = 1e-5;             // |dot| of consecutive decoded keys (a float dot errs ~2e-7)
  // Optional whole-track test on the decoded keys (e.g. max_angle_error against the source on
  // the dense grid <= the remaining budget). An encoding is used only when it returns true.
  std::function<bool(std::span<const glm::quat> decoded)> accept;
};

struct QuantizedTrack {
  Encoding encoding = Encoding::Float;
  // What a player reads: the decoded components (not normalized), one quaternion per key. For
  // Float, the input values unchanged.
  std::vector<glm::quat> decoded;
  std::vector<std::int16_t> codes;  // 4 per key in glTF order x, y, z, w; empty for Float
  double max_angle_rad = 0.0;       // largest decoded-key angle error (the stated error)
  double max_length_error = 0.0;    // largest |decoded length - 1|
  bool accepted = true;             // false only for Float when `accept` refused it
};

// Encodes unit keys with one integer encoding (Int16 or Int8). nullopt when some key has no
// code within options (angle, length, sign), or `accept` refuses the result.
std::optional<QuantizedTrack> quantize_keys(std::span<const glm::quat> values, Encoding encoding,
                                            const QuantizeOptions& options);

// Auto tries Int8, Int16, then Float; a forced mode tries that encoding, then wider ones (the
// error bound always holds). Float is the last resort and always returned.
QuantizedTrack choose_encoding(std::span<const glm::quat> values, QuantizeMode mode,
                               const QuantizeOptions& options);

// Reduction and quantization of one track within one budget, the way the pipeline runs them.
// Quantization error counts in the budget, and the two compete for it: bytes leave room for
// fewer removed keys than shorts. For each encoding the mode allows, reduce within the budget
// less that encoding's bound (nothing when the bound exceeds the budget), quantize, and keep the
// candidate only if its decoded keys, played
// against the source on the dense grid (max_angle_error, with the player asked), fit the whole
// budget; the smallest output wins (values plus float times: 4 + 4, 8 or 16 bytes per key).
struct CompressOptions {
  ReduceOptions reduce;  // tolerance_rad is the track's whole budget; player and grid apply
  QuantizeMode mode = QuantizeMode::Auto;
  bool reduce_keys = true;  // false (--no-reduce): keep every key, only quantize
  // Optional: what earlier calls on the same track learnt (compress_memo.hpp); the result is
  // the same with or without it. Used only when reduce.check is empty.
  CompressMemo* memo = nullptr;
  // Optional, QuantizeMode::Auto only: per encoding (indexed by Encoding), the most bytes
  // (values + times) a result in it may store to be of use to the caller; 0: no limit. See
  // CompressedTrack::limit. Reductions whose key count alone puts them over are not searched.
  std::array<std::size_t, 3> max_bytes{};
};

// What a call with CompressOptions::max_bytes returns.
enum class LimitOutcome {
  Within,  // the unlimited call's result, which is within its encoding's limit
  Over,    // the unlimited call's result is over its encoding's limit; `bytes` is a lower bound
           // on what it stores, and nothing else is set
};

struct CompressedTrack {
  std::vector<float> times;
  std::vector<glm::quat> values;  // what to write: decoded components (Float: unit keys)
  Encoding encoding = Encoding::Float;
  std::vector<std::int16_t> codes;  // x, y, z, w per key for Int16 / Int8
  bool constant = false;
  std::size_t inserted = 0;    // half-turn midpoints (see reduce)
  double max_angle_rad = 0.0;  // measured: written keys against the source, dense grid
  std::size_t bytes = 0;       // output values + times
  LimitOutcome limit = LimitOutcome::Within;  // with CompressOptions::max_bytes
};

std::size_t encoded_bytes(std::size_t keys, Encoding encoding);  // keys * (4 + value size)

CompressedTrack compress_track(std::span<const float> times, std::span<const glm::quat> values,
                               const CompressOptions& options);

}  // namespace rotclean
