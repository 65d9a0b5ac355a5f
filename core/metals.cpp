// The table of conductors' complex indices of refraction (findMetal, metalNames:
// core/scene_desc.h), shared by every loader that names a metal.
#include <algorithm>
#include <string>
#include <vector>

#include "core/scene_desc.h"

namespace radray {

namespace {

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

}  // namespace radray
