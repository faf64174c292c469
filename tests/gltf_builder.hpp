// Synthetic glTF files for tests: describe a small rig (nodes, animations, channels with their
// keys and how each accessor is stored) and get the glTF JSON and its one binary buffer, then
// write them as .glb, as .gltf with a data: URI, or as .gltf with an external .bin.
//
//   using namespace rotclean::test;
//   Rig rig;
//   rig.nodes = {{.name = "root"}, {.name = "arm", .parent = 0}};
//   ChannelSpec ch;
//   ch.node = 1;
//   ch.times = {0, 1};
//   ch.values = flat({rot_xyzw({0, 0, 1}, 0), rot_xyzw({0, 0, 1}, 90)});  // x, y, z, w per key
//   ch.output.component_type = kShortNormalized;                       // normalized shorts
//   rig.animations = {{.name = "wave", .channels = {ch}}};
//   Built b = build(rig);
//   b.json["accessors"][0].erase("min");         // break it on purpose, if the test wants that
//   auto file = save(b, dir / "wave.glb");       // container chosen by the extension
//
// Every accessor gets its own bufferView, 4-byte aligned, in buffer 0. Unless a test edits the
// JSON, the files pass the Khronos validator (tests check that).
#pragma once
#include <array>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rotclean::test {

// glTF componentType codes; the integer ones are written normalized.
inline constexpr int kFloatComponent = 5126;
inline constexpr int kByteNormalized = 5120;
inline constexpr int kUByteNormalized = 5121;
inline constexpr int kShortNormalized = 5122;
inline constexpr int kUShortNormalized = 5123;

// How one accessor is stored.
struct AccessorForm {
  int component_type = kFloatComponent;  // integers are quantized: round(c * 127 / 255 / ...)
  std::size_t stride = 0;  // byteStride on its bufferView (0: tightly packed, as the spec wants)
  std::size_t byte_offset = 0;  // accessor byteOffset (the view starts with that many zero bytes)
  // Sparse: the bufferView holds the values with every odd element zeroed, and the sparse
  // substitution restores those elements (indices of sparse_index_type: 5121, 5123 or 5125).
  bool sparse = false;
  int sparse_index_type = 5123;
  bool min_max = true;  // write min/max (inputs always get them unless this is false)
};

struct ChannelSpec {
  int node = 0;
  std::string path = "rotation";         // "translation", "scale", "weights", or anything else
  std::string interpolation = "LINEAR";  // written as given ("STEP", "CUBICSPLINE", ...)
  std::vector<float> times;              // seconds
  // Flat components of every output element: x, y, z, w per rotation key (glTF order), x, y, z
  // per translation / scale key, one weight per morph target per key. CUBICSPLINE: each key is
  // (in-tangent, value, out-tangent).
  std::vector<float> values;
  AccessorForm input;
  AccessorForm output;
  int shared_input = -1;  // reuse the input accessor of channel k (< this one) of the animation
};

struct RigAnimation {
  std::string name;
  std::vector<ChannelSpec> channels;
};

struct RigNode {
  std::string name;
  int parent = -1;
  std::array<float, 3> translation{0, 0, 0};
  std::array<float, 4> rotation{0, 0, 0, 1};  // x, y, z, w
  std::array<float, 3> scale{1, 1, 1};
  bool joint = true;      // listed in the rig's skin (the skin is omitted if no node is a joint)
  int morph_targets = 0;  // > 0: the node gets a one-triangle mesh with that many targets
};

struct Rig {
  std::vector<RigNode> nodes;
  std::vector<RigAnimation> animations;
};

// The JSON and its buffer (buffers[0] has byteLength set, no uri yet).
struct Built {
  nlohmann::json json;
  std::vector<std::uint8_t> bin;
};

Built build(const Rig& rig);

// Adds to animation `animation` a KHR_animation_pointer channel on sampler `sampler` that
// animates material 0's baseColorFactor (not a node's rotation: the loader skips it and the
// writer keeps it verbatim), with that material and the extension declared.
void add_colour_pointer_channel(Built& b, std::size_t animation, std::size_t sampler);

// Writes `b` to `file` by its extension: .glb (BIN chunk), .gltf (external <stem>.bin beside it,
// or a data: URI buffer when embed is true). Returns `file`.
std::filesystem::path save(const Built& b, const std::filesystem::path& file, bool embed = false);
std::vector<std::uint8_t> to_glb(const Built& b);

// A rig of `n` nodes in a chain (node i's parent is i - 1), each 0.1 along +y from its parent.
Rig chain(int n);

// A LINEAR rotation channel on `node` with these times and keys (x, y, z, w).
ChannelSpec rotation_channel(int node, std::vector<float> times,
                             std::vector<std::array<float, 4>> keys);

// A chain of 4 whose animations use every accessor form: animation 0 has float (channel 0),
// sparse short (1, sharing 0's input) and byte (2) rotations, a sparse translation on 0's input
// (3) and byte morph weights (4); animation 1 a CUBICSPLINE rotation and a STEP scale. `strided`
// gives channel 0's accessors and the translation's output a byteStride (and that output a
// byteOffset).
Rig every_form(bool strided);

// Rotation of `degrees` about `axis` (need not be unit), as x, y, z, w.
std::array<float, 4> rot_xyzw(std::array<float, 3> axis, float degrees);

// Concatenates small arrays into one flat component list.
std::vector<float> flat(const std::vector<std::array<float, 4>>& v);
std::vector<float> flat3(const std::vector<std::array<float, 3>>& v);

// The stored value of c for an integer componentType, as a glTF reader decodes it (for
// expectations): float passes through.
float quantized(float c, int component_type);

}  // namespace rotclean::test
