// A linear float image with named channels: what every method renders into.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace radray {

/// Pixels are stored interleaved, row-major, top row first. Channel names follow
/// OpenEXR: "R","G","B" for the beauty, layers as "layer.R", "N.X", "Z", ...
class Image {
 public:
  Image() = default;
  Image(int width, int height, std::vector<std::string> channelNames);

  int width() const { return mWidth; }
  int height() const { return mHeight; }
  int channels() const { return static_cast<int>(mNames.size()); }
  const std::vector<std::string>& channelNames() const { return mNames; }
  /// Index of a channel by name, or -1.
  int channelIndex(const std::string& name) const;

  float& at(int x, int y, int c) { return mData[(static_cast<size_t>(y) * mWidth + x) * mNames.size() + c]; }
  float at(int x, int y, int c) const {
    return mData[(static_cast<size_t>(y) * mWidth + x) * mNames.size() + c];
  }
  float* pixel(int x, int y) { return &mData[(static_cast<size_t>(y) * mWidth + x) * mNames.size()]; }
  const float* pixel(int x, int y) const {
    return &mData[(static_cast<size_t>(y) * mWidth + x) * mNames.size()];
  }
  std::vector<float>& data() { return mData; }
  const std::vector<float>& data() const { return mData; }

  /// String metadata written into EXR headers (method, spp, seed, ...).
  std::map<std::string, std::string>& metadata() { return mMeta; }
  const std::map<std::string, std::string>& metadata() const { return mMeta; }

 private:
  int mWidth = 0;
  int mHeight = 0;
  std::vector<std::string> mNames;
  std::vector<float> mData;
  std::map<std::string, std::string> mMeta;
};

struct ImageWriteOptions {
  /// PNG only: pixel values are scaled by 2^exposure before the sRGB transfer.
  float exposure = 0.0f;
};

/// Writes by extension: .exr (all channels, 32-bit float, metadata) or .png (the R,G,B
/// channels, sRGB transfer, 8 bits). Writes to a temporary name beside the target and
/// renames, so a failed write never leaves a half-written or truncated file.
/// Throws radray::Error naming the path on failure.
void writeImage(const Image& image, const std::string& path, const ImageWriteOptions& options = {});

/// Reads an EXR (or any OIIO-readable file) as float channels with their names and
/// string metadata. Throws radray::Error naming the path on failure.
Image readImage(const std::string& path);

}  // namespace radray
