// The Mitsuba 3 loader's second pass, its reading half: a plugin element's parameters
// (<float>, <rgb>, <transform>, ...), each read once, and its nested plugins; a parameter
// nobody read becomes a warning. What they mean is core/mitsuba_loader.cpp's.
#pragma once

#include <algorithm>
#include <string>
#include <string_view>
#include <vector>

#include "core/mitsuba_xml.h"
#include "core/scene_desc.h"
#include "core/text.h"

namespace radray::mitsuba {

enum class PropKind { Boolean, Integer, Float, String, Rgb, Vector, Transform };

struct Prop {
  std::string name;
  std::string tag;  // the element it came from: "float", "rgb", ...
  PropKind kind = PropKind::Float;
  SourceLoc loc;       // the element
  SourceLoc valueLoc;  // its value attribute (the element when it has none)
  bool b = false;
  int64_t i = 0;
  double f = 0.0;
  std::string s;
  DVec3 v{0.0};
  DMat4 m{1.0};
  bool used = false;
};

/// The tags of parameter elements (boolean, float, ..., vector), sorted.
const std::vector<std::string>& propertyTags();

bool isPropertyTag(std::string_view tag);

Prop readProp(const XmlElem& e);

const char* kindName(PropKind k);

/// A plugin element (<shape type="...">): its parameters, read once each, and its nested
/// plugins. Parameters nobody read become warnings.
class Plugin {
 public:
  Plugin(const XmlElem& e, std::vector<std::string> childTags) : mElem(e) {
    checkAttributes(e, {"type", "id", "name"}, {"type"});
    mType = trimmed(e.value("type"));
    mId = trimmed(e.value("id"));
    std::vector<std::string> valid = propertyTags();
    valid.insert(valid.end(), childTags.begin(), childTags.end());
    for (const XmlElem& c : e.children) {
      if (isPropertyTag(c.tag)) {
        Prop p = readProp(c);
        for (const Prop& q : mProps) {
          if (q.name == p.name) {
            throw SceneError(p.loc,
                             "parameter " + quote(p.name) + " of " + what() + " is given twice (first at " +
                                 q.loc.str() + ")",
                             p.name);
          }
        }
        mProps.push_back(std::move(p));
      } else if (std::find(childTags.begin(), childTags.end(), c.tag) != childTags.end()) {
        mChildren.push_back(&c);
      } else {
        throw SceneError(c.loc, unexpectedElement(c, what(), valid), c.tag);
      }
    }
  }

  const XmlElem& elem() const { return mElem; }
  const std::string& type() const { return mType; }
  const std::string& id() const { return mId; }
  const SourceLoc& loc() const { return mElem.loc; }
  const std::vector<const XmlElem*>& children() const { return mChildren; }
  /// "shape 'rectangle'", for messages.
  std::string what() const { return mElem.tag + " " + quote(mType); }

  bool has(std::string_view name) const { return find(name) != nullptr; }

  /// Marks a parameter as read and returns it (null when absent).
  Prop* take(std::string_view name) {
    Prop* p = find(name);
    if (p) p->used = true;
    return p;
  }

  double getFloat(std::string_view name, double def) {
    Prop* p = take(name);
    if (!p) return def;
    if (p->kind != PropKind::Float && p->kind != PropKind::Integer) wrongKind(*p, "a float");
    return p->f;
  }

  int64_t getInteger(std::string_view name, int64_t def) {
    Prop* p = take(name);
    if (!p) return def;
    if (p->kind != PropKind::Integer) wrongKind(*p, "an integer");
    return p->i;
  }

  bool getBool(std::string_view name, bool def) {
    Prop* p = take(name);
    if (!p) return def;
    if (p->kind != PropKind::Boolean) wrongKind(*p, "a boolean");
    return p->b;
  }

  std::string getString(std::string_view name, const std::string& def) {
    Prop* p = take(name);
    if (!p) return def;
    if (p->kind != PropKind::String) wrongKind(*p, "a string");
    return p->s;
  }

  DVec3 getVector(std::string_view name, const DVec3& def) {
    Prop* p = take(name);
    if (!p) return def;
    if (p->kind != PropKind::Vector) wrongKind(*p, "a point or vector");
    return p->v;
  }

