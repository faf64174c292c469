// Normalized-integer rotation outputs: glTF's exact decode, a neighbour-code search per key that
// keeps unit length (validator) and the direction of every pair, and the per-track choice of
// encoding.
#include "rotclean/quantize.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "content_set.hpp"
#include "packed_keys.hpp"
#include "quantize_search.hpp"
#include "reduce_math.hpp"
#include "rotclean/playback.hpp"

namespace rotclean {

using namespace reduce_detail;

namespace {

template <int Scale>
int encode_plain(float f) {
  const double c = std::round(static_cast<double>(f) * Scale);
  return static_cast<int>(std::clamp(c, -static_cast<double>(Scale), static_cast<double>(Scale)));
}

// glTF: f = max(c / s, -1), in float as a player computes it.
float decode(int c, int scale) {
  return std::max(static_cast<float>(c) / static_cast<float>(scale), -1.0f);
}

glm::dquat decoded_d(const std::array<int, 4>& c, int scale) {
  glm::dquat q;
  q.x = decode(c[0], scale);
  q.y = decode(c[1], scale);
  q.z = decode(c[2], scale);
  q.w = decode(c[3], scale);
  return q;
}

}  // namespace

std::int16_t encode_snorm16(float f) { return static_cast<std::int16_t>(encode_plain<32767>(f)); }
std::int8_t encode_snorm8(float f) { return static_cast<std::int8_t>(encode_plain<127>(f)); }
float decode_snorm16(std::int16_t c) { return decode(c, 32767); }
float decode_snorm8(std::int8_t c) { return decode(c, 127); }

double quantization_error_bound(Encoding encoding) {
  switch (encoding) {
    case Encoding::Float:
      return 0.0;
    case Encoding::Int16:
      return 2.0 * std::asin(2.0 * 0.5 / 32767.0);
    case Encoding::Int8:
      return 2.0 * std::asin(2.0 * 0.5 / 127.0);
  }
  return 0.0;
}

const char* to_string(QuantizeMode mode) {
  switch (mode) {
    case QuantizeMode::Auto:
      return "auto";
    case QuantizeMode::Float:
      return "float";
    case QuantizeMode::Int16:
      return "16";
    case QuantizeMode::Int8:
      return "8";
  }
  return "?";
}

namespace {

// The best code for one key among floor / ceil of each component widened by `extra` steps.
struct KeyCode {
  std::array<int, 4> code{};
  glm::dquat decoded{1.0, 0.0, 0.0, 0.0};
  double angle = std::numeric_limits<double>::infinity();
  double score = std::numeric_limits<double>::infinity();
  double len_err = 0.0;
  bool excluded = false;  // the previous-key filter refused some code
};

struct KeySearch {
  int scale;
  double bound;  // quantization_error_bound: never exceeded
  const QuantizeOptions& options;

  // `prev` (decoded) and `sign` (the source pair's direction) when the key has a predecessor.
  KeyCode best(const glm::dquat& src, const glm::dquat* prev, double sign, int extra) const {
    const double f[4] = {src.x, src.y, src.z, src.w};
    std::array<std::array<int, 4>, 4> per{};  // candidate codes per component
    std::array<int, 4> count{};
    for (int i = 0; i < 4; ++i) {
      const double base = f[i] * scale;
      const int lo = static_cast<int>(std::floor(base)) - extra;
      const int hi = static_cast<int>(std::ceil(base)) + extra;
      for (int c = lo; c <= hi && count[i] < 4; ++c)
        if (c >= -scale && c <= scale) per[i][count[i]++] = c;
    }
    // A player that applies the key without normalizing moves points by ||q|^2 - 1| |R - I|
    // besides the angle error (playback.hpp); |R - I| is the source key's 2 sin(theta / 2).
    const double lever =
        2.0 * std::min(1.0, std::sqrt(src.x * src.x + src.y * src.y + src.z * src.z));
    KeyCode out;
    for (int a = 0; a < count[0]; ++a)
      for (int b = 0; b < count[1]; ++b)
        for (int d = 0; d < count[2]; ++d)
          for (int e = 0; e < count[3]; ++e) {
            const std::array<int, 4> c = {per[0][a], per[1][b], per[2][d], per[3][e]};
            const glm::dquat dec = decoded_d(c, scale);
            const double len = std::sqrt(glm::dot(dec, dec));
            const double len_err = std::abs(len - 1.0);
            if (len_err > options.length_tolerance) continue;
            if (prev && sign * glm::dot(*prev, dec) < options.min_dot) {
              out.excluded = true;
              continue;
            }
            const double angle = angle_between(src, dec * (1.0 / len));
            if (angle > bound) continue;  // keep quantization_error_bound's promise
            // Both move a point at unit distance: weigh the distortion like an angle.
            const double score = angle + std::abs(len * len - 1.0) * lever;
            if (score < out.score) out = {c, dec, angle, score, len_err, out.excluded};
          }
    return out;
  }

