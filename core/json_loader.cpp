// radray's JSON scene format (docs/scene-format.md): loadJsonScene, loadScene (dispatch by
// extension), SceneDesc::findMaterial and validateScene. Every error carries the
// file:line:column of the key or value at fault.
#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/gltf_loader.h"
#include "core/scene_desc.h"

namespace radray {

namespace {

using Json = nlohmann::ordered_json;

constexpr double kPiD = 3.14159265358979323846;
constexpr int kMaxDepth = 256;  // nesting limit of the position index (and of any sane scene)
constexpr int kMaxImageSide = 1 << 16;

std::string join(std::vector<std::string> items, bool sort = true) {
  if (sort) std::sort(items.begin(), items.end());
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

// ----------------------------------------------------------------------------------------
// Positions. nlohmann keeps no source positions, so a second, minimal pass over the
// already validated text records where each value and key starts, in document order.

/// Byte offset -> 1-based line and column (the column counts bytes).
class LineIndex {
 public:
  explicit LineIndex(const std::string& text) {
    mStarts.push_back(0);
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '\n') mStarts.push_back(i + 1);
    }
  }
  SourceLoc locate(const std::string& file, size_t offset) const {
    const auto it = std::upper_bound(mStarts.begin(), mStarts.end(), offset);
    const auto line = static_cast<size_t>(it - mStarts.begin());
    return SourceLoc{file, static_cast<int>(line), static_cast<int>(offset - mStarts[line - 1] + 1)};
  }

 private:
  std::vector<size_t> mStarts;
};

/// Walks JSON text (with // and /* */ comments) that nlohmann accepted, recording the
/// start offset of every value and every object key in document order. Finds what
/// nlohmann does not report: duplicate keys, and where a number overflowed.
class PositionWalker {
 public:
  PositionWalker(const std::string& text, const std::string& file, const LineIndex& lines)
      : mText(text), mFile(file), mLines(lines) {}

  /// Walks the whole text. Throws SceneError on a duplicate key (and, with
  /// `findOverflow`, at the first number that does not fit a double).
  void walk(bool findOverflow) {
    mFindOverflow = findOverflow;
    if (mText.compare(0, 3, "\xEF\xBB\xBF") == 0) mPos = 3;  // UTF-8 byte order mark
    walkValue(0);
  }
  const std::vector<size_t>& offsets() const { return mOffsets; }

 private:
  [[noreturn]] void fail(size_t at, const std::string& message) const {
    throw SceneError(mLines.locate(mFile, at), message);
  }
  char peek() const { return mPos < mText.size() ? mText[mPos] : '\0'; }
  void expect(char c) {
    skipSpace();
    if (peek() != c) fail(mPos, std::string("invalid JSON: expected '") + c + "'");
    ++mPos;
  }
  void skipSpace() {
    while (mPos < mText.size()) {
      const char c = mText[mPos];
      if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
        ++mPos;
      } else if (c == '/' && mPos + 1 < mText.size() && mText[mPos + 1] == '/') {
        while (mPos < mText.size() && mText[mPos] != '\n') ++mPos;
      } else if (c == '/' && mPos + 1 < mText.size() && mText[mPos + 1] == '*') {
        const size_t end = mText.find("*/", mPos + 2);
        mPos = end == std::string::npos ? mText.size() : end + 2;
      } else {
        break;
      }
    }
  }
  static void appendUtf8(std::string& out, uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  uint32_t hex4() {
    uint32_t v = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = peek();
      ++mPos;
      v <<= 4;
      if (c >= '0' && c <= '9')
        v |= static_cast<uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f')
        v |= static_cast<uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F')
        v |= static_cast<uint32_t>(c - 'A' + 10);
      else
        fail(mPos - 1, "invalid JSON: bad \\u escape");
    }
    return v;
  }
  /// Reads a string literal at mPos, decoding escapes (keys are compared decoded).
  std::string readString() {
    const size_t start = mPos;
    ++mPos;  // opening quote
    std::string out;
    while (true) {
      if (mPos >= mText.size()) fail(start, "invalid JSON: unterminated string");
      const char c = mText[mPos++];
      if (c == '"') break;
      if (c != '\\') {
        out += c;
        continue;
      }
      const char e = peek();
      ++mPos;
      switch (e) {
        case '"':
          out += '"';
          break;
        case '\\':
          out += '\\';
          break;
        case '/':
          out += '/';
          break;
        case 'b':
          out += '\b';
          break;
        case 'f':
          out += '\f';
          break;
        case 'n':
          out += '\n';
          break;
        case 'r':
          out += '\r';
          break;
        case 't':
          out += '\t';
          break;
        case 'u': {
          uint32_t cp = hex4();
          if (cp >= 0xD800 && cp < 0xDC00 && peek() == '\\' && mPos + 1 < mText.size() &&
              mText[mPos + 1] == 'u') {
            mPos += 2;
            const uint32_t low = hex4();
            cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
          }
          appendUtf8(out, cp);
          break;
        }
        default:
          fail(mPos - 1, "invalid JSON: bad escape");
      }
    }
    return out;
  }
  void skipNumber() {
    const size_t start = mPos;
    while (mPos < mText.size() && std::strchr("+-0123456789.eE", mText[mPos]) != nullptr &&
           mText[mPos] != '\0') {
      ++mPos;
    }
    if (mPos == start) fail(start, "invalid JSON: unexpected character");
    if (mFindOverflow) {
      const std::string token = mText.substr(start, mPos - start);
      const double v = std::strtod(token.c_str(), nullptr);
      if (!std::isfinite(v)) fail(start, "invalid JSON: number overflow parsing '" + token + "'");
    }
  }
  void walkValue(int depth) {
    if (depth > kMaxDepth) fail(mPos, "JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
    skipSpace();
    mOffsets.push_back(mPos);
    const char c = peek();
    if (c == '{') {
      ++mPos;
      std::map<std::string, size_t> seen;
      skipSpace();
      if (peek() == '}') {
        ++mPos;
        return;
      }
      while (true) {
        skipSpace();
        const size_t keyAt = mPos;
        if (peek() != '"') fail(mPos, "invalid JSON: expected a key");
        const std::string key = readString();
        const auto [it, fresh] = seen.emplace(key, keyAt);
        if (!fresh) {
          const SourceLoc first = mLines.locate(mFile, it->second);
          throw SceneError(mLines.locate(mFile, keyAt),
                           "duplicate key '" + key + "' (first at line " + std::to_string(first.line) +
                               ", column " + std::to_string(first.column) + ")",
                           key);
        }
        mOffsets.push_back(keyAt);
        expect(':');
        walkValue(depth + 1);
        skipSpace();
        if (peek() == ',') {
          ++mPos;
          continue;
        }
        expect('}');
        return;
      }
    }
    if (c == '[') {
      ++mPos;
      skipSpace();
      if (peek() == ']') {
        ++mPos;
        return;
      }
      while (true) {
        walkValue(depth + 1);
        skipSpace();
        if (peek() == ',') {
          ++mPos;
          continue;
        }
        expect(']');
        return;
      }
    }
    if (c == '"') {
      readString();
      return;
    }
    if (c == 't' || c == 'f' || c == 'n') {
      while (mPos < mText.size() && std::isalpha(static_cast<unsigned char>(mText[mPos]))) ++mPos;
      return;
    }
    skipNumber();
  }

  const std::string& mText;
  const std::string& mFile;
  const LineIndex& mLines;
  size_t mPos = 0;
  bool mFindOverflow = false;
  std::vector<size_t> mOffsets;
};

const char* describeType(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return "boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return "integer";
    case Json::value_t::number_float:
      return "number";
    case Json::value_t::string:
      return "string";
    case Json::value_t::array:
      return "array";
    case Json::value_t::object:
      return "object";
    default:
      return "binary";
  }
}

// ----------------------------------------------------------------------------------------
// The document being read: text, positions, and typed accessors whose errors point at
// the value.

class Doc {
 public:
  Doc(std::string file, std::string text, SceneDesc& desc)
      : mFile(std::move(file)), mText(std::move(text)), mLines(mText), mDesc(desc) {}

  const std::string& file() const { return mFile; }
  const std::string& text() const { return mText; }
  const LineIndex& lines() const { return mLines; }
  SceneDesc& desc() { return mDesc; }

  /// Maps each value of `root` to its offsets (walker offsets in document order).
  void indexValues(const Json& root, const std::vector<size_t>& offsets) {
    size_t k = 0;
    bool ok = true;
    mapValue(root, offsets, k, ok);
    if (!ok || k != offsets.size()) {  // cannot happen on text nlohmann accepted; be safe
      mValueAt.clear();
      mKeyAt.clear();
    }
  }

  SourceLoc locate(const Json& v) const {
    const auto it = mValueAt.find(&v);
    return it == mValueAt.end() ? SourceLoc{mFile} : mLines.locate(mFile, it->second);
  }
  /// Where the key naming `v` starts (`v`'s own location for array elements and the root).
  SourceLoc locateKey(const Json& v) const {
    const auto it = mKeyAt.find(&v);
    return it == mKeyAt.end() ? locate(v) : mLines.locate(mFile, it->second);
  }
  /// The value as written: a number's own spelling, a string's content, else compact JSON.
  std::string spell(const Json& v) const {
    if (v.is_string()) return v.get<std::string>();
    const auto it = mValueAt.find(&v);
    if (v.is_number() && it != mValueAt.end()) {
      size_t end = it->second;
      while (end < mText.size() && std::strchr("+-0123456789.eE", mText[end]) != nullptr &&
             mText[end] != '\0')
        ++end;
      if (end > it->second) return mText.substr(it->second, end - it->second);
    }
    std::string s = v.dump();
    if (s.size() > 60) s = s.substr(0, 57) + "...";
    return s;
  }

  [[noreturn]] void fail(const Json& v, const std::string& message) const {
    throw SceneError(locate(v), message, spell(v));
  }
  [[noreturn]] void failKey(const Json& v, const std::string& key, const std::string& message) const {
    throw SceneError(locateKey(v), message, key);
  }
  void warnKey(const Json& v, const std::string& message) {
    mDesc.warnings.push_back({locateKey(v), message});
  }
  void warn(const Json& v, const std::string& message) { mDesc.warnings.push_back({locate(v), message}); }

