// radray's JSON scene format (docs/scene-format.md): loadJsonScene and the scene file's
// schema (film, render settings, materials and their textures, shapes, lights, the
// environment). Every error carries the file:line:column of the key or value at fault;
// the document and its typed accessors are core/json_doc.h's, transforms and the camera
// core/json_camera.h's.
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "core/json_camera.h"
#include "core/json_doc.h"
#include "core/scene_desc.h"
#include "core/text.h"

namespace radray {

namespace {

using namespace json;  // the document, its accessors and the shared schema parts

constexpr int kMaxImageSide = 1 << 16;

ShadingModel readShading(Doc& doc, const Json& v) {
  return doc.readChoice<ShadingModel>(
      v, "shading", "shading", false,
      {{"flat", ShadingModel::Flat}, {"gouraud", ShadingModel::Gouraud}, {"phong", ShadingModel::Phong}});
}

void readFilm(Doc& doc, const Json& j, FilmDesc& film) {
  Obj o(doc, j, "film", "film", {"width", "height", "filter", "filter_radius"});
  film.loc = doc.locateKey(j);
  if (const Json* v = o.take("width"))
    film.width = static_cast<int>(doc.readInteger(*v, "width", 1, kMaxImageSide));
  if (const Json* v = o.take("height"))
    film.height = static_cast<int>(doc.readInteger(*v, "height", 1, kMaxImageSide));
  if (const Json* v = o.take("filter")) {
    film.filter = doc.readChoice<FilterType>(
        *v, "filter", "filter", false,
        {{"box", FilterType::Box}, {"tent", FilterType::Tent}, {"gaussian", FilterType::Gaussian}});
    // Mitsuba's default radii: box 0.5, tent 1, gaussian 4 sigma with sigma = 0.5.
    film.filterRadius = film.filter == FilterType::Box ? 0.5 : film.filter == FilterType::Tent ? 1.0 : 2.0;
  }
  if (const Json* v = o.take("filter_radius")) film.filterRadius = doc.readPositive(*v, "filter_radius");
  o.finish();
}

void readRender(Doc& doc, const Json& j, RenderSettings& r) {
  Obj o(doc, j, "render", "render",
        {"spp", "max_depth", "path_depth", "rr_depth", "ambient", "seed", "method", "shading"});
  if (const Json* v = o.take("shading")) r.shading = readShading(doc, *v);
  r.loc = doc.locateKey(j);
  if (const Json* v = o.take("spp")) r.spp = static_cast<int>(doc.readInteger(*v, "spp", 1, 1 << 24));
  if (const Json* v = o.take("max_depth"))
    r.mirrorDepth = static_cast<int>(doc.readInteger(*v, "max_depth", 0, 1 << 16));
  if (const Json* v = o.take("path_depth")) {  // -1 (or absent): unlimited
    if (v->is_number_integer() && !v->is_number_unsigned() && v->get<int64_t>() < -1)
      doc.fail(*v, "'path_depth' must be -1 (unlimited) or at least 0, got " + doc.spell(*v));
    const int64_t d = doc.readInteger(*v, "path_depth", -1, 1 << 20);
    r.pathDepth = d < 0 ? std::nullopt : std::optional<int>(static_cast<int>(d));
  }
  if (const Json* v = o.take("rr_depth"))
    r.rrDepth = static_cast<int>(doc.readInteger(*v, "rr_depth", 1, 1 << 16));
  if (const Json* v = o.take("ambient")) r.ambient = doc.readColor(*v, "ambient", false);
  if (const Json* v = o.take("seed")) {
    if (v->is_number_unsigned()) {
      r.seed = v->get<uint64_t>();
    } else {
      r.seed = static_cast<uint64_t>(doc.readInteger(*v, "seed", 0, std::numeric_limits<int64_t>::max()));
    }
  }
  if (const Json* v = o.take("method")) {
    r.method = doc.readString(*v, "method");
    if (r.method.empty()) doc.fail(*v, "'method' must not be empty");
  }
  o.finish();
}

/// A texture map: {"texture": file, "scale": number or [r, g, b], "encoding": "auto" |
/// "linear" | "srgb", "wrap": "repeat" | "clamp", "uv_scale": number or [su, sv]};
/// `albedo`: scale at most 1.
TextureDesc readTexture(Doc& doc, const Json& j, const std::string& name, bool albedo) {
  Obj o(doc, j, name, name + " texture", {"texture", "scale", "encoding", "wrap", "uv_scale"});
  TextureDesc t;
  t.loc = doc.locateKey(j);
  const Json* fileV = o.take("texture");
  if (fileV == nullptr) doc.fail(j, quote(name) + " as an object needs 'texture' (an image file)");
  const std::string rel = doc.readString(*fileV, "texture");
  if (rel.empty()) doc.fail(*fileV, "'texture' must not be empty");
  t.path = doc.resolve(rel);
  t.loc = doc.locate(*fileV);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(t.path, ec))
    doc.fail(*fileV, "texture file '" + t.path + "' does not exist");
  if (const Json* v = o.take("scale")) t.scale = doc.readColor(*v, "scale", albedo);
  if (const Json* v = o.take("uv_scale")) {
    const glm::dvec2 s =
        v->is_number() ? glm::dvec2(doc.readPositive(*v, "uv_scale")) : doc.readVec2(*v, "uv_scale");
    if (!(s.x > 0.0 && s.y > 0.0 && s.x < 1e6 && s.y < 1e6))
      doc.fail(*v, "'uv_scale' must be positive and below 1e6, got " + doc.spell(*v));
    t.uvScale = Vec2(s);
  }
  if (const Json* v = o.take("encoding")) {
    t.encoding = doc.readChoice<TextureEncoding>(*v, "encoding", "encoding", false,
                                                 {{"auto", TextureEncoding::Auto},
                                                  {"linear", TextureEncoding::Linear},
                                                  {"srgb", TextureEncoding::Srgb}});
  }
  if (const Json* v = o.take("wrap")) {
    t.wrap = doc.readChoice<TextureWrap>(*v, "wrap", "wrap", false,
                                         {{"repeat", TextureWrap::Repeat}, {"clamp", TextureWrap::Clamp}});
  }
  o.finish();
  return t;
}

/// The keys of a lat-long map (an environment's or a reflection map): "file" (required;
/// `needsFile` and `whose` name the object in its messages: "'reflection_map' needs 'file' ...",
/// "the reflection map's 'transform' is singular"), "scale", "transform".
void readLatLongMap(Doc& doc, Obj& o, const Json& j, EnvironmentDesc& env, const std::string& needsFile,
                    const std::string& whose) {
  const Json* fileV = o.take("file");
  if (fileV == nullptr) doc.fail(j, needsFile + " needs 'file' (a lat-long image)");
  env.image = loadEnvironmentImage(doc.resolve(doc.readString(*fileV, "file")), doc.locate(*fileV));
  if (const Json* v = o.take("scale")) {
    const double sc = doc.readNonNegative(*v, "scale");
    if (sc > std::numeric_limits<float>::max()) doc.fail(*v, "'scale' is too large, got " + doc.spell(*v));
    env.scale = static_cast<float>(sc);
  }
  if (const Json* v = o.take("transform")) {
    env.toWorld = readTransform(doc, *v);
    if (!(std::abs(glm::determinant(glm::dmat3(env.toWorld))) > 0.0))
      doc.fail(*v, "the " + whose + " 'transform' is singular");
  }
}

/// A reflection map: {"file": lat-long image, "scale", "transform"} (the environment's map).
EnvironmentDesc readReflectionMap(Doc& doc, const Json& j) {
  Obj o(doc, j, "reflection_map", "reflection map", {"file", "scale", "transform"});
  EnvironmentDesc env;
  env.loc = doc.locateKey(j);
  env.type = EnvironmentType::Map;
  readLatLongMap(doc, o, j, env, "'reflection_map'", "reflection map's");
  o.finish();
  return env;
}

void readMaterials(Doc& doc, const Json& j) {
  if (!j.is_object())
    doc.fail(j, "'materials' must be an object of named materials, got " + std::string(describeType(j)));
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& name = it.key();
    const Json& mj = *it;
    if (name.empty()) doc.failKey(mj, name, "a material name must not be empty");
    Obj o(doc, mj, name, "material",
          {"kd",        "nd",    "ks",           "ns",         "phong",          "kr",    "metal_tint",
           "two_sided", "model", "distribution", "roughness",  "fresnel",        "metal", "eta",
           "k",         "f0",    "bump",         "bump_scale", "reflection_map", "glass"});
    MaterialDesc m;
    m.name = name;
    m.loc = doc.locateKey(mj);
    if (const Json* v = o.take("kd")) {
      if (v->is_object()) {
        m.kdMap = readTexture(doc, *v, "kd", true);
        m.kd = m.kdMap.scale;  // stands for the map until prepareScene reads it
      } else {
        m.kd = doc.readColor(*v, "kd", true);
      }
    }
    if (const Json* v = o.take("nd")) {
      const double nd = doc.readPositive(*v, "nd");
      if (nd > 1e3) doc.fail(*v, "'nd' must be at most 1000, got " + doc.spell(*v));
      m.nd = static_cast<float>(nd);
    }
    const Json* ksV = o.take("ks");
    if (ksV != nullptr && ksV->is_object()) {
      m.ksMap = readTexture(doc, *ksV, "ks", true);
      m.ks = m.ksMap.scale;  // stands for the map until prepareScene reads it
    } else if (ksV != nullptr) {
      m.ks = doc.readColor(*ksV, "ks", true);
    }
    bool lambertOnly = false;
    if (const Json* v = o.take("model")) {
      const std::string word = doc.readString(*v, "model");
      lambertOnly = word == "lambert";
      if (lambertOnly) {
        if (ksV != nullptr && maxComponent(m.ks) > 0.0f)
          doc.failKey(*ksV, "ks",
                      "model 'lambert' has no specular lobe; remove 'ks' or choose another model");
      } else {
        m.model = doc.readChoice<SpecularModel>(*v, "model", "model", false,
                                                {{"lambert", SpecularModel::BlinnPhong},
                                                 {"phong", SpecularModel::BlinnPhong},
                                                 {"cook_torrance", SpecularModel::CookTorrance},
                                                 {"torrance_sparrow", SpecularModel::TorranceSparrow}});
      }
    }
    const bool microfacet = m.model != SpecularModel::BlinnPhong;
    // A microfacet metal needs no 'ks': its colour comes from the Fresnel term.
    if (microfacet && ksV == nullptr) m.ks = Rgb(1.0f);
    if (microfacet) {
      if (const Json* v = o.take("distribution")) {
        m.distribution = doc.readChoice<MicrofacetDistribution>(
            *v, "distribution", "distribution", false,
            {{"beckmann", MicrofacetDistribution::Beckmann}, {"ggx", MicrofacetDistribution::GGX}});
      }
      if (const Json* v = o.take("roughness")) {
        if (v->is_object())
          m.roughnessMap = readTexture(doc, *v, "roughness", false);
        else
          m.roughness = static_cast<float>(doc.readInRange(*v, "roughness", 0.0, 1.0, true, false));
      }
    }
    // Fresnel: of the microfacet lobe and the mirror; from 'metal' or 'eta'/'k' (conductor)
    // or 'f0' (Schlick) unless 'fresnel' says which.
    const Json* fresnelV = o.take("fresnel");
    const Json* metalV = o.take("metal");
    const Json* etaV = o.take("eta");
    const Json* kV = o.take("k");
    const Json* f0V = o.take("f0");
    if (metalV != nullptr && (etaV != nullptr || kV != nullptr))
      doc.failKey(*metalV, "metal", "give either 'metal' or 'eta' and 'k', not both");
    if (fresnelV != nullptr) {
      m.fresnel = doc.readChoice<FresnelModel>(*fresnelV, "fresnel", "fresnel", false,
                                               {{"none", FresnelModel::None},
                                                {"schlick", FresnelModel::Schlick},
                                                {"conductor", FresnelModel::Conductor}});
    } else if (metalV != nullptr || etaV != nullptr || kV != nullptr) {
      m.fresnel = FresnelModel::Conductor;
    } else if (f0V != nullptr) {
      m.fresnel = FresnelModel::Schlick;
    }
    if (m.fresnel == FresnelModel::Conductor) {
      if (metalV != nullptr) {
        const std::string metal = doc.readString(*metalV, "metal");
        const MetalIor* ior = findMetal(metal);
        if (ior == nullptr) doc.fail(*metalV, unknownName("metal", metal, "values", metalNames()));
        m.eta = ior->eta;
        m.k = ior->k;
      } else {
        if (etaV == nullptr || kV == nullptr)
          doc.fail(fresnelV != nullptr ? *fresnelV : mj,
                   "fresnel 'conductor' needs 'metal', or 'eta' and 'k'");
        m.eta = doc.readColor(*etaV, "eta", false);
        m.k = doc.readColor(*kV, "k", false);
        for (int c = 0; c < 3; ++c) {
          if (!(m.eta[c] > 0.0f)) doc.fail(*etaV, "'eta' must be positive, got " + doc.spell(*etaV));
        }
      }
    } else if (metalV != nullptr || etaV != nullptr || kV != nullptr) {
      const Json& bad = metalV != nullptr ? *metalV : etaV != nullptr ? *etaV : *kV;
      doc.failKey(bad,
                  metalV != nullptr ? "metal"
                  : etaV != nullptr ? "eta"
                                    : "k",
                  "'metal', 'eta' and 'k' need fresnel 'conductor'");
    }
    if (m.fresnel == FresnelModel::Schlick) {
      if (f0V == nullptr) doc.fail(*fresnelV, "fresnel 'schlick' needs 'f0'");
      m.f0 = doc.readColor(*f0V, "f0", true);
    } else if (f0V != nullptr) {
      doc.failKey(*f0V, "f0", "'f0' needs fresnel 'schlick'");
    }
    if (const Json* v = o.take("kr")) m.kr = doc.readColor(*v, "kr", true);
    const Json* nsV = microfacet || lambertOnly ? nullptr : o.take("ns");
    if (nsV != nullptr && nsV->is_object()) {
      m.nsMap = readTexture(doc, *nsV, "ns", false);
    } else if (const Json* v = nsV) {
      const double ns = doc.readNonNegative(*v, "ns");
      if (ns > 1e6) doc.fail(*v, "'ns' must be at most 1e6, got " + doc.spell(*v));
      m.ns = static_cast<float>(ns);
    }
    if (const Json* v = microfacet || lambertOnly ? nullptr : o.take("phong")) {
      m.phongNorm = doc.readChoice<PhongNorm>(*v, "phong", "phong", false,
                                              {{"raw", PhongNorm::Raw}, {"energy", PhongNorm::Energy}});
    }
    if (const Json* v = o.take("metal_tint")) {
      m.metalTint = static_cast<float>(doc.readInRange(*v, "metal_tint", 0.0, 1.0, false, false));
    }
    if (const Json* v = o.take("two_sided")) m.twoSided = doc.readBool(*v, "two_sided");
    if (const Json* v = o.take("glass")) {
      // {"type": "dielectric" | "thin", "ior", "reflectance", "transmittance"}: glass's two
      // delta lobes, which leave no room for kd, ks or kr (validateScene says so).
      Obj g(doc, *v, "glass", "glass", {"type", "ior", "reflectance", "transmittance"});
      const Json* typeV = g.take("type");
      if (typeV == nullptr) doc.fail(*v, "'glass' needs 'type' (\"dielectric\" or \"thin\")");
      m.glass = doc.readChoice<GlassType>(*typeV, "type", "glass type", false,
                                          {{"dielectric", GlassType::Dielectric}, {"thin", GlassType::Thin}});
      if (const Json* iv = g.take("ior")) {
        const double ior = doc.readPositive(*iv, "ior");
        if (ior > 10.0) doc.fail(*iv, "'ior' must be at most 10, got " + doc.spell(*iv));
        m.ior = static_cast<float>(ior);
      }
      if (const Json* cv = g.take("reflectance")) m.glassReflect = doc.readColor(*cv, "reflectance", true);
      if (const Json* cv = g.take("transmittance"))
        m.glassTransmit = doc.readColor(*cv, "transmittance", true);
      g.finish();
    }
    const Json* bumpV = o.take("bump");
    const Json* bumpScaleV = o.take("bump_scale");
    if (bumpV != nullptr) {
      m.bumpMap = readTexture(doc, *bumpV, "bump", false);
      if (bumpScaleV == nullptr)
        doc.failKey(*bumpV, "bump", "'bump' needs 'bump_scale' (metres per unit height)");
      const double bs = doc.readNumber(*bumpScaleV, "bump_scale");
      if (std::abs(bs) > 1e6)
        doc.fail(*bumpScaleV, "'bump_scale' must be at most 1e6 in size, got " + doc.spell(*bumpScaleV));
      m.bumpScale = static_cast<float>(bs);
    } else if (bumpScaleV != nullptr) {
      doc.failKey(*bumpScaleV, "bump_scale", "'bump_scale' needs a 'bump' height map");
    }
    if (const Json* v = o.take("reflection_map")) {
      m.reflectionMap = readReflectionMap(doc, *v);
      if (!(maxComponent(m.kr) > 0.0f))
        doc.warnKey(*v, "material '" + name +
                            "': its reflection map has no effect (it replaces the mirror kr's "
                            "traced reflection; kr is 0)");
    }
    o.finish();
    doc.desc().materials.push_back(std::move(m));
  }
}

