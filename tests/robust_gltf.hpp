// Test-side glTF plumbing for the robustness suites (malformed files, round trips, write faults),
// written independently of rotclean's io module so that it can judge it: read any rig into one
// self-contained GLB form (every buffer merged into the BIN chunk, external and data: images
// embedded), pack and unpack GLB bytes, address accessor elements to corrupt them, and decode
// accessors into plain bytes for comparison.
#pragma once
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace rotclean::test {

using Bytes = std::vector<std::uint8_t>;

// A glTF asset as JSON plus its binary chunk (buffer 0, which has no uri).
struct Asset {
  nlohmann::json json;
  Bytes bin;
};

Bytes base64_decode(const std::string& text);  // throws std::runtime_error on bad input

// Every buffer of `j` as bytes: the GLB BIN chunk for a buffer without uri, data: URIs decoded,
// other URIs read relative to base_dir.
std::vector<Bytes> resolve_buffers(const nlohmann::json& j, const Bytes& glb_bin,
                                   const std::filesystem::path& base_dir);

// Splits GLB bytes into JSON and BIN chunk; nullopt when they are not a well-formed GLB.
std::optional<Asset> parse_glb(const Bytes& glb);
Bytes pack_glb(const nlohmann::json& j, const Bytes& bin);
Bytes pack_glb(const Asset& a);
// From JSON text as it is (e.g. nested deeper than nlohmann can dump).
Bytes pack_glb_text(const std::string& json_text, const Bytes& bin);

// Reads a .gltf or .glb rig into one self-contained asset: a single buffer (the BIN chunk) holding
// every former buffer (views re-pointed, offsets shifted) and every image's bytes.
Asset read_self_contained(const std::filesystem::path& file);

// Accessor helpers (non-sparse accessors only for element addresses).
int component_size(int component_type);
int component_count(const std::string& type);
// Byte offset of accessor `a`'s element `i` in the single buffer of `asset`.
std::size_t element_offset(const Asset& asset, int a, std::size_t i);
float read_float(const Asset& asset, int a, std::size_t i, int component);
void write_float(Asset& asset, int a, std::size_t i, int component, float value);

// Accessor `a` decoded into tightly packed element bytes (byteStride honoured, sparse applied).
Bytes accessor_bytes(const nlohmann::json& j, const std::vector<Bytes>& buffers, int a);
// The bytes of a buffer view.
Bytes view_bytes(const nlohmann::json& j, const std::vector<Bytes>& buffers, int view);

std::string fnv_hex(const Bytes& bytes);  // a short content digest for messages

// A rotation channel of the asset, with its sampler and accessors (the first one found, or the
// first whose output is float when float_output).
struct RotationRef {
  int animation = -1, channel = -1, sampler = -1, input = -1, output = -1;
  std::string interpolation;
};
std::optional<RotationRef> first_rotation(const Asset& asset, bool float_output = true,
                                          std::size_t min_keys = 1);

}  // namespace rotclean::test