  /// A path named in the scene, relative to the scene file's directory.
  std::string resolve(const std::string& rel) const {
    const std::filesystem::path p(rel);
    if (p.is_absolute()) return p.string();
    return (std::filesystem::path(mFile).parent_path() / p).lexically_normal().string();
  }

  // --- typed values ------------------------------------------------------------------

  double readNumber(const Json& v, const std::string& name) const {
    if (!v.is_number()) fail(v, quote(name) + " must be a number, got " + describeType(v));
    const double d = v.get<double>();
    if (!std::isfinite(d)) fail(v, quote(name) + " must be finite, got " + spell(v));
    return d;
  }
  double readPositive(const Json& v, const std::string& name) const {
    const double d = readNumber(v, name);
    if (!(d > 0.0)) fail(v, quote(name) + " must be positive, got " + spell(v));
    return d;
  }
  double readNonNegative(const Json& v, const std::string& name) const {
    const double d = readNumber(v, name);
    if (d < 0.0) fail(v, quote(name) + " must not be negative, got " + spell(v));
    return d;
  }
  /// A number in [lo, hi] (open ends where `openLo` / `openHi`).
  double readInRange(const Json& v, const std::string& name, double lo, double hi, bool openLo,
                     bool openHi) const {
    const double d = readNumber(v, name);
    const bool ok = (openLo ? d > lo : d >= lo) && (openHi ? d < hi : d <= hi);
    if (!ok) {
      fail(v, quote(name) + " must be in " + (openLo ? "(" : "[") + fmt::format("{}, {}", lo, hi) +
                  (openHi ? ")" : "]") + ", got " + spell(v));
    }
    return d;
  }
  int64_t readInteger(const Json& v, const std::string& name, int64_t lo, int64_t hi) const {
    if (!v.is_number_integer()) fail(v, quote(name) + " must be an integer, got " + describeType(v));
    if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi)) {
      fail(v, quote(name) + " must be at most " + std::to_string(hi) + ", got " + spell(v));
    }
    const auto i = v.get<int64_t>();
    if (i < lo) fail(v, quote(name) + " must be at least " + std::to_string(lo) + ", got " + spell(v));
    if (i > hi) fail(v, quote(name) + " must be at most " + std::to_string(hi) + ", got " + spell(v));
    return i;
  }
  bool readBool(const Json& v, const std::string& name) const {
    if (!v.is_boolean()) fail(v, quote(name) + " must be true or false, got " + describeType(v));
    return v.get<bool>();
  }
  std::string readString(const Json& v, const std::string& name) const {
    if (!v.is_string()) fail(v, quote(name) + " must be a string, got " + describeType(v));
    return v.get<std::string>();
  }
  /// An array of exactly n elements (any type; the caller checks them).
  const Json& checkArray(const Json& v, const std::string& name, size_t n, const char* of) const {
    if (!v.is_array() || v.size() != n) {
      fail(v, quote(name) + " must be an array of " + std::to_string(n) + " " + of + ", got " +
                  (v.is_array() ? "an array of " + std::to_string(v.size()) : std::string(describeType(v))));
    }
    return v;
  }
  DVec3 readVec3(const Json& v, const std::string& name) const {
    checkArray(v, name, 3, "numbers");
    DVec3 r;
    for (int i = 0; i < 3; ++i) r[i] = readNumber(v[i], name + "[" + std::to_string(i) + "]");
    return r;
  }
  glm::dvec2 readVec2(const Json& v, const std::string& name) const {
    checkArray(v, name, 2, "numbers");
    return {readNumber(v[0], name + "[0]"), readNumber(v[1], name + "[1]")};
  }
  /// A colour: one number (grey) or [r, g, b]; never negative; at most 1 for an albedo.
  Rgb readColor(const Json& v, const std::string& name, bool albedo) const {
    const auto component = [&](const Json& c) {
      const double d = readNumber(c, name);
      if (d < 0.0) fail(c, quote(name) + " must not be negative, got " + spell(c));
      if (albedo && d > 1.0) fail(c, quote(name) + " must be at most 1 (an albedo), got " + spell(c));
      if (d > std::numeric_limits<float>::max()) fail(c, quote(name) + " is too large, got " + spell(c));
      return static_cast<float>(d);
    };
    if (v.is_number()) return Rgb(component(v));
    if (!v.is_array() || v.size() != 3) {
      fail(v, quote(name) + " must be a number or an array of 3 numbers, got " +
                  (v.is_array() ? "an array of " + std::to_string(v.size()) : std::string(describeType(v))));
    }
    return Rgb(component(v[0]), component(v[1]), component(v[2]));
  }
  /// 16 numbers, row-major, of an affine transform.
  DMat4 readMatrix(const Json& v, const std::string& name) const {
    checkArray(v, name, 16, "numbers (row-major)");
    DMat4 m(1.0);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c)
        m[c][r] = readNumber(v[r * 4 + c], name + "[" + std::to_string(r * 4 + c) + "]");
    }
    if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0) {
      fail(v, quote(name) + " must be affine (last row 0 0 0 1)");
    }
    return m;
  }
  template <class E>
  E readChoice(const Json& v, const std::string& name, const std::string& what, bool types,
               const std::vector<std::pair<std::string, E>>& table) const {
    const std::string s = readString(v, name);
    std::vector<std::string> names;
    for (const auto& [k, e] : table) {
      if (k == s) return e;
      names.push_back(k);
    }
    fail(v, "unknown " + what + " '" + s + "'; valid " + (types ? "types" : "values") + ": " + join(names));
  }

 private:
  void mapValue(const Json& v, const std::vector<size_t>& offsets, size_t& k, bool& ok) {
    if (k >= offsets.size()) {
      ok = false;
      return;
    }
    mValueAt[&v] = offsets[k++];
    if (v.is_object()) {
      for (auto it = v.begin(); it != v.end() && ok; ++it) {
        if (k >= offsets.size()) {
          ok = false;
          return;
        }
        mKeyAt[&*it] = offsets[k++];
        mapValue(*it, offsets, k, ok);
      }
    } else if (v.is_array()) {
      for (const Json& e : v) mapValue(e, offsets, k, ok);
    }
  }

  std::string mFile;
  std::string mText;
  LineIndex mLines;
  SceneDesc& mDesc;
  std::unordered_map<const Json*, size_t> mValueAt;
  std::unordered_map<const Json*, size_t> mKeyAt;
};

/// One JSON object of a known schema: a key outside the schema is an error at once, a
/// key of the schema that nothing read is a warning at finish().
class Obj {
 public:
  Obj(Doc& doc, const Json& j, const std::string& name, std::string what,
      std::initializer_list<const char*> schema)
      : mDoc(doc), mJson(j), mWhat(std::move(what)), mSchema(schema.begin(), schema.end()) {
    if (!j.is_object()) doc.fail(j, quote(name) + " must be an object, got " + describeType(j));
    std::sort(mSchema.begin(), mSchema.end());
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (!std::binary_search(mSchema.begin(), mSchema.end(), it.key())) {
        doc.failKey(*it, it.key(),
                    "unknown key '" + it.key() + "' in " + mWhat + "; valid keys: " + join(mSchema, false));
      }
    }
  }

  /// The value of `key` (marking it read), or null.
  const Json* take(const std::string& key) {
    const auto it = mJson.find(key);
    if (it == mJson.end()) return nullptr;
    mUsed.insert(key);
    return &*it;
  }

  /// Warns about each key of the schema that did not apply to this object.
  void finish() {
    for (auto it = mJson.begin(); it != mJson.end(); ++it) {
      if (mUsed.count(it.key()) == 0) mDoc.warnKey(*it, "unused key '" + it.key() + "' (likely a typo)");
    }
  }

 private:
  Doc& mDoc;
  const Json& mJson;
  std::string mWhat;
  std::vector<std::string> mSchema;
  std::set<std::string> mUsed;
};

// ----------------------------------------------------------------------------------------
// The scene's parts.

/// Mitsuba's Transform::look_at: columns left, up', dir, eye (camera +z looks at target).
DMat4 readLookAt(Doc& doc, const Json& j, const std::string& name) {
  Obj o(doc, j, name, "look_at", {"eye", "target", "up"});
  const Json* eyeV = o.take("eye");
  const Json* targetV = o.take("target");
  if (eyeV == nullptr) doc.fail(j, quote(name) + " needs 'eye'");
  if (targetV == nullptr) doc.fail(j, quote(name) + " needs 'target'");
  const DVec3 eye = doc.readVec3(*eyeV, "eye");
  const DVec3 target = doc.readVec3(*targetV, "target");
  DVec3 up(0, 1, 0);
  const Json* upV = o.take("up");
  if (upV != nullptr) up = doc.readVec3(*upV, "up");
  o.finish();
  if (!(glm::length(target - eye) > 0.0)) doc.fail(*targetV, "'target' must differ from 'eye'");
  const DVec3 dir = glm::normalize(target - eye);
  const DVec3 cross = glm::cross(up, dir);
  if (!(glm::length(cross) > 1e-12 * glm::length(up))) {
    doc.fail(upV != nullptr ? *upV : j, "'up' must not be parallel to the viewing direction");
  }
  return lookAtMatrix(eye, target, up);
}

/// One step of a transform list.
DMat4 readTransformStep(Doc& doc, const Json& step, const std::string& name) {
  if (!step.is_object()) doc.fail(step, quote(name) + " must be an object, got " + describeType(step));
  if (step.size() != 1) {
    doc.fail(step, quote(name) +
                       " must have exactly one key (translate, rotate, scale, matrix or look_at), got " +
                       std::to_string(step.size()));
  }
  const std::string key = step.begin().key();
  const Json& v = *step.begin();
  if (key == "translate") return glm::translate(DMat4(1.0), doc.readVec3(v, "translate"));
  if (key == "scale") {
    const DVec3 s = v.is_number() ? DVec3(doc.readNumber(v, "scale")) : doc.readVec3(v, "scale");
    if (s.x == 0.0 || s.y == 0.0 || s.z == 0.0) doc.fail(v, "'scale' must not be zero");
    return glm::scale(DMat4(1.0), s);
  }
  if (key == "rotate") {
    Obj o(doc, v, "rotate", "rotate", {"axis", "angle"});
    const Json* axisV = o.take("axis");
    const Json* angleV = o.take("angle");
    if (axisV == nullptr) doc.fail(v, "'rotate' needs 'axis'");
    if (angleV == nullptr) doc.fail(v, "'rotate' needs 'angle' (degrees)");
    const DVec3 axis = doc.readVec3(*axisV, "axis");
    const double angle = doc.readNumber(*angleV, "angle");
    o.finish();
    if (!(glm::length(axis) > 0.0)) doc.fail(*axisV, "'axis' must not be zero");
    return glm::rotate(DMat4(1.0), angle * kPiD / 180.0, glm::normalize(axis));
  }
  if (key == "matrix") return doc.readMatrix(v, "matrix");
  if (key == "look_at") return readLookAt(doc, v, "look_at");
  doc.failKey(
      v, key,
      "unknown key '" + key + "' in transform; valid keys: look_at, matrix, rotate, scale, translate");
}