/// The reader's state across shapes: shared tessellations of the analytic shapes.
struct ShapeCache {
  std::shared_ptr<const TriMesh> rectangle, box, disk, sphere;
};

std::shared_ptr<const TriMesh> readTriangles(Doc& doc, Obj& o, const Json& shapeJ) {
  const Json* posV = o.take("positions");
  const Json* idxV = o.take("indices");
  if (posV == nullptr) doc.fail(shapeJ, "triangles shape needs 'positions'");
  if (idxV == nullptr) doc.fail(shapeJ, "triangles shape needs 'indices'");
  if (!posV->is_array() || posV->empty())
    doc.fail(*posV, "'positions' must be a non-empty array of [x, y, z]");
  if (!idxV->is_array() || idxV->empty()) doc.fail(*idxV, "'indices' must be a non-empty array of [i, j, k]");
  auto mesh = std::make_shared<TriMesh>();
  for (size_t i = 0; i < posV->size(); ++i) {
    const DVec3 p = doc.readVec3((*posV)[i], "positions[" + std::to_string(i) + "]");
    if (!isFinite(Vec3(p)))
      doc.fail((*posV)[i], "'positions[" + std::to_string(i) + "]' does not fit a float");
    mesh->positions.emplace_back(p);
  }
  const auto n = static_cast<int64_t>(mesh->positions.size());
  size_t dropped = 0;
  const Json* firstDropped = nullptr;
  for (size_t t = 0; t < idxV->size(); ++t) {
    const std::string name = "indices[" + std::to_string(t) + "]";
    const Json& tj = doc.checkArray((*idxV)[t], name, 3, "vertex indices");
    UVec3 tri;
    for (int k = 0; k < 3; ++k)
      tri[k] = static_cast<uint32_t>(doc.readInteger(tj[k], name + "[" + std::to_string(k) + "]", 0, n - 1));
    const glm::dvec3 a(mesh->positions[tri.x]), b(mesh->positions[tri.y]), c(mesh->positions[tri.z]);
    if (!(glm::length(glm::cross(b - a, c - a)) > 0.0)) {
      if (dropped++ == 0) firstDropped = &tj;
      continue;
    }
    mesh->indices.push_back(tri);
  }
  if (mesh->indices.empty()) doc.fail(*idxV, "'indices' has no triangle of non-zero area");
  if (dropped > 0) {
    doc.warn(*firstDropped, "dropped " + std::to_string(dropped) + " degenerate triangle" +
                                (dropped == 1 ? "" : "s") + " (zero area) of this shape");
  }
  if (const Json* nV = o.take("normals")) {
    if (!nV->is_array() || nV->size() != mesh->positions.size()) {
      doc.fail(*nV, "'normals' must be an array of one [x, y, z] per position (" +
                        std::to_string(mesh->positions.size()) + "), got " +
                        (nV->is_array() ? "an array of " + std::to_string(nV->size())
                                        : std::string(describeType(*nV))));
    }
    for (size_t i = 0; i < nV->size(); ++i) {
      const DVec3 v = doc.readVec3((*nV)[i], "normals[" + std::to_string(i) + "]");
      if (!(glm::length(v) > 0.0))
        doc.fail((*nV)[i], "'normals[" + std::to_string(i) + "]' must not be zero");
      mesh->normals.emplace_back(glm::normalize(v));
    }
  }
  if (const Json* uvV = o.take("uvs")) {
    if (!uvV->is_array() || uvV->size() != mesh->positions.size()) {
      doc.fail(*uvV, "'uvs' must be an array of one [u, v] per position (" +
                         std::to_string(mesh->positions.size()) + "), got " +
                         (uvV->is_array() ? "an array of " + std::to_string(uvV->size())
                                          : std::string(describeType(*uvV))));
    }
    for (size_t i = 0; i < uvV->size(); ++i)
      mesh->uvs.emplace_back(doc.readVec2((*uvV)[i], "uvs[" + std::to_string(i) + "]"));
  }
  return mesh;
}

