// The Mitsuba 3 loader's first pass (core/mitsuba_xml.h): pugixml, parsed in place so that
// every element and attribute keeps its byte offset, into a plain element tree.
#include "core/mitsuba_xml.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <pugixml.hpp>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/text.h"

namespace radray::mitsuba {

namespace {

/// Deeper <include> nesting than this is reported (Mitsuba's MI_XML_INCLUDE_MAX_RECURSION).
constexpr int kMaxIncludeDepth = 15;

/// One XML file, parsed in place so that names and values point into `mBuffer`.
class SourceFile {
 public:
  SourceFile(std::string path, std::string text) : mPath(std::move(path)), mText(std::move(text)) {
    mBuffer.assign(mText.begin(), mText.end());
    mLineStarts.push_back(0);
    for (size_t i = 0; i < mText.size(); ++i) {
      if (mText[i] == '\n') mLineStarts.push_back(i + 1);
    }
    mDir = fs::path(mPath).parent_path();
  }

  const std::string& path() const { return mPath; }
  const fs::path& dir() const { return mDir; }

  /// Parses; a malformed file is a SceneError at the offset pugixml stopped at.
  void parse() {
    const pugi::xml_parse_result r =
        mDoc.load_buffer_inplace(mBuffer.data(), mBuffer.size(), pugi::parse_default, pugi::encoding_auto);
    if (!r)
      throw SceneError(at(static_cast<size_t>(std::max<ptrdiff_t>(r.offset, 0))),
                       std::string("invalid XML: ") + r.description());
  }

  pugi::xml_node root() const { return mDoc.document_element(); }

  /// 1-based line and column (columns count UTF-8 code points) of a byte offset.
  SourceLoc at(size_t offset) const {
    offset = std::min(offset, mText.size());
    const auto it = std::upper_bound(mLineStarts.begin(), mLineStarts.end(), offset);
    const size_t line = static_cast<size_t>(it - mLineStarts.begin());
    int col = 1;
    size_t start = mLineStarts[line - 1];
    if (line == 1 && mText.compare(0, 3, "\xEF\xBB\xBF") == 0)
      start = std::min<size_t>(3, offset);  // UTF-8 BOM
    for (size_t i = start; i < offset; ++i) {
      if ((static_cast<unsigned char>(mText[i]) & 0xC0) != 0x80) ++col;
    }
    return SourceLoc{mPath, static_cast<int>(line), col};
  }

  /// Location of a pointer into the parse buffer (file only, when it is not one).
  SourceLoc at(const char* p) const {
    if (p == nullptr || p < mBuffer.data() || p > mBuffer.data() + mBuffer.size())
      return SourceLoc{mPath, 0, 0};
    return at(static_cast<size_t>(p - mBuffer.data()));
  }

  /// Location of an element: its '<'.
  SourceLoc of(const pugi::xml_node& n) const {
    const char* name = n.name();
    if (name >= mBuffer.data() && name <= mBuffer.data() + mBuffer.size()) {
      size_t off = static_cast<size_t>(name - mBuffer.data());
      if (off > 0 && mText[off - 1] == '<') --off;
      return at(off);
    }
    return SourceLoc{mPath, 0, 0};
  }

  /// Location of the first non-blank character of a text node.
  SourceLoc ofText(const pugi::xml_node& n) const {
    const char* v = n.value();
    if (v >= mBuffer.data() && v < mBuffer.data() + mBuffer.size()) {
      size_t off = static_cast<size_t>(v - mBuffer.data());
      while (off < mText.size() && std::isspace(static_cast<unsigned char>(mText[off]))) ++off;
      return at(off);
    }
    return SourceLoc{mPath, 0, 0};
  }

 private:
  std::string mPath;
  fs::path mDir;
  std::string mText;          // the file as read, for positions
  std::vector<char> mBuffer;  // pugixml's in-place copy; outlives mDoc (declared first)
  std::vector<size_t> mLineStarts;
  pugi::xml_document mDoc;
};

/// Every tag Mitsuba 3 knows, so that an unsupported one is told apart from a typo.
const std::set<std::string, std::less<>>& mitsubaTags() {
  static const std::set<std::string, std::less<>> tags = {
      "boolean",   "integer",   "float",   "string",     "point",   "vector", "spectrum", "rgb",
      "transform", "translate", "matrix",  "rotate",     "scale",   "lookat", "ref",      "include",
      "alias",     "default",   "path",    "scene",      "shape",   "bsdf",   "emitter",  "sensor",
      "film",      "rfilter",   "sampler", "integrator", "texture", "medium", "phase",    "volume"};
  return tags;
}

/// Reads the main file and its includes into one element tree.
class TreeReader {
 public:
  XmlElem readScene(const std::string& path) {
    mMainDir = fs::path(path).parent_path();
    SourceFile& f = load(path, nullptr);
    const pugi::xml_node root = f.root();
    XmlElem scene = makeElement(f, root, false, nullptr);
    if (scene.tag != "scene") {
      throw SceneError(scene.loc, "root element must be <scene>, not <" + scene.tag + ">", scene.tag);
    }
    checkAttributes(scene, {"version"}, {"version"});
    const bool upgrade = needsUpgrade(*scene.attr("version"));
    mIncludeStack.push_back(canonical(path));
    readChildren(f, root, scene, upgrade, 0);
    return scene;
  }