/// A list of steps (the first listed acts first) or a single step.
DMat4 readTransform(Doc& doc, const Json& j) {
  if (j.is_object()) return readTransformStep(doc, j, "transform");
  if (!j.is_array()) {
    doc.fail(j, "'transform' must be an array of transform steps or one step, got " +
                    std::string(describeType(j)));
  }
  DMat4 m(1.0);
  for (size_t i = 0; i < j.size(); ++i)
    m = readTransformStep(doc, j[i], "transform[" + std::to_string(i) + "]") * m;
  return m;
}

ShadingModel readShading(Doc& doc, const Json& v) {
  return doc.readChoice<ShadingModel>(v, "shading", "shading", false,
                                      {{"flat", ShadingModel::Flat},
                                       {"gouraud", ShadingModel::Gouraud},
                                       {"phong", ShadingModel::Phong}});
}

void readCamera(Doc& doc, const Json& j, CameraDesc& cam) {
  Obj o(doc, j, "camera", "camera",
        {"type", "fov", "fov_axis", "focal_length", "film_size", "look_at", "matrix", "height", "near"});
  cam.loc = doc.locateKey(j);
  if (const Json* v = o.take("type")) {
    cam.type = doc.readChoice<CameraType>(
        *v, "type", "camera type", true,
        {{"perspective", CameraType::Perspective}, {"orthographic", CameraType::Orthographic}});
  }
  if (cam.type == CameraType::Perspective) {
    const Json* fov = o.take("fov");
    const Json* focal = o.take("focal_length");
    if (fov != nullptr && focal != nullptr)
      doc.failKey(*focal, "focal_length", "give either 'fov' or 'focal_length', not both");
    if (focal == nullptr) {
      if (fov != nullptr) cam.fovDeg = doc.readInRange(*fov, "fov", 0.0, 180.0, true, true);
      if (const Json* axis = o.take("fov_axis")) {
        cam.fovAxis = doc.readChoice<FovAxis>(*axis, "fov_axis", "fov_axis", false,
                                              {{"x", FovAxis::X},
                                               {"y", FovAxis::Y},
                                               {"diagonal", FovAxis::Diagonal},
                                               {"smaller", FovAxis::Smaller},
                                               {"larger", FovAxis::Larger}});
      }
    } else {
      // Mitsuba's focal_length: fov = 2 atan(d / 2f) across the film's diagonal d.
      const double f = doc.readPositive(*focal, "focal_length");
      glm::dvec2 film(36.0, 24.0);
      if (const Json* fs = o.take("film_size")) {
        film = doc.readVec2(*fs, "film_size");
        if (!(film.x > 0.0) || !(film.y > 0.0)) doc.fail(*fs, "'film_size' must be positive");
      }
      cam.fovDeg = 2.0 * std::atan(std::hypot(film.x, film.y) / (2.0 * f)) * 180.0 / kPiD;
      cam.fovAxis = FovAxis::Diagonal;
    }
  } else if (const Json* h = o.take("height")) {
    cam.orthoHeight = doc.readPositive(*h, "height");
  }
  if (const Json* n = o.take("near")) cam.nearClip = doc.readNonNegative(*n, "near");
  const Json* lookAt = o.take("look_at");
  const Json* matrix = o.take("matrix");
  if (lookAt != nullptr && matrix != nullptr)
    doc.failKey(*matrix, "matrix", "give either 'look_at' or 'matrix', not both");
  if (lookAt != nullptr) cam.toWorld = readLookAt(doc, *lookAt, "look_at");
  if (matrix != nullptr) cam.toWorld = doc.readMatrix(*matrix, "matrix");
  o.finish();
}

void readFilm(Doc& doc, const Json& j, FilmDesc& film) {
  Obj o(doc, j, "film", "film", {"width", "height", "filter", "filter_radius"});
  film.loc = doc.locateKey(j);
  if (const Json* v = o.take("width"))
    film.width = static_cast<int>(doc.readInteger(*v, "width", 1, kMaxImageSide));
  if (const Json* v = o.take("height"))
    film.height = static_cast<int>(doc.readInteger(*v, "height", 1, kMaxImageSide));
  if (const Json* v = o.take("filter")) {
    film.filter = doc.readChoice<FilterType>(
        *v, "filter", "filter", false,
        {{"box", FilterType::Box}, {"tent", FilterType::Tent}, {"gaussian", FilterType::Gaussian}});
    // Mitsuba's default radii: box 0.5, tent 1, gaussian 4 sigma with sigma = 0.5.
    film.filterRadius = film.filter == FilterType::Box ? 0.5 : film.filter == FilterType::Tent ? 1.0 : 2.0;
  }
  if (const Json* v = o.take("filter_radius")) film.filterRadius = doc.readPositive(*v, "filter_radius");
  o.finish();
}

void readRender(Doc& doc, const Json& j, RenderSettings& r) {
  Obj o(doc, j, "render", "render",
        {"spp", "max_depth", "path_depth", "rr_depth", "ambient", "seed", "method", "shading"});
  if (const Json* v = o.take("shading")) r.shading = readShading(doc, *v);
  r.loc = doc.locateKey(j);
  if (const Json* v = o.take("spp")) r.spp = static_cast<int>(doc.readInteger(*v, "spp", 1, 1 << 24));
  if (const Json* v = o.take("max_depth"))
    r.mirrorDepth = static_cast<int>(doc.readInteger(*v, "max_depth", 0, 1 << 16));
  if (const Json* v = o.take("path_depth")) {  // -1 (or absent): unlimited
    if (v->is_number_integer() && !v->is_number_unsigned() && v->get<int64_t>() < -1)
      doc.fail(*v, "'path_depth' must be -1 (unlimited) or at least 0, got " + doc.spell(*v));
    const int64_t d = doc.readInteger(*v, "path_depth", -1, 1 << 20);
    r.pathDepth = d < 0 ? std::nullopt : std::optional<int>(static_cast<int>(d));
  }
  if (const Json* v = o.take("rr_depth"))
    r.rrDepth = static_cast<int>(doc.readInteger(*v, "rr_depth", 1, 1 << 16));
  if (const Json* v = o.take("ambient")) r.ambient = doc.readColor(*v, "ambient", false);
  if (const Json* v = o.take("seed")) {
    if (v->is_number_unsigned()) {
      r.seed = v->get<uint64_t>();
    } else {
      r.seed = static_cast<uint64_t>(doc.readInteger(*v, "seed", 0, std::numeric_limits<int64_t>::max()));
    }
  }
  if (const Json* v = o.take("method")) {
    r.method = doc.readString(*v, "method");
    if (r.method.empty()) doc.fail(*v, "'method' must not be empty");
  }
  o.finish();
}

/// A texture map: {"texture": file, "scale": number or [r, g, b], "encoding": "auto" |
/// "linear" | "srgb", "wrap": "repeat" | "clamp", "uv_scale": number or [su, sv]};
/// `albedo`: scale at most 1.
TextureDesc readTexture(Doc& doc, const Json& j, const std::string& name, bool albedo) {
  Obj o(doc, j, name, name + " texture", {"texture", "scale", "encoding", "wrap", "uv_scale"});
  TextureDesc t;
  t.loc = doc.locateKey(j);
  const Json* fileV = o.take("texture");
  if (fileV == nullptr) doc.fail(j, quote(name) + " as an object needs 'texture' (an image file)");
  const std::string rel = doc.readString(*fileV, "texture");
  if (rel.empty()) doc.fail(*fileV, "'texture' must not be empty");
  t.path = doc.resolve(rel);
  t.loc = doc.locate(*fileV);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(t.path, ec))
    doc.fail(*fileV, "texture file '" + t.path + "' does not exist");
  if (const Json* v = o.take("scale")) t.scale = doc.readColor(*v, "scale", albedo);
  if (const Json* v = o.take("uv_scale")) {
    const glm::dvec2 s = v->is_number() ? glm::dvec2(doc.readPositive(*v, "uv_scale")) : doc.readVec2(*v, "uv_scale");
    if (!(s.x > 0.0 && s.y > 0.0 && s.x < 1e6 && s.y < 1e6))
      doc.fail(*v, "'uv_scale' must be positive and below 1e6, got " + doc.spell(*v));
    t.uvScale = Vec2(s);
  }
  if (const Json* v = o.take("encoding")) {
    t.encoding = doc.readChoice<TextureEncoding>(
        *v, "encoding", "encoding", false,
        {{"auto", TextureEncoding::Auto}, {"linear", TextureEncoding::Linear}, {"srgb", TextureEncoding::Srgb}});
  }
  if (const Json* v = o.take("wrap")) {
    t.wrap = doc.readChoice<TextureWrap>(*v, "wrap", "wrap", false,
                                         {{"repeat", TextureWrap::Repeat}, {"clamp", TextureWrap::Clamp}});
  }
  o.finish();
  return t;
}

/// The keys of a lat-long map (an environment's or a reflection map): "file" (required;
/// `needsFile` and `whose` name the object in its messages: "'reflection_map' needs 'file' ...",
/// "the reflection map's 'transform' is singular"), "scale", "transform".
void readLatLongMap(Doc& doc, Obj& o, const Json& j, EnvironmentDesc& env, const std::string& needsFile,
                    const std::string& whose) {
  const Json* fileV = o.take("file");
  if (fileV == nullptr) doc.fail(j, needsFile + " needs 'file' (a lat-long image)");
  env.image = loadEnvironmentImage(doc.resolve(doc.readString(*fileV, "file")), doc.locate(*fileV));
  if (const Json* v = o.take("scale")) {
    const double sc = doc.readNonNegative(*v, "scale");
    if (sc > std::numeric_limits<float>::max()) doc.fail(*v, "'scale' is too large, got " + doc.spell(*v));
    env.scale = static_cast<float>(sc);
  }
  if (const Json* v = o.take("transform")) {
    env.toWorld = readTransform(doc, *v);
    if (!(std::abs(glm::determinant(glm::dmat3(env.toWorld))) > 0.0))
      doc.fail(*v, "the " + whose + " 'transform' is singular");
  }
}

