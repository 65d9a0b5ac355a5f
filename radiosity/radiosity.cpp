// solveRadiosity and the pieces the solvers share: sources per element side, threads,
// progress, statistics.
#include "radiosity/radiosity.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>

#include "radiosity/element_mesh.h"
#include "radiosity/form_factor.h"
#include "radiosity/solver_common.h"
#include "radiosity/specular_images.h"
#include "raytrace/direct.h"
#include "raytrace/lights.h"
#include "raytrace/sampler.h"

namespace radray {
namespace detail {

namespace {
/// Area lamps sampled into the source terms: flat ones without an emission map, of at
/// most this many outline edges (Lambert's formula over the outline at every sample
/// point). Other emitters shoot through the links as before.
constexpr size_t kMaxSampledOutlineEdges = 1024;
/// At most this many lamps are sampled (areaLampsIrradiance holds their shares on the
/// stack); any further ones shoot through the links.
constexpr size_t kMaxSampledLamps = 64;
}  // namespace

SourceEvaluator::SourceEvaluator(const PreparedScene& scene, const ElementMesh& mesh,
                                 const RadiosityOptions& options, bool sampleAreaLamps)
    : mScene(scene), mMesh(mesh), mOptions(options) {
  mSampledShape.assign(scene.shapes.size(), 0);
  if (sampleAreaLamps) {
    for (const AreaLight& l : scene.areaLights) {
      const PreparedShape& s = scene.shapes[l.shape];
      if (s.emissionMap >= 0 || s.indices.empty()) continue;
      SampledLamp lamp;
      lamp.radiance = s.emission;
      lamp.twoSided = s.emitTwoSided;
      double area = 0.0;
      std::map<std::array<float, 6>, int> edges;  // directed edge (bits of its ends) -> net count
      for (const UVec3& t : s.indices) {
        LampTri lt;
        for (int k = 0; k < 3; ++k) lt.p[k] = DVec3(s.positions[t[k]]);
        const DVec3 c = glm::cross(lt.p[1] - lt.p[0], lt.p[2] - lt.p[0]);
        const double len = glm::length(c);
        if (!(len > 0.0) || !std::isfinite(len)) continue;  // degenerate: emits nothing
        lt.n = Vec3(c / len);
        lamp.tris.push_back(lt);
        area += 0.5 * len;
        lamp.cdf.push_back(area);
        for (int k = 0; k < 3; ++k) {
          const Vec3 a = s.positions[t[k]], b = s.positions[t[(k + 1) % 3]];
          const std::array<float, 6> fwd{a.x, a.y, a.z, b.x, b.y, b.z}, rev{b.x, b.y, b.z, a.x, a.y, a.z};
          auto it = edges.find(rev);
          if (it != edges.end() && it->second > 0) {
            if (--it->second == 0) edges.erase(it);
          } else {
            ++edges[fwd];
          }
        }
      }
      if (lamp.tris.empty()) continue;
      for (double& c : lamp.cdf) c /= area;
      // Flat and wound alike: every normal within 1e-5 of the first, every corner on its plane.
      lamp.normal = lamp.tris.front().n;
      lamp.offset = glm::dot(DVec3(lamp.normal), lamp.tris.front().p[0]);
      const double size = std::sqrt(area);
      lamp.size = size;
      lamp.planar = true;
      for (const LampTri& t : lamp.tris) {
        if (glm::dot(t.n, lamp.normal) < 1.0f - 1e-5f) lamp.planar = false;
        for (int k = 0; k < 3; ++k)
          if (std::abs(glm::dot(DVec3(lamp.normal), t.p[k]) - lamp.offset) > 1e-6 * size) lamp.planar = false;
      }
      if (lamp.planar)
        for (const auto& [e, count] : edges)
          for (int c = 0; c < count; ++c)
            lamp.outline.emplace_back(DVec3(e[0], e[1], e[2]), DVec3(e[3], e[4], e[5]));
      // Flat lamps only: an emissive enclosure or a glowing sphere, where the one shadow
      // ray per sample point to a point uniform by area would weigh its near and far
      // parts alike (the closed furnaces with a ball inside: 1.8 % off), keeps its links.
      if (!lamp.planar || lamp.outline.size() > kMaxSampledOutlineEdges) continue;
      if (mLamps.size() >= kMaxSampledLamps) continue;  // the rest keep their links
      mSampledShape[l.shape] = 1;
      mLamps.push_back(std::move(lamp));
    }
  }
  for (const PreparedShape& s : scene.shapes) {
    if (s.indices.empty()) continue;
    mHasMirrors |= scene.materials[static_cast<size_t>(s.material)].hasMirror();
    mHasGlossy |= scene.materials[static_cast<size_t>(s.material)].hasSpecular();
  }
  if (mHasMirrors && options.mirrorBounces > 0) {
    auto images = std::make_shared<SpecularImages>(scene, options.mirrorBounces);
    if (!images->empty()) mImages = std::move(images);
  }
}

SideSource SourceEvaluator::material(int32_t node, int side) const {
  SideSource out;
  const ElementNode& n = mMesh.node(node);
  const PreparedShape& shape = mScene.shapes[n.shape];
  const Material& m = mScene.materials[static_cast<size_t>(shape.material)];
  if (m.hasDiffuse() && (side == 0 || m.twoSided))
    out.rho = mScene.meanAlbedo(n.shape, n.prim, n.bary);  // kd map: mean
  if (shape.emissive() && (side == 0 || shape.emitTwoSided)) {
    const Rgb e = kPi * mScene.meanEmission(n.shape, n.prim, n.bary);  // B = pi L; map: mean
    (mSampledShape[n.shape] ? out.emitSampled : out.emit) = e;
  }
  return out;
}

Rgb SourceEvaluator::areaLampsIrradiance(const SurfacePoint& sp, const Vec3& n, Vec2 u, Vec2 v,
                                         uint64_t& rays) const {
  // E = sum pi L_e F(x -> lamp), F by Lambert's contour formula (pointPolygonFormFactor:
  // clipped to the half space above x's plane, exact, any winding). A flat lamp wholly
  // above the plane takes the formula over its outline (the triangles' shared edges
  // cancel), any other per triangle whose emitting side faces x.
  double share[kMaxSampledLamps];
  Rgb lampE[kMaxSampledLamps];
  const DVec3 x(sp.p), nx(n);
  double total = 0.0;
  const size_t count = mLamps.size();  // at most kMaxSampledLamps
  for (size_t i = 0; i < count; ++i) {
    const SampledLamp& lamp = mLamps[i];
    share[i] = 0.0;
    lampE[i] = Rgb(0.0f);
    double f = 0.0;
    bool whole = lamp.planar;
    if (lamp.planar) {
      const double side = glm::dot(DVec3(lamp.normal), x) - lamp.offset, tol = 1e-6 * lamp.size;
      if (!(side > tol) && !(lamp.twoSided && side < -tol)) continue;
      for (const LampTri& t : lamp.tris)
        for (int k = 0; k < 3 && whole; ++k) whole = glm::dot(nx, t.p[k] - x) > tol;
      if (whole) {
        double sum = 0.0;
        for (const auto& [pa, pb] : lamp.outline) {
          const DVec3 a = pa - x, b = pb - x, c = glm::cross(a, b);
          const double cl = glm::length(c);
          if (!(cl > 0.0)) continue;
          sum += std::atan2(cl, glm::dot(a, b)) * glm::dot(nx, c) / cl;
        }
        f = std::abs(sum) / (2.0 * kPi);
      }
    }
    if (!whole) {
      for (const LampTri& t : lamp.tris) {
        // A triangle in x's own plane (x's own face, or a coplanar neighbour) subtends
        // nothing, but Lambert's formula on it is 0 / 0 and rounding made it up to 1:
        // it must lie off that plane and turn its emitting side to x by more than
        // rounding, relative to its size.
        const double size = glm::length(t.p[1] - t.p[0]) + glm::length(t.p[2] - t.p[0]);
        const double side = glm::dot(DVec3(t.n), x - t.p[0]), tol = 1e-6 * size;
        if (!(side > tol) && !(lamp.twoSided && side < -tol)) continue;
        double top = 0.0;
        for (int k = 0; k < 3; ++k) top = std::max(top, glm::dot(nx, t.p[k] - x));
        if (!(top > tol)) continue;
        f += pointPolygonFormFactor(x, nx, t.p, 3);
      }
    }
    if (!(f > 0.0)) continue;
    lampE[i] = static_cast<float>(kPi * f) * lamp.radiance;
    share[i] = f * double(maxComponent(lamp.radiance));
    total += share[i];
  }
  if (!(total > 0.0)) return Rgb(0.0f);
  // Visibility: one shadow ray, to a lamp picked by its share of the light, at a point
  // uniform by area over it (so spread as the lamp is, however it is cut). A point that
  // x cannot see the emitting side of (below x's plane, or on a triangle turned away)
  // is drawn again, up to seven times, then the point counts as shadowed.
  for (int attempt = 0; attempt < 8; ++attempt) {
    double target = double(u.x) * total, acc = 0.0;
    size_t i = 0;
    while (i + 1 < count && (share[i] <= 0.0 || acc + share[i] <= target)) acc += share[i++];
    while (share[i] <= 0.0 && i > 0) --i;  // rounding at the top end
    const SampledLamp& lamp = mLamps[i];
    const double w = glm::clamp((target - acc) / share[i], 0.0, 1.0);  // u.x reused within the lamp
    const size_t k = std::min<size_t>(
        std::lower_bound(lamp.cdf.begin(), lamp.cdf.end(), w) - lamp.cdf.begin(), lamp.tris.size() - 1);
    const LampTri& t = lamp.tris[k];
    const double su = std::sqrt(double(v.x));
    const DVec3 y = (1.0 - su) * t.p[0] + su * (1.0 - double(v.y)) * t.p[1] + su * double(v.y) * t.p[2];
    const double facing = glm::dot(DVec3(t.n), x - y);
    if (glm::dot(nx, y - x) > 0.0 && (facing > 0.0 || (lamp.twoSided && facing < 0.0))) {
      ++rays;
      // The picked lamp's light over its probability share / total: for lamps of one
      // colour exactly the unoccluded total, times what the ray lets through.
      return shadowTransmittance(mScene, spawnRayTo(sp, Vec3(y), t.n)) * lampE[i] *
             static_cast<float>(total / share[i]);
    }
    // Another draw (u's and v's digits scrambled: cheap and deterministic).
    u = Vec2(std::fmod(u.x * 7.0f + 0.37f, 1.0f), std::fmod(u.y * 5.0f + 0.61f, 1.0f));
    v = Vec2(std::fmod(v.x * 3.0f + 0.29f, 1.0f), std::fmod(v.y * 11.0f + 0.53f, 1.0f));
  }
  return Rgb(0.0f);
}

float SourceEvaluator::lampIrradianceBounds(const ElementNode& n, const Vec3& nside) const {
  // Bounding sphere of the element; per lamp, upper and lower bounds of I h / d^3 over
  // it (shadows ignored: the samples see those).
  const Vec3 c = n.centroid();
  float r = 0.0f;
  for (int k = 0; k < 3; ++k) r = std::max(r, glm::length(n.p[k] - c));
  float total = 0.0f;
  for (const PointLight& lamp : mScene.lights) {
    if (lamp.type == LightType::Directional) continue;  // uniform but for shadows
    const float intensity = maxComponent(lamp.intensity);
    const Vec3 toC = c - lamp.position;
    const float d = glm::length(toC);
    // On a planar element the lamp's height h above the plane is the same everywhere,
    // so E = I cos / d^2 = I h / d^3 exactly (unshadowed), bounded by d in [d - r, d + r].
    const float h = glm::dot(nside, lamp.position - c);
    if (h <= 0.0f) continue;  // behind the element's plane
    const float dlo = std::max(d - r, h), dhi = d + r;
    float lo = intensity * h / (dhi * dhi * dhi);
    const float hi = intensity * h / (dlo * dlo * dlo);
    if (lamp.type == LightType::Spot) {
      const float alpha =
          std::acos(glm::clamp(glm::dot(toC / std::max(d, 1e-30f), lamp.direction), -1.0f, 1.0f));
      const float delta = d > r ? std::asin(r / d) : kPi;
      const float cutoff = std::acos(glm::clamp(lamp.cosCutoff, -1.0f, 1.0f));
      const float falloff = std::acos(glm::clamp(lamp.cosFalloff, -1.0f, 1.0f));
      if (alpha - delta >= cutoff) continue;   // outside the cone
      if (alpha + delta > falloff) lo = 0.0f;  // crosses the fall-off or the cut-off
    }
    total += hi - lo;
  }
  return total;
}

SideSource SourceEvaluator::evaluate(int32_t node, int side, uint64_t& rays) const {
  SideSource out = material(node, side);
  if (maxComponent(out.rho) <= 0.0f) return out;  // nothing to reflect: lamps do not matter here
  const ElementNode& n = mMesh.node(node);
  const Vec3 nside = side ? -n.n : n.n;
  const Environment& env = mScene.environment;
  const bool haveLamps = !mScene.lights.empty(), haveEnv = env.emits(), haveImages = mImages != nullptr;
  const bool haveArea = !mLamps.empty();
  const bool haveSun = haveEnv && env.hasSun();
  const bool gather =
      mOptions.gatherFrom != nullptr && mOptions.mirrorBounces > 0 && (mHasMirrors || mHasGlossy);
  const bool glossyLamps =
      mHasGlossy && mOptions.mirrorBounces > 0 && (haveLamps || !mScene.areaLights.empty());
  if (!haveLamps && !haveArea && !haveEnv && !haveImages && !gather && !glossyLamps) return out;
  Pcg32 rng(hashCombine(mOptions.seed ^ 0x1a3b5c7d, static_cast<uint64_t>(node) * 2 + side));
  // Lamps, the map's sun, and lamps and emitters seen in mirrors: stratified jittered
  // points over the element (sqrt warp), shadow-tested. The sun is drawn from its own
  // table at each point, as a directional lamp is lit, so that its spread over the
  // element refines the sunlit patches' edges (refineLampNode) as a lamp's shadow is.
  if (haveLamps || haveImages || haveSun || haveArea) {
    const int g =
        std::max(1, static_cast<int>(std::ceil(std::sqrt(double(std::max(1, mOptions.lampSamples))) - 1e-9)));
    Rgb sum(0.0f), sumSpecular(0.0f), sumSun(0.0f), sumArea(0.0f);
    float lo = std::numeric_limits<float>::infinity(), hi = 0.0f;
    const float rhoMax = maxComponent(out.rho);
    const Rgb sunE = haveSun ? env.sunIrradiance(nside) : Rgb(0.0f);  // unshadowed, the same at every point
    for (int gy = 0; gy < g; ++gy)
      for (int gx = 0; gx < g; ++gx) {
        const Vec2 u = rng.next2D();
        const double u1 = (gx + u.x) / g, u2 = (gy + u.y) / g, su = std::sqrt(u1);
        const SurfacePoint sp = nodeSurfacePoint(mScene, n, glm::dvec3(1.0 - su, u2 * su, su * (1.0 - u2)));
        Rgb h = haveLamps ? pointLampsIrradiance(mScene, sp, nside, rays) : Rgb(0.0f);
        sum += h;
        if (haveArea) {
          // Its own draws (the sun's and the images' sequences stay as they were); the
          // lamp point's stratum crosses the receiver point's, as the sun's does.
          Pcg32 arng(hashCombine(mOptions.seed ^ 0x5a3e1f27,
                                 (static_cast<uint64_t>(node) * 2 + side) * 64 + gy * g + gx));
          const Vec2 r = arng.next2D();
          const Rgb ha =
              areaLampsIrradiance(sp, nside, Vec2((gy + r.x) / g, (gx + r.y) / g), arng.next2D(), rays);
          sumArea += ha;
          h += ha;
        }
        if (haveSun) {
          Vec3 wi;
          float pdf = 0.0f;
          // The sun's unshadowed irradiance (its moment: no sampling noise) times the
          // transmittance toward one direction drawn from it, stratified over its table
          // too (stratum (gy, gx) at point (gx, gy)). sunRadiance cos / pdf at one draw
          // per point scattered over 0 to 4 times the mean (the table is flat per texel,
          // the radiance bilinear), which spread the points as a shadow edge does and
          // refined every sunlit element to the floor.
          const Vec2 r = rng.next2D();
          const Vec2 us((gy + r.x) / g, (gx + r.y) / g);
          if (maxComponent(sunE) > 0.0f && env.sampleSun(us, wi, pdf) && glm::dot(nside, wi) > 0.0f) {
            ++rays;
            const Rgb hs = shadowTransmittance(mScene, spawnRay(sp, wi)) * sunE;
            sumSun += hs;
            h += hs;
          }
        }
        if (haveImages) {
          const Rgb hs = mImages->irradiance(sp, nside, rng, mOptions.mirrorRaysPerImage, rays);
          sumSpecular += hs;
          h += hs;
        }
        lo = std::min(lo, rhoMax * maxComponent(h));
        hi = std::max(hi, rhoMax * maxComponent(h));
      }
    out.lampH = sum / static_cast<float>(g * g);
    out.sunH = sumSun / static_cast<float>(g * g);
    out.specularH = sumSpecular / static_cast<float>(g * g);
    out.areaH = sumArea / static_cast<float>(g * g);
    out.lampSpread = hi - lo;
    out.lampBound = rhoMax * lampIrradianceBounds(n, nside);
  }
  if ((haveEnv || gather || glossyLamps) && mOptions.ambientRays > 0)
    ambient(node, side, rng, gather ? mOptions.gatherFrom : nullptr, true, out, rays);
  return out;
}

// The light at infinity (uniform ambient, gradient or map), and through mirrors the
// previous pass's diffuse light: E = integral L(w) cos dw over cosine-weighted rays
// (pi * mean L), where a ray that hits a perfect mirror follows its reflection (up to
// mirrorBounces, times k_r) and, after at least one reflection, reads (B - B_emitted) / pi
// of the previous solution where it lands (emitters there are in specularH). Maps are
// also importance-sampled and combined with the straight cosine rays by the balance
// heuristic (Veach 1997, eq. 9.10). A ray landing on a glossy lobe (Blinn-Phong or
// microfacet) takes what that lobe reflects toward the element: the lamps' and
// emitters' highlights (estimateDirect's specular part, L S_g x), and along one
// lobe-sampled ray the light at infinity and the previous solution (D S_g x).
void SourceEvaluator::ambient(int32_t node, int side, Pcg32& rng, const RadiositySolution* from,
                              bool straightEnvRays, SideSource& out, uint64_t& rays) const {
  out.ambientTraced = true;
  out.seesSpecular = false;
  const ElementNode& n = mMesh.node(node);
  const Vec3 nside = side ? -n.n : n.n;
  const Environment& env = mScene.environment;
  const bool haveEnv = env.emits(), gather = from != nullptr;
  const bool glossyLamps =
      mHasGlossy && mOptions.mirrorBounces > 0 && (!mScene.lights.empty() || !mScene.areaLights.empty());
  const int g = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(mOptions.ambientRays)) - 1e-9)));
  const int count = g * g;
  const bool mis = straightEnvRays && haveEnv && env.canSample();
  const bool sun =
      env.hasSun();  // then straight rays see the sky without it: evaluate() lit the element with it
  Vec3 t, b;
  makeBasis(nside, t, b);
  auto pointOn = [&](Vec2 v) {
    const double su = std::sqrt(double(v.x));
    return nodeSurfacePoint(mScene, n, glm::dvec3(1.0 - su, v.y * su, su * (1.0 - v.y)));
  };
  Rgb envSum(0.0f), gatherSum(0.0f);  // of L cos / pdf
  // The sky straight from the element, weight w: its sun is in sunH (evaluate()).
  auto straight = [&](const Rgb& w, const Vec3& d) {
    envSum += w * (sun ? env.skyRadiance(d) : env.radiance(d));
  };
  PixelSampler lampSampler(mOptions.seed ^ 0x9e3779b9, static_cast<uint64_t>(node) * 2 + side,
                           static_cast<uint32_t>(count));
  RayCounters lampRays;
  for (int gy = 0; gy < g; ++gy)
    for (int gx = 0; gx < g; ++gx) {
      lampSampler.startSample(static_cast<uint32_t>(gy * g + gx));
      const Vec2 u = rng.next2D(), v = rng.next2D();
      const SurfacePoint sp = pointOn(v);
      // Cosine-weighted direction (Malley): a stratified disk point lifted to the hemisphere.
      const float r = std::sqrt((gx + u.x) / g), phi = 2.0f * kPi * (gy + u.y) / g;
      const float x = r * std::cos(phi), y = r * std::sin(phi), z = std::sqrt(std::max(0.0f, 1.0f - r * r));
      Vec3 dir = glm::normalize(x * t + y * b + z * nside);
      const float cosX = std::max(glm::dot(dir, nside), 1e-8f);
      Ray ray = spawnRay(sp, dir);
      Rgb through(kPi);  // 1 / pdf * cos = pi for cosine-weighted rays
      for (int bounce = 0;; ++bounce) {
        Hit hit;
        ++rays;
        Rgb panes(1.0f);  // window panes pass the sky and what lies beyond them
        const bool found = intersectThroughPanes(mScene, ray, hit, panes);
        through *= panes;
        if (!found) {
          if (!haveEnv) break;
          Rgb w = through;
          if (mis && bounce == 0) w *= (cosX * kInvPi) / (cosX * kInvPi + env.pdf(dir));  // balance heuristic
          if (bounce == 0)
            straight(w, dir);
          else
            envSum += w * env.radiance(dir);
          break;
        }
        const SurfacePoint hp = mScene.surfacePoint(hit);
        const bool front = glm::dot(hp.ng, dir) < 0.0f;
        if (gather && bounce > 0) {
          const Rgb bl = from->radiosity(hp, front, Shading::Gouraud);
          const Rgb be = from->emitted(hp, front, Shading::Gouraud);
          gatherSum += through * glm::max(bl - be, Rgb(0.0f)) * kInvPi;
        }
        const Material& m = mScene.materials[static_cast<size_t>(mScene.shapes[hit.shape].material)];
        if (!front && !m.twoSided) break;
        if (mOptions.mirrorBounces > 0 && (m.hasSpecular() || m.hasMirror())) out.seesSpecular = true;
        if (m.hasSpecular() && mOptions.mirrorBounces > 0) {
          const Vec3 gn = front ? hp.ns : -hp.ns, gg = front ? hp.ng : -hp.ng, wo = -dir;
          if (glossyLamps) {
            Material lobe = m;  // the glossy lobe alone: the diffuse part is in the linear system
            lobe.kd = Rgb(0.0f);
            const DirectLight dl = estimateDirect(mScene, hp, gn, gg, wo, lobe, lampSampler, lampRays);
            gatherSum += through * dl.specular;
          }
          LobeSample ls;
          if ((haveEnv || gather) && m.sampleSpecular(gn, wo, lampSampler.next2D(), ls) &&
              glm::dot(ls.wi, gg) > 0.0f) {
            Hit gh;
            ++rays;
            if (!mScene.accel->intersect(spawnRay(hp, ls.wi), gh)) {
              if (haveEnv) envSum += through * ls.weight * env.radiance(ls.wi);
            } else if (gather) {
              const SurfacePoint gp = mScene.surfacePoint(gh);
              const bool gfront = glm::dot(gp.ng, ls.wi) < 0.0f;
              const Rgb bl = from->radiosity(gp, gfront, Shading::Gouraud);
              const Rgb be = from->emitted(gp, gfront, Shading::Gouraud);
              gatherSum += through * ls.weight * glm::max(bl - be, Rgb(0.0f)) * kInvPi;
            }
          }
        }
        if (!m.hasMirror() || bounce >= mOptions.mirrorBounces) break;
        const Vec3 ns = front ? hp.ns : -hp.ns, ng = front ? hp.ng : -hp.ng;
        const Vec3 rdir = glm::reflect(dir, ns);
        if (glm::dot(rdir, ng) <= 0.0f) break;
        through *= m.mirrorReflectance(-glm::dot(ns, dir));
        if (m.reflectionMap) {  // a reflection-mapped mirror shows its map, as in the ray pass
          envSum += through * m.reflectionMap->radiance(rdir);
          break;
        }
        dir = rdir;
        ray = spawnRay(hp, dir);
      }
      if (mis) {
        // One environment-sampled straight ray per stratum.
        Vec3 wi;
        float pdf = 0.0f;
        const Vec2 e = rng.next2D();
        if (env.sample(e, wi, pdf) && pdf > 0.0f) {
          const float c = glm::dot(wi, nside);
          if (c > 0.0f) {
            const SurfacePoint sp2 = pointOn(rng.next2D());
            ++rays;
            straight(shadowTransmittance(mScene, spawnRay(sp2, wi)) * (c / (c * kInvPi + pdf)), wi);
          }
        }
      }
    }
  out.ambientH = envSum / static_cast<float>(count);
  out.reflectedH = gatherSum / static_cast<float>(count);
  rays += lampRays.shadow + lampRays.reflection;
}

