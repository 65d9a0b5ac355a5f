// The JSON position walker (core/json_positions.h): a minimal second lexer over text that
// nlohmann already accepted.
#include "core/json_positions.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <map>

namespace radray::json {

namespace {

constexpr int kMaxDepth = 256;  // nesting limit of the position index (and of any sane scene)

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

}  // namespace

std::vector<size_t> walkPositions(const std::string& text, const std::string& file, const LineIndex& lines,
                                  bool findOverflow) {
  PositionWalker walker(text, file, lines);
  walker.walk(findOverflow);
  return walker.offsets();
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

}  // namespace radray::json
