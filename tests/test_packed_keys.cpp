// Every-key candidates held packed (src/packed_keys.hpp): the memo's packed codes over the
// source's own keys must decode, bit for bit, to the keys compress_track wrote; a wrong code or
// a wrong base must be refused; the metric must play packed keys exactly as their decoded
// track; and a written track holding them must give the decoded keys back.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <glm/geometric.hpp>
#include <glm/gtc/quaternion.hpp>
#include <memory>
#include <random>
#include <vector>

#include "clean_tracks.hpp"
#include "measure_subset.hpp"
#include "packed_keys.hpp"
#include "quantize_search.hpp"
#include "rotclean/compress_memo.hpp"
#include "rotclean/gltf_io.hpp"
#include "rotclean/quantize.hpp"
#include "test_util.hpp"

namespace rotclean::detail {
namespace {

using Keys = CompressMemo::Search::Keys;

// A noisy turning track: keys 0.3 % off unit length, every 37th run of keys negated.
RotationTrack noisy_track(int keys, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  RotationTrack t;
  glm::quat q(1.0f, 0.0f, 0.0f, 0.0f);
  for (int k = 0; k < keys; ++k) {
    q = glm::normalize(
        q * glm::quat(1.0f, 0.02f + 0.004f * n(rng), 0.004f * n(rng), 0.01f + 0.004f * n(rng)));
    const float sign = (k / 37) % 2 == 1 ? -1.0f : 1.0f;
    t.times.push_back(static_cast<float>(k) / 120.0f);
    t.values.push_back(q * (sign * 1.003f));
  }
  return t;
}

bool same_bits(const glm::quat& a, const glm::quat& b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

struct Compressed {
  CompressedTrack track;
  CompressMemo memo;
};

Compressed compress(const RotationTrack& src, QuantizeMode mode, bool reduce, double tol) {
  Compressed c;
  CompressOptions co;
  co.reduce.tolerance_rad = tol;
  co.mode = mode;
  co.reduce_keys = reduce;
  co.memo = &c.memo;
  c.track = compress_track(src.times, src.values, co);
  return c;
}

void expect_packed_decodes(const RotationTrack& src, const Compressed& c, Encoding e, bool plain,
                           Keys base, double tol) {
  ASSERT_EQ(c.track.encoding, e);
  ASSERT_EQ(c.track.values.size(), src.values.size()) << "every key kept";
  const CompressMemo::Search& s = const_cast<CompressMemo&>(c.memo).search(e, plain);
  ASSERT_TRUE(s.done);
  ASSERT_EQ(s.searched, base);
  const std::optional<PackedKeys> p =
      packed_keys(s.codes, src.values, base == Keys::Unit, e, c.track.values);
  ASSERT_TRUE(p);
  const float scale = e == Encoding::Int8 ? 127.0f : 32767.0f;
  for (std::size_t k = 0; k < src.values.size(); ++k) {
    const glm::quat q = p->key(k);
    ASSERT_TRUE(same_bits(q, c.track.values[k])) << k;
    // Independent facts: a normalized integer code per component, and the source's rotation.
    for (float f : {q.x, q.y, q.z, q.w}) EXPECT_EQ(std::round(f * scale), f * scale) << k;
    const glm::dvec4 a = glm::normalize(glm::dvec4(q.x, q.y, q.z, q.w));
    glm::dvec4 b = glm::normalize(
        glm::dvec4(src.values[k].x, src.values[k].y, src.values[k].z, src.values[k].w));
    if (glm::dot(a, b) < 0.0) b = -b;
    EXPECT_LE(4.0 * std::atan2(glm::length(a - b), glm::length(a + b)), tol) << k;
  }
  // The check that decides whether keys may be held packed can fail: one code off by a step,
  // or one key's sign mark, is refused.
  for (std::uint16_t bit : {std::uint16_t{1}, kPackedFlip}) {
    auto wrong = std::make_shared<std::vector<std::uint16_t>>(*s.codes);
    (*wrong)[src.values.size() / 2] ^= bit;
    EXPECT_FALSE(packed_keys(wrong, src.values, base == Keys::Unit, e, c.track.values)) << bit;
  }
}

TEST(PackedKeys, MemoSearchOverTheKeysAsStoredDecodesToTheWrittenKeys) {
  const RotationTrack src = noisy_track(400, 3);
  expect_packed_decodes(src, compress(src, QuantizeMode::Int16, false, 1e-3), Encoding::Int16, true,
                        Keys::AsStored, 1e-3);
  expect_packed_decodes(src, compress(src, QuantizeMode::Int8, false, 0.05), Encoding::Int8, true,
                        Keys::AsStored, 0.05);
}

TEST(PackedKeys, MemoSearchOverTheKeysMadeUnitDecodesToTheWrittenKeys) {
  // Reduction within a tolerance below the noise keeps every key, made unit and sign-chained.
  const RotationTrack src = noisy_track(400, 4);
  expect_packed_decodes(src, compress(src, QuantizeMode::Int16, true, 2e-4), Encoding::Int16, false,
                        Keys::Unit, 2e-4);
}

TEST(PackedKeys, MetricPlaysPackedKeysExactlyAsTheirDecodedTrack) {
  const Document doc = load(test::testdata("CesiumMan/CesiumMan.glb"));
  const Animation& anim = doc.animations.at(0);
  const Skeleton sk = make_skeleton(doc);
  std::vector<RotationTrack> decoded, times_only;
  std::vector<std::optional<PackedKeys>> packed;
  std::vector<Compressed> kept;
  kept.reserve(anim.rotations.size());
  for (const RotationChannel& ch : anim.rotations) {
    const RotationTrack& src = ch.track;
    Compressed& c = kept.emplace_back(compress(src, QuantizeMode::Int8, false, 0.05));
    const CompressMemo::Search& s = c.memo.search(c.track.encoding, true);
    ASSERT_TRUE(s.done);
    packed.push_back(packed_keys(s.codes, src.values, s.searched == Keys::Unit, c.track.encoding,
                                 c.track.values));
    ASSERT_TRUE(packed.back());
    RotationTrack d;
    d.interpolation = Interpolation::Linear;
    d.times.assign(c.track.times.begin(), c.track.times.end());
    d.values = c.track.values;
    decoded.push_back(d);
    d.values.clear();
    times_only.push_back(std::move(d));
  }
  std::vector<const RotationTrack*> ref, as_track;
  std::vector<PlayedTrack> as_packed;
  for (std::size_t i = 0; i < anim.rotations.size(); ++i) {
    ref.push_back(&anim.rotations[i].track);
    as_track.push_back(&decoded[i]);
    as_packed.push_back({&times_only[i], &*packed[i]});
  }
  MeasureOptions mo;
  mo.grid_hz = 1000;
  mo.angles = true;
  mo.jobs = 2;
  const CandidatePlay plays[] = {
      {Blend::Slerp, true}, {Blend::Slerp, false}, {Blend::Nlerp, false}};
  const std::vector<NodeError> a = measure_worst(sk, anim, ref, as_track, mo, plays, {});
  const std::vector<NodeError> b = measure_worst(sk, anim, ref, as_packed, mo, plays, {});
  ASSERT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t j = 0; j < a.size(); ++j) {
    EXPECT_EQ(a[j].max_object_mm, b[j].max_object_mm) << j;
    EXPECT_EQ(a[j].max_angle_deg, b[j].max_angle_deg) << j;
    EXPECT_EQ(a[j].mean_angle_deg, b[j].mean_angle_deg) << j;
    EXPECT_EQ(a[j].worst_time, b[j].worst_time) << j;
    worst = std::max(worst, a[j].max_object_mm);
  }
  EXPECT_GT(worst, 0.01) << "byte keys must move the joints: the comparison is of real errors";
}

TEST(PackedKeys, WrittenTrackHoldingPackedKeysGivesTheDecodedKeysBack) {
  const RotationTrack src = noisy_track(200, 5);
  const Compressed c = compress(src, QuantizeMode::Int16, false, 1e-3);
  const CompressMemo::Search& s = const_cast<CompressMemo&>(c.memo).search(Encoding::Int16, true);
  ASSERT_TRUE(s.done);
  std::optional<PackedKeys> held =
      packed_keys(s.codes, src.values, false, Encoding::Int16, c.track.values);
  ASSERT_TRUE(held);
  auto p = std::make_shared<const PackedKeys>(std::move(*held));
  auto times = std::make_shared<RotationTrack>();
  times->times.assign(c.track.times.begin(), c.track.times.end());
  WrittenTrack a, b;
  a.share(times, p);
  b.share(times, p);
  EXPECT_EQ(a.keys(), src.values.size());
  EXPECT_TRUE(a->values.empty()) << "held packed, not decoded";
  EXPECT_EQ(a.edit().values, c.track.values);  // edit decodes into an own track
  EXPECT_EQ(a.packed(), nullptr);
  const RotationTrack taken = b.take();
  EXPECT_EQ(taken.values, c.track.values);
  EXPECT_EQ(taken.times.size(), src.times.size());
}

}  // namespace
}  // namespace rotclean::detail
