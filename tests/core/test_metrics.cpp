// The error metrics against values computed by hand (DESIGN.md section 7).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/metrics.h"
#include "radray/error.h"

namespace radray {
namespace {

Image constantImage(int w, int h, float v) {
  Image img(w, h, {"R", "G", "B"});
  std::fill(img.data().begin(), img.data().end(), v);
  return img;
}

/// Grey vertical stripes: c + a (-1)^x (R = G = B, so the luminance is the value).
Image stripes(int w, int h, float c, float a, int shift = 0) {
  Image img(w, h, {"R", "G", "B"});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k) img.at(x, y, k) = c + a * (((x + shift) % 2) ? -1.0f : 1.0f);
  return img;
}

TEST(Metrics, RelMseOfKnownImages) {
  // Reference 1 everywhere but one black pixel; the image 0.1 above it everywhere:
  // 21 terms of 0.01 / 1.01 and 3 of 0.01 / 0.01 = 1, over 24.
  Image ref = constantImage(4, 2, 1.0f);
  for (int k = 0; k < 3; ++k) ref.at(0, 0, k) = 0.0f;
  Image x = ref;
  for (float& v : x.data()) v += 0.1f;
  EXPECT_NEAR(relMse(x, ref), (21 * (0.01 / 1.01) + 3 * 1.0) / 24.0, 1e-6);
  EXPECT_NEAR(rmse(x, ref), 0.1, 1e-6);
  EXPECT_DOUBLE_EQ(relMse(ref, ref), 0.0);

  // One channel of one pixel off by 0.5 from 0.5: 0.25 / 0.26 over 6 terms.
  Image r2 = constantImage(2, 1, 0.5f), x2 = r2;
  x2.at(1, 0, 1) = 1.0f;
  EXPECT_NEAR(relMse(x2, r2), (0.25 / 0.26) / 6.0, 1e-7);
  EXPECT_NEAR(rmse(x2, r2), std::sqrt(0.25 / 6.0), 1e-7);
  // Not symmetric: the reference is in the denominator.
  EXPECT_NEAR(relMse(r2, x2), (0.25 / 1.01) / 6.0, 1e-7);
  const Image map = relMseMap(x2, r2);
  EXPECT_NEAR(map.at(1, 0, 0), (0.25 / 0.26) / 3.0, 1e-6);
  EXPECT_EQ(map.at(0, 0, 0), 0.0f);
}

TEST(Metrics, ReadsOnlyRgbChannels) {
  Image ref(2, 2, {"R", "G", "B", "Z"}), x(2, 2, {"Z", "B", "G", "R"});
  for (int y = 0; y < 2; ++y)
    for (int i = 0; i < 2; ++i) {
      ref.at(i, y, 0) = 1.0f;  // R
      ref.at(i, y, 3) = 100.0f;
      x.at(i, y, 3) = 1.0f;   // R
      x.at(i, y, 0) = -7.0f;  // Z: ignored
    }
  EXPECT_DOUBLE_EQ(relMse(x, ref), 0.0);
  EXPECT_DOUBLE_EQ(rmse(x, ref), 0.0);
}

TEST(Metrics, MismatchedImagesThrow) {
  EXPECT_THROW(relMse(constantImage(2, 2, 0), constantImage(2, 3, 0)), Error);
  EXPECT_THROW(ssim(constantImage(2, 2, 0), Image(2, 2, {"Y"})), Error);
}

TEST(Metrics, SsimOfIdenticalImagesIsOne) {
  Image img(32, 24, {"R", "G", "B"});
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0.0f, 2.0f);
  for (float& v : img.data()) v = u(rng);
  EXPECT_NEAR(ssim(img, img), 1.0, 1e-12);
  const ImageMetrics m = compareImages(img, img);
  EXPECT_EQ(m.relMse, 0.0);
  EXPECT_EQ(m.rmse, 0.0);
  EXPECT_NEAR(m.ssim, 1.0, 1e-12);
}

TEST(Metrics, SsimMatchesHandComputedValues) {
  // Flat images 0.5 and 0.25: no variance, so only the luminance term
  // (2 mu_x mu_y + C1) / (mu_x^2 + mu_y^2 + C1) with C1 = 1e-4: 0.2501 / 0.3126.
  EXPECT_NEAR(ssim(constantImage(16, 16, 0.5f), constantImage(16, 16, 0.25f)), 0.2501 / 0.3126, 1e-9);

  // Stripes 0.5 +- d against 0.5 +- e. The sigma-1.5 Gaussian nearly annihilates a
  // period-2 pattern (sum_k g_k (-1)^k / sum_k g_k = -1.0e-4, by hand), so in every
  // window mu = 0.5, sigma_x = d, sigma_y = |e|, sigma_xy = d e, and
  // SSIM = (2 d e + C2) / (d^2 + e^2 + C2), C2 = 9e-4.
  const Image x = stripes(20, 16, 0.5f, 0.1f);
  EXPECT_NEAR(ssim(x, stripes(20, 16, 0.5f, 0.2f)), (0.04 + 9e-4) / (0.05 + 9e-4), 1e-5);  // 0.80354
  // Shifted by one pixel: anti-correlated, (-2 d^2 + C2) / (2 d^2 + C2) = -0.91388.
  EXPECT_NEAR(ssim(x, stripes(20, 16, 0.5f, 0.1f, 1)), (-0.02 + 9e-4) / (0.02 + 9e-4), 1e-5);
  // Noise on a flat image lowers it below 1, symmetrically.
  Image noisy = constantImage(20, 16, 0.5f);
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0f, 0.05f);
  for (float& v : noisy.data()) v += n(rng);
  const double s = ssim(noisy, x);
  EXPECT_LT(s, 0.5);
  EXPECT_NEAR(s, ssim(x, noisy), 1e-12);
  // Small images use a smaller window: still 1 for identical ones.
  EXPECT_NEAR(ssim(stripes(4, 3, 0.5f, 0.1f), stripes(4, 3, 0.5f, 0.1f)), 1.0, 1e-12);
}

}  // namespace
}  // namespace radray
