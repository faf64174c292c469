// Quantization against independent facts: the glTF 2.0 decode formulas at their end points, the
// writer's round trip, Eigen's angles between decoded and source keys, the validator's
// unit-length rule (run on files written here, including one it must reject), and the sign of
// the dot product next to 180 degrees.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "reduce_reference.hpp"
#include "rotclean/quantize.hpp"
#include "rotclean/reduce.hpp"
#include "test_util.hpp"

namespace rotclean {
namespace {

using test::eigen_angle;
using test::kPi;
using test::to_dq;

constexpr double kDeg = kPi / 180.0;

QuantizeOptions within(double tolerance_rad) {
  QuantizeOptions options;
  options.tolerance_rad = tolerance_rad;
  return options;
}

glm::quat xyzw(double x, double y, double z, double w) {
  const double len = std::sqrt(x * x + y * y + z * z + w * w);
  glm::quat q;
  q.x = float(x / len), q.y = float(y / len), q.z = float(z / len), q.w = float(w / len);
  return q;
}

std::vector<glm::quat> random_keys(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<glm::quat> keys;
  for (int k = 0; k < n; ++k) keys.push_back(xyzw(g(rng), g(rng), g(rng), g(rng)));
  return keys;
}

// The decoded key k of a quantized track, straight from its codes by the spec's formula.
glm::dquat spec_decode(const QuantizedTrack& q, std::size_t k) {
  const float s = q.encoding == Encoding::Int16 ? 32767.0f : 127.0f;  // players decode in float
  auto d = [&](int i) { return double(std::max(float(q.codes[4 * k + i]) / s, -1.0f)); };
  glm::dquat r;
  r.x = d(0), r.y = d(1), r.z = d(2), r.w = d(3);
  return r;
}

TEST(Quantize, DecodeFollowsTheSpecAtItsEndPoints) {
  EXPECT_EQ(decode_snorm16(32767), 1.0f);
  EXPECT_EQ(decode_snorm16(-32767), -1.0f);
  EXPECT_EQ(decode_snorm16(-32768), -1.0f);  // max(c / 32767, -1)
  EXPECT_EQ(decode_snorm16(0), 0.0f);
  EXPECT_EQ(decode_snorm8(127), 1.0f);
  EXPECT_EQ(decode_snorm8(-128), -1.0f);
  EXPECT_EQ(decode_snorm8(64), 64.0f / 127.0f);
  EXPECT_EQ(encode_snorm16(0.5f), 16384);  // round(16383.5)
  EXPECT_EQ(encode_snorm16(-0.5f), -16384);
  EXPECT_EQ(encode_snorm16(1.0f), 32767);
  EXPECT_EQ(encode_snorm16(-1.0f), -32767);
  EXPECT_EQ(encode_snorm8(0.5f), 64);  // round(63.5)
  EXPECT_EQ(encode_snorm8(-1.0f), -127);
}

TEST(Quantize, EveryCodeRoundTripsThroughTheWriterRounding) {
  // A writer storing round(decoded * s) reproduces the chosen code exactly.
  for (int c = -32767; c <= 32767; ++c)
    ASSERT_EQ(encode_snorm16(decode_snorm16(std::int16_t(c))), c);
  for (int c = -127; c <= 127; ++c) ASSERT_EQ(encode_snorm8(decode_snorm8(std::int8_t(c))), c);
}

TEST(Quantize, DecodedKeysAreWithinTheirStatedErrorAndUnitLength) {
  const std::vector<glm::quat> keys = random_keys(5, 2000);
  for (Encoding enc : {Encoding::Int16, Encoding::Int8}) {
    QuantizeOptions options;
    options.tolerance_rad = kPi;
    const auto q = quantize_keys(keys, enc, options);
    ASSERT_TRUE(q.has_value()) << to_string(enc);
    ASSERT_EQ(q->codes.size(), 4 * keys.size());
    double worst = 0.0, worst_plain = 0.0;
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const glm::dquat dec = spec_decode(*q, k);
      EXPECT_EQ(float(dec.x), q->decoded[k].x);
      EXPECT_EQ(float(dec.w), q->decoded[k].w);
      const double angle = eigen_angle(to_dq(keys[k]), dec);
      worst = std::max(worst, angle);
      EXPECT_LE(std::abs(std::sqrt(glm::dot(dec, dec)) - 1.0), kValidatorUnitLengthTolerance);
      // The sign of every consecutive dot product is the source's.
      if (k > 0) {
        const double src = glm::dot(to_dq(keys[k - 1]), to_dq(keys[k]));
        EXPECT_GT(glm::dot(spec_decode(*q, k - 1), dec) * (src >= 0 ? 1 : -1), 0.0);
      }
      // Never worse than plain rounding by the search's score: the angle plus what a player
      // that applies the key as decoded adds, ||q|^2 - 1| |R - I| with |R - I| = 2 sin(theta/2)
      // of the source key (three.js builds I + |q|^2 (R - I)).
      const glm::dquat unit_src = glm::normalize(to_dq(keys[k]));
      const double lever = 2.0 * std::sqrt(unit_src.x * unit_src.x + unit_src.y * unit_src.y +
                                           unit_src.z * unit_src.z);
      const float s = enc == Encoding::Int16 ? 32767.0f : 127.0f;
      glm::dquat plain;
      plain.x = std::round(keys[k].x * s) / s, plain.y = std::round(keys[k].y * s) / s;
      plain.z = std::round(keys[k].z * s) / s, plain.w = std::round(keys[k].w * s) / s;
      const double plain_angle = eigen_angle(to_dq(keys[k]), plain);
      auto len_err = [&](const glm::dquat& d) { return std::abs(glm::dot(d, d) - 1) * lever; };
      worst_plain = std::max(worst_plain, plain_angle);
      const bool plain_valid =
          std::abs(std::sqrt(glm::dot(plain, plain)) - 1.0) <= options.length_tolerance &&
          (k == 0 || glm::dot(spec_decode(*q, k - 1), plain) *
                             (glm::dot(to_dq(keys[k - 1]), to_dq(keys[k])) >= 0 ? 1 : -1) >=
                         options.min_dot);
      if (plain_valid) {
        EXPECT_LE(angle + len_err(dec), plain_angle + len_err(plain) + 1e-12) << k;
      }
    }
    EXPECT_NEAR(q->max_angle_rad, worst, 1e-9);
    EXPECT_LE(worst, quantization_error_bound(enc));
    EXPECT_LE(q->max_length_error, options.length_tolerance);
    std::printf("%s: worst angle %.4f deg (plain rounding %.4f, bound %.4f)\n", to_string(enc),
                worst / kDeg, worst_plain / kDeg, quantization_error_bound(enc) / kDeg);
  }
}

TEST(Quantize, PlainByteRoundingOfAThirdTurnIsNotUnitLengthButTheSearchIs) {
  // 120 degrees about (1, 1, 1): every component 0.5, so 0.5 * 127 = 63.5 rounds up to 64 and
  // the decoded length is 2 * 64 / 127 = 1.00787, beyond the validator's 0.00769.
  const glm::quat q = xyzw(0.5, 0.5, 0.5, 0.5);
  EXPECT_EQ(encode_snorm8(q.x), 64);
  EXPECT_GT(2.0 * 64.0 / 127.0 - 1.0, kValidatorUnitLengthTolerance);
  const std::vector<glm::quat> keys = {q};
  const auto r = quantize_keys(keys, Encoding::Int8, within(kPi));
  ASSERT_TRUE(r.has_value());
  const glm::dquat dec = spec_decode(*r, 0);
  EXPECT_LE(std::abs(std::sqrt(glm::dot(dec, dec)) - 1.0), 0.001);
}

TEST(Quantize, HalfTurnPairsKeepTheSignOfTheirDot) {
  // Identity then 180 degrees about -y with w = +-4.4e-8 (AnimatedCube): the dot is +-4.4e-8.
  // Plain rounding makes w = 0 and the dot exactly 0, losing the direction.
  for (double w : {4.371139e-8, -4.371139e-8}) {
    const std::vector<glm::quat> keys = {xyzw(0, 0, 0, 1), xyzw(0, -1, 0, w)};
    EXPECT_EQ(encode_snorm16(keys[1].w), 0);
    for (Encoding enc : {Encoding::Int16, Encoding::Int8}) {
      const auto r = quantize_keys(keys, enc, within(1.0 * kDeg));
      ASSERT_TRUE(r.has_value()) << to_string(enc);
      const double dot = glm::dot(spec_decode(*r, 0), spec_decode(*r, 1));
      EXPECT_GE(dot * (w > 0 ? 1 : -1), 1e-5) << to_string(enc) << " w " << w;
      // Still a half turn within tolerance.
      EXPECT_LT(eigen_angle(to_dq(keys[1]), spec_decode(*r, 1)), 1.0 * kDeg);
    }
  }
}

TEST(Quantize, ChooseEncodingPicksTheSmallestThatFits) {
  const std::vector<glm::quat> keys = random_keys(9, 300);
  QuantizeOptions options;
  options.tolerance_rad = 2.0 * kDeg;  // beyond the byte bound (0.9 degrees)
  EXPECT_EQ(choose_encoding(keys, QuantizeMode::Auto, options).encoding, Encoding::Int8);
  options.tolerance_rad = 0.1 * kDeg;  // bytes err up to ~0.5 degrees, shorts 0.0035
  QuantizedTrack q = choose_encoding(keys, QuantizeMode::Auto, options);
  EXPECT_EQ(q.encoding, Encoding::Int16);
  EXPECT_LE(q.max_angle_rad, options.tolerance_rad);
  // Forcing bytes still honours the bound: it falls back to shorts.
  EXPECT_EQ(choose_encoding(keys, QuantizeMode::Int8, options).encoding, Encoding::Int16);
  options.tolerance_rad = 1e-6;
  q = choose_encoding(keys, QuantizeMode::Auto, options);
  EXPECT_EQ(q.encoding, Encoding::Float);
  EXPECT_TRUE(q.codes.empty());
  EXPECT_EQ(q.decoded[3].x, keys[3].x);
  // `accept` vetoes an encoding.
  options.tolerance_rad = 2.0 * kDeg;
  options.accept = [](std::span<const glm::quat>) { return false; };
  q = choose_encoding(keys, QuantizeMode::Auto, options);
  EXPECT_EQ(q.encoding, Encoding::Float);
  EXPECT_FALSE(q.accepted);
  EXPECT_EQ(choose_encoding(keys, QuantizeMode::Float, {}).encoding, Encoding::Float);
}

// A one-node glTF whose single LINEAR rotation sampler stores `codes` as normalized
// byte (5120) or short (5122) VEC4.
std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t v = bytes[i] << 16 | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0) |
                            (i + 2 < bytes.size() ? bytes[i + 2] : 0);
    out += t[v >> 18 & 63];
    out += t[v >> 12 & 63];
    out += i + 1 < bytes.size() ? t[v >> 6 & 63] : '=';
    out += i + 2 < bytes.size() ? t[v & 63] : '=';
  }
  return out;
}

