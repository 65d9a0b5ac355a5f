// relMSE, RMSE and SSIM of images against a reference, from core/metrics (the one
// implementation tests and `radray compare` use), for images radray did not render:
// bench/cycles/ measures Blender Cycles' EXRs with it.
//
//   bench_image_metrics REF.exr IMAGE.exr [IMAGE.exr ...]
//     prints CSV: image,relmse,rmse,ssim
//   bench_image_metrics --mean X0,Y0,X1,Y1 IMAGE.exr [IMAGE.exr ...]
//     prints CSV: image,r,g,b: the mean over pixels X0 <= x < X1, Y0 <= y < Y1 (row 0 on top)
//   bench_image_metrics --size IMAGE.exr
//     prints "WIDTH HEIGHT"
//   bench_image_metrics --meta KEY IMAGE.exr
//     prints the image's metadata value KEY (e.g. noise_relmse), or nothing
//   bench_image_metrics --blocks N REF.exr IMAGE.exr
//     prints each N x N pixel block's share of the image's relMSE (CSV: x0,y0,share,
//     block mean relMSE), largest first: where an error comes from
//   bench_image_metrics --signed-map SCALE RADIUS REF.exr IMAGE.exr OUT.png
//     writes the luminance difference (IMAGE - REF) / REF of (2 RADIUS + 1)^2 box means
//     (noise averaged out, bias kept) as a colour map: red where IMAGE is brighter, blue
//     where darker, full colour at |difference| >= SCALE
//   bench_image_metrics --noise REF.exr A.exr B.exr
//     prints each layer's share of the noise of two renders that differ only in their
//     seed (CSV: layer,noise_relmse): mean over pixels and RGB of (A - B)^2 / 2 over
//     (REF^2 + eps), REF's beauty, the relMSE's own weights: the variance that layer
//     adds to one render's relMSE ("beauty" is R, G, B)
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "core/metrics.h"
#include "radray/error.h"
#include "radray/image.h"

namespace {

int printMeans(const std::string& box, int argc, char** argv) {
  int x0, y0, x1, y1;
  if (std::sscanf(box.c_str(), "%d,%d,%d,%d", &x0, &y0, &x1, &y1) != 4 || x0 >= x1 || y0 >= y1)
    throw radray::Error("--mean needs X0,Y0,X1,Y1 with X0 < X1 and Y0 < Y1, got '" + box + "'");
  std::printf("image,r,g,b\n");
  for (int i = 3; i < argc; ++i) {
    const radray::Image img = radray::readImage(argv[i]);
    if (x0 < 0 || y0 < 0 || x1 > img.width() || y1 > img.height()) {
      char msg[512];
      std::snprintf(msg, sizeof msg, "--mean box %s is outside '%s' (%dx%d)", box.c_str(), argv[i],
                    img.width(), img.height());
      throw radray::Error(msg);
    }
    const int c[3] = {img.channelIndex("R"), img.channelIndex("G"), img.channelIndex("B")};
    if (c[0] < 0 || c[1] < 0 || c[2] < 0)
      throw radray::Error("'" + std::string(argv[i]) + "' has no R, G, B");
    double s[3] = {0, 0, 0};
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        for (int k = 0; k < 3; ++k) s[k] += img.at(x, y, c[k]);
    const double n = double(x1 - x0) * (y1 - y0);
    std::printf("%s,%.7g,%.7g,%.7g\n", argv[i], s[0] / n, s[1] / n, s[2] / n);
  }
  return 0;
}

/// Each block's share of the relMSE (its summed per-pixel map / the image's total).
int printBlocks(int n, const std::string& refPath, const std::string& imgPath) {
  if (n <= 0) throw radray::Error("--blocks needs a positive block size");
  const radray::Image map = radray::relMseMap(radray::readImage(imgPath), radray::readImage(refPath));
  struct Block {
    int x0, y0;
    double sum;
    int count;
  };
  std::vector<Block> blocks;
  double total = 0.0;
  for (int by = 0; by < map.height(); by += n)
    for (int bx = 0; bx < map.width(); bx += n) {
      Block b{bx, by, 0.0, 0};
      for (int y = by; y < std::min(by + n, map.height()); ++y)
        for (int x = bx; x < std::min(bx + n, map.width()); ++x) b.sum += map.at(x, y, 0), ++b.count;
      total += b.sum;
      blocks.push_back(b);
    }
  std::sort(blocks.begin(), blocks.end(), [](const Block& a, const Block& b) { return a.sum > b.sum; });
  std::printf("x0,y0,share,mean_relmse\n");
  for (const Block& b : blocks)
    std::printf("%d,%d,%.4f,%.4g\n", b.x0, b.y0, total > 0.0 ? b.sum / total : 0.0,
                b.sum / std::max(1, b.count));
  return 0;
}

/// The signed relative difference of luminance, red (brighter) and blue (darker), for
/// seeing a bias's shape, which the squared map hides.
int writeSignedMap(double scale, int radius, const std::string& refPath, const std::string& imgPath,
                   const std::string& out) {
  if (!(scale > 0.0)) throw radray::Error("--signed-map needs a positive scale");
  if (radius < 0) throw radray::Error("--signed-map needs a radius >= 0");
  const radray::Image ref = radray::readImage(refPath), img = radray::readImage(imgPath);
  if (ref.width() != img.width() || ref.height() != img.height())
    throw radray::Error("'" + imgPath + "' and '" + refPath + "' differ in size");
  auto lum = [](const radray::Image& im, int x, int y) {
    const int r = im.channelIndex("R"), g = im.channelIndex("G"), b = im.channelIndex("B");
    if (r < 0 || g < 0 || b < 0) throw radray::Error("an image has no R, G, B");
    return 0.2126 * im.at(x, y, r) + 0.7152 * im.at(x, y, g) + 0.0722 * im.at(x, y, b);
  };
  radray::Image map(img.width(), img.height(), {"R", "G", "B"});
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      double lr = 0.0, li = 0.0;
      for (int v = std::max(0, y - radius); v <= std::min(img.height() - 1, y + radius); ++v)
        for (int u = std::max(0, x - radius); u <= std::min(img.width() - 1, x + radius); ++u)
          lr += lum(ref, u, v), li += lum(img, u, v);
      const double d = std::clamp((li - lr) / std::max(lr, 1e-2) / scale, -1.0, 1.0);
      const float grey = 0.2f;  // a zero difference is dark grey, so both signs show
      map.at(x, y, 0) = d > 0 ? grey + float(d) * (1 - grey) : grey * float(1 + d);
      map.at(x, y, 1) = grey * float(1 - std::abs(d));
      map.at(x, y, 2) = d < 0 ? grey - float(d) * (1 - grey) : grey * float(1 - d);
    }
  radray::writeImage(map, out);
  return 0;
}