/// A reflection map: {"file": lat-long image, "scale", "transform"} (the environment's map).
EnvironmentDesc readReflectionMap(Doc& doc, const Json& j) {
  Obj o(doc, j, "reflection_map", "reflection map", {"file", "scale", "transform"});
  EnvironmentDesc env;
  env.loc = doc.locateKey(j);
  env.type = EnvironmentType::Map;
  readLatLongMap(doc, o, j, env, "'reflection_map'", "reflection map's");
  o.finish();
  return env;
}

void readMaterials(Doc& doc, const Json& j) {
  if (!j.is_object())
    doc.fail(j, "'materials' must be an object of named materials, got " + std::string(describeType(j)));
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& name = it.key();
    const Json& mj = *it;
    if (name.empty()) doc.failKey(mj, name, "a material name must not be empty");
    Obj o(doc, mj, name, "material",
          {"kd", "nd", "ks", "ns", "phong", "kr", "metal_tint", "two_sided", "model", "distribution",
           "roughness", "fresnel", "metal", "eta", "k", "f0", "bump", "bump_scale", "reflection_map", "glass"});
    MaterialDesc m;
    m.name = name;
    m.loc = doc.locateKey(mj);
    if (const Json* v = o.take("kd")) {
      if (v->is_object()) {
        m.kdMap = readTexture(doc, *v, "kd", true);
        m.kd = m.kdMap.scale;  // stands for the map until prepareScene reads it
      } else {
        m.kd = doc.readColor(*v, "kd", true);
      }
    }
    if (const Json* v = o.take("nd")) {
      const double nd = doc.readPositive(*v, "nd");
      if (nd > 1e3) doc.fail(*v, "'nd' must be at most 1000, got " + doc.spell(*v));
      m.nd = static_cast<float>(nd);
    }
    const Json* ksV = o.take("ks");
    if (ksV != nullptr && ksV->is_object()) {
      m.ksMap = readTexture(doc, *ksV, "ks", true);
      m.ks = m.ksMap.scale;  // stands for the map until prepareScene reads it
    } else if (ksV != nullptr) {
      m.ks = doc.readColor(*ksV, "ks", true);
    }
    bool lambertOnly = false;
    if (const Json* v = o.take("model")) {
      const std::string word = doc.readString(*v, "model");
      lambertOnly = word == "lambert";
      if (lambertOnly) {
        if (ksV != nullptr && maxComponent(m.ks) > 0.0f)
          doc.failKey(*ksV, "ks",
                      "model 'lambert' has no specular lobe; remove 'ks' or choose another model");
      } else {
        m.model = doc.readChoice<SpecularModel>(*v, "model", "model", false,
                                                {{"lambert", SpecularModel::BlinnPhong},
                                                 {"phong", SpecularModel::BlinnPhong},
                                                 {"cook_torrance", SpecularModel::CookTorrance},
                                                 {"torrance_sparrow", SpecularModel::TorranceSparrow}});
      }
    }
    const bool microfacet = m.model != SpecularModel::BlinnPhong;
    // A microfacet metal needs no 'ks': its colour comes from the Fresnel term.
    if (microfacet && ksV == nullptr) m.ks = Rgb(1.0f);
    if (microfacet) {
      if (const Json* v = o.take("distribution")) {
        m.distribution = doc.readChoice<MicrofacetDistribution>(
            *v, "distribution", "distribution", false,
            {{"beckmann", MicrofacetDistribution::Beckmann}, {"ggx", MicrofacetDistribution::GGX}});
      }
      if (const Json* v = o.take("roughness")) {
        if (v->is_object()) m.roughnessMap = readTexture(doc, *v, "roughness", false);
        else m.roughness = static_cast<float>(doc.readInRange(*v, "roughness", 0.0, 1.0, true, false));
      }
    }
    // Fresnel: of the microfacet lobe and the mirror; from 'metal' or 'eta'/'k' (conductor)
    // or 'f0' (Schlick) unless 'fresnel' says which.
    const Json* fresnelV = o.take("fresnel");
    const Json* metalV = o.take("metal");
    const Json* etaV = o.take("eta");
    const Json* kV = o.take("k");
    const Json* f0V = o.take("f0");
    if (metalV != nullptr && (etaV != nullptr || kV != nullptr))
      doc.failKey(*metalV, "metal", "give either 'metal' or 'eta' and 'k', not both");
    if (fresnelV != nullptr) {
      m.fresnel = doc.readChoice<FresnelModel>(*fresnelV, "fresnel", "fresnel", false,
                                               {{"none", FresnelModel::None},
                                                {"schlick", FresnelModel::Schlick},
                                                {"conductor", FresnelModel::Conductor}});
    } else if (metalV != nullptr || etaV != nullptr || kV != nullptr) {
      m.fresnel = FresnelModel::Conductor;
    } else if (f0V != nullptr) {
      m.fresnel = FresnelModel::Schlick;
    }
    if (m.fresnel == FresnelModel::Conductor) {
      if (metalV != nullptr) {
        const std::string metal = doc.readString(*metalV, "metal");
        const MetalIor* ior = findMetal(metal);
        if (ior == nullptr)
          doc.fail(*metalV, "unknown metal '" + metal + "'; valid values: " + join(metalNames()));
        m.eta = ior->eta;
        m.k = ior->k;
      } else {
        if (etaV == nullptr || kV == nullptr)
          doc.fail(fresnelV != nullptr ? *fresnelV : mj,
                   "fresnel 'conductor' needs 'metal', or 'eta' and 'k'");
        m.eta = doc.readColor(*etaV, "eta", false);
        m.k = doc.readColor(*kV, "k", false);
        for (int c = 0; c < 3; ++c) {
          if (!(m.eta[c] > 0.0f)) doc.fail(*etaV, "'eta' must be positive, got " + doc.spell(*etaV));
        }
      }
    } else if (metalV != nullptr || etaV != nullptr || kV != nullptr) {
      const Json& bad = metalV != nullptr ? *metalV : etaV != nullptr ? *etaV : *kV;
      doc.failKey(bad,
                  metalV != nullptr ? "metal"
                  : etaV != nullptr ? "eta"
                                    : "k",
                  "'metal', 'eta' and 'k' need fresnel 'conductor'");
    }
    if (m.fresnel == FresnelModel::Schlick) {
      if (f0V == nullptr) doc.fail(*fresnelV, "fresnel 'schlick' needs 'f0'");
      m.f0 = doc.readColor(*f0V, "f0", true);
    } else if (f0V != nullptr) {
      doc.failKey(*f0V, "f0", "'f0' needs fresnel 'schlick'");
    }
    if (const Json* v = o.take("kr")) m.kr = doc.readColor(*v, "kr", true);
    const Json* nsV = microfacet || lambertOnly ? nullptr : o.take("ns");
    if (nsV != nullptr && nsV->is_object()) {
      m.nsMap = readTexture(doc, *nsV, "ns", false);
    } else if (const Json* v = nsV) {
      const double ns = doc.readNonNegative(*v, "ns");
      if (ns > 1e6) doc.fail(*v, "'ns' must be at most 1e6, got " + doc.spell(*v));
      m.ns = static_cast<float>(ns);
    }
    if (const Json* v = microfacet || lambertOnly ? nullptr : o.take("phong")) {
      m.phongNorm = doc.readChoice<PhongNorm>(*v, "phong", "phong", false,
                                              {{"raw", PhongNorm::Raw}, {"energy", PhongNorm::Energy}});
    }
    if (const Json* v = o.take("metal_tint")) {
      m.metalTint = static_cast<float>(doc.readInRange(*v, "metal_tint", 0.0, 1.0, false, false));
    }
    if (const Json* v = o.take("two_sided")) m.twoSided = doc.readBool(*v, "two_sided");
    if (const Json* v = o.take("glass")) {
      // {"type": "dielectric" | "thin", "ior", "reflectance", "transmittance"}: glass's two
      // delta lobes, which leave no room for kd, ks or kr (validateScene says so).
      Obj g(doc, *v, "glass", "glass", {"type", "ior", "reflectance", "transmittance"});
      const Json* typeV = g.take("type");
      if (typeV == nullptr) doc.fail(*v, "'glass' needs 'type' (\"dielectric\" or \"thin\")");
      m.glass = doc.readChoice<GlassType>(*typeV, "type", "glass type", false,
                                          {{"dielectric", GlassType::Dielectric}, {"thin", GlassType::Thin}});
      if (const Json* iv = g.take("ior")) {
        const double ior = doc.readPositive(*iv, "ior");
        if (ior > 10.0) doc.fail(*iv, "'ior' must be at most 10, got " + doc.spell(*iv));
        m.ior = static_cast<float>(ior);
      }
      if (const Json* cv = g.take("reflectance")) m.glassReflect = doc.readColor(*cv, "reflectance", true);
      if (const Json* cv = g.take("transmittance")) m.glassTransmit = doc.readColor(*cv, "transmittance", true);
      g.finish();
    }
    const Json* bumpV = o.take("bump");
    const Json* bumpScaleV = o.take("bump_scale");
    if (bumpV != nullptr) {
      m.bumpMap = readTexture(doc, *bumpV, "bump", false);
      if (bumpScaleV == nullptr) doc.failKey(*bumpV, "bump", "'bump' needs 'bump_scale' (metres per unit height)");
      const double bs = doc.readNumber(*bumpScaleV, "bump_scale");
      if (std::abs(bs) > 1e6) doc.fail(*bumpScaleV, "'bump_scale' must be at most 1e6 in size, got " + doc.spell(*bumpScaleV));
      m.bumpScale = static_cast<float>(bs);
    } else if (bumpScaleV != nullptr) {
      doc.failKey(*bumpScaleV, "bump_scale", "'bump_scale' needs a 'bump' height map");
    }
    if (const Json* v = o.take("reflection_map")) {
      m.reflectionMap = readReflectionMap(doc, *v);
      if (!(maxComponent(m.kr) > 0.0f))
        doc.warnKey(*v, "material '" + name + "': its reflection map has no effect (it replaces the mirror kr's "
                        "traced reflection; kr is 0)");
    }
    o.finish();
    doc.desc().materials.push_back(std::move(m));
  }
}

