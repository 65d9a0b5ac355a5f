// Source positions of JSON text. nlohmann keeps none, so a second, minimal pass over the
// already validated text records where each value and key starts, in document order, and
// finds what nlohmann does not report: duplicate keys, and where a number overflowed.
#pragma once

#include <algorithm>
#include <string>
#include <vector>

#include "radray/error.h"

namespace radray::json {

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

/// The start offset of every value and every object key of `text` (JSON with // and /* */
/// comments that nlohmann accepted), in document order. Throws SceneError at `file`'s
/// line and column on a duplicate key, on nesting deeper than 256 levels and, with
/// `findOverflow`, at the first number that does not fit a double.
std::vector<size_t> walkPositions(const std::string& text, const std::string& file, const LineIndex& lines,
                                  bool findOverflow);

/// Where the token that nlohmann choked on begins. nlohmann gives the offset of the last
/// byte it read (`last`): the end of an unexpected token, or inside a malformed one.
size_t parseErrorOffset(const std::string& text, size_t last, bool lexerError);

}  // namespace radray::json