std::shared_ptr<const TriMesh> readHeightField(Doc& doc, Obj& o, const Json& shapeJ) {
  const Json* valuesV = o.take("values");
  const Json* imageV = o.take("image");
  if (valuesV != nullptr && imageV != nullptr)
    doc.failKey(*imageV, "image", "give either 'values' or 'image', not both");
  if (valuesV == nullptr && imageV == nullptr)
    doc.fail(shapeJ, "heightfield shape needs 'values' or 'image'");
  glm::dvec2 xr(-1.0, 1.0), yr(-1.0, 1.0);
  if (const Json* v = o.take("x")) {
    xr = doc.readVec2(*v, "x");
    if (!(xr[1] > xr[0])) doc.fail(*v, "'x' must be [x0, x1] with x0 < x1");
  }
  if (const Json* v = o.take("y")) {
    yr = doc.readVec2(*v, "y");
    if (!(yr[1] > yr[0])) doc.fail(*v, "'y' must be [y0, y1] with y0 < y1");
  }
  double zScale = 1.0;
  if (const Json* v = o.take("z_scale")) zScale = doc.readNumber(*v, "z_scale");

  std::vector<float> heights;
  int nx = 0, ny = 0;
  if (valuesV != nullptr) {
    const Json& rows = *valuesV;
    if (!rows.is_array() || rows.size() < 2) {
      doc.fail(rows, "'values' must be an array of at least 2 rows of numbers");
    }
    ny = static_cast<int>(rows.size());
    for (size_t j = 0; j < rows.size(); ++j) {
      const std::string name = "values[" + std::to_string(j) + "]";
      const Json& row = rows[j];
      if (!row.is_array() || row.size() < 2)
        doc.fail(row, quote(name) + " must be an array of at least 2 numbers");
      if (j == 0) nx = static_cast<int>(row.size());
      if (row.size() != static_cast<size_t>(nx)) {
        doc.fail(row, quote(name) + " must have " + std::to_string(nx) + " numbers like 'values[0]', got " +
                          std::to_string(row.size()));
      }
      for (size_t i = 0; i < row.size(); ++i) {
        heights.push_back(
            static_cast<float>(doc.readNumber(row[i], name + "[" + std::to_string(i) + "]") * zScale));
      }
    }
  } else {
    const std::string rel = doc.readString(*imageV, "image");
    const std::string path = doc.resolve(rel);
    ImageFileReader in(path);
    if (!in.ok()) {
      const std::string reason = in.error().empty() ? std::string("unknown error") : in.error();
      doc.fail(*imageV, "cannot read height field image '" + path + "': " + reason);
    }
    nx = in.width();
    ny = in.height();
    if (nx < 2 || ny < 2 || nx > kMaxImageSide || ny > kMaxImageSide) {
      doc.fail(*imageV, "height field image '" + path + "' must be between 2 x 2 and " +
                            std::to_string(kMaxImageSide) + " pixels a side, got " + std::to_string(nx) +
                            " x " + std::to_string(ny));
    }
    if (in.channels() > 1) {
      doc.warn(*imageV, "height field image '" + path + "' has " + std::to_string(in.channels()) +
                            " channels; using the first");
    }
    std::vector<float> pixels;
    if (!in.read(1, pixels))
      doc.fail(*imageV, "cannot read height field image '" + path + "': " + in.error());
    // Image row 0 is the top of the picture: the largest y.
    heights.resize(pixels.size());
    for (int r = 0; r < ny; ++r) {
      for (int i = 0; i < nx; ++i) {
        const float h = pixels[static_cast<size_t>(r) * nx + i];
        if (!std::isfinite(h)) doc.fail(*imageV, "height field image '" + path + "' has a non-finite pixel");
        heights[static_cast<size_t>(ny - 1 - r) * nx + i] = static_cast<float>(h * zScale);
      }
    }
  }
  for (float h : heights) {
    if (!std::isfinite(h))
      doc.fail(valuesV != nullptr ? *valuesV : *imageV, "a height times 'z_scale' does not fit a float");
  }
  return std::make_shared<TriMesh>(makeHeightField(heights, nx, ny, static_cast<float>(xr[0]),
                                                   static_cast<float>(xr[1]), static_cast<float>(yr[0]),
                                                   static_cast<float>(yr[1])));
}

