// loadMitsubaScene: a Mitsuba 3 XML subset read with Mitsuba's own semantics.
//
// Two passes. The first reads the XML (pugixml, parsed in place so that every element
// and attribute keeps its byte offset) into a plain element tree: <include> is expanded
// where it stands, <default> parameters are collected in document order and every "$name"
// in an attribute is substituted, files older than 2.0.0 get Mitsuba's in-memory upgrade
// (camelCase parameter names to snake_case, lookAt to lookat). The second pass maps the
// plugins onto SceneDesc; because it runs over the whole tree, a <ref> may name a bsdf
// defined before or after it, as in Mitsuba.
//
// Supported (everything else is a SceneError that lists what is):
//   shapes    rectangle, cube, disk, sphere (center, radius), obj, ply (filename,
//             face_normals, flip_normals, flip_tex_coords), nested area emitter, bsdf / ref
//   bsdfs     diffuse, twosided, conductor and roughconductor (material "none", eta/k, or
//             a named metal; Fresnel exact), plastic and roughplastic (approximated:
//             diffuse + Schlick-Fresnel specular, docs/mitsuba.md)
//   emitters  point, directional, spot, constant (the ambient), envmap (lat-long image);
//             area only inside a shape
//   sensor    perspective (fov / focal_length, fov_axis, near_clip, to_world), film hdrfilm,
//             rfilter box / tent / gaussian, any sampler (sample_count, seed)
//   integrator  any of Mitsuba's names; max_depth and rr_depth are read (the path
//               tracer's path length and roulette depth), the method is radray's
//
// Parameters read but not modelled become warnings in SceneDesc::warnings, except these,
// which are harmless by design and silenced:
//   film file_format, pixel_format, component_format  (radray picks the output format from
//                                                       the output file's extension)
//   sampler type, jitter, strength                     (every sampler converges to the same image)
// The first pass is core/mitsuba_xml.cpp's, the reading of plugin parameters
// core/mitsuba_plugin.cpp's; this file maps the plugins onto SceneDesc.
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

#include "core/mitsuba_plugin.h"
#include "core/mitsuba_xml.h"
#include "core/scene_desc.h"
#include "core/text.h"

namespace radray {

namespace {

using namespace mitsuba;

/// Whitted's and the hybrid's mirror recursion limit where Mitsuba's max_depth is -1
/// (unlimited); the path tracer's path length is then unlimited.
constexpr int kUnlimitedMirrorDepth = 64;
/// Mitsuba's default rr_depth.
constexpr int kMitsubaRrDepth = 5;
constexpr double kPiD = 3.14159265358979323846;

class SceneBuilder {
 public:
  SceneBuilder(SceneDesc& desc, const XmlScene& xml) : mDesc(desc), mXml(xml) {}

  void build(const XmlElem& scene) {
    collectIds(scene);
    // Mitsuba's defaults where they differ from radray's.
    mDesc.film.width = 768;
    mDesc.film.height = 576;
    mDesc.film.filter = FilterType::Gaussian;
    mDesc.film.filterRadius = 4.0 * 0.5;
    mDesc.render.spp = 4;
    mDesc.render.mirrorDepth = kUnlimitedMirrorDepth;
    mDesc.render.pathDepth.reset();  // Mitsuba's max_depth -1: unlimited
    mDesc.render.rrDepth = kMitsubaRrDepth;
    setFocalLength(50.0);
    mDesc.camera.nearClip = 0.01;

    static const std::vector<std::string> valid = {"bsdf",       "default", "emitter", "include",
                                                   "integrator", "path",    "sensor",  "shape"};
    for (const XmlElem& e : scene.children) {
      if (e.tag == "bsdf") {
        materialFor(e);
      } else if (e.tag == "shape") {
        readShape(e);
      } else if (e.tag == "emitter") {
        readEmitter(e);
      } else if (e.tag == "sensor") {
        readSensor(e);
      } else if (e.tag == "integrator") {
        readIntegrator(e);
      } else {
        throw SceneError(e.loc, unexpectedElement(e, "<scene>", valid), e.tag);
      }
    }
    if (!mHaveSensor) {
      mDesc.warnings.push_back({scene.loc, "scene has no <sensor>; the camera keeps its default placement"});
    }
  }

 private:
  // --- ids and references

  void collectIds(const XmlElem& e) {
    static const std::set<std::string, std::less<>> plugins = {"shape",   "bsdf",    "emitter", "sensor",
                                                               "film",    "rfilter", "sampler", "integrator",
                                                               "texture", "medium"};
    for (const XmlElem& c : e.children) {
      if (plugins.count(c.tag) > 0 && c.attr("id") && !trimmed(c.value("id")).empty()) {
        const std::string id = trimmed(c.value("id"));
        const auto it = mIds.find(id);
        if (it != mIds.end()) {
          throw SceneError(c.attr("id")->valueLoc,
                           "duplicate id " + quote(id) + " (first defined at " + it->second->loc.str() + ")",
                           id);
        }
        mIds.emplace(id, &c);
      }
      collectIds(c);
    }
  }

