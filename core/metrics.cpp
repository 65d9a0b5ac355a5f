#include "core/metrics.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "radray/error.h"

namespace radray {

namespace {

struct RgbChannels {
  int r, g, b;
};

RgbChannels rgbOf(const Image& img, const char* what) {
  const RgbChannels c{img.channelIndex("R"), img.channelIndex("G"), img.channelIndex("B")};
  if (c.r < 0 || c.g < 0 || c.b < 0)
    throw Error(std::string("image metrics: the ") + what + " has no R, G, B channels");
  return c;
}

void checkSizes(const Image& x, const Image& ref) {
  if (x.width() != ref.width() || x.height() != ref.height())
    throw Error("image metrics: image is " + std::to_string(x.width()) + "x" + std::to_string(x.height()) +
                " but the reference is " + std::to_string(ref.width()) + "x" + std::to_string(ref.height()));
  if (x.width() <= 0 || x.height() <= 0) throw Error("image metrics: empty image");
}

/// Sum over pixels and channels of g(x, r), with the mean over the pixel count * 3.
template <class F>
double meanOverRgb(const Image& x, const Image& ref, F g) {
  checkSizes(x, ref);
  const RgbChannels cx = rgbOf(x, "image"), cr = rgbOf(ref, "reference");
  double sum = 0.0;
  for (int y = 0; y < x.height(); ++y)
    for (int i = 0; i < x.width(); ++i) {
      sum += g(x.at(i, y, cx.r), ref.at(i, y, cr.r));
      sum += g(x.at(i, y, cx.g), ref.at(i, y, cr.g));
      sum += g(x.at(i, y, cx.b), ref.at(i, y, cr.b));
    }
  return sum / (3.0 * x.width() * x.height());
}

double relTerm(double x, double r) { return (x - r) * (x - r) / (r * r + kRelMseEpsilon); }

std::vector<double> lumaOf(const Image& img, const RgbChannels& c) {
  std::vector<double> y(static_cast<size_t>(img.width()) * img.height());
  for (int j = 0; j < img.height(); ++j)
    for (int i = 0; i < img.width(); ++i)
      y[static_cast<size_t>(j) * img.width() + i] =
          0.2126 * img.at(i, j, c.r) + 0.7152 * img.at(i, j, c.g) + 0.0722 * img.at(i, j, c.b);
  return y;
}

}  // namespace

double relMse(const Image& x, const Image& ref) { return meanOverRgb(x, ref, relTerm); }

double rmse(const Image& x, const Image& ref) {
  return std::sqrt(meanOverRgb(x, ref, [](double a, double b) { return (a - b) * (a - b); }));
}

double ssim(const Image& x, const Image& ref) {
  checkSizes(x, ref);
  const int w = x.width(), h = x.height();
  const std::vector<double> a = lumaOf(x, rgbOf(x, "image")), b = lumaOf(ref, rgbOf(ref, "reference"));
  // Window: 11 x 11 Gaussian, sigma 1.5, or the largest odd size that fits.
  int size = std::min({11, w, h});
  if (size % 2 == 0) --size;
  const int half = size / 2;
  std::vector<double> g1(static_cast<size_t>(size));
  double gs = 0.0;
  for (int k = -half; k <= half; ++k) gs += g1[k + half] = std::exp(-(k * k) / (2.0 * 1.5 * 1.5));
  for (double& v : g1) v /= gs;  // separable: the 2D weights g1[i] g1[j] sum to 1
  constexpr double kC1 = 0.01 * 0.01, kC2 = 0.03 * 0.03;
  double sum = 0.0;
  int count = 0;
  for (int cy = half; cy < h - half; ++cy)
    for (int cx = half; cx < w - half; ++cx) {
      double ma = 0, mb = 0, saa = 0, sbb = 0, sab = 0;
      for (int j = -half; j <= half; ++j)
        for (int i = -half; i <= half; ++i) {
          const double wt = g1[i + half] * g1[j + half];
          const size_t p = static_cast<size_t>(cy + j) * w + (cx + i);
          ma += wt * a[p];
          mb += wt * b[p];
          saa += wt * a[p] * a[p];
          sbb += wt * b[p] * b[p];
          sab += wt * a[p] * b[p];
        }
      const double va = saa - ma * ma, vb = sbb - mb * mb, cab = sab - ma * mb;
      sum += ((2 * ma * mb + kC1) * (2 * cab + kC2)) / ((ma * ma + mb * mb + kC1) * (va + vb + kC2));
      ++count;
    }
  return sum / count;
}

ImageMetrics compareImages(const Image& x, const Image& ref) {
  ImageMetrics m;
  m.relMse = relMse(x, ref);
  m.rmse = rmse(x, ref);
  m.ssim = ssim(x, ref);
  return m;
}

Image relMseMap(const Image& x, const Image& ref) {
  checkSizes(x, ref);
  const RgbChannels cx = rgbOf(x, "image"), cr = rgbOf(ref, "reference");
  Image map(x.width(), x.height(), {"relMSE"});
  for (int y = 0; y < x.height(); ++y)
    for (int i = 0; i < x.width(); ++i)
      map.at(i, y, 0) = static_cast<float>((relTerm(x.at(i, y, cx.r), ref.at(i, y, cr.r)) +
                                            relTerm(x.at(i, y, cx.g), ref.at(i, y, cr.g)) +
                                            relTerm(x.at(i, y, cx.b), ref.at(i, y, cr.b))) /
                                           3.0);
  return map;
}

}  // namespace radray
