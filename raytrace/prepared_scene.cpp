#include "raytrace/prepared_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "raytrace/sampling.h"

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

/// Drops triangles that coincide with another triangle of the scene, facing the same
/// way: the same three corners (in any cyclic order) within a tolerance. Such exact
/// duplicates (a CAD or game export's doubled face, a mesh placed twice) are one
/// surface to a ray, which hits either; to the radiosity solve they were two, each
/// receiving the full light and each reflecting it, which brightened a Cornell box with
/// a doubled floor by 4 % (issue 16). Of a pair, an emitting triangle is kept over a
/// non-emitting one, else the first in scene order. Back-to-back coincident faces (a
/// zero-thickness wall made of two one-sided faces) face opposite ways and both stay.
/// Partly overlapping coplanar faces are not detected. Returns one warning per shape
/// that lost triangles.
std::vector<Diagnostic> dropCoincidentDuplicates(std::vector<PreparedShape>& shapes, const Vec3& bmin,
                                                 const Vec3& bmax) {
  std::vector<Diagnostic> warnings;
  const double diag = glm::length(DVec3(bmax) - DVec3(bmin));
  if (!(diag > 0.0) || !std::isfinite(diag)) return warnings;
  // Corners match within 1e-6 of the scene's size (about 10 float ulps at its scale),
  // and within 1e-3 of the triangle's shortest edge, so small detail never merges.
  const double tolScene = 1e-6 * diag;
  auto corner = [&](uint32_t s, uint32_t t, int k) {
    return DVec3(shapes[s].positions[shapes[s].indices[t][k]]);
  };
  auto cellOf = [&](const DVec3& c) {
    const DVec3 q = glm::floor((c - DVec3(bmin)) / (4.0 * tolScene));
    return std::array<int64_t, 3>{int64_t(q.x), int64_t(q.y), int64_t(q.z)};
  };
  auto keyOf = [](const std::array<int64_t, 3>& c) {
    uint64_t h = 0xcbf29ce484222325ull;
    for (int64_t v : c) h = (h ^ static_cast<uint64_t>(v)) * 0x100000001b3ull;
    return h;
  };
  std::unordered_map<uint64_t, std::vector<std::pair<uint32_t, uint32_t>>> cells;
  std::vector<std::vector<uint8_t>> drop(shapes.size());
  std::vector<std::pair<size_t, uint32_t>> lostTo(shapes.size(), {0, 0});  // count, the shape kept
  for (uint32_t s = 0; s < shapes.size(); ++s) {
    drop[s].assign(shapes[s].indices.size(), 0);
    for (uint32_t t = 0; t < shapes[s].indices.size(); ++t) {
      const DVec3 p[3] = {corner(s, t, 0), corner(s, t, 1), corner(s, t, 2)};
      const double shortest =
          std::min({glm::length(p[1] - p[0]), glm::length(p[2] - p[1]), glm::length(p[0] - p[2])});
      const double tol = std::min(tolScene, 1e-3 * shortest);
      const DVec3 c = (p[0] + p[1] + p[2]) / 3.0;
      const auto home = cellOf(c);
      bool found = false;
      for (int dx = -1; dx <= 1 && !found; ++dx)
        for (int dy = -1; dy <= 1 && !found; ++dy)
          for (int dz = -1; dz <= 1 && !found; ++dz) {
            const auto it = cells.find(keyOf({home[0] + dx, home[1] + dy, home[2] + dz}));
            if (it == cells.end()) continue;
            for (auto& [os, ot] : it->second) {
              if (drop[os][ot]) continue;
              if (glm::dot(shapes[s].faceNormals[t], shapes[os].faceNormals[ot]) < 0.999f) continue;
              bool all = true;
              for (int k = 0; k < 3 && all; ++k) {
                bool any = false;
                for (int j = 0; j < 3 && !any; ++j) any = glm::length(p[k] - corner(os, ot, j)) <= tol;
                all = any;
              }
              if (!all) continue;
              found = true;
              // Keep the emitting one; else the first.
              const bool keepNew = shapes[s].emissive() && !shapes[os].emissive();
              const uint32_t ds = keepNew ? os : s, dt = keepNew ? ot : t;
              drop[ds][dt] = 1;
              ++lostTo[ds].first;
              lostTo[ds].second = keepNew ? s : os;
              if (keepNew) os = s, ot = t;  // the kept triangle stands in the cell now
              break;
            }
          }
      if (!found) cells[keyOf(home)].push_back({s, t});
    }
  }
  for (uint32_t s = 0; s < shapes.size(); ++s) {
    if (lostTo[s].first == 0) continue;
    PreparedShape& ps = shapes[s];
    const size_t before = ps.indices.size();
    size_t w = 0;
    double area = 0.0;
    for (size_t t = 0; t < before; ++t) {
      if (drop[s][t]) continue;
      ps.indices[w] = ps.indices[t];
      ps.faceNormals[w] = ps.faceNormals[t];
      ps.faceErrors[w] = ps.faceErrors[t];
      const UVec3 tri = ps.indices[w];
      area += 0.5 * glm::length(glm::cross(DVec3(ps.positions[tri.y]) - DVec3(ps.positions[tri.x]),
                                           DVec3(ps.positions[tri.z]) - DVec3(ps.positions[tri.x])));
      ++w;
    }
    ps.indices.resize(w);
    ps.faceNormals.resize(w);
    ps.faceErrors.resize(w);
    ps.area = area;
    markPolygonEdges(ps);
    warnings.push_back({ps.loc, "shape '" + ps.id + "': " + std::to_string(lostTo[s].first) + " of " +
                                    std::to_string(before) + " triangles coincide with shape '" +
                                    shapes[lostTo[s].second].id +
                                    "'s (same corners, same facing) and were dropped: a coincident duplicate "
                                    "would add its light twice"});
  }
  return warnings;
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
  if (!s.uvs.empty())
    sp.uv = b0 * s.uvs[tri.x] + b1 * s.uvs[tri.y] + b2 * s.uvs[tri.z];
  else
    sp.uv = Vec2(b1, b2);
  return sp;
}