  /// The bsdf element a <ref> names.
  const XmlElem& resolveRef(const XmlElem& ref) {
    checkAttributes(ref, {"id", "name"}, {"id"});
    const std::string id = trimmed(ref.value("id"));
    const auto it = mIds.find(id);
    if (it == mIds.end()) {
      std::vector<std::string> bsdfs;
      for (const auto& [k, e] : mIds) {
        if (e->tag == "bsdf") bsdfs.push_back(k);
      }
      throw SceneError(ref.attr("id")->valueLoc,
                       "unknown bsdf id " + quote(id) + " in <ref>; defined bsdf ids: " + joinSorted(bsdfs),
                       id);
    }
    if (it->second->tag != "bsdf") {
      throw SceneError(ref.attr("id")->valueLoc,
                       "<ref> id " + quote(id) + " names a " + it->second->tag + " (at " +
                           it->second->loc.str() + "), not a bsdf",
                       id);
    }
    return *it->second;
  }

  // --- materials

  /// The material index of a bsdf element, made on first use (definitions stay in
  /// document order; a forward <ref> makes its target early).
  int materialFor(const XmlElem& e) {
    const auto it = mMaterialOf.find(&e);
    if (it != mMaterialOf.end()) return it->second;
    if (mBuilding.count(&e) > 0) {
      throw SceneError(e.loc, "bsdf " + quote(materialName(e)) + " contains itself through <ref>");
    }
    mBuilding.insert(&e);
    MaterialDesc m = buildBsdf(e);
    mBuilding.erase(&e);
    const int index = static_cast<int>(mDesc.materials.size());
    mDesc.materials.push_back(std::move(m));
    mMaterialOf.emplace(&e, index);
    return index;
  }

  /// A bsdf or ref child element: its material, as a value.
  MaterialDesc bsdfOf(const XmlElem& child) {
    if (child.tag == "ref") return mDesc.materials[static_cast<size_t>(materialFor(resolveRef(child)))];
    if (mBuilding.count(&child) > 0) throw SceneError(child.loc, "bsdf contains itself");
    mBuilding.insert(&child);
    MaterialDesc m = buildBsdf(child);
    mBuilding.erase(&child);
    return m;
  }

  static std::string materialName(const XmlElem& e) {
    const std::string id = trimmed(e.value("id"));
    return id.empty() ? "<anonymous>@" + std::to_string(e.loc.line) : id;
  }

  MaterialDesc buildBsdf(const XmlElem& e) {
    requireType(e, {"conductor", "diffuse", "twosided", "roughconductor", "plastic", "roughplastic",
                    "dielectric", "thindielectric", "roughdielectric"});
    const std::string type = pluginType(e);
    Plugin p(e, type == "twosided" ? std::vector<std::string>{"bsdf", "ref"}
                                   : std::vector<std::string>{"texture"});
    MaterialDesc m;
    if (type == "diffuse") {
      m.kd = toRgb(p.getColor("reflectance", DVec3(0.5)));
      m.twoSided = false;
    } else if (type == "twosided") {
      if (p.children().empty()) throw SceneError(p.loc(), "bsdf 'twosided' needs a nested bsdf or <ref>");
      if (p.children().size() > 1) {
        throw SceneError(
            p.children()[1]->loc,
            "bsdf 'twosided' with different front and back bsdfs is not supported; give one nested bsdf");
      }
      m = bsdfOf(*p.children()[0]);
      m.twoSided = true;
    } else if (type == "conductor" || type == "roughconductor") {
      readConductor(p, m, type == "roughconductor");
    } else if (type == "dielectric" || type == "thindielectric" || type == "roughdielectric") {
      readDielectric(p, m, type);
    } else {
      readPlastic(p, m, type == "roughplastic");
    }
    if (type != "twosided") readTextures(p, m);
    m.name = materialName(e);
    m.loc = e.loc;
    p.warnUnused(mDesc);
    return m;
  }

  /// A <texture type="bitmap">: its file (which must exist), raw, wrap_mode; Mitsuba's v
  /// runs down the image.
  TextureDesc readBitmap(const XmlElem& c) {
    Plugin t(c, {});
    TextureDesc td;
    td.loc = c.loc;
    td.vDown = true;
    const auto [path, fileProp] = requireFile(t, "texture image");
    td.path = path.string();
    if (t.getBool("raw", false)) td.encoding = TextureEncoding::Linear;
    const std::string wrap = toLower(trimmed(t.getString("wrap_mode", "repeat")));
    if (wrap == "clamp") {
      td.wrap = TextureWrap::Clamp;
    } else if (wrap != "repeat") {
      if (wrap != "mirror")
        t.fail("wrap_mode", "unsupported wrap_mode " + quote(wrap) + " of " + t.what() +
                                "; supported: clamp, mirror, repeat");
      mDesc.warnings.push_back({t.loc(), t.what() + ": wrap_mode 'mirror' is read as 'repeat'"});
    }
    t.take("filter_type");  // OIIO filters (MIP-mapped) whatever Mitsuba would
    if (t.has("to_uv")) {
      t.take("to_uv");
      mDesc.warnings.push_back({t.loc(), t.what() + ": 'to_uv' (a uv transform) is not supported; ignored"});
    }
    t.warnUnused(mDesc);
    return td;
  }

