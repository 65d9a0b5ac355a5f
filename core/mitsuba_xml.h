// The first pass of the Mitsuba 3 loader (core/mitsuba_loader.cpp): the scene's XML files
// read into a plain element tree, <include> expanded where it stands, <default> parameters
// and "$name" substituted, pre-2.0 files upgraded; and the text helpers both passes share.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/math.h"
#include "radray/error.h"

namespace radray::mitsuba {

namespace fs = std::filesystem;

std::string formatTriple(const DVec3& v);

/// Mitsuba's string::tokenize: commas and white space separate, empty tokens dropped.
std::vector<std::string> tokenize(std::string_view s);

std::string toLower(std::string s);

std::string trimmed(std::string_view s);

/// Parses a whole token as a finite double; `what` names the value for the message.
double parseNumber(std::string_view tok, const std::string& what, const SourceLoc& loc);

int64_t parseInteger(std::string_view tok, const std::string& what, const SourceLoc& loc);

/// Mitsuba's upgrade of pre-2.0 parameter names: "toWorld" -> "to_world", "intIOR" -> "int_ior".
std::string camelToSnake(std::string name);

struct XmlAttr {
  std::string name;
  std::string value;  // after "$name" substitution
  SourceLoc nameLoc;
  SourceLoc valueLoc;  // the first character inside the quotes
};

struct XmlElem {
  std::string tag;
  SourceLoc loc;
  fs::path dir;  // directory of the file the element came from
  std::vector<XmlAttr> attrs;
  std::vector<XmlElem> children;

  const XmlAttr* attr(std::string_view name) const {
    for (const XmlAttr& a : attrs) {
      if (a.name == name) return &a;
    }
    return nullptr;
  }
  std::string value(std::string_view name) const {
    const XmlAttr* a = attr(name);
    return a ? a->value : std::string();
  }
};

std::string unexpectedElement(const XmlElem& e, const std::string& where, std::vector<std::string> valid);

/// Checks an element's attributes: none outside `allowed`, all of `required` present and
/// not empty.
void checkAttributes(const XmlElem& e, std::initializer_list<std::string_view> allowed,
                     std::initializer_list<std::string_view> required);

/// The element tree of a scene file and where its files are looked for.
struct XmlScene {
  XmlElem scene;                     ///< the <scene> element
  fs::path mainDir;                  ///< the folder of the main scene file
  std::vector<fs::path> searchDirs;  ///< <path> elements' folders, in document order
};

/// Reads the scene file at `path` and every file it includes. Throws SceneError.
XmlScene readXmlScene(const std::string& path);

}  // namespace radray::mitsuba
