// Freeing the source bytes the writer does not read (LoadOptions::keep_rotation_bytes), and the
// writer's safe-mode test it shares (private to the glTF io module).
#pragma once
#include <nlohmann/json.hpp>

#include "rotclean/document.hpp"
#include "source_file.hpp"

namespace rotclean::detail {

// Whether the writer keeps every old accessor and bufferView in place ("safe mode"): the file
// declares an extension that might refer to them from places the writer does not renumber.
bool writer_keeps_old_data(const nlohmann::json& gltf);

// Packs src's buffers again without the bufferViews that only rotation samplers the writer
// rewrites from doc's tracks refer to; those views then point at buffer -1, so a read of one
// fails (AccessorError) instead of seeing other bytes. Called once, by the loader.
void release_rewritten_rotation_data(const Document& doc, SourceFile& src);

}  // namespace rotclean::detail
