// Film: the image a render accumulates, in one rectangle of the job's image.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "raytrace/integrator.h"

namespace radray {

/// The channels of an image `integrator` renders: R,G,B, its terms' layers, albedo, N, Z.
std::vector<std::string> imageChannels(const Integrator& integrator);

/// Owns the channel layout (imageChannels: R,G,B, each term's layer, albedo, N, Z), the
/// per-pixel sums of the samples and their counts, and the normalisation of the sums to
/// means. Pixels are addressed in the job's image coordinates; `area` is the rectangle
/// held. Any number of threads may add samples at once, to distinct pixels.
class Film {
 public:
  Film(const Integrator& integrator, const RenderJob::Region& area);

  /// Adds one sample to pixel (x, y) and returns its beauty (the sum of its terms); a
  /// sample with a non-finite beauty, normal, albedo or depth adds nothing (nullopt).
  std::optional<Rgb> add(int x, int y, const SampleResult& r);
  /// The samples pixel (x, y) holds so far.
  uint32_t samples(int x, int y) const { return mSamples[index(x, y)]; }
  const RenderJob::Region& area() const { return mArea; }

  /// The means of the samples over `crop` (inside area()); a pixel no sample reached is
  /// black. Leaves the film spent.
  Image resolve(const RenderJob::Region& crop);

 private:
  size_t index(int x, int y) const {
    return static_cast<size_t>(y - mArea.y0) * static_cast<size_t>(mArea.x1 - mArea.x0) +
           static_cast<size_t>(x - mArea.x0);
  }
  RenderJob::Region mArea;
  int mTerms = 0;
  Image mSums;                     ///< the sums over mArea, channels imageChannels()
  std::vector<uint32_t> mSamples;  ///< finite samples per pixel of mArea
};

}  // namespace radray
