// A loaded glTF file as rotclean sees it: the node hierarchy (for forward kinematics), every
// animation's channels, and its rotation tracks as plain arrays that the pipeline may rewrite.
// The glTF JSON and buffers themselves stay behind `source`, an opaque handle only the glTF io
// module reads, so that the writer can emit everything else unchanged.
#pragma once
#include <cstdint>
#include <filesystem>
#include <glm/mat4x4.hpp>
#include <memory>
#include <string>
#include <vector>

#include "rotclean/track.hpp"

namespace rotclean {

struct SourceFile;  // defined by the glTF io module only

enum class Path { Translation, Rotation, Scale, Weights };
const char* to_string(Path path);  // "translation", "rotation", "scale", "weights"

struct Node {
  std::string name;
  int parent = -1;
  std::vector<int> children;
  // Rest transform. When has_matrix, `matrix` is the local transform (such nodes cannot be
  // animated); otherwise translation * rotation * scale.
  glm::vec3 translation{0.0f};
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};
  glm::vec3 scale{1.0f};
  bool has_matrix = false;
  glm::mat4 matrix{1.0f};
  bool is_joint = false;  // listed in some skin's joints
};

struct Skin {
  std::string name;
  std::vector<int> joints;
};

// Every channel of an animation, whatever its path (for `info` and for the writer).
struct ChannelInfo {
  int channel = -1;  // index in the source animation's channels
  int node = -1;
  Path path = Path::Rotation;
  int sampler = -1;
  int input_accessor = -1;
  int output_accessor = -1;
  Interpolation interpolation = Interpolation::Linear;
  std::size_t keys = 0;
  int component_type = 0;  // glTF componentType of the output (5126 float, 5122 short, ...)
  bool normalized = false;
  // The target is a KHR_animation_pointer ("/nodes/<node>/<path>") rather than node + path: the
  // same property, so `node` and `path` say what it animates (checks for two channels animating
  // one property cover both spellings); the writer keeps the pointer form.
  bool pointer = false;
};

struct RotationChannel {
  int channel = -1;  // index in the source animation's channels
  int node = -1;
  int sampler = -1;
  int input_accessor = -1;  // source accessors
  int output_accessor = -1;
  Interpolation source_interpolation = Interpolation::Linear;
  std::size_t source_keys = 0;
  bool pointer = false;  // animated through KHR_animation_pointer (see ChannelInfo::pointer)
  RotationTrack track;   // what the writer emits; the loader fills it with the decoded source
  Encoding encoding = Encoding::Float;  // how the writer stores the outputs
  // With WriteOptions::meshopt and encoding Int16: > 0 stores the outputs with
  // EXT_meshopt_compression's QUATERNION filter at this many bits (4..16); track.values are
  // then the keys to encode, and players read meshopt_quat_roundtrip(values, bits). 0: no filter.
  int meshopt_bits = 0;
  bool remove = false;  // the writer drops this channel (e.g. --drop-rest)
  // The error budget these keys were compressed at, as rotclean marks its outputs (output
  // accessor extras "rotclean_budget"): the loader reads it, the writer writes it. A clean at
  // the same budget keeps such a track as stored, so cleaning a cleaned file changes nothing
  // (a second pass would otherwise spend a second budget on top of the first).
  std::string compressed_at;
};

struct Vec3Channel {
  int channel = -1;
  int node = -1;
  bool pointer = false;  // animated through KHR_animation_pointer (see ChannelInfo::pointer)
  Vec3Track track;
};

struct Animation {
  std::string name;                        // may be empty
  std::vector<ChannelInfo> channels;       // all channels, source order
  std::vector<RotationChannel> rotations;  // rotation channels, source order
  std::vector<Vec3Channel> translations;   // for forward kinematics
  std::vector<Vec3Channel> scales;         // for forward kinematics
  float start = 0.0f;                      // first key time over all channels
  float end = 0.0f;                        // last key time over all channels
};

// What the loader repaired (each also produces a warning; --strict refuses them instead).
struct Repairs {
  std::size_t strided_accessors = 0;  // byteStride on animation data, read honouring it
  std::size_t min_max_fixed = 0;      // missing or wrong accessor min/max on inputs
  std::size_t duplicate_times = 0;    // keys moved to the next representable time
};

struct Document {
  std::filesystem::path path;
  std::vector<Node> nodes;
  std::vector<Skin> skins;
  std::vector<Animation> animations;
  std::vector<std::string> warnings;  // one line per repair, naming what was done
  Repairs repairs;
  std::shared_ptr<const SourceFile> source;
};

}  // namespace rotclean
