// Image and image I/O: EXR round trips, PNG sRGB encoding, errors, atomic writes.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "radray/error.h"
#include "radray/image.h"

namespace fs = std::filesystem;
using radray::Image;

namespace {

/// A fresh directory under the system temp directory, removed at the end of the test.
class ImageIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    mDir = fs::temp_directory_path() / ("radray-image-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(mDir);
    fs::create_directories(mDir);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(mDir, ec);
  }
  std::string path(const std::string& name) const { return (mDir / name).string(); }
  fs::path mDir;
};

/// The message of the radray::Error thrown by f, or "<no exception>".
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const radray::Error& e) {
    return e.what();
  }
  return "<no exception>";
}

/// Every entry below dir whose name contains ".tmp".
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().filename().string().find(".tmp") != std::string::npos) found.push_back(entry.path());
  }
  return found;
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// Whether `path` holds exactly `expected`; on failure says only the size (files may be binary).
::testing::AssertionResult fileHolds(const std::string& path, const std::string& expected) {
  const std::string bytes = readBytes(path);
  if (bytes == expected) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << path << " holds " << bytes.size() << " other bytes, not \"" << expected << "\"";
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

uint32_t bitsOf(float v) {
  uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// The 8-bit sRGB code of a linear value, from the sRGB formula (IEC 61966-2-1), clamped.
int srgbCode(double linear) {
  const double l = std::clamp(linear, 0.0, 1.0);
  const double v = l <= 0.0031308 ? 12.92 * l : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
  return static_cast<int>(std::lround(v * 255.0));
}

/// The header of a single-part EXR file, parsed by hand so the test checks the file itself.
struct ExrHeader {
  std::map<std::string, int> channelTypes;  // name -> pixel type (0 UINT, 1 HALF, 2 FLOAT)
  int compression = -1;                     // 3 = ZIP_COMPRESSION (16 scanlines per block)
  std::map<std::string, std::string> strings;
};

ExrHeader parseExrHeader(const std::string& bytes) {
  ExrHeader header;
  size_t pos = 8;  // magic + version
  EXPECT_EQ(bytes.substr(0, 4), std::string("\x76\x2f\x31\x01", 4));
  auto readString = [&] {
    const size_t end = bytes.find('\0', pos);
    std::string s = bytes.substr(pos, end - pos);
    pos = end + 1;
    return s;
  };
  auto readInt = [&](size_t at) {
    int32_t v;
    std::memcpy(&v, bytes.data() + at, 4);
    return v;
  };
  while (pos < bytes.size() && bytes[pos] != '\0') {
    const std::string name = readString();
    const std::string type = readString();
    const int32_t size = readInt(pos);
    pos += 4;
    const size_t value = pos;
    if (type == "chlist") {
      size_t p = value;
      while (bytes[p] != '\0') {
        const size_t end = bytes.find('\0', p);
        const std::string channel = bytes.substr(p, end - p);
        header.channelTypes[channel] = readInt(end + 1);
        p = end + 1 + 16;  // pixel type, pLinear + reserved, x and y sampling
      }
    } else if (type == "compression") {
      header.compression = static_cast<unsigned char>(bytes[value]);
    } else if (type == "string") {
      header.strings[name] = bytes.substr(value, size);
    }
    pos = value + size;
  }
  return header;
}

/// An image with the renderer's usual layers, in a non-alphabetical order, and awkward values.
Image layeredImage() {
  Image image(5, 3,
              {"R", "G", "B", "albedo.R", "albedo.G", "albedo.B", "N.X", "N.Y", "N.Z", "Z", "direct.R"});
  const float odd[] = {1e-8f,   1e6f, 0.123456789f, -0.0f, -3.5f, 1e-40f /* denormal */,
                       3.4e38f, 0.1f, 1.0f / 3.0f,  7.0f};
  for (size_t i = 0; i < image.data().size(); ++i) {
    image.data()[i] = odd[i % std::size(odd)] * (1.0f + static_cast<float>(i) * 1e-3f);
  }
  image.metadata()["method"] = "hybrid";
  image.metadata()["spp"] = "64";
  image.metadata()["scene"] = "scenes/cornell box.json";
  image.metadata()["long"] = std::string(1000, 'x');
  return image;
}

}  // namespace

TEST(Image, ConstructorZeroFillsAndIndexesChannels) {
  Image image(4, 2, {"R", "G", "B", "Z"});
  EXPECT_EQ(image.width(), 4);
  EXPECT_EQ(image.height(), 2);
  EXPECT_EQ(image.channels(), 4);
  ASSERT_EQ(image.data().size(), 4u * 2u * 4u);
  for (float v : image.data()) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(image.channelIndex("R"), 0);
  EXPECT_EQ(image.channelIndex("Z"), 3);
  EXPECT_EQ(image.channelIndex("A"), -1);
  EXPECT_EQ(image.channelIndex("r"), -1);
  image.at(3, 1, 2) = 5.0f;
  EXPECT_EQ(image.data()[(1 * 4 + 3) * 4 + 2], 5.0f);
  EXPECT_EQ(Image().channelIndex("R"), -1);
}

TEST(Image, ConstructorRejectsBadSizesAndNames) {
  EXPECT_EQ(errorOf([] { Image(-1, 2, {"R"}); }), "invalid image size -1x2");
  EXPECT_EQ(errorOf([] { Image(2, 2, {"R", "G", "R"}); }), "duplicate image channel name 'R'");
  EXPECT_EQ(errorOf([] { Image(2, 2, {"R", ""}); }), "invalid image channel name: empty");
}

TEST_F(ImageIoTest, ExrRoundTripIsBitExactWithChannelOrderAndMetadata) {
  const Image image = layeredImage();
  const std::string file = path("layers.exr");
  radray::writeImage(image, file);
  const Image back = radray::readImage(file);
  EXPECT_EQ(back.width(), image.width());
  EXPECT_EQ(back.height(), image.height());
  EXPECT_EQ(back.channelNames(), image.channelNames());  // OIIO sorts on read; the order is restored
  ASSERT_EQ(back.data().size(), image.data().size());
  for (size_t i = 0; i < image.data().size(); ++i) {
    ASSERT_EQ(bitsOf(back.data()[i]), bitsOf(image.data()[i])) << "float " << i;
  }
  EXPECT_EQ(back.metadata(), image.metadata());
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, ExrFileHasFloatChannelsZipAndPrefixedMetadata) {
  const Image image = layeredImage();
  const std::string file = path("layers.exr");
  radray::writeImage(image, file);
  const ExrHeader header = parseExrHeader(readBytes(file));
  ASSERT_EQ(header.channelTypes.size(), image.channelNames().size());
  for (const std::string& name : image.channelNames()) {
    ASSERT_EQ(header.channelTypes.count(name), 1u) << name;
    EXPECT_EQ(header.channelTypes.at(name), 2) << name << " is not 32-bit float";
  }
  EXPECT_EQ(header.compression, 3);  // ZIP
  EXPECT_EQ(header.strings.at("radray:method"), "hybrid");
  EXPECT_EQ(header.strings.at("radray:spp"), "64");
  EXPECT_EQ(header.strings.count("method"), 0u);
}

TEST_F(ImageIoTest, ExrExtensionIsCaseInsensitiveAndOverwrites) {
  const std::string file = path("upper.EXR");
  Image a(2, 2, {"Z"});
  a.at(1, 1, 0) = 42.0f;
  radray::writeImage(a, file);
  Image b(3, 1, {"R", "G", "B"});
  b.at(2, 0, 1) = 0.25f;
  radray::writeImage(b, file);  // replaces the previous file
  const Image back = radray::readImage(file);
  EXPECT_EQ(back.channelNames(), b.channelNames());
  EXPECT_EQ(back.at(2, 0, 1), 0.25f);
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, PngEncodesLinearValuesWithTheSrgbTransfer) {
  // Channels out of order and an extra one: the writer must pick R, G, B by name.
  const float values[] = {0.0f, 1.0f, 0.5f, 0.0031308f, 0.18f, 0.002f, 0.9f, 2.0f, -0.5f};
  const int n = static_cast<int>(std::size(values));
  Image image(n, 2, {"B", "Z", "G", "R"});
  for (int x = 0; x < n; ++x) {
    for (int y = 0; y < 2; ++y) {
      image.at(x, y, image.channelIndex("R")) = values[x];
      image.at(x, y, image.channelIndex("G")) = y == 0 ? 0.0f : values[x];
      image.at(x, y, image.channelIndex("B")) = 1.0f;
      image.at(x, y, image.channelIndex("Z")) = 1000.0f;
    }
  }
  const std::string file = path("srgb.png");
  radray::writeImage(image, file);
  const Image back = radray::readImage(file);
  ASSERT_EQ(back.channelNames(), (std::vector<std::string>{"R", "G", "B"}));
  ASSERT_EQ(back.width(), n);
  // The formula's codes, and the ones the brief names explicitly.
  EXPECT_EQ(srgbCode(0.0), 0);
  EXPECT_EQ(srgbCode(1.0), 255);
  EXPECT_EQ(srgbCode(0.5), 188);
  EXPECT_EQ(srgbCode(0.18), 118);
  EXPECT_EQ(srgbCode(0.0031308), 10);
  for (int x = 0; x < n; ++x) {
    const int code = srgbCode(values[x]);
    EXPECT_EQ(std::lround(back.at(x, 0, 0) * 255.0f), code) << "linear " << values[x];
    EXPECT_EQ(std::lround(back.at(x, 0, 1) * 255.0f), 0);
    EXPECT_EQ(std::lround(back.at(x, 1, 1) * 255.0f), code) << "linear " << values[x];
    EXPECT_EQ(std::lround(back.at(x, 0, 2) * 255.0f), 255);
  }
  EXPECT_EQ(std::lround(back.at(7, 0, 0) * 255.0f), 255);  // 2.0 clamps
  EXPECT_EQ(std::lround(back.at(8, 0, 0) * 255.0f), 0);    // negative clamps
}

TEST_F(ImageIoTest, PngExposureScalesByPowersOfTwoBeforeEncoding) {
  const float values[] = {0.09f, 0.25f, 0.6f, 0.001f};
  Image image(4, 1, {"R", "G", "B"});
  for (int x = 0; x < 4; ++x) {
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = values[x];
  }
  const std::string up = path("up.png");
  const std::string down = path("down.png");
  radray::writeImage(image, up, {.exposure = 1.0f});
  radray::writeImage(image, down, {.exposure = -1.0f});
  const Image backUp = radray::readImage(up);
  const Image backDown = radray::readImage(down);
  for (int x = 0; x < 4; ++x) {
    EXPECT_EQ(std::lround(backUp.at(x, 0, 0) * 255.0f), srgbCode(2.0 * values[x])) << values[x];
    EXPECT_EQ(std::lround(backDown.at(x, 0, 2) * 255.0f), srgbCode(0.5 * values[x])) << values[x];
  }
  EXPECT_EQ(std::lround(backUp.at(0, 0, 0) * 255.0f), 118);  // 0.09 * 2 = 0.18
  EXPECT_EQ(std::lround(backUp.at(1, 0, 0) * 255.0f), 188);  // 0.25 * 2 = 0.5
  EXPECT_EQ(std::lround(backUp.at(2, 0, 0) * 255.0f), 255);  // 1.2 clamps
  EXPECT_EQ(errorOf([&] { radray::writeImage(image, up, {.exposure = NAN}); }),
            "cannot write image '" + up + "': exposure must be finite (got nan)");
}

TEST_F(ImageIoTest, PngMapsNonFiniteValuesToBlackOrWhite) {
  const float inf = std::numeric_limits<float>::infinity();
  const float values[] = {std::numeric_limits<float>::quiet_NaN(), inf, -inf};
  const int expected[] = {0, 255, 0};
  Image image(3, 1, {"R", "G", "B"});
  for (int x = 0; x < 3; ++x) {
    for (int c = 0; c < 3; ++c) image.at(x, 0, c) = values[x];
  }
  const std::string file = path("nonfinite.png");
  radray::writeImage(image, file, {.exposure = 3.0f});
  const Image back = radray::readImage(file);
  for (int x = 0; x < 3; ++x) {
    for (int c = 0; c < 3; ++c) EXPECT_EQ(std::lround(back.at(x, 0, c) * 255.0f), expected[x]) << x;
  }
}

TEST_F(ImageIoTest, PngWithoutRgbIsAnErrorAndLeavesTheTargetUntouched) {
  Image image(2, 2, {"R", "Z"});
  const std::string fresh = (mDir / "missing" / "dir" / "x.png").string();
  EXPECT_EQ(
      errorOf([&] { radray::writeImage(image, fresh); }),
      "cannot write image '" + fresh + "': PNG needs channels R, G, B; the image lacks G, B (it has R, Z)");
  EXPECT_FALSE(fs::exists(mDir / "missing"));  // checked before any directory is made

  const std::string existing = path("existing.png");
  writeBytes(existing, "previous contents");
  EXPECT_EQ(errorOf([&] {
              radray::writeImage(Image(2, 2, {"N.X", "N.Y", "N.Z"}), existing);
            }),
            "cannot write image '" + existing +
                "': PNG needs channels R, G, B; the image lacks R, G, B (it has N.X, N.Y, N.Z)");
  EXPECT_TRUE(fileHolds(existing, "previous contents"));
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, UnsupportedExtensionsAreErrorsListingTheSupportedOnes) {
  const Image image(2, 2, {"R", "G", "B"});
  const std::string jpg = path("x.jpg");
  EXPECT_EQ(errorOf([&] { radray::writeImage(image, jpg); }),
            "cannot write image '" + jpg + "': unsupported extension '.jpg' (supported: .exr, .png)");
  const std::string bare = path("x");
  EXPECT_EQ(errorOf([&] { radray::writeImage(image, bare); }),
            "cannot write image '" + bare + "': no file extension (supported: .exr, .png)");
  EXPECT_FALSE(fs::exists(jpg));
  EXPECT_FALSE(fs::exists(bare));
}

TEST_F(ImageIoTest, InvalidImagesAreErrors) {
  const std::string file = path("x.exr");
  EXPECT_EQ(errorOf([&] { radray::writeImage(Image(), file); }),
            "cannot write image '" + file + "': the image is empty (0x0)");
  EXPECT_EQ(errorOf([&] { radray::writeImage(Image(2, 2, {}), file); }),
            "cannot write image '" + file + "': the image has no channels");
  Image truncated(2, 2, {"R", "G", "B"});
  truncated.data().resize(5);
  EXPECT_EQ(errorOf([&] { radray::writeImage(truncated, file); }),
            "cannot write image '" + file + "': the pixel buffer holds 5 floats, expected 12");
  EXPECT_FALSE(fs::exists(file));
}

TEST_F(ImageIoTest, CreatesMissingParentDirectories) {
  Image image(2, 1, {"R", "G", "B"});
  image.at(1, 0, 2) = 0.75f;
  const std::string file = (mDir / "out" / "deeper" / "x.exr").string();
  radray::writeImage(image, file);
  EXPECT_EQ(radray::readImage(file).at(1, 0, 2), 0.75f);
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, UnwritableLocationsAreErrorsAndLeaveNoTemporary) {
  const Image image(2, 2, {"R", "G", "B"});
  const std::string regular = path("file.txt");
  writeBytes(regular, "not a directory");

  const std::string inFile = regular + "/x.exr";
  EXPECT_EQ(errorOf([&] { radray::writeImage(image, inFile); }),
            "cannot write image '" + inFile + "': '" + regular + "' exists and is not a directory");

  const std::string below = regular + "/sub/x.png";
  const std::string prefix =
      "cannot write image '" + below + "': cannot create directory '" + regular + "/sub': ";
  const std::string message = errorOf([&] { radray::writeImage(image, below); });
  EXPECT_EQ(message.substr(0, prefix.size()), prefix) << message;
  EXPECT_GT(message.size(), prefix.size());  // the system's reason follows

  EXPECT_TRUE(fileHolds(regular, "not a directory"));
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, FailedRenameLeavesNoTemporaryAndTheTargetUntouched) {
  // The target is an existing directory: the temporary is written, the rename fails.
  const std::string target = path("taken.exr");
  fs::create_directory(target);
  writeBytes(target + "/keep", "inside");
  const std::string prefix =
      "cannot write image '" + target + "': cannot move the finished file into place: ";
  const std::string message = errorOf([&] { radray::writeImage(Image(2, 2, {"R", "G", "B"}), target); });
  EXPECT_EQ(message.substr(0, prefix.size()), prefix) << message;
  EXPECT_GT(message.size(), prefix.size());
  EXPECT_TRUE(fs::is_directory(target));
  EXPECT_TRUE(fileHolds(target + "/keep", "inside"));
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, DiskErrorsWhileEncodingKeepTheOldTargetAndRemoveTheTemporary) {
  Image image(256, 256, {"R", "G", "B", "Z"});
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> uniform(0.0f, 1.0f);
  for (float& v : image.data()) v = uniform(rng);  // incompressible: both files exceed 64 KiB
  const std::string exr = path("big.exr");
  const std::string png = path("big.png");
  writeBytes(exr, "previous exr");
  writeBytes(png, "previous png");

  // A file size limit makes the kernel refuse writes past 64 KiB (EFBIG), like a full disk.
  // Nothing else may write a file while it is in force, so the checks come after it is lifted.
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  if (saved.rlim_max != RLIM_INFINITY && saved.rlim_max < 65536) GTEST_SKIP() << "file size limit too low";
  std::string exrMessage;
  std::string pngMessage;
  {
    struct Restore {  // lifts the limit even if a write throws something unexpected
      rlimit limit;
      void (*handler)(int);
      ~Restore() {
        ::setrlimit(RLIMIT_FSIZE, &limit);
        std::signal(SIGXFSZ, handler);
      }
    } restore{saved, std::signal(SIGXFSZ, SIG_IGN)};
    rlimit limited = saved;
    limited.rlim_cur = 65536;
    ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &limited), 0);
    exrMessage = errorOf([&] { radray::writeImage(image, exr); });
    pngMessage = errorOf([&] { radray::writeImage(image, png); });
  }

  const std::string exrPrefix = "cannot write image '" + exr + "': ";
  EXPECT_EQ(exrMessage.substr(0, exrPrefix.size()), exrPrefix) << exrMessage;
  EXPECT_GT(exrMessage.size(), exrPrefix.size());
  EXPECT_EQ(pngMessage, "cannot write image '" + png + "': write failed: " + std::strerror(EFBIG));
  EXPECT_TRUE(fileHolds(exr, "previous exr"));
  EXPECT_TRUE(fileHolds(png, "previous png"));
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, ConcurrentWritesOfOneTargetLeaveOneCompleteImage) {
  const std::string shared = path("shared.exr");
  constexpr int kThreads = 6;
  constexpr int kWrites = 4;
  std::atomic<int> failures{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&, t] {
      Image image(16, 16, {"R", "G", "B"});
      for (float& v : image.data()) v = static_cast<float>(t);
      image.metadata()["writer"] = std::to_string(t);
      for (int i = 0; i < kWrites; ++i) {
        try {
          radray::writeImage(image, shared);
          radray::writeImage(image, path("own-" + std::to_string(t) + ".png"));
        } catch (const radray::Error&) {
          ++failures;
        }
      }
    });
  }
  for (auto& thread : threads) thread.join();
  EXPECT_EQ(failures.load(), 0);
  const Image back = radray::readImage(shared);
  const int writer = std::stoi(back.metadata().at("writer"));
  for (float v : back.data()) ASSERT_EQ(v, static_cast<float>(writer));  // not a mix of writers
  for (int t = 0; t < kThreads; ++t) EXPECT_TRUE(fs::exists(path("own-" + std::to_string(t) + ".png")));
  EXPECT_TRUE(temporaries(mDir).empty());
}

TEST_F(ImageIoTest, ReadErrorsNameThePath) {
  const std::string missing = path("missing.exr");
  EXPECT_EQ(errorOf([&] { radray::readImage(missing); }),
            "cannot read image '" + missing + "': no such file");

  EXPECT_EQ(errorOf([&] { radray::readImage(mDir.string()); }),
            "cannot read image '" + mDir.string() + "': it is a directory");

  const std::string garbage = path("garbage.exr");
  writeBytes(garbage, "this is not an image");
  const std::string prefix = "cannot read image '" + garbage + "': ";
  const std::string message = errorOf([&] { radray::readImage(garbage); });
  EXPECT_EQ(message.substr(0, prefix.size()), prefix) << message;
  EXPECT_GT(message.size(), prefix.size());
}