/// The reader's state across shapes: shared tessellations of the analytic shapes.
struct ShapeCache {
  std::shared_ptr<const TriMesh> rectangle, box, disk, sphere;
};

std::shared_ptr<const TriMesh> readTriangles(Doc& doc, Obj& o, const Json& shapeJ) {
  const Json* posV = o.take("positions");
  const Json* idxV = o.take("indices");
  if (posV == nullptr) doc.fail(shapeJ, "triangles shape needs 'positions'");
  if (idxV == nullptr) doc.fail(shapeJ, "triangles shape needs 'indices'");
  if (!posV->is_array() || posV->empty())
    doc.fail(*posV, "'positions' must be a non-empty array of [x, y, z]");
  if (!idxV->is_array() || idxV->empty()) doc.fail(*idxV, "'indices' must be a non-empty array of [i, j, k]");
  auto mesh = std::make_shared<TriMesh>();
  for (size_t i = 0; i < posV->size(); ++i) {
    const DVec3 p = doc.readVec3((*posV)[i], "positions[" + std::to_string(i) + "]");
    if (!isFinite(Vec3(p)))
      doc.fail((*posV)[i], "'positions[" + std::to_string(i) + "]' does not fit a float");
    mesh->positions.emplace_back(p);
  }
  const auto n = static_cast<int64_t>(mesh->positions.size());
  size_t dropped = 0;
  const Json* firstDropped = nullptr;
  for (size_t t = 0; t < idxV->size(); ++t) {
    const std::string name = "indices[" + std::to_string(t) + "]";
    const Json& tj = doc.checkArray((*idxV)[t], name, 3, "vertex indices");
    UVec3 tri;
    for (int k = 0; k < 3; ++k)
      tri[k] = static_cast<uint32_t>(doc.readInteger(tj[k], name + "[" + std::to_string(k) + "]", 0, n - 1));
    const glm::dvec3 a(mesh->positions[tri.x]), b(mesh->positions[tri.y]), c(mesh->positions[tri.z]);
    if (!(glm::length(glm::cross(b - a, c - a)) > 0.0)) {
      if (dropped++ == 0) firstDropped = &tj;
      continue;
    }
    mesh->indices.push_back(tri);
  }
  if (mesh->indices.empty()) doc.fail(*idxV, "'indices' has no triangle of non-zero area");
  if (dropped > 0) {
    doc.warn(*firstDropped, "dropped " + std::to_string(dropped) + " degenerate triangle" +
                                (dropped == 1 ? "" : "s") + " (zero area) of this shape");
  }
  if (const Json* nV = o.take("normals")) {
    if (!nV->is_array() || nV->size() != mesh->positions.size()) {
      doc.fail(*nV, "'normals' must be an array of one [x, y, z] per position (" +
                        std::to_string(mesh->positions.size()) + "), got " +
                        (nV->is_array() ? "an array of " + std::to_string(nV->size())
                                        : std::string(describeType(*nV))));
    }
    for (size_t i = 0; i < nV->size(); ++i) {
      const DVec3 v = doc.readVec3((*nV)[i], "normals[" + std::to_string(i) + "]");
      if (!(glm::length(v) > 0.0))
        doc.fail((*nV)[i], "'normals[" + std::to_string(i) + "]' must not be zero");
      mesh->normals.emplace_back(glm::normalize(v));
    }
  }
  if (const Json* uvV = o.take("uvs")) {
    if (!uvV->is_array() || uvV->size() != mesh->positions.size()) {
      doc.fail(*uvV, "'uvs' must be an array of one [u, v] per position (" +
                         std::to_string(mesh->positions.size()) + "), got " +
                         (uvV->is_array() ? "an array of " + std::to_string(uvV->size())
                                          : std::string(describeType(*uvV))));
    }
    for (size_t i = 0; i < uvV->size(); ++i)
      mesh->uvs.emplace_back(doc.readVec2((*uvV)[i], "uvs[" + std::to_string(i) + "]"));
  }
  return mesh;
}

std::shared_ptr<const TriMesh> readHeightField(Doc& doc, Obj& o, const Json& shapeJ) {
  const Json* valuesV = o.take("values");
  const Json* imageV = o.take("image");
  if (valuesV != nullptr && imageV != nullptr)
    doc.failKey(*imageV, "image", "give either 'values' or 'image', not both");
  if (valuesV == nullptr && imageV == nullptr)
    doc.fail(shapeJ, "heightfield shape needs 'values' or 'image'");
  glm::dvec2 xr(-1.0, 1.0), yr(-1.0, 1.0);
  if (const Json* v = o.take("x")) {
    xr = doc.readVec2(*v, "x");
    if (!(xr[1] > xr[0])) doc.fail(*v, "'x' must be [x0, x1] with x0 < x1");
  }
  if (const Json* v = o.take("y")) {
    yr = doc.readVec2(*v, "y");
    if (!(yr[1] > yr[0])) doc.fail(*v, "'y' must be [y0, y1] with y0 < y1");
  }
  double zScale = 1.0;
  if (const Json* v = o.take("z_scale")) zScale = doc.readNumber(*v, "z_scale");

  std::vector<float> heights;
  int nx = 0, ny = 0;
  if (valuesV != nullptr) {
    const Json& rows = *valuesV;
    if (!rows.is_array() || rows.size() < 2) {
      doc.fail(rows, "'values' must be an array of at least 2 rows of numbers");
    }
    ny = static_cast<int>(rows.size());
    for (size_t j = 0; j < rows.size(); ++j) {
      const std::string name = "values[" + std::to_string(j) + "]";
      const Json& row = rows[j];
      if (!row.is_array() || row.size() < 2)
        doc.fail(row, quote(name) + " must be an array of at least 2 numbers");
      if (j == 0) nx = static_cast<int>(row.size());
      if (row.size() != static_cast<size_t>(nx)) {
        doc.fail(row, quote(name) + " must have " + std::to_string(nx) + " numbers like 'values[0]', got " +
                          std::to_string(row.size()));
      }
      for (size_t i = 0; i < row.size(); ++i) {
        heights.push_back(
            static_cast<float>(doc.readNumber(row[i], name + "[" + std::to_string(i) + "]") * zScale));
      }
    }
  } else {
    const std::string rel = doc.readString(*imageV, "image");
    const std::string path = doc.resolve(rel);
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
      std::string reason = OIIO::geterror();
      if (reason.empty()) reason = "unknown error";
      doc.fail(*imageV, "cannot read height field image '" + path + "': " + reason);
    }
    const OIIO::ImageSpec& spec = in->spec();
    nx = spec.width;
    ny = spec.height;
    if (nx < 2 || ny < 2 || nx > kMaxImageSide || ny > kMaxImageSide) {
      doc.fail(*imageV, "height field image '" + path + "' must be between 2 x 2 and " +
                            std::to_string(kMaxImageSide) + " pixels a side, got " + std::to_string(nx) +
                            " x " + std::to_string(ny));
    }
    if (spec.nchannels > 1) {
      doc.warn(*imageV, "height field image '" + path + "' has " + std::to_string(spec.nchannels) +
                            " channels; using the first");
    }
    std::vector<float> pixels(static_cast<size_t>(nx) * ny);
    if (!in->read_image(0, 0, 0, 1, OIIO::TypeDesc::FLOAT, pixels.data())) {
      doc.fail(*imageV, "cannot read height field image '" + path + "': " + in->geterror());
    }
    in->close();
    // Image row 0 is the top of the picture: the largest y.
    heights.resize(pixels.size());
    for (int r = 0; r < ny; ++r) {
      for (int i = 0; i < nx; ++i) {
        const float h = pixels[static_cast<size_t>(r) * nx + i];
        if (!std::isfinite(h)) doc.fail(*imageV, "height field image '" + path + "' has a non-finite pixel");
        heights[static_cast<size_t>(ny - 1 - r) * nx + i] = static_cast<float>(h * zScale);
      }
    }
  }
  for (float h : heights) {
    if (!std::isfinite(h))
      doc.fail(valuesV != nullptr ? *valuesV : *imageV, "a height times 'z_scale' does not fit a float");
  }
  return std::make_shared<TriMesh>(makeHeightField(heights, nx, ny, static_cast<float>(xr[0]),
                                                   static_cast<float>(xr[1]), static_cast<float>(yr[0]),
                                                   static_cast<float>(yr[1])));
}

