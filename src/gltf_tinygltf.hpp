// tinygltf, configured the one way rotclean uses it: no image decoding or encoding, no loading of
// external images. Every file of the glTF io module includes tinygltf through this header, so
// that all translation units see the same declarations.
#pragma once
#ifndef TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE
#endif
#ifndef TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#endif
#ifndef TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#endif
#include <tiny_gltf.h>
