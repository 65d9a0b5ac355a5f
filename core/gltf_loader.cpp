// glTF 2.0 loader (docs/gltf.md): tinygltf reads the file (JSON, .glb container, buffers,
// data URIs); this file maps its model onto SceneDesc. nlohmann-json parses the JSON text
// a second time, for the location of syntax errors and to read the KHR extensions'
// parameters, and a structural scan of the same text gives every JSON value's
// line:column, so a bad value is reported at its place in the file.
//
// The reader's members are split by job: see core/gltf_reader.h.
#include "core/gltf_reader.h"

namespace radray {

namespace gltf {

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

void JsonPositions::index(std::string_view s) {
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

std::pair<int, int> JsonPositions::find(std::string pointer) const {
  while (true) {
    auto it = mPos.find(pointer);
    if (it != mPos.end()) return it->second;
    if (pointer.empty()) return {0, 0};
    pointer.resize(pointer.rfind('/'));
  }
}

std::string JsonPositions::escape(const std::string& key) {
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

std::string firstLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  const size_t nl = s.find('\n');
  if (nl != std::string::npos) s = s.substr(0, nl) + " (and more)";
  return s;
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

SceneDesc GltfReader::read() {
  readFile();
  parseJson();
  loadModel();
  checkExtensions();
  mMaterials.assign(mModel.materials.size(), -1);
  readScene();
  validateScene(mDesc, mDesc.warnings);
  return std::move(mDesc);
}

bool GltfReader::keepImageBytes(tg::Image* image, const int index, std::string* err, std::string*, int, int,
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

SourceLoc GltfReader::at(const std::string& pointer) const {
  const auto [line, col] = mPositions.find(pointer);
  return SourceLoc{mPath, line, col};
}

void GltfReader::fail(const std::string& pointer, const std::string& message, std::string text) const {
  throw SceneError(at(pointer), message, std::move(text));
}

void GltfReader::warn(const std::string& pointer, const std::string& message) {
  mDesc.warnings.push_back({at(pointer), message});
}

void GltfReader::warnOnce(const std::string& key, const std::string& pointer, const std::string& message) {
  if (mWarned.insert(key).second) warn(pointer, message);
}

const Json* GltfReader::json(const std::string& pointer) const {
  const Json::json_pointer p(pointer);
  return mDoc.contains(p) ? &mDoc.at(p) : nullptr;
}

double GltfReader::number(const std::string& pointer, double def) const {
  const Json* v = json(pointer);
  if (!v) return def;
  if (!v->is_number()) fail(pointer, "'" + pointer + "' must be a number");
  const double x = v->get<double>();
  if (!std::isfinite(x)) fail(pointer, "'" + pointer + "' must be finite");
  return x;
}

std::vector<double> GltfReader::numbers(const std::string& pointer, size_t n, std::vector<double> def) const {
  const Json* v = json(pointer);
  if (!v) return def;
  if (!v->is_array() || v->size() != n)
    fail(pointer, fmt::format("'{}' must be an array of {} numbers", pointer, n));
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) out.push_back(number(pointer + "/" + std::to_string(i), 0.0));
  return out;
}

void GltfReader::readFile() {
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

void GltfReader::parseJson() {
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
    throw SceneError(SourceLoc{mPath, 1, 1}, fmt::format("JSON nested deeper than {} levels", kMaxJsonDepth));
  const Json* version = json("/asset/version");
  if (!version)
    fail("/asset", "missing asset.version (a glTF 2.0 file has \"asset\": {\"version\": \"2.0\"})");
  if (!version->is_string() || version->get<std::string>().rfind("2.", 0) != 0)
    fail("/asset/version", "unsupported glTF version " + version->dump() + "; radray reads glTF 2.x");
}

void GltfReader::loadModel() {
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

SourceLoc GltfReader::locateMissing(const std::string& msg) const {
  static const std::map<std::string, std::string> kArrays = {
      {"Accessor", "accessors"}, {"BufferView", "bufferViews"}, {"Buffer", "buffers"}, {"Camera", "cameras"},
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

void GltfReader::checkExtensions() {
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
      warn("/extensionsUsed/" + std::to_string(i), "extension '" + e + "' is not read; its data is ignored");
  }
}

void GltfReader::readScene() {
  std::vector<int> roots;
  if (!mModel.scenes.empty()) {
    int s = mModel.defaultScene;
    if (s < 0) s = 0;
    if (static_cast<size_t>(s) >= mModel.scenes.size())
      fail("/scene", fmt::format("scene {} does not exist (the file has {})", s, mModel.scenes.size()));
    if (mModel.scenes.size() > 1)
      warn("/scenes", fmt::format("the file has {} scenes; reading scene {} ('{}')", mModel.scenes.size(), s,
                                  mModel.scenes[s].name));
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

void GltfReader::frameScene() {
  DVec3 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (const ShapeDesc& s : mDesc.shapes)
    for (const Vec3& p : s.mesh->positions) {
      const DVec3 w = transformPoint(s.toWorld, DVec3(p));
      lo = glm::min(lo, w);
      hi = glm::max(hi, w);
    }
  if (mDesc.shapes.empty() || !(hi.x >= lo.x)) {
    warn("",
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
  warn("",
       fmt::format("the file has no camera in its scene; a camera at ({:.4g}, {:.4g}, {:.4g}) looks along -z "
                   "at the scene's bounding sphere (centre ({:.4g}, {:.4g}, {:.4g}), radius {:.4g})",
                   centre.x, centre.y, centre.z + dist, centre.x, centre.y, centre.z, radius));
}

DMat4 GltfReader::localMatrix(const tg::Node& n, const std::string& ptr) {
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

void GltfReader::readNode(int index, const DMat4& parent, const std::string& refPtr) {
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

void GltfReader::readCamera(int index, const DMat4& world, const std::string& nodePtr) {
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
    fail(ptr + "/type", unknownName("camera type", c.type, "types", {"orthographic", "perspective"}), c.type);
  }
  if (aspect > 0.0 && std::isfinite(aspect)) {
    // The film keeps radray's default height; its width follows the camera's aspect.
    mDesc.film.loc = cam.loc;
    mDesc.film.width = std::clamp(static_cast<int>(std::lround(mDesc.film.height * aspect)), 1, 16384);
  }
}

void GltfReader::readLight(int index, const DMat4& world, const std::string& refPtr) {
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
    fail(ptr + "/type", unknownName("light type", l.type, "types", {"directional", "point", "spot"}), l.type);
  }
  mDesc.lights.push_back(d);
}

}  // namespace gltf

SceneDesc loadGltfScene(const std::string& path) { return gltf::GltfReader(path).read(); }

}  // namespace radray
