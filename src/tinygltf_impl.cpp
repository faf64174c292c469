// The one translation unit that compiles tinygltf's implementation (the Debian header), with the
// configuration of gltf_tinygltf.hpp: images are never decoded, encoded, or loaded from disk by
// tinygltf; rotclean keeps their bytes as they are.
#define TINYGLTF_IMPLEMENTATION
#include "gltf_tinygltf.hpp"