  // The search's result for `src` when a search over the same key with no code refused by the
  // previous-key filter chose `c`: every other code scores no better (ties go to the earlier
  // one, and c was the first best), so c is the best here too if it passes this key's filter.
  // Returns false when it does not (the caller searches).
  bool reuse(const std::array<int, 4>& c, const glm::dquat& src, const glm::dquat* prev,
             double sign, KeyCode& out) const {
    const glm::dquat dec = decoded_d(c, scale);
    const double len = std::sqrt(glm::dot(dec, dec));
    if (prev && sign * glm::dot(*prev, dec) < options.min_dot) return false;
    const double lever =
        2.0 * std::min(1.0, std::sqrt(src.x * src.x + src.y * src.y + src.z * src.z));
    const double angle = angle_between(src, dec * (1.0 / len));
    out = {c, dec, angle, angle + std::abs(len * len - 1.0) * lever, std::abs(len - 1.0), false};
    return true;
  }
};

}  // namespace

std::vector<Encoding> encodings_to_try(QuantizeMode mode) {
  switch (mode) {
    case QuantizeMode::Auto:
    case QuantizeMode::Int8:
      return {Encoding::Int8, Encoding::Int16, Encoding::Float};
    case QuantizeMode::Int16:
      return {Encoding::Int16, Encoding::Float};
    case QuantizeMode::Float:
      break;
  }
  return {Encoding::Float};
}

namespace {

int scale_of(Encoding e) { return e == Encoding::Int8 ? 127 : 32767; }
int extra_of(Encoding e) { return e == Encoding::Int8 ? 1 : 0; }

// KeySearch::best's lowest code tried for each component of the key searched.
inline std::array<int, 4> lowest_codes(const glm::quat& searched, Encoding e) {
  const glm::dquat src = normalized(to_d(searched));
  const double f[4] = {src.x, src.y, src.z, src.w};
  std::array<int, 4> lo{};
  for (int i = 0; i < 4; ++i)
    lo[i] = static_cast<int>(std::floor(f[i] * scale_of(e))) - extra_of(e);
  return lo;
}

}  // namespace

std::uint16_t detail::pack_code(const std::array<int, 4>& code, const glm::quat& searched,
                                Encoding e) {
  const std::array<int, 4> lo = lowest_codes(searched, e);
  std::uint16_t p = 0;
  for (int i = 0; i < 4; ++i) {
    const int offset = code[i] - lo[i];
    if (offset < 0 || offset > 3)
      throw std::logic_error("pack_code: a code the search never tries");
    p = static_cast<std::uint16_t>(p | offset << (2 * i));
  }
  return p;
}

std::array<int, 4> detail::unpack_code(std::uint16_t packed, const glm::quat& searched,
                                       Encoding e) {
  std::array<int, 4> c = lowest_codes(searched, e);
  for (int i = 0; i < 4; ++i) c[i] += packed >> (2 * i) & 3;
  return c;
}

void detail::unpack_codes(std::span<const std::uint16_t> packed,
                          std::span<const glm::quat> searched, Encoding e,
                          std::span<std::int16_t> codes, std::span<glm::quat> decoded) {
  const int scale = scale_of(e);
  for (std::size_t k = 0; k < packed.size(); ++k) {
    const std::array<int, 4> lo = lowest_codes(searched[k], e);
    float f[4];
    for (int i = 0; i < 4; ++i) {
      const int c = lo[i] + (packed[k] >> (2 * i) & 3);
      codes[4 * k + static_cast<std::size_t>(i)] = static_cast<std::int16_t>(c);
      f[i] = decode(c, scale);
    }
    decoded[k].x = f[0];
    decoded[k].y = f[1];
    decoded[k].z = f[2];
    decoded[k].w = f[3];
  }
}

glm::quat detail::PackedKeys::key(std::size_t k) const {
  const std::uint16_t p = (*codes)[k];
  glm::quat searched = unit ? to_f(normalized(to_d(source[k]))) : source[k];
  if (p & kPackedFlip) searched = -searched;
  const std::array<int, 4> lo = lowest_codes(searched, encoding);
  const int scale = scale_of(encoding);
  glm::quat q;
  q.x = decode(lo[0] + (p & 3), scale);
  q.y = decode(lo[1] + (p >> 2 & 3), scale);
  q.z = decode(lo[2] + (p >> 4 & 3), scale);
  q.w = decode(lo[3] + (p >> 6 & 3), scale);
  return q;
}

void detail::PackedKeys::keys(std::size_t first, std::span<glm::quat> out) const {
  for (std::size_t j = 0; j < out.size(); ++j) out[j] = key(first + j);
}

std::vector<glm::quat> detail::PackedKeys::keys() const {
  std::vector<glm::quat> out(size());
  keys(0, out);
  return out;
}

std::optional<detail::PackedKeys> detail::packed_keys(
    std::shared_ptr<const std::vector<std::uint16_t>> codes, std::span<const glm::quat> source,
    bool unit, Encoding e, std::span<const glm::quat> decoded) {
  if (!codes || e == Encoding::Float || codes->size() != decoded.size() ||
      source.size() != decoded.size())
    return std::nullopt;
  PackedKeys p{std::move(codes), source, unit, e, values_fingerprint(decoded)};
  if (!packed_equals(p, decoded)) return std::nullopt;
  return p;
}

bool detail::packed_equals(const PackedKeys& packed, std::span<const glm::quat> keys) {
  if (packed.size() != keys.size()) return false;
  std::array<glm::quat, 256> window;
  for (std::size_t k = 0; k < keys.size(); k += window.size()) {
    const std::span<glm::quat> decoded(window.data(), std::min(window.size(), keys.size() - k));
    packed.keys(k, decoded);
    if (!same_bytes(std::span<const glm::quat>(decoded), keys.subspan(k, decoded.size())))
      return false;
  }
  return true;
}

glm::quat detail::KnownCodes::searched(std::size_t i) const {
  const glm::quat u = to_f(normalized(to_d(source[i])));
  return codes[i] & kPackedNegated ? -u : u;
}

namespace {

// Whether key k of `values` is a key the known search saw, with the same value, and chose its
// code with nothing refused by the previous-key filter. The superset's keys are the source's
// made unit (as reduce makes them) with signs chained; the sign is read off the known code,
// which lies within a degree of its key.
bool reusable(const detail::KnownCodes& known, std::span<const glm::quat> values, std::size_t k) {
  if (k >= known.index.size()) return false;
  const std::size_t i = known.index[k];
  if (i >= known.source.size() || i >= known.codes.size() ||
      !(known.codes[i] & detail::kPackedFree))
    return false;
  const glm::quat u = to_f(normalized(to_d(known.source[i])));
  if (!(u == values[k]) && !(-u == values[k])) return false;
  const std::array<int, 4> c = known.code(i);
  const double dot = c[0] * double(values[k].x) + c[1] * double(values[k].y) +
                     c[2] * double(values[k].z) + c[3] * double(values[k].w);
  return dot > 0.0;
}

}  // namespace

std::optional<QuantizedTrack> detail::quantize_search(std::span<const glm::quat> values,
                                                      Encoding encoding,
                                                      const QuantizeOptions& options,
                                                      double& failed_angle, const KnownCodes* known,
                                                      std::vector<std::uint8_t>* free) {
  if (encoding == Encoding::Float) return std::nullopt;
  const int scale = encoding == Encoding::Int16 ? 32767 : 127;
  // Bytes are coarse enough that a code one step past floor / ceil is sometimes the only one
  // with unit length or the right sign; shorts always have one among floor / ceil.
  const int extra = encoding == Encoding::Int8 ? 1 : 0;
  const KeySearch search{scale, quantization_error_bound(encoding), options};
  QuantizedTrack out;
  out.encoding = encoding;
  out.decoded.reserve(values.size());
  out.codes.reserve(4 * values.size());
  glm::dquat prev_src(1.0, 0.0, 0.0, 0.0), prev_dec(1.0, 0.0, 0.0, 0.0);
  for (std::size_t k = 0; k < values.size(); ++k) {
    const glm::dquat src = normalized(to_d(values[k]));
    // The source pair's direction: a player negates the second key only when dot < 0.
    const double sign = k == 0 || glm::dot(prev_src, src) >= 0.0 ? 1.0 : -1.0;
    const glm::dquat* prev = k > 0 ? &prev_dec : nullptr;
    KeyCode best;
    if (!known || !reusable(*known, values, k) ||
        !search.reuse(known->code(known->index[k]), src, prev, sign, best))
      best = search.best(src, prev, sign, extra);
    if (free) free->push_back(best.excluded ? 0 : 1);
    if (!(best.angle <= options.tolerance_rad)) {
      failed_angle = best.angle;
      return std::nullopt;
    }
    out.max_angle_rad = std::max(out.max_angle_rad, best.angle);
    out.max_length_error = std::max(out.max_length_error, best.len_err);
    for (int i = 0; i < 4; ++i) out.codes.push_back(static_cast<std::int16_t>(best.code[i]));
    out.decoded.push_back(to_f(best.decoded));
    prev_src = src;
    prev_dec = best.decoded;
  }
  return out;
}

std::optional<QuantizedTrack> quantize_keys(std::span<const glm::quat> values, Encoding encoding,
                                            const QuantizeOptions& options) {
  double failed = 0.0;
  std::optional<QuantizedTrack> out = detail::quantize_search(values, encoding, options, failed);
  if (out && options.accept && !options.accept(out->decoded)) return std::nullopt;
  return out;
}

QuantizedTrack choose_encoding(std::span<const glm::quat> values, QuantizeMode mode,
                               const QuantizeOptions& options) {
  for (Encoding enc : encodings_to_try(mode))
    if (enc != Encoding::Float)
      if (auto q = quantize_keys(values, enc, options)) return *q;
  QuantizedTrack out;
  out.encoding = Encoding::Float;
  out.decoded.assign(values.begin(), values.end());
  for (const glm::quat& q : values) {
    const double len = std::sqrt(glm::dot(to_d(q), to_d(q)));
    out.max_length_error = std::max(out.max_length_error, std::abs(len - 1.0));
  }
  out.accepted = !options.accept || options.accept(out.decoded);
  return out;
}

std::size_t encoded_bytes(std::size_t keys, Encoding encoding) {
  const std::size_t value = encoding == Encoding::Int8 ? 4 : encoding == Encoding::Int16 ? 8 : 16;
  return keys * (4 + value);
}

}  // namespace rotclean
