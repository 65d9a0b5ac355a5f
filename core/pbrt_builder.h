// The pbrt-v4 loader's scene builder (core/pbrt_loader.cpp, docs/pbrt.md): pbrt's graphics
// state, a directive's parameters, and the Builder that runs the directives. Its members
// live by job: directives, the camera, film and integrator in pbrt_loader.cpp; materials
// and textures in pbrt_materials.cpp; lights in pbrt_lights.cpp; shapes and object
// instances in pbrt_shapes.cpp.
#pragma once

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

namespace radray::pbrt {

namespace fs = std::filesystem;

constexpr double kPiD = 3.14159265358979323846;
/// Nesting of named textures (scale of mix of ...) deeper than this is a cycle.
constexpr int kMaxTextureDepth = 64;

/// "unknown shape 'x'; valid shapes: ..." when `name` is not one of `valid`.
void requireName(const std::string& kind, const std::string& name, const SourceLoc& loc,
                 std::vector<std::string> valid);

bool allFinite(const DMat4& m);

/// The rotation (or reflection) part of `m` with unit columns, its translation kept.
DMat4 withUnitAxes(const DMat4& m);

double triangleArea(const DMat4& m, const TriMesh& mesh, const UVec3& t);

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
    throw SceneError(p->loc,
                     "parameter " + quote(name) + " of " + mWhat + " must be of type " + joinOr(valid) +
                         ", not " + quote(p->type),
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
      throw SceneError(p->valueLoc, "parameter " + quote(name) + " of " + mWhat +
                                        " must be an integer, got " + formatNumber(v));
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
    for (size_t i = 0; i < v.size(); ++i)
      s += (i == 0 ? "" : (i + 1 == v.size() ? " or " : ", ")) + quote(v[i]);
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

  void run(const std::vector<Directive>& ds);

 private:
  // --- directives

  void directive(const Directive& d);

  void applyTransform(const Directive& d, const DMat4& m);

  void motionWarning(const Directive& d);

  void beforeWorld(const Directive& d);
  void inWorld(const Directive& d);

  /// The parameters of `d` with Attribute defaults of `target` appended where missing.
  Directive withAttributes(const Directive& d, const std::string& target) const;

  void attribute(const Directive& d);

  // --- spectra and colours

  /// A light's spectrum parameter as RGB: rgb as written, blackbody T (unit luminance, as
  /// pbrt-v4 normalises), a named or sampled spectrum (unit luminance too).
  Rgb readIlluminant(const Params& p, const std::string& name, const Rgb& def);

  /// A reflectance-like spectrum parameter (rgb, spectrum, or a float as a grey).
  Rgb rgbOf(const Params& p, const Param& q_) const;

  Rgb spectrumOf(const Params& p, const Param& q_, bool illuminant);

  fs::path resolve(const std::string& name, const SourceLoc& at) const;

  // --- camera, film, sampler, filter, integrator

  void camera(const Directive& d);

  void film(const Directive& d);

  void sampler(const Directive& d);

  void filter(const Directive& d);

  void integrator(const Directive& d);

  // --- materials and textures

  void material(const Directive& d);

  static std::vector<std::string> materialTypes();

  void texture(const Directive& d);

  /// A material slot: a constant, a named texture, or a default.
  Slot readSlot(const Params& p, const std::string& name, const Rgb& def, bool spectrum, int depth = 0);

  Slot textureSlot(const std::string& name, bool spectrum, const SourceLoc& at, const Rgb& def, int depth);

  void readMapping(const Params& p, TextureDesc& t, const std::string& name);

  /// pbrt-v4's roughness: alpha = sqrt(roughness) with remaproughness (its default).
  float readAlpha(const Params& p, MaterialDesc& m, const std::string& prefix = "");

  /// A microfacet or mirror lobe of reflectance 1 (its Fresnel set by the caller):
  /// a mirror where alpha is 0 (pbrt's smooth case), Torrance-Sparrow GGX otherwise.
  static void setLobe(MaterialDesc& m, float alpha, const Rgb& weight);

  static void setSlot(const Slot& s, Rgb& value, TextureDesc& map);

  /// A dielectric's eta: a float, or a spectrum (named glass, sampled) read at its mean.
  double readEta(const Params& p, const std::string& name, double def);

  MaterialDesc buildMaterial(size_t index, int depth);

  std::string namedList() const;

  bool invisibleType(const std::string& t) const { return t == "interface" || t == "none" || t.empty(); }

  /// Every material definition becomes a MaterialDesc (in order); shapes get theirs.
  void finishMaterials();

  int defaultMaterial();

  // --- lights

  /// A light's "float scale"; pbrt-v3's spectral scale ("rgb scale") is read too, warned.
  Rgb lightScale(const Params& p);

  void areaLight(const Directive& d0);

  void light(const Directive& d0);

  void infinite(const Params& p, const Directive& d, const Rgb& scale);

  static Rgb bilinear(const EnvironmentImage& img, double x, double y);

  /// radray's lat-long direction (Mitsuba's envmap: u = atan2(d.x, -d.z) / 2 pi,
  /// v = acos(d.y) / pi) at the centre of pixel (i, j) of a w x h map.
  static DVec3 latLongDirection(int i, int j, int w, int h);

  template <class Lookup>
  static std::shared_ptr<const EnvironmentImage> resample(const EnvironmentImage& src, int w, int h,
                                                          Lookup&& lookup);

  /// pbrt-v4's equal-area octahedral map (Clarberg 2008) as a 2N x N lat-long map in
  /// the light's own frame (env.toWorld places it).
  static std::shared_ptr<const EnvironmentImage> equalAreaToLatLong(const EnvironmentImage& src);

  /// pbrt-v3's lat-long map (u = phi / 2 pi with phi = atan2(d.y, d.x), v = theta / pi
  /// from +z) resampled to radray's convention in the light's frame.
  static std::shared_ptr<const EnvironmentImage> pbrtLatLongToRadray(const EnvironmentImage& src);

  // --- shapes

  void shape(const Directive& d0);

  /// pbrt's cylinder (an open tube about z, normals outward), 64 segments a full turn,
  /// with pbrt's uv: u = phi / phimax, v = (z - zmin) / (zmax - zmin).
  static std::shared_ptr<const TriMesh> cylinderMesh(double r, double z0, double z1, double phiMaxDeg);

  std::shared_ptr<const TriMesh> meshFromParams(const Params& p, const std::string& type);

  std::shared_ptr<const TriMesh> plyMesh(const Params& p);

  static void gunzip(const std::string& from, const std::string& to, const SourceLoc& loc);

  void instance(const Directive& d);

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

}  // namespace radray::pbrt
