#include "radiosity/specular_images.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "radiosity/form_factor.h"
#include "raytrace/lights.h"

// Extended form factors through planar mirrors (virtual images).

namespace radray {

namespace {

/// A small convex polygon for Sutherland-Hodgman clipping.
struct Poly {
  std::array<DVec3, 40> v;
  int n = 0;
};

/// Keeps the part of `p` with dot(e, v - o) >= 0.
void clipHalfSpace(Poly& p, const DVec3& e, const DVec3& o) {
  if (p.n == 0) return;
  Poly out;
  for (int k = 0; k < p.n && out.n + 2 <= static_cast<int>(out.v.size()); ++k) {
    const DVec3& a = p.v[k];
    const DVec3& b = p.v[(k + 1) % p.n];
    const double ha = glm::dot(e, a - o), hb = glm::dot(e, b - o);
    if (ha >= 0.0) out.v[out.n++] = a;
    if ((ha >= 0.0) != (hb >= 0.0)) out.v[out.n++] = a + (ha / (ha - hb)) * (b - a);
  }
  p = out.n >= 3 ? out : Poly{};
}

/// Reflection in the plane through `o` with unit normal `n`, as an affine map.
glm::dmat3 reflectionMatrix(const DVec3& n) { return glm::dmat3(1.0) - 2.0 * glm::outerProduct(n, n); }

bool someVertexInFront(const DVec3* verts, int count, const DVec3& n, const DVec3& o, double eps) {
  for (int k = 0; k < count; ++k)
    if (glm::dot(n, verts[k] - o) > eps) return true;
  return false;
}

}  // namespace

SpecularImages::SpecularImages(const PreparedScene& scene, int maxBounces, size_t maxChains) : mScene(scene) {
  if (maxBounces <= 0) return;
  // Nothing to image without lamps or emitters (the sky through mirrors is followed by
  // the sources' rays, not imaged): no facets, and no warning that some were cut.
  if (scene.lights.empty() && scene.areaLights.empty()) return;
  mPlaneOf.resize(scene.shapes.size());
  // Facets: each triangle of a mirror shape, per reflective side.
  int planes = 0;
  for (uint32_t s = 0; s < scene.shapes.size(); ++s) {
    const PreparedShape& sh = scene.shapes[s];
    const Material& m = scene.materials[static_cast<size_t>(sh.material)];
    if (!m.hasMirror() || m.reflectionMap || sh.indices.empty())
      continue;  // a reflection map shows its image, not the scene
    // Curved (vertex normals off the face normal): the facets' images are not what the
    // ray pass reflects (it reflects about the shading normal).
    bool curved = false;
    for (uint32_t t = 0; t < sh.indices.size() && !curved && !sh.normals.empty(); ++t) {
      const UVec3 tri = sh.indices[t];
      for (uint32_t v : {tri.x, tri.y, tri.z})
        curved |= std::abs(glm::dot(sh.normals[v], sh.faceNormals[t])) < 0.99996f;  // 0.5 degrees
    }
    if (curved) {
      ++mCurvedShapes;
      continue;
    }
    if (mFacets.size() + sh.indices.size() * (m.twoSided ? 2 : 1) > maxChains) {
      mTruncated = true;  // too many facets to image at every sample point
      continue;
    }
    mPlaneOf[s].assign(sh.indices.size(), -1);
    std::vector<std::pair<DVec3, double>> shapePlanes;  // (normal, offset) seen so far, with their ids
    std::vector<int> shapePlaneIds;
    for (uint32_t t = 0; t < sh.indices.size(); ++t) {
      Facet f;
      f.shape = s;
      f.prim = t;
      const UVec3 tri = sh.indices[t];
      f.p[0] = DVec3(sh.positions[tri.x]), f.p[1] = DVec3(sh.positions[tri.y]),
      f.p[2] = DVec3(sh.positions[tri.z]);
      f.n = DVec3(sh.faceNormals[t]);
      const double scale = std::max({glm::length(f.p[1] - f.p[0]), glm::length(f.p[2] - f.p[0]), 1e-30});
      const double off = glm::dot(f.n, f.p[0]);
      int id = -1;
      for (size_t k = 0; k < shapePlanes.size(); ++k)
        if (glm::dot(shapePlanes[k].first, f.n) > 1.0 - 1e-6 &&
            std::abs(shapePlanes[k].second - off) < 1e-5 * scale)
          id = shapePlaneIds[k];
      if (id < 0) {
        id = planes++;
        shapePlanes.emplace_back(f.n, off);
        shapePlaneIds.push_back(id);
      }
      f.plane = id;
      mPlaneOf[s][t] = id;
      mFacets.push_back(f);
      if (m.twoSided) {
        f.n = -f.n;
        mFacets.push_back(f);
      }
    }
  }
  if (mFacets.empty()) return;
  for (const AreaLight& al : scene.areaLights) {
    const PreparedShape& sh = scene.shapes[al.shape];
    for (uint32_t t = 0; t < sh.indices.size(); ++t) {
      Emitter e;
      e.shape = al.shape;
      e.prim = t;
      const UVec3 tri = sh.indices[t];
      e.p[0] = DVec3(sh.positions[tri.x]), e.p[1] = DVec3(sh.positions[tri.y]),
      e.p[2] = DVec3(sh.positions[tri.z]);
      e.n = DVec3(sh.faceNormals[t]);
      const Vec2 whole[3] = {Vec2(0.0f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f)};
      e.radiance = scene.meanEmission(al.shape, t, whole);  // an emission map: its mean over the triangle
      e.twoSided = sh.emitTwoSided;
      mEmitters.push_back(e);
    }
  }
  // Chains, breadth first: extend each chain of length k by every facet f with
  // f partly in front of the last facet and the last partly in front of f.
  auto eps = [](const Facet& f) {
    return 1e-7 * (glm::length(f.p[1] - f.p[0]) + glm::length(f.p[2] - f.p[0]));
  };
  std::vector<std::vector<int>> level;
  for (int f = 0; f < static_cast<int>(mFacets.size()); ++f) level.push_back({f});
  std::vector<std::vector<int>> all = level;
  for (int depth = 2; depth <= maxBounces && !level.empty(); ++depth) {
    std::vector<std::vector<int>> next;
    for (const std::vector<int>& c : level) {
      const Facet& last = mFacets[static_cast<size_t>(c.back())];
      for (int f = 0; f < static_cast<int>(mFacets.size()); ++f) {
        const Facet& g = mFacets[static_cast<size_t>(f)];
        if (g.plane == last.plane) continue;
        if (!someVertexInFront(g.p, 3, last.n, last.p[0], eps(last)) ||
            !someVertexInFront(last.p, 3, g.n, g.p[0], eps(g)))
          continue;
        if (all.size() + next.size() >= maxChains) {
          mTruncated = true;
          break;
        }
        std::vector<int> e = c;
        e.push_back(f);
        next.push_back(std::move(e));
      }
    }
    all.insert(all.end(), next.begin(), next.end());
    level.swap(next);
  }
  for (const std::vector<int>& ids : all) {
    Chain c;
    c.facets = ids;
    // Images of the facets: f_j under R_1 ... R_{j-1}; the composite maps.
    Affine m;  // R_1 ... R_{j-1} so far
    for (int id : ids) {
      const Facet& f = mFacets[static_cast<size_t>(id)];
      for (int k = 0; k < 3; ++k) c.imageFacets.push_back(m.point(f.p[k]));
      c.imageNormals.push_back(glm::normalize(m.vector(f.n)));
      // m <- m R_f, with R_f(y) = Q (y - o) + o = Q y + (o - Q o).
      const glm::dmat3 q = reflectionMatrix(f.n);
      const DVec3 b = f.p[0] - q * f.p[0];
      m.b = m.a * b + m.b;
      m.a = m.a * q;
    }
    c.toImage = m;
    c.toReal.a = glm::inverse(m.a);
    c.toReal.b = -(c.toReal.a * m.b);
    const Facet& last = mFacets[static_cast<size_t>(ids.back())];
    // Sources in front of the last facet, facing it.
    for (int e = 0; e < static_cast<int>(mEmitters.size()); ++e) {
      const Emitter& em = mEmitters[static_cast<size_t>(e)];
      if (!someVertexInFront(em.p, 3, last.n, last.p[0], eps(last))) continue;
      if (!em.twoSided && !someVertexInFront(last.p, 3, em.n, em.p[0], eps(last))) continue;
      EmitterImage im;
      im.emitter = e;
      for (int k = 0; k < 3; ++k) im.v[k] = m.point(em.p[k]);
      im.n = glm::normalize(m.vector(em.n));
      c.emitters.push_back(im);
    }
    for (int l = 0; l < static_cast<int>(scene.lights.size()); ++l) {
      const PointLight& lamp = scene.lights[static_cast<size_t>(l)];
      if (lamp.type == LightType::Directional) {
        if (!(glm::dot(-DVec3(lamp.direction), last.n) > 0.0)) continue;
      } else if (!(glm::dot(DVec3(lamp.position) - last.p[0], last.n) > 0.0)) {
        continue;
      }
      LampImage im;
      im.lamp = l;
      im.light = lamp;
      im.light.position = Vec3(m.point(DVec3(lamp.position)));
      im.light.direction = Vec3(glm::normalize(m.vector(DVec3(lamp.direction))));
      c.lamps.push_back(im);
    }
    if (!c.emitters.empty() || !c.lamps.empty()) mChains.push_back(std::move(c));
  }
}

bool SpecularImages::tracePath(const Chain& c, const SurfacePoint& x, Vec3 dir, const Vec3& target,
                               const Vec3* targetNormal, bool toInfinity, bool exactFacet, Rgb& kr,
                               uint64_t& rays) const {
  SurfacePoint cur = x;
  kr = Rgb(1.0f);
  for (int id : c.facets) {
    const Facet& f = mFacets[static_cast<size_t>(id)];
    Hit h;
    ++rays;
    if (!mScene.accel->intersect(spawnRay(cur, dir), h)) return false;
    const std::vector<int>& planes = mPlaneOf[h.shape];
    if (planes.empty() || planes[h.prim] != f.plane) return false;  // blocked, or another mirror
    if (exactFacet && h.prim != f.prim) return false;  // the image through the neighbour counts it
    const Vec3 fn = Vec3(f.n);
    const float cosI = -glm::dot(dir, fn);
    if (!(cosI > 0.0f)) return false;  // the facet's other side
    cur = mScene.surfacePoint(h);
    const Material& m = mScene.materials[static_cast<size_t>(mScene.shapes[h.shape].material)];
    kr *= m.mirrorReflectance(cosI);
    dir = glm::normalize(dir + 2.0f * cosI * fn);  // reflect in the facet's plane
  }
  ++rays;
  if (toInfinity) return !mScene.accel->occluded(spawnRay(cur, dir));
  if (!(glm::dot(dir, target - cur.p) > 0.0f)) return false;
  return !mScene.accel->occluded(targetNormal ? spawnRayTo(cur, target, *targetNormal)
                                              : spawnRayTo(cur, target));
}

Rgb SpecularImages::irradiance(const SurfacePoint& sp, const Vec3& n, Pcg32& rng, int raysPerImage,
                               uint64_t& rays) const {
  Rgb total(0.0f);
  if (mChains.empty()) return total;
  const DVec3 x(sp.p), nx(n);
  for (const Chain& c : mChains) {
    // The receiver must be in front of every facet image (it sees their reflective sides).
    const size_t k = c.facets.size();
    bool visible = true;
    for (size_t j = 0; j < k && visible; ++j)
      visible = glm::dot(x - c.imageFacets[3 * j], c.imageNormals[j]) > 0.0;
    if (!visible) continue;
    // Some facet image must be above the receiver's tangent plane.
    if (!someVertexInFront(&c.imageFacets[0], 3, nx, x, 0.0)) continue;

    // Area emitters: clip each image to the frustum of the facet images.
    for (const EmitterImage& im : c.emitters) {
      const Emitter& em = mEmitters[static_cast<size_t>(im.emitter)];
      if (!em.twoSided && !(glm::dot(x - im.v[0], im.n) > 0.0)) continue;  // its back faces x
      Poly p;
      p.n = 3;
      for (int q = 0; q < 3; ++q) p.v[q] = im.v[q];
      clipHalfSpace(p, nx, x);
      for (size_t j = 0; j < k && p.n; ++j) {
        const DVec3* fv = &c.imageFacets[3 * j];
        clipHalfSpace(p, -c.imageNormals[j], fv[0]);  // beyond the mirror's plane
        for (int e = 0; e < 3 && p.n; ++e) {
          const DVec3 a = fv[e] - x, b = fv[(e + 1) % 3] - x, o = fv[(e + 2) % 3] - x;
          DVec3 pl = glm::cross(a, b);
          if (glm::dot(pl, o) < 0.0) pl = -pl;
          clipHalfSpace(p, pl, x);
        }
      }
      if (p.n < 3) continue;
      const double f = pointPolygonFormFactor(x, nx, p.v.data(), p.n);
      if (!(f > 0.0)) continue;
      const Rgb e = kPi * em.radiance * static_cast<float>(f);  // unoccluded, unattenuated
      // The part that arrives: kernel-weighted mean of (path open) * k_r over points
      // drawn uniformly on the clipped image.
      std::array<double, 40> cdf{};
      double area = 0.0;
      for (int t = 1; t + 1 < p.n; ++t) {
        area += 0.5 * glm::length(glm::cross(p.v[t] - p.v[0], p.v[t + 1] - p.v[0]));
        cdf[static_cast<size_t>(t)] = area;
      }
      if (!(area > 0.0)) continue;
      const int nRays = std::max(1, raysPerImage);
      Rgb wSum(0.0f);
      double wAll = 0.0;
      for (int r = 0; r < nRays; ++r) {
        DVec3 y;
        if (raysPerImage <= 0) {
          y = DVec3(0.0);
          for (int q = 0; q < p.n; ++q) y += p.v[q];
          y /= static_cast<double>(p.n);
        } else {
          const double u = (r + rng.next1D()) / nRays * area;
          int t = 1;
          while (t + 2 < p.n && cdf[static_cast<size_t>(t)] < u) ++t;
          const Vec2 w = rng.next2D();
          const double su = std::sqrt(double(w.x));
          y = (1.0 - su) * p.v[0] + su * (1.0 - w.y) * p.v[t] + su * w.y * p.v[t + 1];
        }
        const DVec3 d = y - x;
        const double r2 = glm::dot(d, d);
        if (!(r2 > 0.0)) continue;
        const double cy = em.twoSided ? std::abs(glm::dot(im.n, d)) : -glm::dot(im.n, d);
        const double kern = std::max(0.0, glm::dot(nx, d)) * std::max(0.0, cy) / (r2 * r2);
        if (!(kern > 0.0)) continue;
        wAll += kern;
        const DVec3 yReal = c.toReal.point(y);
        const Vec3 en = Vec3(em.n);
        // The emitter's side that the last reflection point sees (an isometry keeps sides).
        const Vec3 toward = glm::dot(im.n, x - y) >= 0.0 ? en : -en;
        Rgb kr;
        if (raysPerImage <= 0) {
          kr = Rgb(1.0f);
          for (int id : c.facets) {
            const Facet& fc = mFacets[static_cast<size_t>(id)];
            kr *= mScene.materials[static_cast<size_t>(mScene.shapes[fc.shape].material)].kr;
          }
        } else if (!tracePath(c, sp, Vec3(glm::normalize(d)), Vec3(yReal), &toward, false, false, kr, rays)) {
          continue;
        }
        wSum += static_cast<float>(kern) * kr;
      }
      if (wAll > 0.0) total += e * wSum / static_cast<float>(wAll);
    }

    // Point, spot and directional lamps: their images, exactly.
    for (const LampImage& im : c.lamps) {
      LightSample ls;
      if (!sampleLamp(im.light, sp, ls)) continue;
      const float cosX = glm::dot(n, ls.wi);
      if (!(cosX > 0.0f)) continue;
      const PointLight& real = mScene.lights[static_cast<size_t>(im.lamp)];
      Rgb kr;
      const bool infinite = real.type == LightType::Directional;
      if (!tracePath(c, sp, ls.wi, real.position, nullptr, infinite, true, kr, rays)) continue;
      total += ls.irradiance * cosX * kr;
    }
  }
  return total;
}

}  // namespace radray
