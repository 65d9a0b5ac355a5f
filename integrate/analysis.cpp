#include "integrate/analysis.h"

#include <fmt/format.h>

namespace radray {

SceneNeeds analyzeScene(const PreparedScene& scene) {
  SceneNeeds n;
  size_t diffuseShapes = 0, mirrorShapes = 0, glossyShapes = 0;
  for (const auto& s : scene.shapes) {
    if (s.indices.empty()) continue;
    const Material& m = scene.materials[s.material];
    diffuseShapes += m.hasDiffuse();
    mirrorShapes += m.hasMirror();
    glossyShapes += m.hasSpecular();
  }
  const size_t emitters = scene.areaLights.size(), lamps = scene.lights.size();
  // The solve models the uniform ambient only (docs/radiosity.md section 3): an
  // environment gradient or map lights nothing there, so it must not count as light
  // for the pass, and the reason says so.
  const bool ambient = maxComponent(scene.environment.uniform()) > 0.0f;
  const bool environmentOnly = scene.environment.varies() && scene.environment.emits();
  const bool anyLight = emitters + lamps > 0 || ambient;
  const std::string environmentNote =
      environmentOnly ? "; the environment's gradient or map is not in the solve (diffuse surfaces get none of it)"
                      : "";

  n.radiosityPass = diffuseShapes > 0 && anyLight;
  n.decisions.emplace_back(
      "radiosity pass",
      n.radiosityPass ? fmt::format("modelled: {} diffuse shape(s) lit by {} emitter(s), {} lamp(s){}{}", diffuseShapes,
                                    emitters, lamps, ambient ? " and light at infinity" : "", environmentNote)
      : diffuseShapes == 0 ? std::string("skipped: no surface is diffuse")
                           : "skipped: nothing emits light (no emitter, lamp or ambient)" + environmentNote);
  n.lampShadowRays = emitters + lamps > 0;
  n.decisions.emplace_back("per-pixel lamp light",
                           n.lampShadowRays ? fmt::format("modelled: {} area lamp(s) and {} point/spot/directional "
                                                          "lamp(s), all sharp enough for shadow rays",
                                                          emitters, lamps)
                                            : std::string("skipped: no lamp or emitter"));
  n.mirrorRays = mirrorShapes > 0;
  n.decisions.emplace_back("mirror rays", n.mirrorRays
                                              ? fmt::format("modelled: {} mirror shape(s)", mirrorShapes)
                                              : std::string("skipped: no surface is a mirror"));
  n.glossyRays = glossyShapes > 0;
  n.decisions.emplace_back("glossy rays", n.glossyRays
                                              ? fmt::format("modelled: {} glossy shape(s)", glossyShapes)
                                              : std::string("skipped: no surface has a glossy lobe"));
  return n;
}

}  // namespace radray