void readShape(Doc& doc, const Json& j, size_t index, ShapeCache& cache) {
  const std::string name = "shapes[" + std::to_string(index) + "]";
  Obj o(doc, j, name, "shape", {"type",         "id",        "material", "emission", "emit_two_sided",
                                "flip_normals", "transform", "shading",  "center",   "radius",
                                "min",          "max",       "size",     "file",     "use_file_materials",
                                "values",       "image",     "x",        "y",        "z_scale",
                                "positions",    "indices",   "normals",  "uvs",      "segments"});
  enum class Kind { Rectangle, Box, Disk, Sphere, Mesh, HeightField, Triangles };
  const Json* typeV = o.take("type");
  if (typeV == nullptr) {
    doc.fail(j,
             "shape needs a 'type'; valid types: box, disk, heightfield, mesh, rectangle, sphere, triangles");
  }
  const Kind kind = doc.readChoice<Kind>(*typeV, "type", "shape type", true,
                                         {{"rectangle", Kind::Rectangle},
                                          {"box", Kind::Box},
                                          {"disk", Kind::Disk},
                                          {"sphere", Kind::Sphere},
                                          {"mesh", Kind::Mesh},
                                          {"heightfield", Kind::HeightField},
                                          {"triangles", Kind::Triangles}});
  ShapeDesc s;
  s.loc = doc.locate(j);
  if (const Json* v = o.take("id")) s.id = doc.readString(*v, "id");
  const Json* materialV = o.take("material");
  if (materialV != nullptr) {
    const std::string mname = doc.readString(*materialV, "material");
    s.material = doc.desc().findMaterial(mname);
    if (s.material < 0) {
      std::vector<std::string> names;
      for (const MaterialDesc& m : doc.desc().materials) names.push_back(m.name);
      doc.fail(*materialV, "unknown material '" + mname + "'; " +
                               (names.empty() ? std::string("no materials are defined")
                                              : "defined materials: " + joinSorted(names)));
    }
  }
  // "emission": 0 means none (and, on a mesh file, turns the file's Ke off).
  const Json* emissionV = o.take("emission");
  if (emissionV != nullptr) {
    if (emissionV->is_object()) {
      // An emission map: radiance = scale * texture(u, v); the shape needs uvs.
      s.emissionMap = readTexture(doc, *emissionV, "emission", false);
      if (maxComponent(s.emissionMap.scale) > 0.0f)
        s.emission = s.emissionMap.scale;
      else
        s.emissionMap = TextureDesc{};  // scale 0: no emission, as "emission": 0
    } else {
      const Rgb e = doc.readColor(*emissionV, "emission", false);
      if (maxComponent(e) > 0.0f) s.emission = e;
    }
  }
  if (const Json* v = o.take("emit_two_sided")) s.emitTwoSided = doc.readBool(*v, "emit_two_sided");
  if (const Json* v = o.take("flip_normals")) s.flipNormals = doc.readBool(*v, "flip_normals");
  if (const Json* v = o.take("shading")) s.shading = readShading(doc, *v);

  // Conveniences of the analytic shapes, composed before 'transform'.
  DMat4 local(1.0);
  const auto centerRadius = [&]() {
    DVec3 c(0.0);
    double r = 1.0;
    if (const Json* v = o.take("center")) c = doc.readVec3(*v, "center");
    if (const Json* v = o.take("radius")) r = doc.readPositive(*v, "radius");
    local = glm::scale(glm::translate(DMat4(1.0), c), DVec3(r));
  };
  switch (kind) {
    case Kind::Rectangle: {
      DVec3 c(0.0);
      glm::dvec2 size(2.0, 2.0);
      if (const Json* v = o.take("center")) c = doc.readVec3(*v, "center");
      if (const Json* v = o.take("size")) {
        size = doc.readVec2(*v, "size");
        if (!(size.x > 0.0) || !(size.y > 0.0)) doc.fail(*v, "'size' must be positive");
      }
      local = glm::scale(glm::translate(DMat4(1.0), c), DVec3(size.x / 2.0, size.y / 2.0, 1.0));
      if (!cache.rectangle) cache.rectangle = std::make_shared<TriMesh>(makeRectangle());
      s.type = ShapeType::Rectangle;
      s.mesh = cache.rectangle;
      break;
    }
    case Kind::Box: {
      DVec3 lo(-1.0), hi(1.0);
      const Json* minV = o.take("min");
      const Json* maxV = o.take("max");
      if (minV != nullptr) lo = doc.readVec3(*minV, "min");
      if (maxV != nullptr) hi = doc.readVec3(*maxV, "max");
      if (!(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z)) {
        doc.fail(maxV != nullptr ? *maxV : *minV, "'max' must exceed 'min' on every axis");
      }
      local = glm::scale(glm::translate(DMat4(1.0), (lo + hi) / 2.0), (hi - lo) / 2.0);
      if (!cache.box) cache.box = std::make_shared<TriMesh>(makeBox());
      s.type = ShapeType::Box;
      s.mesh = cache.box;
      break;
    }
    case Kind::Disk:
      centerRadius();
      if (!cache.disk) cache.disk = std::make_shared<TriMesh>(makeDisk());
      s.type = ShapeType::Disk;
      s.mesh = cache.disk;
      break;
    case Kind::Sphere:
      centerRadius();
      s.type = ShapeType::Sphere;
      if (const Json* v = o.take("segments")) {  // [around, pole to pole]: a coarser or finer tessellation
        const Json& a = doc.checkArray(*v, "segments", 2, "integers");
        const auto su = static_cast<int>(doc.readInteger(a[0], "segments[0]", 3, 4096));
        const auto sv = static_cast<int>(doc.readInteger(a[1], "segments[1]", 2, 4096));
        s.mesh = std::make_shared<TriMesh>(makeSphere(su, sv));
      } else {
        if (!cache.sphere) cache.sphere = std::make_shared<TriMesh>(makeSphere());
        s.mesh = cache.sphere;
      }
      break;
    case Kind::HeightField:
      s.type = ShapeType::HeightField;
      s.mesh = readHeightField(doc, o, j);
      break;
    case Kind::Triangles:
      s.type = ShapeType::Mesh;
      s.mesh = readTriangles(doc, o, j);
      break;
    case Kind::Mesh:
      break;  // below
  }
  DMat4 transform(1.0);
  if (const Json* v = o.take("transform")) transform = readTransform(doc, *v);

  if (kind != Kind::Mesh) {
    o.finish();
    s.toWorld = transform * local;
    doc.desc().shapes.push_back(std::move(s));
    return;
  }
  const Json* fileV = o.take("file");
  if (fileV == nullptr) doc.fail(j, "mesh shape needs 'file'");
  const std::string path = doc.resolve(doc.readString(*fileV, "file"));
  bool useFileMaterials = true;
  if (const Json* v = o.take("use_file_materials")) useFileMaterials = doc.readBool(*v, "use_file_materials");
  o.finish();
  std::vector<ShapeDesc> parts =
      loadMeshFile(path, doc.locate(*fileV), doc.desc(), useFileMaterials && materialV == nullptr);
  for (ShapeDesc& p : parts) {
    if (!s.id.empty()) p.id = parts.size() == 1 ? s.id : s.id + "/" + p.id;
    p.loc = s.loc;
    p.toWorld = transform * p.toWorld;
    if (materialV != nullptr) p.material = s.material;
    if (emissionV != nullptr) p.emission = s.emission, p.emissionMap = s.emissionMap;
    p.emitTwoSided = s.emitTwoSided;
    p.flipNormals = s.flipNormals;
    p.shading = s.shading;  // the shape's "shading" holds for every mesh of its file
    doc.desc().shapes.push_back(std::move(p));
  }
}

