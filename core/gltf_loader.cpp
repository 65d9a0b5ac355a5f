// glTF 2.0 loader (docs/gltf.md): tinygltf reads the file (JSON, .glb container, buffers,
// data URIs); this file maps its model onto SceneDesc. nlohmann-json parses the JSON text
// a second time, for the location of syntax errors and to read the KHR extensions'
// parameters, and a structural scan of the same text gives every JSON value's
// line:column, so a bad value is reported at its place in the file.
#include "core/atomic_file.h"
#include "core/gltf_loader.h"
#include "core/image_io.h"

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

namespace radray {
namespace {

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
const std::set<std::string> kSupportedExtensions = {"KHR_lights_punctual", "KHR_materials_emissive_strength",
                                                    "KHR_texture_transform", "KHR_materials_specular",
                                                    "KHR_materials_ior", "KHR_materials_transmission",
                                                    "KHR_materials_volume"};

/// 1-based line and column (bytes) of a byte offset in `text`.
std::pair<int, int> lineColumn(std::string_view text, size_t offset) {
  offset = std::min(offset, text.size());
  int line = 1, col = 1;
  for (size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n')
      ++line, col = 1;
    else
      ++col;
  }
  return {line, col};
}

/// Every value's line:column in a JSON text nlohmann has accepted, by JSON pointer
/// ("/meshes/0/primitives/1"). Scalars deeper than kMaxScalarDepth are not indexed (their
/// container is), to bound the index on files with large inline arrays.
class JsonPositions {
 public:
  void index(std::string_view s) {
    struct Frame {
      bool array;
      int next;         // array: index of the next element
      std::string ptr;  // this container's pointer
      std::string key;  // object: the key just read
      bool wantKey;     // object: the next string is a key
    };
    std::vector<Frame> st;
    int line = 1, col = 1;
    size_t i = 0;
    auto advance = [&](size_t n) {
      for (size_t k = 0; k < n && i < s.size(); ++k, ++i) {
        if (s[i] == '\n')
          ++line, col = 1;
        else
          ++col;
      }
    };
    auto childPtr = [&]() -> std::string {
      if (st.empty()) return "";
      const Frame& f = st.back();
      return f.ptr + "/" + (f.array ? std::to_string(f.next) : escape(f.key));
    };
    auto record = [&](const std::string& p) { mPos.emplace(p, std::make_pair(line, col)); };
    while (i < s.size()) {
      const char c = s[i];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == ':') {
        advance(1);
      } else if (c == '{' || c == '[') {
        const std::string p = childPtr();
        record(p);
        st.push_back({c == '[', 0, p, {}, c == '{'});
        mMaxDepth = std::max(mMaxDepth, st.size());
        advance(1);
      } else if (c == '}' || c == ']') {
        if (!st.empty()) st.pop_back();
        advance(1);
      } else if (c == ',') {
        if (!st.empty()) {
          if (st.back().array)
            ++st.back().next;
          else
            st.back().wantKey = true;
        }
        advance(1);
      } else if (c == '"') {
        size_t j = i + 1;
        std::string text;
        while (j < s.size() && s[j] != '"') {
          if (s[j] == '\\' && j + 1 < s.size()) {
            const char e = s[j + 1];
            text += e == 'n' ? '\n' : e == 't' ? '\t' : e;  // keys of glTF are ASCII
            j += 2;
          } else {
            text += s[j++];
          }
        }
        if (!st.empty() && !st.back().array && st.back().wantKey) {
          st.back().key = text;
          st.back().wantKey = false;
        } else if (st.size() <= kMaxScalarDepth) {
          record(childPtr());
        }
        advance(j + 1 - i);
      } else {  // a number or a literal
        if (st.size() <= kMaxScalarDepth) record(childPtr());
        size_t j = i;
        while (j < s.size() && !std::strchr(",]} \t\r\n", s[j])) ++j;
        advance(std::max<size_t>(j - i, 1));
      }
    }
  }

  /// The position of `pointer`, or of its nearest indexed ancestor; (0, 0) when none is.
  std::pair<int, int> find(std::string pointer) const {
    while (true) {
      auto it = mPos.find(pointer);
      if (it != mPos.end()) return it->second;
      if (pointer.empty()) return {0, 0};
      pointer.resize(pointer.rfind('/'));
    }
  }

  /// The deepest nesting of arrays and objects in the text.
  size_t maxDepth() const { return mMaxDepth; }

  static std::string escape(const std::string& key) {
    std::string out;
    for (char c : key) {
      if (c == '~')
        out += "~0";
      else if (c == '/')
        out += "~1";
      else
        out += c;
    }
    return out;
  }

 private:
  static constexpr size_t kMaxScalarDepth = 8;
  std::unordered_map<std::string, std::pair<int, int>> mPos;
  size_t mMaxDepth = 0;
};

std::string firstLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  const size_t nl = s.find('\n');
  if (nl != std::string::npos) s = s.substr(0, nl) + " (and more)";
  return s;
}

/// FNV-1a, 64 bits: the name of an embedded image's cache file.
uint64_t fnv1a(const std::vector<unsigned char>& bytes) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char b : bytes) h = (h ^ b) * 1099511628211ull;
  return h;
}

/// The image file extension for embedded bytes: from the MIME type, else the magic number.
std::string imageExtension(const std::string& mime, const std::vector<unsigned char>& b) {
  if (mime == "image/png") return ".png";
  if (mime == "image/jpeg") return ".jpg";
  if (b.size() >= 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return ".png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ".jpg";
  return "";
}

/// "%20" -> " " (glTF URIs are percent-encoded).
std::string percentDecode(const std::string& s) {
  std::string out;
  for (size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += s[i];
    }
  }
  return out;
}

/// The G and B channels of an image (as stored, normalised to [0, 1]); false when OIIO
/// cannot read it. A one- or two-channel image gives its first channel for both.
bool readChannels(const std::string& path, int& w, int& h, std::vector<float>& g, std::vector<float>& b) {
  ImageFileReader in(path);
  if (!in.ok()) return false;
  w = in.width();
  h = in.height();
  const int nc = in.channels();
  if (w <= 0 || h <= 0 || nc <= 0 || int64_t(w) * h > (int64_t(1) << 28)) return false;
  std::vector<float> px;
  if (!in.read(nc, px)) return false;
  const int gi = nc >= 3 ? 1 : 0, bi = nc >= 3 ? 2 : 0;
  g.resize(size_t(w) * h);
  b.resize(size_t(w) * h);
  for (size_t i = 0; i < g.size(); ++i) {
    g[i] = std::clamp(px[i * nc + gi], 0.0f, 1.0f);
    b[i] = std::clamp(px[i * nc + bi], 0.0f, 1.0f);
  }
  return true;
}

class GltfReader {
 public:
  explicit GltfReader(std::string path) : mPath(std::move(path)) {
    mDesc.path = mPath;
    mDesc.camera.loc = mDesc.film.loc = mDesc.render.loc = SourceLoc{mPath, 0, 0};
  }

  SceneDesc read() {
    readFile();
    parseJson();
    loadModel();
    checkExtensions();
    mMaterials.assign(mModel.materials.size(), -1);
    readScene();
    validateScene(mDesc, mDesc.warnings);
    return std::move(mDesc);
  }

