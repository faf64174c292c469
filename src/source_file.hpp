// The glTF io module's private view of a loaded file (Document::source): the original JSON
// (for a .glb, its JSON chunk) that the writer edits, tinygltf's parse of it (structure and the
// decoded buffers), and what the loader learned that the writer needs.
#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gltf_tinygltf.hpp"
#include "rotclean/document.hpp"

namespace rotclean {

struct SourceFile {
  std::string name;                // the file as named in messages
  std::filesystem::path base_dir;  // external files resolve relative to it
  bool glb = false;                // read from a .glb
  nlohmann::json json;             // the original JSON, untouched
  // Structure + buffers[i].data (decoded bytes). Animation bufferViews with
  // EXT_meshopt_compression point at extra buffers appended after the file's, holding their
  // decompressed bytes; the JSON still says where the compressed bytes are.
  tinygltf::Model model;
  // Per animation, per channel: true when the loader skipped it (no target node, or a
  // KHR_animation_pointer target); the writer keeps such channels and their samplers verbatim.
  std::vector<std::vector<bool>> skipped_channel;
  // Per buffer: true when it is an EXT_meshopt_compression fallback that the loader did not
  // load (tinygltf holds a 1-byte stand-in); only compressed views refer to such buffers.
  std::vector<bool> placeholder_buffers;
  // Per animation, per sampler: its input times as read and repaired (strictly increasing);
  // empty for rotation samplers (written from their tracks) and for samplers that only skipped
  // channels use.
  std::vector<std::vector<std::vector<float>>> sampler_times;
};

}  // namespace rotclean
