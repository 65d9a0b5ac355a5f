// Environment images (lat-long maps, read through core/image_io.h) for environments and
// reflection maps.
#include <algorithm>
#include <cmath>

#include "core/image_io.h"
#include "core/scene_desc.h"

namespace radray {

namespace {

constexpr int kMaxEnvironmentSide = 1 << 15;

}  // namespace

std::shared_ptr<const EnvironmentImage> loadEnvironmentImage(const std::string& path, const SourceLoc& loc) {
  ImageFileReader in(path);
  if (!in.ok()) {
    const std::string reason = in.error().empty() ? std::string("unknown error") : in.error();
    throw SceneError(loc, "cannot read environment image '" + path + "': " + reason, path);
  }
  const int width = in.width();
  const int height = in.height();
  if (width < 1 || height < 1 || width > kMaxEnvironmentSide || height > kMaxEnvironmentSide) {
    throw SceneError(loc,
                     "environment image '" + path + "' must be between 1 x 1 and " +
                         std::to_string(kMaxEnvironmentSide) + " pixels a side, got " +
                         std::to_string(width) + " x " + std::to_string(height),
                     path);
  }
  const int nc = in.channels();
  std::vector<float> pixels;
  if (!in.read(nc, pixels)) {
    throw SceneError(loc, "cannot read environment image '" + path + "': " + in.error(), path);
  }
  auto img = std::make_shared<EnvironmentImage>();
  img->path = path;
  img->width = width;
  img->height = height;
  img->rgb.resize(static_cast<size_t>(width) * height * 3);
  for (size_t i = 0; i < static_cast<size_t>(width) * height; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = pixels[i * nc + std::min(c, nc >= 3 ? c : 0)];
      if (!std::isfinite(v) || v < 0.0f) {
        throw SceneError(loc,
                         "environment image '" + path + "' has a negative or non-finite pixel at (" +
                             std::to_string(i % width) + ", " + std::to_string(i / width) + ")",
                         path);
      }
      img->rgb[i * 3 + c] = v;
    }
  }
  return img;
}

}  // namespace radray