  const std::vector<fs::path>& searchDirs() const { return mSearchDirs; }
  const fs::path& mainDir() const { return mMainDir; }

 private:
  static std::string canonical(const std::string& p) {
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(fs::path(p), ec);
    return ec ? fs::path(p).lexically_normal().string() : c.string();
  }

  SourceFile& load(const std::string& path, const SourceLoc* includedAt) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      if (includedAt) throw SceneError(*includedAt, "cannot read included file " + quote(path), path);
      throw SceneError(SourceLoc{path, 0, 0}, "cannot read scene file", path);
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    mFiles.emplace_back(path, ss.str());
    SourceFile& f = mFiles.back();
    f.parse();
    return f;
  }

  /// Mitsuba's version check: three numbers; before 2.0.0 the tree is upgraded.
  static bool needsUpgrade(const XmlAttr& version) {
    std::vector<std::string> parts;
    std::string cur;
    for (char c : version.value) {
      if (c == '.' || c == ' ') {
        if (!cur.empty()) parts.push_back(cur);
        cur.clear();
      } else {
        cur += c;
      }
    }
    if (!cur.empty()) parts.push_back(cur);
    int nums[3] = {0, 0, 0};
    bool ok = parts.size() == 3;
    for (size_t i = 0; ok && i < 3; ++i) {
      const auto r = std::from_chars(parts[i].data(), parts[i].data() + parts[i].size(), nums[i]);
      ok = r.ec == std::errc() && r.ptr == parts[i].data() + parts[i].size() && nums[i] >= 0;
    }
    if (!ok) {
      throw SceneError(version.valueLoc,
                       "invalid version " + quote(version.value) + " in <scene>; expected major.minor.patch",
                       version.value);
    }
    return nums[0] < 2;
  }

  /// Replaces every "$name" by its <default> value, the longest defined name first (as
  /// Mitsuba does); a "$" that names no parameter is an error.
  std::string substitute(const std::string& v, const SourceLoc& loc) const {
    if (v.find('$') == std::string::npos) return v;
    std::string out;
    for (size_t i = 0; i < v.size();) {
      if (v[i] != '$') {
        out += v[i++];
        continue;
      }
      const std::pair<std::string, std::string>* best = nullptr;
      for (const auto& p : mParams) {
        if (v.compare(i + 1, p.first.size(), p.first) == 0 &&
            (!best || p.first.size() > best->first.size())) {
          best = &p;
        }
      }
      if (!best) {
        size_t j = i + 1;
        while (j < v.size() && (std::isalnum(static_cast<unsigned char>(v[j])) || v[j] == '_')) ++j;
        const std::string name = v.substr(i, j - i);
        std::vector<std::string> defined;
        for (const auto& p : mParams) defined.push_back(p.first);
        throw SceneError(loc,
                         "undefined parameter " + quote(name) +
                             "; parameters defined with <default>: " + joinSorted(defined),
                         name);
      }
      out += best->second;
      i += 1 + best->first.size();
    }
    return out;
  }

  XmlElem makeElement(const SourceFile& f, const pugi::xml_node& n, bool upgrade, const XmlElem* parent) {
    XmlElem e;
    e.tag = n.name();
    if (upgrade && e.tag == "lookAt") e.tag = "lookat";
    e.loc = f.of(n);
    e.dir = f.dir();
    for (pugi::xml_attribute a = n.first_attribute(); a; a = a.next_attribute()) {
      XmlAttr x;
      x.name = a.name();
      x.nameLoc = f.at(a.name());
      x.valueLoc = f.at(a.value());
      if (x.valueLoc.line == 0) x.valueLoc = e.loc;
      if (x.nameLoc.line == 0) x.nameLoc = e.loc;
      x.value = substitute(a.value(), x.valueLoc);
      if (upgrade && x.name == "name" && e.tag != "default") {
        x.value = camelToSnake(x.value);
        if (x.value == "diffuse_reflectance" && parent && parent->tag == "bsdf" &&
            parent->value("type") == "diffuse") {
          x.value = "reflectance";
        }
      }
      e.attrs.push_back(std::move(x));
    }
    return e;
  }

