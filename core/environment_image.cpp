// Environment images (read through OIIO: image I/O lives in core only) and the table of
// conductors' complex indices of refraction.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cmath>

#include "core/scene_desc.h"

namespace radray {

namespace {

constexpr int kMaxEnvironmentSide = 1 << 15;

/// RGB complex IOR at the sRGB primaries, integrated from measured spectra (Palik et al.,
/// via the spectral data Mitsuba and pbrt ship) by Benedikt Bitterli for the Tungsten
/// renderer (src/core/bsdfs/ComplexIorData.hpp). Mitsuba's names: "Ni_palik" is nickel.
const MetalIor kMetalTable[] = {
    {"Ag", {0.1552646489f, 0.1167232965f, 0.1383806959f}, {4.8283433224f, 3.1222459278f, 2.1469504455f}},
    {"Al", {1.6574599595f, 0.8803689579f, 0.5212287346f}, {9.2238691996f, 6.2695232477f, 4.8370012281f}},
    {"Au", {0.1431189557f, 0.3749570432f, 1.4424785571f}, {3.9831604247f, 2.3857207478f, 1.6032152899f}},
    {"Cr", {4.3696828663f, 2.9167024892f, 1.6547005413f}, {5.2064337956f, 4.2313645277f, 3.7549467933f}},
    {"Cu", {0.2004376970f, 0.9240334304f, 1.1022119527f}, {3.9129485033f, 2.4528477015f, 2.1421879552f}},
    {"Hg", {2.3989314904f, 1.4400254917f, 0.9095512090f}, {6.3276269444f, 4.3719414152f, 3.4217899270f}},
    {"Ni", {2.3672753521f, 1.6633583302f, 1.4670554172f}, {4.4988329911f, 3.0501643957f, 2.3454274399f}},
    {"Ni_palik",
     {2.3672753521f, 1.6633583302f, 1.4670554172f},
     {4.4988329911f, 3.0501643957f, 2.3454274399f}},
    {"W", {4.3707029924f, 3.3002972445f, 2.9982666528f}, {3.5006778591f, 2.6048652781f, 2.2731930614f}},
};

}  // namespace

const MetalIor* findMetal(const std::string& name) {
  for (const MetalIor& m : kMetalTable) {
    if (name == m.name) return &m;
  }
  return nullptr;
}

std::vector<std::string> metalNames() {
  std::vector<std::string> names;
  for (const MetalIor& m : kMetalTable) names.emplace_back(m.name);
  std::sort(names.begin(), names.end());
  return names;
}

std::shared_ptr<const EnvironmentImage> loadEnvironmentImage(const std::string& path, const SourceLoc& loc) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) {
    std::string reason = OIIO::geterror();
    if (reason.empty()) reason = "unknown error";
    throw SceneError(loc, "cannot read environment image '" + path + "': " + reason, path);
  }
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.width < 1 || spec.height < 1 || spec.width > kMaxEnvironmentSide ||
      spec.height > kMaxEnvironmentSide) {
    throw SceneError(loc,
                     "environment image '" + path + "' must be between 1 x 1 and " +
                         std::to_string(kMaxEnvironmentSide) + " pixels a side, got " +
                         std::to_string(spec.width) + " x " + std::to_string(spec.height),
                     path);
  }
  const int nc = spec.nchannels;
  std::vector<float> pixels(static_cast<size_t>(spec.width) * spec.height * nc);
  if (!in->read_image(0, 0, 0, nc, OIIO::TypeDesc::FLOAT, pixels.data())) {
    throw SceneError(loc, "cannot read environment image '" + path + "': " + in->geterror(), path);
  }
  in->close();
  auto img = std::make_shared<EnvironmentImage>();
  img->path = path;
  img->width = spec.width;
  img->height = spec.height;
  img->rgb.resize(static_cast<size_t>(spec.width) * spec.height * 3);
  for (size_t i = 0; i < static_cast<size_t>(spec.width) * spec.height; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float v = pixels[i * nc + std::min(c, nc >= 3 ? c : 0)];
      if (!std::isfinite(v) || v < 0.0f) {
        throw SceneError(loc,
                         "environment image '" + path + "' has a negative or non-finite pixel at (" +
                             std::to_string(i % spec.width) + ", " + std::to_string(i / spec.width) + ")",
                         path);
      }
      img->rgb[i * 3 + c] = v;
    }
  }
  return img;
}

}  // namespace radray
