// The only module that knows glTF files. `load` reads .gltf (external .bin, data: URIs) and .glb,
// decodes every animation accessor form the spec allows (float and normalized integer outputs,
// byteOffset, sparse) and validates everything the pipeline touches: a malformed file is an
// InputError naming the file and the problem; a repairable rule break is repaired with a warning
// (or refused when options.strict). `write` emits the document with its rotation tracks rewritten
// and everything else preserved; it writes atomically and never leaves a partial file.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "rotclean/document.hpp"

namespace rotclean {

struct LoadOptions {
  bool strict = false;  // refuse repairable rule breaks instead of repairing them
  // false: once the tracks hold them, the file's bytes of rotation outputs and key times that
  // write() writes again from the tracks are freed (on a motion-capture clip, nearly the whole
  // file). The document writes exactly the same; clean loads so. Nothing is freed where the
  // writer keeps old data in place (an extension it does not know, EXT_meshopt_compression).
  bool keep_rotation_bytes = true;
};

Document load(const std::filesystem::path& path, const LoadOptions& options = {});

// Loads from memory; `name` is used in messages and to choose .glb / .gltf parsing (a .glb is
// also recognised by its magic). External files resolve relative to `base_dir`.
Document load_from_memory(const std::vector<std::uint8_t>& bytes, const std::string& name,
                          const std::filesystem::path& base_dir, const LoadOptions& options = {});

struct WriteOptions {
  bool meshopt = false;  // EXT_meshopt_compression for animation data (compression issue)
};

// Writes `doc` to `out`: .glb or .gltf (plus one .bin beside it) by the extension of `out`.
// Throws OutputError when it cannot write; nothing is left at `out` then.
void write(const Document& doc, const std::filesystem::path& out, const WriteOptions& options = {});

// Serializes to memory as GLB (used by tests and the fuzzer).
std::vector<std::uint8_t> write_glb_to_memory(const Document& doc, const WriteOptions& options = {});

}  // namespace rotclean