void SourceEvaluator::regather(int32_t node, int side, const RadiositySolution& from, SideSource& out,
                               uint64_t& rays) const {
  if (maxComponent(out.rho) <= 0.0f || mOptions.mirrorBounces <= 0 || !(mHasMirrors || mHasGlossy) ||
      mOptions.ambientRays <= 0)
    return;
  // Its own stream, the same in every re-gather: the passes iterate one fixed operator.
  Pcg32 rng(hashCombine(mOptions.seed ^ 0x5f3759df, static_cast<uint64_t>(node) * 2 + side));
  SideSource fresh = out;
  ambient(node, side, rng, &from, false, fresh, rays);
  out.reflectedH = fresh.reflectedH;
  out.seesSpecular = fresh.seesSpecular;
  out.ambientTraced = true;
}

void parallelFor(size_t n, int threads, const std::function<void(size_t)>& body, StageProgress* progress) {
  auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
      Accel::prepareThread();
      for (size_t i = r.begin(); i != r.end(); ++i) {
        body(i);
        if (progress) progress->advance();
      }
    });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(run);
  } else {
    run();
  }
}

void reportProgress(Observer* observer, const std::string& stage, double fraction) {
  if (observer && !observer->progress(stage, std::clamp(fraction, 0.0, 1.0))) throw Cancelled();
}