  void readChildren(SourceFile& f, const pugi::xml_node& node, XmlElem& parent, bool upgrade, int depth) {
    for (pugi::xml_node c = node.first_child(); c; c = c.next_sibling()) {
      if (c.type() == pugi::node_pcdata || c.type() == pugi::node_cdata) {
        std::string text = trimmed(c.value());
        if (text.empty()) continue;
        if (text.size() > 24) text = text.substr(0, 24) + "...";
        throw SceneError(f.ofText(c), "unexpected text " + quote(text) + " in <" + parent.tag + ">", text);
      }
      if (c.type() != pugi::node_element) continue;  // comments, processing instructions
      XmlElem e = makeElement(f, c, upgrade, &parent);
      if (e.tag == "default") {
        checkAttributes(e, {"name", "value"}, {"name"});
        if (!e.attr("value")) throw SceneError(e.loc, "missing attribute 'value' in <default>");
        const std::string name = trimmed(e.value("name"));
        const bool known =
            std::any_of(mParams.begin(), mParams.end(), [&](const auto& p) { return p.first == name; });
        if (!known) mParams.emplace_back(name, e.value("value"));  // the first definition wins
      } else if (e.tag == "include") {
        include(f, e, parent, depth);
      } else if (e.tag == "path") {
        checkAttributes(e, {"value"}, {"value"});
        fs::path dir(e.value("value"));
        if (dir.is_relative()) dir = f.dir() / dir;
        if (!fs::is_directory(dir)) {
          throw SceneError(e.attr("value")->valueLoc, "folder " + quote(e.value("value")) + " not found",
                           e.value("value"));
        }
        mSearchDirs.push_back(dir);
      } else {
        readChildren(f, c, e, upgrade, depth);
        parent.children.push_back(std::move(e));
      }
    }
  }

  /// Resolves a relative file name: the including file's folder, then the main scene's,
  /// then the <path> folders. Empty when none has it.
  fs::path resolve(const fs::path& name, const fs::path& fromDir) const {
    if (name.is_absolute()) return fs::exists(name) ? name : fs::path();
    std::vector<fs::path> dirs{fromDir, mMainDir};
    dirs.insert(dirs.end(), mSearchDirs.begin(), mSearchDirs.end());
    for (const fs::path& d : dirs) {
      const fs::path p = (d / name).lexically_normal();
      if (fs::exists(p)) return p;
    }
    return {};
  }

  void include(const SourceFile& from, const XmlElem& e, XmlElem& parent, int depth) {
    checkAttributes(e, {"filename"}, {"filename"});
    const XmlAttr& fa = *e.attr("filename");
    const fs::path path = resolve(fs::path(fa.value), from.dir());
    if (path.empty())
      throw SceneError(fa.valueLoc, "included file " + quote(fa.value) + " not found", fa.value);
    if (depth + 1 > kMaxIncludeDepth) {
      throw SceneError(e.loc, "<include> nested deeper than " + std::to_string(kMaxIncludeDepth) + " levels");
    }
    const std::string canon = canonical(path.string());
    if (std::find(mIncludeStack.begin(), mIncludeStack.end(), canon) != mIncludeStack.end()) {
      throw SceneError(fa.valueLoc, "include cycle: " + quote(fa.value) + " is already being read", fa.value);
    }
    SourceFile& f = load(path.string(), &e.loc);
    const pugi::xml_node root = f.root();
    mIncludeStack.push_back(canon);
    if (std::string_view(root.name()) == "scene") {
      // An included <scene>: its children stand where the <include> was.
      XmlElem scene = makeElement(f, root, false, nullptr);
      checkAttributes(scene, {"version"}, {});
      const bool upgrade = scene.attr("version") ? needsUpgrade(*scene.attr("version")) : false;
      readChildren(f, root, parent, upgrade, depth + 1);
    } else {
      // Any other root element is one element in place of the <include>.
      XmlElem one = makeElement(f, root, false, &parent);
      readChildren(f, root, one, false, depth + 1);
      parent.children.push_back(std::move(one));
    }
    mIncludeStack.pop_back();
  }

  std::deque<SourceFile> mFiles;  // stable addresses
  std::vector<std::pair<std::string, std::string>> mParams;
  std::vector<fs::path> mSearchDirs;
  std::vector<std::string> mIncludeStack;
  fs::path mMainDir;
};

}  // namespace

