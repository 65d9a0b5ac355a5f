#include "integrate/bake.h"

#include <assimp/material.h>
#include <assimp/mesh.h>
#include <assimp/scene.h>
#include <unistd.h>

#include <algorithm>
#include <assimp/Exporter.hpp>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <unordered_map>

#include "core/atomic_file.h"
#include "core/hash.h"
#include "core/scene_desc.h"
#include "integrate/pipeline_internal.h"

namespace radray {

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

void warn(const std::string& msg, Observer* observer, RunStats& stats) {
  stats.warnings.push_back(msg);
  if (observer) observer->diagnostic(Severity::Warning, msg);
}

float srgbEncode(float x) {
  x = std::clamp(x, 0.0f, 1.0f);
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

/// Gouraud corner values of one leaf side. The solution interpolates its corner values
/// linearly inside the leaf, so three interior lookups at barycentrics (4,1,1)/6 and
/// permutations recover them exactly: c_i = 2 v_i - (v_0 + v_1 + v_2) / 3.
void cornerValues(const RadiositySolution& sol, const ElementNode& leaf, bool front, Rgb out[3]) {
  Rgb v[3];
  for (int i = 0; i < 3; ++i) {
    SurfacePoint sp;
    const float w[3] = {i == 0 ? 4.0f / 6 : 1.0f / 6, i == 1 ? 4.0f / 6 : 1.0f / 6,
                        i == 2 ? 4.0f / 6 : 1.0f / 6};
    sp.p = w[0] * leaf.p[0] + w[1] * leaf.p[1] + w[2] * leaf.p[2];
    sp.ng = sp.ns = leaf.n;
    sp.shape = leaf.shape;
    sp.prim = leaf.prim;
    v[i] = sol.radiosity(sp, front, Shading::Gouraud);
  }
  const Rgb mean = (v[0] + v[1] + v[2]) * (1.0f / 3.0f);
  for (int i = 0; i < 3; ++i) out[i] = glm::max(2.0f * v[i] - mean, Rgb(0.0f));
}

struct VertexKey {
  uint32_t bits[6];
  bool operator==(const VertexKey& o) const { return std::memcmp(bits, o.bits, sizeof bits) == 0; }
};
struct VertexKeyHash {
  size_t operator()(const VertexKey& k) const { return static_cast<size_t>(fnv1aOf(k.bits)); }
};
/// Position bits and the normal to about a degree: leaves of one plane share a vertex
/// (their Gouraud corner values are the same, up to the rounding of cornerValues()),
/// leaves across a crease or of another shape do not.
VertexKey keyOf(const Vec3& p, const Vec3& n) {
  VertexKey k;
  const float f[3] = {p.x, p.y, p.z};
  std::memcpy(k.bits, f, sizeof f);
  for (int i = 0; i < 3; ++i)
    k.bits[3 + i] = static_cast<uint32_t>(static_cast<int32_t>(std::lround(n[i] * 64.0f)));
  return k;
}

}  // namespace

Rgb bakeColor(const Rgb& radiosity, const BakeOptions& options) {
  const Rgb c = radiosity * (kInvPi * static_cast<float>(std::exp2(options.exposure)));
  if (options.colors == "linear") return c;
  if (options.colors == "srgb") return Rgb(srgbEncode(c[0]), srgbEncode(c[1]), srgbEncode(c[2]));
  throw Error("unknown bake colors '" + options.colors + "'; valid values: linear, srgb");
}

BakeCounts writeBakedMesh(const PreparedScene& scene, const RadiositySolution& solution,
                          const std::string& path, const BakeOptions& options) {
  const std::filesystem::path target(path);
  const std::string ext = target.extension().string();
  const char* format = ext == ".ply" ? "ply" : ext == ".glb" ? "glb2" : nullptr;
  if (!format) throw Error("cannot write '" + path + "': unsupported mesh format; valid formats: .ply, .glb");
  bakeColor(Rgb(0.0f), options);  // validates the encoding before any work

  // assimp's PLY exporter writes uchar colours as (int)(c * 255) (truncating, and
  // wrapping above 1): clamp, and hand it the centre of the nearest 1/255 step.
  const bool eightBit = ext == ".ply";
  size_t clamped = 0;
  auto quantize8 = [](Rgb c, size_t& clampedCount) {
    if (maxComponent(c) > 1.0f) ++clampedCount;
    for (int i = 0; i < 3; ++i) c[i] = (std::round(std::clamp(c[i], 0.0f, 1.0f) * 255.0f) + 0.5f) / 255.0f;
    return c;
  };
  const ElementMesh& mesh = solution.mesh();
  // Leaves per shape, and which side of each shape carries more light.
  std::vector<std::vector<int32_t>> leavesOf(scene.shapes.size());
  std::vector<double> power(scene.shapes.size() * 2, 0.0);
  for (int32_t l : solution.leaves()) {
    const ElementNode& n = mesh.node(l);
    if (n.shape >= scene.shapes.size()) continue;
    leavesOf[n.shape].push_back(l);
    for (int side = 0; side < 2; ++side)
      power[n.shape * 2 + side] += double(n.area) * luminance(solution.values(l, side).total);
  }

  BakeCounts counts;
  auto ai = std::make_unique<aiScene>();
  std::vector<aiMesh*> meshes;
  std::vector<aiMaterial*> materials;
  for (size_t s = 0; s < scene.shapes.size(); ++s) {
    if (leavesOf[s].empty()) continue;
    const bool front = power[s * 2] >= power[s * 2 + 1];
    std::unordered_map<VertexKey, uint32_t, VertexKeyHash> index;
    std::vector<Vec3> pos, nrm;
    std::vector<Rgb> col;
    std::vector<UVec3> faces;
    for (int32_t l : leavesOf[s]) {
      const ElementNode& n = mesh.node(l);
      Rgb c[3];
      cornerValues(solution, n, front, c);
      const Vec3 normal = front ? n.n : -n.n;
      uint32_t v[3];
      for (int k = 0; k < 3; ++k) {
        Rgb colour = bakeColor(c[k], options);
        if (eightBit) colour = quantize8(colour, clamped);
        const auto [it, fresh] = index.emplace(keyOf(n.p[k], normal), static_cast<uint32_t>(pos.size()));
        if (fresh) {
          pos.push_back(n.p[k]);
          nrm.push_back(Vec3(0.0f));
          col.push_back(colour);
        }
        nrm[it->second] += n.area * normal;
        v[k] = it->second;
      }
      faces.push_back(front ? UVec3(v[0], v[1], v[2]) : UVec3(v[0], v[2], v[1]));
    }
    auto* m = new aiMesh();
    meshes.push_back(m);
    m->mName = aiString(scene.shapes[s].id.empty() ? "shape" + std::to_string(s) : scene.shapes[s].id);
    m->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
    m->mMaterialIndex = static_cast<unsigned>(materials.size());
    m->mNumVertices = static_cast<unsigned>(pos.size());
    m->mVertices = new aiVector3D[pos.size()];
    m->mNormals = new aiVector3D[pos.size()];
    m->mColors[0] = new aiColor4D[pos.size()];
    for (size_t i = 0; i < pos.size(); ++i) {
      const DVec3 w = DVec3(pos[i]) + scene.origin;  // back in the scene's world
      m->mVertices[i] = aiVector3D(static_cast<float>(w.x), static_cast<float>(w.y), static_cast<float>(w.z));
      const float len = glm::length(nrm[i]);
      const Vec3 u = len > 0.0f ? nrm[i] / len : Vec3(0.0f, 0.0f, 1.0f);
      m->mNormals[i] = aiVector3D(u.x, u.y, u.z);
      m->mColors[0][i] = aiColor4D(col[i][0], col[i][1], col[i][2], 1.0f);
    }
    m->mNumFaces = static_cast<unsigned>(faces.size());
    m->mFaces = new aiFace[faces.size()];
    for (size_t f = 0; f < faces.size(); ++f) {
      m->mFaces[f].mNumIndices = 3;
      m->mFaces[f].mIndices = new unsigned[3]{faces[f].x, faces[f].y, faces[f].z};
    }
    auto* mat = new aiMaterial();
    const aiString name(m->mName);
    mat->AddProperty(&name, AI_MATKEY_NAME);
    const aiColor4D white(1.0f, 1.0f, 1.0f, 1.0f);
    mat->AddProperty(&white, 1, AI_MATKEY_COLOR_DIFFUSE);
    materials.push_back(mat);
    ++counts.meshes;
    counts.vertices += pos.size();
    counts.triangles += faces.size();
  }
  counts.clampedVertices = clamped;
  if (meshes.empty()) throw Error("cannot bake '" + path + "': the solution has no elements");

  ai->mNumMeshes = static_cast<unsigned>(meshes.size());
  ai->mMeshes = new aiMesh*[meshes.size()];
  ai->mNumMaterials = static_cast<unsigned>(materials.size());
  ai->mMaterials = new aiMaterial*[materials.size()];
  ai->mRootNode = new aiNode("radray_bake");
  ai->mRootNode->mNumMeshes = ai->mNumMeshes;
  ai->mRootNode->mMeshes = new unsigned[meshes.size()];
  for (size_t i = 0; i < meshes.size(); ++i) {
    ai->mMeshes[i] = meshes[i];
    ai->mMaterials[i] = materials[i];
    ai->mRootNode->mMeshes[i] = static_cast<unsigned>(i);
  }

  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  AtomicFile tmp(target, ext);
  Assimp::Exporter exporter;
  if (exporter.Export(ai.get(), format, tmp.path().string()) != aiReturn_SUCCESS)
    throw Error("cannot write '" + path + "': " + exporter.GetErrorString());
  std::error_code ec;
  if (!tmp.commit(ec)) throw Error("cannot write '" + path + "': " + ec.message());
  return counts;
}

RunStats bakeScene(const std::string& scenePath, const RenderOptions& options, const std::string& outputPath,
                   const BakeOptions& bake, Observer* observer) {
  RunStats stats;
  stats.method = "bake";
  const std::string ext = std::filesystem::path(outputPath).extension().string();
  if (ext != ".ply" && ext != ".glb")
    throw Error("cannot write '" + outputPath + "': unsupported mesh format; valid formats: .ply, .glb");
  bakeColor(Rgb(0.0f), bake);
  const SolvedScene solved = loadPrepareAndSolve(scenePath, options, observer, stats);
  const auto t0 = Clock::now();
  const BakeCounts c = writeBakedMesh(*solved.scene, *solved.solution, outputPath, bake);
  stats.addStage("bake", since(t0));
  stats.add("bake.meshes", c.meshes);
  stats.add("bake.vertices", c.vertices);
  stats.add("bake.triangles", c.triangles);
  stats.add("bake.clamped_vertices", c.clampedVertices);
  if (c.clampedVertices > 0)
    warn("warning: " + std::to_string(c.clampedVertices) + " vertex colours of '" + outputPath +
             "' exceeded 1 and were clamped (8-bit PLY colours); lower --exposure to keep them",
         observer, stats);
  return stats;
}

}  // namespace radray
