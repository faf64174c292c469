// Playback of decoded keys as a player that applies them as they are, without renormalizing:
// three.js (GLTFLoader + AnimationMixer), the web player most glTF content meets. It reads a
// normalized-integer key as decoded (length 1 + e), holds it at key times and for STEP, and
// blends LINEAR pairs with Quaternion.slerpFlat, whose weights come from the raw keys' dot
// product; only its small-angle fallback (a lerp) is normalized. Object3D.compose then builds
// the matrix I + |q|^2 (R - I) from a key q of rotation R: besides any angle error, every point
// x of the node's frame (its children included) moves by (|q|^2 - 1)(R - I) x.
//
// Promise: sample_as_decoded returns exactly the quaternion such a player sets (in double; three
// computes in doubles too), so that forward kinematics without normalization
// (world_matrices(..., false)) reproduces what it shows.
#pragma once
#include <glm/gtc/quaternion.hpp>
#include <span>

#include "rotclean/track.hpp"

namespace rotclean {

// three.js Quaternion.slerpFlat on raw keys: short arc by the sign of the raw dot product, sine
// weights from atan2(sqrt(1 - cos^2), |cos|), and a normalized lerp when 1 - cos^2 is at most
// machine epsilon (which raw keys longer than 1 can reach even for distinct keys).
glm::dquat three_slerp(const glm::dquat& a, const glm::dquat& b, double t);

// `track` at time t as decoded keys are played: STEP and clamped times give the key as stored,
// LINEAR gives three_slerp (Blend::Slerp) or a normalized nlerp (Blend::Nlerp: players that
// nlerp normalize), CUBICSPLINE the normalized spline (three normalizes it too).
glm::dquat sample_as_decoded(const RotationTrack& track, float t, Blend blend = Blend::Slerp);

// How far a decoded key moves points beyond its rotation error, per unit distance from the
// joint, for a player that does not renormalize: ||q|^2 - 1| |R - I| = ||q|^2 - 1| 2 sin(theta/2)
// for a key turning by theta (0 for any length when the key is the identity).
double length_distortion(const glm::quat& decoded);
double max_length_distortion(std::span<const glm::quat> decoded);

}  // namespace rotclean
