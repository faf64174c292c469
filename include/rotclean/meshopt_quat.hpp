// The EXT_meshopt_compression QUATERNION filter as numbers: what a player reads back from keys
// the writer stores with that filter. libmeshoptimizer does the encoding and decoding (never a
// hand-written codec); this module only runs it, so the pipeline can measure the filter's
// quantization inside the error budget before anything is written.
//
// Contract with the writer: a rotation channel written with the filter at `bits` stores exactly
// meshopt_quat_encode(track.values, bits) (4 int16 per key, byteStride 8, componentType SHORT,
// normalized); players decode it (meshopt_decodeFilterQuat) to normalized shorts, i.e. to
// meshopt_quat_roundtrip(track.values, bits). Both are deterministic, so what is measured is
// what is played. The filter may negate keys (it stores the largest component positive): short-
// arc players do not care, and the pipeline keeps every consecutive |dot| far from 0.
#pragma once
#include <cstdint>
#include <glm/gtc/quaternion.hpp>
#include <span>
#include <vector>

namespace rotclean {

inline constexpr int kMeshoptQuatMinBits = 4;  // the filter's range (4 <= K <= 16)
inline constexpr int kMeshoptQuatMaxBits = 16;

// 4 int16 per key in glTF order (x, y, z, w), as meshopt_encodeFilterQuat writes them.
std::vector<std::int16_t> meshopt_quat_encode(std::span<const glm::quat> keys, int bits);

// What a player reads from filtered data: meshopt_decodeFilterQuat, then each short decoded as
// glTF normalized SHORT (max(c / 32767, -1)). Not renormalized.
std::vector<glm::quat> meshopt_quat_decode(std::span<const std::int16_t> filtered);

// decode(encode(keys, bits)).
std::vector<glm::quat> meshopt_quat_roundtrip(std::span<const glm::quat> keys, int bits);

// A conservative estimate (radians) of the worst rotation angle between a unit key and its
// round trip at `bits`, for budgeting only (the pipeline measures the actual decoded keys).
// Measured with 10^6 random keys against libmeshoptimizer 0.18: at most about 6.7 half-steps
// of the K-bit grid, plus the final rounding to shorts (which dominates near K = 16).
double meshopt_quat_error_bound(int bits);

}  // namespace rotclean
