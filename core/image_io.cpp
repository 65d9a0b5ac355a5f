// writeImage / readImage through OpenImageIO: EXR (all channels, 32-bit float, metadata) and
// PNG (R,G,B, sRGB, 8 bits), written atomically through a temporary file beside the target;
// and core's own image file reader and float EXR writer (core/image_io.h).
#include "core/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>

#include "core/atomic_file.h"
#include "radray/error.h"
#include "radray/image.h"

namespace radray {
namespace {

namespace fs = std::filesystem;

enum class ImageFormat { Exr, Png };

constexpr const char* kSupportedExtensions = ".exr, .png";
/// Image::metadata() keys are stored as EXR string attributes "radray:<key>".
constexpr std::string_view kMetaPrefix = "radray:";
/// The channel order of the Image, comma-separated: OIIO reorders EXR channels on read
/// (R,G,B,A,Z first, then layers alphabetically), and readImage restores this order.
constexpr const char* kChannelOrderAttr = "radrayChannelOrder";

[[noreturn]] void failWrite(const std::string& path, const std::string& reason) {
  throw Error("cannot write image '" + path + "': " + reason);
}

[[noreturn]] void failRead(const std::string& path, const std::string& reason) {
  throw Error("cannot read image '" + path + "': " + reason);
}

/// OIIO's messages may end in newlines or be empty; one clean line for ours.
std::string cleanReason(std::string reason) {
  while (!reason.empty() && std::isspace(static_cast<unsigned char>(reason.back()))) reason.pop_back();
  std::replace(reason.begin(), reason.end(), '\n', ' ');
  return reason.empty() ? std::string("unknown OpenImageIO error") : reason;
}

std::string lowerExtension(const fs::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

ImageFormat formatFor(const std::string& path, const std::string& ext) {
  if (ext == ".exr") return ImageFormat::Exr;
  if (ext == ".png") return ImageFormat::Png;
  if (ext.empty())
    failWrite(path, std::string("no file extension (supported: ") + kSupportedExtensions + ")");
  failWrite(path, "unsupported extension '" + fs::path(path).extension().string() +
                      "' (supported: " + kSupportedExtensions + ")");
}

/// The image must be non-empty and its pixel buffer must match its size (data() is mutable).
void checkImage(const Image& image, const std::string& path) {
  if (image.width() <= 0 || image.height() <= 0) {
    failWrite(path, "the image is empty (" + std::to_string(image.width()) + "x" +
                        std::to_string(image.height()) + ")");
  }
  if (image.channels() == 0) failWrite(path, "the image has no channels");
  const size_t expected =
      static_cast<size_t>(image.width()) * static_cast<size_t>(image.height()) * image.channels();
  if (image.data().size() != expected) {
    failWrite(path, "the pixel buffer holds " + std::to_string(image.data().size()) + " floats, expected " +
                        std::to_string(expected));
  }
}

/// Indices of R, G, B, or an error naming the missing ones and the ones the image has.
std::array<int, 3> rgbChannels(const Image& image, const std::string& path) {
  const char* names[3] = {"R", "G", "B"};
  std::array<int, 3> index{};
  std::string missing;
  for (int i = 0; i < 3; ++i) {
    index[i] = image.channelIndex(names[i]);
    if (index[i] < 0) missing += (missing.empty() ? "" : ", ") + std::string(names[i]);
  }
  if (!missing.empty()) {
    std::string has;
    for (const std::string& n : image.channelNames()) has += (has.empty() ? "" : ", ") + n;
    failWrite(path, "PNG needs channels R, G, B; the image lacks " + missing + " (it has " + has + ")");
  }
  return index;
}

/// Creates missing parent directories (the CLI writes into out/), failing clearly.
void ensureParentDirectory(const fs::path& parent, const std::string& path) {
  if (parent.empty()) return;  // the current directory
  std::error_code ec;
  const fs::file_status status = fs::status(parent, ec);
  if (fs::is_directory(status)) return;
  if (fs::exists(status)) failWrite(path, "'" + parent.string() + "' exists and is not a directory");
  fs::create_directories(parent, ec);
  if (ec) failWrite(path, "cannot create directory '" + parent.string() + "': " + ec.message());
}

/// Opens `file` with a writer for `formatName`, writes float pixels and closes; "" on success.
/// With `memory`, the writer encodes into it instead and `file` only names the output.
std::string writePixels(const char* formatName, const fs::path& file, const OIIO::ImageSpec& spec,
                        const float* pixels, OIIO::Filesystem::IOProxy* memory = nullptr) {
  auto out = OIIO::ImageOutput::create(formatName, memory);
  if (!out) return cleanReason(OIIO::geterror());
  if (memory && !out->supports("ioproxy")) {
    return std::string("the ") + formatName + " writer cannot encode to memory";
  }
  if (!out->open(file.string(), spec)) return cleanReason(out->geterror());
  const bool wrote = out->write_image(OIIO::TypeFloat, pixels);
  const bool closed = out->close();  // OpenEXR finishes the file on close
  if (!wrote || !closed) return cleanReason(out->geterror());
  return {};
}

/// Writes `bytes` to `file` with every error checked, then flushes it to disk; "" on success.
std::string writeFileBytes(const fs::path& file, const std::vector<unsigned char>& bytes) {
  const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd < 0) return std::string("cannot create the temporary file: ") + std::strerror(errno);
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      return std::string("write failed: ") + std::strerror(err);
    }
    done += static_cast<size_t>(n);
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  if (::close(fd) != 0) return std::string("write failed: ") + std::strerror(errno);
  if (rc != 0 && err != EINVAL && err != EROFS) {  // EINVAL: the filesystem has no fsync
    return std::string("cannot flush the file to disk: ") + std::strerror(err);
  }
  return {};
}

std::string writeExr(const Image& image, const fs::path& file) {
  OIIO::ImageSpec spec(image.width(), image.height(), image.channels(), OIIO::TypeFloat);
  spec.channelnames = image.channelNames();
  spec.alpha_channel = image.channelIndex("A");
  spec.z_channel = image.channelIndex("Z");
  spec.attribute("compression", "zip");
  spec.attribute("oiio:ColorSpace", "Linear");
  std::string order;
  for (const std::string& name : image.channelNames()) order += (order.empty() ? "" : ",") + name;
  spec.attribute(kChannelOrderAttr, order);
  for (const auto& [key, value] : image.metadata()) spec.attribute(std::string(kMetaPrefix) + key, value);
  return writePixels("openexr", file, spec, image.data().data());
}

/// Linear R,G,B * 2^exposure, clamped to [0,1] (NaN -> 0, +inf -> 1), OIIO's linear -> sRGB,
/// then 8 bits (OIIO rounds to nearest when converting float to UINT8).
std::string writePng(const Image& image, const std::array<int, 3>& rgb, float exposure,
                     const fs::path& file) {
  const int w = image.width();
  const int h = image.height();
  const float scale = std::exp2(exposure);
  OIIO::ImageBuf linear(OIIO::ImageSpec(w, h, 3, OIIO::TypeFloat));
  std::vector<float> pixels(static_cast<size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float* src = image.pixel(x, y);
      float* dst = &pixels[(static_cast<size_t>(y) * w + x) * 3];
      for (int c = 0; c < 3; ++c) {
        const float v = src[rgb[c]] * scale;
        dst[c] = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
      }
    }
  }
  if (!linear.set_pixels(OIIO::ROI::All(), OIIO::TypeFloat, pixels.data())) {
    return cleanReason(linear.geterror());
  }
  OIIO::ImageBuf encoded;
  if (!OIIO::ImageBufAlgo::colorconvert(encoded, linear, "linear", "sRGB", /*unpremult=*/false)) {
    return cleanReason(encoded.geterror());
  }
  if (!encoded.get_pixels(OIIO::ROI::All(), OIIO::TypeFloat, pixels.data())) {
    return cleanReason(encoded.geterror());
  }
  // The transfer maps [0,1] into [0,1]; clamp again so nothing odd can reach the file.
  for (float& v : pixels) v = std::isnan(v) ? 0.0f : std::clamp(v, 0.0f, 1.0f);
  OIIO::ImageSpec spec(w, h, 3, OIIO::TypeUInt8);
  spec.attribute("oiio:ColorSpace", "sRGB");
  // OIIO 2.4's PNG writer reports success when the disk refuses its writes (a full disk, a
  // file size limit) and leaves a truncated file; so encode in memory and write it ourselves.
  OIIO::Filesystem::IOVecOutput memory;
  std::string reason = writePixels("png", file, spec, pixels.data(), &memory);
  if (!reason.empty()) return reason;
  return writeFileBytes(file, memory.buffer());
}