void warn(Observer* observer, RunStats& stats, RadiositySolution* sol, const std::string& message) {
  if (observer) observer->diagnostic(Severity::Warning, message);
  stats.warnings.push_back(message);
  if (sol) sol->addDiagnostic({SourceLoc{}, message});
}

void recordResiduals(RunStats& stats, const std::vector<double>& residuals) {
  stats.add("radiosity.iterations", residuals.size());
  stats.series.emplace_back("radiosity.residual", residuals);
}

}  // namespace detail

namespace {

/// One solve with `options` (its mesh built here).
std::unique_ptr<RadiositySolution> solveOnce(const PreparedScene& scene, const RadiosityOptions& options,
                                             Observer* observer, RunStats& stats,
                                             std::unique_ptr<RadiosityState>* keep = nullptr) {
  const ElementMesh::BudgetArea spread = ElementMesh::budgetArea(scene);
  const double area = spread.area;
  if (spread.outliers > 0) {
    auto num = [](double v) {
      char b[32];
      std::snprintf(b, sizeof b, "%.4g", v);
      return std::string(b);
    };
    char box[160];
    std::snprintf(box, sizeof box, "(%.3g, %.3g, %.3g) to (%.3g, %.3g, %.3g)", spread.lo.x, spread.lo.y,
                  spread.lo.z, spread.hi.x, spread.hi.y, spread.hi.z);
    stats.decisions.emplace_back("radiosity resolution",
                                 "element budget spread over " + num(spread.area) + " m^2 of the " +
                                     num(spread.meshed) + " m^2 meshed: " + std::to_string(spread.outliers) +
                                     " faces over 100 times the typical large face reach beyond the rest of "
                                     "the scene, and count only inside " +
                                     box);
  }
  const int budget = std::max(1, options.elementBudget);
  ElementMeshOptions mo;
  mo.maxAspect = options.maxAspect;
  mo.shadowConstraints = options.shadowConstraints;
  RadiosityOptions o = options;
  if (options.method == RadiosityMethod::Hierarchical) {
    if (!(o.minElementArea > 0.0)) o.minElementArea = area / (4.0 * budget);
    mo.patchLength = std::sqrt(o.minElementArea);  // 1.5 times it: about the finest element's longest edge
  } else {
    mo.maxElementArea = options.maxElementArea > 0.0 ? options.maxElementArea : area / budget;
    mo.patchLength = std::sqrt(mo.maxElementArea) / 2.0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  detail::reportProgress(observer, "radiosity mesh", 0.0);
  ElementMesh mesh(scene, mo);
  detail::reportProgress(observer, "radiosity mesh", 1.0);
  stats.addStage("radiosity.mesh",
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  stats.add("radiosity.patches", mesh.patches().size());
  for (const Diagnostic& d : mesh.diagnostics()) {
    if (observer) observer->diagnostic(Severity::Warning, d.loc.str() + ": " + d.message);
    stats.warnings.push_back(d.message);
  }
  if (options.method == RadiosityMethod::Hierarchical)
    return detail::solveHierarchical(scene, std::move(mesh), o, observer, stats, keep);
  return options.method == RadiosityMethod::Dense
             ? detail::solveDense(scene, std::move(mesh), options, observer, stats)
             : detail::solveProgressive(scene, std::move(mesh), options, observer, stats);
}

/// Forwards the pre-passes' progress under their own stage names ("mirror pre-pass:
/// radiosity links"), and cancellation, but not their warnings (the run's solve repeats them).
class PrePassObserver : public Observer {
 public:
  explicit PrePassObserver(Observer* outer) : mOuter(outer) {}
  bool progress(const std::string& stage, double fraction) override {
    return !mOuter || mOuter->progress("mirror pre-pass: " + stage, fraction);
  }
  void diagnostic(Severity, const std::string&) override {}

 private:
  Observer* mOuter;
};

/// Directional albedo of a material's mirror and glossy lobes (largest channel), averaged
/// over cosine-weighted incidence: what they reflect of diffuse light arriving from all
/// around. Stratified, deterministic: 8 incidence angles by 64 lobe samples.
double specularAlbedo(const Material& m) {
  if (!m.hasMirror() && !m.hasSpecular()) return 0.0;
  const Vec3 n(0.0f, 0.0f, 1.0f);
  double sum = 0.0;
  constexpr int kAngles = 8, kGrid = 8;
  for (int a = 0; a < kAngles; ++a) {
    // cos(theta_o) stratified in cos^2 (cosine-weighted incidence).
    const float c = std::sqrt((a + 0.5f) / kAngles), sn = std::sqrt(std::max(0.0f, 1.0f - c * c));
    const Vec3 wo(sn, 0.0f, c);
    Rgb albedo = m.hasMirror() ? m.mirrorReflectance(c) : Rgb(0.0f);
    if (m.hasSpecular()) {
      Rgb glossy(0.0f);
      for (int i = 0; i < kGrid; ++i)
        for (int j = 0; j < kGrid; ++j) {
          LobeSample ls;
          if (m.sampleSpecular(n, wo, Vec2((i + 0.5f) / kGrid, (j + 0.5f) / kGrid), ls) && ls.wi.z > 0.0f)
            glossy += ls.weight;
        }
      albedo += glossy / float(kGrid * kGrid);
    }
    sum += maxComponent(albedo);
  }
  return sum / kAngles;
}

/// The share of the light the scene's surfaces reflect that mirrors and glossy lobes
/// reflect: sum of area * specular albedo over sum of area * (kd + specular albedo),
/// with the areas the element budget counts (ElementMesh::budgetArea: a ground plane
/// far larger than the rest only near it). Weighed by the whole area, the classroom's
/// 48,800 m^2 ground made its chairs' and frames' lobes 0.11 % of the light, and the
/// solve left out their interreflection (the room 13 % dark).
double specularShare(const PreparedScene& scene) {
  std::vector<double> albedo(scene.materials.size(), -1.0);
  const ElementMesh::BudgetArea region = ElementMesh::budgetArea(scene);
  double specular = 0.0, all = 0.0;
  for (const PreparedShape& s : scene.shapes) {
    const size_t mi = static_cast<size_t>(s.material);
    if (albedo[mi] < 0.0) albedo[mi] = specularAlbedo(scene.materials[mi]);
    if (albedo[mi] <= 0.0 && !(maxComponent(scene.materials[mi].kd) > 0.0f)) continue;
    double area = s.area;
    if (region.outliers > 0) {
      area = 0.0;
      for (const UVec3& t : s.indices) {
        const Vec3 p[3] = {s.positions[t.x], s.positions[t.y], s.positions[t.z]};
        area += region.counted(p, 0.5 * double(glm::length(glm::cross(p[1] - p[0], p[2] - p[0]))));
      }
    }
    specular += area * albedo[mi];
    all += area * (albedo[mi] + maxComponent(scene.materials[mi].kd));
  }
  return all > 0.0 ? specular / all : 0.0;
}

}  // namespace

std::unique_ptr<RadiositySolution> solveRadiosity(const PreparedScene& scene, const RadiosityOptions& options,
                                                  Observer* observer, RunStats& stats,
                                                  std::unique_ptr<RadiosityState>* keep) {
  if (keep) keep->reset();
  const auto t0 = std::chrono::steady_clock::now();
  // Diffuse light through mirrors (D S+ D) is gathered from a previous solution: with
  // mirrors, mirrorPasses coarser solves (a quarter of the elements) come first, each
  // gathering from the one before, and the last solve gathers from them. Light from
  // lamps and emitters through mirrors (L S+ D) is exact in every pass (virtual images).
  bool mirrors = false, diffuse = false;
  for (const PreparedShape& s : scene.shapes) {
    if (s.indices.empty()) continue;
    const Material& m = scene.materials[static_cast<size_t>(s.material)];
    mirrors |= m.hasMirror() || m.hasSpecular();
    diffuse |= m.hasDiffuse();
  }
  std::unique_ptr<RadiositySolution> previous;
  RadiosityOptions o = options;
  o.gatherFrom = nullptr;
  const bool hierarchical = options.method == RadiosityMethod::Hierarchical;
  const bool specularTransfer = mirrors && diffuse && o.mirrorBounces > 0;
  if (specularTransfer) {
    const SpecularImages probe(scene, options.mirrorBounces);
    if (probe.truncated())
      detail::warn(
          observer, stats, nullptr,
          "extended form factors: more than 4096 mirror facets or chains; the lamps seen in the rest are "
          "left out of the solve");
    if (probe.curvedShapes() > 0)
      detail::warn(observer, stats, nullptr,
                   std::to_string(probe.curvedShapes()) +
                       " curved mirror shape(s) (vertex normals off the faces'): the lamps seen in them are "
                       "left out of the solve "
                       "(their reflection of the sky and of diffuse surfaces is gathered)");
  }
  // The pre-passes serve only the diffuse light that mirrors and glossy lobes pass on
  // (D S+ D): where those reflect a small share of the scene's light, that term is
  // below the solve's accuracy and they are skipped, saying so.
  int passes = o.mirrorPasses >= 0 ? o.mirrorPasses : hierarchical ? 64 : 1;
  if (specularTransfer && passes > 0) {
    const double share = specularShare(scene);
    stats.add("radiosity.specular_share_ppm", static_cast<uint64_t>(share * 1e6 + 0.5));
    char pct[32];
    std::snprintf(pct, sizeof pct, "%.2g %%", 100.0 * share);
    if (share < options.minSpecularShare) {
      passes = 0;
      stats.decisions.emplace_back(
          "mirror pre-pass",
          std::string("skipped: mirrors and glossy lobes reflect ") + pct +
              " of the light the surfaces reflect (area times albedo), under the " +
              std::to_string(int(100.0 * options.minSpecularShare + 0.5)) +
              " % below which the diffuse light they pass on (D S+ D) is left out of the solve; their "
              "reflections of lamps, emitters and the sky are kept, and the ray pass traces them per pixel");
    } else {
      stats.decisions.emplace_back(
          "mirror pre-pass",
          std::string("modelled: mirrors and glossy lobes reflect ") + pct + " of the light: " +
              (hierarchical
                   ? "up to " + std::to_string(passes) +
                         " mirror pass(es) gather the solve's own diffuse light through them (D S+ D) and "
                         "solve again, until a pass changes the light by less than 10 times the tolerance"
                   : std::to_string(passes) +
                         " coarser solve(s) first, whose diffuse light the final solve gathers through them "
                         "(D S+ D)"));
    }
  }
  // The hierarchical solver runs its mirror passes itself, at its own resolution and
  // from its own result (solve_hierarchical.cpp); the others solve coarser first.
  if (hierarchical) o.mirrorPasses = specularTransfer ? passes : 0;
  if (!hierarchical && specularTransfer && passes > 0) {
    PrePassObserver prePass(observer);
    const auto t0 = std::chrono::steady_clock::now();
    for (int pass = 0; pass < passes; ++pass) {
      RadiosityOptions pre = o;
      pre.elementBudget = std::max(1, options.elementBudget / 4);
      pre.maxElementArea = options.maxElementArea * 4.0;
      pre.minElementArea = options.minElementArea * 4.0;
      pre.gatherFrom = previous.get();
      RunStats preStats;
      auto next = solveOnce(scene, pre, &prePass, preStats);
      for (const auto& [name, value] : preStats.counters)
        if (name.rfind("rays.", 0) == 0) stats.add("rays.radiosity_mirror_passes", value);
      previous = std::move(next);
    }
    stats.add("radiosity.mirror_passes", static_cast<uint64_t>(passes));
    stats.addStage("radiosity.mirror_pre_passes",
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    o.gatherFrom = previous.get();
  }
  std::unique_ptr<RadiositySolution> sol =
      solveOnce(scene, o, observer, stats, hierarchical ? keep : nullptr);
  detail::recordResiduals(stats, sol->residuals());
  stats.add("radiosity.mirror_bounces", static_cast<uint64_t>(std::max(0, options.mirrorBounces)));
  stats.add("radiosity.shadow_constraints", options.shadowConstraints ? 1u : 0u);
  stats.add("radiosity.elements", sol->elementCount());
  stats.add("radiosity.vertices", sol->vertexCount());
  stats.add("radiosity.links", sol->linkCount());
  stats.addStage("radiosity", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return sol;
}

std::unique_ptr<RadiositySolution> resolveRadiosity(const PreparedScene& scene, RadiosityState& state,
                                                    Observer* observer, RunStats& stats) {
  const auto t0 = std::chrono::steady_clock::now();
  std::unique_ptr<RadiositySolution> sol = detail::resolveHierarchical(scene, state, observer, stats);
  stats.add("radiosity.resolves", 1);
  detail::recordResiduals(stats, sol->residuals());
  stats.add("radiosity.elements", sol->elementCount());
  stats.add("radiosity.vertices", sol->vertexCount());
  stats.add("radiosity.links", sol->linkCount());
  stats.addStage("radiosity", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return sol;
}

}  // namespace radray
