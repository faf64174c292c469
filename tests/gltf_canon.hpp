// Test-side judge of "everything but the rotation tracks is kept", independent of rotclean's io
// module (nlohmann JSON and robust_gltf.hpp only):
// - canonical(): a file's meaning outside its rotation tracks as one JSON value: scenes, nodes,
//   meshes, materials, textures, samplers, images by their bytes, skins, cameras, names, extras,
//   extensions, and every non-rotation channel's keys; accessors by content (type, component type,
//   count, decoded bytes), since the writer renumbers them. Two files mean the same outside their
//   rotations exactly when their canonical forms are equal.
// - write_in_form(): any rig rewritten as one of the three containers a user hands rotclean
//   (.glb; .gltf with data: URIs; .gltf with an external .bin and external images, the images in a
//   subfolder whose name needs percent-encoding, all named .png whatever their type), to test
//   every conversion between them.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "robust_gltf.hpp"

namespace rotclean::test {

// A glTF file as the judge reads it: its JSON, every buffer's bytes, the folder URIs resolve in.
struct Loaded {
  nlohmann::json j;
  std::vector<Bytes> buffers;
  std::filesystem::path base;
};
Loaded from_bytes(const Bytes& bytes, const std::filesystem::path& base);
Loaded load_independent(const std::filesystem::path& file);

// The bytes of image `img` (bufferView, data: URI, or a percent-encoded relative file URI).
Bytes image_bytes(const Loaded& l, const nlohmann::json& img);
nlohmann::json canonical(const Loaded& l);
// The first differing path between two JSON values (empty when equal), for a readable failure.
std::string first_difference(const nlohmann::json& a, const nlohmann::json& b);

// True for a channel target that animates a node's rotation: path "rotation", or path "pointer"
// with a KHR_animation_pointer of the form /nodes/<index>/rotation.
bool targets_rotation(const nlohmann::json& target);

enum class Form { Glb, GltfEmbedded, GltfExternal };
const char* to_string(Form form);  // "glb", "gltf-embedded", "gltf-external"
inline constexpr Form kForms[] = {Form::Glb, Form::GltfEmbedded, Form::GltfExternal};

// Writes `rig` into `dir` in `form` (as <stem>.glb or <stem>.gltf plus its files); returns the
// main file. Every image of the rig is then stored as the form stores images (GLB bufferView,
// data: URI, or file); the views that held image bytes in the source stay in the buffer unused
// (valid: the validator reports them as info only), which also makes the writer drop views; and
// every animation sampler gets its own accessors in views of their own, as some exporters write
// them, so that the writer stores fewer views than it drops.
std::filesystem::path write_in_form(const std::filesystem::path& rig, Form form,
                                    const std::filesystem::path& dir);

}  // namespace rotclean::test