/// Flushes the finished temporary to disk before the rename makes it visible, so a crash
/// cannot leave a renamed but empty target. "" on success.
std::string syncFile(const fs::path& file) {
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::string("cannot reopen the temporary file: ") + std::strerror(errno);
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL && err != EROFS) {  // EINVAL: the filesystem has no fsync
    return std::string("cannot flush the file to disk: ") + std::strerror(err);
  }
  return {};
}

}  // namespace

void writeImage(const Image& image, const std::string& path, const ImageWriteOptions& options) {
  const fs::path target(path);
  const std::string ext = lowerExtension(target);
  // Everything that can be checked before touching the disk is checked first.
  const ImageFormat format = formatFor(path, ext);
  checkImage(image, path);
  std::array<int, 3> rgb{};
  if (format == ImageFormat::Png) {
    rgb = rgbChannels(image, path);
    if (!std::isfinite(options.exposure)) {
      failWrite(path, "exposure must be finite (got " + std::to_string(options.exposure) + ")");
    }
  }
  ensureParentDirectory(target.parent_path(), path);

  AtomicFile temp(target, ext);
  std::string reason = format == ImageFormat::Exr ? writeExr(image, temp.path())
                                                  : writePng(image, rgb, options.exposure, temp.path());
  if (reason.empty() && format == ImageFormat::Exr) reason = syncFile(temp.path());  // PNG synced
  if (!reason.empty()) failWrite(path, reason);
  std::error_code ec;
  if (!temp.commit(ec)) failWrite(path, "cannot move the finished file into place: " + ec.message());
}