void readShape(Doc& doc, const Json& j, size_t index, ShapeCache& cache) {
  const std::string name = "shapes[" + std::to_string(index) + "]";
  Obj o(doc, j, name, "shape",
        {"type",    "id",     "material", "emission", "emit_two_sided", "flip_normals", "transform", "shading",
         "center",  "radius", "min",      "max",      "size",           "file",         "use_file_materials",
         "values",  "image",  "x",        "y",        "z_scale",        "positions",    "indices",
         "normals", "uvs", "segments"});
  enum class Kind { Rectangle, Box, Disk, Sphere, Mesh, HeightField, Triangles };
  const Json* typeV = o.take("type");
  if (typeV == nullptr) {
    doc.fail(j,
             "shape needs a 'type'; valid types: box, disk, heightfield, mesh, rectangle, sphere, triangles");
  }
  const Kind kind = doc.readChoice<Kind>(*typeV, "type", "shape type", true,
                                         {{"rectangle", Kind::Rectangle},
                                          {"box", Kind::Box},
                                          {"disk", Kind::Disk},
                                          {"sphere", Kind::Sphere},
                                          {"mesh", Kind::Mesh},
                                          {"heightfield", Kind::HeightField},
                                          {"triangles", Kind::Triangles}});
  ShapeDesc s;
  s.loc = doc.locate(j);
  if (const Json* v = o.take("id")) s.id = doc.readString(*v, "id");
  const Json* materialV = o.take("material");
  if (materialV != nullptr) {
    const std::string mname = doc.readString(*materialV, "material");
    s.material = doc.desc().findMaterial(mname);
    if (s.material < 0) {
      std::vector<std::string> names;
      for (const MaterialDesc& m : doc.desc().materials) names.push_back(m.name);
      doc.fail(*materialV, "unknown material '" + mname + "'; " +
                               (names.empty() ? std::string("no materials are defined")
                                              : "defined materials: " + join(names)));
    }
  }
  // "emission": 0 means none (and, on a mesh file, turns the file's Ke off).
  const Json* emissionV = o.take("emission");
  if (emissionV != nullptr) {
    if (emissionV->is_object()) {
      // An emission map: radiance = scale * texture(u, v); the shape needs uvs.
      s.emissionMap = readTexture(doc, *emissionV, "emission", false);
      if (maxComponent(s.emissionMap.scale) > 0.0f) s.emission = s.emissionMap.scale;
      else s.emissionMap = TextureDesc{};  // scale 0: no emission, as "emission": 0
    } else {
      const Rgb e = doc.readColor(*emissionV, "emission", false);
      if (maxComponent(e) > 0.0f) s.emission = e;
    }
  }
  if (const Json* v = o.take("emit_two_sided")) s.emitTwoSided = doc.readBool(*v, "emit_two_sided");
  if (const Json* v = o.take("flip_normals")) s.flipNormals = doc.readBool(*v, "flip_normals");
  if (const Json* v = o.take("shading")) s.shading = readShading(doc, *v);

  // Conveniences of the analytic shapes, composed before 'transform'.
  DMat4 local(1.0);
  const auto centerRadius = [&]() {
    DVec3 c(0.0);
    double r = 1.0;
    if (const Json* v = o.take("center")) c = doc.readVec3(*v, "center");
    if (const Json* v = o.take("radius")) r = doc.readPositive(*v, "radius");
    local = glm::scale(glm::translate(DMat4(1.0), c), DVec3(r));
  };
  switch (kind) {
    case Kind::Rectangle: {
      DVec3 c(0.0);
      glm::dvec2 size(2.0, 2.0);
      if (const Json* v = o.take("center")) c = doc.readVec3(*v, "center");
      if (const Json* v = o.take("size")) {
        size = doc.readVec2(*v, "size");
        if (!(size.x > 0.0) || !(size.y > 0.0)) doc.fail(*v, "'size' must be positive");
      }
      local = glm::scale(glm::translate(DMat4(1.0), c), DVec3(size.x / 2.0, size.y / 2.0, 1.0));
      if (!cache.rectangle) cache.rectangle = std::make_shared<TriMesh>(makeRectangle());
      s.type = ShapeType::Rectangle;
      s.mesh = cache.rectangle;
      break;
    }
    case Kind::Box: {
      DVec3 lo(-1.0), hi(1.0);
      const Json* minV = o.take("min");
      const Json* maxV = o.take("max");
      if (minV != nullptr) lo = doc.readVec3(*minV, "min");
      if (maxV != nullptr) hi = doc.readVec3(*maxV, "max");
      if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
        doc.fail(maxV != nullptr ? *maxV : *minV, "'max' must exceed 'min' on every axis");
      }
      local = glm::scale(glm::translate(DMat4(1.0), (lo + hi) / 2.0), (hi - lo) / 2.0);
      if (!cache.box) cache.box = std::make_shared<TriMesh>(makeBox());
      s.type = ShapeType::Box;
      s.mesh = cache.box;
      break;
    }
    case Kind::Disk:
      centerRadius();
      if (!cache.disk) cache.disk = std::make_shared<TriMesh>(makeDisk());
      s.type = ShapeType::Disk;
      s.mesh = cache.disk;
      break;
    case Kind::Sphere:
      centerRadius();
      s.type = ShapeType::Sphere;
      if (const Json* v = o.take("segments")) {  // [around, pole to pole]: a coarser or finer tessellation
        const Json& a = doc.checkArray(*v, "segments", 2, "integers");
        const auto su = static_cast<int>(doc.readInteger(a[0], "segments[0]", 3, 4096));
        const auto sv = static_cast<int>(doc.readInteger(a[1], "segments[1]", 2, 4096));
        s.mesh = std::make_shared<TriMesh>(makeSphere(su, sv));
      } else {
        if (!cache.sphere) cache.sphere = std::make_shared<TriMesh>(makeSphere());
        s.mesh = cache.sphere;
      }
      break;
    case Kind::HeightField:
      s.type = ShapeType::HeightField;
      s.mesh = readHeightField(doc, o, j);
      break;
    case Kind::Triangles:
      s.type = ShapeType::Mesh;
      s.mesh = readTriangles(doc, o, j);
      break;
    case Kind::Mesh:
      break;  // below
  }
  DMat4 transform(1.0);
  if (const Json* v = o.take("transform")) transform = readTransform(doc, *v);

  if (kind != Kind::Mesh) {
    o.finish();
    s.toWorld = transform * local;
    doc.desc().shapes.push_back(std::move(s));
    return;
  }
  const Json* fileV = o.take("file");
  if (fileV == nullptr) doc.fail(j, "mesh shape needs 'file'");
  const std::string path = doc.resolve(doc.readString(*fileV, "file"));
  bool useFileMaterials = true;
  if (const Json* v = o.take("use_file_materials")) useFileMaterials = doc.readBool(*v, "use_file_materials");
  o.finish();
  std::vector<ShapeDesc> parts =
      loadMeshFile(path, doc.locate(*fileV), doc.desc(), useFileMaterials && materialV == nullptr);
  for (ShapeDesc& p : parts) {
    if (!s.id.empty()) p.id = parts.size() == 1 ? s.id : s.id + "/" + p.id;
    p.loc = s.loc;
    p.toWorld = transform * p.toWorld;
    if (materialV != nullptr) p.material = s.material;
    if (emissionV != nullptr) p.emission = s.emission, p.emissionMap = s.emissionMap;
    p.emitTwoSided = s.emitTwoSided;
    p.flipNormals = s.flipNormals;
    p.shading = s.shading;  // the shape's "shading" holds for every mesh of its file
    doc.desc().shapes.push_back(std::move(p));
  }
}

void readLight(Doc& doc, const Json& j, size_t index) {
  const std::string name = "lights[" + std::to_string(index) + "]";
  Obj o(doc, j, name, "light",
        {"type", "position", "direction", "intensity", "irradiance", "cutoff", "falloff", "falloff_curve"});
  const Json* typeV = o.take("type");
  if (typeV == nullptr) doc.fail(j, "light needs a 'type'; valid types: directional, point, spot");
  LightDesc l;
  l.loc = doc.locate(j);
  l.type = doc.readChoice<LightType>(
      *typeV, "type", "light type", true,
      {{"point", LightType::Point}, {"directional", LightType::Directional}, {"spot", LightType::Spot}});
  const char* typeWord = l.type == LightType::Point  ? "point"
                         : l.type == LightType::Spot ? "spot"
                                                     : "directional";
  const auto need = [&](const char* key) -> const Json& {
    const Json* v = o.take(key);
    if (v == nullptr) doc.fail(j, std::string(typeWord) + " light needs '" + key + "'");
    return *v;
  };
  const auto direction = [&]() {
    const Json& v = need("direction");
    const DVec3 d = doc.readVec3(v, "direction");
    if (!(glm::length(d) > 0.0)) doc.fail(v, "'direction' must not be zero");
    return glm::normalize(d);
  };
  if (l.type == LightType::Directional) {
    l.direction = direction();
    l.irradiance = doc.readColor(need("irradiance"), "irradiance", false);
  } else {
    l.position = doc.readVec3(need("position"), "position");
    l.intensity = doc.readColor(need("intensity"), "intensity", false);
  }
  if (l.type == LightType::Spot) {
    l.direction = direction();
    const Json* cutoffV = o.take("cutoff");
    const Json* falloffV = o.take("falloff");
    if (const Json* v = o.take("falloff_curve")) {
      l.falloffCurve =
          doc.readChoice<SpotFalloff>(*v, "falloff_curve", "falloff_curve", false,
                                      {{"smooth", SpotFalloff::Smooth}, {"linear", SpotFalloff::Linear}});
    }
    if (cutoffV != nullptr) l.cutoffDeg = doc.readInRange(*cutoffV, "cutoff", 0.0, 180.0, true, false);
    l.falloffDeg = 0.75 * l.cutoffDeg;  // Mitsuba's beam_width default
    if (falloffV != nullptr) {
      l.falloffDeg = doc.readInRange(*falloffV, "falloff", 0.0, 180.0, false, false);
      if (l.falloffDeg > l.cutoffDeg) {
        doc.fail(*falloffV, "'falloff' must not exceed 'cutoff' (" + fmt::format("{}", l.cutoffDeg) +
                                "), got " + doc.spell(*falloffV));
      }
    }
  }
  o.finish();
  doc.desc().lights.push_back(l);
}

/// The light at infinity: {"type": "gradient", "sky", "ground", "up"} or
/// {"type": "map", "file", "scale", "transform"}.
void readEnvironment(Doc& doc, const Json& j, EnvironmentDesc& env) {
  Obj o(doc, j, "environment", "environment", {"type", "sky", "ground", "up", "file", "scale", "transform"});
  env.loc = doc.locateKey(j);
  const Json* typeV = o.take("type");
  if (typeV == nullptr) doc.fail(j, "environment needs a 'type'; valid types: gradient, map");
  env.type = doc.readChoice<EnvironmentType>(
      *typeV, "type", "environment type", true,
      {{"gradient", EnvironmentType::Gradient}, {"map", EnvironmentType::Map}});
  if (env.type == EnvironmentType::Gradient) {
    const Json* skyV = o.take("sky");
    if (skyV == nullptr) doc.fail(j, "gradient environment needs 'sky'");
    env.sky = doc.readColor(*skyV, "sky", false);
    if (const Json* v = o.take("ground")) env.ground = doc.readColor(*v, "ground", false);
    if (const Json* v = o.take("up")) {
      env.up = doc.readVec3(*v, "up");
      if (!(glm::length(env.up) > 0.0)) doc.fail(*v, "'up' must not be zero");
      env.up = glm::normalize(env.up);
    }
  } else {
    readLatLongMap(doc, o, j, env, "map environment", "environment's");
  }
  o.finish();
}

