// loadPbrtScene: a pbrt-v4 scene (docs/pbrt.md) mapped onto SceneDesc with pbrt's
// semantics. core/pbrt_parser.cpp reads the directives (Include / Import expanded);
// this file runs them over pbrt's graphics state (transform, material, area light,
// reverse orientation, saved by AttributeBegin / AttributeEnd) and builds the scene.
//
// Camera space: pbrt's is left-handed (+x to the image's right, +y up, +z forward) and
// the transform before Camera maps world to camera; radray's (Mitsuba's) has +x to the
// image's left, so camera.toWorld = inverse(CTM at Camera) * diag(-1, 1, 1). A scene
// exported for both renderers therefore gives the same image from both files.
//
// Materials and named textures are resolved when the file has been read (pbrt-v4 lets
// NamedMaterial come before MakeNamedMaterial); every material of the file becomes a
// MaterialDesc in the order it was defined. What radray approximates is a warning that
// says how; what it cannot read at all is a SceneError listing what it can.
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "core/pbrt_parser.h"
#include "core/pbrt_spectra.h"
#include "core/scene_desc.h"
#include "core/text.h"

namespace radray {

namespace {

namespace fs = std::filesystem;
using pbrt::Directive;
using pbrt::Param;

constexpr double kPiD = 3.14159265358979323846;
/// Nesting of named textures (scale of mix of ...) deeper than this is a cycle.
constexpr int kMaxTextureDepth = 64;

/// "unknown shape 'x'; valid shapes: ..." when `name` is not one of `valid`.
void requireName(const std::string& kind, const std::string& name, const SourceLoc& loc,
                 std::vector<std::string> valid) {
  if (std::find(valid.begin(), valid.end(), name) != valid.end()) return;
  throw SceneError(loc, unknownName(kind, name, kind + "s", std::move(valid)), name);
}

bool allFinite(const DMat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

/// The rotation (or reflection) part of `m` with unit columns, its translation kept.
DMat4 withUnitAxes(const DMat4& m) {
  DMat4 out = m;
  for (int c = 0; c < 3; ++c) {
    const double len = glm::length(DVec3(m[c]));
    if (len > 0.0) out[c] = m[c] / len;
  }
  return out;
}

double triangleArea(const DMat4& m, const TriMesh& mesh, const UVec3& t) {
  const DVec3 a = transformPoint(m, DVec3(mesh.positions[t[0]]));
  const DVec3 b = transformPoint(m, DVec3(mesh.positions[t[1]]));
  const DVec3 c = transformPoint(m, DVec3(mesh.positions[t[2]]));
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}

// ------------------------------------------------------------------------------------
// Parameters of one directive

/// The parameters of a directive, read once each by name and type; the rest become
/// "unused parameter" warnings.
class Params {
 public:
  Params(const Directive& d, std::string what) : mD(d), mWhat(std::move(what)) {}

  const std::string& what() const { return mWhat; }
  const SourceLoc& loc() const { return mD.loc; }

  const Param* find(const std::string& name) const {
    for (const Param& p : mD.params)
      if (p.name == name) return &p;
    return nullptr;
  }
  bool has(const std::string& name) const { return find(name) != nullptr; }

  /// Marks a parameter read and returns it, checking its type is one of `types`.
  const Param* take(const std::string& name, std::initializer_list<const char*> types) const {
    const Param* p = find(name);
    if (!p) return nullptr;
    p->used = true;
    for (const char* t : types)
      if (p->type == t) return p;
    std::vector<std::string> valid(types.begin(), types.end());
    throw SceneError(
        p->loc,
        "parameter " + quote(name) + " of " + mWhat + " must be of type " + joinOr(valid) + ", not " + quote(p->type),
        name);
  }

  double getFloat(const std::string& name, double def) const {
    const Param* p = take(name, {"float", "integer"});
    if (!p) return def;
    return one(*p);
  }

  int64_t getInt(const std::string& name, int64_t def) const {
    const Param* p = take(name, {"integer"});
    if (!p) return def;
    const double v = one(*p);
    if (v != std::floor(v) || std::abs(v) > 9.0e15)
      throw SceneError(p->valueLoc,
                       "parameter " + quote(name) + " of " + mWhat + " must be an integer, got " + formatNumber(v));
    return static_cast<int64_t>(v);
  }

  bool getBool(const std::string& name, bool def) const {
    const Param* p = take(name, {"bool"});
    if (!p) return def;
    if (p->bools.size() != 1) countError(*p, 1);
    return p->bools[0];
  }

  std::string getString(const std::string& name, const std::string& def) const {
    const Param* p = take(name, {"string"});
    if (!p) return def;
    if (p->strings.size() != 1) countError(*p, 1);
    return p->strings[0];
  }

  /// A list of numbers of `type`s, a multiple of `stride` long.
  std::vector<double> getNumbers(const std::string& name, std::initializer_list<const char*> types,
                                 size_t stride) const {
    const Param* p = take(name, types);
    if (!p) return {};
    if (!p->strings.empty() || !p->bools.empty())
      throw SceneError(p->valueLoc, "parameter " + quote(name) + " of " + mWhat + " must hold numbers");
    if (p->numbers.size() % stride != 0) {
      throw SceneError(p->valueLoc, "parameter " + quote(name) + " of " + mWhat + " needs a multiple of " +
                                        std::to_string(stride) + " numbers, got " +
                                        std::to_string(p->numbers.size()));
    }
    return p->numbers;
  }

  [[noreturn]] void fail(const std::string& name, const std::string& message) const {
    const Param* p = find(name);
    throw SceneError(p ? p->valueLoc : mD.loc, message, name);
  }

  void warnUnused(SceneDesc& desc, std::initializer_list<const char*> silenced = {}) const {
    for (const Param& p : mD.params) {
      if (p.used) continue;
      if (std::any_of(silenced.begin(), silenced.end(), [&](const char* s) { return p.name == s; })) continue;
      desc.warnings.push_back({p.loc, "unused parameter " + quote(p.name) + " of " + mWhat + " (ignored)"});
    }
  }

  [[noreturn]] void countError(const Param& p, size_t n) const {
    throw SceneError(p.valueLoc,
                     "parameter " + quote(p.name) + " of " + mWhat + " needs " + std::to_string(n) +
                         (n == 1 ? " value" : " values") + ", got " + std::to_string(p.size()),
                     p.name);
  }

 private:
  static std::string joinOr(const std::vector<std::string>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += (i == 0 ? "" : (i + 1 == v.size() ? " or " : ", ")) + quote(v[i]);
    return s;
  }

  double one(const Param& p) const {
    if (p.numbers.size() != 1) countError(p, 1);
    return p.numbers[0];
  }

  const Directive& mD;
  std::string mWhat;
};

// ------------------------------------------------------------------------------------
// Graphics state

struct AreaLight {
  SourceLoc loc;
  Rgb radiance{1.0f};  ///< L * scale, W/(m^2 sr)
  bool twoSided = false;
  double power = -1.0;  ///< pbrt-v4 "power" (W); > 0 rescales the radiance per shape
};

struct GraphicsState {
  DMat4 ctm{1.0};
  bool reverse = false;
  /// The material: a name (NamedMaterial) or an anonymous definition's index.
  std::string materialName;
  int materialDef = -1;
  std::optional<AreaLight> area;
  /// pbrt-v4 Attribute "shape" / "light" / "material" / "texture": default parameters.
  std::map<std::string, std::vector<Param>> attributes;
};

/// A material or texture definition kept until the whole file has been read.
struct Definition {
  Directive d;
  std::string name;      ///< named materials and textures; empty for Material
  std::string type;      ///< diffuse, conductor, ... ; a texture's class
  bool spectrum = true;  ///< textures: "spectrum" (true) or "float"
};

/// A slot of a material: a constant, or a texture image times a scale.
struct Slot {
  Rgb value{0.0f};
  TextureDesc map;
};

/// A shape waiting for its material (resolved at the end).
struct PendingShape {
  size_t shape;  ///< index into SceneDesc::shapes
  std::string materialName;
  int materialDef = -1;
  SourceLoc loc;
};

/// An object (ObjectBegin ... ObjectEnd): its shapes, placed by their CTM.
struct ObjectDef {
  SourceLoc loc;
  std::vector<ShapeDesc> shapes;
  std::vector<PendingShape> pending;  ///< shape = index into `shapes`
};

/// Removes a file when it goes out of scope (a decompressed .ply.gz).
struct TempFile {
  std::string path;
  ~TempFile() {
    if (!path.empty()) {
      std::error_code ec;
      fs::remove(path, ec);
    }
  }
};

class Builder {
 public:
  explicit Builder(SceneDesc& desc) : mDesc(desc) {}

  void run(const std::vector<Directive>& ds) {
    // pbrt-v4's defaults where they differ from radray's.
    mDesc.film.width = 1280;
    mDesc.film.height = 720;
    mDesc.film.filter = FilterType::Gaussian;
    mDesc.film.filterRadius = 4.0 * 0.5;  // sigma 0.5 (radray's gaussian: sigma = radius / 4)
    mDesc.render.spp = 16;
    mDesc.render.pathDepth = 5;
    mDesc.render.mirrorDepth = 5;
    // pbrt-v4's path integrators start Russian roulette once two bounces are sampled.
    mDesc.render.rrDepth = 2;
    mDesc.camera.fovDeg = 90.0;
    mDesc.camera.fovAxis = FovAxis::Smaller;
    mDesc.camera.nearClip = 0.0;
    mDesc.camera.toWorld = scaleMatrix(DVec3(-1.0, 1.0, 1.0));  // pbrt's camera at the origin
    for (const Directive& d : ds) directive(d);
    if (!mStack.empty())
      mDesc.warnings.push_back(
          {mStack.back().second, "AttributeBegin without AttributeEnd at the end of the file"});
    if (mInObject) throw SceneError(mObjectLoc, "ObjectBegin " + quote(mObjectName) + " has no ObjectEnd");
    if (!mSawCamera)
      mDesc.warnings.push_back(
          {SourceLoc{mDesc.path, 0, 0},
           "scene has no Camera; pbrt's default camera (at the origin, looking along +z, fov 90) is used"});
    if (mOrthographic) {
      // pbrt's screen window spans [-1, 1] on the shorter image axis.
      const double w = mDesc.film.width, h = mDesc.film.height;
      mDesc.camera.orthoHeight = w >= h ? 2.0 : 2.0 * h / w;
    }
    finishMaterials();
    if (mInfinitePower) {
      mDesc.warnings.push_back(
          {*mInfinitePower, "'illuminance' of an image infinite light is not modelled (ignored)"});
    }
  }

 private:
  // --- directives

  void directive(const Directive& d) {
    const std::string& n = d.name;
    if (n == "Translate") {
      applyTransform(d, translateMatrix(DVec3(d.args[0].number, d.args[1].number, d.args[2].number)));
    } else if (n == "Scale") {
      applyTransform(d, scaleMatrix(DVec3(d.args[0].number, d.args[1].number, d.args[2].number)));
    } else if (n == "Rotate") {
      const DVec3 axis(d.args[1].number, d.args[2].number, d.args[3].number);
      if (!(glm::length(axis) > 0.0)) throw SceneError(d.args[1].loc, "Rotate: the axis is zero");
      applyTransform(d, rotateMatrix(axis, d.args[0].number));
    } else if (n == "LookAt") {
      const DVec3 eye(d.args[0].number, d.args[1].number, d.args[2].number);
      const DVec3 look(d.args[3].number, d.args[4].number, d.args[5].number);
      const DVec3 up(d.args[6].number, d.args[7].number, d.args[8].number);
      // pbrt's LookAt: CTM = CTM * cameraFromWorld, the camera frame's columns being
      // (normalize(cross(up, dir)), up', dir, eye) -- radray's lookAtMatrix exactly.
      const DMat4 worldFromCamera = lookAtMatrix(eye, look, up);
      if (!allFinite(worldFromCamera) || glm::length(look - eye) == 0.0)
        throw SceneError(
            d.loc, "LookAt is degenerate: the eye equals the point looked at, or up is parallel to the view");
      applyTransform(d, glm::inverse(worldFromCamera));
    } else if (n == "Transform" || n == "ConcatTransform") {
      // pbrt lists the matrix column by column (its Transform takes the transpose of
      // the numbers read row by row): glm's column-major order, as written.
      DMat4 m(1.0);
      for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = d.args[static_cast<size_t>(i)].number;
      if (std::abs(glm::determinant(m)) < 1e-300) throw SceneError(d.loc, n + ": the matrix is singular");
      if (n == "Transform") {
        if (mActiveStart) mState.ctm = m;
        if (!mActiveStart) motionWarning(d);
      } else {
        applyTransform(d, m);
      }
    } else if (n == "Identity") {
      if (mActiveStart) mState.ctm = DMat4(1.0);
    } else if (n == "CoordinateSystem") {
      mNamedFrames[d.args[0].text] = mState.ctm;
    } else if (n == "CoordSysTransform") {
      const auto it = mNamedFrames.find(d.args[0].text);
      if (it == mNamedFrames.end()) {
        std::vector<std::string> names;
        for (const auto& [k, v] : mNamedFrames) names.push_back(k);
        throw SceneError(d.args[0].loc,
                         "unknown coordinate system " + quote(d.args[0].text) + "; defined: " + joinSorted(names),
                         d.args[0].text);
      }
      mState.ctm = it->second;
    } else if (n == "ActiveTransform") {
      const std::string& w = d.args[0].text;
      if (w == "StartTime") {
        mActiveStart = true;
      } else if (w == "EndTime") {
        mActiveStart = false;
      } else if (w == "All") {
        mActiveStart = true;
      } else {
        throw SceneError(d.args[0].loc,
                         "ActiveTransform: unknown " + quote(w) + "; valid values: All, EndTime, StartTime", w);
      }
    } else if (n == "TransformTimes") {
      // Motion blur is not modelled: only the start transforms are used (see ActiveTransform).
    } else if (n == "ReverseOrientation") {
      mState.reverse = !mState.reverse;
    } else if (n == "AttributeBegin" || n == "TransformBegin") {
      mStack.emplace_back(mState, d.loc);
      mStackKind.push_back(n == "AttributeBegin");
    } else if (n == "AttributeEnd" || n == "TransformEnd") {
      const bool attr = n == "AttributeEnd";
      if (mStack.empty())
        throw SceneError(d.loc, n + " without a matching " + (attr ? "AttributeBegin" : "TransformBegin"));
      if (mStackKind.back() != attr) {
        throw SceneError(d.loc, n + " closes the " +
                                    (mStackKind.back() ? "AttributeBegin" : "TransformBegin") + " at " +
                                    mStack.back().second.str());
      }
      if (attr) {
        mState = mStack.back().first;
      } else {
        mState.ctm = mStack.back().first.ctm;
      }
      mStack.pop_back();
      mStackKind.pop_back();
    } else if (n == "WorldBegin") {
      if (mInWorld) throw SceneError(d.loc, "WorldBegin given twice");
      mInWorld = true;
      mNamedFrames["world"] = DMat4(1.0);
      mState.ctm = DMat4(1.0);
    } else if (n == "WorldEnd") {
      // pbrt-v3's end of the scene: nothing to do.
    } else if (n == "Camera") {
      beforeWorld(d);
      camera(d);
    } else if (n == "Film") {
      beforeWorld(d);
      film(d);
    } else if (n == "Sampler") {
      beforeWorld(d);
      sampler(d);
    } else if (n == "PixelFilter") {
      beforeWorld(d);
      filter(d);
    } else if (n == "Integrator") {
      beforeWorld(d);
      integrator(d);
    } else if (n == "Accelerator") {
      beforeWorld(d);  // radray builds its own BVH (Embree): nothing to read
    } else if (n == "ColorSpace") {
      if (d.args[0].text != "srgb")
        mDesc.warnings.push_back(
            {d.loc, "ColorSpace " + quote(d.args[0].text) + " is not modelled; colours are read as linear sRGB"});
    } else if (n == "Option") {
      for (const Param& p : d.params)
        mDesc.warnings.push_back({p.loc, "Option " + quote(p.name) + " is not modelled (ignored)"});
    } else if (n == "Attribute") {
      attribute(d);
    } else if (n == "MakeNamedMedium" || n == "MediumInterface") {
      if (!mWarnedMedia)
        mDesc.warnings.push_back(
            {d.loc, "participating media are not modelled; " + n + " and the media it names are ignored"});
      mWarnedMedia = true;
    } else if (n == "Material" || n == "MakeNamedMaterial") {
      inWorld(d);
      material(d);
    } else if (n == "NamedMaterial") {
      inWorld(d);
      mState.materialName = d.args[0].text;
      mState.materialDef = -1;
    } else if (n == "Texture") {
      inWorld(d);
      texture(d);
    } else if (n == "AreaLightSource") {
      inWorld(d);
      areaLight(d);
    } else if (n == "LightSource") {
      inWorld(d);
      light(d);
    } else if (n == "Shape") {
      inWorld(d);
      shape(d);
    } else if (n == "ObjectBegin") {
      inWorld(d);
      if (mInObject)
        throw SceneError(
            d.loc, "ObjectBegin inside ObjectBegin " + quote(mObjectName) + " (at " + mObjectLoc.str() + ")");
      const std::string& name = d.args[0].text;
      if (mObjects.count(name))
        throw SceneError(
            d.args[0].loc,
            "object " + quote(name) + " is defined twice (first at " + mObjects[name].loc.str() + ")", name);
      mStack.emplace_back(mState, d.loc);  // ObjectBegin implies AttributeBegin
      mStackKind.push_back(true);
      mInObject = true;
      mObjectName = name;
      mObjectLoc = d.loc;
      mObjects[name].loc = d.loc;
    } else if (n == "ObjectEnd") {
      if (!mInObject) throw SceneError(d.loc, "ObjectEnd without ObjectBegin");
      mInObject = false;
      if (mStack.empty() || !mStackKind.back()) throw SceneError(d.loc, "ObjectEnd closes a TransformBegin");
      mState = mStack.back().first;
      mStack.pop_back();
      mStackKind.pop_back();
    } else if (n == "ObjectInstance") {
      inWorld(d);
      instance(d);
    } else {
      throw SceneError(d.loc, "directive " + quote(n) + " is not handled", n);  // parser and builder disagree
    }
  }

  void applyTransform(const Directive& d, const DMat4& m) {
    if (!mActiveStart) {
      motionWarning(d);
      return;
    }
    mState.ctm = mState.ctm * m;
  }

  void motionWarning(const Directive& d) {
    if (!mWarnedMotion)
      mDesc.warnings.push_back(
          {d.loc, "motion blur is not modelled: transforms for ActiveTransform EndTime are ignored"});
    mWarnedMotion = true;
  }

  void beforeWorld(const Directive& d) {
    if (mInWorld) throw SceneError(d.loc, d.name + " must come before WorldBegin");
  }
  void inWorld(const Directive& d) {
    if (!mInWorld) throw SceneError(d.loc, d.name + " must come after WorldBegin");
  }

  /// The parameters of `d` with Attribute defaults of `target` appended where missing.
  Directive withAttributes(const Directive& d, const std::string& target) const {
    const auto it = mState.attributes.find(target);
    if (it == mState.attributes.end()) return d;
    Directive out = d;
    for (const Param& a : it->second) {
      const bool given =
          std::any_of(out.params.begin(), out.params.end(), [&](const Param& p) { return p.name == a.name; });
      if (!given) out.params.push_back(a);
    }
    return out;
  }

  void attribute(const Directive& d) {
    const std::string& target = d.args[0].text;
    requireName("attribute target", target, d.args[0].loc,
                {"light", "material", "medium", "shape", "texture"});
    auto& list = mState.attributes[target];
    for (const Param& p : d.params) {
      list.erase(std::remove_if(list.begin(), list.end(), [&](const Param& a) { return a.name == p.name; }),
                 list.end());
      list.push_back(p);
    }
  }

  // --- spectra and colours

  /// A light's spectrum parameter as RGB: rgb as written, blackbody T (unit luminance, as
  /// pbrt-v4 normalises), a named or sampled spectrum (unit luminance too).
  Rgb readIlluminant(const Params& p, const std::string& name, const Rgb& def) {
    const Param* q_ = p.take(name, {"rgb", "color", "blackbody", "spectrum"});
    if (!q_) return def;
    if (q_->type == "rgb" || q_->type == "color") return rgbOf(p, *q_);
    if (q_->type == "blackbody") {
      if (q_->numbers.empty() || q_->numbers.size() > 2) p.countError(*q_, 1);
      if (!(q_->numbers[0] > 0.0))
        p.fail(name, "blackbody temperature of parameter " + ::radray::quote(name) + " of " + p.what() +
                         " must be positive, got " + formatNumber(q_->numbers[0]));
      if (q_->numbers.size() == 2) {
        mDesc.warnings.push_back({q_->loc, "pbrt-v3's blackbody scale (the second number) of " +
                                               ::radray::quote(name) + " is not read by pbrt-v4 (ignored)"});
      }
      return pbrt::blackbodyRgb(q_->numbers[0]);
    }
    return spectrumOf(p, *q_, true);
  }

  /// A reflectance-like spectrum parameter (rgb, spectrum, or a float as a grey).
  Rgb rgbOf(const Params& p, const Param& q_) const {
    if (q_.numbers.size() == 1) return Rgb(static_cast<float>(q_.numbers[0]));
    if (q_.numbers.size() != 3) p.countError(q_, 3);
    return Rgb(static_cast<float>(q_.numbers[0]), static_cast<float>(q_.numbers[1]),
               static_cast<float>(q_.numbers[2]));
  }

  Rgb spectrumOf(const Params& p, const Param& q_, bool illuminant) {
    std::vector<double> lambda, value;
    if (!q_.strings.empty()) {
      if (q_.strings.size() != 1) p.countError(q_, 1);
      const std::string& s = q_.strings[0];
      if (const auto named = pbrt::namedSpectrum(s)) return *named;
      const fs::path file = resolve(s, q_.loc);
      if (file.empty()) {
        throw SceneError(
            q_.valueLoc,
            "unknown spectrum " + ::radray::quote(s) +
                " (not a file either); named spectra radray knows: " + joinSorted(pbrt::spectrumNames()),
            s);
      }
      std::ifstream in(file);
      std::string line;
      std::vector<double> all;
      while (std::getline(in, line)) {
        const size_t hash = line.find('#');
        if (hash != std::string::npos) line.resize(hash);
        for (char& c : line)
          if (c == ',') c = ' ';
        std::istringstream ls(line);
        double v;
        while (ls >> v) all.push_back(v);
      }
      if (all.size() < 2 || all.size() % 2 != 0)
        throw SceneError(q_.valueLoc, "spectrum file " + ::radray::quote(s) + " must hold wavelength-value pairs",
                         s);
      for (size_t i = 0; i < all.size(); i += 2) lambda.push_back(all[i]), value.push_back(all[i + 1]);
    } else {
      if (q_.numbers.size() < 2 || q_.numbers.size() % 2 != 0)
        throw SceneError(q_.valueLoc,
                         "parameter " + ::radray::quote(q_.name) + " of " + p.what() +
                             ": a spectrum needs wavelength-value pairs, got " +
                             std::to_string(q_.numbers.size()) + " numbers",
                         q_.name);
      for (size_t i = 0; i < q_.numbers.size(); i += 2)
        lambda.push_back(q_.numbers[i]), value.push_back(q_.numbers[i + 1]);
    }
    for (size_t i = 1; i < lambda.size(); ++i)
      if (!(lambda[i] > lambda[i - 1]))
        throw SceneError(q_.valueLoc,
                         "spectrum of parameter " + ::radray::quote(q_.name) + ": wavelengths must increase",
                         q_.name);
    return illuminant ? pbrt::illuminantRgb(lambda, value) : pbrt::reflectanceRgb(lambda, value);
  }

  fs::path resolve(const std::string& name, const SourceLoc& at) const {
    const fs::path p(name);
    if (p.is_absolute()) return fs::is_regular_file(p) ? p : fs::path();
    // pbrt's search directory (the main file's) first, then the file that names it.
    for (const fs::path& dir : {fs::path(mDesc.path).parent_path(), fs::path(at.file).parent_path()}) {
      const fs::path c = (dir / p).lexically_normal();
      if (fs::is_regular_file(c)) return c;
    }
    return {};
  }

  // --- camera, film, sampler, filter, integrator

  void camera(const Directive& d) {
    mSawCamera = true;
    const std::string& type = d.args[0].text;
    requireName("camera", type, d.args[0].loc, {"orthographic", "perspective", "realistic", "spherical"});
    if (type == "realistic" || type == "spherical")
      throw SceneError(
          d.args[0].loc,
          "camera " + quote(type) + " is not supported; supported cameras: orthographic, perspective", type);
    Params p(d, "Camera " + quote(type));
    CameraDesc& cam = mDesc.camera;
    cam.loc = d.loc;
    // pbrt-v4 keeps the camera's frame as the named coordinate system "camera".
    if (!allFinite(mState.ctm) || std::abs(glm::determinant(mState.ctm)) < 1e-300)
      throw SceneError(d.loc, "the camera transform is singular or not finite");
    const DMat4 worldFromCamera = glm::inverse(mState.ctm);
    mNamedFrames["camera"] = worldFromCamera;
    const DMat4 toWorld = worldFromCamera * scaleMatrix(DVec3(-1.0, 1.0, 1.0));
    cam.toWorld = withUnitAxes(toWorld);
    for (int c = 0; c < 3; ++c) {
      if (std::abs(glm::length(DVec3(toWorld[c])) - 1.0) > 1e-3) {
        mDesc.warnings.push_back(
            {d.loc, "the camera transform scales; radray keeps its rotation and position only"});
        break;
      }
    }
    cam.nearClip = 0.0;
    const double frame = p.getFloat("frameaspectratio", 0.0);
    if (frame > 0.0)
      mDesc.warnings.push_back(
          {d.loc, "'frameaspectratio' of " + p.what() + " is not modelled; the film's aspect ratio is used"});
    if (p.has("screenwindow")) {
      p.take("screenwindow", {"float"});
      mDesc.warnings.push_back({d.loc, "'screenwindow' of " + p.what() + " is not modelled (ignored)"});
    }
    const double lens = p.getFloat("lensradius", 0.0);
    p.getFloat("focaldistance", 1e6);
    if (lens > 0.0)
      mDesc.warnings.push_back({d.loc, "depth of field is not modelled: 'lensradius' " + formatNumber(lens) + " of " +
                                           p.what() + " is ignored (a pinhole camera)"});
    p.getFloat("shutteropen", 0.0);
    p.getFloat("shutterclose", 1.0);
    if (type == "perspective") {
      cam.type = CameraType::Perspective;
      cam.fovDeg = p.getFloat("fov", 90.0);
      if (!(cam.fovDeg > 0.0 && cam.fovDeg < 180.0))
        p.fail("fov",
               "parameter 'fov' of " + p.what() + " must be in (0, 180) degrees, got " + formatNumber(cam.fovDeg));
      cam.fovAxis = FovAxis::Smaller;  // pbrt's fov spans the shorter image axis
    } else {
      cam.type = CameraType::Orthographic;
      mOrthographic = true;
    }
    p.warnUnused(mDesc);
  }

  void film(const Directive& d) {
    const std::string& type = d.args[0].text;
    requireName("film", type, d.args[0].loc, {"gbuffer", "rgb", "spectral"});
    Params p(d, "Film " + quote(type));
    if (type != "rgb")
      mDesc.warnings.push_back({d.loc, "film " + quote(type) + " is read as 'rgb' (radray writes RGB images)"});
    FilmDesc& f = mDesc.film;
    f.loc = d.loc;
    const int64_t w = p.getInt("xresolution", 1280), h = p.getInt("yresolution", 720);
    if (w <= 0 || w > (1 << 20))
      p.fail("xresolution",
             "parameter 'xresolution' of " + p.what() + " must be positive, got " + std::to_string(w));
    if (h <= 0 || h > (1 << 20))
      p.fail("yresolution",
             "parameter 'yresolution' of " + p.what() + " must be positive, got " + std::to_string(h));
    f.width = static_cast<int>(w);
    f.height = static_cast<int>(h);
    p.getString("filename", "");  // the CLI's -o names the output
    for (const char* k : {"cropwindow", "pixelbounds", "iso", "exposuretime", "whitebalance", "sensor",
                          "maxcomponentvalue", "diagonal", "savefp16"}) {
      if (!p.has(k)) continue;
      p.find(k)->used = true;
      mDesc.warnings.push_back(
          {p.find(k)->loc, "parameter " + quote(k) + " of " + p.what() + " is not modelled (ignored)"});
    }
    p.warnUnused(mDesc);
  }

  void sampler(const Directive& d) {
    const std::string& type = d.args[0].text;
    requireName("sampler", type, d.args[0].loc,
                {"halton", "independent", "paddedsobol", "pmj02bn", "sobol", "stratified", "zsobol"});
    Params p(d, "Sampler " + quote(type));
    int64_t spp = 16;
    if (type == "stratified") {
      const int64_t xs = p.getInt("xsamples", 4), ys = p.getInt("ysamples", 4);
      if (xs <= 0 || ys <= 0 || xs > (1 << 12) || ys > (1 << 12))
        throw SceneError(d.loc, p.what() + ": 'xsamples' and 'ysamples' must be in [1, 4096]");
      spp = xs * ys;
      p.getBool("jitter", true);
    } else {
      spp = p.getInt("pixelsamples", 16);
    }
    if (spp <= 0 || spp > (1 << 24))
      throw SceneError(
          d.loc, "the samples per pixel of " + p.what() + " must be positive, got " + std::to_string(spp));
    mDesc.render.spp = static_cast<int>(spp);
    const int64_t seed = p.getInt("seed", 0);
    if (seed < 0) p.fail("seed", "parameter 'seed' of " + p.what() + " must not be negative");
    mDesc.render.seed = static_cast<uint64_t>(seed);
    p.getString("randomization", "");  // every sampler converges to the same image
    p.warnUnused(mDesc);
  }

  void filter(const Directive& d) {
    const std::string& type = d.args[0].text;
    requireName("filter", type, d.args[0].loc,
                {"box", "gaussian", "lanczos", "mitchell", "sinc", "triangle"});
    Params p(d, "PixelFilter " + quote(type));
    FilmDesc& f = mDesc.film;
    const double def = type == "box"                              ? 0.5
                       : type == "gaussian"                       ? 1.5
                       : type == "triangle" || type == "mitchell" ? 2.0
                                                                  : 4.0;
    const double xr = p.getFloat("xradius", def), yr = p.getFloat("yradius", def);
    if (!(xr > 0.0 && yr > 0.0)) throw SceneError(d.loc, "the radii of " + p.what() + " must be positive");
    double r = 0.5 * (xr + yr);
    if (xr != yr)
      mDesc.warnings.push_back(
          {d.loc, p.what() + ": different x and y radii are not modelled; using their mean " + formatNumber(r)});
    if (type == "box") {
      f.filter = FilterType::Box;
      if (r != 0.5)
        mDesc.warnings.push_back({d.loc, p.what() +
                                             ": radray's box filter is one pixel wide (radius 0.5); radius " +
                                             formatNumber(r) + " is ignored"});
      r = 0.5;
    } else if (type == "triangle") {
      f.filter = FilterType::Tent;
    } else if (type == "gaussian") {
      f.filter = FilterType::Gaussian;
      const double sigma = p.getFloat("sigma", 0.5);
      if (!(sigma > 0.0)) p.fail("sigma", "parameter 'sigma' of " + p.what() + " must be positive");
      // radray's gaussian has sigma = radius / 4; keep pbrt's sigma.
      if (std::abs(4.0 * sigma - r) > 1e-9)
        mDesc.warnings.push_back({d.loc, p.what() + ": radray's gaussian is cut at 4 sigma; sigma " +
                                             formatNumber(sigma) + " is kept, the support is radius " +
                                             formatNumber(4.0 * sigma) + " instead of " + formatNumber(r)});
      r = 4.0 * sigma;
    } else {
      f.filter = FilterType::Tent;
      p.getFloat("B", 1.0 / 3.0);
      p.getFloat("C", 1.0 / 3.0);
      p.getFloat("tau", 3.0);
      mDesc.warnings.push_back(
          {d.loc, "filter " + quote(type) + " is approximated by a tent (triangle) of the same radius"});
    }
    f.filterRadius = r;
    p.warnUnused(mDesc);
  }

  void integrator(const Directive& d) {
    const std::string& type = d.args[0].text;
    requireName("integrator", type, d.args[0].loc,
                {"ambientocclusion", "aov", "bdpt", "lightpath", "mlt", "path", "randomwalk", "simplepath",
                 "simplevolpath", "sppm", "volpath"});
    Params p(d, "Integrator " + quote(type));
    mDesc.render.loc = d.loc;
    const int64_t depth = p.getInt("maxdepth", 5);
    if (depth < 0) p.fail("maxdepth", "parameter 'maxdepth' of " + p.what() + " must not be negative");
    // pbrt's maxdepth counts bounces (0: emitters only), as radray's path depth does.
    mDesc.render.pathDepth = static_cast<int>(std::min<int64_t>(depth, 1 << 20));
    mDesc.render.mirrorDepth = static_cast<int>(std::min<int64_t>(depth, 1 << 16));
    for (const char* k : {"lightsampler", "regularize", "samplelights", "samplebsdf"}) {
      if (p.has(k)) p.find(k)->used = true;  // sampling choices: the same converged image
    }
    mDesc.warnings.push_back(
        {d.loc,
         "integrator " + quote(type) + " is not modelled; radray renders with its own method (maxdepth read)"});
    p.warnUnused(mDesc);
  }

  // --- materials and textures

  void material(const Directive& d) {
    Definition def;
    def.d = withAttributes(d, "material");
    if (d.name == "Material") {
      def.type = d.args[0].text;
      mState.materialDef = static_cast<int>(mMaterialDefs.size());
      mState.materialName.clear();
    } else {
      def.name = d.args[0].text;
      const Param* t = nullptr;
      for (const Param& p : d.params)
        if (p.name == "type") t = &p;
      if (!t || t->type != "string" || t->strings.size() != 1)
        throw SceneError(d.loc, "MakeNamedMaterial " + quote(def.name) + " needs a parameter \"string type\"");
      t->used = true;
      def.type = t->strings[0];
      if (mNamedMaterials.count(def.name)) {
        throw SceneError(d.args[0].loc,
                         "named material " + quote(def.name) + " is defined twice (first at " +
                             mMaterialDefs[mNamedMaterials[def.name]].d.loc.str() + ")",
                         def.name);
      }
      mNamedMaterials[def.name] = mMaterialDefs.size();
    }
    if (!def.type.empty())
      requireName("material", def.type, d.name == "Material" ? d.args[0].loc : d.loc, materialTypes());
    mMaterialDefs.push_back(std::move(def));
  }

  static std::vector<std::string> materialTypes() {
    return {
        "coateddiffuse", "coatedconductor", "conductor", "dielectric", "diffuse",    "diffusetransmission",
        "hair",          "interface",       "measured",  "mix",        "subsurface", "thindielectric",
        "none"};
  }

  void texture(const Directive& d) {
    Definition def;
    def.d = withAttributes(d, "texture");
    def.name = d.args[0].text;
    const std::string& kind = d.args[1].text;
    if (kind != "float" && kind != "spectrum" && kind != "color" && kind != "rgb")
      throw SceneError(
          d.args[1].loc,
          "texture " + quote(def.name) + ": unknown texture type " + quote(kind) + "; valid types: float, spectrum",
          kind);
    def.spectrum = kind != "float";
    def.type = d.args[2].text;
    requireName("texture class", def.type, d.args[2].loc,
                {"bilerp", "checkerboard", "constant", "directionmix", "dots", "fbm", "imagemap", "marble",
                 "mix", "ptex", "scale", "windy", "wrinkled"});
    auto& table = def.spectrum ? mSpectrumTextures : mFloatTextures;
    table[def.name] = mTextureDefs.size();  // pbrt-v4: a redefinition replaces (with a warning)
    mTextureDefs.push_back(std::move(def));
  }

  /// A material slot: a constant, a named texture, or a default.
  Slot readSlot(const Params& p, const std::string& name, const Rgb& def, bool spectrum, int depth = 0) {
    Slot s;
    s.value = def;
    const Param* q_ = spectrum ? p.take(name, {"rgb", "color", "spectrum", "float", "texture", "blackbody"})
                               : p.take(name, {"float", "texture"});
    if (!q_) return s;
    if (q_->type == "texture") {
      if (q_->strings.size() != 1) p.countError(*q_, 1);
      return textureSlot(q_->strings[0], spectrum, q_->valueLoc, def, depth);
    }
    if (q_->type == "blackbody") {
      if (q_->numbers.empty()) p.countError(*q_, 1);
      s.value = pbrt::blackbodyRgb(q_->numbers[0]);
    } else if (q_->type == "spectrum") {
      s.value = spectrumOf(p, *q_, false);
    } else {
      s.value = rgbOf(p, *q_);
    }
    return s;
  }

  Slot textureSlot(const std::string& name, bool spectrum, const SourceLoc& at, const Rgb& def, int depth) {
    if (depth > kMaxTextureDepth) throw SceneError(at, "texture " + quote(name) + " refers to itself");
    auto& table = spectrum ? mSpectrumTextures : mFloatTextures;
    const auto it = table.find(name);
    if (it == table.end()) {
      std::vector<std::string> names;
      for (const auto& [k, v] : table) names.push_back(k);
      throw SceneError(at,
                       std::string("unknown ") + (spectrum ? "spectrum" : "float") + " texture " + quote(name) +
                           "; defined: " + joinSorted(names),
                       name);
    }
    const Definition& def_ = mTextureDefs[it->second];
    const Params p(def_.d, "Texture " + quote(name));
    Slot s;
    s.value = def;
    const std::string& cls = def_.type;
    if (cls == "constant") {
      s = readSlot(p, "value", Rgb(1.0f), spectrum, depth + 1);
    } else if (cls == "imagemap") {
      const std::string file = p.getString("filename", "");
      if (file.empty())
        throw SceneError(def_.d.loc, "texture " + quote(name) + ": imagemap needs \"string filename\"");
      const fs::path path = resolve(file, def_.d.loc);
      if (path.empty()) p.fail("filename", "texture image " + quote(file) + " not found");
      TextureDesc& t = s.map;
      t.path = path.string();
      t.loc = def_.d.loc;
      t.scale = Rgb(static_cast<float>(p.getFloat("scale", 1.0)));
      const std::string enc = p.getString("encoding", "");
      if (enc == "linear") {
        t.encoding = TextureEncoding::Linear;
      } else if (enc == "sRGB") {
        t.encoding = TextureEncoding::Srgb;
      } else if (!enc.empty()) {
        mDesc.warnings.push_back(
            {def_.d.loc, "texture " + quote(name) + ": encoding " + quote(enc) + " is read as the file's default"});
      }
      if (!spectrum && enc.empty()) t.encoding = TextureEncoding::Linear;  // pbrt: float maps are data
      const std::string wrap = p.getString("wrap", "repeat");
      if (wrap == "clamp" || wrap == "black") {
        t.wrap = TextureWrap::Clamp;
        if (wrap == "black")
          mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) + ": wrap 'black' is read as 'clamp'"});
      } else if (wrap != "repeat") {
        mDesc.warnings.push_back(
            {def_.d.loc, "texture " + quote(name) + ": wrap " + quote(wrap) + " is read as 'repeat'"});
      }
      if (p.getBool("invert", false))
        mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) + ": 'invert' is not modelled (ignored)"});
      readMapping(p, t, name);
      p.getString("filter", "bilinear");  // OIIO filters (mip-mapped)
      p.getFloat("maxanisotropy", 8.0);
      s.value = Rgb(1.0f);
    } else if (cls == "scale") {
      const Slot a = readSlot(p, "tex", Rgb(1.0f), spectrum, depth + 1);
      const Slot b = readSlot(p, "scale", Rgb(1.0f), false, depth + 1);
      if (a.map.present() && b.map.present()) {
        mDesc.warnings.push_back(
            {def_.d.loc,
             "texture " + quote(name) + ": a product of two image maps is not modelled; the second is dropped"});
      }
      s = a.map.present() ? a : b;
      const Rgb other = a.map.present() ? b.value : a.value;
      if (s.map.present()) {
        s.map.scale *= other;
      } else {
        s.value = a.value * b.value;
      }
    } else if (cls == "mix") {
      const Slot a = readSlot(p, "tex1", Rgb(0.0f), spectrum, depth + 1);
      const Slot b = readSlot(p, "tex2", Rgb(1.0f), spectrum, depth + 1);
      const Slot amount = readSlot(p, "amount", Rgb(0.5f), false, depth + 1);
      const float t = amount.value.x;
      if (!a.map.present() && !b.map.present() && !amount.map.present()) {
        s.value = (1.0f - t) * a.value + t * b.value;
      } else {
        s = t < 0.5f ? a : b;
        mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) +
                                                  ": 'mix' with image maps is approximated by its " +
                                                  (t < 0.5f ? "tex1" : "tex2") + " (amount " + formatNumber(t) + ")"});
      }
    } else if (cls == "checkerboard") {
      const Slot a = readSlot(p, "tex1", Rgb(1.0f), spectrum, depth + 1);
      const Slot b = readSlot(p, "tex2", Rgb(0.0f), spectrum, depth + 1);
      s.value = 0.5f * (a.value + b.value);
      mDesc.warnings.push_back(
          {def_.d.loc, "texture " + quote(name) + ": 'checkerboard' is not modelled; its mean colour is used"});
    } else {
      mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) + ": class " + quote(cls) +
                                                " is not modelled; the material's default is used"});
      return s;
    }
    if (!mWarnedTextures.count(it->second)) {
      mWarnedTextures.insert(it->second);
      p.warnUnused(mDesc,
                   {"filename", "scale", "tex", "tex1", "tex2", "amount", "value", "mapping", "uscale",
                    "vscale", "udelta", "vdelta", "encoding", "wrap", "invert", "filter", "maxanisotropy"});
    }
    return s;
  }

  void readMapping(const Params& p, TextureDesc& t, const std::string& name) {
    const std::string mapping = p.getString("mapping", "uv");
    if (mapping != "uv")
      mDesc.warnings.push_back(
          {p.loc(), "texture " + quote(name) + ": mapping " + quote(mapping) + " is not modelled; uv is used"});
    t.uvScale =
        Vec2(static_cast<float>(p.getFloat("uscale", 1.0)), static_cast<float>(p.getFloat("vscale", 1.0)));
    if (p.getFloat("udelta", 0.0) != 0.0 || p.getFloat("vdelta", 0.0) != 0.0)
      mDesc.warnings.push_back(
          {p.loc(), "texture " + quote(name) + ": 'udelta' / 'vdelta' are not modelled (ignored)"});
  }

  /// pbrt-v4's roughness: alpha = sqrt(roughness) with remaproughness (its default).
  float readAlpha(const Params& p, MaterialDesc& m, const std::string& prefix = "") {
    const Slot r = readSlot(p, prefix + "roughness", Rgb(0.0f), false);
    Slot u = r, v = r;
    if (p.has(prefix + "uroughness") || p.has(prefix + "vroughness")) {
      u = readSlot(p, prefix + "uroughness", r.value, false);
      v = readSlot(p, prefix + "vroughness", r.value, false);
    }
    const bool remap = p.getBool("remaproughness", true);
    if (u.map.present() || v.map.present()) {
      m.roughnessMap = u.map.present() ? u.map : v.map;
      m.roughnessMap.encoding = TextureEncoding::Linear;
      if (remap)
        mDesc.warnings.push_back(
            {p.loc(),
             p.what() + ": a roughness map is read as alpha (remaproughness's sqrt is not applied to maps)"});
      return 0.5f;
    }
    double ru = u.value.x, rv = v.value.x;
    if (ru != rv) {
      mDesc.warnings.push_back({p.loc(), p.what() + ": anisotropic roughness (u " + formatNumber(ru) + ", v " +
                                             formatNumber(rv) + ") is not modelled; using their mean"});
    }
    double r_ = 0.5 * (ru + rv);
    if (r_ < 0.0) p.fail(prefix + "roughness", "roughness of " + p.what() + " must not be negative");
    return static_cast<float>(remap ? std::sqrt(r_) : r_);
  }

  /// A microfacet or mirror lobe of reflectance 1 (its Fresnel set by the caller):
  /// a mirror where alpha is 0 (pbrt's smooth case), Torrance-Sparrow GGX otherwise.
  static void setLobe(MaterialDesc& m, float alpha, const Rgb& weight) {
    if (alpha <= 1e-4f && !m.roughnessMap.present()) {
      m.kr = weight;
    } else {
      m.model = SpecularModel::TorranceSparrow;
      m.distribution = MicrofacetDistribution::GGX;  // pbrt's Trowbridge-Reitz
      m.roughness = std::clamp(alpha, 1e-3f, 1.0f);
      m.ks = weight;
    }
  }

  static void setSlot(const Slot& s, Rgb& value, TextureDesc& map) {
    if (s.map.present()) {
      value = Rgb(1.0f);
      map = s.map;
    } else {
      value = s.value;
    }
  }

  /// A dielectric's eta: a float, or a spectrum (named glass, sampled) read at its mean.
  double readEta(const Params& p, const std::string& name, double def) {
    const Param* q_ = p.find(name);
    if (!q_) return def;
    if (q_->type == "float" || q_->type == "integer") return p.getFloat(name, def);
    if (q_->type == "texture") {
      p.take(name, {"texture"});
      mDesc.warnings.push_back(
          {q_->loc, p.what() + ": a textured " + ::radray::quote(name) + " is read as " + formatNumber(def)});
      return def;
    }
    const Param* s = p.take(name, {"spectrum", "rgb"});
    const Rgb c = s->type == "rgb" ? rgbOf(p, *s) : spectrumOf(p, *s, false);
    return (c.x + c.y + c.z) / 3.0;
  }

  MaterialDesc buildMaterial(size_t index, int depth) {
    if (depth > 16) throw SceneError(mMaterialDefs[index].d.loc, "material 'mix' refers to itself");
    const Definition& def = mMaterialDefs[index];
    const std::string what =
        def.name.empty() ? "Material " + quote(def.type) : "material " + quote(def.name) + " (" + def.type + ")";
    const Params p(def.d, what);
    MaterialDesc m;
    m.name = def.name.empty() ? "<anonymous>@" + std::to_string(def.d.loc.line) : def.name;
    m.loc = def.d.loc;
    m.twoSided = true;  // pbrt's BSDFs reflect on both sides
    const std::string& t = def.type;
    if (t == "diffuse") {
      setSlot(readSlot(p, "reflectance", Rgb(0.5f), true), m.kd, m.kdMap);
    } else if (t == "conductor" || t == "coatedconductor") {
      const std::string pre = t == "conductor" ? "" : "conductor.";
      if (t == "coatedconductor") {
        readSlot(p, "interface.roughness", Rgb(0.0f), false);
        readSlot(p, "interface.uroughness", Rgb(0.0f), false);
        readSlot(p, "interface.vroughness", Rgb(0.0f), false);
        readEta(p, "interface.eta", 1.5);
        for (const char* k : {"thickness", "g", "albedo", "maxdepth", "nsamples"})
          if (p.has(k)) p.find(k)->used = true;
        mDesc.warnings.push_back(
            {def.d.loc, what + " is approximated by its conductor alone (the coating is not modelled)"});
      }
      m.fresnel = FresnelModel::Conductor;
      if (p.has("reflectance")) {
        // pbrt-v4: eta = 1 and k = 2 sqrt(r) / sqrt(1 - r), whose normal-incidence Fresnel is r.
        const Slot r = readSlot(p, "reflectance", Rgb(0.5f), true);
        if (r.map.present())
          mDesc.warnings.push_back(
              {def.d.loc, what + ": a 'reflectance' map of a conductor is not modelled; its scale is used"});
        const Rgb rc = r.map.present() ? r.map.scale : r.value;
        m.eta = Rgb(1.0f);
        for (int c = 0; c < 3; ++c) {
          const float rr = std::clamp(rc[c], 0.0f, 0.9999f);
          m.k[c] = 2.0f * std::sqrt(rr) / std::sqrt(1.0f - rr);
        }
      } else {
        m.eta = readSlot(p, pre + "eta", *pbrt::namedSpectrum("metal-Cu-eta"), true).value;
        m.k = readSlot(p, pre + "k", *pbrt::namedSpectrum("metal-Cu-k"), true).value;
      }
      setLobe(m, readAlpha(p, m, pre), Rgb(1.0f));
    } else if (t == "coateddiffuse") {
      setSlot(readSlot(p, "reflectance", Rgb(0.5f), true), m.kd, m.kdMap);
      const double eta = readEta(p, "eta", 1.5);
      const double f0 = ((eta - 1.0) / (eta + 1.0)) * ((eta - 1.0) / (eta + 1.0));
      m.fresnel = FresnelModel::Schlick;
      m.f0 = Rgb(static_cast<float>(f0));
      setLobe(m, readAlpha(p, m), Rgb(1.0f));
      for (const char* k : {"thickness", "g", "albedo", "maxdepth", "nsamples"})
        if (p.has(k)) p.find(k)->used = true;
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.4g", f0);
      mDesc.warnings.push_back(
          {def.d.loc, what + " is approximated as diffuse + Schlick-Fresnel specular (f0 " + buf +
                          "); the coating's transmission, thickness and albedo are not modelled"});
    } else if (t == "dielectric" || t == "thindielectric") {
      // radray's glass (GlassType): eta is the inside's index over the outside's; a
      // spectral eta is read at its mean (no dispersion).
      m.glass = t == "thindielectric" ? GlassType::Thin : GlassType::Dielectric;
      m.ior = static_cast<float>(readEta(p, "eta", 1.5));
      if (!(m.ior > 0.0f && std::isfinite(m.ior)))
        p.fail("eta", "'eta' of " + what + " must be positive, got " + formatNumber(m.ior));
      if (t == "dielectric") {
        MaterialDesc rough;  // pbrt's rough dielectric: read, approximated as smooth
        const float alpha = readAlpha(p, rough);
        // pbrt-v4's TrowbridgeReitz is "effectively smooth" below alpha 1e-3.
        if (alpha >= 1e-3f || rough.roughnessMap.present())
          mDesc.warnings.push_back(
              {def.d.loc, what + " is approximated as a smooth dielectric (its roughness, alpha " +
                              (rough.roughnessMap.present() ? std::string("map") : formatNumber(alpha)) + ", is not modelled)"});
      }
    } else if (t == "diffusetransmission") {
      setSlot(readSlot(p, "reflectance", Rgb(0.25f), true), m.kd, m.kdMap);
      readSlot(p, "transmittance", Rgb(0.25f), true);
      p.getFloat("scale", 1.0);
      mDesc.warnings.push_back(
          {def.d.loc, what + " is approximated as diffuse reflection; its transmittance is not modelled"});
    } else if (t == "mix") {
      const Param* mats = p.take("materials", {"string"});
      if (!mats || mats->strings.size() != 2)
        throw SceneError(def.d.loc, what + " needs \"string materials\" with two material names");
      const Slot amount = readSlot(p, "amount", Rgb(0.5f), false);
      const float a = amount.map.present() ? 0.5f : amount.value.x;
      const std::string& pick = mats->strings[a <= 0.5f ? 0 : 1];
      const auto it = mNamedMaterials.find(pick);
      if (it == mNamedMaterials.end())
        throw SceneError(mats->valueLoc,
                         "unknown named material " + quote(pick) + " in " + what + "; defined: " + namedList(),
                         pick);
      const std::string name = m.name;
      const SourceLoc loc = m.loc;
      m = buildMaterial(it->second, depth + 1);
      m.name = name;
      m.loc = loc;
      mDesc.warnings.push_back({def.d.loc, what + " is approximated by the material it weights more, " +
                                               quote(pick) + " (amount " + formatNumber(a) + ")"});
    } else if (t == "interface" || t == "none" || t.empty()) {
      m.kd = Rgb(0.0f);  // its shapes are not added (see finishMaterials)
    } else {             // hair, measured, subsurface
      const Slot r = p.has("reflectance") ? readSlot(p, "reflectance", Rgb(0.5f), true) : Slot{Rgb(0.5f), {}};
      setSlot(r, m.kd, m.kdMap);
      mDesc.warnings.push_back({def.d.loc, what + ": material '" + t +
                                               "' is not modelled; approximated as diffuse (reflectance " +
                                               (r.map.present() ? std::string("map") : formatNumber(m.kd.x)) + ")"});
    }
    if (p.has("displacement")) {
      p.find("displacement")->used = true;
      mDesc.warnings.push_back(
          {p.find("displacement")->loc, what + ": 'displacement' is not modelled (ignored)"});
    }
    if (p.has("normalmap")) {
      p.find("normalmap")->used = true;
      mDesc.warnings.push_back({p.find("normalmap")->loc, what + ": 'normalmap' is not modelled (ignored)"});
    }
    if (depth == 0) p.warnUnused(mDesc, {"type"});
    return m;
  }

  std::string namedList() const {
    std::vector<std::string> names;
    for (const auto& [k, v] : mNamedMaterials) names.push_back(k);
    return joinSorted(names);
  }

  bool invisibleType(const std::string& t) const { return t == "interface" || t == "none" || t.empty(); }

  /// Every material definition becomes a MaterialDesc (in order); shapes get theirs.
  void finishMaterials() {
    std::vector<int> indexOf(mMaterialDefs.size(), -1);
    for (size_t i = 0; i < mMaterialDefs.size(); ++i) {
      if (invisibleType(mMaterialDefs[i].type)) continue;
      indexOf[i] = static_cast<int>(mDesc.materials.size());
      mDesc.materials.push_back(buildMaterial(i, 0));
    }
    std::vector<bool> drop(mDesc.shapes.size(), false);
    for (const PendingShape& ps : mPending) {
      int def = ps.materialDef;
      if (!ps.materialName.empty()) {
        const auto it = mNamedMaterials.find(ps.materialName);
        if (it == mNamedMaterials.end())
          throw SceneError(ps.loc,
                           "unknown named material " + quote(ps.materialName) + "; defined: " + namedList(),
                           ps.materialName);
        def = static_cast<int>(it->second);
      }
      ShapeDesc& s = mDesc.shapes[ps.shape];
      if (def < 0) {
        s.material = defaultMaterial();
      } else if (invisibleType(mMaterialDefs[static_cast<size_t>(def)].type)) {
        drop[ps.shape] = true;
        if (!s.emission) {
          mDesc.warnings.push_back(
              {s.loc,
               "shape with material 'interface' (a boundary of media, invisible in pbrt) is not added"});
        } else {
          s.material = defaultMaterial();
          drop[ps.shape] = false;
        }
      } else {
        s.material = indexOf[static_cast<size_t>(def)];
      }
    }
    for (size_t i = mDesc.shapes.size(); i-- > 0;)
      if (drop[i]) mDesc.shapes.erase(mDesc.shapes.begin() + static_cast<ptrdiff_t>(i));
  }

  int defaultMaterial() {
    if (mDefaultMaterial < 0) {
      MaterialDesc m;  // pbrt's default: diffuse, reflectance 0.5
      m.name = "<default>";
      m.loc = SourceLoc{mDesc.path, 0, 0};
      m.kd = Rgb(0.5f);
      m.twoSided = true;
      mDefaultMaterial = static_cast<int>(mDesc.materials.size());
      mDesc.materials.push_back(std::move(m));
    }
    return mDefaultMaterial;
  }

  // --- lights

  /// A light's "float scale"; pbrt-v3's spectral scale ("rgb scale") is read too, warned.
  Rgb lightScale(const Params& p) {
    const Param* q_ = p.find("scale");
    if (q_ &&
        (q_->type == "rgb" || q_->type == "color" || q_->type == "spectrum" || q_->type == "blackbody")) {
      p.take("scale", {"rgb", "color", "spectrum", "blackbody"});
      mDesc.warnings.push_back({q_->loc, "pbrt-v3's spectral 'scale' of " + p.what() +
                                             " is read as a colour (pbrt-v4 takes a float)"});
      if (q_->type == "blackbody") return pbrt::blackbodyRgb(q_->numbers.empty() ? 0.0 : q_->numbers[0]);
      return q_->type == "spectrum" ? spectrumOf(p, *q_, false) : rgbOf(p, *q_);
    }
    return Rgb(static_cast<float>(p.getFloat("scale", 1.0)));
  }

  void areaLight(const Directive& d0) {
    const Directive d = withAttributes(d0, "light");
    const std::string& type = d.args[0].text;
    requireName("area light", type, d.args[0].loc, {"diffuse"});
    Params p(d, "AreaLightSource " + quote(type));
    AreaLight a;
    a.loc = d.loc;
    const Rgb L = readIlluminant(p, "L", Rgb(1.0f));
    a.radiance = L * lightScale(p);
    a.twoSided = p.getBool("twosided", false);
    a.power = p.getFloat("power", -1.0);
    if (p.has("filename")) {
      p.take("filename", {"string"});
      mDesc.warnings.push_back({d.loc, p.what() + ": an image 'filename' is not modelled; L is used"});
    }
    if (!isFinite(a.radiance) || a.radiance.x < 0.0f || a.radiance.y < 0.0f || a.radiance.z < 0.0f)
      throw SceneError(d.loc, p.what() + ": the radiance must be finite and not negative");
    p.warnUnused(mDesc);
    mState.area = a;
  }

  void light(const Directive& d0) {
    const Directive d = withAttributes(d0, "light");
    const std::string& type = d.args[0].text;
    requireName("light", type, d.args[0].loc,
                {"distant", "goniometric", "infinite", "point", "projection", "spot"});
    Params p(d, "LightSource " + quote(type));
    if (type == "goniometric" || type == "projection") {
      mDesc.warnings.push_back(
          {d.loc, "light " + quote(type) +
                      " is not supported (ignored); supported lights: distant, infinite, point, spot"});
      return;
    }
    const Rgb scale = lightScale(p);
    const double power = p.getFloat("power", -1.0);
    const DMat4& m = mState.ctm;
    if (!allFinite(m)) throw SceneError(d.loc, p.what() + ": the current transform is not finite");
    if (type == "infinite") {
      infinite(p, d, scale);
      return;
    }
    LightDesc l;
    l.loc = d.loc;
    if (type == "point" || type == "spot") {
      const Rgb I = readIlluminant(p, "I", Rgb(1.0f)) * scale;  // W/sr
      const std::vector<double> from = p.getNumbers("from", {"point3", "point"}, 3);
      const DVec3 f = from.empty() ? DVec3(0.0) : DVec3(from[0], from[1], from[2]);
      l.position = transformPoint(m, f);
      l.intensity = I;
      if (type == "point") {
        l.type = LightType::Point;
        if (power > 0.0) l.intensity *= static_cast<float>(power / (4.0 * kPiD));  // pbrt-v4: k_e = 4 pi
      } else {
        l.type = LightType::Spot;
        const std::vector<double> to = p.getNumbers("to", {"point3", "point"}, 3);
        const DVec3 t = to.empty() ? DVec3(0.0, 0.0, 1.0) : DVec3(to[0], to[1], to[2]);
        const DVec3 dir = transformDir(m, t - f);
        if (!(glm::length(dir) > 0.0)) p.fail("to", p.what() + ": 'from' and 'to' are the same point");
        l.direction = glm::normalize(dir);
        const double cone = p.getFloat("coneangle", 30.0), delta = p.getFloat("conedelta", 5.0);
        if (!(cone > 0.0 && cone <= 180.0))
          p.fail("coneangle",
                 "parameter 'coneangle' of " + p.what() + " must be in (0, 180] degrees, got " + formatNumber(cone));
        if (!(delta >= 0.0))
          p.fail("conedelta", "parameter 'conedelta' of " + p.what() + " must not be negative");
        l.cutoffDeg = cone;
        l.falloffDeg = std::max(0.0, cone - delta);
        l.falloffCurve = SpotFalloff::Smooth;  // pbrt's smoothstep in cos(theta)
        if (power > 0.0) {
          const double cs = std::cos(l.falloffDeg * kPiD / 180.0), ce = std::cos(cone * kPiD / 180.0);
          l.intensity *=
              static_cast<float>(power / (2.0 * kPiD * ((1.0 - cs) + (cs - ce) / 2.0)));  // pbrt-v4's k_e
        }
      }
    } else {  // distant
      l.type = LightType::Directional;
      const Rgb L = readIlluminant(p, "L", Rgb(1.0f)) * scale;
      const std::vector<double> from = p.getNumbers("from", {"point3", "point"}, 3);
      const std::vector<double> to = p.getNumbers("to", {"point3", "point"}, 3);
      const DVec3 f = from.empty() ? DVec3(0.0) : DVec3(from[0], from[1], from[2]);
      const DVec3 t = to.empty() ? DVec3(0.0, 0.0, 1.0) : DVec3(to[0], to[1], to[2]);
      const DVec3 dir = transformDir(m, t - f);  // the light travels from 'from' to 'to'
      if (!(glm::length(dir) > 0.0)) p.fail("to", p.what() + ": 'from' and 'to' are the same point");
      l.direction = glm::normalize(dir);
      l.irradiance = L;  // W/m^2 on a surface facing the light
      const double e = p.getFloat("illuminance", -1.0);
      if (e > 0.0) l.irradiance *= static_cast<float>(e);
      if (power > 0.0)
        mDesc.warnings.push_back(
            {d.loc,
             p.what() +
                 ": 'power' is not read by pbrt-v4's distant light (it takes 'illuminance'); ignored"});
    }
    if (!isFinite(l.intensity) || !isFinite(l.irradiance))
      throw SceneError(d.loc, p.what() + ": the emission must be finite");
    p.warnUnused(mDesc);
    mDesc.lights.push_back(l);
  }

  void infinite(const Params& p, const Directive& d, const Rgb& scale) {
    const std::string file = p.getString("filename", "");
    const bool hasL = p.has("L");
    if (!file.empty() && hasL)
      throw SceneError(d.loc, p.what() + ": give either 'L' or 'filename', not both");
    if (p.has("portal")) {
      p.take("portal", {"point3", "point"});
      mDesc.warnings.push_back({d.loc, p.what() + ": 'portal' (a sampling aid) is ignored"});
    }
    const double e = p.getFloat("illuminance", -1.0);
    if (file.empty()) {
      Rgb L = readIlluminant(p, "L", Rgb(1.0f)) * scale;
      if (e > 0.0) L *= static_cast<float>(e / kPiD);  // pbrt-v4: a constant sky's k_e is pi
      mDesc.render.ambient += L;                       // uniform radiance from every direction
      p.warnUnused(mDesc);
      return;
    }
    if (e > 0.0) mInfinitePower = d.loc;
    if (mDesc.environment.type != EnvironmentType::None)
      throw SceneError(d.loc, "only one image infinite light is supported (the first is at " +
                                  mDesc.environment.loc.str() + ")");
    const fs::path path = resolve(file, d.loc);
    if (path.empty()) p.fail("filename", "environment image " + quote(file) + " not found");
    const auto src = loadEnvironmentImage(path.string(), p.find("filename")->valueLoc);
    EnvironmentDesc& env = mDesc.environment;
    env.loc = d.loc;
    env.type = EnvironmentType::Map;
    env.scale = (scale.x + scale.y + scale.z) / 3.0f;
    if (scale.x != scale.y || scale.y != scale.z)
      mDesc.warnings.push_back(
          {d.loc, p.what() + ": a coloured 'scale' of an image light is read as its mean"});
    env.toWorld = withUnitAxes(mState.ctm);
    env.toWorld[3] = glm::dvec4(0.0, 0.0, 0.0, 1.0);
    if (src->width == src->height) {
      env.image = equalAreaToLatLong(*src);
    } else if (src->width == 2 * src->height) {
      env.image = pbrtLatLongToRadray(*src);
      mDesc.warnings.push_back(
          {d.loc,
           p.what() +
               ": a 2:1 image is read as pbrt-v3's lat-long map (pbrt-v4 expects an equal-area square)"});
    } else {
      p.fail("filename",
             p.what() +
                 ": the image must be square (pbrt-v4's equal-area octahedral map) or 2:1 (lat-long), got " +
                 std::to_string(src->width) + " x " + std::to_string(src->height));
    }
    p.warnUnused(mDesc);
  }

  static Rgb bilinear(const EnvironmentImage& img, double x, double y) {
    x = std::clamp(x, 0.0, img.width - 1.0);
    y = std::clamp(y, 0.0, img.height - 1.0);
    const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
    const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    const auto at = [&](int i, int j) {
      const size_t k = (static_cast<size_t>(j) * img.width + i) * 3;
      return Rgb(img.rgb[k], img.rgb[k + 1], img.rgb[k + 2]);
    };
    return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) +
           fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
  }

  /// radray's lat-long direction (Mitsuba's envmap: u = atan2(d.x, -d.z) / 2 pi,
  /// v = acos(d.y) / pi) at the centre of pixel (i, j) of a w x h map.
  static DVec3 latLongDirection(int i, int j, int w, int h) {
    const double phi = 2.0 * kPiD * (i + 0.5) / w, theta = kPiD * (j + 0.5) / h;
    return DVec3(std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi));
  }

  template <class Lookup>
  static std::shared_ptr<const EnvironmentImage> resample(const EnvironmentImage& src, int w, int h,
                                                          Lookup&& lookup) {
    auto out = std::make_shared<EnvironmentImage>();
    out->path = src.path;
    out->width = w;
    out->height = h;
    out->rgb.resize(static_cast<size_t>(w) * h * 3);
    for (int j = 0; j < h; ++j) {
      for (int i = 0; i < w; ++i) {
        const Rgb c = lookup(latLongDirection(i, j, w, h));
        const size_t k = (static_cast<size_t>(j) * w + i) * 3;
        out->rgb[k] = c.x, out->rgb[k + 1] = c.y, out->rgb[k + 2] = c.z;
      }
    }
    return out;
  }

  /// pbrt-v4's equal-area octahedral map (Clarberg 2008) as a 2N x N lat-long map in
  /// the light's own frame (env.toWorld places it).
  static std::shared_ptr<const EnvironmentImage> equalAreaToLatLong(const EnvironmentImage& src) {
    const int n = src.width;
    return resample(src, 2 * n, n, [&](const DVec3& d) {
      // The inverse of the octahedral equal-area map, per quadrant of |d|.
      const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
      const double r = std::sqrt(std::max(0.0, 1.0 - az));
      const double phi = std::atan2(ay, ax) * 2.0 / kPiD;  // in [0, 1]
      double v = phi * r, u = r - v;
      if (d.z < 0.0) {
        const double uu = 1.0 - v, vv = 1.0 - u;
        u = uu, v = vv;
      }
      u = std::copysign(u, d.x);
      v = std::copysign(v, d.y);
      return bilinear(src, (u + 1.0) * 0.5 * n - 0.5, (v + 1.0) * 0.5 * n - 0.5);
    });
  }

  /// pbrt-v3's lat-long map (u = phi / 2 pi with phi = atan2(d.y, d.x), v = theta / pi
  /// from +z) resampled to radray's convention in the light's frame.
  static std::shared_ptr<const EnvironmentImage> pbrtLatLongToRadray(const EnvironmentImage& src) {
    return resample(src, src.width, src.height, [&](const DVec3& d) {
      double phi = std::atan2(d.y, d.x);
      if (phi < 0.0) phi += 2.0 * kPiD;
      const double theta = std::acos(std::clamp(d.z, -1.0, 1.0));
      return bilinear(src, phi / (2.0 * kPiD) * src.width - 0.5, theta / kPiD * src.height - 0.5);
    });
  }

  // --- shapes

  void shape(const Directive& d0) {
    const Directive d = withAttributes(d0, "shape");
    const std::string& type = d.args[0].text;
    requireName(
        "shape", type, d.args[0].loc,
        {"bilinearmesh", "curve", "cylinder", "disk", "loopsubdiv", "plymesh", "sphere", "trianglemesh"});
    Params p(d, "Shape " + quote(type));
    if (type == "curve") {
      mDesc.warnings.push_back({d.loc,
                                "shape 'curve' is not supported (ignored); supported shapes: "
                                "bilinearmesh, cylinder, disk, loopsubdiv, plymesh, sphere, trianglemesh"});
      return;
    }
    if (!allFinite(mState.ctm)) throw SceneError(d.loc, p.what() + ": the current transform is not finite");
    ShapeDesc s;
    s.id = type + "@" + std::to_string(d.loc.line);
    s.loc = d.loc;
    s.toWorld = mState.ctm;
    if (type == "trianglemesh" || type == "bilinearmesh" || type == "loopsubdiv") {
      s.type = ShapeType::Mesh;
      s.mesh = meshFromParams(p, type);
    } else if (type == "plymesh") {
      s.type = ShapeType::Mesh;
      s.mesh = plyMesh(p);
    } else if (type == "sphere") {
      s.type = ShapeType::Sphere;
      const double r = p.getFloat("radius", 1.0);
      if (!(r > 0.0))
        p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
      const double zmin = p.getFloat("zmin", -r), zmax = p.getFloat("zmax", r),
                   phimax = p.getFloat("phimax", 360.0);
      if (zmin > -r || zmax < r || phimax < 360.0)
        mDesc.warnings.push_back(
            {d.loc,
             p.what() + ": a partial sphere (zmin, zmax, phimax) is not modelled; the whole sphere is used"});
      s.toWorld = s.toWorld * scaleMatrix(DVec3(r));
      if (!mSphere) {
        // pbrt's sphere uv: u = phi / 2 pi (as radray's), v = 1 - theta / pi (theta from +z).
        auto m = std::make_shared<TriMesh>(makeSphere());
        for (Vec2& uv : m->uvs) uv.y = 1.0f - uv.y;
        mSphere = m;
      }
      s.mesh = mSphere;
    } else if (type == "cylinder") {
      s.type = ShapeType::Mesh;
      const double r = p.getFloat("radius", 1.0), z0 = p.getFloat("zmin", -1.0), z1 = p.getFloat("zmax", 1.0);
      const double phiMax = std::clamp(p.getFloat("phimax", 360.0), 0.0, 360.0);
      if (!(r > 0.0))
        p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
      if (!(z1 > z0)) p.fail("zmax", "parameter 'zmax' of " + p.what() + " must be above 'zmin'");
      if (!(phiMax > 0.0)) p.fail("phimax", "parameter 'phimax' of " + p.what() + " must be positive");
      s.mesh = cylinderMesh(r, z0, z1, phiMax);
    } else {  // disk
      s.type = ShapeType::Disk;
      const double r = p.getFloat("radius", 1.0), h = p.getFloat("height", 0.0);
      if (!(r > 0.0))
        p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
      if (p.getFloat("innerradius", 0.0) > 0.0 || p.getFloat("phimax", 360.0) < 360.0)
        mDesc.warnings.push_back({d.loc, p.what() + ": an annulus or partial disk (innerradius, phimax) is "
                                                    "not modelled; the whole disk is used"});
      s.toWorld = s.toWorld * translateMatrix(DVec3(0.0, 0.0, h)) * scaleMatrix(DVec3(r));
      if (!mDisk) {
        // pbrt's disk uv: u = phi / 2 pi, v = 1 - r (radray's, Mitsuba's: u = r, v = phi / 2 pi).
        auto m = std::make_shared<TriMesh>(makeDisk());
        for (Vec2& uv : m->uvs) uv = Vec2(uv.y, 1.0f - uv.x);
        mDisk = m;
      }
      s.mesh = mDisk;
    }
    // pbrt: the front (the side an area light emits to) follows N where the mesh has
    // normals (meshFromParams orients each triangle by them), the winding otherwise;
    // ReverseOrientation flips it (and N).
    s.flipNormals = mState.reverse;
    if (p.has("alpha")) {
      p.find("alpha")->used = true;
      mDesc.warnings.push_back(
          {p.find("alpha")->loc, p.what() + ": 'alpha' (cut-outs) is not modelled; the shape is opaque"});
    }
    for (const char* k : {"emissionfilename", "displacement", "edgelength"}) {
      if (!p.has(k)) continue;
      p.find(k)->used = true;
      mDesc.warnings.push_back({p.find(k)->loc, p.what() + ": " + quote(k) + " is not modelled (ignored)"});
    }
    if (mState.area) {
      if (mInObject) {
        mDesc.warnings.push_back(
            {d.loc,
             "area lights inside ObjectBegin are not supported (as in pbrt-v4); the shape does not emit"});
      } else {
        const AreaLight& a = *mState.area;
        Rgb L = a.radiance;
        if (a.power > 0.0) {
          // pbrt-v4 gives each triangle the power: L = power / (sides pi area_triangle).
          // radray's emitter is the whole shape: the mean triangle's area is used.
          double total = 0.0, lo = 1e300, hi = 0.0;
          for (const UVec3& t : s.mesh->indices) {
            const double ta = triangleArea(s.toWorld, *s.mesh, t);
            total += ta, lo = std::min(lo, ta), hi = std::max(hi, ta);
          }
          const double n = static_cast<double>(s.mesh->indices.size());
          const bool analytic = s.type == ShapeType::Sphere || s.type == ShapeType::Disk;
          const double area = analytic ? total : total / n;  // pbrt's sphere and disk are one shape
          if (!analytic && hi > 1.01 * lo)
            mDesc.warnings.push_back(
                {a.loc,
                 "'power' of an area light: pbrt-v4 gives each triangle the power; radray uses the mean "
                 "triangle's area (triangles differ in area here)"});
          if (area > 0.0) L *= static_cast<float>(a.power / ((a.twoSided ? 2.0 : 1.0) * kPiD * area));
          if (!isFinite(L))
            throw SceneError(a.loc, "'power' of the area light gives a radiance that is not finite");
        }
        s.emission = L;
        s.emitTwoSided = a.twoSided;
      }
    }
    p.warnUnused(mDesc);
    PendingShape ps{0, mState.materialName, mState.materialDef, d.loc};
    if (mInObject) {
      ObjectDef& o = mObjects[mObjectName];
      ps.shape = o.shapes.size();
      o.shapes.push_back(std::move(s));
      o.pending.push_back(ps);
    } else {
      ps.shape = mDesc.shapes.size();
      mDesc.shapes.push_back(std::move(s));
      mPending.push_back(ps);
    }
  }

  /// pbrt's cylinder (an open tube about z, normals outward), 64 segments a full turn,
  /// with pbrt's uv: u = phi / phimax, v = (z - zmin) / (zmax - zmin).
  static std::shared_ptr<const TriMesh> cylinderMesh(double r, double z0, double z1, double phiMaxDeg) {
    auto m = std::make_shared<TriMesh>();
    const int n = std::max(3, static_cast<int>(std::ceil(64.0 * phiMaxDeg / 360.0)));
    for (int j = 0; j <= n; ++j) {
      const double t = static_cast<double>(j) / n, phi = t * phiMaxDeg * kPiD / 180.0;
      const Vec3 radial(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f);
      for (int k = 0; k < 2; ++k) {
        m->positions.push_back(Vec3(static_cast<float>(r) * radial.x, static_cast<float>(r) * radial.y,
                                    static_cast<float>(k == 0 ? z0 : z1)));
        m->normals.push_back(radial);
        m->uvs.emplace_back(static_cast<float>(t), static_cast<float>(k));
      }
    }
    for (int j = 0; j < n; ++j) {
      const auto a = static_cast<uint32_t>(2 * j), b = a + 2, c = a + 3, e = a + 1;
      m->indices.emplace_back(a, b, c);  // counter-clockwise seen from outside
      m->indices.emplace_back(a, c, e);
    }
    return m;
  }

  std::shared_ptr<const TriMesh> meshFromParams(const Params& p, const std::string& type) {
    auto mesh = std::make_shared<TriMesh>();
    const std::vector<double> P = p.getNumbers("P", {"point3", "point"}, 3);
    if (P.empty()) throw SceneError(p.loc(), p.what() + " needs \"point3 P\"");
    const size_t nv = P.size() / 3;
    if (nv > (size_t(1) << 31)) throw SceneError(p.loc(), p.what() + ": too many vertices");
    for (size_t i = 0; i < nv; ++i) mesh->positions.emplace_back(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
    const size_t corners = type == "bilinearmesh" ? 4 : 3;
    std::vector<double> idx = p.getNumbers("indices", {"integer"}, corners);
    if (idx.empty()) {
      if (nv != corners)
        throw SceneError(p.loc(), p.what() + " needs \"integer indices\" (it has " + std::to_string(nv) +
                                      " vertices, not " + std::to_string(corners) + ")");
      for (size_t i = 0; i < corners; ++i) idx.push_back(static_cast<double>(i));
    }
    for (double v : idx) {
      if (v < 0.0 || v >= static_cast<double>(nv) || v != std::floor(v))
        p.fail("indices", "parameter 'indices' of " + p.what() + ": index " + formatNumber(v) + " is out of range (" +
                              std::to_string(nv) + " vertices)");
    }
    const std::vector<double> N = p.getNumbers("N", {"normal", "normal3"}, 3);
    if (!N.empty()) {
      if (N.size() != P.size())
        p.fail("N", "parameter 'N' of " + p.what() + " needs one normal per vertex (" + std::to_string(nv) +
                        "), got " + std::to_string(N.size() / 3));
      for (size_t i = 0; i < nv; ++i) {
        const DVec3 n(N[3 * i], N[3 * i + 1], N[3 * i + 2]);
        const double len = glm::length(n);
        mesh->normals.push_back(len > 0.0 ? Vec3(n / len) : Vec3(0.0f, 0.0f, 1.0f));
      }
    }
    std::vector<double> uv = p.getNumbers("uv", {"point2", "float"}, 2);
    if (uv.empty()) uv = p.getNumbers("st", {"point2", "float"}, 2);
    if (!uv.empty()) {
      if (uv.size() / 2 != nv)
        p.fail("uv", "parameter 'uv' of " + p.what() + " needs one point2 per vertex (" + std::to_string(nv) +
                         "), got " + std::to_string(uv.size() / 2));
      for (size_t i = 0; i < nv; ++i) mesh->uvs.emplace_back(uv[2 * i], uv[2 * i + 1]);
    }
    if (uv.empty() && corners == 4 && idx.size() == 4 && nv == 4 &&
        std::set<double>(idx.begin(), idx.end()).size() == 4) {
      // One bilinear patch without uv: pbrt's patch parameterisation, p00 (0,0) ... p11 (1,1).
      mesh->uvs.resize(4);
      const Vec2 c[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)};
      for (int k = 0; k < 4; ++k) mesh->uvs[static_cast<size_t>(idx[static_cast<size_t>(k)])] = c[k];
    }
    if (p.has("S")) p.take("S", {"vector3", "vector"});
    if (p.has("faceIndices")) p.take("faceIndices", {"integer"});
    bool nonPlanar = false;
    const auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
      UVec3 t(a, b, c);
      if (mesh->hasNormals()) {
        // pbrt orients the geometric normal by the shading normals (N is authoritative).
        const DVec3 ng = glm::cross(DVec3(mesh->positions[b] - mesh->positions[a]),
                                    DVec3(mesh->positions[c] - mesh->positions[a]));
        const DVec3 ns = DVec3(mesh->normals[a] + mesh->normals[b] + mesh->normals[c]);
        if (glm::dot(ng, ns) < 0.0) std::swap(t[1], t[2]);
      }
      mesh->indices.push_back(t);
    };
    if (corners == 4) {
      // pbrt's bilinear patch corners are p00, p10, p01, p11: two triangles per patch.
      for (size_t i = 0; i < idx.size(); i += 4) {
        const auto v00 = static_cast<uint32_t>(idx[i]), v10 = static_cast<uint32_t>(idx[i + 1]);
        const auto v01 = static_cast<uint32_t>(idx[i + 2]), v11 = static_cast<uint32_t>(idx[i + 3]);
        const DVec3 a(mesh->positions[v00]), b(mesh->positions[v10]), c(mesh->positions[v01]),
            e(mesh->positions[v11]);
        const DVec3 n = glm::cross(b - a, c - a);
        const double size = std::max(glm::length(b - a), glm::length(c - a));
        if (glm::length(n) > 0.0 && std::abs(glm::dot(glm::normalize(n), e - a)) > 1e-3 * size)
          nonPlanar = true;
        add(v00, v10, v11);
        add(v00, v11, v01);
      }
      if (nonPlanar)
        mDesc.warnings.push_back(
            {p.loc(), p.what() + ": non-planar bilinear patches are approximated by two triangles each"});
    } else {
      for (size_t i = 0; i < idx.size(); i += 3)
        add(static_cast<uint32_t>(idx[i]), static_cast<uint32_t>(idx[i + 1]),
            static_cast<uint32_t>(idx[i + 2]));
    }
    if (type == "loopsubdiv") {
      const int64_t levels = p.getInt("levels", 3);
      if (levels > 0)
        mDesc.warnings.push_back(
            {p.loc(),
             p.what() + ": Loop subdivision is not applied; the control mesh is rendered as it is (levels " +
                 std::to_string(levels) + ")"});
    }
    return mesh;
  }

  std::shared_ptr<const TriMesh> plyMesh(const Params& p) {
    const std::string file = p.getString("filename", "");
    if (file.empty()) throw SceneError(p.loc(), p.what() + " needs \"string filename\"");
    const Param* fp = p.find("filename");
    const fs::path path = resolve(file, p.loc());
    if (path.empty()) throw SceneError(fp->valueLoc, "mesh file " + quote(file) + " not found", file);
    std::string name = path.string();
    TempFile tmp;
    const std::string lower = [&] {
      std::string s = name;
      for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      return s;
    }();
    if (lower.size() > 3 && lower.compare(lower.size() - 3, 3, ".gz") == 0) {
      tmp.path = (fs::temp_directory_path() / ("radray-pbrt-" + std::to_string(::getpid()) + "-" +
                                               std::to_string(mTempCounter++) + ".ply"))
                     .string();
      gunzip(name, tmp.path, fp->valueLoc);
      name = tmp.path;
    }
    std::vector<ShapeDesc> parts;
    try {
      parts = loadMeshFile(name, fp->valueLoc, mDesc, false, MeshFileParts::Whole);
    } catch (const SceneError& e) {
      if (tmp.path.empty()) throw;
      std::string msg = e.message();
      const size_t at = msg.find(tmp.path);
      if (at != std::string::npos) msg.replace(at, tmp.path.size(), path.string());
      throw SceneError(e.loc(), msg, e.text());
    }
    auto mesh = std::make_shared<TriMesh>();
    bool normals = true, uvs = true;
    for (const ShapeDesc& s : parts) normals = normals && s.mesh->hasNormals(), uvs = uvs && s.mesh->hasUvs();
    for (const ShapeDesc& s : parts) {
      const auto base = static_cast<uint32_t>(mesh->positions.size());
      for (size_t i = 0; i < s.mesh->positions.size(); ++i) {
        mesh->positions.push_back(Vec3(transformPoint(s.toWorld, DVec3(s.mesh->positions[i]))));
        if (normals)
          mesh->normals.push_back(
              Vec3(glm::normalize(transformNormal(s.toWorld, DVec3(s.mesh->normals[i])))));
        if (uvs) mesh->uvs.push_back(s.mesh->uvs[i]);
      }
      for (const UVec3& t : s.mesh->indices) {
        UVec3 tt = t + UVec3(base);
        if (normals) {
          const DVec3 ng = glm::cross(DVec3(mesh->positions[tt[1]] - mesh->positions[tt[0]]),
                                      DVec3(mesh->positions[tt[2]] - mesh->positions[tt[0]]));
          const DVec3 ns = DVec3(mesh->normals[tt[0]] + mesh->normals[tt[1]] + mesh->normals[tt[2]]);
          if (glm::dot(ng, ns) < 0.0) std::swap(tt[1], tt[2]);
        }
        mesh->indices.push_back(tt);
      }
    }
    return mesh;
  }

  static void gunzip(const std::string& from, const std::string& to, const SourceLoc& loc) {
    gzFile in = gzopen(from.c_str(), "rb");
    if (!in) throw SceneError(loc, "cannot open compressed mesh " + quote(from), from);
    std::ofstream out(to, std::ios::binary);
    if (!out) {
      gzclose(in);
      throw SceneError(loc, "cannot write a temporary file for " + quote(from), from);
    }
    std::vector<char> buf(1 << 16);
    for (;;) {
      const int n = gzread(in, buf.data(), static_cast<unsigned>(buf.size()));
      if (n < 0) {
        gzclose(in);
        throw SceneError(loc, "compressed mesh " + quote(from) + " is corrupt", from);
      }
      if (n == 0) break;
      out.write(buf.data(), n);
    }
    gzclose(in);
  }

  void instance(const Directive& d) {
    const std::string& name = d.args[0].text;
    if (mInObject) throw SceneError(d.loc, "ObjectInstance inside ObjectBegin " + quote(mObjectName));
    const auto it = mObjects.find(name);
    if (it == mObjects.end()) {
      std::vector<std::string> names;
      for (const auto& [k, v] : mObjects) names.push_back(k);
      throw SceneError(d.args[0].loc, "unknown object " + quote(name) + "; defined objects: " + joinSorted(names),
                       name);
    }
    // Instances are flattened: a copy of each shape, its mesh shared, placed by
    // CTM(instance) * CTM(definition).
    const int k = mInstanceCount[name]++;
    for (size_t i = 0; i < it->second.shapes.size(); ++i) {
      ShapeDesc s = it->second.shapes[i];
      s.toWorld = mState.ctm * s.toWorld;
      s.id = name + "[" + std::to_string(k) + "]/" + s.id;
      PendingShape ps = it->second.pending[i];
      ps.shape = mDesc.shapes.size();
      mDesc.shapes.push_back(std::move(s));
      mPending.push_back(ps);
    }
  }

  SceneDesc& mDesc;
  GraphicsState mState;
  std::vector<std::pair<GraphicsState, SourceLoc>> mStack;
  std::vector<bool> mStackKind;  // true: AttributeBegin, false: TransformBegin
  std::map<std::string, DMat4> mNamedFrames;
  std::vector<Definition> mMaterialDefs;
  std::map<std::string, size_t> mNamedMaterials;
  std::vector<Definition> mTextureDefs;
  std::map<std::string, size_t> mSpectrumTextures, mFloatTextures;
  std::set<size_t> mWarnedTextures;
  std::vector<PendingShape> mPending;
  std::map<std::string, ObjectDef> mObjects;
  std::map<std::string, int> mInstanceCount;
  std::shared_ptr<const TriMesh> mSphere, mDisk;
  std::optional<SourceLoc> mInfinitePower;
  std::string mObjectName;
  SourceLoc mObjectLoc;
  int mDefaultMaterial = -1;
  int mTempCounter = 0;
  bool mInWorld = false;
  bool mInObject = false;
  bool mActiveStart = true;
  bool mSawCamera = false;
  bool mOrthographic = false;
  bool mWarnedMotion = false;
  bool mWarnedMedia = false;
};

}  // namespace

SceneDesc loadPbrtScene(const std::string& path) {
  SceneDesc desc;
  desc.path = path;
  desc.camera.loc = desc.film.loc = desc.render.loc = SourceLoc{path, 0, 0};
  const std::vector<pbrt::Directive> directives = pbrt::parseFile(path);
  Builder(desc).run(directives);
  validateScene(desc, desc.warnings);
  return desc;
}

}  // namespace radray
