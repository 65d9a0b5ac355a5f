#include "integrate/analysis.h"

#include <fmt/format.h>

namespace radray {

SceneNeeds analyzeScene(const PreparedScene& scene) {
  SceneNeeds n;
  size_t diffuseShapes = 0, mirrorShapes = 0, glossyShapes = 0, glassShapes = 0;
  for (const auto& s : scene.shapes) {
    if (s.indices.empty()) continue;
    const Material& m = scene.materials[s.material];
    diffuseShapes += m.hasDiffuse();
    mirrorShapes += m.hasMirror();
    glassShapes += m.hasGlass();
    glossyShapes += m.hasSpecular();
  }
  const size_t emitters = scene.areaLights.size(), lamps = scene.lights.size();
  // The light at infinity (uniform ambient, sky gradient or map) lights the solve too
  // (docs/radiosity.md section 3): gathered per element with shadow rays.
  const Environment& env = scene.environment;
  const bool atInfinity = env.emits();
  const bool anyLight = emitters + lamps > 0 || atInfinity;
  const char* envKind = !atInfinity                               ? ""
                        : env.type() == EnvironmentType::Gradient ? " and light at infinity (sky gradient)"
                        : env.type() == EnvironmentType::Map      ? " and light at infinity (environment map)"
                                                                  : " and light at infinity";
  n.radiosityPass = diffuseShapes > 0 && anyLight;
  n.decisions.emplace_back(
      "radiosity pass",
      n.radiosityPass
          ? fmt::format("modelled: {} diffuse shape(s) lit by {} emitter(s), {} lamp(s){}{}", diffuseShapes,
                        emitters, lamps, envKind,
                        mirrorShapes > 0 ? fmt::format("; {} mirror shape(s) in the solve", mirrorShapes)
                                         : std::string())
      : diffuseShapes == 0
          ? std::string("skipped: no surface is diffuse")
          : std::string("skipped: nothing emits light (no emitter, lamp, ambient or environment)"));
  n.lampShadowRays = emitters + lamps > 0;
  n.decisions.emplace_back("per-pixel lamp light",
                           n.lampShadowRays
                               ? fmt::format("modelled: {} area lamp(s) and {} point/spot/directional "
                                             "lamp(s); point, spot and directional lamps are sharp, area "
                                             "lamps are judged after the solve (soft lamps)",
                                             emitters, lamps)
                               : std::string("skipped: no lamp or emitter"));
  // Glass's reflected and transmitted rays are followed like a mirror's.
  n.mirrorRays = mirrorShapes + glassShapes > 0;
  n.decisions.emplace_back("mirror rays",
                           n.mirrorRays
                               ? fmt::format("modelled: {} mirror shape(s){}", mirrorShapes,
                                             glassShapes > 0 ? fmt::format(", {} glass shape(s) "
                                                                           "(reflected and transmitted rays)",
                                                                           glassShapes)
                                                             : std::string())
                               : std::string("skipped: no surface is a mirror"));
  n.glossyRays = glossyShapes > 0;
  n.decisions.emplace_back("glossy rays", n.glossyRays
                                              ? fmt::format("modelled: {} glossy shape(s)", glossyShapes)
                                              : std::string("skipped: no surface has a glossy lobe"));
  return n;
}

}  // namespace radray