std::string readFile(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': it is a directory", path);
  }
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': " + std::strerror(errno), path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw SceneError(SourceLoc{path}, "cannot read scene file '" + path + "': read failed", path);
  return ss.str();
}

/// nlohmann's message without "[json.exception.x.n] " and its own "parse error at line
/// l, column c: " (the location is ours).
std::string nlohmannReason(const std::string& what) {
  std::string r = what;
  if (!r.empty() && r[0] == '[') {
    const size_t close = r.find("] ");
    if (close != std::string::npos) r = r.substr(close + 2);
  }
  if (r.rfind("parse error", 0) == 0) {
    const size_t colon = r.find(": ");
    if (colon != std::string::npos) r = r.substr(colon + 2);
  }
  // Drop "; last read: '...'": nlohmann's token buffer is not reset between tokens, so it
  // often quotes text before the fault; the location says where the fault is.
  const size_t lastRead = r.find("; last read: '");
  if (lastRead != std::string::npos) {
    const size_t expected = r.find("'; expected ", lastRead + 14);
    const size_t end = expected != std::string::npos ? expected : r.rfind('\'');
    r.erase(lastRead,
            end == std::string::npos || end < lastRead + 14 ? std::string::npos : end + 1 - lastRead);
  }
  return r;
}

/// Where the token that nlohmann choked on begins. nlohmann gives the offset of the last
/// byte it read (`last`): the end of an unexpected token, or inside a malformed one.
size_t parseErrorOffset(const std::string& text, size_t last, bool lexerError) {
  const size_t n = text.size();
  last = std::min(last, n);
  size_t prevStart = 0, prevEnd = std::string::npos;
  bool prevWord = false;
  // The start of the token holding `last` (or `last` itself, between tokens).
  size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  while (i < n) {
    const char c = text[i];
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      ++i;
      continue;
    }
    if (c == '/' && i + 1 < n && text[i + 1] == '/') {
      while (i < n && text[i] != '\n') ++i;
      continue;
    }
    if (c == '/' && i + 1 < n && text[i + 1] == '*') {
      const size_t end = text.find("*/", i + 2);
      if (end == std::string::npos) return last >= i ? i : last;  // the unterminated comment
      i = end + 2;
      continue;
    }
    const size_t start = i;
    size_t t = i + 1;
    const bool word = std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.';
    if (c == '"') {
      while (t < n && text[t] != '"') t += text[t] == '\\' ? 2 : 1;
      t = std::min(t + 1, n);
    } else if (word) {
      while (t < n && (std::isalnum(static_cast<unsigned char>(text[t])) || text[t] == '-' ||
                       text[t] == '+' || text[t] == '.')) {
        ++t;
      }
    }
    if (last < t) {
      if (last < start) return last;
      // A malformed literal or number ("tru}", "1.}"): nlohmann stops on the byte after it.
      if (lexerError && last == start && prevEnd == start && prevWord) return prevStart;
      return start;
    }
    prevStart = start;
    prevEnd = t;
    prevWord = word;
    i = t;
  }
  return last;
}

// --- validation helpers --------------------------------------------------------------

std::string fmtRgb(const Rgb& c) { return fmt::format("({}, {}, {})", c.x, c.y, c.z); }

bool finiteMatrix(const DMat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

void checkTransform(const DMat4& m, const SourceLoc& loc, const std::string& who) {
  if (!finiteMatrix(m)) throw SceneError(loc, who + ": transform is not finite");
  const double det = glm::determinant(glm::dmat3(m));
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) throw SceneError(loc, who + ": transform is singular");
}

void checkColor(const Rgb& c, bool albedo, const SourceLoc& loc, const std::string& who, const char* what) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c[i]) || c[i] < 0.0f || (albedo && c[i] > 1.0f)) {
      throw SceneError(loc, who + ": " + what +
                                (albedo ? " must be in [0, 1], got " : " must be finite and >= 0, got ") +
                                fmtRgb(c));
    }
  }
}

}  // namespace

// ----------------------------------------------------------------------------------------