  /// Nested <texture type="bitmap" name="..."> of a bsdf: diffuse's reflectance and
  /// plastic's diffuse_reflectance -> the kd map; specular_reflectance -> the ks map of
  /// a rough lobe; alpha -> the roughness map. Mitsuba's conventions: 8-bit images are
  /// sRGB unless raw = true, v runs down the image, wrap_mode repeat / clamp (mirror is
  /// read as repeat, with a warning).
  void readTextures(Plugin& p, MaterialDesc& m) {
    const std::string type = p.type();
    for (const XmlElem* c : p.children()) {
      if (c->tag != "texture") continue;
      requireType(*c, {"bitmap"});
      const std::string name = trimmed(c->value("name"));
      TextureDesc td = readBitmap(*c);
      const bool diffuseSlot =
          (type == "diffuse" && name == "reflectance") ||
          ((type == "plastic" || type == "roughplastic") && name == "diffuse_reflectance");
      if (diffuseSlot) {
        td.scale = Rgb(1.0f);
        m.kdMap = td;
        m.kd = Rgb(1.0f);
      } else if (name == "specular_reflectance" && maxComponent(m.ks) > 0.0f) {
        m.ksMap = td;
      } else if (name == "alpha" && m.model != SpecularModel::BlinnPhong) {
        td.encoding = TextureEncoding::Linear;
        m.roughnessMap = td;
      } else {
        mDesc.warnings.push_back({c->loc, "texture " + quote(name) + " of " + p.what() +
                                              " is not mapped (supported: reflectance of diffuse, "
                                              "diffuse_reflectance of plastics, specular_reflectance of "
                                              "rough lobes, alpha); ignored"});
      }
    }
  }

  /// alpha (or alpha_u / alpha_v, averaged: radray's lobes are isotropic) and distribution
  /// of roughconductor / roughplastic; Mitsuba's defaults: 0.1 and beckmann.
  void readRoughness(Plugin& p, MaterialDesc& m) {
    const std::string dist = toLower(trimmed(p.getString("distribution", "beckmann")));
    if (dist == "beckmann") {
      m.distribution = MicrofacetDistribution::Beckmann;
    } else if (dist == "ggx") {
      m.distribution = MicrofacetDistribution::GGX;
    } else {
      p.fail("distribution", "unsupported microfacet distribution " + quote(dist) + " of " + p.what() +
                                 "; supported: beckmann, ggx");
    }
    double alpha = 0.1;
    if (p.has("alpha_u") || p.has("alpha_v")) {
      const double au = p.getFloat("alpha_u", 0.1), av = p.getFloat("alpha_v", 0.1);
      alpha = 0.5 * (au + av);
      if (au != av) {
        mDesc.warnings.push_back({p.loc(), p.what() + ": anisotropic roughness (alpha_u " + formatNumber(au) +
                                               ", alpha_v " + formatNumber(av) +
                                               ") is not modelled; using their mean " + formatNumber(alpha)});
      }
    }
    alpha = p.getFloat("alpha", alpha);
    if (!(alpha > 0.0 && alpha <= 1.0)) {
      p.fail("alpha", "parameter 'alpha' of " + p.what() + " must be in (0, 1], got " + formatNumber(alpha));
    }
    m.roughness = static_cast<float>(alpha);
    m.model = SpecularModel::TorranceSparrow;
    p.take("sample_visible");  // a sampling choice: the lobe is the same
  }

  void readConductor(Plugin& p, MaterialDesc& m, bool rough) {
    const DVec3 specular = p.getColor("specular_reflectance", DVec3(1.0));
    const std::string material = p.getString("material", "none");
    if (p.has("eta") || p.has("k") || material == "none") {
      // Mitsuba's default for material "none": eta = 0, k = 1, a perfect reflector (F = 1).
      const DVec3 eta = p.getColor("eta", DVec3(0.0), false);
      const DVec3 k = p.getColor("k", DVec3(1.0), false);
      if (material != "none")
        p.fail("material", "bsdf " + quote(p.type()) + ": give either eta and k or a material, not both");
      if (eta == DVec3(0.0) && k == DVec3(1.0)) {
        m.fresnel = FresnelModel::None;  // F = 1 at every angle, exactly
      } else {
        if (!(eta.x > 0.0 && eta.y > 0.0 && eta.z > 0.0))
          p.fail("eta", "parameter 'eta' of " + p.what() + " must be positive (or eta 0 with k 1)");
        m.fresnel = FresnelModel::Conductor;
        m.eta = toRgb(eta);
        m.k = toRgb(k);
      }
    } else {
      const MetalIor* found = findMetal(material);
      if (!found) {
        std::vector<std::string> names = metalNames();
        names.emplace_back("none");
        p.fail("material", "unsupported conductor material " + quote(material) +
                               "; supported materials: " + joinSorted(names));
      }
      m.fresnel = FresnelModel::Conductor;
      m.eta = found->eta;
      m.k = found->k;
    }
    if (rough) {
      readRoughness(p, m);
      m.ks = toRgb(specular);
    } else {
      m.kr = toRgb(specular);
    }
    m.twoSided = false;  // Mitsuba's conductors reflect on their front side only
  }

