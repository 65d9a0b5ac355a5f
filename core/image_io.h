// Image files for the rest of core: a reader of any format OIIO knows and a one-channel
// float EXR writer, so that only core/image_io.cpp and core/texture.cpp include OIIO.
// (The public writeImage / readImage are radray/image.h's.)
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace radray {

/// An image file opened for reading: its size and channel count at once, its pixels on
/// demand.
class ImageFileReader {
 public:
  /// Opens `path`; ok() is false (and error() says why) when it cannot be opened.
  explicit ImageFileReader(const std::string& path);
  ~ImageFileReader();
  ImageFileReader(const ImageFileReader&) = delete;
  ImageFileReader& operator=(const ImageFileReader&) = delete;

  bool ok() const;
  /// Why the open or the last read failed, as OIIO says it ("" when it gave no reason).
  const std::string& error() const;
  int width() const;
  int height() const;
  int channels() const;
  /// Channels [0, count) of every pixel as float (row 0 the top, channels interleaved);
  /// false, with error(), when the read fails. Closes the file on success.
  bool read(int count, std::vector<float>& pixels);

 private:
  struct Impl;
  std::unique_ptr<Impl> mImpl;
};

/// Writes a one-channel float EXR image of `width` x `height` `values` (row 0 the top)
/// under a temporary name beside `path`, then renames it; false when any step fails
/// (nothing is left behind).
bool writeFloatExr(const std::string& path, int width, int height, const std::vector<float>& values);

}  // namespace radray
