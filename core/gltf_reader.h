// The glTF 2.0 loader's reader (core/gltf_loader.cpp, docs/gltf.md): the GltfReader that
// maps tinygltf's model onto SceneDesc, and the JSON position index behind its messages.
// Its members live by job: the file, nodes, cameras and lights in gltf_loader.cpp; meshes
// in gltf_meshes.cpp; materials, textures and images in gltf_materials.cpp.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "core/atomic_file.h"
#include "core/gltf_loader.h"
#include "core/image_io.h"
#include "core/math.h"
#include "core/text.h"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wall"
#pragma GCC diagnostic ignored "-Wextra"
#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>
#pragma GCC diagnostic pop

namespace radray::gltf {

namespace fs = std::filesystem;
namespace tg = tinygltf;
using Json = nlohmann::json;

/// Luminous efficacy of the photometric definitions (the candela's 540 THz / 555 nm):
/// 683 lm/W. KHR_lights_punctual gives point and spot intensity in candela (lm/sr) and
/// directional illuminance in lux (lm/m^2); radray wants W/sr and W/m^2.
constexpr double kLumensPerWatt = 683.0;
/// The deepest JSON nesting accepted (arrays and objects).
constexpr size_t kMaxJsonDepth = 128;

/// Extensions the loader reads; a file that requires any other is refused.
inline const std::set<std::string> kSupportedExtensions = {
    "KHR_lights_punctual",   "KHR_materials_emissive_strength",
    "KHR_texture_transform", "KHR_materials_specular",
    "KHR_materials_ior",     "KHR_materials_transmission",
    "KHR_materials_volume"};

/// 1-based line and column (bytes) of a byte offset in `text`.
std::pair<int, int> lineColumn(std::string_view text, size_t offset);

/// Every value's line:column in a JSON text nlohmann has accepted, by JSON pointer
/// ("/meshes/0/primitives/1"). Scalars deeper than kMaxScalarDepth are not indexed (their
/// container is), to bound the index on files with large inline arrays.
class JsonPositions {
 public:
  void index(std::string_view s);

  /// The position of `pointer`, or of its nearest indexed ancestor; (0, 0) when none is.
  std::pair<int, int> find(std::string pointer) const;

  /// The deepest nesting of arrays and objects in the text.
  size_t maxDepth() const { return mMaxDepth; }

  static std::string escape(const std::string& key);

 private:
  static constexpr size_t kMaxScalarDepth = 8;
  std::unordered_map<std::string, std::pair<int, int>> mPos;
  size_t mMaxDepth = 0;
};

std::string firstLine(std::string s);

/// The image file extension for embedded bytes: from the MIME type, else the magic number.
std::string imageExtension(const std::string& mime, const std::vector<unsigned char>& b);

/// "%20" -> " " (glTF URIs are percent-encoded).
std::string percentDecode(const std::string& s);

/// The G and B channels of an image (as stored, normalised to [0, 1]); false when OIIO
/// cannot read it. A one- or two-channel image gives its first channel for both.
bool readChannels(const std::string& path, int& w, int& h, std::vector<float>& g, std::vector<float>& b);

class GltfReader {
 public:
  explicit GltfReader(std::string path) : mPath(std::move(path)) {
    mDesc.path = mPath;
    mDesc.camera.loc = mDesc.film.loc = mDesc.render.loc = SourceLoc{mPath, 0, 0};
  }

  SceneDesc read();

  /// tinygltf's image callback: keeps the encoded bytes of embedded images (data URIs and
  /// bufferViews; external files are never read here), after checking that a bufferView
  /// image lies inside its buffer (tinygltf 2.7 does not).
  static bool keepImageBytes(tg::Image* image, const int index, std::string* err, std::string*, int, int,
                             const unsigned char* bytes, int size, void* user);

 private:
  // --- locations and diagnostics

  SourceLoc at(const std::string& pointer) const;
  [[noreturn]] void fail(const std::string& pointer, const std::string& message, std::string text = {}) const;
  void warn(const std::string& pointer, const std::string& message);
  /// Warns once per `key` (the first place it applies).
  void warnOnce(const std::string& key, const std::string& pointer, const std::string& message);

  /// The JSON value at `pointer` in the document, or null.
  const Json* json(const std::string& pointer) const;
  double number(const std::string& pointer, double def) const;
  /// A numeric array of exactly `n` finite entries at `pointer`, or `def` when absent.
  std::vector<double> numbers(const std::string& pointer, size_t n, std::vector<double> def) const;

