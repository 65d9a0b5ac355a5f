// pbrt-v4 tokens, directives and parameter lists (core/pbrt_parser.h).
#include "core/pbrt_parser.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "core/text.h"

namespace radray::pbrt {

namespace {

namespace fs = std::filesystem;

/// Deeper Include / Import nesting than this is reported (a cycle otherwise recurses).
constexpr int kMaxIncludeDepth = 32;

enum class TokKind { Word, String, Open, Close, End };

struct Token {
  TokKind kind = TokKind::End;
  std::string text;  // a string's contents without quotes and with escapes resolved
  SourceLoc loc;
};

/// Splits one file into tokens; positions count lines and UTF-8 code points from 1.
class Tokenizer {
 public:
  Tokenizer(std::string path, std::string text) : mPath(std::move(path)), mText(std::move(text)) {
    if (mText.compare(0, 3, "\xEF\xBB\xBF") == 0) mPos = 3;  // UTF-8 byte order mark
  }

  const std::string& path() const { return mPath; }

  const Token& peek() {
    if (!mHave) {
      mNext = read();
      mHave = true;
    }
    return mNext;
  }

  Token take() {
    peek();
    mHave = false;
    return std::move(mNext);
  }

 private:
  SourceLoc here() const { return SourceLoc{mPath, mLine, mColumn}; }

  void advance() {
    const unsigned char c = static_cast<unsigned char>(mText[mPos++]);
    if (c == '\n') {
      ++mLine;
      mColumn = 1;
    } else if ((c & 0xC0) != 0x80) {
      ++mColumn;  // columns count code points: UTF-8 continuation bytes add nothing
    }
  }

  static bool isDelimiter(char c) {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v' || c == '"' ||
           c == '[' || c == ']' || c == '#';
  }

  Token read() {
    for (;;) {
      while (mPos < mText.size() && std::isspace(static_cast<unsigned char>(mText[mPos]))) advance();
      if (mPos < mText.size() && mText[mPos] == '#') {
        while (mPos < mText.size() && mText[mPos] != '\n') advance();
        continue;
      }
      break;
    }
    Token t;
    t.loc = here();
    if (mPos >= mText.size()) return t;  // End
    const char c = mText[mPos];
    if (c == '[' || c == ']') {
      advance();
      t.kind = c == '[' ? TokKind::Open : TokKind::Close;
      t.text = std::string(1, c);
      return t;
    }
    if (c == '"') {
      advance();
      t.kind = TokKind::String;
      for (;;) {
        if (mPos >= mText.size()) throw SceneError(t.loc, "unterminated string");
        const char d = mText[mPos];
        if (d == '"') {
          advance();
          break;
        }
        if (d == '\n') throw SceneError(t.loc, "newline in string (a string ends on its line)");
        if (d == '\\') {
          const SourceLoc escLoc = here();
          advance();
          if (mPos >= mText.size()) throw SceneError(t.loc, "unterminated string");
          const char e = mText[mPos];
          advance();
          switch (e) {
            case 'n':
              t.text += '\n';
              break;
            case 't':
              t.text += '\t';
              break;
            case 'r':
              t.text += '\r';
              break;
            case 'b':
              t.text += '\b';
              break;
            case 'f':
              t.text += '\f';
              break;
            case '\\':
              t.text += '\\';
              break;
            case '\'':
              t.text += '\'';
              break;
            case '"':
              t.text += '"';
              break;
            default:
              throw SceneError(escLoc, "unknown escape '\\" + std::string(1, e) + "' in string");
          }
          continue;
        }
        t.text += d;
        advance();
      }
      return t;
    }
    t.kind = TokKind::Word;
    while (mPos < mText.size() && !isDelimiter(mText[mPos])) {
      t.text += mText[mPos];
      advance();
    }
    return t;
  }

