// pbrt-v4 spectra as linear sRGB (core/pbrt_spectra.h).
#include "core/pbrt_spectra.h"

#include <algorithm>
#include <cmath>

#include "core/scene_desc.h"

namespace radray::pbrt {

namespace {

constexpr double kLambdaMin = 360.0, kLambdaMax = 830.0;

/// The piecewise Gaussian of Wyman et al. 2013, eq. 1: sigma1 left of mu, sigma2 right.
double lobe(double l, double mu, double s1, double s2) {
  const double t = (l - mu) / (l < mu ? s1 : s2);
  return std::exp(-0.5 * t * t);
}

/// CIE 1931 2-degree colour matching functions, the multi-lobe fit (Wyman et al. 2013, eq. 2).
DVec3 cmf(double l) {
  const double x = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) -
                   0.065 * lobe(l, 501.1, 20.4, 26.2);
  const double y = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
  const double z = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
  return DVec3(x, y, z);
}

/// XYZ to linear sRGB (IEC 61966-2-1, D65 white).
DVec3 xyzToRgb(const DVec3& c) {
  return DVec3(3.2404542 * c.x - 1.5371385 * c.y - 0.4985314 * c.z,
               -0.9692660 * c.x + 1.8760108 * c.y + 0.0415560 * c.z,
               0.0556434 * c.x - 0.2040259 * c.y + 1.0572252 * c.z);
}

/// Planck's law, relative (the constant factor cancels in every use here).
double planck(double lambdaNm, double kelvin) {
  constexpr double c2 = 1.4387768775e-2;  // h c / k_B, m K
  const double l = lambdaNm * 1e-9;
  return 1.0 / (std::pow(l, 5.0) * (std::exp(c2 / (l * kelvin)) - 1.0));
}

template <class F>
DVec3 integrateXyz(F&& spectrum) {
  DVec3 xyz(0.0);
  for (double l = kLambdaMin; l <= kLambdaMax; l += 1.0) xyz += cmf(l) * spectrum(l);
  return xyz;
}

Rgb unitLuminance(const DVec3& xyz) {
  if (!(xyz.y > 0.0)) return Rgb(0.0f);
  // Outside sRGB's gamut (a deep red blackbody) a channel is negative: clipped, then
  // the luminance is made 1.
  const DVec3 rgb = glm::max(xyzToRgb(xyz / xyz.y), DVec3(0.0));
  const double lum = 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z;
  return lum > 0.0 ? Rgb(rgb / lum) : Rgb(0.0f);
}

double interpolate(const std::vector<double>& lambda, const std::vector<double>& value, double l) {
  if (lambda.empty() || l < lambda.front() || l > lambda.back()) return 0.0;
  const auto it = std::lower_bound(lambda.begin(), lambda.end(), l);
  const size_t i = static_cast<size_t>(it - lambda.begin());
  if (i == 0) return value[0];
  const double t = (l - lambda[i - 1]) / (lambda[i] - lambda[i - 1]);
  return value[i - 1] + t * (value[i] - value[i - 1]);
}

struct NamedIor {
  const char* name;
  double ior;  // at the sodium d line, 587.6 nm (Schott's catalogue n_d)
};
constexpr NamedIor kGlasses[] = {{"glass-BAF10", 1.6700}, {"glass-BK7", 1.5168}, {"glass-F10", 1.7283},
                                 {"glass-F11", 1.7847},   {"glass-F5", 1.6727},  {"glass-FK51A", 1.4866},
                                 {"glass-LASF9", 1.8503}};
constexpr const char* kMetals[] = {"Ag", "Al", "Au", "Cu"};

}  // namespace

Rgb blackbodyRgb(double kelvin) {
  if (!(kelvin > 0.0)) return Rgb(0.0f);
  return unitLuminance(integrateXyz([&](double l) { return planck(l, kelvin); }));
}

Rgb illuminantRgb(const std::vector<double>& lambda, const std::vector<double>& value) {
  return unitLuminance(integrateXyz([&](double l) { return interpolate(lambda, value, l); }));
}

Rgb reflectanceRgb(const std::vector<double>& lambda, const std::vector<double>& value) {
  const auto white = xyzToRgb(integrateXyz([](double l) { return planck(l, 6504.0); }));
  const auto c =
      xyzToRgb(integrateXyz([&](double l) { return planck(l, 6504.0) * interpolate(lambda, value, l); }));
  return Rgb(c / white);  // a von Kries scaling in RGB: constant spectra stay grey
}

std::optional<Rgb> namedSpectrum(const std::string& name) {
  if (name == "stdillum-D65") return Rgb(1.0f);
  if (name == "stdillum-A") return blackbodyRgb(2856.0);
  for (const NamedIor& g : kGlasses) {
    if (name == g.name) return Rgb(static_cast<float>(g.ior));
  }
  for (const char* m : kMetals) {
    const std::string base = std::string("metal-") + m;
    const MetalIor* ior = findMetal(m);
    if (!ior) continue;
    if (name == base + "-eta") return ior->eta;
    if (name == base + "-k") return ior->k;
  }
  return std::nullopt;
}

std::vector<std::string> spectrumNames() {
  std::vector<std::string> n = {"stdillum-A", "stdillum-D65"};
  for (const NamedIor& g : kGlasses) n.emplace_back(g.name);
  for (const char* m : kMetals) {
    n.push_back(std::string("metal-") + m + "-eta");
    n.push_back(std::string("metal-") + m + "-k");
  }
  std::sort(n.begin(), n.end());
  return n;
}

}  // namespace radray::pbrt