  // --- reading the file

  void readFile();

  void parseJson();

  void loadModel();

  /// For tinygltf's "'P' property is missing in T.": the first element of type T (top-level
  /// arrays and mesh primitives) that lacks P; the file alone when there is none.
  SourceLoc locateMissing(const std::string& msg) const;

  void checkExtensions();

  // --- nodes

  void readScene();

  /// No camera: look at the scene's bounding sphere from +z (glTF's front), along -z, with
  /// radray's default field of view spanning the smaller image extent, as a viewer does.
  void frameScene();

  DMat4 localMatrix(const tg::Node& n, const std::string& ptr);

  void readNode(int index, const DMat4& parent, const std::string& refPtr);

  // --- cameras

  void readCamera(int index, const DMat4& world, const std::string& nodePtr);

  // --- lights

  void readLight(int index, const DMat4& world, const std::string& refPtr);

  // --- meshes

  struct View {
    const unsigned char* data = nullptr;
    size_t count = 0;
    size_t stride = 0;
    int components = 0;
    int componentType = 0;
    bool normalized = false;
  };

  /// The accessor's elements, bounds-checked against their buffer.
  View accessor(int index, const std::string& refPtr, std::initializer_list<int> types, const char* what);

  /// Component `c` of element `i` as a double (normalised integers mapped to [0, 1] / [-1, 1]).
  static double component(const View& v, size_t i, int c);

  std::shared_ptr<const TriMesh> primitiveMesh(int meshIndex, size_t primIndex, const std::string& ptr);

  void readMesh(const tg::Node& node, int meshIndex, const DMat4& world, const std::string& nodePtr);

  // --- materials

  struct Emission {
    std::optional<Rgb> radiance;
    TextureDesc map;
    bool twoSided = false;
  };

  int plainCopy(int mat);

  /// radray's material for glTF material `index` (-1: the spec's default material).
  int material(int index, const std::string& refPtr);

  /// The metallic-roughness model onto radray's (docs/gltf.md "Materials"):
  ///   kd = base (1 - metallic) (1 - f0_dielectric); a Torrance-Sparrow (Smith G, GGX) lobe with ks = 1,
  ///   alpha = roughness^2 and Schlick Fresnel f0 = mix(f0_dielectric, base, metallic),
  ///   f0_dielectric = ((ior - 1) / (ior + 1))^2 * specularColor * specular (0.04 by
  ///   default); roughness below 0.03 (alpha < 1e-3) becomes a mirror k_r = 1 with the same
  ///   Fresnel. Approximated: the diffuse base is dimmed by (1 - f0), not by (1 - F(theta)).
  int mapMaterial(const tg::Material& g, const std::string& ptr);

  /// A glTF texture reference as a TextureDesc (colour = sRGB-encoded per the spec).
  TextureDesc texture(int index, int texCoord, const std::string& ptr, bool color);

  /// The file OIIO reads for image `index`: the external file, or the embedded bytes written
  /// once to a cache file named by their hash.
  std::string imagePath(int index);

  struct MetalRough {
    TextureDesc roughness;  ///< the baked alpha = G^2 map (single channel, float)
    double meanAlpha = 1.0;
    double meanMetallic = 1.0;
  };

  /// Reads the metallicRoughnessTexture (G roughness, B metallic) and writes alpha = G^2 as
  /// a one-channel float image next to the embedded-image cache.
  MetalRough bakeMetallicRoughness(const TextureDesc& src, const std::string& ptr);

  std::string mPath;
  std::string mBytes;
  std::string mJsonText;
  bool mBinary = false;
  Json mDoc;
  JsonPositions mPositions;
  tg::Model mModel;
  SceneDesc mDesc;
  std::string mScenePtr;
  std::vector<bool> mOnPath;
  size_t mNodeVisits = 0;
  bool mHaveCamera = false;
  std::vector<int> mMaterials;      // glTF material -> index in mDesc.materials
  std::vector<Emission> mEmission;  // per mDesc.materials entry
  std::map<int, int> mPlain;        // material -> its copy without maps
  int mDefaultMaterial = -1;
  std::map<std::pair<int, size_t>, std::shared_ptr<const TriMesh>> mMeshCache;
  std::map<int, std::vector<unsigned char>> mImageBytes;
  std::map<int, std::string> mImagePaths;
  std::map<std::string, MetalRough> mBaked;
  std::set<std::string> mWarned;
};

}  // namespace radray::gltf
