// Writes the gallery's texture images with OpenImageIO (generated here: no outside
// images). Build and run from the repository root:
//   g++ -std=c++17 -O2 scenes/gallery/make_textures.cpp -o /tmp/make_textures \
//       -lOpenImageIO -lOpenImageIO_Util && /tmp/make_textures scenes/gallery/textures
// Colour maps are 8-bit sRGB PNGs (radray decodes them to linear); the bump map is an
// 8-bit grey PNG read as data; the reflection map is a half-float lat-long EXR (linear
// radiance, Mitsuba's lat-long convention: row 0 is the zenith, the centre column +z).
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

double linearToSrgb(double c) {
  c = std::clamp(c, 0.0, 1.0);
  return c <= 0.0031308 ? 12.92 * c : 1.055 * std::pow(c, 1.0 / 2.4) - 0.055;
}

/// `type`: the file's pixel type; `bufType`: the type of `px`.
bool write(const std::string& path, int w, int h, int nc, OIIO::TypeDesc type, const void* px,
           OIIO::TypeDesc bufType = OIIO::TypeDesc::UNKNOWN) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return false;
  if (bufType == OIIO::TypeDesc::UNKNOWN) bufType = type;
  OIIO::ImageSpec spec(w, h, nc, type);
  if (path.size() > 4 && path.substr(path.size() - 4) == ".exr") spec.attribute("compression", "zip");
  if (!out->open(path, spec) || !out->write_image(bufType, px)) {
    std::fprintf(stderr, "%s: %s\n", path.c_str(), out->geterror().c_str());
    return false;
  }
  return out->close();
}

/// 8-bit sRGB image from linear RGB pixels.
bool writeSrgb(const std::string& path, int w, int h, const std::vector<double>& rgb) {
  std::vector<unsigned char> px(rgb.size());
  for (size_t i = 0; i < rgb.size(); ++i)
    px[i] = static_cast<unsigned char>(std::lround(255.0 * linearToSrgb(rgb[i])));
  return write(path, w, h, 3, OIIO::TypeDesc::UINT8, px.data());
}