  /// A dielectric IOR: a number or one of Mitsuba's named materials.
  double readIor(Plugin& p, std::string_view name, double def) {
    Prop* q = p.take(name);
    if (!q) return def;
    double ior = 0.0;
    if (q->kind == PropKind::String) {
      const std::string key = toLower(trimmed(q->s));
      bool found = false;
      for (const NamedIor& n : kIors) {
        if (key == n.name) ior = n.ior, found = true;
      }
      if (!found) {
        std::vector<std::string> names;
        for (const NamedIor& n : kIors) names.emplace_back(n.name);
        p.fail(name, "unknown index of refraction " + quote(q->s) + " for parameter " +
                         quote(std::string(name)) + "; known: " + joinSorted(names));
      }
    } else if (q->kind == PropKind::Float || q->kind == PropKind::Integer) {
      ior = q->f;
    } else {
      p.fail(name,
             "parameter " + quote(std::string(name)) + " of " + p.what() + " must be a float or a name");
    }
    if (!(ior >= 1.0 && ior < 10.0))
      p.fail(name, "parameter " + quote(std::string(name)) + " of " + p.what() + " must be in [1, 10)");
    return ior;
  }

  /// dielectric, thindielectric and roughdielectric: radray's glass (GlassType) with
  /// ior = int_ior / ext_ior (Mitsuba's defaults: bk7 1.5046 in air 1.000277) and the
  /// tints specular_reflectance / specular_transmittance. roughdielectric is approximated
  /// as smooth: its microfacet roughness is read and dropped, with a warning.
  void readDielectric(Plugin& p, MaterialDesc& m, const std::string& type) {
    const double ior = readIor(p, "int_ior", 1.5046) / readIor(p, "ext_ior", 1.000277);
    m.glass = type == "thindielectric" ? GlassType::Thin : GlassType::Dielectric;
    m.ior = static_cast<float>(ior);
    m.glassReflect = toRgb(p.getColor("specular_reflectance", DVec3(1.0)));
    m.glassTransmit = toRgb(p.getColor("specular_transmittance", DVec3(1.0)));
    m.twoSided = true;  // light enters and leaves glass through both sides
    if (type == "roughdielectric") {
      double alpha = p.getFloat("alpha", 0.1);
      if (p.has("alpha_u") || p.has("alpha_v"))
        alpha = 0.5 * (p.getFloat("alpha_u", alpha) + p.getFloat("alpha_v", alpha));
      p.getString("distribution", "beckmann");
      p.take("sample_visible");
      mDesc.warnings.push_back({p.loc(), p.what() +
                                             " is approximated as a smooth dielectric (its roughness alpha " +
                                             formatNumber(alpha) + " is not modelled)"});
    }
  }

  /// plastic / roughplastic: a diffuse base under a dielectric coating, approximated as
  /// k_d = diffuse_reflectance plus a Schlick-Fresnel specular lobe (a mirror for plastic,
  /// a Torrance-Sparrow lobe for roughplastic) with f0 = ((n - 1) / (n + 1))^2,
  /// n = int_ior / ext_ior. Not modelled: the coating's (1 - F) on the light entering and
  /// leaving the base, and internal reflections (Mitsuba's nonlinear).
  void readPlastic(Plugin& p, MaterialDesc& m, bool rough) {
    m.kd = toRgb(p.getColor("diffuse_reflectance", DVec3(0.5)));
    const DVec3 specular = p.getColor("specular_reflectance", DVec3(1.0));
    const double n = readIor(p, "int_ior", 1.49) / readIor(p, "ext_ior", 1.000277);
    const double f0 = ((n - 1.0) / (n + 1.0)) * ((n - 1.0) / (n + 1.0));
    m.fresnel = FresnelModel::Schlick;
    m.f0 = Rgb(static_cast<float>(f0));
    if (rough) {
      readRoughness(p, m);
      m.ks = toRgb(specular);
    } else {
      m.kr = toRgb(specular);
    }
    if (p.getBool("nonlinear", false)) {
      mDesc.warnings.push_back({p.loc(), p.what() + ": 'nonlinear' (internal scattering) is not modelled"});
    }
    mDesc.warnings.push_back(
        {p.loc(), p.what() + " is approximated as diffuse + Schlick-Fresnel specular (f0 " + [&] {
           char buf[32];
           std::snprintf(buf, sizeof(buf), "%.4g", f0);
           return std::string(buf);
         }() + "); the coating's transmission and internal reflections are not modelled"});
    m.twoSided = false;
  }

  int defaultMaterial(const SourceLoc& loc) {
    if (mDefaultMaterial < 0) {
      // Mitsuba gives a shape without a bsdf a one-sided diffuse of reflectance 0.5.
      MaterialDesc m;
      m.name = "<default>";
      m.loc = loc;
      m.kd = Rgb(0.5f);
      m.twoSided = false;
      mDefaultMaterial = static_cast<int>(mDesc.materials.size());
      mDesc.materials.push_back(std::move(m));
    }
    return mDefaultMaterial;
  }

  // --- shapes

  fs::path resolveFile(const std::string& name, const fs::path& fromDir, std::string& searched) const {
    const fs::path p(name);
    if (p.is_absolute()) {
      searched = "";
      return fs::exists(p) ? p : fs::path();
    }
    std::vector<fs::path> dirs{fromDir, mXml.mainDir};
    dirs.insert(dirs.end(), mXml.searchDirs.begin(), mXml.searchDirs.end());
    std::vector<std::string> shown;
    for (const fs::path& d : dirs) {
      const fs::path c = (d / p).lexically_normal();
      if (fs::exists(c)) return c;
      const std::string ds = d.empty() ? "." : d.lexically_normal().string();
      if (std::find(shown.begin(), shown.end(), ds) == shown.end()) shown.push_back(ds);
    }
    searched.clear();
    for (const std::string& s : shown) searched += (searched.empty() ? "" : ", ") + s;
    return {};
  }

