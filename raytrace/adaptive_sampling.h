// AdaptiveSampling: the second pass of RenderJob::adaptiveError, which gives the pixels
// whose first-pass error is too high more samples.
#pragma once

#include <atomic>
#include <vector>

#include "raytrace/integrator.h"

namespace radray {

/// The luminance of a pixel's finite samples: their count, sum and sum of squares.
struct LuminanceMoments {
  int n = 0;
  double sum = 0.0, sumSq = 0.0;
};

/// The first pass's standard error and mean of each pixel's luminance over the rectangle
/// it renders (the region asked for and the neighbours within the filter's reach), and
/// the second pass's decision from them. Thread-safe for distinct pixels.
class AdaptiveSampling {
 public:
  /// For `job` (adaptiveError > 0) rendering `region`.
  AdaptiveSampling(const RenderJob& job, const RenderJob::Region& region);

  /// What the first pass renders: the region and its neighbours within the filter's reach,
  /// whose errors the second pass reads.
  const RenderJob::Region& firstPassArea() const { return mArea; }
  /// Pixel (x, y)'s first-pass samples (n >= 1).
  void record(int x, int y, const LuminanceMoments& m);
  /// The extra samples pixel (x, y), which holds `have` first-pass samples, takes in the
  /// second pass (0: none); counted into the statistics.
  uint32_t extraSamples(int x, int y, uint32_t have);
  /// samples.adaptive_pixels and samples.adaptive_extra.
  void report(RunStats& stats) const;

 private:
  size_t index(int x, int y) const {
    return static_cast<size_t>(y - mArea.y0) * static_cast<size_t>(mArea.x1 - mArea.x0) +
           static_cast<size_t>(x - mArea.x0);
  }
  const RenderJob& mJob;
  int mReach = 1;  ///< the filter's reach in pixels
  RenderJob::Region mArea;
  std::vector<float> mSigma, mMean;
  std::atomic<uint64_t> mPixels{0}, mExtra{0};
};

}  // namespace radray
