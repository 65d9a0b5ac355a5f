// The JSON document being read (radray's scene and views files): its text, every value's
// position, and typed accessors whose errors point at the value (Doc); one object of a
// known schema (Obj). Shared by core/json_loader.cpp and core/json_views.cpp.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/json_positions.h"
#include "core/scene_desc.h"
#include "core/text.h"

namespace radray::json {

using Json = nlohmann::ordered_json;

/// The JSON type of `v` as a message names it ("number", "integer", "array", ...).
const char* describeType(const Json& v);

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
    fail(v, unknownName(what, s, types ? "types" : "values", std::move(names)));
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
                    "unknown key '" + it.key() + "' in " + mWhat + "; valid keys: " + joinList(mSchema));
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

/// The text of the scene (or views) file at `path`; SceneError when it cannot be read.
std::string readSceneFile(const std::string& path);

/// Parses the text of `doc` (comments allowed) and indexes every value's position.
/// Throws SceneError at the fault of malformed JSON.
Json parseDocument(Doc& doc);

}  // namespace radray::json
