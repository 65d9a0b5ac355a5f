// Mitsuba 3 plugin parameters (core/mitsuba_plugin.h).
#include "core/mitsuba_plugin.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "core/text.h"

namespace radray::mitsuba {

namespace {

// ------------------------------------------------------------------------------------
// Matrices (glm is column-major: m[column][row])

DMat4 matrixFromRows(const double* r, int n) {
  DMat4 m(1.0);
  for (int row = 0; row < n; ++row) {
    for (int col = 0; col < n; ++col) m[col][row] = r[row * n + col];
  }
  return m;
}

/// Mitsuba's coordinate_system(n).first (Duff et al. 2017), used when lookat has no up.
DVec3 anyPerpendicular(const DVec3& n) {
  const double sign = n.z >= 0.0 ? 1.0 : -1.0;
  const double a = -1.0 / (sign + n.z);
  const double b = n.x * n.y * a;
  return DVec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
}

bool allFinite(const DMat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

}  // namespace

const std::vector<std::string>& propertyTags() {
  static const std::vector<std::string> tags = {"boolean",  "float",  "integer",   "point", "rgb",
                                                "spectrum", "string", "transform", "vector"};
  return tags;
}

bool isPropertyTag(std::string_view tag) {
  const auto& t = propertyTags();
  return std::find(t.begin(), t.end(), tag) != t.end();
}

/// Reads x/y/z or value ("a", or "a b c") of point, vector, translate, scale and rotate.
DVec3 readXyz(const XmlElem& e, double def, const std::string& what, bool requireAll) {
  const XmlAttr* value = e.attr("value");
  const XmlAttr* xyz[3] = {e.attr("x"), e.attr("y"), e.attr("z")};
  if (value) {
    if (xyz[0] || xyz[1] || xyz[2]) {
      throw SceneError(e.loc, what + ": give either 'value' or 'x', 'y', 'z', not both");
    }
    const std::vector<std::string> t = tokenize(value->value);
    if (t.size() == 1) {
      const double a = parseNumber(t[0], what, value->valueLoc);
      return DVec3(a);
    }
    if (t.size() != 3) {
      throw SceneError(value->valueLoc,
                       what + ": 'value' needs 1 or 3 numbers, got " + std::to_string(t.size()) + " (" +
                           quote(value->value) + ")",
                       value->value);
    }
    return DVec3(parseNumber(t[0], what, value->valueLoc), parseNumber(t[1], what, value->valueLoc),
                 parseNumber(t[2], what, value->valueLoc));
  }
  DVec3 out(def);
  const char* names[3] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    if (xyz[k]) {
      out[k] = parseNumber(xyz[k]->value, what, xyz[k]->valueLoc);
    } else if (requireAll) {
      throw SceneError(e.loc, what + ": missing attribute " + quote(names[k]));
    }
  }
  return out;
}

DVec3 readNamedTriple(const XmlElem& e, const XmlAttr& a, const std::string& what) {
  const std::vector<std::string> t = tokenize(a.value);
  if (t.size() != 3) {
    throw SceneError(
        a.valueLoc,
        what + ": attribute " + quote(a.name) + " needs 3 numbers, got " + std::to_string(t.size()), a.value);
  }
  return DVec3(parseNumber(t[0], what, a.valueLoc), parseNumber(t[1], what, a.valueLoc),
               parseNumber(t[2], what, a.valueLoc));
}

/// <transform>: each operation is applied after the ones before it (M = T_n ... T_1).
DMat4 readTransform(const XmlElem& e, const std::string& name) {
  const std::string where = "transform " + quote(name);
  DMat4 m(1.0);
  for (const XmlElem& op : e.children) {
    const std::string what = op.tag + " in " + where;
    DMat4 t(1.0);
    if (op.tag == "translate") {
      checkAttributes(op, {"value", "x", "y", "z"}, {});
      if (op.attrs.empty()) throw SceneError(op.loc, what + ": missing attribute 'value' (or 'x', 'y', 'z')");
      t = translateMatrix(readXyz(op, 0.0, what, false));
    } else if (op.tag == "scale") {
      checkAttributes(op, {"value", "x", "y", "z"}, {});
      if (op.attrs.empty()) throw SceneError(op.loc, what + ": missing attribute 'value' (or 'x', 'y', 'z')");
      t = scaleMatrix(readXyz(op, 1.0, what, false));
    } else if (op.tag == "rotate") {
      checkAttributes(op, {"value", "x", "y", "z", "angle"}, {"angle"});
      const DVec3 axis = readXyz(op, 0.0, what, false);
      const double angle = parseNumber(op.value("angle"), what, op.attr("angle")->valueLoc);
      if (glm::length(axis) == 0.0) throw SceneError(op.loc, what + ": the rotation axis is zero");
      t = rotateMatrix(axis, angle);
    } else if (op.tag == "lookat") {
      checkAttributes(op, {"origin", "target", "up"}, {"origin", "target"});
      const DVec3 origin = readNamedTriple(op, *op.attr("origin"), what);
      const DVec3 target = readNamedTriple(op, *op.attr("target"), what);
      DVec3 up = op.attr("up") ? readNamedTriple(op, *op.attr("up"), what) : DVec3(0.0);
      if (glm::dot(up, up) == 0.0) up = anyPerpendicular(glm::normalize(target - origin));
      t = lookAtMatrix(origin, target, up);
      if (!allFinite(t)) {
        throw SceneError(op.loc, what +
                                     " is degenerate: the target equals the origin, or up is parallel to the "
                                     "viewing direction");
      }
    } else if (op.tag == "matrix") {
      checkAttributes(op, {"value"}, {"value"});
      const XmlAttr& a = *op.attr("value");
      const std::vector<std::string> tok = tokenize(a.value);
      if (tok.size() != 16 && tok.size() != 9) {
        throw SceneError(a.valueLoc, what + " needs 16 numbers (or 9), got " + std::to_string(tok.size()),
                         a.value);
      }
      double v[16];
      for (size_t k = 0; k < tok.size(); ++k) v[k] = parseNumber(tok[k], what, a.valueLoc);
      t = matrixFromRows(v, tok.size() == 16 ? 4 : 3);
    } else {
      throw SceneError(
          op.loc, unexpectedElement(op, where, {"lookat", "matrix", "rotate", "scale", "translate"}), op.tag);
    }
    if (!op.children.empty()) {
      throw SceneError(op.children[0].loc,
                       "unexpected element " + quote(op.children[0].tag) + " inside <" + op.tag + ">",
                       op.children[0].tag);
    }
    m = t * m;
  }
  return m;
}

Prop readProp(const XmlElem& e) {
  Prop p;
  p.tag = e.tag;
  p.loc = e.loc;
  if (e.tag == "transform") {
    checkAttributes(e, {"name"}, {"name"});
  } else if (e.tag == "point" || e.tag == "vector") {
    checkAttributes(e, {"name", "value", "x", "y", "z"}, {"name"});
  } else if (e.tag == "spectrum") {
    checkAttributes(e, {"name", "value", "filename"}, {"name"});
  } else {
    checkAttributes(e, {"name", "value"}, {"name"});
    if (!e.attr("value")) throw SceneError(e.loc, "missing attribute 'value' in <" + e.tag + ">");
  }
  p.name = trimmed(e.value("name"));
  const XmlAttr* va = e.attr("value");
  p.valueLoc = va ? va->valueLoc : e.loc;
  const std::string what = "parameter " + quote(p.name);
  const std::string value = va ? va->value : std::string();
  if (e.tag != "transform" && !e.children.empty()) {
    throw SceneError(e.children[0].loc,
                     "unexpected element " + quote(e.children[0].tag) + " inside <" + e.tag + ">",
                     e.children[0].tag);
  }

  if (e.tag == "boolean") {
    p.kind = PropKind::Boolean;
    const std::string v = toLower(trimmed(value));
    if (v != "true" && v != "false") {
      throw SceneError(p.valueLoc, what + ": expected true or false, got " + quote(value), value);
    }
    p.b = v == "true";
  } else if (e.tag == "integer") {
    p.kind = PropKind::Integer;
    p.i = parseInteger(value, what, p.valueLoc);
    p.f = static_cast<double>(p.i);
  } else if (e.tag == "float") {
    p.kind = PropKind::Float;
    p.f = parseNumber(value, what, p.valueLoc);
  } else if (e.tag == "string") {
    p.kind = PropKind::String;
    p.s = value;
  } else if (e.tag == "rgb") {
    p.kind = PropKind::Rgb;
    const std::vector<std::string> t = tokenize(value);
    if (t.size() == 1) {
      p.v = DVec3(parseNumber(t[0], what, p.valueLoc));
    } else if (t.size() == 3) {
      p.v = DVec3(parseNumber(t[0], what, p.valueLoc), parseNumber(t[1], what, p.valueLoc),
                  parseNumber(t[2], what, p.valueLoc));
    } else {
      throw SceneError(
          p.valueLoc,
          what + ": rgb needs 1 or 3 numbers, got " + std::to_string(t.size()) + " (" + quote(value) + ")",
          value);
    }
  } else if (e.tag == "spectrum") {
    p.kind = PropKind::Rgb;
    if (e.attr("filename")) {
      throw SceneError(e.attr("filename")->valueLoc, what + ": spectra from files are not supported",
                       e.value("filename"));
    }
    if (!va) throw SceneError(e.loc, "missing attribute 'value' in <spectrum>");
    const std::vector<std::string> t = tokenize(value);
    if (t.size() != 1) {
      throw SceneError(p.valueLoc,
                       what + ": only constant spectra (one number) are supported, got " + quote(value),
                       value);
    }
    p.v = DVec3(parseNumber(t[0], what, p.valueLoc));
  } else if (e.tag == "point" || e.tag == "vector") {
    p.kind = PropKind::Vector;
    if (!va && !e.attr("x") && !e.attr("y") && !e.attr("z")) {
      throw SceneError(e.loc, what + ": missing attribute 'value' (or 'x', 'y', 'z')");
    }
    p.v = readXyz(e, 0.0, what, true);
  } else {  // transform
    p.kind = PropKind::Transform;
    p.m = readTransform(e, p.name);
  }
  return p;
}

const char* kindName(PropKind k) {
  switch (k) {
    case PropKind::Boolean:
      return "a boolean";
    case PropKind::Integer:
      return "an integer";
    case PropKind::Float:
      return "a float";
    case PropKind::String:
      return "a string";
    case PropKind::Rgb:
      return "a colour (rgb)";
    case PropKind::Vector:
      return "a point or vector";
    case PropKind::Transform:
      return "a transform";
  }
  return "?";
}

/// The type attribute of a plugin element (checking the element's attributes).
std::string pluginType(const XmlElem& e) {
  checkAttributes(e, {"type", "id", "name"}, {"type"});
  return trimmed(e.value("type"));
}

/// Throws "unsupported shape type 'x'; supported types: ..." unless the type is one of `supported`.
void requireType(const XmlElem& e, std::vector<std::string> supported, const std::string& extra) {
  const std::string type = pluginType(e);
  if (std::find(supported.begin(), supported.end(), type) != supported.end()) return;
  const XmlAttr* t = e.attr("type");
  throw SceneError(t->valueLoc,
                   "unsupported " + e.tag + " type " + quote(type) +
                       "; supported types: " + joinSorted(std::move(supported)) + extra,
                   type);
}

}  // namespace radray::mitsuba