void write_gltf(const std::filesystem::path& file, const std::vector<std::int16_t>& codes,
                Encoding enc) {
  const std::size_t n = codes.size() / 4;
  std::vector<std::uint8_t> bytes;
  for (std::size_t k = 0; k < n; ++k) {
    const float t = 0.125f * float(k);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&t);
    bytes.insert(bytes.end(), p, p + 4);
  }
  for (std::int16_t c : codes) {
    if (enc == Encoding::Int8) {
      bytes.push_back(std::uint8_t(std::int8_t(c)));
    } else {
      bytes.push_back(std::uint8_t(std::uint16_t(c) & 0xff));
      bytes.push_back(std::uint8_t(std::uint16_t(c) >> 8));
    }
  }
  const std::size_t out_len = bytes.size() - 4 * n;
  char json[2048];
  std::snprintf(
      json, sizeof json,
      R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"name":"n"}],)"
      R"("buffers":[{"byteLength":%zu,"uri":"data:application/octet-stream;base64,%s"}],)"
      R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":%zu},)"
      R"({"buffer":0,"byteOffset":%zu,"byteLength":%zu}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":%zu,"type":"SCALAR",)"
      R"("min":[0.0],"max":[%.9g]},{"bufferView":1,"componentType":%d,"normalized":true,)"
      R"("count":%zu,"type":"VEC4"}],)"
      R"("animations":[{"channels":[{"sampler":0,"target":{"node":0,"path":"rotation"}}],)"
      R"("samplers":[{"input":0,"output":1,"interpolation":"LINEAR"}]}]})",
      bytes.size(), "%s", 4 * n, 4 * n, out_len, n, 0.125 * double(n - 1),
      enc == Encoding::Int8 ? 5120 : 5122, n);
  std::string text(json);
  text.replace(text.find("%s"), 2, base64(bytes));
  std::ofstream(file) << text;
}