  /// Plugin `p`'s required string parameter 'filename', resolved from its element's
  /// folder (resolveFile): the file and the parameter. SceneError when the parameter is
  /// missing or not a string, or when no file has that name ("<what> 'x' not found").
  std::pair<fs::path, const Prop*> requireFile(Plugin& p, const std::string& what) const {
    Prop* fileProp = p.take("filename");
    if (!fileProp) throw SceneError(p.loc(), p.what() + " needs parameter 'filename'");
    if (fileProp->kind != PropKind::String) {
      throw SceneError(fileProp->loc, "parameter 'filename' of " + p.what() + " must be a string",
                       "filename");
    }
    std::string searched;
    fs::path path = resolveFile(fileProp->s, p.elem().dir, searched);
    if (path.empty()) {
      throw SceneError(fileProp->loc,
                       what + " " + quote(fileProp->s) + " not found" +
                           (searched.empty() ? std::string() : " (looked in " + searched + ")"),
                       fileProp->s);
    }
    return {std::move(path), fileProp};
  }

  std::shared_ptr<const TriMesh> loadMesh(Plugin& p) {
    const auto [path, fileProp] = requireFile(p, "mesh file");
    // Mitsuba's obj plugin keys a vertex by its v/vt/vn triple over the whole file (one
    // mesh); its ply plugin keeps the file's vertex list. loadMeshFile does both.
    const std::vector<ShapeDesc> parts =
        loadMeshFile(path.string(), fileProp->loc, mDesc, false, MeshFileParts::Whole);
    // One Mitsuba shape is one mesh: join the file's meshes, placing each by its node transform.
    auto mesh = std::make_shared<TriMesh>();
    bool normals = true, uvs = true;
    for (const ShapeDesc& s : parts) {
      normals = normals && s.mesh->hasNormals();
      uvs = uvs && s.mesh->hasUvs();
    }
    for (const ShapeDesc& s : parts) {
      const TriMesh& src = *s.mesh;
      const auto base = static_cast<uint32_t>(mesh->positions.size());
      const bool identity = s.toWorld == DMat4(1.0);
      for (size_t i = 0; i < src.positions.size(); ++i) {
        mesh->positions.push_back(identity ? src.positions[i]
                                           : Vec3(transformPoint(s.toWorld, DVec3(src.positions[i]))));
        if (normals) {
          mesh->normals.push_back(
              identity ? src.normals[i]
                       : Vec3(glm::normalize(transformNormal(s.toWorld, DVec3(src.normals[i])))));
        }
        if (uvs) mesh->uvs.push_back(src.uvs[i]);
      }
      for (const UVec3& t : src.indices) mesh->indices.push_back(t + UVec3(base));
    }
    if (p.getBool("face_normals", false)) {
      mesh->normals.clear();  // faceted: the renderer uses geometric normals
    } else if (!mesh->hasNormals()) {
      computeVertexNormals(*mesh);
    }
    // Mitsuba flips OBJ texture coordinates by default (v = 1 - v); PLY's it keeps.
    if (p.getBool("flip_tex_coords", p.type() == "obj")) {
      for (Vec2& uv : mesh->uvs) uv.y = 1.0f - uv.y;
    }
    return mesh;
  }

  void readShape(const XmlElem& e) {
    requireType(e, {"cube", "disk", "obj", "ply", "rectangle", "sphere"});
    Plugin p(e, {"bsdf", "emitter", "ref"});
    ShapeDesc s;
    s.id = p.id().empty() ? "<anonymous>@" + std::to_string(e.loc.line) : p.id();
    s.loc = e.loc;
    s.toWorld = p.getTransform("to_world");
    s.flipNormals = p.getBool("flip_normals", false);
    const std::string& type = p.type();
    if (type == "rectangle") {
      s.type = ShapeType::Rectangle;
      s.mesh = std::make_shared<TriMesh>(makeRectangle());
    } else if (type == "cube") {
      s.type = ShapeType::Box;
      s.mesh = std::make_shared<TriMesh>(makeBox());
    } else if (type == "disk") {
      s.type = ShapeType::Disk;
      s.mesh = std::make_shared<TriMesh>(makeDisk());
    } else if (type == "sphere") {
      s.type = ShapeType::Sphere;
      const DVec3 center = p.getVector("center", DVec3(0.0));
      const double radius = p.getFloat("radius", 1.0);
      if (!(radius > 0.0))
        p.fail("radius",
               "parameter 'radius' of shape 'sphere' must be positive, got " + formatNumber(radius));
      // Mitsuba: to_world * translate(center) * scale(radius).
      s.toWorld = s.toWorld * translateMatrix(center) * scaleMatrix(DVec3(radius));
      s.mesh = std::make_shared<TriMesh>(makeSphere());
    } else {  // obj, ply
      s.type = ShapeType::Mesh;
      s.mesh = loadMesh(p);
    }

    const XmlElem* bsdf = nullptr;
    const XmlElem* emitter = nullptr;
    for (const XmlElem* c : p.children()) {
      if (c->tag == "emitter") {
        if (emitter) throw SceneError(c->loc, p.what() + " has more than one emitter");
        emitter = c;
      } else {
        if (bsdf) throw SceneError(c->loc, p.what() + " has more than one bsdf");
        bsdf = c;
      }
    }
    if (bsdf) {
      s.material = bsdf->tag == "ref" ? materialFor(resolveRef(*bsdf)) : materialFor(*bsdf);
    } else {
      s.material = defaultMaterial(e.loc);
    }
    if (emitter) {
      const std::string type = pluginType(*emitter);
      if (type != "area") {
        throw SceneError(emitter->attr("type")->valueLoc,
                         "emitter " + quote(type) + " cannot be nested in a shape; only 'area' can", type);
      }
      Plugin ep(*emitter, {"texture"});
      // Radiance W/(m^2 sr) leaving the front side (the side the normal points to); a
      // nested bitmap named radiance is an emission map (radiance = the texel's value).
      s.emission = toRgb(ep.getColor("radiance", DVec3(1.0)));
      for (const XmlElem* c : ep.children()) {
        const std::string name = c->tag == "texture" ? trimmed(c->value("name")) : std::string();
        if (c->tag == "texture" && name == "radiance") {
          requireType(*c, {"bitmap"});
          s.emissionMap = readBitmap(*c);
          s.emissionMap.scale = Rgb(1.0f);
          s.emission = Rgb(1.0f);
        } else {
          mDesc.warnings.push_back({c->loc, "<" + c->tag + (name.empty() ? "" : " name=" + quote(name)) +
                                                "> in emitter 'area' is not mapped (supported: a bitmap "
                                                "texture named radiance); ignored"});
        }
      }
      s.emitTwoSided = false;
      ep.warnUnused(mDesc);
    }
    p.warnUnused(mDesc);
    mDesc.shapes.push_back(std::move(s));
  }