std::string formatTriple(const DVec3& v) {
  return "(" + formatNumber(v.x) + ", " + formatNumber(v.y) + ", " + formatNumber(v.z) + ")";
}

/// Mitsuba's string::tokenize: commas and white space separate, empty tokens dropped.
std::vector<std::string> tokenize(std::string_view s) {
  std::vector<std::string> out;
  size_t i = 0;
  const auto isDelim = [](char c) { return c == ',' || c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  while (i < s.size()) {
    while (i < s.size() && isDelim(s[i])) ++i;
    size_t j = i;
    while (j < s.size() && !isDelim(s[j])) ++j;
    if (j > i) out.emplace_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::string toLower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trimmed(std::string_view s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return std::string(s.substr(b, e - b));
}

/// Parses a whole token as a finite double; `what` names the value for the message.
double parseNumber(std::string_view tok, const std::string& what, const SourceLoc& loc) {
  const std::string t = trimmed(tok);
  std::string_view s = t;
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  const bool whole = !s.empty() && r.ptr == s.data() + s.size();
  if (!whole || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) {
    throw SceneError(loc, what + ": expected a number, got " + quote(tok), std::string(tok));
  }
  if (r.ec == std::errc::result_out_of_range) {
    // Underflow (a negative exponent) is a zero; overflow is not a finite number.
    const size_t e = s.find_first_of("eE");
    if (e != std::string_view::npos && e + 1 < s.size() && s[e + 1] == '-') return 0.0;
    v = HUGE_VAL;
  }
  if (!std::isfinite(v))
    throw SceneError(loc, what + ": " + quote(tok) + " is not a finite number", std::string(tok));
  return v;
}

int64_t parseInteger(std::string_view tok, const std::string& what, const SourceLoc& loc) {
  const std::string t = trimmed(tok);
  std::string_view s = t;
  if (s.size() > 1 && s[0] == '+' && s[1] != '-') s.remove_prefix(1);
  int64_t v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || r.ec != std::errc() || r.ptr != s.data() + s.size()) {
    throw SceneError(loc, what + ": expected an integer, got " + quote(tok), std::string(tok));
  }
  return v;
}

/// Mitsuba's upgrade of pre-2.0 parameter names: "toWorld" -> "to_world", "intIOR" -> "int_ior".
std::string camelToSnake(std::string name) {
  for (size_t i = 0; i + 1 < name.size(); ++i) {
    if (std::islower(static_cast<unsigned char>(name[i])) &&
        std::isupper(static_cast<unsigned char>(name[i + 1]))) {
      name.insert(i + 1, "_");
      i += 2;
      while (i < name.size() && std::isupper(static_cast<unsigned char>(name[i]))) {
        name[i] = static_cast<char>(std::tolower(static_cast<unsigned char>(name[i])));
        ++i;
      }
    }
  }
  return name;
}

std::string unexpectedElement(const XmlElem& e, const std::string& where, std::vector<std::string> valid) {
  const bool known = mitsubaTags().count(e.tag) > 0;
  return std::string(known ? "unsupported" : "unknown") + " element " + quote(e.tag) + " in " + where +
         "; valid elements: " + joinSorted(std::move(valid));
}

/// Checks an element's attributes: none outside `allowed`, all of `required` present and
/// not empty.
void checkAttributes(const XmlElem& e, std::initializer_list<std::string_view> allowed,
                     std::initializer_list<std::string_view> required) {
  for (const XmlAttr& a : e.attrs) {
    if (std::find(allowed.begin(), allowed.end(), a.name) == allowed.end()) {
      std::vector<std::string> names(allowed.begin(), allowed.end());
      throw SceneError(a.nameLoc,
                       "unexpected attribute " + quote(a.name) + " in <" + e.tag +
                           ">; valid attributes: " + joinSorted(names),
                       a.name);
    }
  }
  for (std::string_view r : required) {
    const XmlAttr* a = e.attr(r);
    if (a == nullptr) throw SceneError(e.loc, "missing attribute " + quote(r) + " in <" + e.tag + ">");
    if (trimmed(a->value).empty()) {
      throw SceneError(a->valueLoc, "empty attribute " + quote(r) + " in <" + e.tag + ">");
    }
  }
}

XmlScene readXmlScene(const std::string& path) {
  TreeReader reader;
  XmlScene xml;
  xml.scene = reader.readScene(path);
  xml.mainDir = reader.mainDir();
  xml.searchDirs = reader.searchDirs();
  return xml;
}

}  // namespace radray::mitsuba
