// analyzeScene: what a scene needs, decided once, each decision with its reason
// ("model only what a scene needs", DESIGN.md section 1).
#pragma once

#include <string>
#include <vector>

#include "raytrace/prepared_scene.h"

namespace radray {

struct SceneNeeds {
  bool radiosityPass = true;   ///< some diffuse surface receives light
  bool mirrorRays = true;      ///< some surface is a perfect mirror
  bool glossyRays = true;      ///< some surface has a glossy (specular) lobe
  bool lampShadowRays = true;  ///< the scene has lamps or emitters for per-pixel direct light
  /// (decision, "modelled: reason" / "skipped: reason"), in a fixed order.
  std::vector<std::pair<std::string, std::string>> decisions;
};

/// Pure: reads the prepared scene only.
SceneNeeds analyzeScene(const PreparedScene& scene);

}  // namespace radray