void readLight(Doc& doc, const Json& j, size_t index) {
  const std::string name = "lights[" + std::to_string(index) + "]";
  Obj o(doc, j, name, "light",
        {"type", "position", "direction", "intensity", "irradiance", "cutoff", "falloff", "falloff_curve"});
  const Json* typeV = o.take("type");
  if (typeV == nullptr) doc.fail(j, "light needs a 'type'; valid types: directional, point, spot");
  LightDesc l;
  l.loc = doc.locate(j);
  l.type = doc.readChoice<LightType>(
      *typeV, "type", "light type", true,
      {{"point", LightType::Point}, {"directional", LightType::Directional}, {"spot", LightType::Spot}});
  const char* typeWord = l.type == LightType::Point  ? "point"
                         : l.type == LightType::Spot ? "spot"
                                                     : "directional";
  const auto need = [&](const char* key) -> const Json& {
    const Json* v = o.take(key);
    if (v == nullptr) doc.fail(j, std::string(typeWord) + " light needs '" + key + "'");
    return *v;
  };
  const auto direction = [&]() {
    const Json& v = need("direction");
    const DVec3 d = doc.readVec3(v, "direction");
    if (!(glm::length(d) > 0.0)) doc.fail(v, "'direction' must not be zero");
    return glm::normalize(d);
  };
  if (l.type == LightType::Directional) {
    l.direction = direction();
    l.irradiance = doc.readColor(need("irradiance"), "irradiance", false);
  } else {
    l.position = doc.readVec3(need("position"), "position");
    l.intensity = doc.readColor(need("intensity"), "intensity", false);
  }
  if (l.type == LightType::Spot) {
    l.direction = direction();
    const Json* cutoffV = o.take("cutoff");
    const Json* falloffV = o.take("falloff");
    if (const Json* v = o.take("falloff_curve")) {
      l.falloffCurve =
          doc.readChoice<SpotFalloff>(*v, "falloff_curve", "falloff_curve", false,
                                      {{"smooth", SpotFalloff::Smooth}, {"linear", SpotFalloff::Linear}});
    }
    if (cutoffV != nullptr) l.cutoffDeg = doc.readInRange(*cutoffV, "cutoff", 0.0, 180.0, true, false);
    l.falloffDeg = 0.75 * l.cutoffDeg;  // Mitsuba's beam_width default
    if (falloffV != nullptr) {
      l.falloffDeg = doc.readInRange(*falloffV, "falloff", 0.0, 180.0, false, false);
      if (l.falloffDeg > l.cutoffDeg) {
        doc.fail(*falloffV, "'falloff' must not exceed 'cutoff' (" + fmt::format("{}", l.cutoffDeg) +
                                "), got " + doc.spell(*falloffV));
      }
    }
  }
  o.finish();
  doc.desc().lights.push_back(l);
}

