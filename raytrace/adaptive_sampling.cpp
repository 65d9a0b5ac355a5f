#include "raytrace/adaptive_sampling.h"

#include <algorithm>
#include <cmath>

namespace radray {

AdaptiveSampling::AdaptiveSampling(const RenderJob& job, const RenderJob::Region& region)
    : mJob(job), mReach(std::max(1, static_cast<int>(std::ceil(job.filterRadius - 0.5f)))) {
  mArea = {std::max(0, region.x0 - mReach), std::max(0, region.y0 - mReach),
           std::min(job.width, region.x1 + mReach), std::min(job.height, region.y1 + mReach)};
  const size_t n = static_cast<size_t>(mArea.x1 - mArea.x0) * static_cast<size_t>(mArea.y1 - mArea.y0);
  mSigma.assign(n, 0.0f);
  mMean.assign(n, 0.0f);
}

void AdaptiveSampling::record(int x, int y, const LuminanceMoments& m) {
  const int n = m.n;
  const double mean = m.sum / n;
  const double var = n >= 2 ? std::max(0.0, m.sumSq / n - mean * mean) * n / (n - 1) : 0.0;
  mMean[index(x, y)] = static_cast<float>(mean);
  mSigma[index(x, y)] = static_cast<float>(std::sqrt(var / n));
}

uint32_t AdaptiveSampling::extraSamples(int x, int y, uint32_t have) {
  // The neighbourhood's largest standard error decides (all are the first pass's),
  // relative to max(mean, 0.1) as relMSE weighs errors. A pixel whose own samples all
  // missed a bright lamp beside it has no spread of its own, yet its filter tail crosses
  // that lamp's edge.
  const size_t pi = index(x, y);
  float sd = 0.0f, lo = mMean[pi], hi = mMean[pi];
  for (int v = std::max(0, y - mReach); v <= std::min(mJob.height - 1, y + mReach); ++v)
    for (int u = std::max(0, x - mReach); u <= std::min(mJob.width - 1, x + mReach); ++u) {
      const size_t q = index(u, v);
      sd = std::max(sd, mSigma[q]);
      lo = std::min(lo, mMean[q]), hi = std::max(hi, mMean[q]);
    }
  // The contrast within reach: the filter's tail crosses into each neighbour with
  // about 1/8 of its weight, so a sample there reads the neighbour's value with
  // p = 1/8, a standard deviation of sqrt(p (1 - p)) (hi - lo) = 0.33 (hi - lo). A
  // pixel beside a bright lamp's edge, whose own few samples and its neighbours'
  // each fell all on one side of it, has no spread to judge by, only this.
  // A box of radius 0.5 or less has no tail into the neighbours: no contrast then.
  const double contrast = mJob.filterRadius > 0.5f ? 0.33 * (double(hi) - double(lo)) /
                                                         std::sqrt(double(std::max<uint32_t>(have, 1)))
                                                   : 0.0;
  const double e = std::max(double(sd), contrast) / std::max(double(mMean[pi]), 0.1);
  const double tau = mJob.adaptiveError, h = std::max<uint32_t>(have, 1);
  if (e <= tau) return 0;
  const double want = std::min(double(kAdaptiveMaxFactor) * mJob.spp, h * ((e / tau) * (e / tau) - 1.0));
  const uint32_t extra = static_cast<uint32_t>(std::ceil(want));
  if (extra == 0) return 0;
  mPixels.fetch_add(1, std::memory_order_relaxed);
  mExtra.fetch_add(extra, std::memory_order_relaxed);
  return extra;
}

void AdaptiveSampling::report(RunStats& stats) const {
  stats.add("samples.adaptive_pixels", mPixels.load());
  stats.add("samples.adaptive_extra", mExtra.load());
}

}  // namespace radray
