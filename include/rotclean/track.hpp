// Animation tracks as plain contiguous arrays: what the numeric modules (quaternion engine,
// resampling, reduction, skeleton, metric) work on. Nothing here knows about files or glTF JSON.
#pragma once
#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>
#include <vector>

#include "rotclean/shared_array.hpp"

namespace rotclean {

// glTF sampler interpolation.
enum class Interpolation { Step, Linear, CubicSpline };

// How LINEAR rotation keys are blended: glTF players use short-arc slerp; many game runtimes nlerp.
enum class Blend { Slerp, Nlerp };

// The playback a bound must hold for (--player): Slerp, three.js and the slerp players that
// renormalize; Nlerp, players that nlerp; Both, all of them (see clean.hpp).
enum class Player { Slerp, Nlerp, Both };

// How a rotation output accessor is stored (core glTF: float or normalized short / byte).
enum class Encoding { Float, Int16, Int8 };

// A rotation channel's keys. `times` are seconds, strictly increasing, shared by the copies of a
// track and by the channels that share them in the file (shared_array.hpp). `values` are unit
// quaternions once the engine has normalized them. For CUBICSPLINE, `in_tangents` and
// `out_tangents` hold one tangent per key, per second, exactly as stored (not normalized).
struct RotationTrack {
  Interpolation interpolation = Interpolation::Linear;
  SharedArray<float> times;
  std::vector<glm::quat> values;
  std::vector<glm::quat> in_tangents;
  std::vector<glm::quat> out_tangents;
};

// A translation or scale channel's keys (used for forward kinematics; never rewritten).
struct Vec3Track {
  Interpolation interpolation = Interpolation::Linear;
  std::vector<float> times;
  std::vector<glm::vec3> values;
  std::vector<glm::vec3> in_tangents;
  std::vector<glm::vec3> out_tangents;
};

const char* to_string(Interpolation interpolation);  // "STEP", "LINEAR", "CUBICSPLINE"
const char* to_string(Player player);                // "slerp", "nlerp", "both"
const char* to_string(Blend blend);                  // "slerp", "nlerp"
const char* to_string(Encoding encoding);            // "float", "16", "8"

}  // namespace rotclean