  std::string mPath;
  std::string mText;
  size_t mPos = 0;
  int mLine = 1;
  int mColumn = 1;
  Token mNext;
  bool mHave = false;
};

/// A whole token as a finite number.
double toNumber(const Token& t, const std::string& what) {
  std::string_view s = t.text;
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  double v = 0.0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v, std::chars_format::general);
  const bool whole = !s.empty() && r.ptr == s.data() + s.size();
  if (!whole || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) {
    throw SceneError(t.loc, what + ": expected a number, got " + quote(t.text), t.text);
  }
  if (r.ec == std::errc::result_out_of_range) {
    const size_t e = s.find_first_of("eE");
    if (e != std::string_view::npos && e + 1 < s.size() && s[e + 1] == '-') return 0.0;  // underflow
    v = HUGE_VAL;
  }
  if (!std::isfinite(v))
    throw SceneError(t.loc, what + ": " + quote(t.text) + " is not a finite number", t.text);
  return v;
}

const char* describe(const Token& t) {
  switch (t.kind) {
    case TokKind::Word:
      return "a word";
    case TokKind::String:
      return "a string";
    case TokKind::Open:
      return "'['";
    case TokKind::Close:
      return "']'";
    case TokKind::End:
      return "the end of the file";
  }
  return "?";
}

/// What a directive takes before its parameter list.
enum class Shape {
  None,          // WorldBegin
  Numbers,       // Translate x y z (count fixed; Transform's 16 may be bracketed)
  String,        // NamedMaterial "name"
  Word,          // ActiveTransform StartTime
  OneOrTwo,      // MediumInterface "inside" ["outside"]
  StringParams,  // Shape "type" params...
  Texture,       // Texture "name" "type" "class" params...
  Params,        // Option params...
};

struct Signature {
  const char* name;
  Shape shape;
  int count;  // Numbers: how many
};

constexpr Signature kSignatures[] = {
    {"AttributeBegin", Shape::None, 0},
    {"AttributeEnd", Shape::None, 0},
    {"TransformBegin", Shape::None, 0},
    {"TransformEnd", Shape::None, 0},
    {"WorldBegin", Shape::None, 0},
    {"WorldEnd", Shape::None, 0},
    {"ReverseOrientation", Shape::None, 0},
    {"ObjectEnd", Shape::None, 0},
    {"Identity", Shape::None, 0},
    {"Translate", Shape::Numbers, 3},
    {"Scale", Shape::Numbers, 3},
    {"Rotate", Shape::Numbers, 4},
    {"LookAt", Shape::Numbers, 9},
    {"Transform", Shape::Numbers, 16},
    {"ConcatTransform", Shape::Numbers, 16},
    {"TransformTimes", Shape::Numbers, 2},
    {"CoordinateSystem", Shape::String, 0},
    {"CoordSysTransform", Shape::String, 0},
    {"NamedMaterial", Shape::String, 0},
    {"ObjectBegin", Shape::String, 0},
    {"ObjectInstance", Shape::String, 0},
    {"Include", Shape::String, 0},
    {"Import", Shape::String, 0},
    {"ColorSpace", Shape::String, 0},
    {"ActiveTransform", Shape::Word, 0},
    {"MediumInterface", Shape::OneOrTwo, 0},
    {"Shape", Shape::StringParams, 0},
    {"Material", Shape::StringParams, 0},
    {"LightSource", Shape::StringParams, 0},
    {"AreaLightSource", Shape::StringParams, 0},
    {"Camera", Shape::StringParams, 0},
    {"Film", Shape::StringParams, 0},
    {"Sampler", Shape::StringParams, 0},
    {"PixelFilter", Shape::StringParams, 0},
    {"Integrator", Shape::StringParams, 0},
    {"Accelerator", Shape::StringParams, 0},
    {"MakeNamedMaterial", Shape::StringParams, 0},
    {"MakeNamedMedium", Shape::StringParams, 0},
    {"Attribute", Shape::StringParams, 0},
    {"Texture", Shape::Texture, 0},
    {"Option", Shape::Params, 0},
};

const Signature* findSignature(const std::string& name) {
  for (const Signature& s : kSignatures) {
    if (name == s.name) return &s;
  }
  return nullptr;
}

/// The parameter types pbrt-v4 knows (and pbrt-v3's "color", "point", "vector", "normal").
const std::vector<std::string>& paramTypes() {
  static const std::vector<std::string> types = {
      "blackbody", "bool", "color",    "float",  "integer", "normal", "normal3", "point",  "point2",
      "point3",    "rgb",  "spectrum", "string", "texture", "vector", "vector2", "vector3"};
  return types;
}

class Parser {
 public:
  std::vector<Directive> run(const std::string& path) {
    readFile(path, nullptr, 0);
    return std::move(mOut);
  }

 private:
  static std::string canonical(const std::string& p) {
    std::error_code ec;
    const fs::path c = fs::weakly_canonical(fs::path(p), ec);
    return ec ? fs::path(p).lexically_normal().string() : c.string();
  }

