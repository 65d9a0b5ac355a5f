#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "radray/error.h"
#include "raytrace/integrator.h"

namespace radray {

namespace {

float sampleTent(float u, float r) {
  // Inverse CDF of the tent of half-width r.
  return u < 0.5f ? r * (std::sqrt(2.0f * u) - 1.0f) : r * (1.0f - std::sqrt(2.0f - 2.0f * u));
}

}  // namespace

Vec2 sampleFilter(FilterType filter, float radius, Vec2 u) {
  switch (filter) {
    case FilterType::Box: return Vec2((2.0f * u.x - 1.0f) * radius, (2.0f * u.y - 1.0f) * radius);
    case FilterType::Tent: return Vec2(sampleTent(u.x, radius), sampleTent(u.y, radius));
    case FilterType::Gaussian: {
      // Box-Muller, truncated at the radius (sigma = radius / 4) by scaling the
      // radial CDF to the disk: exact for the radially truncated Gaussian.
      const float sigma = radius / 4.0f;
      const float tail = 1.0f - std::exp(-8.0f);  // mass inside 4 sigma
      const float rr = sigma * std::sqrt(-2.0f * std::log(1.0f - u.x * tail));
      const float phi = 2.0f * kPi * u.y;
      return Vec2(rr * std::cos(phi), rr * std::sin(phi));
    }
  }
  return Vec2(0.0f);
}

std::vector<std::string> imageChannels(const Integrator& integrator) {
  std::vector<std::string> channels = {"R", "G", "B"};
  for (const auto& t : integrator.termNames())
    for (const char* c : {".R", ".G", ".B"}) channels.push_back(t + c);
  for (const char* c : {"albedo.R", "albedo.G", "albedo.B", "N.X", "N.Y", "N.Z", "Z"}) channels.push_back(c);
  return channels;
}

Image renderImage(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                  Observer* observer, RunStats& stats) {
  return renderImage(scene, integrator, job, RenderContext{ThreadArena(job.threads), observer, &stats});
}

Image renderImage(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                  const RenderContext& context) {
  Observer* observer = context.observer;
  RunStats unused;
  RunStats& stats = context.stats ? *context.stats : unused;
  const int nTerms = static_cast<int>(integrator.termNames().size());
  const std::vector<std::string> channels = imageChannels(integrator);
  const bool adaptive = job.adaptiveError > 0.0f;
  const int passes = adaptive ? 2 : 1;
  const int reach = std::max(1, static_cast<int>(std::ceil(job.filterRadius - 0.5f)));
  // The rectangle asked for (R) and the one pass 0 renders (P): R and, with adaptive
  // sampling, the neighbours within reach whose errors pass 1 reads. Buffers cover P.
  RenderJob::Region rr = job.region;
  if (rr.whole()) rr = {0, 0, job.width, job.height};
  if (rr.x0 < 0 || rr.y0 < 0 || rr.x1 > job.width || rr.y1 > job.height)
    throw Error("render region outside the " + std::to_string(job.width) + " x " +
                std::to_string(job.height) + " image");
  const RenderJob::Region pr =
      adaptive ? RenderJob::Region{std::max(0, rr.x0 - reach), std::max(0, rr.y0 - reach),
                                   std::min(job.width, rr.x1 + reach), std::min(job.height, rr.y1 + reach)}
               : rr;
  const int pw = pr.x1 - pr.x0, ph = pr.y1 - pr.y0;
  Image image(pw, ph, channels);
  const int nc = image.channels();

  const int ts = job.tileSize;
  const int tilesX = (pw + ts - 1) / ts, tilesY = (ph + ts - 1) / ts;
  const int nTiles = tilesX * tilesY;
  std::atomic<int> tilesDone{0};
  std::atomic<bool> cancelled{false};
  std::atomic<uint64_t> nonFinite{0};
  std::atomic<uint64_t> adaptivePixels{0}, adaptiveSamples{0};
  std::mutex mutex;  // serializes observer calls and the counters' merge
  RayCounters total;
  bool reportedNonFinite = false;
  // Per pixel: the image holds the sums of its samples until the end; `good` counts
  // them; `sigma` and `mean` are pass 0's standard error and mean of its luminance.
  // Indexed by the pixel's place in P: local(x, y) = (y - P.y0) pw + x - P.x0.
  const size_t nPixels = static_cast<size_t>(pw) * ph;
  auto local = [&](int x, int y) {
    return static_cast<size_t>(y - pr.y0) * pw + static_cast<size_t>(x - pr.x0);
  };
  std::vector<uint32_t> good(nPixels, 0);
  std::vector<float> sigma(adaptive ? nPixels : 0, 0.0f), mean(adaptive ? nPixels : 0, 0.0f);
  // Pass 1's decision: the largest pass-0 standard error within the filter's reach,
  // relative to the pixel's own mean. A pixel whose own samples all missed a bright lamp
  // beside it has no spread of its own, yet its filter tail crosses that lamp's edge.

  // Pass 0 works in tiles; pass 1 in rows, since its extra samples gather in the few
  // tiles that hold a lamp's edge, which one thread would otherwise take alone.
  const int units = nTiles + (adaptive ? rr.y1 - rr.y0 : 0);
  auto renderTile = [&](int unit, int pass) {
    Accel::prepareThread();
    RayCounters counters;
    int x0 = rr.x0, y0 = rr.y0 + unit, x1 = rr.x1, y1 = y0 + 1;
    if (pass == 0) {
      x0 = pr.x0 + (unit % tilesX) * ts, y0 = pr.y0 + (unit / tilesX) * ts;
      x1 = std::min(x0 + ts, pr.x1), y1 = std::min(y0 + ts, pr.y1);
    }
    const CameraDesc& camDesc = job.camera ? *job.camera : scene.cameraDesc;
    Camera camera(camDesc, job.width, job.height);
    // The rendering camera's pixel (texture footprints, mesh lines), at the job's size.
    const PixelFootprint& footprint = camera.footprint();
    for (int y = y0; y < y1 && !cancelled.load(std::memory_order_relaxed); ++y) {
      for (int x = x0; x < x1; ++x) {
        const uint64_t pixelIndex = static_cast<uint64_t>(y) * job.width + x;
        float* acc = image.pixel(x - pr.x0, y - pr.y0);
        double lum = 0.0, lumSq = 0.0;
        int n = 0;
        // `count` stratified samples from the sampler of (pixel, set): set 0 is the
        // pixel's spp, set 1 adaptive sampling's extra samples.
        auto samples = [&](uint32_t count, uint64_t set) {
          PixelSampler sampler(job.seed, set == 0 ? pixelIndex : hashCombine(pixelIndex, 0xada9u + set), count);
          for (uint32_t s = 0; s < count; ++s) {
            sampler.startSample(s);
            const Vec2 off = sampleFilter(job.filter, job.filterRadius, sampler.next2D());
            Ray ray = camera.generateRay(x + 0.5f + off.x, y + 0.5f + off.y);
            ++counters.camera;
            SampleResult r;
            integrator.sample(ray, footprint, sampler, r, counters);
            if (job.meshLines > 0.0f) {
              // The mesh overlay: black where the first hit lies within half the line
              // width (in pixels at that distance) of an input polygon's edge.
              Hit h;
              if (scene.accel->intersect(ray, h)) {
                const SurfacePoint sp = scene.surfacePoint(h);
                const float dist = h.t * glm::length(ray.dir);
                const float pixel = footprint.orthographic ? footprint.spread : dist * footprint.spread;
                if (scene.polygonEdgeDistance(sp) < 0.5f * job.meshLines * pixel) r.terms = {};
              }
            }
            const Rgb b = r.beauty(nTerms);
            if (!isFinite(b) || !isFinite(r.normal) || !isFinite(r.albedo) || !std::isfinite(r.depth)) {
              if (nonFinite.fetch_add(1) == 0 && observer) {
                std::lock_guard<std::mutex> lock(mutex);
                if (!reportedNonFinite) {
                  reportedNonFinite = true;
                  std::string where = r.shape != kInvalidId && r.shape < scene.shapes.size()
                                          ? " on shape '" + scene.shapes[r.shape].id + "' (" +
                                                scene.shapes[r.shape].loc.str() + ")"
                                          : "";
                  observer->diagnostic(Severity::Warning,
                                       "non-finite sample dropped at pixel (" + std::to_string(x) + ", " +
                                           std::to_string(y) + "), method " + integrator.name() + where);
                }
              }
              continue;
            }
            ++n;
            const double yl = luminance(b);
            lum += yl, lumSq += yl * yl;
            int c = 0;
            acc[c++] += b.x;
            acc[c++] += b.y;
            acc[c++] += b.z;
            for (int t = 0; t < nTerms; ++t) {
              acc[c++] += r.terms[t].x;
              acc[c++] += r.terms[t].y;
              acc[c++] += r.terms[t].z;
            }
            acc[c++] += r.albedo.x;
            acc[c++] += r.albedo.y;
            acc[c++] += r.albedo.z;
            acc[c++] += r.normal.x;
            acc[c++] += r.normal.y;
            acc[c++] += r.normal.z;
            acc[c++] += r.depth;
          }
        };
        const size_t pi = local(x, y);
        if (pass == 0) {
          samples(static_cast<uint32_t>(job.spp), 0);
          good[pi] = static_cast<uint32_t>(n);
          if (adaptive && n >= 1) {
            const double m = lum / n;
            const double var = n >= 2 ? std::max(0.0, lumSq / n - m * m) * n / (n - 1) : 0.0;
            mean[pi] = static_cast<float>(m);
            sigma[pi] = static_cast<float>(std::sqrt(var / n));
          }
          continue;
        }
        // Pass 1: the neighbourhood's largest standard error decides (all are pass 0's),
        // relative to max(mean, 0.1) as relMSE weighs errors.
        float sd = 0.0f, lo = mean[pi], hi = mean[pi];
        for (int v = std::max(0, y - reach); v <= std::min(job.height - 1, y + reach); ++v)
          for (int u = std::max(0, x - reach); u <= std::min(job.width - 1, x + reach); ++u) {
            const size_t q = local(u, v);
            sd = std::max(sd, sigma[q]);
            lo = std::min(lo, mean[q]), hi = std::max(hi, mean[q]);
          }
        // The contrast within reach: the filter's tail crosses into each neighbour with
        // about 1/8 of its weight, so a sample there reads the neighbour's value with
        // p = 1/8, a standard deviation of sqrt(p (1 - p)) (hi - lo) = 0.33 (hi - lo). A
        // pixel beside a bright lamp's edge, whose own few samples and its neighbours'
        // each fell all on one side of it, has no spread to judge by, only this.
        // A box of radius 0.5 or less has no tail into the neighbours: no contrast then.
        const double contrast = job.filterRadius > 0.5f ? 0.33 * (double(hi) - double(lo)) /
                                                              std::sqrt(double(std::max<uint32_t>(good[pi], 1)))
                                                        : 0.0;
        const double e = std::max(double(sd), contrast) / std::max(double(mean[pi]), 0.1);
        const double tau = job.adaptiveError, have = std::max<uint32_t>(good[pi], 1);
        if (e <= tau) continue;
        const double want = std::min(double(kAdaptiveMaxFactor) * job.spp, have * ((e / tau) * (e / tau) - 1.0));
        const uint32_t extra = static_cast<uint32_t>(std::ceil(want));
        if (extra == 0) continue;
        samples(extra, 1);
        good[pi] += static_cast<uint32_t>(n);
        adaptivePixels.fetch_add(1, std::memory_order_relaxed);
        adaptiveSamples.fetch_add(extra, std::memory_order_relaxed);
      }
    }
    const int done = tilesDone.fetch_add(1) + 1;
    std::lock_guard<std::mutex> lock(mutex);
    total += counters;
    if (observer && !cancelled && !observer->progress("render", static_cast<double>(done) / units))
      cancelled = true;
  };

  const auto t0 = std::chrono::steady_clock::now();
  const int threads = context.arena.threads();
  for (int pass = 0; pass < passes && !cancelled; ++pass)
    context.arena.run([&] {
      tbb::parallel_for(tbb::blocked_range<int>(0, pass == 0 ? nTiles : rr.y1 - rr.y0, 1),
                        [&](const tbb::blocked_range<int>& r) {
                          for (int t = r.begin(); t < r.end(); ++t) renderTile(t, pass);
                        });
    });
  // The sums to means (a pixel no sample reached, or that a cancel left out, stays black).
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < pw; ++x) {
      float* px = image.pixel(x, y);
      const uint32_t g = good[static_cast<size_t>(y) * pw + x];
      const float inv = g > 0 ? 1.0f / static_cast<float>(g) : 0.0f;
      for (int c = 0; c < nc; ++c) px[c] *= inv;
    }
  if (pr.x0 != rr.x0 || pr.y0 != rr.y0 || pr.x1 != rr.x1 || pr.y1 != rr.y1) {  // P cropped to R
    Image cropped(rr.x1 - rr.x0, rr.y1 - rr.y0, channels);
    for (int y = rr.y0; y < rr.y1; ++y)
      std::copy_n(image.pixel(rr.x0 - pr.x0, y - pr.y0), static_cast<size_t>(rr.x1 - rr.x0) * nc,
                  cropped.pixel(0, y - rr.y0));
    image = std::move(cropped);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (cancelled && !job.partialOnCancel) throw Cancelled();

  stats.addStage("render", seconds);
  stats.add("rays.camera", total.camera);
  stats.add("rays.shadow", total.shadow);
  stats.add("rays.reflection", total.reflection);
  if (total.localGather > 0) stats.add("samples.local_gather", total.localGather);
  stats.add("samples.nonfinite", nonFinite.load());
  if (job.adaptiveError > 0.0f) {
    stats.add("samples.adaptive_pixels", adaptivePixels.load());
    stats.add("samples.adaptive_extra", adaptiveSamples.load());
  }
  stats.threads = threads;
  image.metadata()["method"] = integrator.name();
  image.metadata()["spp"] = std::to_string(job.spp);
  image.metadata()["seed"] = std::to_string(job.seed);
  if (cancelled) {
    stats.add("render.cancelled", 1);
    image.metadata()["radray:partial"] = "true";
  }
  return image;
}

}  // namespace radray
