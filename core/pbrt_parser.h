// The pbrt-v4 scene language, read into a flat list of directives: tokens ('#' comments,
// quoted strings with escapes, brackets, bare words), each directive's positional
// arguments and its parameter list ("type name" value, or "type name" [values]), with
// Include and Import expanded where they stand. Every token keeps its file:line:column.
// The meaning of the directives is core/pbrt_loader.cpp's.
#pragma once

#include <string>
#include <vector>

#include "radray/error.h"

namespace radray::pbrt {

/// One parameter: `"float fov" [45]` is type "float", name "fov", numbers {45}.
struct Param {
  std::string type;  ///< as written, e.g. "float", "rgb", "point3", "spectrum"
  std::string name;
  SourceLoc loc;                     ///< the declaration string
  SourceLoc valueLoc;                ///< the first value
  std::vector<double> numbers;       ///< numeric values (integers are exact up to 2^53)
  std::vector<std::string> strings;  ///< string (and texture-name) values
  std::vector<bool> bools;
  mutable bool used = false;  ///< read by the scene builder

  size_t size() const { return numbers.size() + strings.size() + bools.size(); }
};

/// A positional argument: a number or a string (ActiveTransform's bare word is a string).
struct Arg {
  bool isString = false;
  double number = 0.0;
  std::string text;
  SourceLoc loc;
};

struct Directive {
  std::string name;  ///< "Shape", "Translate", ...
  SourceLoc loc;     ///< its first character
  std::vector<Arg> args;
  std::vector<Param> params;
};

/// Every directive name of pbrt-v4 (and pbrt-v3's WorldEnd), sorted.
const std::vector<std::string>& directiveNames();

/// Reads `path` and what it includes. Throws SceneError at the first malformed token.
std::vector<Directive> parseFile(const std::string& path);

}  // namespace radray::pbrt
