#include "raytrace/prepared_scene.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace radray {

namespace {

// pbrt's gamma(n) = n u / (1 - n u), the bound on n rounded float operations.
constexpr float gammaBound(int n) {
  constexpr float u = std::numeric_limits<float>::epsilon() * 0.5f;
  return (n * u) / (1.0f - n * u);
}

/// Marks the edges of each triangle that are edges of the input polygons: an edge two
/// triangles of the shape share while lying in one plane is a polygon's diagonal.
void markPolygonEdges(PreparedShape& s) {
  s.polygonEdges.assign(s.indices.size(), 0x7);
  std::unordered_map<uint64_t, std::pair<uint32_t, int>> open;  // edge key -> (triangle, edge)
  open.reserve(s.indices.size() * 3);
  for (uint32_t t = 0; t < s.indices.size(); ++t) {
    const UVec3 tri = s.indices[t];
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tri[k], b = tri[(k + 1) % 3];
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      const auto it = open.find(key);
      if (it == open.end()) {
        open.emplace(key, std::make_pair(t, k));
        continue;
      }
      const auto [u, ku] = it->second;
      if (glm::dot(s.faceNormals[t], s.faceNormals[u]) > 1.0f - 1e-5f) {
        s.polygonEdges[t] &= static_cast<uint8_t>(~(1u << k));
        s.polygonEdges[u] &= static_cast<uint8_t>(~(1u << ku));
      }
      open.erase(it);
    }
  }
}

/// Applies the shading model: flat drops the vertex normals; Gouraud and Phong need them,
/// so a mesh without any gets area-weighted averages of its faces' normals (vertices
/// the mesh does not share, such as a box's corners, keep their crease).
void resolveShading(PreparedShape& s, ShadingModel model) {
  if (model == ShadingModel::Default) model = s.normals.empty() ? ShadingModel::Flat : ShadingModel::Phong;
  s.shading = model;
  if (model == ShadingModel::Flat) {
    s.normals.clear();
    return;
  }
  if (!s.normals.empty()) return;
  std::vector<DVec3> acc(s.positions.size(), DVec3(0.0));
  for (size_t t = 0; t < s.indices.size(); ++t) {
    const UVec3 tri = s.indices[t];
    const DVec3 p0(s.positions[tri.x]), p1(s.positions[tri.y]), p2(s.positions[tri.z]);
    const DVec3 c = glm::cross(p1 - p0, p2 - p0);  // length = twice the area: area weights
    for (int k = 0; k < 3; ++k) acc[tri[k]] += c;
  }
  s.normals.resize(s.positions.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double l = glm::length(acc[i]);
    s.normals[i] = l > 0.0 ? Vec3(acc[i] / l) : Vec3(0.0f);
  }
}

}  // namespace

float PreparedScene::polygonEdgeDistance(const SurfacePoint& sp) const {
  const PreparedShape& s = shapes[sp.shape];
  const UVec3 tri = s.indices[sp.prim];
  float best = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (!(s.polygonEdges[sp.prim] & (1u << k))) continue;
    const Vec3& a = s.positions[tri[k]];
    const Vec3 e = s.positions[tri[(k + 1) % 3]] - a;
    const float len = glm::length(e);
    if (len > 0.0f) best = std::min(best, glm::length(glm::cross(sp.p - a, e)) / len);
  }
  return best;
}

uint64_t PreparedScene::triangleCount() const {
  uint64_t n = 0;
  for (const auto& s : shapes) n += s.indices.size();
  return n;
}

SurfacePoint PreparedScene::surfacePoint(const Hit& hit) const {
  const PreparedShape& s = shapes[hit.shape];
  const UVec3 tri = s.indices[hit.prim];
  const Vec3& p0 = s.positions[tri.x];
  const Vec3& p1 = s.positions[tri.y];
  const Vec3& p2 = s.positions[tri.z];
  const float b1 = hit.b1, b2 = hit.b2, b0 = 1.0f - b1 - b2;
  SurfacePoint sp;
  sp.shape = hit.shape;
  sp.prim = hit.prim;
  sp.material = s.material;
  sp.b1 = hit.b1;
  sp.b2 = hit.b2;
  sp.p = b0 * p0 + b1 * p1 + b2 * p2;
  sp.pError = Vec3(s.faceErrors[hit.prim]);
  sp.ng = s.faceNormals[hit.prim];
  if (!s.normals.empty()) {
    Vec3 n = b0 * s.normals[tri.x] + b1 * s.normals[tri.y] + b2 * s.normals[tri.z];
    const float nl = glm::length(n);
    sp.ns = nl > 0.0f ? n / nl : sp.ng;
    // Keep the shading normal on the geometric normal's side.
    if (glm::dot(sp.ns, sp.ng) < 0.0f) sp.ns = -sp.ns;
  } else {
    sp.ns = sp.ng;
  }
  if (!s.uvs.empty()) sp.uv = b0 * s.uvs[tri.x] + b1 * s.uvs[tri.y] + b2 * s.uvs[tri.z];
  else sp.uv = Vec2(b1, b2);
  return sp;
}

