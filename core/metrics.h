// Image error metrics: the one implementation tests, `radray compare` and bench/ use
// (DESIGN.md section 7). All of them read the R, G, B channels of radray::Image.
#pragma once

#include "radray/image.h"

namespace radray {

/// The offset in relMSE's denominator (DESIGN.md section 7).
inline constexpr double kRelMseEpsilon = 0.01;

/// relMSE = mean over pixels and channels (R, G, B) of (x - r)^2 / (r^2 + 0.01).
/// `ref` is the converged reference. Throws radray::Error when the sizes differ or a
/// channel is missing.
double relMse(const Image& x, const Image& ref);
/// RMSE = sqrt(mean over pixels and channels (R, G, B) of (x - r)^2), in the images' units.
double rmse(const Image& x, const Image& ref);

/// SSIM (Wang, Bovik, Sheikh and Simoncelli 2004, eq. 13) of the luminance
/// Y = 0.2126 R + 0.7152 G + 0.0722 B of the linear values, with the paper's constants:
/// an 11 x 11 circular-symmetric Gaussian window of sigma 1.5 (weights normalised to 1),
/// K1 = 0.01, K2 = 0.03 and dynamic range L = 1 (display white = 1, so
/// C1 = (K1 L)^2 = 1e-4, C2 = (K2 L)^2 = 9e-4), averaged over the window positions that
/// lie wholly inside the image (the paper's "valid" region). An image smaller than 11
/// pixels in a dimension uses the largest odd window that fits (same sigma, the
/// Gaussian truncated there). 1 for identical images; symmetric in x and ref.
double ssim(const Image& x, const Image& ref);

struct ImageMetrics {
  double relMse = 0.0;
  double rmse = 0.0;
  double ssim = 0.0;
};
/// All three against `ref`.
ImageMetrics compareImages(const Image& x, const Image& ref);

/// Per-pixel relMSE (mean over R, G, B of (x - r)^2 / (r^2 + 0.01)) as a one-channel
/// image named "relMSE": the error map whose mean is relMse().
Image relMseMap(const Image& x, const Image& ref);

}  // namespace radray
