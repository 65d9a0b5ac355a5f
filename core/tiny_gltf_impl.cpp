// tinygltf's implementation, compiled once here (Debian's libtinygltf-dev is header-only
// to us: no link dependency, and the fuzz build instruments it). No stb: radray never
// decodes images here (OIIO reads them from their files: core/gltf_materials.cpp), and never
// writes glTF. The JSON backend is nlohmann-json (nlohmann-json3-dev).
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wall"
#pragma GCC diagnostic ignored "-Wextra"
#include <tiny_gltf.h>
#pragma GCC diagnostic pop