void PreparedScene::sampleAreaLight(const AreaLight& light, Vec2 u, Vec3& p, Vec3& n,
                                    float& pdfArea) const {
  const PreparedShape& s = shapes[light.shape];
  // Pick a triangle by area with u.x, then reuse u.x's position inside its bin so the
  // stratification of u covers the whole lamp.
  auto it = std::upper_bound(light.cdf.begin(), light.cdf.end(), u.x);
  size_t i = std::min<size_t>(static_cast<size_t>(it - light.cdf.begin()), light.cdf.size() - 1);
  const float lo = i == 0 ? 0.0f : light.cdf[i - 1];
  const float hi = light.cdf[i];
  const float ux = hi > lo ? glm::clamp((u.x - lo) / (hi - lo), 0.0f, 0x1.fffffep-1f) : 0.5f;
  const UVec3 tri = s.indices[i];
  const Vec3& p0 = s.positions[tri.x];
  const Vec3& p1 = s.positions[tri.y];
  const Vec3& p2 = s.positions[tri.z];
  // Uniform on the triangle (Turk 1990: sqrt warp).
  const float su = std::sqrt(ux);
  const float b0 = 1.0f - su, b1 = u.y * su;
  p = b0 * p0 + b1 * p1 + (1.0f - b0 - b1) * p2;
  n = glm::normalize(glm::cross(p1 - p0, p2 - p0));
  pdfArea = static_cast<float>(1.0 / light.area);
}

