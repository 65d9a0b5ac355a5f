# Finds the Debian 12 packages radray builds against (scripts/deps.sh installs them).
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(pugixml REQUIRED)
find_package(assimp REQUIRED)
find_package(ZLIB REQUIRED)  # pbrt's .ply.gz meshes
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_path(TINYGLTF_INCLUDE_DIR tiny_gltf.h REQUIRED)  # libtinygltf-dev: header only to us (core/tiny_gltf_impl.cpp)

include(${CMAKE_CURRENT_LIST_DIR}/RadrayOIIO.cmake)