  // --- emitters

  void readEmitter(const XmlElem& e) {
    const std::string type = pluginType(e);
    if (type == "area") {
      throw SceneError(e.attr("type")->valueLoc, "an 'area' emitter must be nested in a <shape>", type);
    }
    requireType(e, {"constant", "directional", "envmap", "point", "spot"}, " (and 'area' inside a <shape>)");
    Plugin p(e, {});
    if (type == "constant") {
      // Uniform radiance from every direction: radray's ambient light.
      mDesc.render.ambient += toRgb(p.getColor("radiance", DVec3(1.0)));
      p.warnUnused(mDesc);
      return;
    }
    if (type == "envmap") {
      readEnvmap(p);
      p.warnUnused(mDesc);
      return;
    }
    LightDesc l;
    l.loc = e.loc;
    if (type == "point") {
      l.type = LightType::Point;
      l.intensity = toRgb(p.getColor("intensity", DVec3(1.0)));  // W/sr
      if (p.has("position") && p.has("to_world")) {
        p.fail("position", "emitter 'point': give either 'position' or 'to_world', not both");
      }
      l.position = p.has("position") ? p.getVector("position", DVec3(0.0))
                                     : transformPoint(p.getTransform("to_world"), DVec3(0.0));
    } else if (type == "directional") {
      l.type = LightType::Directional;
      l.irradiance = toRgb(p.getColor("irradiance", DVec3(1.0)));  // W/m^2
      if (p.has("direction") && p.has("to_world")) {
        p.fail("direction", "emitter 'directional': give either 'direction' or 'to_world', not both");
      }
      const DVec3 d = p.has("direction") ? p.getVector("direction", DVec3(0.0, 0.0, 1.0))
                                         : transformDir(p.getTransform("to_world"), DVec3(0.0, 0.0, 1.0));
      if (!(glm::length(d) > 0.0)) p.fail("direction", "the direction of emitter 'directional' is zero");
      l.direction = glm::normalize(d);
    } else {  // spot
      l.type = LightType::Spot;
      l.intensity = toRgb(p.getColor("intensity", DVec3(1.0)));  // W/sr at the centre
      const DMat4 m = p.getTransform("to_world");
      l.position = transformPoint(m, DVec3(0.0));
      const DVec3 d = transformDir(m, DVec3(0.0, 0.0, 1.0));
      if (!(glm::length(d) > 0.0)) p.fail("to_world", "the to_world of emitter 'spot' maps its axis to zero");
      l.direction = glm::normalize(d);
      l.falloffCurve = SpotFalloff::Linear;  // Mitsuba's profile: linear in the angle
      l.cutoffDeg = p.getFloat("cutoff_angle", 20.0);
      l.falloffDeg = p.getFloat("beam_width", l.cutoffDeg * 3.0 / 4.0);
      if (!(l.cutoffDeg > 0.0 && l.cutoffDeg <= 180.0)) {
        p.fail("cutoff_angle",
               "parameter 'cutoff_angle' of emitter 'spot' must be in (0, 180] degrees, got " +
                   formatNumber(l.cutoffDeg));
      }
      if (!(l.falloffDeg >= 0.0 && l.falloffDeg <= l.cutoffDeg)) {
        p.fail("beam_width", "parameter 'beam_width' of emitter 'spot' must be in [0, cutoff_angle = " +
                                 formatNumber(l.cutoffDeg) + "] degrees, got " + formatNumber(l.falloffDeg));
      }
    }
    p.warnUnused(mDesc);
    mDesc.lights.push_back(l);
  }