TEST(Quantize, QuantizedOutputsPassTheValidatorWherePlainRoundingFails) {
  std::vector<glm::quat> keys = random_keys(21, 400);
  keys.push_back(xyzw(0.5, 0.5, 0.5, 0.5));  // the third turn plain rounding gets wrong
  test::TempDir dir;
  for (Encoding enc : {Encoding::Int8, Encoding::Int16}) {
    const auto q = quantize_keys(keys, enc, within(kPi));
    ASSERT_TRUE(q.has_value());
    const auto file = dir / (std::string("q") + to_string(enc) + ".gltf");
    write_gltf(file, q->codes, enc);
    const test::ValidatorResult v = test::validate(file);
    EXPECT_EQ(v.errors, 0) << to_string(enc) << " " << v.raw;
  }
  std::vector<std::int16_t> plain;
  for (const glm::quat& k : keys)
    for (float c : {k.x, k.y, k.z, k.w}) plain.push_back(encode_snorm8(c));
  const auto file = dir / "plain8.gltf";
  write_gltf(file, plain, Encoding::Int8);
  const test::ValidatorResult v = test::validate(file);
  EXPECT_GT(v.errors, 0) << v.raw;
  EXPECT_NE(v.codes_json.find("ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION"),
            std::string::npos)
      << v.raw;
}

