// loadMeshFile: triangle meshes and their materials from OBJ/MTL (geometry by readObj,
// materials by assimp), PLY, STL, OFF and glTF (assimp). The file's coordinates are kept
// as they are (no handedness, unit or up-axis conversion), and so is its vertex sharing;
// node transforms of the file become each shape's toWorld.
#include <assimp/ObjMaterial.h>
#include <assimp/material.h>
#include <assimp/mesh.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/obj_reader.h"
#include "core/scene_desc.h"

namespace radray {

namespace {

DMat4 convertMatrix(const aiMatrix4x4& t) {
  const ai_real* rowMajor = &t.a1;
  DMat4 m(1.0);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m[c][r] = static_cast<double>(rowMajor[r * 4 + c]);
  }
  return m;
}

std::string pluralize(size_t n, const char* word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

/// Reads one colour property; false when the material does not have it.
bool getColor(const aiMaterial& mat, const char* key, unsigned type, unsigned index, Rgb& out) {
  aiColor3D c;
  if (mat.Get(key, type, index, c) != AI_SUCCESS) return false;
  out = Rgb(c.r, c.g, c.b);
  return true;
}

/// Clamps a reflectance into [0,1] (a file's values are taken as they come, but every
/// method needs an albedo that does not create energy); says so when it changes it.
Rgb clampAlbedo(Rgb v, const char* what, const std::string& matName, const std::string& path,
                const SourceLoc& loc, SceneDesc& desc) {
  Rgb c = v;
  for (int i = 0; i < 3; ++i) c[i] = std::isfinite(c[i]) ? std::clamp(c[i], 0.0f, 1.0f) : 0.0f;
  if (c != v) {
    desc.warnings.push_back(
        {loc, "material '" + matName + "' of '" + path + "': " + what + " clamped into [0, 1]"});
  }
  return c;
}

struct FileMaterial {
  int index = -1;               ///< into desc.materials; -1 = the default material
  std::optional<Rgb> emission;  ///< Ke / emissive, W/(m^2 sr)
  TextureDesc emissionMap;      ///< map_Ke, times Ke (1 where Ke is 0 or absent)
};

/// The file's texture maps (MTL: map_Kd, map_Ks, map_Ns, map_Bump / bump with -bm, refl)
/// onto the material; paths are relative to the mesh file. Every other map is named in a
/// warning, and so is a map whose file is missing (it is dropped).
void convertTextures(const aiMaterial& mat, MaterialDesc& m, FileMaterial& fm, bool mirror,
                     const std::string& path, const SourceLoc& loc, const std::string& who, SceneDesc& desc) {
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  // The map's file, resolved; empty when the material has none or the file is missing.
  const auto fileOf = [&](aiTextureType type, const char* mtl) -> std::string {
    if (mat.GetTextureCount(type) == 0) return {};
    aiString rel;
    if (mat.GetTexture(type, 0, &rel) != AI_SUCCESS || rel.length == 0) return {};
    std::string r = rel.C_Str();
    std::replace(r.begin(), r.end(), '\\', '/');
    if (!r.empty() && r[0] == '*') {
      desc.warnings.push_back(
          {loc, who + mtl + " '" + r + "' is an embedded texture: not supported, ignored"});
      return {};
    }
    const std::filesystem::path p(r);
    const std::string full = (p.is_absolute() ? p : dir / p).lexically_normal().string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(full, ec)) {
      desc.warnings.push_back({loc, who + mtl + " file '" + full + "' does not exist; the map is ignored"});
      return {};
    }
    if (mat.GetTextureCount(type) > 1)
      desc.warnings.push_back({loc, who + "only the first " + mtl + " map is used"});
    return full;
  };
  const auto scaleOr = [](const Rgb& c, float fallback) {
    return maxComponent(c) > 0.0f ? c : Rgb(fallback);
  };
  if (std::string f = fileOf(aiTextureType_DIFFUSE, "map_Kd"); !f.empty()) {
    m.kdMap.path = f;
    m.kdMap.loc = loc;
    m.kdMap.scale = scaleOr(m.kd, 1.0f);  // the MTL spec: the map is multiplied by Kd
    m.kd = m.kdMap.scale;
  }
  if (std::string f = fileOf(aiTextureType_SPECULAR, "map_Ks"); !f.empty()) {
    if (mirror) {
      desc.warnings.push_back(
          {loc, who + "map_Ks on a mirror (illum 3-9): a map of the mirror's reflectance is "
                      "not supported; ignored"});
    } else {
      m.ksMap.path = f;
      m.ksMap.loc = loc;
      m.ksMap.scale = scaleOr(m.ks, 1.0f);
      m.ks = m.ksMap.scale;
    }
  }
  if (std::string f = fileOf(aiTextureType_SHININESS, "map_Ns"); !f.empty()) {
    m.nsMap.path = f;
    m.nsMap.loc = loc;
    m.nsMap.scale = Rgb(m.ns > 0.0f ? m.ns : 1000.0f);  // map in [0, 1] times Ns (MTL's range: 0-1000)
  }
  if (std::string f = fileOf(aiTextureType_HEIGHT, "map_Bump"); !f.empty()) {
    m.bumpMap.path = f;
    m.bumpMap.loc = loc;
    float bm = 1.0f;  // -bm: the MTL spec's bump multiplier, in the file's units (default 1)
    if (mat.Get(AI_MATKEY_OBJ_BUMPMULT_HEIGHT(0), bm) != AI_SUCCESS || !std::isfinite(bm)) bm = 1.0f;
    m.bumpScale = bm;
  }
  if (std::string f = fileOf(aiTextureType_REFLECTION, "refl"); !f.empty()) {
    m.reflectionMap.type = EnvironmentType::Map;
    m.reflectionMap.loc = loc;
    m.reflectionMap.image = loadEnvironmentImage(f, loc);
    desc.warnings.push_back(
        {loc,
         who + "refl '" + f +
             "' is read as a lat-long map (sphere and cube "
             "reflection maps are not supported)" +
             (maxComponent(m.kr) > 0.0f ? std::string()
                                        : "; it has no effect: the material is not a mirror (illum 3-9)")});
  }
  if (std::string f = fileOf(aiTextureType_EMISSIVE, "map_Ke"); !f.empty()) {
    // The emitted radiance is Ke times the map (white where the file gives no Ke).
    fm.emissionMap.path = f;
    fm.emissionMap.loc = loc;
    fm.emissionMap.scale = fm.emission ? *fm.emission : Rgb(1.0f);
    fm.emission = fm.emissionMap.scale;  // stands for the map until prepareScene reads it
  }
  const std::pair<aiTextureType, const char*> unmapped[] = {
      {aiTextureType_AMBIENT, "map_Ka"},
      {aiTextureType_OPACITY, "map_d"},
      {aiTextureType_NORMALS, "norm (normal map)"},
      {aiTextureType_DISPLACEMENT, "disp"},
      {aiTextureType_BASE_COLOR, "base colour map"},
      {aiTextureType_METALNESS, "metallic map"},
      {aiTextureType_DIFFUSE_ROUGHNESS, "roughness map"},
      {aiTextureType_LIGHTMAP, "light map"},
      {aiTextureType_UNKNOWN, "unknown map"}};
  for (const auto& [type, what] : unmapped) {
    if (mat.GetTextureCount(type) > 0)
      desc.warnings.push_back({loc, who + what + " is not supported; ignored"});
  }
}

FileMaterial convertMaterial(const aiMaterial& mat, const std::string& path, const SourceLoc& loc,
                             SceneDesc& desc) {
  FileMaterial out;
  aiString aiName;
  mat.Get(AI_MATKEY_NAME, aiName);
  const std::string name = aiName.C_Str();
  // assimp's stand-ins when the file defines no material (OBJ without usemtl; PLY, STL
  // and OFF, whose unnamed placeholder would otherwise be a white kd = ks = 1).
  if (name.empty() || name == AI_DEFAULT_MATERIAL_NAME) return out;

  MaterialDesc m;
  m.name = name;
  m.loc = loc;
  Rgb kd(0.0f), ks(0.0f), ke(0.0f);
  getColor(mat, AI_MATKEY_COLOR_DIFFUSE, kd);
  getColor(mat, AI_MATKEY_COLOR_SPECULAR, ks);
  m.kd = clampAlbedo(kd, "Kd", name, path, loc, desc);
  ks = clampAlbedo(ks, "Ks", name, path, loc, desc);
  float ns = 0.0f;
  if (mat.Get(AI_MATKEY_SHININESS, ns) == AI_SUCCESS && std::isfinite(ns)) m.ns = std::max(ns, 0.0f);
  int illum = -1;
  mat.Get(AI_MATKEY_OBJ_ILLUM, illum);
  const std::string who = "material '" + name + "' of '" + path + "': ";
  // MTL's illumination models (the MTL spec): 0-2 colour / diffuse / Blinn-Phong (assimp
  // reports 1 when the file has no illum, so Ks stays a highlight for all three); 3 and 8
  // a mirror; 5 a Fresnel mirror; 6 and 7 refraction on: radray's dielectric glass of
  // index Ni; 4 and 9 "glass on" without refraction: a thin pane (light goes straight
  // through, reflected by the pane's Fresnel R'); 10 shadow matte (not modelled).
  const bool glass = illum == 4 || illum == 6 || illum == 7 || illum == 9;
  const bool mirror = illum == 3 || illum == 5 || illum == 8;
  float ni = 1.0f;
  const bool hasNi = mat.Get(AI_MATKEY_REFRACTI, ni) == AI_SUCCESS && std::isfinite(ni) && ni > 0.0f;
  if (glass) {
    m.glass = illum == 6 || illum == 7 ? GlassType::Dielectric : GlassType::Thin;
    m.ior = hasNi && ni != 1.0f ? ni : 1.5f;
    Rgb tf(0.0f);  // Tf, the transmission filter: the transmitted light's tint
    if (getColor(mat, AI_MATKEY_COLOR_TRANSPARENT, tf) && maxComponent(tf) > 0.0f)
      m.glassTransmit = clampAlbedo(tf, "Tf", name, path, loc, desc);
    m.kd = Rgb(0.0f);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%g", m.ior);
    desc.warnings.push_back(
        {loc, who + "illum " + std::to_string(illum) + " is read as " +
                  (m.glass == GlassType::Thin ? "a thin glass pane" : "glass") + " of ior " + buf +
                  (hasNi && ni != 1.0f ? "" : " (no Ni other than 1 given)") +
                  "; its Kd, Ks, Ns and d are not used (glass reflects and transmits by Fresnel)"});
    out.index = static_cast<int>(desc.materials.size());
    desc.materials.push_back(std::move(m));
    return out;  // glass takes no maps or emission
  }
  if (mirror) {
    // Ks is the mirror's reflectance. It is not also used as a Phong lobe, or a lamp's
    // light would be reflected twice.
    m.kr = ks;
  } else {
    m.ks = ks;
  }
  if (illum == 5) {
    // Fresnel on: Schlick with the dielectric f0 of Ni (1.5 when the file gives none).
    const float n = hasNi && ni != 1.0f ? ni : 1.5f;
    const float f = (n - 1.0f) / (n + 1.0f);
    m.fresnel = FresnelModel::Schlick;
    m.f0 = Rgb(f * f);
  }
  if (illum == 10 || illum > 10) {
    desc.warnings.push_back({loc, who + "illum " + std::to_string(illum) + " is not modelled (ignored)"});
  }
  float opacity = 1.0f;
  if (mat.Get(AI_MATKEY_OPACITY, opacity) == AI_SUCCESS && std::isfinite(opacity) && opacity < 1.0f) {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%g", opacity);
    desc.warnings.push_back(
        {loc, who + "d = " + buf + ": transparency is not modelled (the surface is opaque)"});
  }
  // The PBR extension of MTL (Pr, Pm) and glTF's metallic-roughness: a Torrance-Sparrow GGX
  // lobe with alpha = roughness^2, Schlick f0 = mix(0.04, base colour, metallic), and the
  // base colour's diffuse part scaled by 1 - metallic (glTF 2.0 appendix B).
  float metallic = 0.0f, roughness = 0.0f;
  const bool hasMetallic =
      mat.Get(AI_MATKEY_METALLIC_FACTOR, metallic) == AI_SUCCESS && std::isfinite(metallic);
  const bool hasRoughness =
      mat.Get(AI_MATKEY_ROUGHNESS_FACTOR, roughness) == AI_SUCCESS && std::isfinite(roughness);
  if (hasMetallic || hasRoughness) {
    metallic = hasMetallic ? std::clamp(metallic, 0.0f, 1.0f) : 0.0f;
    roughness = hasRoughness ? std::clamp(roughness, 0.0f, 1.0f) : 1.0f;
    const Rgb base = m.kd;
    m.kd = base * (1.0f - metallic);
    m.ks = Rgb(1.0f);
    m.ns = 0.0f;
    m.model = SpecularModel::TorranceSparrow;
    m.distribution = MicrofacetDistribution::GGX;
    m.roughness = std::max(roughness * roughness, 1e-3f);
    m.fresnel = FresnelModel::Schlick;
    m.f0 = glm::mix(Rgb(0.04f), base, metallic);
    if (maxComponent(ks) > 0.0f && !mirror) {
      desc.warnings.push_back(
          {loc, who + "Ks ignored: the metallic-roughness parameters define the specular lobe"});
    }
  }
  if (getColor(mat, AI_MATKEY_COLOR_EMISSIVE, ke)) {
    float strength = 1.0f;
    mat.Get(AI_MATKEY_EMISSIVE_INTENSITY, strength);
    ke *= strength;
    for (int i = 0; i < 3; ++i) {
      if (!std::isfinite(ke[i]) || ke[i] < 0.0f) ke[i] = 0.0f;
    }
    if (maxComponent(ke) > 0.0f) out.emission = ke;
  }
  convertTextures(mat, m, out, mirror, path, loc, who, desc);
  out.index = static_cast<int>(desc.materials.size());
  desc.materials.push_back(std::move(m));
  return out;
}

/// The triangles of one assimp mesh as it gives them (faces other than triangles are
/// points and lines after aiProcess_Triangulate).
RawMesh rawMeshOf(const aiMesh& am) {
  RawMesh r;
  r.positions.reserve(am.mNumVertices);
  for (unsigned v = 0; v < am.mNumVertices; ++v)
    r.positions.emplace_back(am.mVertices[v].x, am.mVertices[v].y, am.mVertices[v].z);
  if (am.HasNormals()) {
    r.normals.reserve(am.mNumVertices);
    for (unsigned v = 0; v < am.mNumVertices; ++v)
      r.normals.emplace_back(am.mNormals[v].x, am.mNormals[v].y, am.mNormals[v].z);
  }
  if (am.HasTextureCoords(0)) {
    r.uvs.reserve(am.mNumVertices);
    for (unsigned v = 0; v < am.mNumVertices; ++v)
      r.uvs.emplace_back(am.mTextureCoords[0][v].x, am.mTextureCoords[0][v].y);
  }
  for (unsigned f = 0; f < am.mNumFaces; ++f) {
    const aiFace& face = am.mFaces[f];
    if (face.mNumIndices != 3) {
      ++r.pointsAndLines;
      continue;
    }
    r.triangles.emplace_back(face.mIndices[0], face.mIndices[1], face.mIndices[2]);
  }
  return r;
}

/// A file's mesh as radray keeps it: triangles only, degenerate ones dropped, vertices
/// compacted (in the file's order; no vertex is merged or split). Returns null when
/// nothing is left.
std::shared_ptr<const TriMesh> finishMesh(const RawMesh& raw, const std::string& label,
                                          const std::string& path, const SourceLoc& loc, SceneDesc& desc) {
  auto mesh = std::make_shared<TriMesh>();
  size_t degenerate = 0;
  const size_t nv = raw.positions.size();
  std::vector<UVec3> kept;  // in the file's vertex numbering
  for (const UVec3& idx : raw.triangles) {
    if (idx[0] >= nv || idx[1] >= nv || idx[2] >= nv) {
      ++degenerate;
      continue;
    }
    const Vec3& a = raw.positions[idx[0]];
    const Vec3& b = raw.positions[idx[1]];
    const Vec3& c = raw.positions[idx[2]];
    if (!isFinite(a) || !isFinite(b) || !isFinite(c)) {
      ++degenerate;
      continue;
    }
    const glm::dvec3 pa(a), pb(b), pc(c);
    const double area2 = glm::length(glm::cross(pb - pa, pc - pa));
    if (!(area2 > 0.0) || !std::isfinite(area2)) {
      ++degenerate;
      continue;
    }
    kept.push_back(idx);
  }
  if (degenerate > 0) {
    desc.warnings.push_back({loc, "dropped " + pluralize(degenerate, "degenerate triangle") +
                                      " (zero area or non-finite) of mesh '" + label + "' in '" + path +
                                      "'"});
  }
  if (raw.pointsAndLines > 0) {
    desc.warnings.push_back({loc, "ignored " + pluralize(raw.pointsAndLines, "point or line primitive") +
                                      " of mesh '" + label + "' in '" + path + "'"});
  }
  if (kept.empty()) return nullptr;

  // Keep only the vertices a triangle uses, in the file's order.
  std::vector<int64_t> remap(nv, -1);
  for (const UVec3& t : kept) remap[t.x] = remap[t.y] = remap[t.z] = 0;
  std::vector<size_t> source;  // new vertex -> file vertex
  for (size_t v = 0; v < nv; ++v) {
    if (remap[v] < 0) continue;
    remap[v] = static_cast<int64_t>(source.size());
    source.push_back(v);
    mesh->positions.push_back(raw.positions[v]);
  }
  mesh->indices.reserve(kept.size());
  for (const UVec3& t : kept) {
    mesh->indices.emplace_back(static_cast<uint32_t>(remap[t.x]), static_cast<uint32_t>(remap[t.y]),
                               static_cast<uint32_t>(remap[t.z]));
  }
  if (raw.normals.size() == nv && nv > 0) {
    bool allZero = true, valid = true;
    mesh->normals.reserve(source.size());
    for (size_t v : source) {
      const glm::dvec3 dn(raw.normals[v]);
      const double len = glm::length(dn);
      if (len > 0.0) allZero = false;
      if (!(len > 0.0) || !std::isfinite(len)) {
        valid = false;
        mesh->normals.emplace_back(0.0f);
        continue;
      }
      mesh->normals.emplace_back(Vec3(dn / len));
    }
    if (!valid) {
      mesh->normals.clear();
      // All-zero normals (common in STL files) just mean the file has none.
      if (!allZero) {
        desc.warnings.push_back({loc, "ignored the normals of mesh '" + label + "' in '" + path +
                                          "': some are zero or not finite"});
      }
    }
  }
  if (raw.uvs.size() == nv && nv > 0) {
    bool valid = true;
    mesh->uvs.reserve(source.size());
    for (size_t v : source) {
      const Vec2& t = raw.uvs[v];
      if (!std::isfinite(t.x) || !std::isfinite(t.y)) valid = false;
      mesh->uvs.push_back(t);
    }
    if (!valid) {
      mesh->uvs.clear();
      desc.warnings.push_back({loc, "ignored the texture coordinates of mesh '" + label + "' in '" + path +
                                        "': some are not finite"});
    }
  }
  return mesh;
}

/// Shape ids: each mesh's name, made unique within the file ("name#index" on a repeat).
std::vector<std::string> uniqueLabels(std::vector<std::string> names) {
  std::map<std::string, int> count;
  for (const std::string& n : names) ++count[n];
  for (size_t i = 0; i < names.size(); ++i) {
    if (count[names[i]] > 1) names[i].append(1, '#').append(std::to_string(i));
  }
  return names;
}

std::string readerReason(const Assimp::Importer& importer) {
  std::string reason = importer.GetErrorString();
  while (!reason.empty() && (reason.back() == '\n' || reason.back() == ' ')) reason.pop_back();
  return reason.empty() ? std::string("unknown error") : reason;
}

/// OBJ: geometry from readObj (the file's own vertex sharing), materials from assimp's
/// reading of the same file, matched by their `usemtl` names.
std::vector<ShapeDesc> loadObjFile(const std::string& path, const SourceLoc& loc, SceneDesc& desc,
                                   bool useFileMaterials, MeshFileParts parts) {
  const ObjData obj =
      readObj(path, loc, parts == MeshFileParts::Whole ? ObjParts::Whole : ObjParts::ByGroup, desc.warnings);
  Assimp::Importer importer;
  const aiScene* scene = nullptr;
  std::map<std::string, unsigned> materialByName;
  if (useFileMaterials && obj.usesMaterials) {
    scene = importer.ReadFile(path, 0);  // only its materials are used: the MTL, as assimp reads it
    if (scene == nullptr)
      throw SceneError(
          loc, "cannot read the materials of mesh file '" + path + "': " + readerReason(importer), path);
    for (unsigned i = 0; i < scene->mNumMaterials; ++i) {
      aiString name;
      scene->mMaterials[i]->Get(AI_MATKEY_NAME, name);
      materialByName.emplace(name.C_Str(), i);
    }
  }
  std::vector<std::string> names;
  for (const RawMesh& m : obj.meshes) names.push_back(m.name);
  const std::vector<std::string> labels = uniqueLabels(names);
  std::map<unsigned, FileMaterial> materials;  // by assimp material index, converted on first use
  std::vector<ShapeDesc> shapes;
  for (size_t i = 0; i < obj.meshes.size(); ++i) {
    const RawMesh& raw = obj.meshes[i];
    ShapeDesc s;
    s.mesh = finishMesh(raw, labels[i], path, loc, desc);
    if (!s.mesh) continue;
    s.id = labels[i];
    s.loc = loc;
    s.type = ShapeType::Mesh;
    s.toWorld = DMat4(1.0);
    if (scene != nullptr && !raw.material.empty()) {
      const auto named = materialByName.find(raw.material);
      if (named == materialByName.end()) {
        desc.warnings.push_back({loc, "mesh '" + labels[i] + "' in '" + path + "' uses material '" +
                                          raw.material +
                                          "', which its MTL does not define; it takes the default"});
      } else {
        auto it = materials.find(named->second);
        if (it == materials.end())
          it =
              materials
                  .emplace(named->second, convertMaterial(*scene->mMaterials[named->second], path, loc, desc))
                  .first;
        s.material = it->second.index;
        s.emission = it->second.emission;
        s.emissionMap = it->second.emissionMap;
      }
    }
    shapes.push_back(std::move(s));
  }
  if (shapes.empty()) throw SceneError(loc, "mesh file '" + path + "' holds no triangles", path);
  return shapes;
}

}  // namespace

