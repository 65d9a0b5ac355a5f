// renderImage: the tiled, multi-threaded driver. The film (raytrace/film.h) holds the
// channels and the sums, adaptive sampling's second pass is raytrace/adaptive_sampling.h,
// the mesh lines raytrace/mesh_line_overlay.h.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <mutex>

#include "radray/error.h"
#include "raytrace/adaptive_sampling.h"
#include "raytrace/film.h"
#include "raytrace/integrator.h"
#include "raytrace/mesh_line_overlay.h"

namespace radray {

namespace {

float sampleTent(float u, float r) {
  // Inverse CDF of the tent of half-width r.
  return u < 0.5f ? r * (std::sqrt(2.0f * u) - 1.0f) : r * (1.0f - std::sqrt(2.0f - 2.0f * u));
}

}  // namespace

Vec2 sampleFilter(FilterType filter, float radius, Vec2 u) {
  switch (filter) {
    case FilterType::Box:
      return Vec2((2.0f * u.x - 1.0f) * radius, (2.0f * u.y - 1.0f) * radius);
    case FilterType::Tent:
      return Vec2(sampleTent(u.x, radius), sampleTent(u.y, radius));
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

Image renderImage(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                  Observer* observer, RunStats& stats) {
  return renderImage(scene, integrator, job, RenderContext{ThreadArena(job.threads), observer, &stats});
}

Image renderImage(const PreparedScene& scene, const Integrator& inner, const RenderJob& job,
                  const RenderContext& context) {
  Observer* observer = context.observer;
  RunStats unused;
  RunStats& stats = context.stats ? *context.stats : unused;
  std::unique_ptr<MeshLineOverlay> overlay;
  if (job.meshLines > 0.0f) overlay = std::make_unique<MeshLineOverlay>(inner, scene, job.meshLines);
  const Integrator& integrator = overlay ? *overlay : inner;

  // The rectangle asked for (R) and the one pass 0 renders (P): R and, with adaptive
  // sampling, the neighbours within reach whose errors pass 1 reads. The film covers P.
  RenderJob::Region rr = job.region;
  if (rr.whole()) rr = {0, 0, job.width, job.height};
  if (rr.x0 < 0 || rr.y0 < 0 || rr.x1 > job.width || rr.y1 > job.height)
    throw Error("render region outside the " + std::to_string(job.width) + " x " +
                std::to_string(job.height) + " image");
  std::unique_ptr<AdaptiveSampling> adaptive;
  if (job.adaptiveError > 0.0f) adaptive = std::make_unique<AdaptiveSampling>(job, rr);
  const RenderJob::Region pr = adaptive ? adaptive->firstPassArea() : rr;
  const int passes = adaptive ? 2 : 1;
  const int pw = pr.x1 - pr.x0, ph = pr.y1 - pr.y0;
  Film film(integrator, pr);

  const int ts = job.tileSize;
  const int tilesX = (pw + ts - 1) / ts, tilesY = (ph + ts - 1) / ts;
  const int nTiles = tilesX * tilesY;
  std::atomic<int> tilesDone{0};
  std::atomic<bool> cancelled{false};
  std::atomic<uint64_t> nonFinite{0};
  std::mutex mutex;  // serializes observer calls and the counters' merge
  RayCounters total;
  bool reportedNonFinite = false;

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
        // `count` stratified samples from the sampler of (pixel, set) into the film: set
        // 0 is the pixel's spp, set 1 adaptive sampling's extra samples.
        auto samples = [&](uint32_t count, uint64_t set) {
          LuminanceMoments m;
          PixelSampler sampler(job.seed, set == 0 ? pixelIndex : hashCombine(pixelIndex, 0xada9u + set),
                               count);
          for (uint32_t s = 0; s < count; ++s) {
            sampler.startSample(s);
            const Vec2 off = sampleFilter(job.filter, job.filterRadius, sampler.next2D());
            Ray ray = camera.generateRay(x + 0.5f + off.x, y + 0.5f + off.y);
            ++counters.camera;
            SampleResult r;
            integrator.sample(ray, footprint, sampler, r, counters);
            const std::optional<Rgb> b = film.add(x, y, r);
            if (!b) {
              if (nonFinite.fetch_add(1) == 0 && observer) {
                std::lock_guard<std::mutex> lock(mutex);
                if (!reportedNonFinite) {
                  reportedNonFinite = true;
                  std::string where = r.shape != kInvalidId && r.shape < scene.shapes.size()
                                          ? " on shape '" + scene.shapes[r.shape].id + "' (" +
                                                scene.shapes[r.shape].loc.str() + ")"
                                          : "";
                  observer->diagnostic(Severity::Warning, "non-finite sample dropped at pixel (" +
                                                              std::to_string(x) + ", " + std::to_string(y) +
                                                              "), method " + integrator.name() + where);
                }
              }
              continue;
            }
            ++m.n;
            const double yl = luminance(*b);
            m.sum += yl, m.sumSq += yl * yl;
          }
          return m;
        };
        if (pass == 0) {
          const LuminanceMoments m = samples(static_cast<uint32_t>(job.spp), 0);
          if (adaptive && m.n >= 1) adaptive->record(x, y, m);
          continue;
        }
        if (const uint32_t extra = adaptive->extraSamples(x, y, film.samples(x, y))) samples(extra, 1);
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
  // The sums to means over R (a pixel no sample reached, or that a cancel left out, stays black).
  Image image = film.resolve(rr);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (cancelled && !job.partialOnCancel) throw Cancelled();

  stats.addStage("render", seconds);
  stats.add("rays.camera", total.camera);
  stats.add("rays.shadow", total.shadow);
  stats.add("rays.reflection", total.reflection);
  if (total.localGather > 0) stats.add("samples.local_gather", total.localGather);
  stats.add("samples.nonfinite", nonFinite.load());
  if (adaptive) adaptive->report(stats);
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