int printNoise(const std::string& refPath, const std::string& aPath, const std::string& bPath) {
  const radray::Image ref = radray::readImage(refPath), a = radray::readImage(aPath),
                      b = radray::readImage(bPath);
  if (a.width() != ref.width() || a.height() != ref.height() || b.width() != ref.width() ||
      b.height() != ref.height())
    throw radray::Error("'" + aPath + "', '" + bPath + "' and '" + refPath + "' differ in size");
  const int rr = ref.channelIndex("R"), rg = ref.channelIndex("G"), rb = ref.channelIndex("B");
  if (rr < 0 || rg < 0 || rb < 0) throw radray::Error("'" + refPath + "' has no R, G, B");
  const int refCh[3] = {rr, rg, rb};
  std::printf("layer,noise_relmse\n");
  for (const std::string& name : a.channelNames()) {
    // One row per layer: its .R channel (or R itself) names it; G and B follow.
    const bool beauty = name == "R";
    if (!beauty && (name.size() < 3 || name.compare(name.size() - 2, 2, ".R") != 0)) continue;
    const std::string layer = beauty ? "" : name.substr(0, name.size() - 2);
    int ca[3], cb[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const std::string ch = (beauty ? "" : layer + ".") + std::string(1, "RGB"[k]);
      ca[k] = a.channelIndex(ch), cb[k] = b.channelIndex(ch);
      ok = ok && ca[k] >= 0 && cb[k] >= 0;
    }
    if (!ok || layer == "albedo") continue;
    double sum = 0.0;
    for (int y = 0; y < a.height(); ++y)
      for (int x = 0; x < a.width(); ++x)
        for (int k = 0; k < 3; ++k) {
          const double d = double(a.at(x, y, ca[k])) - b.at(x, y, cb[k]), r = ref.at(x, y, refCh[k]);
          sum += 0.5 * d * d / (r * r + radray::kRelMseEpsilon);
        }
    std::printf("%s,%.4g\n", beauty ? "beauty" : layer.c_str(), sum / (3.0 * a.width() * a.height()));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s REF.exr IMAGE.exr [...] | --mean X0,Y0,X1,Y1 IMAGE.exr [...]\n", argv[0]);
    return 2;
  }
  try {
    if (std::string(argv[1]) == "--size") {
      const radray::Image img = radray::readImage(argv[2]);
      std::printf("%d %d\n", img.width(), img.height());
      return 0;
    }
    if (std::string(argv[1]) == "--meta") {
      if (argc < 4) throw radray::Error("--meta needs a key and an image");
      const radray::Image img = radray::readImage(argv[3]);
      const auto it = img.metadata().find(argv[2]);
      if (it != img.metadata().end()) std::printf("%s\n", it->second.c_str());
      return 0;
    }
    if (std::string(argv[1]) == "--blocks") {
      if (argc < 5) throw radray::Error("--blocks needs a size, a reference and an image");
      return printBlocks(std::atoi(argv[2]), argv[3], argv[4]);
    }
    if (std::string(argv[1]) == "--signed-map") {
      if (argc < 7)
        throw radray::Error("--signed-map needs a scale, a radius, a reference, an image and an output");
      return writeSignedMap(std::atof(argv[2]), std::atoi(argv[3]), argv[4], argv[5], argv[6]);
    }
    if (std::string(argv[1]) == "--noise") {
      if (argc < 5) throw radray::Error("--noise needs a reference and two images");
      return printNoise(argv[2], argv[3], argv[4]);
    }
    if (std::string(argv[1]) == "--mean") {
      if (argc < 4) throw radray::Error("--mean needs a box and at least one image");
      return printMeans(argv[2], argc, argv);
    }
    const radray::Image ref = radray::readImage(argv[1]);
    std::printf("image,relmse,rmse,ssim\n");
    for (int i = 2; i < argc; ++i) {
      const radray::Image img = radray::readImage(argv[i]);
      const radray::ImageMetrics m = radray::compareImages(img, ref);
      std::printf("%s,%.6g,%.6g,%.6g\n", argv[i], m.relMse, m.rmse, m.ssim);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_image_metrics: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
