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
  tinygltf::Model model;           // structure + buffers[i].data (decoded bytes)
  // Per animation, per channel: true when the loader skipped it (no target node, or a
  // KHR_animation_pointer target); the writer keeps such channels and their samplers verbatim.
  std::vector<std::vector<bool>> skipped_channel;
  // Per animation, per sampler: its input times as read and repaired (strictly increasing);
  // empty for samplers that only skipped channels use.
  std::vector<std::vector<std::vector<float>>> sampler_times;
};

}  // namespace rotclean