std::vector<ShapeDesc> loadMeshFile(const std::string& path, const SourceLoc& loc, SceneDesc& desc,
                                    bool useFileMaterials, MeshFileParts parts) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext == ".obj") return loadObjFile(path, loc, desc, useFileMaterials, parts);

  Assimp::Importer importer;
  // Triangulate polygons; nothing that moves, flips or rescales the file's coordinates, and
  // no generated normals (a file without them stays faceted). PLY, OFF and glTF index
  // their vertices, and assimp keeps those lists: vertices stay shared exactly where the
  // file shares them. Other formats (STL has no indices; assimp expands some per corner)
  // have equal corners welded (equal position, normal, uv and colour: shading-neutral).
  const bool indexed = ext == ".ply" || ext == ".off" || ext == ".gltf" || ext == ".glb";
  const unsigned flags = aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure |
                         (indexed ? 0u : static_cast<unsigned>(aiProcess_JoinIdenticalVertices));
  const aiScene* scene = importer.ReadFile(path, flags);
  if (scene == nullptr)
    throw SceneError(loc, "cannot read mesh file '" + path + "': " + readerReason(importer), path);
  if ((scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0 || scene->mRootNode == nullptr) {
    throw SceneError(loc, "cannot read mesh file '" + path + "': the file holds no complete scene", path);
  }

  const std::string stem = std::filesystem::path(path).stem().string();
  std::vector<std::shared_ptr<const TriMesh>> meshes(scene->mNumMeshes);
  std::vector<std::string> names(scene->mNumMeshes);
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi)
    names[mi] = scene->mMeshes[mi]->mName.length > 0 ? std::string(scene->mMeshes[mi]->mName.C_Str()) : stem;
  const std::vector<std::string> labels = uniqueLabels(names);
  std::vector<bool> converted(scene->mNumMeshes, false);
  std::map<unsigned, FileMaterial> materials;  // by assimp material index, converted on first use
  std::vector<bool> instanced(scene->mNumMeshes, false);
  std::vector<ShapeDesc> shapes;

  const auto addInstance = [&](unsigned meshIndex, const DMat4& toWorld) {
    const aiMesh& am = *scene->mMeshes[meshIndex];
    if (!converted[meshIndex]) {
      converted[meshIndex] = true;
      meshes[meshIndex] = finishMesh(rawMeshOf(am), labels[meshIndex], path, loc, desc);
    }
    if (!meshes[meshIndex]) return;
    ShapeDesc s;
    s.id = labels[meshIndex];
    s.loc = loc;
    s.type = ShapeType::Mesh;
    s.toWorld = toWorld;
    s.mesh = meshes[meshIndex];
    if (useFileMaterials && am.mMaterialIndex < scene->mNumMaterials) {
      auto it = materials.find(am.mMaterialIndex);
      if (it == materials.end()) {
        it = materials
                 .emplace(am.mMaterialIndex,
                          convertMaterial(*scene->mMaterials[am.mMaterialIndex], path, loc, desc))
                 .first;
      }
      s.material = it->second.index;
      s.emission = it->second.emission;
      s.emissionMap = it->second.emissionMap;
    }
    shapes.push_back(std::move(s));
  };

  // Depth-first over the node graph, accumulating the file's transforms.
  struct Pending {
    const aiNode* node;
    DMat4 parent;
  };
  std::vector<Pending> stack{{scene->mRootNode, DMat4(1.0)}};
  std::vector<std::pair<unsigned, DMat4>> order;
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    const DMat4 toWorld = p.parent * convertMatrix(p.node->mTransformation);
    for (unsigned k = 0; k < p.node->mNumMeshes; ++k) {
      const unsigned mi = p.node->mMeshes[k];
      if (mi < scene->mNumMeshes) {
        order.emplace_back(mi, toWorld);
        instanced[mi] = true;
      }
    }
    for (unsigned c = p.node->mNumChildren; c-- > 0;) stack.push_back({p.node->mChildren[c], toWorld});
  }
  for (unsigned mi = 0; mi < scene->mNumMeshes; ++mi) {
    if (!instanced[mi]) order.emplace_back(mi, DMat4(1.0));  // a mesh no node places
  }
  for (const auto& [mi, toWorld] : order) addInstance(mi, toWorld);

  if (shapes.empty()) throw SceneError(loc, "mesh file '" + path + "' holds no triangles", path);
  return shapes;
}

}  // namespace radray
