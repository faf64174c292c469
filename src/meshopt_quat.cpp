// EXT_meshopt_compression's QUATERNION filter through libmeshoptimizer (see meshopt_quat.hpp).
#include "rotclean/meshopt_quat.hpp"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace rotclean {

namespace {
constexpr std::size_t kStride = 4 * sizeof(std::int16_t);  // the filter requires byteStride 8

void check_bits(int bits) {
  if (bits < kMeshoptQuatMinBits || bits > kMeshoptQuatMaxBits)
    throw std::invalid_argument("meshopt quaternion filter bits must be in [4, 16]");
}
}  // namespace

std::vector<std::int16_t> meshopt_quat_encode(std::span<const glm::quat> keys, int bits) {
  check_bits(bits);
  std::vector<float> data;
  data.reserve(keys.size() * 4);
  for (const glm::quat& q : keys) data.insert(data.end(), {q.x, q.y, q.z, q.w});
  std::vector<std::int16_t> out(keys.size() * 4);
  if (!keys.empty()) meshopt_encodeFilterQuat(out.data(), keys.size(), kStride, bits, data.data());
  return out;
}

std::vector<glm::quat> meshopt_quat_decode(std::span<const std::int16_t> filtered) {
  std::vector<std::int16_t> buffer(filtered.begin(), filtered.end());
  const std::size_t count = buffer.size() / 4;
  if (count > 0) meshopt_decodeFilterQuat(buffer.data(), count, kStride);
  auto snorm = [](std::int16_t c) { return std::max(float(c) / 32767.0f, -1.0f); };
  std::vector<glm::quat> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const std::int16_t* c = &buffer[4 * i];
    out.push_back(glm::quat(snorm(c[3]), snorm(c[0]), snorm(c[1]), snorm(c[2])));  // w, x, y, z
  }
  return out;
}

std::vector<glm::quat> meshopt_quat_roundtrip(std::span<const glm::quat> keys, int bits) {
  return meshopt_quat_decode(meshopt_quat_encode(keys, bits));
}

double meshopt_quat_error_bound(int bits) {
  check_bits(bits);
  // Half a step of the filter's grid: components in [-1/sqrt 2, 1/sqrt 2] on (2^(K-1) - 1) sqrt 2.
  const double half_step = 0.5 / ((double((1 << (bits - 1)) - 1)) * std::sqrt(2.0));
  // 7.2 half-steps for the three stored components and the rebuilt one, plus the decoder's
  // final rounding to normalized shorts (about 2 / 32767 in angle).
  return 7.2 * half_step + 2.0 / 32767.0;
}

}  // namespace rotclean
