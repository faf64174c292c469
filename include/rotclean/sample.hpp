// Evaluating and resampling tracks exactly as a glTF player does. Times outside the track clamp
// to its first / last key. STEP holds the previous key; LINEAR blends with short-arc slerp (or
// nlerp when asked); CUBICSPLINE is Hermite per component with tangents scaled by the segment
// duration, then normalized (no short-arc rule).
#pragma once
#include <span>
#include <vector>

#include "rotclean/track.hpp"

namespace rotclean {

glm::quat sample(const RotationTrack& track, float t, Blend blend = Blend::Slerp);
glm::vec3 sample(const Vec3Track& track, float t);
// The same, for times that mostly increase: the segment is looked for from `hint` (the key
// index a previous call left there; 0 to start) forward before a binary search.
glm::vec3 sample(const Vec3Track& track, float t, std::size_t& hint);

// A uniform grid from `start` to `end` at `rate_hz`; the last point is exactly `end` (no
// duration drift), and points are strictly increasing floats. rate_hz must be > 0.
std::vector<float> uniform_grid(float start, float end, double rate_hz);

// Evaluates `track` (with its own interpolation; LINEAR keys blended with `blend`) at every time
// of `grid` and returns a LINEAR track with those keys, normalized and sign-continuous.
RotationTrack resample(const RotationTrack& track, std::span<const float> grid, Blend blend);

}  // namespace rotclean