Image readImage(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (status.type() == fs::file_type::not_found) failRead(path, "no such file");
  if (ec) failRead(path, ec.message());
  if (fs::is_directory(status)) failRead(path, "it is a directory");

  auto in = OIIO::ImageInput::open(path);
  if (!in) failRead(path, cleanReason(OIIO::geterror()));
  const OIIO::ImageSpec spec = in->spec();
  if (spec.deep) failRead(path, "deep images are not supported");
  if (spec.depth > 1) failRead(path, "volume images are not supported");
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) failRead(path, "the image is empty");
  const int w = spec.width;
  const int h = spec.height;
  const int n = spec.nchannels;
  std::vector<float> pixels(static_cast<size_t>(w) * h * n);
  if (!in->read_image(/*subimage=*/0, /*miplevel=*/0, /*chbegin=*/0, /*chend=*/n, OIIO::TypeFloat,
                      pixels.data())) {
    failRead(path, cleanReason(in->geterror()));
  }
  in->close();

  std::vector<std::string> fileNames(spec.channelnames.begin(), spec.channelnames.end());
  fileNames.resize(n);
  // Restore the order the image was written in, if the file records one that matches.
  std::vector<std::string> names = fileNames;
  const std::string order = spec.get_string_attribute(kChannelOrderAttr);
  if (!order.empty()) {
    std::vector<std::string> recorded;
    for (size_t begin = 0;;) {
      const size_t comma = order.find(',', begin);
      recorded.push_back(order.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
    if (std::is_permutation(recorded.begin(), recorded.end(), fileNames.begin(), fileNames.end())) {
      names = std::move(recorded);
    }
  }
  std::vector<int> source(n);  // source[c]: the file channel holding output channel c
  for (int c = 0; c < n; ++c) {
    source[c] = static_cast<int>(std::find(fileNames.begin(), fileNames.end(), names[c]) - fileNames.begin());
  }

  Image image;
  try {
    image = Image(w, h, names);
  } catch (const Error& e) {  // e.g. a file with duplicate or empty channel names
    failRead(path, e.what());
  }
  float* dst = image.data().data();
  for (size_t p = 0; p < static_cast<size_t>(w) * h; ++p) {
    for (int c = 0; c < n; ++c) dst[p * n + c] = pixels[p * n + source[c]];
  }
  for (const OIIO::ParamValue& attr : spec.extra_attribs) {
    const std::string name = attr.name().string();
    if (attr.type() == OIIO::TypeString && name.size() >= kMetaPrefix.size() &&
        name.compare(0, kMetaPrefix.size(), kMetaPrefix) == 0) {
      image.metadata()[name.substr(kMetaPrefix.size())] = spec.get_string_attribute(name);
    }
  }
  return image;
}

struct ImageFileReader::Impl {
  std::unique_ptr<OIIO::ImageInput> in;
  std::string error;
};

ImageFileReader::ImageFileReader(const std::string& path) : mImpl(std::make_unique<Impl>()) {
  mImpl->in = OIIO::ImageInput::open(path);
  if (!mImpl->in) mImpl->error = OIIO::geterror();
}

ImageFileReader::~ImageFileReader() = default;

bool ImageFileReader::ok() const { return mImpl->in != nullptr; }
const std::string& ImageFileReader::error() const { return mImpl->error; }
int ImageFileReader::width() const { return mImpl->in->spec().width; }
int ImageFileReader::height() const { return mImpl->in->spec().height; }
int ImageFileReader::channels() const { return mImpl->in->spec().nchannels; }

bool ImageFileReader::read(int count, std::vector<float>& pixels) {
  const OIIO::ImageSpec& spec = mImpl->in->spec();
  pixels.resize(static_cast<size_t>(spec.width) * spec.height * count);
  if (!mImpl->in->read_image(0, 0, 0, count, OIIO::TypeDesc::FLOAT, pixels.data())) {
    mImpl->error = mImpl->in->geterror();
    return false;
  }
  mImpl->in->close();
  return true;
}

bool writeFloatExr(const std::string& path, int width, int height, const std::vector<float>& values) {
  AtomicFile temp{fs::path(path), ".exr"};
  const std::string tmp = temp.path().string();
  auto out = OIIO::ImageOutput::create(tmp);
  if (!out) {
    (void)OIIO::geterror();
    return false;
  }
  const OIIO::ImageSpec spec(width, height, 1, OIIO::TypeDesc::FLOAT);
  bool ok = out->open(tmp, spec) && out->write_image(OIIO::TypeDesc::FLOAT, values.data());
  ok = out->close() && ok;
  std::error_code ec;
  if (!ok || !temp.commit(ec)) {
    (void)out->geterror();
    return false;
  }
  return true;
}

}  // namespace radray