  void readFile(const std::string& path, const Arg* includedAt, int depth) {
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      if (includedAt)
        throw SceneError(includedAt->loc, "cannot read included file " + quote(includedAt->text),
                         includedAt->text);
      throw SceneError(SourceLoc{path, 0, 0}, "cannot read scene file", path);
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    const std::string canon = canonical(path);
    mStack.push_back(canon);
    Tokenizer tok(path, ss.str());
    const fs::path dir = fs::path(path).parent_path();
    for (;;) {
      Token t = tok.take();
      if (t.kind == TokKind::End) break;
      if (t.kind != TokKind::Word) {
        throw SceneError(t.loc,
                         "expected a directive, got " + std::string(describe(t)) +
                             (t.kind == TokKind::String ? " " + quote(t.text) : std::string()),
                         t.text);
      }
      const Signature* sig = findSignature(t.text);
      if (!sig) {
        throw SceneError(t.loc, unknownName("directive", t.text, "directives", directiveNames()), t.text);
      }
      Directive d;
      d.name = t.text;
      d.loc = t.loc;
      readArgs(tok, *sig, d);
      if (d.name == "Include" || d.name == "Import") {
        include(d, dir, depth);
        continue;
      }
      mOut.push_back(std::move(d));
    }
    mStack.pop_back();
  }

  void include(const Directive& d, const fs::path& dir, int depth) {
    const Arg& a = d.args[0];
    fs::path p(a.text);
    // pbrt resolves relative names against the directory of the main file (its "search
    // directory"); radray then tries the including file's own directory.
    std::vector<fs::path> candidates;
    if (p.is_relative()) {
      candidates.push_back(mMainDir / p);
      candidates.push_back(dir / p);
    } else {
      candidates.push_back(p);
    }
    fs::path found;
    for (const fs::path& c : candidates) {
      if (fs::is_regular_file(c)) {
        found = c.lexically_normal();
        break;
      }
    }
    if (found.empty()) throw SceneError(a.loc, "included file " + quote(a.text) + " not found", a.text);
    if (depth + 1 > kMaxIncludeDepth)
      throw SceneError(d.loc, d.name + " nested deeper than " + std::to_string(kMaxIncludeDepth) + " levels");
    const std::string canon = canonical(found.string());
    if (std::find(mStack.begin(), mStack.end(), canon) != mStack.end())
      throw SceneError(a.loc, "include cycle: " + quote(a.text) + " is already being read", a.text);
    readFile(found.string(), &a, depth + 1);
  }

  static Arg stringArg(Tokenizer& tok, const Directive& d, const char* what) {
    Token t = tok.take();
    if (t.kind != TokKind::String) {
      throw SceneError(t.loc, d.name + ": expected " + what + " (a quoted string), got " + describe(t),
                       t.text);
    }
    Arg a;
    a.isString = true;
    a.text = std::move(t.text);
    a.loc = t.loc;
    return a;
  }

  void readArgs(Tokenizer& tok, const Signature& sig, Directive& d) {
    switch (sig.shape) {
      case Shape::None:
        break;
      case Shape::Numbers: {
        const bool bracket = tok.peek().kind == TokKind::Open;
        if (bracket) tok.take();
        for (int i = 0; i < sig.count; ++i) {
          Token t = tok.take();
          if (t.kind != TokKind::Word || findSignature(t.text)) {
            throw SceneError(t.loc,
                             d.name + " needs " + std::to_string(sig.count) + " numbers, got " +
                                 std::to_string(i) + " before " +
                                 (t.kind == TokKind::Word ? quote(t.text) : std::string(describe(t))),
                             t.text);
          }
          Arg a;
          a.number = toNumber(t, d.name);
          a.loc = t.loc;
          d.args.push_back(std::move(a));
        }
        if (bracket) {
          Token t = tok.take();
          if (t.kind != TokKind::Close)
            throw SceneError(
                t.loc, d.name + " needs exactly " + std::to_string(sig.count) + " numbers in [ ]", t.text);
        }
        break;
      }
      case Shape::String:
        d.args.push_back(stringArg(tok, d, "a name"));
        break;
      case Shape::Word: {
        Token t = tok.take();
        if (t.kind != TokKind::Word && t.kind != TokKind::String)
          throw SceneError(t.loc, d.name + ": expected StartTime, EndTime or All, got " + describe(t),
                           t.text);
        Arg a;
        a.isString = true;
        a.text = t.text;
        a.loc = t.loc;
        d.args.push_back(std::move(a));
        break;
      }
      case Shape::OneOrTwo:
        d.args.push_back(stringArg(tok, d, "a medium name"));
        if (tok.peek().kind == TokKind::String) d.args.push_back(stringArg(tok, d, "a medium name"));
        break;
      case Shape::StringParams:
        d.args.push_back(stringArg(tok, d, "a type name"));
        readParams(tok, d);
        break;
      case Shape::Texture:
        d.args.push_back(stringArg(tok, d, "the texture's name"));
        d.args.push_back(stringArg(tok, d, "the texture's type (\"float\" or \"spectrum\")"));
        d.args.push_back(stringArg(tok, d, "the texture's class"));
        readParams(tok, d);
        break;
      case Shape::Params:
        readParams(tok, d);
        break;
    }
  }