Rgb PreparedScene::emissionAt(uint32_t shape, uint32_t prim, float b1, float b2) const {
  const PreparedShape& s = shapes[shape];
  if (s.emissionMap < 0) return s.emission;
  const UVec3 tri = s.indices[prim];
  const Vec2 uv = (1.0f - b1 - b2) * s.uvs[tri.x] + b1 * s.uvs[tri.y] + b2 * s.uvs[tri.z];
  return glm::max(textures->lookup(s.emissionMap, uv, Vec2(0.0f), Vec2(0.0f)).value, Rgb(0.0f));
}

void PreparedScene::sampleAreaLight(const AreaLight& light, Vec2 u, Vec3& p, Vec3& n, float& pdfArea,
                                    Rgb* radiance) const {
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
  if (radiance) *radiance = emissionAt(light.shape, static_cast<uint32_t>(i), b1, 1.0f - b0 - b1);
}

bool PreparedScene::triangleTangents(const PreparedShape& s, uint32_t prim, Vec3& dpdu, Vec3& dpdv) const {
  const UVec3 tri = s.indices[prim];
  if (!s.uvs.empty()) {
    // pbrt-v3 eq. 3.8: solve [dp02 dp12] = [dpdu dpdv] [duv02 duv12] for dpdu, dpdv.
    const Vec2 duv02 = s.uvs[tri.x] - s.uvs[tri.z], duv12 = s.uvs[tri.y] - s.uvs[tri.z];
    const Vec3 dp02 = s.positions[tri.x] - s.positions[tri.z], dp12 = s.positions[tri.y] - s.positions[tri.z];
    const float det = duv02.x * duv12.y - duv02.y * duv12.x;
    if (std::abs(det) > 1e-12f) {
      const float inv = 1.0f / det;
      dpdu = (duv12.y * dp02 - duv02.y * dp12) * inv;
      dpdv = (duv02.x * dp12 - duv12.x * dp02) * inv;
      if (isFinite(dpdu) && isFinite(dpdv) && glm::length(glm::cross(dpdu, dpdv)) > 0.0f) return true;
    }
  }
  const Vec3 n = s.faceNormals[prim];
  const Vec3 a = std::abs(n.x) > 0.9f ? Vec3(0.0f, 1.0f, 0.0f) : Vec3(1.0f, 0.0f, 0.0f);
  dpdu = glm::normalize(glm::cross(a, n));
  dpdv = glm::cross(n, dpdu);
  return false;
}

