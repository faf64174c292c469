// The quaternion engine: conversion to and from glTF's x, y, z, w order, exact normalization,
// hemisphere (sign) continuity, short-arc slerp and nlerp, and the angle between two rotations.
// glm::quat's constructor takes (w, x, y, z); glTF stores (x, y, z, w). quat_from_xyzw and
// quat_to_xyzw are the only places that convert.
#pragma once
#include <array>
#include <cstddef>
#include <glm/gtc/quaternion.hpp>
#include <optional>
#include <span>

namespace rotclean {

glm::quat quat_from_xyzw(float x, float y, float z, float w);
glm::quat quat_from_xyzw(const float* xyzw);
std::array<float, 4> quat_to_xyzw(const glm::quat& q);

// Normalizes q in double precision. Any non-zero finite length (denormals included) has an exact
// direction. Returns false, leaving q unchanged, when all four components are zero or any is
// not finite.
bool normalize_exact(glm::quat& q);

struct NormalizeResult {
  std::size_t off_unit = 0;            // keys whose length was off 1 by more than 1e-3
  std::optional<std::size_t> bad_key;  // first all-zero or non-finite key, if any
};

// Normalizes every key. Consecutive keys whose dot product is near zero (about 180 degrees
// apart) keep the sign class (dot < 0 or dot >= 0) of the source keys, so the direction a
// short-arc player turns is unchanged by float rounding.
NormalizeResult normalize_keys(std::span<glm::quat> keys);

// Negates every key whose dot product with the (already fixed) previous key is negative.
// Returns the number of keys negated. Exact for LINEAR and STEP playback.
std::size_t make_continuous(std::span<glm::quat> keys);

// normalize_keys and then make_continuous, in one pass over the keys: the same keys and counts,
// with the keys read from memory once.
struct NormalizedContinuous {
  NormalizeResult normalized;
  std::size_t flips = 0;
};
NormalizedContinuous normalize_and_make_continuous(std::span<glm::quat> keys);

// Whether keys `b` are keys `a` up to the signs of some keys such that a short-arc player
// (LINEAR or STEP; normalizing, the short-arc choice and slerp's weights are all symmetric in a
// key's sign, and a rotation matrix is even in q) plays both exactly the same. The one exception,
// a pair whose dot product is zero (no short-arc flip either way, so the written signs choose the
// way round), is refused where the pair's relative sign changed, with a margin of 1e-9 for the
// rounding of normalized keys.
bool plays_same_up_to_signs(std::span<const glm::quat> a, std::span<const glm::quat> b);

// Short-arc spherical interpolation: exact at t = 0 and t = 1, stable as the angle goes to 0.
glm::quat slerp(const glm::quat& a, const glm::quat& b, float t);

// Short-arc normalized linear interpolation.
glm::quat nlerp(const glm::quat& a, const glm::quat& b, float t);

// Angle in degrees between the rotations a and b (q and -q are the same rotation):
// 2 acos(min(1, |dot|)), computed in double precision in a form that stays accurate near 0.
double angle_deg(const glm::quat& a, const glm::quat& b);

}  // namespace rotclean
