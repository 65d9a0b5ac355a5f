// Internal to radray (not installed): the pipeline behind the public renderScene and
// Session, in stages a caller can hold: load and prepare (with the analysis), solve
// (with the method's set-up), render any number of views.
#pragma once

#include <memory>
#include <string>

#include "core/scene_desc.h"
#include "integrate/analysis.h"
#include "integrate/vertex_gather.h"
#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "radray/session.h"
#include "raytrace/integrator.h"
#include "raytrace/prepared_scene.h"

namespace radray {

/// renderScene for a scene already loaded: `name` stands for its path in the result's
/// statistics and metadata (file-relative paths inside `desc` are already resolved).
RenderResult renderSceneDesc(SceneDesc desc, const std::string& name, const RenderOptions& options,
                             Observer* observer = nullptr);

/// A scene between the stages: prepared and analysed (stageLoad), then solved with its
/// integrator made (stageSolve); rendered by stageRender any number of times.
struct StagedScene {
  std::unique_ptr<PreparedScene> scene;
  RenderOptions options;  ///< what the stages were asked for
  std::string method;     ///< the method resolved (options, else the scene's, else the default)
  RenderMethod kind = RenderMethod::Hybrid;  ///< the same, typed
  bool needsSolution = false;                ///< the method reads a radiosity solution
  RenderJob job;                             ///< the scene's view at its film size
  /// The threads every parallel stage of this scene runs in (options.threads): the
  /// render context's arena, built once (RenderContext, raytrace/render_context.h).
  ThreadArena arena;
  SceneNeeds needs;
  bool solveWanted = false;   ///< needsSolution and (a diffuse surface is lit or a solution file is given)
  bool vertexGather = false;  ///< the hybrid's solve for a gather at the vertices
  std::unique_ptr<const RadiositySolution> solution;  ///< never written after the solve
  /// The hybrid's vertex gather (gathered by stageSolve, or read from
  /// options.vertexGatherFile); null for the other methods or without one.
  std::shared_ptr<const VertexGather> gather;
  std::unique_ptr<Integrator> integrator;  ///< null until stageSolve
  /// Session only: keep the hierarchical solver's state after a solve when it holds at
  /// most this many bytes (0: never; RadiosityState::bytes); dropped, the decision
  /// "solver state" says so.
  uint64_t keepStateBytes = 0;
  /// The kept state (after a solve), or, set before stageSolve, the state to re-solve
  /// from by linearity (resolveRadiosity: only the lamps' power changed).
  std::unique_ptr<RadiosityState> radiosityState;
};

/// Checks the options, loads (or takes `given`) and prepares the scene, resolves the
/// method and analyses the scene. Stages and decisions go to `stats`.
StagedScene stageLoad(const std::string& name, SceneDesc* given, const RenderOptions& options,
                      Observer* observer, RunStats& stats);
/// Solves (or loads options.solution) where the plan wants it and makes the integrator
/// (the hybrid's lamp visibility, soft lamps and vertex gather happen here). Once. A
/// solution already in s.solution (another MPI rank's, docs/mpi.md) is used as it is.
void stageSolve(StagedScene& s, Observer* observer, RunStats& stats);
/// stageSolve's first half: the radiosity solution only (solved or loaded), no integrator.
void stageSolveRadiosity(StagedScene& s, Observer* observer, RunStats& stats);
/// Renders `job` (a copy of s.job, perhaps with another camera and size) after stageSolve.
Image stageRender(const StagedScene& s, const RenderJob& job, Observer* observer, RunStats& stats);

/// A prepared scene and its radiosity solution (solved, or loaded from options.solution).
struct SolvedScene {
  std::unique_ptr<PreparedScene> scene;
  std::unique_ptr<RadiositySolution> solution;
};

/// Loads, prepares and solves (or loads the solution file of) `scenePath` the way
/// `solveScene` does: scene warnings to the observer and the stats, stages "load",
/// "prepare", "radiosity" (or "load solution").
SolvedScene loadPrepareAndSolve(const std::string& scenePath, const RenderOptions& options,
                                Observer* observer, RunStats& stats);

}  // namespace radray