namespace {

/// The uv change for a world-space offset `dp` in the tangent plane: least squares of
/// dp = du dpdu + dv dpdv (the normal equations of the 2 x 2 Gram matrix).
Vec2 worldToUv(const Vec3& dp, const Vec3& dpdu, const Vec3& dpdv) {
  const float a = glm::dot(dpdu, dpdu), b = glm::dot(dpdu, dpdv), c = glm::dot(dpdv, dpdv);
  const float det = a * c - b * b;
  if (!(std::abs(det) > 0.0f)) return Vec2(0.0f);
  const float pu = glm::dot(dpdu, dp), pv = glm::dot(dpdv, dp);
  return Vec2(c * pu - b * pv, a * pv - b * pu) / det;
}

}  // namespace

Material PreparedScene::materialAt(SurfacePoint& sp, const Vec3& rayDir,
                                   const PixelFootprint& footprint) const {
  const Material& base = materials[static_cast<size_t>(sp.material)];
  if (!base.hasMaps()) return base;
  Material m = base;
  const PreparedShape& s = shapes[sp.shape];
  Vec3 dpdu, dpdv;
  triangleTangents(s, sp.prim, dpdu, dpdv);

  // The footprint: a pixel's width w at this distance, as an ellipse on the surface with
  // axes w / |cos| along the incoming direction's projection and w across it.
  const float w = footprint.width(sp.p);
  const Vec3 n = sp.ng;
  const float dl = glm::length(rayDir);
  const Vec3 d = dl > 0.0f ? rayDir / dl : -n;
  const float cosT = std::max(std::abs(glm::dot(d, n)), 0.05f);  // at most 20x stretched
  Vec3 t1 = d - n * glm::dot(d, n);
  const float t1l = glm::length(t1);
  t1 = t1l > 1e-6f ? t1 / t1l : glm::normalize(dpdu - n * glm::dot(dpdu, n));  // head-on: any tangent
  const Vec3 t2 = glm::cross(n, t1);
  const Vec2 duvdx = worldToUv(t1 * (w / cosT), dpdu, dpdv);
  const Vec2 duvdy = worldToUv(t2 * w, dpdu, dpdv);

  const TextureStore& tex = *textures;
  // Albedos stay in [0, 1] whatever a float image holds (an element's rho > 1 would not converge).
  if (m.kdMap >= 0) m.kd = glm::clamp(tex.lookup(m.kdMap, sp.uv, duvdx, duvdy).value, 0.0f, 1.0f);
  if (m.ksMap >= 0) m.ks = glm::clamp(tex.lookup(m.ksMap, sp.uv, duvdx, duvdy).value, 0.0f, 1.0f);
  if (m.nsMap >= 0) m.ns = std::max(0.0f, tex.lookup(m.nsMap, sp.uv, duvdx, duvdy).value.x);
  if (m.roughnessMap >= 0)
    m.alpha = glm::clamp(tex.lookup(m.roughnessMap, sp.uv, duvdx, duvdy).value.x, 1e-3f, 1.0f);
  if (m.bumpMap >= 0 && m.bumpScale != 0.0f) {
    // Bump mapping (Blinn 1978; pbrt-v3 eq. 9.1 without the dn/du terms): P' = P + s h n.
    const TextureSample h = tex.lookup(m.bumpMap, sp.uv, duvdx, duvdy, /*wantDerivative=*/true);
    const float scale = m.bumpScale;
    const Vec3 n0 = sp.ns;
    const Vec3 du = dpdu + (scale * h.dFirst.x) * n0;
    const Vec3 dv = dpdv + (scale * h.dFirst.y) * n0;
    Vec3 nb = glm::cross(du, dv);
    const float nl = glm::length(nb);
    if (nl > 0.0f && std::isfinite(nl)) {
      nb /= nl;
      if (glm::dot(glm::cross(dpdu, dpdv), n0) < 0.0f) nb = -nb;  // uvs mirrored on this face
      if (glm::dot(nb, sp.ng) > 0.0f) sp.ns = nb;                 // never past the geometric surface
    }
  }
  return m;
}