// Quantization error counts in the budget: for each encoding, reduce within the budget less its
// bound, quantize, verify; the smallest output wins and holds the budget on a 1 kHz grid.
TEST(Quantize, CompressTrackHoldsTheBudgetWithTheSmallestOutput) {
  int bytes_won = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const test::SmoothTrack track = test::smooth_track(seed, 3.0, 30.0);
    for (double budget_deg : {0.05, 0.5, 3.0}) {
      CompressOptions co;
      co.reduce.tolerance_rad = budget_deg * kDeg;
      const CompressedTrack c = compress_track(track.times, track.values, co);
      EXPECT_LE(
          test::error_1khz(track.times, track.values, c.times, c.values, test::RefPlayer::Slerp),
          co.reduce.tolerance_rad)
          << seed << " " << budget_deg;
      EXPECT_EQ(c.bytes, encoded_bytes(c.times.size(), c.encoding));
      EXPECT_NE(c.encoding, Encoding::Float);  // shorts always fit at these budgets
      // No single encoding does better than the choice.
      for (QuantizeMode mode : {QuantizeMode::Float, QuantizeMode::Int16, QuantizeMode::Int8}) {
        CompressOptions forced = co;
        forced.mode = mode;
        EXPECT_LE(c.bytes, compress_track(track.times, track.values, forced).bytes);
      }
      bytes_won += c.encoding == Encoding::Int8;
      if (c.encoding != Encoding::Float) {
        for (std::size_t k = 0; k < c.times.size(); ++k)
          EXPECT_EQ(c.values[k].x, c.encoding == Encoding::Int16 ? decode_snorm16(c.codes[4 * k])
                                                                 : decode_snorm8(c.codes[4 * k]));
      }
    }
  }
  EXPECT_GT(bytes_won, 0);  // at 3 degrees bytes pay for the keys they cost
}