/// A smooth value-noise in [0, 1], periodic with period `p` cells.
double noise(double x, double y, int p, unsigned seed) {
  auto hash = [&](int i, int j) {
    unsigned h = static_cast<unsigned>(((i % p) + p) % p) * 73856093u ^
                 static_cast<unsigned>(((j % p) + p) % p) * 19349663u ^ seed * 83492791u;
    h ^= h >> 13;
    h *= 0x5bd1e995u;
    h ^= h >> 15;
    return (h & 0xffffu) / 65535.0;
  };
  const int i = static_cast<int>(std::floor(x)), j = static_cast<int>(std::floor(y));
  const double fx = x - i, fy = y - j;
  const double sx = fx * fx * (3 - 2 * fx), sy = fy * fy * (3 - 2 * fy);
  const double a = hash(i, j), b = hash(i + 1, j), c = hash(i, j + 1), d = hash(i + 1, j + 1);
  return (a + (b - a) * sx) + ((c + (d - c) * sx) - (a + (b - a) * sx)) * sy;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  bool ok = true;

  // Floor: an 8 x 8 checker of cream and slate tiles with thin dark grout.
  {
    const int n = 256;
    std::vector<double> rgb(n * n * 3);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const int tx = x / 32, ty = y / 32;
        const bool grout = x % 32 == 0 || y % 32 == 0;
        const double cream[3] = {0.72, 0.62, 0.46}, slate[3] = {0.16, 0.19, 0.24}, g[3] = {0.05, 0.05, 0.05};
        const double* c = grout ? g : ((tx + ty) % 2 ? slate : cream);
        for (int k = 0; k < 3; ++k) rgb[(y * n + x) * 3 + k] = c[k];
      }
    ok = writeSrgb(dir + "/checker.png", n, n, rgb) && ok;
  }

  // A marbled "planet" for the textured sphere: bands in u warped by noise.
  {
    const int w = 256, h = 128;
    std::vector<double> rgb(w * h * 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double u = (x + 0.5) / w, v = (y + 0.5) / h;
        double t = 0.0, amp = 1.0, freq = 4.0;
        for (int o = 0; o < 4; ++o, amp *= 0.5, freq *= 2.0)
          t += amp * noise(u * freq, v * freq * 0.5, static_cast<int>(freq), 7 + o);
        const double band = 0.5 + 0.5 * std::sin(2 * kPi * (6.0 * v + 1.5 * t));
        const double a[3] = {0.05, 0.18, 0.55}, b[3] = {0.85, 0.55, 0.12};
        for (int k = 0; k < 3; ++k) rgb[(y * w + x) * 3 + k] = a[k] + (b[k] - a[k]) * band;
      }
    ok = writeSrgb(dir + "/planet.png", w, h, rgb) && ok;
  }

  // Bump: bricks (height 1) in mortar grooves (height 0), bevelled edges, a little noise.
  {
    const int n = 256;
    std::vector<unsigned char> px(n * n);
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const int row = y / 32;
        const int xs = (x + (row % 2) * 32) % n;
        const double bx = std::min(xs % 64, 63 - xs % 64) / 4.0, by = std::min(y % 32, 31 - y % 32) / 4.0;
        const double edge = std::clamp(std::min(bx, by) - 0.5, 0.0, 1.0);
        const double hgt = edge * (0.85 + 0.15 * noise(x / 16.0, y / 16.0, n / 16, 3));
        px[y * n + x] = static_cast<unsigned char>(std::lround(255.0 * hgt));
      }
    ok = write(dir + "/bricks_height.png", n, n, 1, OIIO::TypeDesc::UINT8, px.data()) && ok;
  }

  // Reflection map: a sunset sky over a dark ground with a lit grid, lat-long.
  {
    const int w = 256, h = 128;
    std::vector<float> rgb(w * h * 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double theta = kPi * (y + 0.5) / h, phi = 2 * kPi * (x + 0.5) / w;
        const double up = std::cos(theta);  // d.y
        double c[3];
        if (up > 0.0) {
          const double t = std::pow(up, 0.4);
          const double horizon[3] = {2.2, 0.9, 0.3}, zenith[3] = {0.15, 0.3, 0.9};
          for (int k = 0; k < 3; ++k) c[k] = horizon[k] + (zenith[k] - horizon[k]) * t;
          // The sun, low above the horizon toward u = 0.5 (+z).
          const double dx = (phi - kPi) * std::sin(theta), dy = theta - 1.35;
          const double sun = std::exp(-(dx * dx + dy * dy) / 0.004);
          for (int k = 0; k < 3; ++k) c[k] += 30.0 * sun * (k == 0 ? 1.0 : k == 1 ? 0.8 : 0.5);
        } else {
          const double g = 0.04 + 0.03 * std::pow(-up, 0.5);
          const double gu = std::fmod(phi / (2 * kPi) * 32.0, 1.0), gv = std::fmod(theta / kPi * 32.0, 1.0);
          const bool line = gu < 0.06 || gv < 0.06;
          c[0] = line ? 0.6 : g;
          c[1] = line ? 0.9 : g * 1.3;
          c[2] = line ? 1.2 : g;
        }
        for (int k = 0; k < 3; ++k) rgb[(y * w + x) * 3 + k] = static_cast<float>(c[k]);
      }
    ok = write(dir + "/sunset_latlong.exr", w, h, 3, OIIO::TypeDesc::HALF, rgb.data(),
               OIIO::TypeDesc::FLOAT) &&
         ok;
  }
  if (!ok) std::fprintf(stderr, "make_textures: failed (%s)\n", OIIO::geterror().c_str());
  return ok ? 0 : 1;
}