namespace {

/// Map `map` averaged over the part of triangle `prim` of `s` with barycentric corners
/// `bary`: 16 equal-area strata, the element cut into 4 x 4 congruent triangles (two
/// 4-way midpoint splits), one lookup at each one's centroid, filtered over about its size.
Rgb meanOfMap(const TextureStore& textures, int map, const PreparedShape& s, uint32_t prim,
              const Vec2 bary[3]) {
  const UVec3 tri = s.indices[prim];
  const auto uvAt = [&](Vec2 b) {
    return (1.0f - b.x - b.y) * s.uvs[tri.x] + b.x * s.uvs[tri.y] + b.y * s.uvs[tri.z];
  };
  const Vec2 uv0 = uvAt(bary[0]), uv1 = uvAt(bary[1]), uv2 = uvAt(bary[2]);
  constexpr int kGrid = 4;
  const Vec2 e1 = (uv1 - uv0) / float(2 * kGrid), e2 = (uv2 - uv0) / float(2 * kGrid);
  Rgb sum(0.0f);
  const auto at = [&](float b1, float b2) {
    sum += textures.lookup(map, (1.0f - b1 - b2) * uv0 + b1 * uv1 + b2 * uv2, e1, e2).value;
  };
  for (int i = 0; i < kGrid; ++i) {
    for (int j = 0; i + j < kGrid; ++j) {
      at((i + 1.0f / 3.0f) / kGrid, (j + 1.0f / 3.0f) / kGrid);                         // upright
      if (i + j + 1 < kGrid) at((i + 2.0f / 3.0f) / kGrid, (j + 2.0f / 3.0f) / kGrid);  // inverted
    }
  }
  return sum / float(kGrid * kGrid);
}

}  // namespace

Rgb PreparedScene::meanAlbedo(uint32_t shape, uint32_t prim, const Vec2 bary[3]) const {
  const PreparedShape& s = shapes[shape];
  const Material& m = materials[static_cast<size_t>(s.material)];
  if (m.kdMap < 0 || s.uvs.empty()) return m.kd;
  return glm::clamp(meanOfMap(*textures, m.kdMap, s, prim, bary), 0.0f, 1.0f);
}

Rgb PreparedScene::meanEmission(uint32_t shape, uint32_t prim, const Vec2 bary[3]) const {
  const PreparedShape& s = shapes[shape];
  if (s.emissionMap < 0 || s.uvs.empty()) return s.emission;
  return glm::max(meanOfMap(*textures, s.emissionMap, s, prim, bary), Rgb(0.0f));
}

namespace {

/// Where the prepared scene's (0, 0, 0) lies in the scene's world (PreparedScene::origin):
/// the centre of the shapes' bounds when it lies more than 16 of their sizes from the
/// world's origin, else the origin. Floats keep 24 bits, and a room 1e4 units away had
/// its corners 1 mm apart (issue 16: the window room moved by 1e4 changed by relMSE
/// 3.7e-3); a scene near the origin keeps its coordinates bit for bit.
DVec3 chooseOrigin(const SceneDesc& desc) {
  DVec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const auto& sd : desc.shapes) {
    if (!sd.mesh) continue;
    for (const auto& p : sd.mesh->positions) {
      const DVec3 w = transformPoint(sd.toWorld, DVec3(p));
      if (!std::isfinite(w.x) || !std::isfinite(w.y) || !std::isfinite(w.z)) continue;
      lo = glm::min(lo, w);
      hi = glm::max(hi, w);
    }
  }
  if (!(lo.x <= hi.x)) return DVec3(0.0);
  const DVec3 centre = 0.5 * (lo + hi);
  return glm::length(centre) > 16.0 * glm::length(hi - lo) ? centre : DVec3(0.0);
}

}  // namespace

