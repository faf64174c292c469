// A synthetic motion-capture clip, deterministic from a seed, for the generator tool
// (rotclean_gen) and the benchmarks: a branching skeleton in metres (a human-sized binary tree of
// 5-15 cm bones under a hip joint about 1 m up), rotations from a few sinusoids per axis per joint
// (0.1-3 Hz, random phases, amplitude up to about 60 degrees near the root and less towards the
// leaves) plus measurement noise, deliberate sign flips, a few slightly non-unit keys, and a
// LINEAR root translation. `clip_to_glb` serializes it as a validator-clean binary glTF (one
// animation, float keys, nodes and an optional skin; no mesh).
//
// Same options, same seed: the same clip and byte-identical GLB on every platform (the random
// numbers come from splitmix64 and are mapped to doubles here, not by <random>'s distributions,
// whose results are implementation-defined).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rotclean::gen {

struct GenOptions {
  int joints = 60;       // >= 1
  double rate_hz = 120;  // keys per second, > 0
  double seconds = 10;   // clip duration, > 0
  std::uint64_t seed = 1;
  bool skin = true;          // list every joint in one skin (no mesh uses it)
  int flip_every = 97;       // negate one key in this many (0: none)
  double noise_rad = 0.002;  // per-key measurement noise (rotation-vector components)
};

struct GenJoint {
  std::string name;
  int parent = -1;
  std::array<float, 3> translation{0, 0, 0};  // rest offset from the parent, metres
};

struct GenClip {
  std::vector<GenJoint> joints;
  std::vector<float> times;  // seconds, shared by every channel
  // rotations[j][k]: joint j's key k as x, y, z, w (sign flips and non-unit keys included).
  std::vector<std::vector<std::array<float, 4>>> rotations;
  std::vector<std::array<float, 3>> root_translation;  // joint 0's LINEAR translation keys
  bool skin = true;
};

// Throws std::invalid_argument when an option is out of range or the clip would exceed 2e8
// rotation keys (a GLB's 4 GB limit).
GenClip generate_clip(const GenOptions& options);

std::size_t rotation_key_count(const GenClip& clip);

std::vector<std::uint8_t> clip_to_glb(const GenClip& clip);

}  // namespace rotclean::gen
