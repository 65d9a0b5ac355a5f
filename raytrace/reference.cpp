#include "raytrace/reference.h"

#include <algorithm>
#include <chrono>
#include <cstdio>

#include "core/metrics.h"
#include "radray/error.h"

namespace radray {

namespace {

std::string formatG(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

double estimateNoiseRelMse(const Image& a, const Image& b) {
  if (a.width() != b.width() || a.height() != b.height() || a.width() <= 0 || a.height() <= 0)
    throw Error("reference: the two halves differ in size");
  const int ra = a.channelIndex("R"), ga = a.channelIndex("G"), ba = a.channelIndex("B");
  const int rb = b.channelIndex("R"), gb = b.channelIndex("G"), bb = b.channelIndex("B");
  if (ra < 0 || ga < 0 || ba < 0 || rb < 0 || gb < 0 || bb < 0)
    throw Error("reference: a half has no R, G, B");
  double sum = 0.0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const int ca[3] = {ra, ga, ba}, cb[3] = {rb, gb, bb};
      for (int k = 0; k < 3; ++k) {
        const double va = a.at(x, y, ca[k]), vb = b.at(x, y, cb[k]);
        const double m = 0.5 * (va + vb), d = va - vb;
        sum += 0.25 * d * d / (m * m + kRelMseEpsilon);
      }
    }
  return sum / (3.0 * a.width() * a.height());
}

Image renderReference(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                      const ReferenceOptions& options, Observer* observer, RunStats& stats,
                      ReferenceReport* report) {
  if (options.startSpp < 1) throw Error("reference: startSpp must be at least 1");
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  auto renderHalf = [&](int round, int half, int spp) {
    RenderJob j = job;
    j.spp = spp;
    j.seed = hashCombine(job.seed, static_cast<uint64_t>(2 * round + half));
    return renderImage(scene, integrator, j, observer, stats);
  };

  int perHalf = options.startSpp;
  Image a = renderHalf(0, 0, perHalf);
  Image b = renderHalf(0, 1, perHalf);
  int rounds = 1;
  double noise = estimateNoiseRelMse(a, b);
  auto tell = [&] {
    if (observer)
      observer->diagnostic(Severity::Info, "reference: 2 x " + std::to_string(perHalf) +
                                               " spp, estimated relMSE " + formatG(noise) + " (target " +
                                               formatG(options.targetRelMse) + ")");
  };
  tell();
  while (noise > options.targetRelMse) {
    if (4 * static_cast<int64_t>(perHalf) > options.maxSpp) break;  // spp budget
    if (options.timeBudgetSeconds > 0.0 && 2.0 * elapsed() > options.timeBudgetSeconds)
      break;  // the next round costs what all before did
    const Image a2 = renderHalf(rounds, 0, perHalf);
    const Image b2 = renderHalf(rounds, 1, perHalf);
    blendImages(a, a2, perHalf, perHalf);
    blendImages(b, b2, perHalf, perHalf);
    perHalf *= 2;
    ++rounds;
    noise = estimateNoiseRelMse(a, b);
    tell();
  }

  blendImages(a, b, 1.0, 1.0);
  const double seconds = elapsed();
  const bool converged = noise <= options.targetRelMse;
  auto& md = a.metadata();
  md["method"] = integrator.name();
  md["spp"] = std::to_string(2 * perHalf);
  md["seed"] = std::to_string(job.seed);
  md["noise_relmse"] = formatG(noise);
  md["reference.target_relmse"] = formatG(options.targetRelMse);
  md["reference.converged"] = converged ? "true" : "false";
  md["reference.seconds"] = formatG(seconds);
  stats.addStage("reference", seconds);
  stats.spp = 2 * perHalf;
  if (report) {
    report->spp = 2 * perHalf;
    report->noiseRelMse = noise;
    report->converged = converged;
    report->rounds = rounds;
    report->seconds = seconds;
  }
  return a;
}

}  // namespace radray