  /// tinygltf's image callback: keeps the encoded bytes of embedded images (data URIs and
  /// bufferViews; external files are never read here), after checking that a bufferView
  /// image lies inside its buffer (tinygltf 2.7 does not).
  static bool keepImageBytes(tg::Image* image, const int index, std::string* err, std::string*, int, int,
                             const unsigned char* bytes, int size, void* user) {
    GltfReader& r = *static_cast<GltfReader*>(user);
    if (image->bufferView >= 0) {
      const auto& views = r.mModel.bufferViews;
      bool ok = static_cast<size_t>(image->bufferView) < views.size() &&
                static_cast<size_t>(views[image->bufferView].buffer) < r.mModel.buffers.size();
      if (ok) {
        const tg::BufferView& bv = views[image->bufferView];
        const size_t n = r.mModel.buffers[bv.buffer].data.size();
        ok = bv.byteOffset <= n && bv.byteLength <= n - bv.byteOffset;  // no wrap-around
      }
      if (!ok) {
        if (err) *err += "image[" + std::to_string(index) + "]: bufferView outside its buffer\n";
        return false;
      }
    }
    if (size < 0) return false;
    r.mImageBytes[index].assign(bytes, bytes + size);
    return true;
  }

 private:
  // --- locations and diagnostics

  SourceLoc at(const std::string& pointer) const {
    const auto [line, col] = mPositions.find(pointer);
    return SourceLoc{mPath, line, col};
  }
  [[noreturn]] void fail(const std::string& pointer, const std::string& message,
                         std::string text = {}) const {
    throw SceneError(at(pointer), message, std::move(text));
  }
  void warn(const std::string& pointer, const std::string& message) {
    mDesc.warnings.push_back({at(pointer), message});
  }
  /// Warns once per `key` (the first place it applies).
  void warnOnce(const std::string& key, const std::string& pointer, const std::string& message) {
    if (mWarned.insert(key).second) warn(pointer, message);
  }