  /// rgb, constant spectrum, or a plain number (a grey), like Mitsuba's textures.
  DVec3 getColor(std::string_view name, const DVec3& def, bool nonNegative = true) {
    Prop* p = take(name);
    if (!p) return def;
    DVec3 c;
    if (p->kind == PropKind::Rgb) {
      c = p->v;
    } else if (p->kind == PropKind::Float || p->kind == PropKind::Integer) {
      c = DVec3(p->f);
    } else {
      wrongKind(*p, "a colour (rgb, spectrum or float)");
    }
    if (nonNegative && (c.x < 0.0 || c.y < 0.0 || c.z < 0.0)) {
      throw SceneError(
          p->valueLoc,
          "parameter " + quote(p->name) + " of " + what() + " must not be negative, got " + formatTriple(c),
          p->name);
    }
    return c;
  }

  DMat4 getTransform(std::string_view name) {
    Prop* p = take(name);
    if (!p) return DMat4(1.0);
    if (p->kind != PropKind::Transform) wrongKind(*p, "a transform");
    return p->m;
  }

  /// A SceneError located at parameter `name` (at the plugin when it is absent).
  [[noreturn]] void fail(std::string_view name, const std::string& message) const {
    const Prop* p = find(name);
    throw SceneError(p ? p->valueLoc : mElem.loc, message, std::string(name));
  }

  /// Warns about every parameter nobody read, except the `silenced` ones.
  void warnUnused(SceneDesc& desc, std::initializer_list<std::string_view> silenced = {}) const {
    for (const Prop& p : mProps) {
      if (p.used || std::find(silenced.begin(), silenced.end(), p.name) != silenced.end()) continue;
      desc.warnings.push_back({p.loc, "unused parameter " + quote(p.name) + " of " + what() + " (ignored)"});
    }
  }

 private:
  const Prop* find(std::string_view name) const {
    for (const Prop& p : mProps) {
      if (p.name == name) return &p;
    }
    return nullptr;
  }
  Prop* find(std::string_view name) {
    for (Prop& p : mProps) {
      if (p.name == name) return &p;
    }
    return nullptr;
  }

  [[noreturn]] void wrongKind(const Prop& p, const char* expected) const {
    throw SceneError(p.loc,
                     "parameter " + quote(p.name) + " of " + what() + " must be " + expected + ", not " +
                         kindName(p.kind) + " (<" + p.tag + ">)",
                     p.name);
  }

  const XmlElem& mElem;
  std::string mType;
  std::string mId;
  std::vector<Prop> mProps;
  std::vector<const XmlElem*> mChildren;
};

/// The type attribute of a plugin element (checking the element's attributes).
std::string pluginType(const XmlElem& e);

/// Throws "unsupported shape type 'x'; supported types: ..." unless the type is one of `supported`.
void requireType(const XmlElem& e, std::vector<std::string> supported, const std::string& extra = {});

/// Mitsuba's named dielectric IORs (its ior.h table) for int_ior / ext_ior strings.
struct NamedIor {
  const char* name;
  double ior;
};
inline constexpr NamedIor kIors[] = {
    {"vacuum", 1.0},      {"helium", 1.000036},        {"hydrogen", 1.000132},
    {"air", 1.000277},    {"carbon dioxide", 1.00045}, {"water", 1.3330},
    {"acetone", 1.36},    {"ethanol", 1.361},          {"carbon tetrachloride", 1.461},
    {"glycerol", 1.4729}, {"benzene", 1.501},          {"silicone oil", 1.52045},
    {"bromine", 1.661},   {"water ice", 1.31},         {"fused quartz", 1.458},
    {"pyrex", 1.470},     {"acrylic glass", 1.49},     {"polypropylene", 1.49},
    {"bk7", 1.5046},      {"sodium chloride", 1.544},  {"amber", 1.55},
    {"pet", 1.5750},      {"diamond", 2.419},
};

/// A parameter's triple as a colour.
inline Rgb toRgb(const DVec3& v) {
  return Rgb(static_cast<float>(v.x), static_cast<float>(v.y), static_cast<float>(v.z));
}

}  // namespace radray::mitsuba