/// The light at infinity: {"type": "gradient", "sky", "ground", "up"} or
/// {"type": "map", "file", "scale", "transform"}.
void readEnvironment(Doc& doc, const Json& j, EnvironmentDesc& env) {
  Obj o(doc, j, "environment", "environment", {"type", "sky", "ground", "up", "file", "scale", "transform"});
  env.loc = doc.locateKey(j);
  const Json* typeV = o.take("type");
  if (typeV == nullptr) doc.fail(j, "environment needs a 'type'; valid types: gradient, map");
  env.type = doc.readChoice<EnvironmentType>(
      *typeV, "type", "environment type", true,
      {{"gradient", EnvironmentType::Gradient}, {"map", EnvironmentType::Map}});
  if (env.type == EnvironmentType::Gradient) {
    const Json* skyV = o.take("sky");
    if (skyV == nullptr) doc.fail(j, "gradient environment needs 'sky'");
    env.sky = doc.readColor(*skyV, "sky", false);
    if (const Json* v = o.take("ground")) env.ground = doc.readColor(*v, "ground", false);
    if (const Json* v = o.take("up")) {
      env.up = doc.readVec3(*v, "up");
      if (!(glm::length(env.up) > 0.0)) doc.fail(*v, "'up' must not be zero");
      env.up = glm::normalize(env.up);
    }
  } else {
    readLatLongMap(doc, o, j, env, "map environment", "environment's");
  }
  o.finish();
}

}  // namespace

