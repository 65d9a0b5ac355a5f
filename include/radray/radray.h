// radray's public API: load a scene, render it with a method, get a linear image and
// the run's statistics. Include this header (and link radray::radray) to embed it.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "radray/error.h"
#include "radray/image.h"
#include "radray/observer.h"
#include "radray/stats.h"

namespace radray {

struct RenderOptions {
  std::string method;              ///< empty: the scene's render.method, else defaultMethod()
  int width = 0;                   ///< 0: the scene's film
  int height = 0;
  int spp = 0;                     ///< 0: the scene's render.spp
  std::optional<uint64_t> seed;    ///< unset: the scene's render.seed
  int threads = 0;                 ///< 0: all cores
  int maxDepth = -1;               ///< -1: the scene's render.max_depth (mirror depth; path length for path)
  double timeBudget = 0.0;         ///< seconds; > 0 renders passes until the budget is spent (spp ignored)
};

/// The methods this build can render with, e.g. {"whitted", "path"}.
const std::vector<std::string>& availableMethods();
/// A one-line description of a method (for --help), or "" for an unknown name.
std::string describeMethod(const std::string& name);
/// The method used when neither the options nor the scene name one.
std::string defaultMethod();

struct RenderResult {
  Image image;
  RunStats stats;
};

/// Loads, prepares and renders `scenePath`. Scene warnings go to the observer (and to
/// the stats); throws SceneError for a bad scene, Error for a bad option (an unknown
/// method lists the valid ones), Cancelled when the observer stops the work.
RenderResult renderScene(const std::string& scenePath, const RenderOptions& options,
                         Observer* observer = nullptr);

}  // namespace radray