// Reduction leaves room in the budget for the encoding's worst key angle, not for the length
// distortion a player that does not renormalize sees; on large rotations in shorts that is up to
// ~0.007 degrees, so a reduced set can fail where every key fits (BrainStem's root: 1,309 keys
// stayed float, 26 kB where shorts take 10 kB). Whatever the budget, the reduced result must
// never be larger than the same track stored at every key.
TEST(Quantize, CompressTrackIsNeverLargerThanEveryKeyEncoded) {
  int integer_every_key = 0;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    // A root-like track: a fixed large turn (an up-axis change, a facing) times a small motion.
    test::SmoothTrack track = test::smooth_track(seed, 2.0, 120.0, 20.0);
    const glm::quat base = glm::angleAxis(float(150.0 * kDeg), glm::normalize(glm::vec3(1, 2, 3)));
    for (glm::quat& q : track.values) q = glm::normalize(base * q);
    for (double budget_deg = 0.004; budget_deg <= 0.016; budget_deg *= 1.15) {
      CompressOptions co;
      co.reduce.tolerance_rad = budget_deg * kDeg;
      const CompressedTrack reduced = compress_track(track.times, track.values, co);
      co.reduce_keys = false;
      const CompressedTrack every = compress_track(track.times, track.values, co);
      integer_every_key += every.encoding != Encoding::Float;
      EXPECT_LE(reduced.bytes, every.bytes)
          << "seed " << seed << " budget " << budget_deg << " deg: reduced " << reduced.times.size()
          << " keys as " << int(reduced.encoding) << ", every key as " << int(every.encoding);
    }
  }
  EXPECT_GT(integer_every_key, 0);  // the case the test is about occurs
}

TEST(Quantize, CompressTrackWithoutReductionKeepsEveryKey) {
  const test::SmoothTrack track = test::smooth_track(4, 2.0, 30.0);
  CompressOptions co;
  co.reduce.tolerance_rad = 0.1 * kDeg;
  co.reduce_keys = false;
  const CompressedTrack c = compress_track(track.times, track.values, co);
  EXPECT_EQ(c.times, track.times);
  EXPECT_EQ(c.encoding, Encoding::Int16);
  co.mode = QuantizeMode::Float;
  const CompressedTrack f = compress_track(track.times, track.values, co);
  EXPECT_EQ(f.encoding, Encoding::Float);
  EXPECT_EQ(f.values[5].x, track.values[5].x);
  EXPECT_EQ(f.max_angle_rad, 0.0);
}

TEST(Quantize, HalfTurnsSurviveReductionAndQuantization) {
  // AnimatedCube's two half turns about -y, made continuous: reduce, then bytes and shorts.
  const std::vector<float> times = {0.0f, 1.0f, 2.0f};
  const std::vector<glm::quat> values = {xyzw(0, 0, 0, 1), xyzw(0, -1, 0, 4.371139e-8),
                                         xyzw(0, -8.742278e-8, 0, -1)};
  ReduceOptions ro;
  ro.tolerance_rad = 0.5 * kDeg;
  const ReduceResult r = reduce(times, values, ro);
  for (Encoding enc : {Encoding::Int8, Encoding::Int16}) {
    const auto q = quantize_keys(r.values, enc, within(1.0 * kDeg));
    ASSERT_TRUE(q.has_value());
    // Played back, the decoded keys turn the source's way (the wrong way would be 180 off).
    EXPECT_LT(test::error_1khz(times, values, r.times, q->decoded, test::RefPlayer::Slerp),
              1.0 * kDeg)
        << to_string(enc);
  }
}

}  // namespace
}  // namespace rotclean