SceneDesc loadJsonScene(const std::string& path) {
  SceneDesc desc;
  desc.path = path;
  Doc doc(path, readSceneFile(path), desc);
  const Json root = parseDocument(doc);

  Obj top(doc, root, "scene", "scene",
          {"camera", "film", "render", "materials", "shapes", "lights", "environment"});
  desc.camera.loc = desc.film.loc = desc.render.loc = SourceLoc{path};
  if (const Json* v = top.take("materials")) readMaterials(doc, *v);
  if (const Json* v = top.take("camera")) readCamera(doc, *v, desc.camera);
  if (const Json* v = top.take("film")) readFilm(doc, *v, desc.film);
  if (const Json* v = top.take("render")) readRender(doc, *v, desc.render);
  if (const Json* v = top.take("shapes")) {
    if (!v->is_array()) doc.fail(*v, "'shapes' must be an array, got " + std::string(describeType(*v)));
    ShapeCache cache;
    for (size_t i = 0; i < v->size(); ++i) readShape(doc, (*v)[i], i, cache);
  }
  if (const Json* v = top.take("lights")) {
    if (!v->is_array()) doc.fail(*v, "'lights' must be an array, got " + std::string(describeType(*v)));
    for (size_t i = 0; i < v->size(); ++i) readLight(doc, (*v)[i], i);
  }
  if (const Json* v = top.take("environment")) readEnvironment(doc, *v, desc.environment);
  top.finish();
  validateScene(desc, desc.warnings);
  return desc;
}

}  // namespace radray