  void readEnvmap(Plugin& p) {
    if (mDesc.environment.type != EnvironmentType::None) {
      throw SceneError(p.loc(), "only one envmap emitter is supported (the first is at " +
                                    mDesc.environment.loc.str() + ")");
    }
    const auto [path, fileProp] = requireFile(p, "environment image");
    EnvironmentDesc& env = mDesc.environment;
    env.loc = p.loc();
    env.type = EnvironmentType::Map;
    env.image = loadEnvironmentImage(path.string(), fileProp->loc);
    const double scale = p.getFloat("scale", 1.0);
    if (!(scale >= 0.0)) p.fail("scale", "parameter 'scale' of " + p.what() + " must not be negative");
    env.scale = static_cast<float>(scale);
    env.toWorld = p.getTransform("to_world");
    p.take("filter_type");  // radray filters bilinearly
  }

  // --- sensor, film, sampler

  void setFocalLength(double mm) {
    // Mitsuba's parse_fov: a 35 mm film frame (36 x 24 mm), the fov along its diagonal.
    mDesc.camera.fovDeg = 2.0 * std::atan(std::sqrt(36.0 * 36.0 + 24.0 * 24.0) / (2.0 * mm)) * 180.0 / kPiD;
    mDesc.camera.fovAxis = FovAxis::Diagonal;
  }

  void readSensor(const XmlElem& e) {
    if (mHaveSensor) {
      mDesc.warnings.push_back({e.loc, "only the first <sensor> is used; this one is ignored"});
      return;
    }
    mHaveSensor = true;
    requireType(e, {"perspective"});
    Plugin p(e, {"film", "sampler"});
    CameraDesc& cam = mDesc.camera;
    cam.loc = e.loc;
    cam.type = CameraType::Perspective;
    cam.toWorld = p.getTransform("to_world");
    for (int c = 0; c < 3; ++c) {
      // Mitsuba's perspective camera refuses scale in to_world.
      if (std::abs(glm::length(DVec3(cam.toWorld[c])) - 1.0) > 1e-3) {
        p.fail("to_world",
               "the to_world of sensor 'perspective' must not scale (its first three columns must be "
               "unit vectors)");
      }
    }
    if (p.has("fov") && p.has("focal_length")) {
      p.fail("focal_length", "sensor 'perspective': give either 'fov' or 'focal_length', not both");
    }
    if (p.has("fov")) {
      cam.fovDeg = p.getFloat("fov", 0.0);
      if (!(cam.fovDeg > 0.0 && cam.fovDeg < 180.0)) {
        p.fail("fov", "parameter 'fov' of sensor 'perspective' must be in (0, 180) degrees, got " +
                          formatNumber(cam.fovDeg));
      }
      const std::string axis = toLower(trimmed(p.getString("fov_axis", "x")));
      static const std::map<std::string, FovAxis> axes = {{"x", FovAxis::X},
                                                          {"y", FovAxis::Y},
                                                          {"diagonal", FovAxis::Diagonal},
                                                          {"smaller", FovAxis::Smaller},
                                                          {"larger", FovAxis::Larger}};
      const auto it = axes.find(axis);
      if (it == axes.end()) {
        p.fail("fov_axis",
               "parameter 'fov_axis' of sensor 'perspective' must be one of diagonal, larger, smaller, "
               "x, y; got " +
                   quote(axis));
      }
      cam.fovAxis = it->second;
    } else if (p.has("focal_length")) {
      Prop* f = p.take("focal_length");
      std::string text = f->kind == PropKind::String ? trimmed(f->s) : formatNumber(f->f);
      if (f->kind != PropKind::String && f->kind != PropKind::Float && f->kind != PropKind::Integer) {
        p.fail("focal_length",
               "parameter 'focal_length' of sensor 'perspective' must be a string such as '50mm'");
      }
      if (text.size() > 2 && text.compare(text.size() - 2, 2, "mm") == 0) text.resize(text.size() - 2);
      const double mm = parseNumber(text, "parameter 'focal_length'", f->valueLoc);
      if (!(mm > 0.0))
        p.fail("focal_length", "parameter 'focal_length' of sensor 'perspective' must be positive");
      setFocalLength(mm);
    }
    cam.nearClip = p.getFloat("near_clip", 0.01);
    if (!(cam.nearClip >= 0.0)) {
      p.fail("near_clip", "parameter 'near_clip' of sensor 'perspective' must not be negative, got " +
                              formatNumber(cam.nearClip));
    }

    const XmlElem* film = nullptr;
    const XmlElem* sampler = nullptr;
    for (const XmlElem* c : p.children()) {
      const XmlElem*& slot = c->tag == "film" ? film : sampler;
      if (slot) throw SceneError(c->loc, p.what() + " has more than one " + c->tag);
      slot = c;
    }
    if (film) readFilm(*film);
    if (sampler) readSampler(*sampler);
    p.warnUnused(mDesc);
  }

