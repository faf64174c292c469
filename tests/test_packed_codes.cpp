// The compression memo keeps the code search's codes packed (quantize_search.hpp, 2 bytes a
// key instead of 8): packing must give back exactly the codes the search chose.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "quantize_search.hpp"
#include "reduce_math.hpp"
#include "rotclean/quantize.hpp"

namespace rotclean {
namespace {

// Every code the key search tries for a key (floor to ceil of each component times the scale,
// widened by one step for bytes) packs and unpacks to itself, given the key.
TEST(PackedCodes, EveryCodeTheSearchTriesRoundTrips) {
  std::mt19937 rng(11);
  std::normal_distribution<float> n(0.0f, 1.0f);
  for (Encoding e : {Encoding::Int16, Encoding::Int8}) {
    const int scale = e == Encoding::Int8 ? 127 : 32767;
    const int extra = e == Encoding::Int8 ? 1 : 0;
    for (int trial = 0; trial < 2000; ++trial) {
      glm::quat q(n(rng), n(rng), n(rng), n(rng));
      if (trial % 7 == 0) q = glm::quat(1.0f, 0.0f, 0.0f, 0.0f);  // components on a code
      if (trial % 11 == 0) q = glm::quat(0.0f, -1.0f, 0.0f, 0.0f);
      const float len = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
      q = glm::quat(q.w / len, q.x / len, q.y / len, q.z / len);
      const glm::dquat u = reduce_detail::normalized(reduce_detail::to_d(q));  // as the search
      const double f[4] = {u.x, u.y, u.z, u.w};
      std::array<int, 4> c{};
      for (int corner = 0; corner < 16; ++corner) {
        for (int i = 0; i < 4; ++i) {
          const int lo = static_cast<int>(std::floor(f[i] * scale)) - extra;
          const int hi = static_cast<int>(std::ceil(f[i] * scale)) + extra;
          c[i] = corner >> i & 1 ? hi : lo;
        }
        EXPECT_EQ(detail::unpack_code(detail::pack_code(c, q, e), q, e), c);
      }
    }
  }
}

// The codes quantize_search chooses are among those: packing them never throws, and the packed
// form decodes to the very keys the search decoded.
TEST(PackedCodes, SearchedCodesDecodeToTheSearchedKeys) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 1.0f);
  std::vector<glm::quat> keys;
  glm::quat prev(1.0f, 0.0f, 0.0f, 0.0f);
  for (int k = 0; k < 500; ++k) {
    glm::quat q =
        glm::normalize(prev * glm::quat(1.0f, 0.05f * n(rng), 0.05f * n(rng), 0.05f * n(rng)));
    keys.push_back(q);
    prev = q;
  }
  for (Encoding e : {Encoding::Int16, Encoding::Int8}) {
    QuantizeOptions qo;
    qo.tolerance_rad = 1.0;
    double failed = 0.0;
    const auto q = detail::quantize_search(keys, e, qo, failed);
    ASSERT_TRUE(q);
    for (std::size_t k = 0; k < keys.size(); ++k) {
      const std::array<int, 4> c = {q->codes[4 * k], q->codes[4 * k + 1], q->codes[4 * k + 2],
                                    q->codes[4 * k + 3]};
      EXPECT_EQ(detail::unpack_code(detail::pack_code(c, keys[k], e), keys[k], e), c) << k;
    }
    // The whole set at once: the same codes, and the keys the search decoded, bit for bit.
    std::vector<std::uint16_t> packed;
    for (std::size_t k = 0; k < keys.size(); ++k)
      packed.push_back(detail::pack_code(
          {q->codes[4 * k], q->codes[4 * k + 1], q->codes[4 * k + 2], q->codes[4 * k + 3]}, keys[k],
          e));
    std::vector<std::int16_t> codes(4 * keys.size());
    std::vector<glm::quat> decoded(keys.size());
    detail::unpack_codes(packed, keys, e, codes, decoded);
    EXPECT_EQ(codes, q->codes);
    for (std::size_t k = 0; k < keys.size(); ++k) {
      EXPECT_EQ(decoded[k].x, q->decoded[k].x) << k;
      EXPECT_EQ(decoded[k].y, q->decoded[k].y) << k;
      EXPECT_EQ(decoded[k].z, q->decoded[k].z) << k;
      EXPECT_EQ(decoded[k].w, q->decoded[k].w) << k;
    }
  }
}

}  // namespace
}  // namespace rotclean