std::unique_ptr<PreparedScene> prepareScene(const SceneDesc& desc, const PrepareOptions& options) {
  auto scene = std::make_unique<PreparedScene>();
  scene->path = desc.path;
  scene->origin = chooseOrigin(desc);
  scene->cameraDesc = desc.camera;
  scene->cameraDesc.toWorld = scene->toLocal(desc.camera.toWorld);
  scene->film = desc.film;
  if (options.width > 0) scene->film.width = options.width;
  if (options.height > 0) scene->film.height = options.height;
  scene->render = desc.render;
  scene->environment = Environment(desc.environment, desc.render.ambient);

  scene->cameraFootprint = Camera(desc.camera, scene->film.width, scene->film.height).footprint();
  auto textures = std::make_shared<TextureStore>();
  for (const auto& m : desc.materials) {
    Material mat = Material::fromDesc(m);
    const std::string who = "material '" + m.name + "'";
    // A map's mean stands for it wherever a constant is read (analysis, lobe choice).
    if (m.kdMap.present()) {
      mat.kdMap = textures->add(m.kdMap, TextureUse::Color, who);
      mat.kd = glm::clamp(textures->mean(mat.kdMap), 0.0f, 1.0f);
    }
    if (m.ksMap.present()) {
      mat.ksMap = textures->add(m.ksMap, TextureUse::Color, who);
      mat.ks = glm::clamp(textures->mean(mat.ksMap), 0.0f, 1.0f);
    }
    if (m.nsMap.present()) {
      mat.nsMap = textures->add(m.nsMap, TextureUse::Data, who);
      mat.ns = textures->mean(mat.nsMap).x;
    }
    if (m.roughnessMap.present()) {
      mat.roughnessMap = textures->add(m.roughnessMap, TextureUse::Data, who);
      mat.alpha = glm::clamp(textures->mean(mat.roughnessMap).x, 1e-3f, 1.0f);
    }
    if (m.bumpMap.present()) mat.bumpMap = textures->add(m.bumpMap, TextureUse::Data, who);
    scene->materials.push_back(std::move(mat));
  }
  scene->textures = textures;
  for (const Material& m : scene->materials) scene->thinPanes |= m.glass == GlassType::Thin;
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
    if (sd.emission && sd.emissionMap.present()) {
      if (sd.mesh->uvs.empty())
        throw SceneError(sd.loc,
                         "shape '" + sd.id +
                             "' has no texture coordinates (uv), but an emission map; give the mesh uvs "
                             "or remove the map",
                         sd.id);
      ps.emissionMap = textures->add(sd.emissionMap, TextureUse::Color, "shape '" + sd.id + "' emission");
      // The map's mean stands for it wherever a constant is read (lamp power, analysis).
      ps.emission = glm::max(textures->mean(ps.emissionMap), Rgb(0.0f));
      if (!(maxComponent(ps.emission) > 0.0f)) ps.emissionMap = -1;  // an all-black map emits nothing
    }
    const TriMesh& m = *sd.mesh;
    // A negative determinant mirrors the shape: swap the winding to keep fronts in front.
    const bool mirrored = glm::determinant(glm::dmat3(sd.toWorld)) < 0.0;
    const bool swapWinding = mirrored != sd.flipNormals;
    ps.positions.reserve(m.positions.size());
    for (const auto& p : m.positions) {
      const Vec3 w(transformPoint(sd.toWorld, DVec3(p)) - scene->origin);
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
    if (ps.uvs.empty() && sd.material >= 0 && desc.materials[static_cast<size_t>(sd.material)].hasMaps()) {
      const MaterialDesc& md = desc.materials[static_cast<size_t>(sd.material)];
      const char* map = md.kdMap.present()          ? "kd"
                        : md.ksMap.present()        ? "ks"
                        : md.nsMap.present()        ? "ns"
                        : md.roughnessMap.present() ? "roughness"
                                                    : "bump";
      throw SceneError(sd.loc,
                       "shape '" + sd.id + "' has no texture coordinates (uv), but its material '" + md.name +
                           "' has a " + map + " map; give the mesh uvs or remove the map",
                       sd.id);
    }
    ps.indices.reserve(m.indices.size());
    for (const auto& t : m.indices) {
      if (t.x >= ps.positions.size() || t.y >= ps.positions.size() || t.z >= ps.positions.size())
        throw SceneError(sd.loc, "shape '" + sd.id + "' has a vertex index out of range");
      const UVec3 tt = swapWinding ? UVec3(t.x, t.z, t.y) : t;
      const double a = 0.5 * glm::length(glm::cross(DVec3(ps.positions[tt.y]) - DVec3(ps.positions[tt.x]),
                                                    DVec3(ps.positions[tt.z]) - DVec3(ps.positions[tt.x])));
      // Rays and shading compute in float: a triangle whose float area overflows would
      // give inf / NaN everywhere it is hit (e.g. a transform scaling by 1e38).
      if (!std::isfinite(glm::length(
              glm::cross(ps.positions[tt.y] - ps.positions[tt.x], ps.positions[tt.z] - ps.positions[tt.x]))))
        throw SceneError(
            sd.loc,
            "shape '" + sd.id + "' is too large for single precision (a triangle's area overflows float)");
      if (!(a > 0.0)) {  // degenerate after placement: nothing to hit or sample
        ++degenerate;
        continue;
      }
      ps.area += a;
      ps.indices.push_back(tt);
      const Vec3 &p0 = ps.positions[tt.x], &p1 = ps.positions[tt.y], &p2 = ps.positions[tt.z];
      ps.faceNormals.push_back(
          Vec3(glm::normalize(glm::cross(DVec3(p1) - DVec3(p0), DVec3(p2) - DVec3(p0)))));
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
  for (Diagnostic& w : dropCoincidentDuplicates(scene->shapes, bmin, bmax))
    scene->warnings.push_back(std::move(w));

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
    Vec3 lo(std::numeric_limits<float>::infinity()), hi(-std::numeric_limits<float>::infinity());
    for (const Vec3& p : s.positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
    al.center = 0.5f * (lo + hi);
    for (const Vec3& p : s.positions) al.radius = std::max(al.radius, glm::length(p - al.center));
    if (s.indices.size() <= kMaxSphericalLampTriangles) {
      // Flat: every triangle's normal the first's, every corner on its plane.
      const UVec3 t0 = s.indices[0];
      const DVec3 n0 = glm::cross(DVec3(s.positions[t0.y]) - DVec3(s.positions[t0.x]),
                                  DVec3(s.positions[t0.z]) - DVec3(s.positions[t0.x]));
      bool flat = glm::length(n0) > 0.0;
      const DVec3 n = flat ? glm::normalize(n0) : DVec3(0.0);
      const double off = glm::dot(n, DVec3(s.positions[t0.x]));
      for (const auto& t : s.indices) {
        const DVec3 nt = glm::cross(DVec3(s.positions[t.y]) - DVec3(s.positions[t.x]),
                                    DVec3(s.positions[t.z]) - DVec3(s.positions[t.x]));
        flat = flat && glm::length(nt) > 0.0 && glm::dot(glm::normalize(nt), n) > 1.0 - 1e-6;
        for (int k = 0; k < 3; ++k)
          flat = flat && std::abs(glm::dot(n, DVec3(s.positions[t[k]])) - off) <= 1e-6 * (1.0 + al.radius);
      }
      if (flat) al.planar = true, al.normal = Vec3(n), al.offset = static_cast<float>(off);
    }
    scene->areaLights.push_back(std::move(al));
  }

  for (const auto& ld : desc.lights) {
    PointLight l;
    l.loc = ld.loc;
    l.type = ld.type;
    l.position = Vec3(ld.position - scene->origin);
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