  void readFilm(const XmlElem& e) {
    requireType(e, {"hdrfilm"});
    Plugin p(e, {"rfilter"});
    FilmDesc& film = mDesc.film;
    film.loc = e.loc;
    const int64_t w = p.getInteger("width", 768), h = p.getInteger("height", 576);
    if (w <= 0 || w > 1 << 20)
      p.fail("width", "parameter 'width' of film 'hdrfilm' must be positive, got " + std::to_string(w));
    if (h <= 0 || h > 1 << 20)
      p.fail("height", "parameter 'height' of film 'hdrfilm' must be positive, got " + std::to_string(h));
    film.width = static_cast<int>(w);
    film.height = static_cast<int>(h);
    if (p.children().size() > 1)
      throw SceneError(p.children()[1]->loc, "film 'hdrfilm' has more than one rfilter");
    if (!p.children().empty()) {
      requireType(*p.children()[0], {"box", "gaussian", "tent"});
      Plugin f(*p.children()[0], {});
      if (f.type() == "box") {
        film.filter = FilterType::Box;
        film.filterRadius = 0.5;
      } else if (f.type() == "tent") {
        film.filter = FilterType::Tent;
        film.filterRadius = f.getFloat("radius", 1.0);
        if (!(film.filterRadius > 0.0))
          f.fail("radius", "parameter 'radius' of rfilter 'tent' must be positive");
      } else {  // gaussian
        film.filter = FilterType::Gaussian;
        const double stddev = f.getFloat("stddev", 0.5);
        if (!(stddev > 0.0)) f.fail("stddev", "parameter 'stddev' of rfilter 'gaussian' must be positive");
        film.filterRadius = 4.0 * stddev;  // Mitsuba's gaussian support
      }
      f.warnUnused(mDesc);
    }
    p.warnUnused(mDesc, {"file_format", "pixel_format", "component_format"});
  }

  void readSampler(const XmlElem& e) {
    requireType(e, {"independent", "ldsampler", "multijitter", "orthogonal", "stratified"});
    Plugin p(e, {});
    const int64_t spp = p.getInteger("sample_count", 4);
    if (spp <= 0 || spp > (1 << 24)) {
      p.fail("sample_count",
             "parameter 'sample_count' of " + p.what() + " must be positive, got " + std::to_string(spp));
    }
    const int64_t seed = p.getInteger("seed", 0);
    if (seed < 0) p.fail("seed", "parameter 'seed' of " + p.what() + " must not be negative");
    mDesc.render.spp = static_cast<int>(spp);
    mDesc.render.seed = static_cast<uint64_t>(seed);
    if (!mHaveIntegrator) mDesc.render.loc = e.loc;
    p.warnUnused(mDesc, {"jitter", "strength"});
  }

  void readIntegrator(const XmlElem& e) {
    if (mHaveIntegrator) {
      mDesc.warnings.push_back({e.loc, "only the first <integrator> is used; this one is ignored"});
      return;
    }
    mHaveIntegrator = true;
    requireType(e, {"aov", "depth", "direct", "moment", "path", "prb", "prb_basic", "prbvolpath", "ptracer",
                    "stokes", "volpath", "volpathmis"});
    Plugin p(e, {});
    mDesc.render.loc = e.loc;
    const int64_t depth = p.getInteger("max_depth", -1);
    if (depth < -1)
      p.fail("max_depth", "parameter 'max_depth' of " + p.what() + " must be -1 (unlimited) or >= 0");
    const int64_t rr = p.getInteger("rr_depth", kMitsubaRrDepth);
    if (rr <= 0) p.fail("rr_depth", "parameter 'rr_depth' of " + p.what() + " must be greater than zero");
    mDesc.render.rrDepth = static_cast<int>(std::min<int64_t>(rr, 1 << 16));
    // Mitsuba counts path vertices: max_depth 1 shows emitters only, k allows k - 1
    // bounces (radray's path depth); -1 is unlimited. 0 renders black in Mitsuba, which
    // radray's depths cannot express: it shows emitters, with a warning. Mirror chains
    // are bounded alike.
    if (depth == -1) {
      mDesc.render.pathDepth.reset();
      mDesc.render.mirrorDepth = kUnlimitedMirrorDepth;
    } else {
      const int bounces = static_cast<int>(std::clamp<int64_t>(depth - 1, 0, 1 << 20));
      mDesc.render.pathDepth = bounces;
      mDesc.render.mirrorDepth = std::min(bounces, 1 << 16);
      if (depth == 0)
        mDesc.warnings.push_back(
            {e.loc, "max_depth 0 renders nothing in Mitsuba; radray shows emitters only (path depth 0)"});
    }
    mDesc.warnings.push_back({e.loc, "integrator " + quote(p.type()) +
                                         " is not modelled; radray renders with its own method (ignored)"});
    p.warnUnused(mDesc);
  }

  SceneDesc& mDesc;
  const XmlScene& mXml;
  std::map<std::string, const XmlElem*> mIds;
  std::map<const XmlElem*, int> mMaterialOf;
  std::set<const XmlElem*> mBuilding;
  int mDefaultMaterial = -1;
  bool mHaveSensor = false;
  bool mHaveIntegrator = false;
};

}  // namespace

SceneDesc loadMitsubaScene(const std::string& path) {
  SceneDesc desc;
  desc.path = path;
  desc.camera.loc = desc.film.loc = desc.render.loc = SourceLoc{path, 0, 0};
  const XmlScene xml = readXmlScene(path);
  SceneBuilder(desc, xml).build(xml.scene);
  validateScene(desc, desc.warnings);
  return desc;
}

}  // namespace radray