std::unique_ptr<PreparedScene> prepareScene(const SceneDesc& desc, const PrepareOptions& options) {
  auto scene = std::make_unique<PreparedScene>();
  scene->path = desc.path;
  scene->cameraDesc = desc.camera;
  scene->film = desc.film;
  if (options.width > 0) scene->film.width = options.width;
  if (options.height > 0) scene->film.height = options.height;
  scene->render = desc.render;
  scene->environment = Environment(desc.environment, desc.render.ambient);

  for (const auto& m : desc.materials) scene->materials.push_back(Material::fromDesc(m));
  // Shapes that name no material get a grey Lambertian (albedo 0.5).
  const int defaultMaterial = static_cast<int>(scene->materials.size());
  {
    Material grey;
    grey.kd = Rgb(0.5f);
    scene->materials.push_back(grey);
  }

  Vec3 bmin(std::numeric_limits<float>::infinity()), bmax(-std::numeric_limits<float>::infinity());
  for (const auto& sd : desc.shapes) {
    PreparedShape ps;
    ps.id = sd.id;
    ps.loc = sd.loc;
    ps.material = sd.material >= 0 ? sd.material : defaultMaterial;
    ps.emission = sd.emission.value_or(Rgb(0.0f));
    ps.emitTwoSided = sd.emitTwoSided;
    if (!sd.mesh) throw SceneError(sd.loc, "shape '" + sd.id + "' has no geometry");
    const TriMesh& m = *sd.mesh;
    // A negative determinant mirrors the shape: swap the winding to keep fronts in front.
    const bool mirrored = glm::determinant(glm::dmat3(sd.toWorld)) < 0.0;
    const bool swapWinding = mirrored != sd.flipNormals;
    ps.positions.reserve(m.positions.size());
    for (const auto& p : m.positions) {
      const Vec3 w(transformPoint(sd.toWorld, DVec3(p)));
      if (!isFinite(w)) throw SceneError(sd.loc, "shape '" + sd.id + "' has a non-finite vertex");
      ps.positions.push_back(w);
      bmin = glm::min(bmin, w);
      bmax = glm::max(bmax, w);
    }
    size_t zeroNormals = 0, degenerate = 0;
    if (m.hasNormals()) {
      const glm::dmat3 nm = glm::transpose(glm::inverse(glm::dmat3(sd.toWorld)));
      ps.normals.reserve(m.normals.size());
      for (const auto& n : m.normals) {
        DVec3 w = nm * DVec3(n);
        const double l = glm::length(w);
        Vec3 nn = l > 0.0 && std::isfinite(l) ? Vec3(w / l) : Vec3(0.0f);
        if (nn == Vec3(0.0f)) ++zeroNormals;  // surfacePoint falls back to the face normal
        if (sd.flipNormals) nn = -nn;
        ps.normals.push_back(nn);
      }
    }
    ps.uvs = m.uvs;
    ps.indices.reserve(m.indices.size());
    for (const auto& t : m.indices) {
      if (t.x >= ps.positions.size() || t.y >= ps.positions.size() || t.z >= ps.positions.size())
        throw SceneError(sd.loc, "shape '" + sd.id + "' has a vertex index out of range");
      const UVec3 tt = swapWinding ? UVec3(t.x, t.z, t.y) : t;
      const double a = 0.5 * glm::length(glm::cross(DVec3(ps.positions[tt.y]) - DVec3(ps.positions[tt.x]),
                                                     DVec3(ps.positions[tt.z]) - DVec3(ps.positions[tt.x])));
      // Rays and shading compute in float: a triangle whose float area overflows would
      // give inf / NaN everywhere it is hit (e.g. a transform scaling by 1e38).
      if (!std::isfinite(glm::length(glm::cross(ps.positions[tt.y] - ps.positions[tt.x],
                                                ps.positions[tt.z] - ps.positions[tt.x]))))
        throw SceneError(sd.loc, "shape '" + sd.id +
                                     "' is too large for single precision (a triangle's area overflows float)");
      if (!(a > 0.0)) {  // degenerate after placement: nothing to hit or sample
        ++degenerate;
        continue;
      }
      ps.area += a;
      ps.indices.push_back(tt);
      const Vec3 &p0 = ps.positions[tt.x], &p1 = ps.positions[tt.y], &p2 = ps.positions[tt.z];
      ps.faceNormals.push_back(Vec3(glm::normalize(glm::cross(DVec3(p1) - DVec3(p0), DVec3(p2) - DVec3(p0)))));
      // pbrt-v3 eq. 3.11's bound, made isotropic at the triangle's coordinate magnitude:
      // the next intersection test computes with the vertices, so a plane at z = 0 has no
      // exact z either (scale-invariant; nothing depends on the scene's units).
      const Vec3 mag = glm::max(glm::abs(p0), glm::max(glm::abs(p1), glm::abs(p2)));
      ps.faceErrors.push_back(gammaBound(7) * maxComponent(mag));
    }
    const std::string name = "shape '" + sd.id + "'";
    if (degenerate > 0)
      scene->warnings.push_back({sd.loc, name + ": " + std::to_string(degenerate) + " of " +
                                             std::to_string(m.indices.size()) +
                                             " triangles have zero area and were skipped"});
    if (ps.indices.empty())
      scene->warnings.push_back({sd.loc, name + " has no triangles to render; it is ignored"});
    if (zeroNormals > 0)
      scene->warnings.push_back({sd.loc, name + ": " + std::to_string(zeroNormals) +
                                             " zero-length normals; the face normal is used there"});
    markPolygonEdges(ps);
    resolveShading(ps, options.shading != ShadingModel::Default ? options.shading
                       : sd.shading != ShadingModel::Default    ? sd.shading
                                                                : desc.render.shading);
    scene->shapes.push_back(std::move(ps));
  }
  scene->boundsMin = bmin;
  scene->boundsMax = bmax;

  for (uint32_t i = 0; i < scene->shapes.size(); ++i) {
    const PreparedShape& s = scene->shapes[i];
    if (!s.emissive() || s.indices.empty()) continue;
    AreaLight al;
    al.shape = i;
    al.area = s.area;
    double acc = 0.0;
    for (const auto& t : s.indices) {
      acc += 0.5 * glm::length(glm::cross(DVec3(s.positions[t.y]) - DVec3(s.positions[t.x]),
                                          DVec3(s.positions[t.z]) - DVec3(s.positions[t.x])));
      al.cdf.push_back(static_cast<float>(acc / s.area));
    }
    al.cdf.back() = 1.0f;
    scene->areaLights.push_back(std::move(al));
  }

  for (const auto& ld : desc.lights) {
    PointLight l;
    l.loc = ld.loc;
    l.type = ld.type;
    l.position = Vec3(ld.position);
    const double dl = glm::length(ld.direction);
    l.direction = dl > 0.0 ? Vec3(ld.direction / dl) : Vec3(0.0f, -1.0f, 0.0f);
    l.intensity = ld.type == LightType::Directional ? ld.irradiance : ld.intensity;
    l.cosCutoff = static_cast<float>(std::cos(glm::radians(ld.cutoffDeg)));
    l.cosFalloff = static_cast<float>(std::cos(glm::radians(std::min(ld.falloffDeg, ld.cutoffDeg))));
    l.falloffCurve = ld.falloffCurve;
    l.cutoffRad = static_cast<float>(glm::radians(ld.cutoffDeg));
    l.falloffRad = static_cast<float>(glm::radians(std::min(ld.falloffDeg, ld.cutoffDeg)));
    scene->lights.push_back(l);
  }

  std::vector<AccelMesh> meshes;
  meshes.reserve(scene->shapes.size());
  for (const auto& s : scene->shapes) meshes.push_back({&s.positions, &s.indices});
  scene->accel = std::make_unique<Accel>(meshes);
  return scene;
}

}  // namespace radray