int SceneDesc::findMaterial(const std::string& name) const {
  for (size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

namespace {

/// Parses the text of `doc` (comments allowed) and indexes every value's position.
Json parseDocument(Doc& doc) {
  const std::string& path = doc.file();
  Json root;
  try {
    root = Json::parse(doc.text(), nullptr, true, true);
  } catch (const Json::parse_error& e) {
    const std::string what = e.what();
    const std::string reason = nlohmannReason(what);
    const size_t offset = parseErrorOffset(doc.text(), e.byte > 0 ? e.byte - 1 : 0,
                                           what.find("; last read: '") != std::string::npos);
    throw SceneError(doc.lines().locate(path, offset), "invalid JSON: " + reason);
  } catch (const Json::exception& e) {
    // A number that overflows a double (1e999): nlohmann gives no position; find it.
    PositionWalker finder(doc.text(), path, doc.lines());
    finder.walk(true);
    throw SceneError(SourceLoc{path}, "invalid JSON: " + nlohmannReason(e.what()));
  }
  PositionWalker walker(doc.text(), path, doc.lines());
  walker.walk(false);
  doc.indexValues(root, walker.offsets());
  return root;
}

}  // namespace

std::vector<CameraDesc> loadJsonViews(const std::string& path, const CameraDesc& base) {
  SceneDesc desc;
  desc.path = path;
  Doc doc(path, readFile(path), desc);
  const Json root = parseDocument(doc);
  Obj top(doc, root, "views file", "views file", {"views", "path"});
  std::vector<CameraDesc> views;
  if (const Json* v = top.take("views")) {
    if (!v->is_array()) doc.fail(*v, "'views' must be an array, got " + std::string(describeType(*v)));
    for (size_t i = 0; i < v->size(); ++i) {
      CameraDesc cam = base;
      cam.loc = doc.locate((*v)[i]);
      readCamera(doc, (*v)[i], cam);
      views.push_back(cam);
    }
  }
  if (const Json* p = top.take("path")) {
    // A camera path: eyes along a polyline, all looking at one target.
    Obj o(doc, *p, "path", "path", {"eyes", "target", "up", "count"});
    const Json* eyesV = o.take("eyes");
    const Json* targetV = o.take("target");
    const Json* countV = o.take("count");
    if (eyesV == nullptr || targetV == nullptr || countV == nullptr)
      doc.fail(*p, "'path' needs 'eyes', 'target' and 'count'");
    if (!eyesV->is_array() || eyesV->size() < 2)
      doc.fail(*eyesV, "'eyes' must be an array of at least 2 points");
    std::vector<DVec3> eyes;
    for (size_t i = 0; i < eyesV->size(); ++i) eyes.push_back(doc.readVec3((*eyesV)[i], "eyes"));
    const DVec3 target = doc.readVec3(*targetV, "target");
    const Json* upV = o.take("up");
    const DVec3 up = upV != nullptr ? doc.readVec3(*upV, "up") : DVec3(0, 1, 0);
    const int count = static_cast<int>(doc.readInteger(*countV, "count", 1, 100000));
    o.finish();
    for (int k = 0; k < count; ++k) {
      const double t = count == 1 ? 0.0 : double(k) / (count - 1) * (eyes.size() - 1);
      const size_t seg = std::min(static_cast<size_t>(t), eyes.size() - 2);
      const DVec3 eye = glm::mix(eyes[seg], eyes[seg + 1], t - double(seg));
      CameraDesc cam = base;
      cam.loc = doc.locate(*p);
      cam.toWorld = lookAtMatrix(eye, target, up);
      views.push_back(cam);
    }
  }
  top.finish();
  if (views.empty()) throw SceneError(SourceLoc{path}, "the views file names no view ('views' or 'path')");
  return views;
}

SceneDesc loadJsonScene(const std::string& path) {
  SceneDesc desc;
  desc.path = path;
  Doc doc(path, readFile(path), desc);
  const Json root = parseDocument(doc);

  Obj top(doc, root, "scene", "scene",
          {"camera", "film", "render", "materials", "shapes", "lights", "environment"});
  desc.camera.loc = desc.film.loc = desc.render.loc = SourceLoc{path};
  if (const Json* v = top.take("materials")) readMaterials(doc, *v);
  if (const Json* v = top.take("camera")) readCamera(doc, *v, desc.camera);
  if (const Json* v = top.take("film")) readFilm(doc, *v, desc.film);
  if (const Json* v = top.take("render")) readRender(doc, *v, desc.render);
  if (const Json* v = top.take("shapes")) {
    if (!v->is_array()) doc.fail(*v, "'shapes' must be an array, got " + std::string(describeType(*v)));
    ShapeCache cache;
    for (size_t i = 0; i < v->size(); ++i) readShape(doc, (*v)[i], i, cache);
  }
  if (const Json* v = top.take("lights")) {
    if (!v->is_array()) doc.fail(*v, "'lights' must be an array, got " + std::string(describeType(*v)));
    for (size_t i = 0; i < v->size(); ++i) readLight(doc, (*v)[i], i);
  }
  if (const Json* v = top.take("environment")) readEnvironment(doc, *v, desc.environment);
  top.finish();
  validateScene(desc, desc.warnings);
  return desc;
}

SceneDesc loadScene(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".json") return loadJsonScene(path);
  if (ext == ".xml") return loadMitsubaScene(path);
  if (ext == ".pbrt") return loadPbrtScene(path);
  if (ext == ".gltf" || ext == ".glb") return loadGltfScene(path);
  throw SceneError(SourceLoc{path},
                   (ext.empty() ? std::string("scene file has no extension")
                                : "unknown scene file extension '" + ext + "'") +
                       "; valid extensions: .glb, .gltf, .json, .pbrt, .xml",
                   ext);
}

void validateScene(const SceneDesc& desc) {
  std::vector<Diagnostic> ignored;
  validateScene(desc, ignored);
}

void validateScene(const SceneDesc& desc, std::vector<Diagnostic>& warnings) {
  const CameraDesc& cam = desc.camera;
  checkTransform(cam.toWorld, cam.loc, "camera");
  if (cam.type == CameraType::Perspective && !(cam.fovDeg > 0.0 && cam.fovDeg < 180.0)) {
    throw SceneError(cam.loc,
                     fmt::format("camera: field of view must be in (0, 180) degrees, got {}", cam.fovDeg));
  }
  if (cam.type == CameraType::Orthographic && !(cam.orthoHeight > 0.0 && std::isfinite(cam.orthoHeight))) {
    throw SceneError(cam.loc,
                     fmt::format("camera: orthographic height must be positive, got {}", cam.orthoHeight));
  }
  if (!(cam.nearClip >= 0.0 && std::isfinite(cam.nearClip))) {
    throw SceneError(cam.loc, fmt::format("camera: near clip must be finite and >= 0, got {}", cam.nearClip));
  }

  const FilmDesc& film = desc.film;
  if (film.width < 1 || film.height < 1) {
    throw SceneError(film.loc,
                     fmt::format("film: size must be at least 1 x 1, got {} x {}", film.width, film.height));
  }
  if (!(film.filterRadius > 0.0 && std::isfinite(film.filterRadius))) {
    throw SceneError(film.loc,
                     fmt::format("film: filter radius must be positive, got {}", film.filterRadius));
  }

  const RenderSettings& render = desc.render;
  if (render.spp < 1)
    throw SceneError(render.loc, fmt::format("render: spp must be at least 1, got {}", render.spp));
  if (render.mirrorDepth < 0) {
    throw SceneError(render.loc, fmt::format("render: max depth must be >= 0, got {}", render.mirrorDepth));
  }
  if (render.pathDepth && *render.pathDepth < 0) {
    throw SceneError(render.loc,
                     fmt::format("render: path depth must be >= 0 or unlimited, got {}", *render.pathDepth));
  }
  if (render.rrDepth < 1) {
    throw SceneError(render.loc, fmt::format("render: rr depth must be >= 1, got {}", render.rrDepth));
  }
  checkColor(render.ambient, false, render.loc, "render", "ambient");

  static const char* const kChannel[3] = {"red", "green", "blue"};
  for (const MaterialDesc& m : desc.materials) {
    const std::string who = "material '" + m.name + "'";
    checkColor(m.kd, true, m.loc, who, "kd");
    checkColor(m.ks, true, m.loc, who, "ks");
    checkColor(m.kr, true, m.loc, who, "kr");
    if (!(m.ns >= 0.0f && std::isfinite(m.ns))) {
      throw SceneError(m.loc, fmt::format("{}: ns must be finite and >= 0, got {}", who, m.ns));
    }
    if (!(m.metalTint >= 0.0f && m.metalTint <= 1.0f)) {
      throw SceneError(m.loc, fmt::format("{}: metal tint must be in [0, 1], got {}", who, m.metalTint));
    }
    if (!(m.nd > 0.0f && std::isfinite(m.nd))) {
      throw SceneError(m.loc, fmt::format("{}: nd must be finite and > 0, got {}", who, m.nd));
    }
    if (m.nd != 1.0f && maxComponent(m.kd) > 0.0f) {
      warnings.push_back({m.loc, fmt::format("{}: nd = {} is the text's non-physical Lambert exponent; it "
                                             "applies to lamps' direct light only (not to indirect light, "
                                             "the radiosity solve or the path tracer)",
                                             who, m.nd)});
    }
    if (m.model != SpecularModel::BlinnPhong && !(m.roughness > 0.0f && m.roughness <= 1.0f)) {
      throw SceneError(m.loc, fmt::format("{}: roughness must be in (0, 1], got {}", who, m.roughness));
    }
    if (m.fresnel == FresnelModel::Conductor) {
      for (int i = 0; i < 3; ++i) {
        if (!(m.eta[i] > 0.0f && std::isfinite(m.eta[i])) || !(m.k[i] >= 0.0f && std::isfinite(m.k[i]))) {
          throw SceneError(m.loc, fmt::format("{}: conductor needs eta > 0 and k >= 0, got eta {} and k {}",
                                              who, fmtRgb(m.eta), fmtRgb(m.k)));
        }
      }
    }
    if (m.glass != GlassType::None) {
      if (!(m.ior > 0.0f && std::isfinite(m.ior)))
        throw SceneError(m.loc, fmt::format("{}: glass needs a finite ior > 0, got {}", who, m.ior));
      checkColor(m.glassReflect, true, m.loc, who, "glass reflectance");
      checkColor(m.glassTransmit, true, m.loc, who, "glass transmittance");
      // Glass is two delta lobes that share the light by Fresnel; another lobe on top
      // would need a layering model radray does not have.
      if (maxComponent(m.kd) > 0.0f || maxComponent(m.ks) > 0.0f || maxComponent(m.kr) > 0.0f)
        throw SceneError(m.loc, who + ": glass cannot have kd, ks or kr (its lobes are Fresnel reflection and "
                                      "transmission)");
    }
    if (m.fresnel == FresnelModel::Schlick) checkColor(m.f0, true, m.loc, who, "f0");
    if (m.fresnel != FresnelModel::None && m.model == SpecularModel::BlinnPhong &&
        !(maxComponent(m.kr) > 0.0f)) {
      warnings.push_back({m.loc, who +
                                     ": its Fresnel term has no effect (it weights microfacet lobes and the "
                                     "mirror kr only; this material has neither)"});
    }
    // Schlick-weighted lobes reflect about f0 of k_s and k_r away from grazing angles.
    const Rgb fresnelScale = m.fresnel == FresnelModel::Schlick ? m.f0 : Rgb(1.0f);
    const Rgb sum = m.kd + (m.ks + m.kr) * fresnelScale;
    for (int i = 0; i < 3; ++i) {
      if (sum[i] > 1.0f + 1e-6f) {
        warnings.push_back(
            {m.loc, fmt::format("{}: kd + ks + kr = {} in the {} channel exceeds 1 (reflects more light "
                                "than it receives)",
                                who, sum[i], kChannel[i])});
        break;
      }
    }
  }

  for (size_t si = 0; si < desc.shapes.size(); ++si) {
    const ShapeDesc& s = desc.shapes[si];
    const std::string who = s.id.empty() ? "shape " + std::to_string(si) : "shape '" + s.id + "'";
    if (s.material < -1 || s.material >= static_cast<int>(desc.materials.size())) {
      throw SceneError(s.loc, fmt::format("{}: material index {} out of range ({} materials)", who,
                                          s.material, desc.materials.size()));
    }
    checkTransform(s.toWorld, s.loc, who);
    if (s.emission) checkColor(*s.emission, false, s.loc, who, "emission");
    if (!s.mesh) throw SceneError(s.loc, who + ": has no mesh");
    const TriMesh& mesh = *s.mesh;
    if (mesh.indices.empty()) throw SceneError(s.loc, who + ": mesh has no triangles");
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
      if (!isFinite(mesh.positions[v]))
        throw SceneError(s.loc, fmt::format("{}: vertex {} is not finite", who, v));
    }
    if (mesh.hasNormals()) {
      if (mesh.normals.size() != mesh.positions.size()) {
        throw SceneError(s.loc, fmt::format("{}: {} normals for {} vertices", who, mesh.normals.size(),
                                            mesh.positions.size()));
      }
      for (size_t v = 0; v < mesh.normals.size(); ++v) {
        const float len = glm::length(mesh.normals[v]);
        if (!(std::abs(len - 1.0f) < 1e-3f))
          throw SceneError(s.loc, fmt::format("{}: normal {} is not unit length", who, v));
      }
    }
    if (mesh.hasUvs()) {
      if (mesh.uvs.size() != mesh.positions.size()) {
        throw SceneError(
            s.loc, fmt::format("{}: {} uvs for {} vertices", who, mesh.uvs.size(), mesh.positions.size()));
      }
      for (size_t v = 0; v < mesh.uvs.size(); ++v) {
        if (!std::isfinite(mesh.uvs[v].x) || !std::isfinite(mesh.uvs[v].y)) {
          throw SceneError(s.loc, fmt::format("{}: uv {} is not finite", who, v));
        }
      }
    }
    for (size_t t = 0; t < mesh.indices.size(); ++t) {
      for (int k = 0; k < 3; ++k) {
        if (mesh.indices[t][k] >= mesh.positions.size()) {
          throw SceneError(s.loc, fmt::format("{}: triangle {} uses vertex {} of {}", who, t,
                                              mesh.indices[t][k], mesh.positions.size()));
        }
      }
    }
  }

  const EnvironmentDesc& env = desc.environment;
  if (env.type == EnvironmentType::Gradient) {
    checkColor(env.sky, false, env.loc, "environment", "sky");
    checkColor(env.ground, false, env.loc, "environment", "ground");
    if (!(std::abs(glm::length(env.up) - 1.0) < 1e-6))
      throw SceneError(env.loc, "environment: up must be a unit vector");
  } else if (env.type == EnvironmentType::Map) {
    if (!env.image) throw SceneError(env.loc, "environment: map has no image");
    if (!(env.scale >= 0.0f && std::isfinite(env.scale)))
      throw SceneError(env.loc, fmt::format("environment: scale must be finite and >= 0, got {}", env.scale));
    if (!finiteMatrix(env.toWorld)) throw SceneError(env.loc, "environment: transform is not finite");
  }

  for (size_t li = 0; li < desc.lights.size(); ++li) {
    const LightDesc& l = desc.lights[li];
    const std::string who = "light " + std::to_string(li);
    if (l.type == LightType::Directional) {
      checkColor(l.irradiance, false, l.loc, who, "irradiance");
    } else {
      if (!std::isfinite(l.position.x) || !std::isfinite(l.position.y) || !std::isfinite(l.position.z)) {
        throw SceneError(l.loc, who + ": position is not finite");
      }
      checkColor(l.intensity, false, l.loc, who, "intensity");
    }
    if (l.type != LightType::Point) {
      const double len = glm::length(l.direction);
      if (!(std::abs(len - 1.0) < 1e-6)) throw SceneError(l.loc, who + ": direction must be a unit vector");
    }
    if (l.type == LightType::Spot &&
        !(l.cutoffDeg > 0.0 && l.cutoffDeg <= 180.0 && l.falloffDeg >= 0.0 && l.falloffDeg <= l.cutoffDeg)) {
      throw SceneError(l.loc,
                       fmt::format("{}: spot angles need 0 <= falloff <= cutoff <= 180 and cutoff > 0, got "
                                   "falloff {} and cutoff {}",
                                   who, l.falloffDeg, l.cutoffDeg));
    }
  }
}

}  // namespace radray