  /// The JSON value at `pointer` in the document, or null.
  const Json* json(const std::string& pointer) const {
    const Json::json_pointer p(pointer);
    return mDoc.contains(p) ? &mDoc.at(p) : nullptr;
  }
  double number(const std::string& pointer, double def) const {
    const Json* v = json(pointer);
    if (!v) return def;
    if (!v->is_number()) fail(pointer, "'" + pointer + "' must be a number");
    const double x = v->get<double>();
    if (!std::isfinite(x)) fail(pointer, "'" + pointer + "' must be finite");
    return x;
  }
  /// A numeric array of exactly `n` finite entries at `pointer`, or `def` when absent.
  std::vector<double> numbers(const std::string& pointer, size_t n, std::vector<double> def) const {
    const Json* v = json(pointer);
    if (!v) return def;
    if (!v->is_array() || v->size() != n)
      fail(pointer, fmt::format("'{}' must be an array of {} numbers", pointer, n));
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i) out.push_back(number(pointer + "/" + std::to_string(i), 0.0));
    return out;
  }

  // --- reading the file

  void readFile() {
    std::ifstream in(mPath, std::ios::binary);
    if (!in) throw SceneError(SourceLoc{mPath}, "cannot open glTF file");
    std::stringstream ss;
    ss << in.rdbuf();
    mBytes = ss.str();
    mBinary = mBytes.size() >= 4 && mBytes.compare(0, 4, "glTF") == 0;
    if (!mBinary) {
      mJsonText = mBytes;
      return;
    }
    // GLB: a 12-byte header (magic, version, length), then chunks of (length, type, data);
    // the first is the JSON (type 'JSON'), an optional second the binary buffer ('BIN\0').
    auto u32 = [&](size_t at) {
      uint32_t v = 0;
      std::memcpy(&v, mBytes.data() + at, 4);
      return v;
    };
    const SourceLoc loc{mPath};
    if (mBytes.size() < 20) throw SceneError(loc, "truncated .glb file: shorter than its 20-byte header");
    if (u32(4) != 2)
      throw SceneError(loc, fmt::format("unsupported .glb container version {}; expected 2", u32(4)));
    if (u32(8) > mBytes.size())
      throw SceneError(loc, fmt::format("truncated .glb file: the header gives {} bytes, the file has {}",
                                        u32(8), mBytes.size()));
    const uint32_t jsonLength = u32(12);
    if (u32(16) != 0x4E4F534Au) throw SceneError(loc, "malformed .glb file: the first chunk is not JSON");
    if (jsonLength > mBytes.size() - 20)
      throw SceneError(
          loc, fmt::format("truncated .glb file: its JSON chunk of {} bytes runs past the end", jsonLength));
    mJsonText = mBytes.substr(20, jsonLength);
  }

  void parseJson() {
    try {
      mDoc = Json::parse(mJsonText);
    } catch (const Json::parse_error& e) {
      const auto [line, col] = lineColumn(mJsonText, e.byte > 0 ? e.byte - 1 : 0);
      std::string what = e.what();
      const size_t colon = what.find(": ", what.find("parse error"));
      what = colon == std::string::npos ? what : what.substr(colon + 2);
      throw SceneError(SourceLoc{mPath, line, col}, "invalid JSON: " + what);
    } catch (const Json::exception& e) {
      // Not a syntax error (a number out of range: "number overflow parsing '1e999'"): no
      // byte position, so locate the quoted token in the text.
      std::string what = e.what();
      const size_t close = what.find_last_of('\'');
      const size_t open =
          close == std::string::npos || close == 0 ? std::string::npos : what.rfind('\'', close - 1);
      SourceLoc loc{mPath};
      if (open != std::string::npos) {
        const size_t at = mJsonText.find(what.substr(open + 1, close - open - 1));
        if (at != std::string::npos) std::tie(loc.line, loc.column) = lineColumn(mJsonText, at);
      }
      const size_t bracket = what.find("] ");
      throw SceneError(loc,
                       "invalid JSON: " + (bracket == std::string::npos ? what : what.substr(bracket + 2)));
    }
    if (!mDoc.is_object()) throw SceneError(SourceLoc{mPath, 1, 1}, "a glTF file's JSON must be an object");
    mPositions.index(mJsonText);
    // tinygltf converts extras and extensions recursively: bound the nesting (glTF itself
    // needs fewer than ten levels).
    if (mPositions.maxDepth() > kMaxJsonDepth)
      throw SceneError(SourceLoc{mPath, 1, 1},
                       fmt::format("JSON nested deeper than {} levels", kMaxJsonDepth));
    const Json* version = json("/asset/version");
    if (!version)
      fail("/asset", "missing asset.version (a glTF 2.0 file has \"asset\": {\"version\": \"2.0\"})");
    if (!version->is_string() || version->get<std::string>().rfind("2.", 0) != 0)
      fail("/asset/version", "unsupported glTF version " + version->dump() + "; radray reads glTF 2.x");
  }

  void loadModel() {
    tg::TinyGLTF loader;
    loader.SetImageLoader(&GltfReader::keepImageBytes, this);
    std::string err, warn;
    const std::string base = fs::path(mPath).parent_path().string();
    bool ok = false;
    if (mBytes.size() > std::numeric_limits<unsigned int>::max())
      throw SceneError(SourceLoc{mPath}, "glTF file larger than 4 GB (tinygltf's limit)");
    try {
      if (mBinary) {
        ok = loader.LoadBinaryFromMemory(&mModel, &err, &warn,
                                         reinterpret_cast<const unsigned char*>(mBytes.data()),
                                         static_cast<unsigned int>(mBytes.size()), base);
      } else {
        ok = loader.LoadASCIIFromString(&mModel, &err, &warn, mJsonText.data(),
                                        static_cast<unsigned int>(mJsonText.size()), base);
      }
    } catch (const std::exception& e) {  // tinygltf lets std::vector::at and friends throw
      throw SceneError(SourceLoc{mPath}, std::string("glTF: tinygltf failed: ") + e.what());
    }
    if (!ok || !err.empty()) {
      // tinygltf names the element ("image[3]", "'count' property is missing in Accessor")
      // but keeps no positions: a missing required property is located by finding the
      // first such element without it; anything else carries the file only.
      const std::string msg = firstLine(err.empty() ? "tinygltf could not read the file" : err);
      throw SceneError(locateMissing(msg), "glTF: " + msg);
    }
    std::istringstream ws(warn);
    for (std::string line; std::getline(ws, line);)
      if (!line.empty()) mDesc.warnings.push_back({SourceLoc{mPath}, "glTF: " + line});
  }

  /// For tinygltf's "'P' property is missing in T.": the first element of type T (top-level
  /// arrays and mesh primitives) that lacks P; the file alone when there is none.
  SourceLoc locateMissing(const std::string& msg) const {
    static const std::map<std::string, std::string> kArrays = {
        {"Accessor", "accessors"}, {"BufferView", "bufferViews"},
        {"Buffer", "buffers"},     {"Camera", "cameras"},
        {"Skin", "skins"},         {"Primitive", "primitives"}};
    const std::string tail = "' property is missing in ";
    const size_t q = msg.find(tail);
    if (msg.empty() || msg[0] != '\'' || q == std::string::npos) return SourceLoc{mPath};
    const std::string prop = msg.substr(1, q - 1);
    std::string type = msg.substr(q + tail.size());
    if (!type.empty() && type.back() == '.') type.pop_back();
    auto it = kArrays.find(type);
    if (it == kArrays.end()) return SourceLoc{mPath};
    auto firstWithout = [&](const Json& arr, const std::string& ptr) -> std::string {
      if (!arr.is_array()) return {};
      for (size_t i = 0; i < arr.size(); ++i)
        if (arr[i].is_object() && !arr[i].contains(prop)) return ptr + "/" + std::to_string(i);
      return {};
    };
    std::string found;
    if (type == "Primitive") {
      const Json* meshes = json("/meshes");
      for (size_t m = 0; meshes && meshes->is_array() && m < meshes->size() && found.empty(); ++m) {
        const std::string mp = "/meshes/" + std::to_string(m) + "/primitives";
        if (const Json* prims = json(mp)) found = firstWithout(*prims, mp);
      }
    } else if (const Json* arr = json("/" + it->second)) {
      found = firstWithout(*arr, "/" + it->second);
    }
    return found.empty() ? SourceLoc{mPath} : at(found);
  }

  void checkExtensions() {
    for (size_t i = 0; i < mModel.extensionsRequired.size(); ++i) {
      const std::string& e = mModel.extensionsRequired[i];
      if (!kSupportedExtensions.count(e))
        fail("/extensionsRequired/" + std::to_string(i),
             "the file requires extension '" + e + "', which radray does not read; it reads " +
                 joinSorted({kSupportedExtensions.begin(), kSupportedExtensions.end()}),
             e);
    }
    for (size_t i = 0; i < mModel.extensionsUsed.size(); ++i) {
      const std::string& e = mModel.extensionsUsed[i];
      if (!kSupportedExtensions.count(e))
        warn("/extensionsUsed/" + std::to_string(i),
             "extension '" + e + "' is not read; its data is ignored");
    }
  }

  // --- nodes

  void readScene() {
    std::vector<int> roots;
    if (!mModel.scenes.empty()) {
      int s = mModel.defaultScene;
      if (s < 0) s = 0;
      if (static_cast<size_t>(s) >= mModel.scenes.size())
        fail("/scene", fmt::format("scene {} does not exist (the file has {})", s, mModel.scenes.size()));
      if (mModel.scenes.size() > 1)
        warn("/scenes", fmt::format("the file has {} scenes; reading scene {} ('{}')", mModel.scenes.size(),
                                    s, mModel.scenes[s].name));
      roots = mModel.scenes[s].nodes;
      mScenePtr = "/scenes/" + std::to_string(s) + "/nodes";
    } else {
      // No scene: every node that is nobody's child (the spec leaves the file to the
      // application; a viewer shows them).
      std::vector<bool> child(mModel.nodes.size(), false);
      for (const tg::Node& n : mModel.nodes)
        for (int c : n.children)
          if (c >= 0 && static_cast<size_t>(c) < child.size()) child[c] = true;
      for (size_t i = 0; i < child.size(); ++i)
        if (!child[i]) roots.push_back(static_cast<int>(i));
      mScenePtr = "/nodes";
      if (!roots.empty()) warn("", "the file has no scene; reading every root node");
    }
    mOnPath.assign(mModel.nodes.size(), false);
    for (size_t i = 0; i < roots.size(); ++i)
      readNode(roots[i], DMat4(1.0), mScenePtr + "/" + std::to_string(i));
    if (!mHaveCamera) frameScene();
    if (mDesc.shapes.empty()) warn("", "the scene has no triangle meshes");
  }

  /// No camera: look at the scene's bounding sphere from +z (glTF's front), along -z, with
  /// radray's default field of view spanning the smaller image extent, as a viewer does.
  void frameScene() {
    DVec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (const ShapeDesc& s : mDesc.shapes)
      for (const Vec3& p : s.mesh->positions) {
        const DVec3 w = transformPoint(s.toWorld, DVec3(p));
        lo = glm::min(lo, w);
        hi = glm::max(hi, w);
      }
    if (mDesc.shapes.empty() || !(hi.x >= lo.x)) {
      warn(
          "",
          "the file has no camera and no geometry; radray's default camera (at the origin, looking along +z) "
          "is used");
      return;
    }
    const DVec3 centre = 0.5 * (lo + hi);
    const double radius = std::max(0.5 * glm::length(hi - lo), 1e-6);
    CameraDesc& cam = mDesc.camera;
    cam.fovAxis = FovAxis::Smaller;
    const double dist = radius / std::sin(glm::radians(cam.fovDeg) / 2.0);
    cam.toWorld = glm::translate(DMat4(1.0), centre + DVec3(0.0, 0.0, dist)) *
                  glm::scale(DMat4(1.0), DVec3(-1.0, 1.0, -1.0));
    warn("", fmt::format(
                 "the file has no camera in its scene; a camera at ({:.4g}, {:.4g}, {:.4g}) looks along -z "
                 "at the scene's bounding sphere (centre ({:.4g}, {:.4g}, {:.4g}), radius {:.4g})",
                 centre.x, centre.y, centre.z + dist, centre.x, centre.y, centre.z, radius));
  }

  DMat4 localMatrix(const tg::Node& n, const std::string& ptr) {
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) fail(ptr + "/matrix", "a node's matrix must have 16 numbers");
      DMat4 m;
      for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m[c][r] = n.matrix[c * 4 + r];  // column-major, as glTF
      return m;
    }
    DMat4 m(1.0);
    if (!n.translation.empty()) {
      if (n.translation.size() != 3) fail(ptr + "/translation", "a node's translation must have 3 numbers");
      m = glm::translate(m, DVec3(n.translation[0], n.translation[1], n.translation[2]));
    }
    if (!n.rotation.empty()) {
      if (n.rotation.size() != 4)
        fail(ptr + "/rotation", "a node's rotation must be a quaternion of 4 numbers");
      glm::dquat q(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);  // glTF: x, y, z, w
      const double len = glm::length(q);
      if (!(len > 0.0) || !std::isfinite(len))
        fail(ptr + "/rotation", "a node's rotation quaternion must be non-zero");
      if (std::abs(len - 1.0) > 1e-3)
        warn(ptr + "/rotation", fmt::format("rotation quaternion of length {:.6g} normalised", len));
      m = m * glm::mat4_cast(q / len);
    }
    if (!n.scale.empty()) {
      if (n.scale.size() != 3) fail(ptr + "/scale", "a node's scale must have 3 numbers");
      m = glm::scale(m, DVec3(n.scale[0], n.scale[1], n.scale[2]));
    }
    return m;
  }

  void readNode(int index, const DMat4& parent, const std::string& refPtr) {
    if (index < 0 || static_cast<size_t>(index) >= mModel.nodes.size())
      fail(refPtr, fmt::format("node {} does not exist (the file has {} nodes)", index, mModel.nodes.size()));
    const std::string ptr = "/nodes/" + std::to_string(index);
    if (mOnPath[index])
      fail(refPtr, fmt::format("node {} is its own ancestor (a cycle in the node hierarchy)", index));
    if (++mNodeVisits > 1000000)
      fail(refPtr, "the node hierarchy expands to more than a million node instances");
    mOnPath[index] = true;
    const tg::Node& n = mModel.nodes[index];
    const DMat4 world = parent * localMatrix(n, ptr);
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r)
        if (!std::isfinite(world[c][r])) fail(ptr, "node transform is not finite");
    if (n.skin >= 0)
      warnOnce("skin", ptr + "/skin", "skins are not read: skinned meshes are placed by their node, unposed");
    if (n.mesh >= 0) readMesh(n, n.mesh, world, ptr);
    if (n.camera >= 0) readCamera(n.camera, world, ptr);
    if (const Json* l = json(ptr + "/extensions/KHR_lights_punctual/light")) {
      if (!l->is_number_integer())
        fail(ptr + "/extensions/KHR_lights_punctual/light", "the light index must be an integer");
      readLight(l->get<int>(), world, ptr + "/extensions/KHR_lights_punctual/light");
    }
    for (size_t i = 0; i < n.children.size(); ++i)
      readNode(n.children[i], world, ptr + "/children/" + std::to_string(i));
    mOnPath[index] = false;
  }

  // --- cameras

  void readCamera(int index, const DMat4& world, const std::string& nodePtr) {
    if (index < 0 || static_cast<size_t>(index) >= mModel.cameras.size())
      fail(nodePtr + "/camera",
           fmt::format("camera {} does not exist (the file has {})", index, mModel.cameras.size()));
    if (mHaveCamera) {
      warnOnce("cameras", nodePtr + "/camera", "more than one camera in the scene: the first one is used");
      return;
    }
    mHaveCamera = true;
    const tg::Camera& c = mModel.cameras[index];
    const std::string ptr = "/cameras/" + std::to_string(index);
    CameraDesc& cam = mDesc.camera;
    cam.loc = at(ptr);
    // glTF's camera looks along its -z with +x to the image's right; radray's along +z
    // with +x to the left: a half turn about y.
    cam.toWorld = world * glm::scale(DMat4(1.0), DVec3(-1.0, 1.0, -1.0));
    double aspect = 0.0;
    if (c.type == "perspective") {
      cam.type = CameraType::Perspective;
      cam.fovDeg = glm::degrees(c.perspective.yfov);
      cam.fovAxis = FovAxis::Y;
      cam.nearClip = c.perspective.znear;
      aspect = c.perspective.aspectRatio;
    } else if (c.type == "orthographic") {
      cam.type = CameraType::Orthographic;
      cam.orthoHeight = 2.0 * std::abs(c.orthographic.ymag);
      if (c.orthographic.ymag != 0.0) aspect = std::abs(c.orthographic.xmag / c.orthographic.ymag);
      cam.nearClip = std::max(0.0, c.orthographic.znear);
    } else {
      fail(ptr + "/type", unknownName("camera type", c.type, "types", {"orthographic", "perspective"}),
           c.type);
    }
    if (aspect > 0.0 && std::isfinite(aspect)) {
      // The film keeps radray's default height; its width follows the camera's aspect.
      mDesc.film.loc = cam.loc;
      mDesc.film.width = std::clamp(static_cast<int>(std::lround(mDesc.film.height * aspect)), 1, 16384);
    }
  }

  // --- lights

  void readLight(int index, const DMat4& world, const std::string& refPtr) {
    if (index < 0 || static_cast<size_t>(index) >= mModel.lights.size())
      fail(refPtr, fmt::format("light {} does not exist (the file has {})", index, mModel.lights.size()));
    const tg::Light& l = mModel.lights[index];
    const std::string ptr = "/extensions/KHR_lights_punctual/lights/" + std::to_string(index);
    LightDesc d;
    d.loc = at(ptr);
    Rgb color(1.0f);
    if (!l.color.empty()) {
      if (l.color.size() != 3) fail(ptr + "/color", "a light's color must have 3 numbers");
      color = Rgb(float(l.color[0]), float(l.color[1]), float(l.color[2]));
    }
    if (!(l.intensity >= 0.0) || !std::isfinite(l.intensity))
      fail(ptr + "/intensity", "a light's intensity must be finite and non-negative");
    if (!(color.x >= 0.0f && color.y >= 0.0f && color.z >= 0.0f) || !isFinite(color))
      fail(ptr + "/color", "a light's color must be finite and non-negative");
    // cd -> W/sr and lx -> W/m^2: divide by 683 lm/W (docs/gltf.md).
    const Rgb radiometric = color * float(l.intensity / kLumensPerWatt);
    d.position = transformPoint(world, DVec3(0.0));
    const DVec3 dir = transformDir(world, DVec3(0.0, 0.0, -1.0));
    const double len = glm::length(dir);
    if (l.type != "point" && !(len > 0.0)) fail(refPtr, "the light's node transform collapses its direction");
    if (len > 0.0) d.direction = dir / len;
    if (l.range > 0.0)
      warnOnce("range", ptr + "/range",
               "light 'range' is not modelled: lamps fall off as 1/r^2 at every distance");
    if (l.type == "point") {
      d.type = LightType::Point;
      d.intensity = radiometric;
    } else if (l.type == "spot") {
      d.type = LightType::Spot;
      d.intensity = radiometric;
      const double inner = l.spot.innerConeAngle, outer = l.spot.outerConeAngle;
      if (!(inner >= 0.0 && inner < outer && outer <= kPi / 2.0 + 1e-9))
        fail(ptr + "/spot",
             fmt::format("a spot needs 0 <= innerConeAngle < outerConeAngle <= pi/2, got {} and {}", inner,
                         outer));
      d.cutoffDeg = glm::degrees(outer);
      d.falloffDeg = glm::degrees(inner);
      d.falloffCurve = SpotFalloff::Smooth;
    } else if (l.type == "directional") {
      d.type = LightType::Directional;
      d.irradiance = radiometric;
    } else {
      fail(ptr + "/type", unknownName("light type", l.type, "types", {"directional", "point", "spot"}),
           l.type);
    }
    mDesc.lights.push_back(d);
  }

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
  View accessor(int index, const std::string& refPtr, std::initializer_list<int> types, const char* what) {
    if (index < 0 || static_cast<size_t>(index) >= mModel.accessors.size())
      fail(refPtr,
           fmt::format("accessor {} does not exist (the file has {})", index, mModel.accessors.size()));
    const tg::Accessor& a = mModel.accessors[index];
    const std::string ptr = "/accessors/" + std::to_string(index);
    if (std::find(types.begin(), types.end(), a.type) == types.end())
      fail(ptr + "/type", fmt::format("accessor {} has the wrong type for {}", index, what));
    if (a.sparse.isSparse) fail(ptr + "/sparse", "sparse accessors are not supported");
    if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= mModel.bufferViews.size())
      fail(ptr, fmt::format("accessor {} has no valid bufferView", index));
    const tg::BufferView& bv = mModel.bufferViews[a.bufferView];
    const std::string bvPtr = "/bufferViews/" + std::to_string(a.bufferView);
    if (bv.buffer < 0 || static_cast<size_t>(bv.buffer) >= mModel.buffers.size())
      fail(bvPtr, fmt::format("bufferView {} has no valid buffer", a.bufferView));
    const tg::Buffer& buf = mModel.buffers[bv.buffer];
    const int compSize = tg::GetComponentSizeInBytes(static_cast<uint32_t>(a.componentType));
    const int comps = tg::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    if (compSize <= 0 || comps <= 0)
      fail(ptr, fmt::format("accessor {} has an invalid componentType or type", index));
    const uint64_t elem = uint64_t(compSize) * uint64_t(comps);
    const uint64_t stride = bv.byteStride ? bv.byteStride : elem;
    if (stride < elem || stride > 252)
      fail(bvPtr + "/byteStride", "byteStride must be at least the accessor's element size and at most 252");
    if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)  // no wrap-around
      fail(bvPtr, fmt::format("bufferView {} (offset {}, length {}) runs past its buffer's {} bytes",
                              a.bufferView, bv.byteOffset, bv.byteLength, buf.data.size()));
    if (a.count > 0) {
      const bool tooMany = a.count > (uint64_t(1) << 32) || a.byteOffset > bv.byteLength;
      const uint64_t need = tooMany ? 0 : uint64_t(a.byteOffset) + stride * (uint64_t(a.count) - 1) + elem;
      if (tooMany || need > bv.byteLength)
        fail(ptr, fmt::format("accessor {} needs {} bytes, its bufferView has {}", index,
                              tooMany ? std::string("more") : std::to_string(need), bv.byteLength));
    }
    View v;
    v.data = buf.data.data() + bv.byteOffset + a.byteOffset;
    v.count = a.count;
    v.stride = stride;
    v.components = comps;
    v.componentType = a.componentType;
    v.normalized = a.normalized;
    return v;
  }

  /// Component `c` of element `i` as a double (normalised integers mapped to [0, 1] / [-1, 1]).
  static double component(const View& v, size_t i, int c) {
    const unsigned char* p = v.data + i * v.stride;
    switch (v.componentType) {
      case TINYGLTF_COMPONENT_TYPE_FLOAT: {
        float f;
        std::memcpy(&f, p + 4 * c, 4);
        return f;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: {
        const double x = p[c];
        return v.normalized ? x / 255.0 : x;
      }
      case TINYGLTF_COMPONENT_TYPE_BYTE: {
        const double x = static_cast<int8_t>(p[c]);
        return v.normalized ? std::max(x / 127.0, -1.0) : x;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
        uint16_t x;
        std::memcpy(&x, p + 2 * c, 2);
        return v.normalized ? x / 65535.0 : x;
      }
      case TINYGLTF_COMPONENT_TYPE_SHORT: {
        int16_t x;
        std::memcpy(&x, p + 2 * c, 2);
        return v.normalized ? std::max(x / 32767.0, -1.0) : x;
      }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
        uint32_t x;
        std::memcpy(&x, p + 4 * c, 4);
        return x;
      }
      default:
        return 0.0;
    }
  }

  std::shared_ptr<const TriMesh> primitiveMesh(int meshIndex, size_t primIndex, const std::string& ptr) {
    const auto key = std::make_pair(meshIndex, primIndex);
    auto it = mMeshCache.find(key);
    if (it != mMeshCache.end()) return it->second;
    const tg::Primitive& prim = mModel.meshes[meshIndex].primitives[primIndex];
    auto mesh = std::make_shared<TriMesh>();
    auto pos = prim.attributes.find("POSITION");
    if (pos == prim.attributes.end())
      fail(ptr + "/attributes", "a triangle primitive needs a POSITION attribute");
    const View p = accessor(pos->second, ptr + "/attributes/POSITION", {TINYGLTF_TYPE_VEC3}, "POSITION");
    if (p.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      fail(ptr + "/attributes/POSITION", "POSITION must be float (KHR_mesh_quantization is not read)");
    mesh->positions.resize(p.count);
    for (size_t i = 0; i < p.count; ++i) {
      for (int c = 0; c < 3; ++c) mesh->positions[i][c] = float(component(p, i, c));
      if (!isFinite(mesh->positions[i]))
        fail(ptr + "/attributes/POSITION",
             fmt::format("vertex {} of accessor {} is not finite", i, pos->second));
    }
    if (auto nrm = prim.attributes.find("NORMAL"); nrm != prim.attributes.end()) {
      const View n = accessor(nrm->second, ptr + "/attributes/NORMAL", {TINYGLTF_TYPE_VEC3}, "NORMAL");
      if (n.count != p.count) fail(ptr + "/attributes/NORMAL", "NORMAL and POSITION have different counts");
      mesh->normals.resize(n.count);
      for (size_t i = 0; i < n.count; ++i) {
        Vec3 v(float(component(n, i, 0)), float(component(n, i, 1)), float(component(n, i, 2)));
        const float l = glm::length(v);
        mesh->normals[i] = l > 0.0f && std::isfinite(l) ? v / l : Vec3(0.0f);
      }
    }
    if (auto uv = prim.attributes.find("TEXCOORD_0"); uv != prim.attributes.end()) {
      const View t = accessor(uv->second, ptr + "/attributes/TEXCOORD_0", {TINYGLTF_TYPE_VEC2}, "TEXCOORD_0");
      if (t.count != p.count)
        fail(ptr + "/attributes/TEXCOORD_0", "TEXCOORD_0 and POSITION have different counts");
      mesh->uvs.resize(t.count);
      for (size_t i = 0; i < t.count; ++i) {
        mesh->uvs[i] = Vec2(float(component(t, i, 0)), float(component(t, i, 1)));
        if (!std::isfinite(mesh->uvs[i].x) || !std::isfinite(mesh->uvs[i].y))
          fail(ptr + "/attributes/TEXCOORD_0", fmt::format("texture coordinate {} is not finite", i));
      }
    }
    std::vector<uint32_t> idx;
    if (prim.indices >= 0) {
      const View v = accessor(prim.indices, ptr + "/indices", {TINYGLTF_TYPE_SCALAR}, "indices");
      if (v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
          v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
          v.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
        fail(ptr + "/indices", "indices must be unsigned bytes, shorts or ints");
      idx.resize(v.count);
      for (size_t i = 0; i < v.count; ++i) {
        const double x = component(View{v.data, v.count, v.stride, 1, v.componentType, false}, i, 0);
        if (x >= double(p.count))
          fail(ptr + "/indices",
               fmt::format("index {} at position {} is out of range ({} vertices)", x, i, p.count));
        idx[i] = static_cast<uint32_t>(x);
      }
    } else {
      idx.resize(p.count);
      for (size_t i = 0; i < p.count; ++i) idx[i] = static_cast<uint32_t>(i);
    }
    const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
    if (mode == TINYGLTF_MODE_TRIANGLES) {
      if (idx.size() % 3 != 0)
        warn(ptr, fmt::format("{} indices are not a multiple of 3: the last {} are ignored", idx.size(),
                              idx.size() % 3));
      for (size_t i = 0; i + 2 < idx.size(); i += 3)
        mesh->indices.emplace_back(idx[i], idx[i + 1], idx[i + 2]);
    } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
      for (size_t i = 0; i + 2 < idx.size(); ++i)
        mesh->indices.push_back(i % 2 == 0 ? UVec3(idx[i], idx[i + 1], idx[i + 2])
                                           : UVec3(idx[i + 1], idx[i], idx[i + 2]));
    } else {  // TRIANGLE_FAN
      for (size_t i = 1; i + 1 < idx.size(); ++i) mesh->indices.emplace_back(idx[0], idx[i], idx[i + 1]);
    }
    mMeshCache[key] = mesh;
    return mesh;
  }

  void readMesh(const tg::Node& node, int meshIndex, const DMat4& world, const std::string& nodePtr) {
    if (static_cast<size_t>(meshIndex) >= mModel.meshes.size())
      fail(nodePtr + "/mesh",
           fmt::format("mesh {} does not exist (the file has {})", meshIndex, mModel.meshes.size()));
    const tg::Mesh& m = mModel.meshes[meshIndex];
    for (size_t j = 0; j < m.primitives.size(); ++j) {
      const tg::Primitive& prim = m.primitives[j];
      const std::string ptr = fmt::format("/meshes/{}/primitives/{}", meshIndex, j);
      const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        static const char* kModes[] = {"points", "lines", "line loop", "line strip"};
        warn(ptr + "/mode", fmt::format("primitive mode {} ({}) is not a surface: skipped", mode,
                                        mode >= 0 && mode < 4 ? kModes[mode] : "unknown"));
        continue;
      }
      if (!prim.targets.empty())
        warnOnce("morph", ptr + "/targets", "morph targets are not read: meshes keep their base shape");
      ShapeDesc s;
      s.loc = at(ptr);
      s.id = (node.name.empty() ? nodePtr.substr(1) : node.name) +
             (m.primitives.size() > 1 ? "/" + std::to_string(j) : std::string());
      s.toWorld = world;
      s.mesh = primitiveMesh(meshIndex, j, ptr);
      if (s.mesh->indices.empty()) {
        warn(ptr, "primitive has no triangles: skipped");
        continue;
      }
      const int mat = material(prim.material, ptr + "/material");
      s.material = mat;
      const Emission& e = mEmission[mat];
      if (e.radiance) {
        s.emission = e.radiance;
        s.emissionMap = e.map;
        s.emitTwoSided = e.twoSided;
        if (e.map.present() && !s.mesh->hasUvs()) {
          warn(ptr,
               "emissiveTexture needs TEXCOORD_0, which the primitive lacks: the emissive factor is used");
          s.emissionMap = TextureDesc{};
        }
      }
      if (mDesc.materials[mat].hasMaps() && !s.mesh->hasUvs()) {
        warn(ptr, "the material's textures need TEXCOORD_0, which the primitive lacks: they are dropped");
        const int plain = plainCopy(mat);
        s.material = plain;
      }
      mDesc.shapes.push_back(std::move(s));
    }
  }

  // --- materials

  struct Emission {
    std::optional<Rgb> radiance;
    TextureDesc map;
    bool twoSided = false;
  };

  int plainCopy(int mat) {
    auto it = mPlain.find(mat);
    if (it != mPlain.end()) return it->second;
    MaterialDesc m = mDesc.materials[mat];
    m.name += " (without textures)";
    m.kdMap = m.ksMap = m.nsMap = m.roughnessMap = m.bumpMap = TextureDesc{};
    const int i = static_cast<int>(mDesc.materials.size());
    mDesc.materials.push_back(std::move(m));
    mEmission.push_back(mEmission[mat]);
    mPlain[mat] = i;
    return i;
  }

  /// radray's material for glTF material `index` (-1: the spec's default material).
  int material(int index, const std::string& refPtr) {
    if (index >= 0 && static_cast<size_t>(index) >= mModel.materials.size())
      fail(refPtr,
           fmt::format("material {} does not exist (the file has {})", index, mModel.materials.size()));
    if (index < 0) {
      if (mDefaultMaterial < 0) {
        tg::Material def;  // glTF's default: base colour 1, metallic 1, roughness 1
        def.name = "<glTF default>";
        mDefaultMaterial = mapMaterial(def, "");
      }
      return mDefaultMaterial;
    }
    if (mMaterials[index] < 0)
      mMaterials[index] = mapMaterial(mModel.materials[index], "/materials/" + std::to_string(index));
    return mMaterials[index];
  }

  /// The metallic-roughness model onto radray's (docs/gltf.md "Materials"):
  ///   kd = base (1 - metallic) (1 - f0_dielectric); a Torrance-Sparrow (Smith G, GGX) lobe with ks = 1,
  ///   alpha = roughness^2 and Schlick Fresnel f0 = mix(f0_dielectric, base, metallic),
  ///   f0_dielectric = ((ior - 1) / (ior + 1))^2 * specularColor * specular (0.04 by
  ///   default); roughness below 0.03 (alpha < 1e-3) becomes a mirror k_r = 1 with the same
  ///   Fresnel. Approximated: the diffuse base is dimmed by (1 - f0), not by (1 - F(theta)).
  int mapMaterial(const tg::Material& g, const std::string& ptr) {
    MaterialDesc m;
    m.name = g.name.empty() ? (ptr.empty() ? "<glTF default>" : ptr.substr(1)) : g.name;
    m.loc = at(ptr);
    const auto& pbr = g.pbrMetallicRoughness;
    const std::string pbrPtr = ptr + "/pbrMetallicRoughness";
    if (pbr.baseColorFactor.size() != 4)
      fail(pbrPtr + "/baseColorFactor", "baseColorFactor must have 4 numbers");
    const Rgb base(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]),
                   float(pbr.baseColorFactor[2]));
    const double metallicFactor = pbr.metallicFactor, roughnessFactor = pbr.roughnessFactor;
    auto unit = [&](double x, const std::string& p, const char* name) {
      if (!(x >= 0.0 && x <= 1.0)) fail(p, fmt::format("{} must be in [0, 1], got {}", name, x));
    };
    for (int c = 0; c < 3; ++c) unit(base[c], pbrPtr + "/baseColorFactor", "baseColorFactor");
    unit(metallicFactor, pbrPtr + "/metallicFactor", "metallicFactor");
    unit(roughnessFactor, pbrPtr + "/roughnessFactor", "roughnessFactor");
    float metallic = float(metallicFactor);
    float roughness = float(roughnessFactor);

    // KHR_materials_ior and KHR_materials_specular: the dielectric's f0.
    const std::string ext = ptr + "/extensions";
    const double ior = number(ext + "/KHR_materials_ior/ior", 1.5);
    if (!(ior == 0.0 || ior >= 1.0))
      fail(ext + "/KHR_materials_ior/ior", fmt::format("ior must be 0 or >= 1, got {}", ior));
    const double f0Ior = ior == 0.0 ? 1.0 : ((ior - 1.0) / (ior + 1.0)) * ((ior - 1.0) / (ior + 1.0));
    const double specular = number(ext + "/KHR_materials_specular/specularFactor", 1.0);
    const std::vector<double> specColor =
        numbers(ext + "/KHR_materials_specular/specularColorFactor", 3, {1, 1, 1});
    unit(specular, ext + "/KHR_materials_specular/specularFactor", "specularFactor");
    if (json(ext + "/KHR_materials_specular/specularTexture") ||
        json(ext + "/KHR_materials_specular/specularColorTexture"))
      warn(ext + "/KHR_materials_specular",
           "KHR_materials_specular textures are not read; the factors are used");
    Rgb f0Dielectric;
    for (int c = 0; c < 3; ++c)
      f0Dielectric[c] = float(std::min(f0Ior * std::max(specColor[c], 0.0), 1.0) * specular);

    TextureDesc baseMap;
    if (pbr.baseColorTexture.index >= 0)
      baseMap = texture(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord,
                        pbrPtr + "/baseColorTexture", true);
    if (pbr.metallicRoughnessTexture.index >= 0) {
      // roughness in G, metallic in B (linear): a baked alpha = (G roughnessFactor)^2 map,
      // and the B channel's mean for the metallic blend.
      const std::string tp = pbrPtr + "/metallicRoughnessTexture";
      const TextureDesc mr =
          texture(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord, tp, false);
      MetalRough baked = bakeMetallicRoughness(mr, tp);
      if (!baked.roughness.path.empty()) {
        m.roughnessMap = baked.roughness;
        m.roughnessMap.scale = Rgb(roughness * roughness);
        roughness = float(std::sqrt(baked.meanAlpha) * roughness);  // the constant stands for the map's mean
      }
      metallic = float(metallic * baked.meanMetallic);
      warnOnce(
          "metallicMap", tp,
          fmt::format("metallicRoughnessTexture: roughness is mapped per texel; metallic is approximated by "
                      "the texture's mean ({:.3g}) times metallicFactor",
                      baked.meanMetallic));
    }

    // The dielectric's diffuse is dimmed by (1 - F) in glTF's BRDF; radray's Lambert
    // base is not, so it takes (1 - f0), the dimming at normal incidence.
    m.kd = base * (1.0f - metallic) * (Rgb(1.0f) - f0Dielectric);
    m.f0 = glm::mix(f0Dielectric, base, metallic);
    m.fresnel = FresnelModel::Schlick;
    m.twoSided = g.doubleSided;
    if (baseMap.present()) {
      m.kdMap = baseMap;
      m.kdMap.scale = m.kd;
      if (metallic > 0.0f)
        warnOnce(
            "metalBaseMap", pbrPtr + "/baseColorTexture",
            "baseColorTexture on a metallic material: the texture tints the diffuse part only; the metal's "
            "Fresnel colour f0 takes baseColorFactor");
    }
    if (maxComponent(m.f0) > 0.0f) {
      const float alpha = roughness * roughness;
      if (alpha < 1e-3f && !m.roughnessMap.present()) {
        m.kr = Rgb(1.0f);  // a mirror, weighted by the Schlick Fresnel
      } else {
        m.ks = Rgb(1.0f);
        m.model = SpecularModel::TorranceSparrow;
        m.distribution = MicrofacetDistribution::GGX;
        m.roughness = std::clamp(alpha, 1e-3f, 1.0f);
      }
      warnOnce(
          "approx", ptr,
          "metallic-roughness materials are approximated: a Lambertian base (1 - metallic) base colour plus "
          "a "
          "GGX Torrance-Sparrow lobe with Schlick Fresnel; the base is dimmed by (1 - f0), not by (1 - F) "
          "at each angle (docs/gltf.md)");
    } else {
      m.fresnel = FresnelModel::None;
    }

    // KHR_materials_transmission: radray's glass of index ior, its transmission tinted by
    // the base colour. Thin-walled (a pane: straight through) unless KHR_materials_volume
    // gives it a thickness, then a smooth refracting dielectric (the spec's two cases).
    const std::string tx = ext + "/KHR_materials_transmission";
    const double transmission = number(tx + "/transmissionFactor", 0.0);
    unit(transmission, tx + "/transmissionFactor", "transmissionFactor");
    if (transmission > 0.0) {
      const bool volume = number(ext + "/KHR_materials_volume/thicknessFactor", 0.0) > 0.0;
      m.glass = volume ? GlassType::Dielectric : GlassType::Thin;
      m.ior = ior == 0.0 ? 1.5f : float(ior);
      m.glassTransmit = base;
      m.kd = m.ks = m.kr = Rgb(0.0f);
      m.kdMap = m.roughnessMap = TextureDesc{};
      m.model = SpecularModel::BlinnPhong;
      m.fresnel = FresnelModel::None;
      m.twoSided = true;
      std::string approx;
      if (transmission < 1.0) approx += fmt::format("; transmissionFactor {} is read as 1", transmission);
      if (roughness * roughness >= 1e-3f) approx += fmt::format("; roughness {} is read as 0 (smooth)", roughness);
      if (metallic > 0.0f) approx += fmt::format("; metallic {} is ignored", metallic);
      if (json(tx + "/transmissionTexture")) approx += "; transmissionTexture is not read";
      if (json(ext + "/KHR_materials_volume/attenuationDistance")) approx += "; the volume's attenuation is not modelled";
      warn(tx, fmt::format("transmission is read as {} of ior {}{}",
                           volume ? "a smooth dielectric (KHR_materials_volume)" : "a thin glass pane (thin-walled)",
                           m.ior, approx));
    }

    if (g.normalTexture.index >= 0)
      warnOnce("normalMap", ptr + "/normalTexture",
               "normalTexture is not modelled (radray's bump maps take heights, not normals): ignored");
    if (g.occlusionTexture.index >= 0)
      warnOnce("occlusion", ptr + "/occlusionTexture",
               "occlusionTexture is ignored: radray computes the occlusion it shows");
    if (g.alphaMode != "OPAQUE")
      warnOnce("alpha", ptr + "/alphaMode",
               "alphaMode '" + g.alphaMode + "' is not modelled: surfaces are opaque");

    // Emission: radiance = emissiveFactor * emissiveStrength (Blender's convention: its
    // emission strength is this radiance, W/(m^2 sr)), on both sides when doubleSided.
    Emission e;
    std::vector<double> ef = g.emissiveFactor;
    if (ef.empty()) ef = {0.0, 0.0, 0.0};  // the default (tinygltf leaves it empty on a default Material)
    if (ef.size() != 3) fail(ptr + "/emissiveFactor", "emissiveFactor must have 3 numbers");
    const double strength = number(ext + "/KHR_materials_emissive_strength/emissiveStrength", 1.0);
    if (!(strength >= 0.0))
      fail(ext + "/KHR_materials_emissive_strength/emissiveStrength", "emissiveStrength must be >= 0");
    Rgb emissive(float(ef[0] * strength), float(ef[1] * strength), float(ef[2] * strength));
    for (int c = 0; c < 3; ++c)
      if (!(ef[c] >= 0.0 && ef[c] <= 1.0))
        fail(ptr + "/emissiveFactor", fmt::format("emissiveFactor must be in [0, 1], got {}", ef[c]));
    if (g.emissiveTexture.index >= 0 && maxComponent(emissive) > 0.0f) {
      e.map = texture(g.emissiveTexture.index, g.emissiveTexture.texCoord, ptr + "/emissiveTexture", true);
      e.map.scale = emissive;
    }
    if (maxComponent(emissive) > 0.0f) e.radiance = emissive;
    e.twoSided = g.doubleSided;

    const int i = static_cast<int>(mDesc.materials.size());
    mDesc.materials.push_back(std::move(m));
    mEmission.push_back(e);
    return i;
  }

  /// A glTF texture reference as a TextureDesc (colour = sRGB-encoded per the spec).
  TextureDesc texture(int index, int texCoord, const std::string& ptr, bool color) {
    if (index < 0 || static_cast<size_t>(index) >= mModel.textures.size())
      fail(ptr + "/index",
           fmt::format("texture {} does not exist (the file has {})", index, mModel.textures.size()));
    const tg::Texture& t = mModel.textures[index];
    const std::string tptr = "/textures/" + std::to_string(index);
    if (t.source < 0 || static_cast<size_t>(t.source) >= mModel.images.size())
      fail(tptr, fmt::format("texture {} has no image radray can read (webp and basisu sources are not read)",
                             index));
    TextureDesc d;
    d.loc = at(ptr);
    d.path = imagePath(t.source);
    d.encoding = color ? TextureEncoding::Srgb : TextureEncoding::Linear;
    d.vDown = true;  // glTF's (0, 0) is the image's top-left corner
    int coord = texCoord;
    if (t.sampler >= 0 && static_cast<size_t>(t.sampler) < mModel.samplers.size()) {
      const tg::Sampler& s = mModel.samplers[t.sampler];
      if (s.wrapS == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) d.wrap = TextureWrap::Clamp;
      if (s.wrapS != s.wrapT)
        warnOnce("wrapST", "/samplers/" + std::to_string(t.sampler),
                 "different wrapS and wrapT: wrapS is used in both directions");
      if (s.wrapS == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT ||
          s.wrapT == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT)
        warnOnce("mirrored", "/samplers/" + std::to_string(t.sampler),
                 "MIRRORED_REPEAT is approximated by REPEAT");
    }
    const std::string xf = ptr + "/extensions/KHR_texture_transform";
    if (json(xf)) {
      const std::vector<double> offset = numbers(xf + "/offset", 2, {0, 0});
      const std::vector<double> scale = numbers(xf + "/scale", 2, {1, 1});
      const double rotation = number(xf + "/rotation", 0.0);
      d.uvScale = Vec2(float(scale[0]), float(scale[1]));
      d.uvOffset = Vec2(float(offset[0]), float(offset[1]));
      d.uvRotation = float(rotation);
      if (const Json* tc = json(xf + "/texCoord"); tc && tc->is_number_integer()) coord = tc->get<int>();
    }
    if (coord != 0)
      warnOnce("texCoord", ptr, "only TEXCOORD_0 is read: texCoord " + std::to_string(coord) + " uses set 0");
    return d;
  }

  /// The file OIIO reads for image `index`: the external file, or the embedded bytes written
  /// once to a cache file named by their hash.
  std::string imagePath(int index) {
    const tg::Image& img = mModel.images[index];
    const std::string ptr = "/images/" + std::to_string(index);
    auto it = mImageBytes.find(index);
    if (it == mImageBytes.end()) {
      if (img.uri.empty()) fail(ptr, "image has neither a uri nor embedded data");
      return (fs::path(mPath).parent_path() / percentDecode(img.uri)).string();
    }
    auto cached = mImagePaths.find(index);
    if (cached != mImagePaths.end()) return cached->second;
    const std::vector<unsigned char>& bytes = it->second;
    const std::string ext = imageExtension(img.mimeType, bytes);
    if (ext.empty()) fail(ptr, "embedded image is neither PNG nor JPEG (glTF's two image types)");
    const fs::path dir = fs::temp_directory_path() / "radray-gltf-images";
    const fs::path file = dir / fmt::format("{:016x}{}", fnv1a(bytes), ext);
    std::error_code ec;
    if (!fs::exists(file, ec) || fs::file_size(file, ec) != bytes.size()) {
      fs::create_directories(dir, ec);
      // Written under a temporary name and renamed: a reader never sees half a file.
      AtomicFile tmp(file);
      {
        std::ofstream out(tmp.path(), std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        if (!out) throw SceneError(at(ptr), "cannot write the embedded image to its cache file " + file.string());
      }
      if (!tmp.commit(ec))
        throw SceneError(at(ptr), "cannot write the embedded image to its cache file " + file.string());
    }
    mImagePaths[index] = file.string();
    return file.string();
  }

  struct MetalRough {
    TextureDesc roughness;  ///< the baked alpha = G^2 map (single channel, float)
    double meanAlpha = 1.0;
    double meanMetallic = 1.0;
  };

  /// Reads the metallicRoughnessTexture (G roughness, B metallic) and writes alpha = G^2 as
  /// a one-channel float image next to the embedded-image cache.
  MetalRough bakeMetallicRoughness(const TextureDesc& src, const std::string& ptr) {
    MetalRough out;
    const std::string key = src.path;
    auto it = mBaked.find(key);
    if (it != mBaked.end()) return it->second;
    int w = 0, h = 0;
    std::vector<float> g, b;
    if (!readChannels(src.path, w, h, g, b)) {
      warn(ptr, "cannot read metallicRoughnessTexture '" + src.path + "': the factors are used");
      out.meanMetallic = 1.0;
      mBaked[key] = out;
      return out;
    }
    std::vector<float> alpha(g.size());
    double sa = 0.0, sm = 0.0;
    for (size_t i = 0; i < g.size(); ++i) {
      alpha[i] = g[i] * g[i];
      sa += alpha[i];
      sm += b[i];
    }
    out.meanAlpha = g.empty() ? 1.0 : sa / double(g.size());
    out.meanMetallic = g.empty() ? 1.0 : sm / double(g.size());
    const fs::path dir = fs::temp_directory_path() / "radray-gltf-images";
    std::vector<unsigned char> hashBytes(
        reinterpret_cast<const unsigned char*>(alpha.data()),
        reinterpret_cast<const unsigned char*>(alpha.data()) + alpha.size() * 4);
    const fs::path file = dir / fmt::format("{:016x}-{}x{}-alpha.exr", fnv1a(hashBytes), w, h);
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (!fs::exists(file, ec) && !writeFloatExr(file.string(), w, h, alpha)) {
      warn(ptr, "cannot write the roughness map's cache file: the factors are used");
      mBaked[key] = out;
      return out;
    }
    out.roughness = src;
    out.roughness.path = file.string();
    out.roughness.encoding = TextureEncoding::Linear;
    mBaked[key] = out;
    return out;
  }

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

}  // namespace

SceneDesc loadGltfScene(const std::string& path) { return GltfReader(path).read(); }

}  // namespace radray
