#include "raytrace/film.h"

#include <algorithm>
#include <cmath>

namespace radray {

std::vector<std::string> imageChannels(const Integrator& integrator) {
  std::vector<std::string> channels = {"R", "G", "B"};
  for (const auto& t : integrator.termNames())
    for (const char* c : {".R", ".G", ".B"}) channels.push_back(t + c);
  for (const char* c : {"albedo.R", "albedo.G", "albedo.B", "N.X", "N.Y", "N.Z", "Z"}) channels.push_back(c);
  return channels;
}

Film::Film(const Integrator& integrator, const RenderJob::Region& area)
    : mArea(area),
      mTerms(static_cast<int>(integrator.termNames().size())),
      mSums(area.x1 - area.x0, area.y1 - area.y0, imageChannels(integrator)),
      mSamples(static_cast<size_t>(area.x1 - area.x0) * static_cast<size_t>(area.y1 - area.y0), 0) {}

std::optional<Rgb> Film::add(int x, int y, const SampleResult& r) {
  const Rgb b = r.beauty(mTerms);
  if (!isFinite(b) || !isFinite(r.normal) || !isFinite(r.albedo) || !std::isfinite(r.depth))
    return std::nullopt;
  ++mSamples[index(x, y)];
  float* acc = mSums.pixel(x - mArea.x0, y - mArea.y0);
  int c = 0;
  acc[c++] += b.x;
  acc[c++] += b.y;
  acc[c++] += b.z;
  for (int t = 0; t < mTerms; ++t) {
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
  return b;
}

Image Film::resolve(const RenderJob::Region& crop) {
  const int pw = mArea.x1 - mArea.x0, ph = mArea.y1 - mArea.y0;
  const int nc = mSums.channels();
  for (int y = 0; y < ph; ++y)
    for (int x = 0; x < pw; ++x) {
      float* px = mSums.pixel(x, y);
      const uint32_t g = mSamples[static_cast<size_t>(y) * pw + x];
      const float inv = g > 0 ? 1.0f / static_cast<float>(g) : 0.0f;
      for (int c = 0; c < nc; ++c) px[c] *= inv;
    }
  if (crop.x0 == mArea.x0 && crop.y0 == mArea.y0 && crop.x1 == mArea.x1 && crop.y1 == mArea.y1)
    return std::move(mSums);
  Image cropped(crop.x1 - crop.x0, crop.y1 - crop.y0, mSums.channelNames());
  for (int y = crop.y0; y < crop.y1; ++y)
    std::copy_n(mSums.pixel(crop.x0 - mArea.x0, y - mArea.y0), static_cast<size_t>(crop.x1 - crop.x0) * nc,
                cropped.pixel(0, y - crop.y0));
  return cropped;
}

}  // namespace radray