  static void addValue(const Token& t, Param& p, const Directive& d) {
    const std::string what = "parameter " + quote(p.name) + " of " + d.name;
    const bool wantString = p.type == "string" || p.type == "texture";
    const bool wantBool = p.type == "bool";
    if (t.kind != TokKind::Word && t.kind != TokKind::String)
      throw SceneError(t.loc, what + ": expected a value, got " + describe(t), t.text);
    if (wantBool) {
      if (t.text != "true" && t.text != "false")
        throw SceneError(t.loc, what + ": expected true or false, got " + quote(t.text), t.text);
      p.bools.push_back(t.text == "true");
    } else if (wantString || (p.type == "spectrum" && t.kind == TokKind::String)) {
      if (t.kind != TokKind::String)
        throw SceneError(t.loc, what + ": expected a quoted string, got " + quote(t.text), t.text);
      p.strings.push_back(t.text);
    } else {
      if (t.kind == TokKind::String)
        throw SceneError(t.loc, what + ": expected a number, got the string " + quote(t.text), t.text);
      p.numbers.push_back(toNumber(t, what));
    }
    if (!p.strings.empty() && !p.numbers.empty())
      throw SceneError(t.loc, what + ": mixes numbers and strings", t.text);
  }

  static void readParams(Tokenizer& tok, Directive& d) {
    while (tok.peek().kind == TokKind::String) {
      Token decl = tok.take();
      Param p;
      p.loc = decl.loc;
      std::istringstream words(decl.text);
      std::string extra;
      words >> p.type >> p.name >> extra;
      if (p.type.empty() || p.name.empty() || !extra.empty()) {
        throw SceneError(decl.loc,
                         "malformed parameter declaration " + quote(decl.text) + " (expected \"type name\")",
                         decl.text);
      }
      const auto& types = paramTypes();
      if (std::find(types.begin(), types.end(), p.type) == types.end()) {
        throw SceneError(decl.loc,
                         "unknown parameter type " + quote(p.type) + " in " + quote(decl.text) +
                             "; valid types: " + joinList(types),
                         p.type);
      }
      for (const Param& q : d.params) {
        if (q.name == p.name)
          throw SceneError(decl.loc,
                           "parameter " + quote(p.name) + " of " + d.name + " is given twice (first at " +
                               q.loc.str() + ")",
                           p.name);
      }
      const Token& next = tok.peek();
      p.valueLoc = next.loc;
      if (next.kind == TokKind::Open) {
        tok.take();
        for (;;) {
          Token v = tok.take();
          if (v.kind == TokKind::Close) break;
          if (v.kind == TokKind::End || v.kind == TokKind::Open)
            throw SceneError(
                v.loc, "parameter " + quote(p.name) + " of " + d.name + ": expected ']', got " + describe(v),
                v.text);
          addValue(v, p, d);
        }
      } else {
        Token v = tok.take();
        if (v.kind == TokKind::End)
          throw SceneError(v.loc, "parameter " + quote(p.name) + " of " + d.name + " has no value");
        addValue(v, p, d);
      }
      if (p.size() == 0)
        throw SceneError(p.valueLoc, "parameter " + quote(p.name) + " of " + d.name + " has no value");
      d.params.push_back(std::move(p));
    }
  }

  std::vector<Directive> mOut;
  std::vector<std::string> mStack;

 public:
  fs::path mMainDir;
};

}  // namespace

const std::vector<std::string>& directiveNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const Signature& s : kSignatures) n.emplace_back(s.name);
    std::sort(n.begin(), n.end());
    return n;
  }();
  return names;
}

std::vector<Directive> parseFile(const std::string& path) {
  Parser p;
  p.mMainDir = fs::path(path).parent_path();
  return p.run(path);
}

}  // namespace radray::pbrt
