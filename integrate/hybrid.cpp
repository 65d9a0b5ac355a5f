#include "integrate/hybrid.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "core/progress.h"
#include "raytrace/direct.h"
#include "raytrace/lights.h"
#include "raytrace/sampling.h"
#include "raytrace/shading_frame.h"

namespace radray {

HybridIntegrator::HybridIntegrator(const PreparedScene& scene, const RadiositySolution* solution,
                                   const HybridOptions& options)
    : mScene(scene),
      mSolution(solution),
      mOptions(options),
      mMaxDepth(options.maxDepth >= 0 ? options.maxDepth : std::max(0, scene.render.mirrorDepth)) {
  // Pixels leave soft lamps to a gather only where there is one to hold them: --gather,
  // or a vertex gather (the vertex gather's own integrator, made without one, counts
  // their emission along its rays and never shades a pixel).
  if (solution && (options.gather > 0 || options.vertexGather)) mSoftAtPixels = options.softLamps;
  mSunAtPixels = solution && scene.environment.hasSun();
  if (solution) {
    auto images = std::make_unique<SpecularImages>(scene, std::min(mMaxDepth, 2));
    if (!images->empty()) mImages = std::move(images);
    // The closed-form lamp visibility clips lamps by blocker triangles, and a thin pane
    // would be one: with panes every lamp is sampled (shadow rays cross panes).
    if (options.closedFormLamps && !scene.thinPanes) {
      mVisibility = options.lampVisibility;
      if (!mVisibility) mVisibility = std::make_shared<LampVisibility>(scene, *solution);
      if (mVisibility->empty()) mVisibility.reset();
    }
  }
}

DirectLight HybridIntegrator::directLight(const SurfacePoint& sp, const SolutionPoint& at, const Vec3& n,
                                          const Vec3& ng, const Vec3& wo, const Material& mat, bool front,
                                          PixelSampler& sampler, RayCounters& counters, bool withSoft) const {
  KnownLamps known;
  const LampSet soft = withSoft ? LampSet() : mSoftAtPixels;
  known.areaDone = soft;
  Rgb closed(0.0f);
  // Diffuse-only Lambert (n_d = 1): a glossy lobe keeps every lamp's samples (its MIS
  // shares them), and n_d != 1 has no closed form.
  if (mVisibility && mat.hasDiffuse() && !mat.hasSpecular() && mat.nd == 1.0f) {
    const int32_t leaf = at.leaf;
    if (leaf != kNoNode) {
      const size_t na = std::min(mScene.areaLights.size(), LampVisibility::kMaxLamps);
      for (size_t i = 0; i < na; ++i) {
        if (soft.contains(i)) continue;
        const LampView v = mVisibility->areaLampView(leaf, i, front);
        if (v == LampView::Sampled) continue;
        if (v == LampView::Exact) {
          Rgb e(0.0f);
          if (!mVisibility->exactIrradiance(i, leaf, front, sp.p, n, ng, e)) continue;  // sampled after all
          closed += e;
        }
        known.areaDone.insert(i);  // exact, or nothing of it on this side
      }
      const size_t np = std::min(mScene.lights.size(), LampVisibility::kMaxLamps);
      for (size_t j = 0; j < np; ++j) {
        const LampView v = mVisibility->pointLampView(leaf, j, front);
        if (v == LampView::Exact) known.pointVisible.insert(j);
        if (v == LampView::Dark) known.pointHidden.insert(j);
      }
    }
  }
  DirectLight dl = estimateDirect(mScene, sp, n, ng, wo, mat, sampler, counters, mOptions.lampSamples, known);
  dl.diffuse += mat.kd * kInvPi * closed;
  if (!soft.empty() && mat.hasSpecular()) {
    // The soft lamps' highlights: sampled on their own, the glossy lobe's part kept.
    KnownLamps only;
    only.areaDone = soft.complement();
    only.pointHidden = LampSet::all();
    dl.specular +=
        estimateDirect(mScene, sp, n, ng, wo, mat, sampler, counters, mOptions.lampSamples, only).specular;
  }
  if (mSunAtPixels) dl.diffuse += sunDirect(sp, n, ng, mat, sampler, counters);
  return dl;
}

Rgb HybridIntegrator::sunDirect(const SurfacePoint& sp, const Vec3& n, const Vec3& ng, const Material& mat,
                                PixelSampler& sampler, RayCounters& counters) const {
  const Vec2 u = sampler.next2D();
  if (!mat.hasDiffuse()) return Rgb(0.0f);
  Vec3 wi;
  float pdf = 0.0f;
  if (!mScene.environment.sampleSun(u, wi, pdf)) return Rgb(0.0f);
  const float c = glm::dot(n, wi);
  if (c <= 0.0f || glm::dot(ng, wi) <= 0.0f) return Rgb(0.0f);
  ++counters.shadow;
  const Rgb through = shadowTransmittance(mScene, spawnRay(sp, wi));  // opaque: 0; panes pass it
  if (!(maxComponent(through) > 0.0f)) return Rgb(0.0f);
  return mat.kd * kInvPi * through * mScene.environment.sunRadiance(wi) * (c / pdf);
}

Rgb HybridIntegrator::softEmission(const Hit& hit, const SurfacePoint& sp, const Vec3& dir) const {
  if (mOptions.softLamps.empty()) return Rgb(0.0f);
  const PreparedShape& shape = mScene.shapes[hit.shape];
  if (!shape.emissive() || !(glm::dot(sp.ng, dir) < 0.0f || shape.emitTwoSided)) return Rgb(0.0f);
  for (size_t i = 0; i < mScene.areaLights.size(); ++i)
    if (mScene.areaLights[i].shape == hit.shape)
      return mOptions.softLamps.contains(i) ? mScene.emissionAt(sp) : Rgb(0.0f);
  return Rgb(0.0f);
}

std::vector<std::string> HybridIntegrator::termNames() const {
  return {"emission", "direct", "specular", "indirect", "glossy", "reflection"};
}

Rgb HybridIntegrator::reflectedFromSolution(const SurfacePoint& sp, const Vec3& wo) const {
  if (!mSolution) return Rgb(0.0f);
  const bool front = glm::dot(sp.ng, wo) > 0.0f;
  const SideValues v = mSolution->at(sp, front, mOptions.shading);
  return glm::max(v.total - v.emitted, Rgb(0.0f)) * kInvPi;
}

Rgb HybridIntegrator::gatherRadiance(Ray ray, bool emissionViaMirrors, PixelSampler* glossySampler,
                                     RayCounters& counters, bool softStraight) const {
  Rgb throughput(1.0f), sum(0.0f);
  for (int bounce = 0;; ++bounce) {
    ++counters.reflection;
    Hit hit;
    const Vec3 dir = glm::normalize(ray.dir);
    if (!mScene.accel->intersect(ray, hit))  // straight from a diffuse point, the sun is the ray pass's
      return sum + throughput * (bounce == 0 && softStraight && mSunAtPixels
                                     ? mScene.environment.skyRadiance(dir)
                                     : mScene.environment.radiance(dir));
    const SurfacePoint sp = mScene.surfacePoint(hit);
    sum += throughput * reflectedFromSolution(sp, -dir);
    const PreparedShape& shape = mScene.shapes[hit.shape];
    const Material& mat = mScene.materials[shape.material];
    const bool front = glm::dot(sp.ng, dir) < 0.0f;
    if (bounce > 0 && emissionViaMirrors && shape.emissive() && (front || shape.emitTwoSided))
      sum += throughput * mScene.emissionAt(sp);
    else if (bounce == 0 && softStraight)
      sum += softEmission(hit, sp, dir);
    if (mat.hasGlass()) {
      // Glass holds no radiosity: the ray goes on through one lobe chosen by Fresnel, as
      // the camera chain does, to what lies behind or is reflected (without a sampler to
      // choose with, glass is dark to it). Lamps seen through glass stay out, as in
      // mirrors: their light through glass (a caustic) is in no term.
      if (!glossySampler || bounce >= mMaxDepth) return sum;
      LobeSample bs;
      const Vec3 gn = front ? sp.ns : -sp.ns, gg = front ? sp.ng : -sp.ng;
      if (!mat.sampleGlass(gn, -dir, front, glossySampler->next1D(), bs)) return sum;
      if ((glm::dot(bs.wi, gg) <= 0.0f) != bs.transmitted) return sum;  // wrong side of the geometry
      throughput *= bs.weight;
      ray = spawnRay(sp, bs.wi);
      continue;
    }
    if (!front && !mat.twoSided) return sum;
    if (glossySampler && mat.hasSpecular()) {
      const Vec3 gn = front ? sp.ns : -sp.ns, gg = front ? sp.ng : -sp.ng;
      Material lobe = mat;  // the glossy lobe alone: the solution holds the diffuse part
      lobe.kd = Rgb(0.0f);
      sum += throughput * estimateDirect(mScene, sp, gn, gg, -dir, lobe, *glossySampler, counters).specular;
      LobeSample ls;
      if (mat.sampleSpecular(gn, -dir, glossySampler->next2D(), ls) && glm::dot(ls.wi, gg) > 0.0f)
        sum += throughput * ls.weight * gatherRadiance(spawnRay(sp, ls.wi), false, nullptr, counters);
    }
    if (!mat.hasMirror() || bounce >= mMaxDepth) return sum;
    const Vec3 n = front ? sp.ns : -sp.ns;
    const Vec3 r = glm::reflect(dir, n);
    if (glm::dot(r, front ? sp.ng : -sp.ng) <= 0.0f) return sum;
    throughput *= mat.mirrorReflectance(-glm::dot(n, dir));
    if (mat.reflectionMap) return sum + throughput * mat.reflectionMap->radiance(r);  // the map, no ray
    ray = spawnRay(sp, r);
  }
}

Rgb HybridIntegrator::gatherExactDirect(const Ray& ray, const PixelFootprint& footprint,
                                        PixelSampler& sampler, RayCounters& counters) const {
  ++counters.reflection;
  Hit hit;
  const Vec3 dir = glm::normalize(ray.dir);
  if (!mScene.accel->intersect(ray, hit))  // the sun straight is the ray pass's (directLight)
    return mSunAtPixels ? mScene.environment.skyRadiance(dir) : mScene.environment.radiance(dir);
  const ShadingFrame frame(mScene, ray, hit, footprint);  // wo = -dir exactly
  const SurfacePoint& sp = frame.sp;
  const Material& mat = frame.mat;
  const bool front = frame.front;
  const Rgb soft = softEmission(hit, sp, dir);  // a soft lamp's light arrives by the gather
  if (mat.hasMirror() || mat.hasSpecular() || !mat.hasDiffuse()) {
    --counters.reflection;  // gatherRadiance traces this ray again and counts it
    return soft + gatherRadiance(ray, false, &sampler, counters);
  }
  if (!front && !mat.twoSided) return soft;
  if (!mSolution) return soft;
  const SideValues v = mSolution->at(sp, front, mOptions.shading);
  // Beyond an element's size the element's own direct part is as good (measured on the
  // Cornell box: relMSE 5.45e-4 against 5.41e-4 with every hit's exact, 5.70e-4 with
  // none), and casts no shadow ray; nearer, its bright and shadowed parts differ from
  // what the gather point sees of them.
  if (frame.distance > mSolution->elementSize(sp))
    return soft + glm::max(v.total - v.emitted, Rgb(0.0f)) * kInvPi;
  const SolutionPoint at = mVisibility ? mSolution->place(sp) : SolutionPoint{};
  return soft +
         directLight(sp, at, frame.n, frame.ng, frame.wo, mat, front, sampler, counters, true).diffuse +
         glm::max(v.total - v.direct - v.emitted, Rgb(0.0f)) * kInvPi;
}

Rgb HybridIntegrator::mirrorImageIrradiance(const SurfacePoint& sp, const Vec3& n, PixelSampler& sampler,
                                            RayCounters& counters) const {
  if (!mImages) return Rgb(0.0f);
  Pcg32 rng(static_cast<uint64_t>(sampler.next1D() * 4294967296.0), 0x5eed);
  uint64_t rays = 0;
  const Rgb e = mImages->irradiance(sp, n, rng, 1, rays);
  counters.shadow += rays;
  return e;
}

Rgb HybridIntegrator::gatherHere(const SurfacePoint& sp, const Vec3& n, const Vec3& ng, int rays, bool exact,
                                 const PixelFootprint& footprint, PixelSampler& sampler,
                                 RayCounters& counters) const {
  Rgb sum(0.0f);
  for (int g = 0; g < rays; ++g) {
    const Vec3 wi = toWorld(sampleCosineHemisphere(sampler.next2D()), n);
    if (glm::dot(wi, ng) <= 0.0f) continue;
    sum += exact ? gatherExactDirect(spawnRay(sp, wi), footprint, sampler, counters)
                 : gatherRadiance(spawnRay(sp, wi), false, &sampler, counters, true);
  }
  // Lamps and emitters in mirrors (L S+ D): the gather rays leave them out.
  return sum / static_cast<float>(rays) + mirrorImageIrradiance(sp, n, sampler, counters) * kInvPi;
}

namespace {

/// The gathered values' differences from the solution, smoothed (gatherAtVertices): R = G
/// - S per fan side and leaf side, S the solution's own value at the same place in the
/// gather's units, (B - direct - emitted) / (pi rho) (fans: Gouraud at their point;
/// leaves: the mean of their Gouraud corners, so that S alone is the solution's own
/// display). R is averaged over each estimate's neighbours on the same side (a fan: the
/// fans of the leaves around it; a leaf: the leaves that share a corner fan with it): the
/// rays' noise is independent from point to point and averages away, what the solution
/// misses over a region (a wall 1 % too dark, a darker corner) is shared by the neighbours
/// and stays. What the average leaves, r = R - mean, is kept in part, max(0, 1 - n / r^2)
/// of it, n the noise expected there: the shape's pooled relative noise (sum of the
/// variances over sum of S^2, per shape and kind) times S^2, so a sharp difference that
/// the noise cannot explain (a contact line's dark rim) survives. `values` and
/// `variances` (index 2 point + side; points 0 .. fans - 1 the fans, then the leaves; a
/// negative variance: not gathered) are replaced.
void smoothTowardSolution(const PreparedScene& scene, const RadiositySolution& solution, size_t fanCount,
                          const RenderContext& context, std::vector<Rgb>& values,
                          std::vector<float>& variances) {
  const auto& fans = solution.fans();
  const auto& leaves = solution.leaves();
  const ElementMesh& mesh = solution.mesh();
  const size_t points = values.size() / 2;
  auto elementOf = [&](size_t i) { return i < fanCount ? fans[i].element : leaves[i - fanCount]; };
  // S, or -1 where there is none (a black channel).
  std::vector<Rgb> solved(points * 2, Rgb(-1.0f));
  context.arena.run([&] {
    tbb::parallel_for(size_t(0), points, [&](size_t i) {
      const ElementNode& el = mesh.node(elementOf(i));
      const Rgb rho = scene.meanAlbedo(el.shape, el.prim, el.bary);
      if (!(rho.x > 1e-6f && rho.y > 1e-6f && rho.z > 1e-6f)) return;
      // A fan's point lies inside its element (off every edge): no search for its leaf.
      SolutionPoint at;
      at.leaf = elementOf(i);
      at.w = i < fanCount ? solution.cornerWeights(at.leaf, fans[i].insideBary) : Vec3(1.0f / 3.0f);
      for (int side = 0; side < 2; ++side) {
        if (variances[i * 2 + static_cast<size_t>(side)] < 0.0f) continue;
        const SideValues v = solution.at(at, side == 0, Shading::Gouraud);
        solved[i * 2 + static_cast<size_t>(side)] =
            glm::max(v.total - v.direct - v.emitted, Rgb(0.0f)) * kInvPi / rho;
      }
    });
  });
  auto usable = [&](size_t k) { return variances[k] >= 0.0f && solved[k].x >= 0.0f; };
  // The pooled relative noise per shape and kind.
  const size_t groups = scene.shapes.size() * 2;
  auto groupOf = [&](size_t i) { return size_t(mesh.node(elementOf(i)).shape) * 2 + (i < fanCount ? 0 : 1); };
  std::vector<double> sumS2(groups, 0.0), sumVar(groups, 0.0);
  for (size_t k = 0; k < points * 2; ++k)
    if (usable(k)) {
      const double sl = luminance(solved[k]);
      sumS2[groupOf(k / 2)] += sl * sl, sumVar[groupOf(k / 2)] += variances[k];
    }
  std::vector<uint32_t> fanLeafStart(fans.size() + 1, 0), fanLeaves;  // the leaves around each fan
  for (size_t l = 0; l < leaves.size(); ++l)
    for (int c = 0; c < 3; ++c)
      if (const int32_t f = solution.cornerFan(leaves[l], c); f >= 0) ++fanLeafStart[size_t(f) + 1];
  for (size_t f = 0; f < fans.size(); ++f) fanLeafStart[f + 1] += fanLeafStart[f];
  fanLeaves.resize(fanLeafStart.back());
  {
    std::vector<uint32_t> fill(fanLeafStart.begin(), fanLeafStart.end() - 1);
    for (size_t l = 0; l < leaves.size(); ++l)
      for (int c = 0; c < 3; ++c)
        if (const int32_t f = solution.cornerFan(leaves[l], c); f >= 0)
          fanLeaves[fill[size_t(f)]++] = static_cast<uint32_t>(l);
  }
  std::vector<Rgb> outValues(values);
  std::vector<float> outVariances(variances);
  context.arena.run([&] {
    tbb::parallel_for(size_t(0), points, [&](size_t i) {
      for (int side = 0; side < 2; ++side) {
        const size_t k = i * 2 + static_cast<size_t>(side);
        if (!usable(k)) continue;
        Rgb sum(0.0f);
        double var = 0.0;
        int n = 0;
        auto add = [&](size_t j) {
          const size_t kj = j * 2 + static_cast<size_t>(side);
          if (usable(kj)) sum += values[kj] - solved[kj], var += variances[kj], ++n;
        };
        add(i);
        if (i < fanCount) {
          for (uint32_t e = fanLeafStart[i]; e < fanLeafStart[i + 1]; ++e)
            for (int c = 0; c < 3; ++c)
              if (const int32_t f = solution.cornerFan(leaves[fanLeaves[e]], c); f >= 0 && size_t(f) != i)
                add(size_t(f));
        } else {
          const size_t l = i - fanCount;
          for (int c = 0; c < 3; ++c)
            if (const int32_t f = solution.cornerFan(leaves[l], c); f >= 0)
              for (uint32_t e = fanLeafStart[size_t(f)]; e < fanLeafStart[size_t(f) + 1]; ++e)
                if (fanLeaves[e] != l) add(fanCount + fanLeaves[e]);
        }
        const Rgb mean = sum / float(n);
        const Rgb rest = values[k] - solved[k] - mean;
        const size_t g = groupOf(i);
        const double sl = luminance(solved[k]);
        const double noise = sumS2[g] > 0.0 ? sumVar[g] / sumS2[g] * sl * sl : double(variances[k]);
        const double d = luminance(rest);
        const double keep = d * d > noise ? 1.0 - noise / (d * d) : 0.0;
        outValues[k] = glm::max(solved[k] + mean + static_cast<float>(keep) * rest, Rgb(0.0f));
        outVariances[k] = static_cast<float>(var / (double(n) * n) + keep * keep * noise);
      }
    });
  });
  values = std::move(outValues);
  variances = std::move(outVariances);
}

}  // namespace

std::shared_ptr<const VertexGather> gatherAtVertices(const PreparedScene& scene,
                                                     const RadiositySolution& solution,
                                                     const VertexGatherOptions& options,
                                                     const RenderContext& context) {
  VertexGatherStats st;
  const auto& fans = solution.fans();
  const auto& leaves = solution.leaves();
  const ElementMesh& mesh = solution.mesh();
  // The sides to gather: those the solve lit, not the black back of a one-sided material.
  // The solve sees glass as opaque (radiosity/ reads no glass yet), so a side it left
  // dark may be lit through glass, which the gather's rays pass: with glass in the scene
  // every diffuse side is gathered.
  bool glass = false;
  for (const Material& m : scene.materials) glass |= m.hasGlass();
  auto wantedSide = [&](int32_t element, int side) {
    const Material& mat = scene.materials[scene.shapes[mesh.node(element).shape].material];
    const SideValues& v = solution.values(element, side);
    const bool lit = maxComponent(v.total - v.emitted) > 0.0f || (glass && mat.hasDiffuse());
    return (side == 0 || mat.twoSided) && lit;
  };
  // Points 0 .. fans - 1 are the fans (gathered a twentieth of the way into their largest
  // element), the rest the leaves (their means, for the bubble: options.leafMeans).
  const size_t points = fans.size() + (options.leafMeans ? leaves.size() : 0);
  std::vector<uint8_t> wanted(points * 2, 0);
  size_t count = 0, fanCount = 0;
  for (size_t i = 0; i < points; ++i)
    for (int side = 0; side < 2; ++side) {
      const bool want = wantedSide(i < fans.size() ? fans[i].element : leaves[i - fans.size()], side);
      wanted[i * 2 + static_cast<size_t>(side)] = want;
      count += want;
      fanCount += want && i < fans.size();
    }
  // The budget holds the fans' rays (the leaves' means add about as many again).
  int grid = std::max(1, static_cast<int>(std::ceil(std::sqrt(double(std::max(1, options.rays))) - 1e-9)));
  if (fanCount > 0 && uint64_t(grid) * grid * fanCount > options.maxTotalRays)
    grid = std::max(std::min(grid, 4),
                    static_cast<int>(std::floor(std::sqrt(double(options.maxTotalRays) / double(fanCount)))));
  const uint32_t rays = static_cast<uint32_t>(grid * grid);
  st.raysPerPoint = rays;
  // A leaf's mean is read over its whole area, so its rays go with its area (the image's
  // error from it grows with the area it covers): a point's count for a leaf of the median
  // area, from a quarter of it (at least 4) to 8 times it. The median, not the mean: a
  // ground plane's few huge leaves would set a mean (the classroom's: 16 times the rays).
  std::vector<uint32_t> leafRays(points - fans.size(), rays);
  if (!leafRays.empty()) {
    std::vector<float> areas;
    for (size_t l = 0; l < leafRays.size(); ++l)
      if (wanted[(fans.size() + l) * 2] || wanted[(fans.size() + l) * 2 + 1])
        areas.push_back(mesh.node(leaves[l]).area);
    if (!areas.empty()) {
      std::nth_element(areas.begin(), areas.begin() + static_cast<std::ptrdiff_t>(areas.size() / 2),
                       areas.end());
      const double median = std::max(double(areas[areas.size() / 2]), 1e-30);
      for (size_t l = 0; l < leafRays.size(); ++l) {
        const double scale = std::clamp(double(mesh.node(leaves[l]).area) / median, 0.25, 8.0);
        leafRays[l] = std::max<uint32_t>(4, static_cast<uint32_t>(std::lround(rays * scale)));
      }
    }
  }
  HybridOptions ho;
  ho.shading = Shading::Gouraud;
  // Lamps sampled, not in closed form: the gather's 256 rays average the lamp samples'
  // noise anyway (Cornell box: relMSE 5.545e-4 sampled, 5.539e-4 exact at 4 spp), and
  // the clipping made the gather 1.6 times dearer (0.42 s -> 0.66 s).
  ho.closedFormLamps = false;
  ho.softLamps = options.softLamps;
  const HybridIntegrator integ(scene, &solution, ho);
  std::vector<Rgb> values(points * 2, Rgb(0.0f));
  // Of each side's estimate (luminance; -1: not gathered), for the fit and the shrinkage.
  std::vector<float> variance(points * 2, -1.0f);
  std::vector<RayCounters> counters(points);
  StageProgress progress(context.observer, "vertex gather", points);
  // A fan gathers at one point; a leaf over its whole area (each ray from its own point,
  // uniform over the leaf, stratified with the directions): the leaf's mean.
  std::vector<float> repeated(points * 2, -1.0f);  // a second estimate's luminance (calibration)
  auto gatherPoint = [&](size_t i, bool repeat) {
    const bool isFan = i < fans.size();
    const ElementNode& el = mesh.node(isFan ? fans[i].element : leaves[i - fans.size()]);
    const SurfacePoint fanPoint =
        isFan ? scene.surfacePoint(el.shape, el.prim, fans[i].insideBary) : SurfacePoint{};
    const Vec3 front = isFan ? fans[i].n : el.n;
    for (int side = 0; side < 2; ++side) {
      if (!wanted[i * 2 + static_cast<size_t>(side)]) continue;
      const Vec3 ng = side == 0 ? front : -front;
      // The fans' streams as before the leaves' means existed; the leaves' their own.
      uint64_t stream = isFan ? hashCombine(i, static_cast<uint64_t>(side) + 0x9a7e)
                              : hashCombine(i - fans.size(), static_cast<uint64_t>(side) + 0xce27);
      if (repeat) stream = hashCombine(stream, 0x7e9ea7);
      const uint32_t n = isFan ? rays : leafRays[i - fans.size()];
      PixelSampler sampler(options.seed, stream, n);
      Rgb sum(0.0f), mirrored(0.0f);
      double sumL = 0.0, sumL2 = 0.0;
      for (uint32_t r = 0; r < n; ++r) {
        sampler.startSample(r);
        SurfacePoint at = fanPoint;
        if (!isFan) {
          const Vec2 u = sampler.next2D();
          const float su = std::sqrt(u.x), l0 = 1.0f - su, l1 = u.y * su;
          at = scene.surfacePoint(el.shape, el.prim,
                                  l0 * el.bary[0] + l1 * el.bary[1] + (1.0f - l0 - l1) * el.bary[2]);
        }
        const Vec3 ns = glm::dot(at.ns, ng) >= 0.0f ? at.ns : -at.ns;
        at.ng = side == 0 ? at.ng : -at.ng;  // spawnRay offsets along ng: to this side
        const Vec3 wi = toWorld(sampleCosineHemisphere(sampler.next2D()), ns);
        Rgb l(0.0f);
        // View-independent: the scene camera's footprint, whatever view renders later.
        if (glm::dot(wi, at.ng) > 0.0f)
          l = integ.gatherExactDirect(spawnRay(at, wi), scene.cameraFootprint, sampler, counters[i]);
        // Lamps in mirrors (L S+ D), which the gather rays leave out: once at a fan's point,
        // at every ray's point over a leaf.
        if (!isFan)
          l += integ.mirrorImageIrradiance(at, ns, sampler, counters[i]) * kInvPi;
        else if (r + 1 == n)
          mirrored = integ.mirrorImageIrradiance(at, ns, sampler, counters[i]);
        sumL += luminance(l), sumL2 += double(luminance(l)) * luminance(l);
        sum += l;
      }
      if (repeat) {
        repeated[i * 2 + static_cast<size_t>(side)] =
            luminance(sum / static_cast<float>(n) + mirrored * kInvPi);
        continue;
      }
      values[i * 2 + static_cast<size_t>(side)] = sum / static_cast<float>(n) + mirrored * kInvPi;
      variance[i * 2 + static_cast<size_t>(side)] =
          n > 1 ? static_cast<float>(std::max(0.0, (sumL2 - sumL * sumL / n) / (double(n) - 1.0)) / n) : 0.0f;
    }
    if (!repeat) progress.advance();
  };
  context.arena.run([&] { tbb::parallel_for(size_t(0), points, [&](size_t i) { gatherPoint(i, false); }); });
  // The estimates' real noise: every 16th point gathered again with other rays. Their
  // squared difference / 2 against the variance the rays state (their variance / n)
  // gives, per kind (fans, leaves), how much the stratified directions lower it (the
  // Cornell box's 256-ray fans: to about a tenth; the classroom's 16-ray fans: not at
  // all). The variances are scaled by it, never up.
  // Both need the leaves' means: without them (corners only) the noise is not measured.
  const bool smooth = options.leafMeans && options.smoothTowardSolution;
  if (smooth || (options.leafMeans && options.fitCorners)) {
    std::vector<size_t> again;
    for (size_t i = 7; i < points; i += 16) again.push_back(i);
    context.arena.run(
        [&] { tbb::parallel_for(size_t(0), again.size(), [&](size_t j) { gatherPoint(again[j], true); }); });
    double actual[2] = {0.0, 0.0}, stated[2] = {0.0, 0.0}, scale[2] = {1.0, 1.0};
    for (size_t i : again)
      for (int side = 0; side < 2; ++side) {
        const size_t k = i * 2 + static_cast<size_t>(side);
        if (wanted[k]) st.repeatRays += i < fans.size() ? rays : leafRays[i - fans.size()];
        if (variance[k] < 0.0f || repeated[k] < 0.0f) continue;
        const double d = luminance(values[k]) - repeated[k];
        actual[i < fans.size() ? 0 : 1] += d * d / 2.0, stated[i < fans.size() ? 0 : 1] += variance[k];
      }
    for (int kind = 0; kind < 2; ++kind)
      if (stated[kind] > 0.0 && actual[kind] > 0.0) scale[kind] = std::min(1.0, actual[kind] / stated[kind]);
    for (size_t k = 0; k < points * 2; ++k)
      if (variance[k] > 0.0f) variance[k] *= static_cast<float>(scale[k / 2 < fans.size() ? 0 : 1]);
    st.noiseScaleFans = static_cast<float>(scale[0]), st.noiseScaleLeaves = static_cast<float>(scale[1]);
  }
  st.points = fanCount;
  st.leafSides = count - fanCount;
  for (size_t l = 0; l < leafRays.size(); ++l)
    for (int side = 0; side < 2; ++side)
      st.leafRays += wanted[(fans.size() + l) * 2 + side] ? leafRays[l] : 0;
  for (const RayCounters& c : counters) st.rays += c.reflection, st.shadowRays += c.shadow;
  if (smooth) smoothTowardSolution(scene, solution, fans.size(), context, values, variance);
  std::vector<Rgb> means(values.begin() + static_cast<std::ptrdiff_t>(fans.size() * 2), values.end());
  values.resize(fans.size() * 2);
  std::vector<float> meanVariance(variance.begin() + static_cast<std::ptrdiff_t>(fans.size() * 2),
                                  variance.end());
  variance.resize(fans.size() * 2);
  if (!options.fitCorners) variance.clear();
  // The fans fitted to both gathers, then the means shrunk toward their corners by their
  // own noise (VertexGather).
  return std::make_shared<const VertexGather>(solution, std::move(values), std::move(means), st, meanVariance,
                                              variance);
}

void HybridIntegrator::sample(const Ray& cameraRay, const PixelFootprint& footprint, PixelSampler& sampler,
                              SampleResult& out, RayCounters& counters) const {
  Ray ray = cameraRay;
  Rgb throughput(1.0f);
  for (int depth = 0;; ++depth) {
    const bool first = depth == 0;
    auto add = [&](int term, const Rgb& v) { out.terms[first ? term : kReflection] += throughput * v; };
    Hit hit;
    if (!mScene.accel->intersect(ray, hit)) {
      add(kEmission, mScene.environment.radiance(glm::normalize(ray.dir)));  // the light at infinity
      return;
    }
    const ShadingFrame frame(mScene, ray, hit, footprint);
    const SurfacePoint& sp = frame.sp;
    const Material& mat = frame.mat;
    const Vec3 &wo = frame.wo, &ng = frame.ng, &n = frame.n;
    const bool front = frame.front;
    if (first) frame.recordFirstHit(out);
    if (frame.emitsTowardWo()) add(kEmission, mScene.emissionAt(sp));
    if (mat.hasGlass()) {
      // Glass: the chain goes on like a mirror's, through one of its two delta lobes
      // chosen by its Fresnel share (reflected with probability R, else transmitted, with
      // weight tint: Material::sampleGlass), to the first diffuse hit. Shadow rays do not
      // refract: lamps' direct light behind glass is its shadow, as in the solve.
      if (depth >= mMaxDepth) return;
      LobeSample bs;
      if (!mat.sampleGlass(n, wo, front, sampler.next1D(), bs)) return;
      if ((glm::dot(bs.wi, ng) <= 0.0f) != bs.transmitted) return;  // wrong side of the geometry
      throughput *= bs.weight;
      ++counters.reflection;
      ray = spawnRay(sp, bs.wi);
      continue;
    }
    if (!front && !mat.twoSided) return;  // the black back of a one-sided material

    const bool diffuse = mat.hasDiffuse(), glossy = mat.hasSpecular();
    if (diffuse || glossy) {
      // Where the hit lies in the solution: one search for every lookup below.
      const SolutionPoint at = mSolution ? mSolution->place(sp) : SolutionPoint{};
      // Lamps' direct light, exactly (shadow rays; area lamps sampled, MIS with the material).
      const DirectLight dl = directLight(sp, at, n, ng, wo, mat, front, sampler, counters, false);
      const Rgb direct = dl.diffuse, specular = dl.specular;
      add(kDirect, direct);
      add(kSpecular, specular);

      // Diffuse interreflection: the solution without the lamps' first bounce.
      if (diffuse && mSolution) {
        Rgb indirect(0.0f);
        if (mOptions.gather > 0) {
          // (k_d / pi) * pi * the mean incident radiance: the cosine-weighted estimate.
          indirect = mat.kd * gatherHere(sp, n, ng, mOptions.gather, false, footprint, sampler, counters);
        } else if (Rgb gathered; mOptions.vertexGather &&
                                 mOptions.vertexGather->at(at, front, mOptions.shading, gathered)) {
          if (mOptions.localGatherRays > 0 && mOptions.vertexGather->spread(at, front) > kLocalGatherSpread) {
            // The corners disagree: gather here, as the vertex gather does at a corner.
            ++counters.localGather;
            gathered = gatherHere(sp, n, ng, mOptions.localGatherRays, true, footprint, sampler, counters);
          }
          indirect = mat.kd * gathered;  // the final gather at the vertices (gatherAtVertices)
        } else {
          const SideValues v = mSolution->at(at, front, mOptions.shading);
          indirect = glm::max(v.total - v.direct - v.emitted, Rgb(0.0f)) * kInvPi;
        }
        add(kIndirect, indirect);
      }

      // The glossy lobe's reflection of the diffuse scene (lamps come from the samples above).
      if (glossy) {
        LobeSample ls;
        if (mat.sampleSpecular(n, wo, sampler.next2D(), ls) && glm::dot(ls.wi, ng) > 0.0f)
          add(kGlossy, ls.weight * gatherRadiance(spawnRay(sp, ls.wi), true, nullptr, counters));
      }
    }

    // Perfect mirrors: continue the chain.
    if (!mat.hasMirror() || depth >= mMaxDepth) return;
    const Vec3 r = glm::reflect(-wo, n);
    if (glm::dot(r, ng) <= 0.0f) return;
    throughput *= mat.mirrorReflectance(glm::dot(n, wo));
    if (mat.reflectionMap) {  // reflection mapping: the mirror reads the map, no ray
      out.terms[kReflection] += throughput * mat.reflectionMap->radiance(r);
      return;
    }
    ++counters.reflection;
    ray = spawnRay(sp, r);
  }
}

RadiosityDisplayIntegrator::RadiosityDisplayIntegrator(const PreparedScene& scene,
                                                       const RadiositySolution* solution,
                                                       const RadiosityDisplayOptions& options)
    : mScene(scene), mSolution(solution), mOptions(options) {}

void RadiosityDisplayIntegrator::sample(const Ray& cameraRay, const PixelFootprint& footprint,
                                        PixelSampler& sampler, SampleResult& out,
                                        RayCounters& counters) const {
  Ray ray = cameraRay;
  Rgb throughput(1.0f);
  float travelled = 0.0f;
  for (int depth = 0;; ++depth) {
    Hit hit;
    if (!mScene.accel->intersect(ray, hit)) {  // the light at infinity, as in every method
      out.terms[0] += throughput * mScene.environment.radiance(glm::normalize(ray.dir));
      return;
    }
    const ShadingFrame frame(mScene, ray, hit, footprint);
    const SurfacePoint& sp = frame.sp;
    const Material& mat = frame.mat;
    const Vec3 &wo = frame.wo, &n = frame.n, &ng = frame.ng;
    const bool front = frame.front;
    travelled += frame.distance;
    if (depth == 0) frame.recordFirstHit(out);
    if (!mSolution) {
      if (frame.emitsTowardWo()) out.terms[0] += throughput * mScene.emissionAt(sp);
      return;
    }
    if (mOptions.meshLines > 0.0f) {
      // Half the line width, in world units at this distance.
      const float pixel = footprint.orthographic ? footprint.spread : travelled * footprint.spread;
      if (mSolution->edgeDistance(sp, mOptions.meshEdges) < 0.5f * mOptions.meshLines * pixel) return;
    }
    if (mat.hasGlass()) {  // glass holds no radiosity: follow a lobe chosen by Fresnel, as the hybrid does
      if (depth >= mScene.render.mirrorDepth) return;
      LobeSample bs;
      if (!mat.sampleGlass(n, wo, front, sampler.next1D(), bs)) return;
      if ((glm::dot(bs.wi, ng) <= 0.0f) != bs.transmitted) return;
      throughput *= bs.weight;
      ++counters.reflection;
      ray = spawnRay(sp, bs.wi);
      continue;
    }
    const SideValues v = mSolution->at(sp, front, mOptions.shading);
    const Rgb b = v.total, bd = v.direct, be = v.emitted;
    out.terms[0] += throughput * be * kInvPi;
    out.terms[1] += throughput * bd * kInvPi;
    out.terms[2] += throughput * glm::max(b - bd - be, Rgb(0.0f)) * kInvPi;
    if (!mat.hasMirror() || depth >= mScene.render.mirrorDepth) return;
    const Vec3 r = glm::reflect(-wo, n);
    if (glm::dot(r, ng) <= 0.0f) return;
    throughput *= mat.kr;
    ++counters.reflection;
    ray = spawnRay(sp, r);
  }
}

}  // namespace radray
