// Bridges tinygltf's parse to the plain accessor reader (accessor.hpp): describes accessor N of a
// model as byte spans and parameters, checking every index (accessor, bufferView, buffer) and
// every range against the real buffer bytes. Throws detail::AccessorError on any problem.
#pragma once
#include "accessor.hpp"
#include "gltf_tinygltf.hpp"

namespace rotclean::detail {

AccessorDesc describe_accessor(const tinygltf::Model& model, int accessor);

// The bytes of bufferView `view`, checked against its buffer.
std::span<const std::uint8_t> view_bytes(const tinygltf::Model& model, int view);

}  // namespace rotclean::detail
