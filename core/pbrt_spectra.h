// pbrt-v4 spectra as radray's linear sRGB (docs/pbrt.md, "Spectra"): blackbodies,
// sampled spectra and pbrt's named spectra. The colour matching functions are the
// analytic multi-lobe fit of Wyman, Sloan and Shirley (JCGT 2013), not CIE's tables.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/math.h"

namespace radray::pbrt {

/// A blackbody at `kelvin` as an emitter's colour: linear sRGB with luminance
/// (0.2126 R + 0.7152 G + 0.0722 B) 1, as pbrt-v4 normalises a light's spectrum to
/// "1 nit" before its scale.
Rgb blackbodyRgb(double kelvin);

/// A sampled spectrum (wavelengths in nm, ascending, with values; linear between
/// samples, zero outside) as an emitter's colour, normalised like blackbodyRgb.
Rgb illuminantRgb(const std::vector<double>& lambda, const std::vector<double>& value);

/// A sampled spectrum as a reflectance (or eta / k): its mean over each sRGB primary's
/// response under a 6504 K illuminant, so that a constant spectrum c is (c, c, c).
Rgb reflectanceRgb(const std::vector<double>& lambda, const std::vector<double>& value);

/// pbrt-v4's named spectra that radray has values for: "metal-<X>-eta" and
/// "metal-<X>-k" (X in Ag, Al, Au, Cu: radray's conductor table), "glass-<X>" (the IOR
/// at 587.6 nm, grey), "stdillum-D65" (white), "stdillum-A" (a 2856 K blackbody).
std::optional<Rgb> namedSpectrum(const std::string& name);
/// The names namedSpectrum knows, sorted.
std::vector<std::string> spectrumNames();

}  // namespace radray::pbrt
