// `radray render`: one scene, one method, images out.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "integrate/distributed.h"
#include "radray/session.h"

namespace radray::cli {

namespace {

bool hasImageExtension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".exr" || ext == ".png";
}

struct RenderArgs {
  std::string scene, statsPath;
  std::vector<std::string> outputs;
  RenderOptions options;
  uint64_t seed = 0;
  float exposure = 0.0f;
  bool quiet = false;
  std::string views;
  CLI::Option* seedOpt = nullptr;
  int pathDepth = -1;
  CLI::Option* pathDepthOpt = nullptr;
  bool resume = false;
  int mpiTile = 128;
};

/// `pattern` with every "{i}" replaced by the view index.
std::string viewPath(const std::string& pattern, int index) {
  std::string s = pattern;
  for (size_t at; (at = s.find("{i}")) != std::string::npos;) s.replace(at, 3, std::to_string(index));
  return s;
}

/// A view is written whole when every output of it exists under its final name (images
/// are written to a temporary and renamed); `--resume` skips those.
bool viewWritten(const std::vector<std::string>& outputs, int index) {
  for (const auto& o : outputs)
    if (!std::filesystem::is_regular_file(viewPath(o, index))) return false;
  return true;
}

/// Temporaries a stopped run left beside the outputs (".<name>.tmp-<pid>-...", core/
/// atomic_file.h): `--resume` removes those of the views it will render again.
void removeStaleTemporaries(const std::vector<std::string>& outputs, int views) {
  namespace fs = std::filesystem;
  for (const auto& o : outputs) {
    const fs::path dir = fs::path(viewPath(o, 0)).parent_path();
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
      const std::string name = entry.path().filename().string();
      for (int i = 0; i < views; ++i) {
        const std::string prefix = "." + fs::path(viewPath(o, i)).filename().string() + ".tmp-";
        if (name.compare(0, prefix.size(), prefix) == 0) fs::remove(entry.path(), ec);
      }
    }
  }
}

/// The views of a run across MPI ranks, or of a resumed one (integrate/distributed.h):
/// each view written by the rank that rendered it, the summary by rank 0.
int runViewsAcross(RenderArgs& a, Cluster& cluster, CliObserver& observer, const ImageWriteOptions& wo) {
  const bool root = cluster.rank() == 0;
  int viewCount = 0;
  auto skip = [&](int i) {
    viewCount = std::max(viewCount, i + 1);
    return a.resume && viewWritten(a.outputs, i);
  };
  RunStats stats = renderViewsAcross(
      cluster, a.scene, a.views, a.options, skip,
      [&](int i, const Image& img) {
        for (const auto& o : a.outputs) writeImage(img, viewPath(o, i), wo);
      },
      &observer);
  if (!root) return 0;
  if (a.resume) removeStaleTemporaries(a.outputs, viewCount);
  if (!a.statsPath.empty()) writeTextAtomically(a.statsPath, stats.toJson());
  if (!a.quiet) {
    std::cout << stats.summary();
    for (const auto& [stage, seconds] : stats.stageSeconds)
      if (stage.compare(0, 5, "view ") == 0)
        for (const auto& o : a.outputs)
          std::cout << "  wrote " << viewPath(o, std::stoi(stage.substr(5))) << "\n";
    if (const uint64_t skipped = stats.counter("views.skipped"))
      std::cout << "  skipped " << skipped << " view(s) already written (--resume)\n";
  }
  return 0;
}

int runRender(RenderArgs& a, Cluster& cluster) {
  if (*a.seedOpt) a.options.seed = a.seed;
  if (*a.pathDepthOpt) a.options.pathDepth = a.pathDepth;
  for (const auto& o : a.outputs)
    if (!hasImageExtension(o))
      throw Error("cannot write '" + o + "': unsupported image format; valid formats: .exr, .png");
  CliObserver observer(a.quiet);
  ImageWriteOptions wo;
  wo.exposure = a.exposure;
  if (a.resume && a.views.empty()) throw Error("--resume skips the views already written: it needs --views");
  if (!a.views.empty()) {
    for (const auto& o : a.outputs)
      if (o.find("{i}") == std::string::npos)
        throw Error("with --views every output needs '{i}' for the view index, e.g. out/view_{i}.exr; got '" +
                    o + "'");
    if (cluster.size() > 1 || a.resume) return runViewsAcross(a, cluster, observer, wo);
    std::vector<std::string> written;
    RunStats stats = renderViews(
        a.scene, a.views, a.options,
        [&](int i, const Image& img) {
          for (const auto& o : a.outputs) {
            writeImage(img, viewPath(o, i), wo);
            written.push_back(viewPath(o, i));
          }
        },
        &observer);
    if (!a.statsPath.empty()) writeTextAtomically(a.statsPath, stats.toJson());
    if (!a.quiet) {
      std::cout << stats.summary();
      for (const auto& o : written) std::cout << "  wrote " << o << "\n";
    }
    return 0;
  }
  if (cluster.size() > 1) {  // one image, its tiles across the ranks, written by rank 0
    RenderResult result = renderTilesAcross(cluster, a.scene, a.options, a.mpiTile, &observer);
    if (cluster.rank() != 0) return 0;
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& o : a.outputs) writeImage(result.image, o, wo);
    result.stats.addStage("write",
                          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (!a.statsPath.empty()) writeTextAtomically(a.statsPath, result.stats.toJson());
    if (!a.quiet) {
      std::cout << result.stats.summary();
      for (const auto& o : a.outputs) std::cout << "  wrote " << o << "\n";
    }
    return 0;
  }
  a.options.partialOnCancel = true;  // SIGINT: write what is done, then exit 130
  RenderResult result = renderScene(a.scene, a.options, &observer);
  const bool partial = result.image.metadata().count("radray:partial") > 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const auto& o : a.outputs) writeImage(result.image, o, wo);
  if (partial) {
    for (const auto& o : a.outputs) std::cerr << "radray: interrupted: wrote the partial image " << o << "\n";
    return 130;
  }
  result.stats.addStage("write",
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!a.statsPath.empty()) writeTextAtomically(a.statsPath, result.stats.toJson());
  if (!a.quiet) {
    std::cout << result.stats.summary();
    for (const auto& o : a.outputs) std::cout << "  wrote " << o << "\n";
  }
  return 0;
}

}  // namespace

void addRenderCommand(CLI::App& parent, std::vector<Command>& commands, Cluster& cluster) {
  auto args = std::make_shared<RenderArgs>();
  auto* render = parent.add_subcommand(
      "render", "Render a scene (.json, Mitsuba .xml, pbrt-v4 .pbrt or glTF .gltf/.glb) to images");
  std::string methodHelp = "Rendering method (default: the scene's, else " + defaultMethod() + "):";
  for (const auto& m : availableMethods()) methodHelp += "\n  " + m + ": " + describeMethod(m);

  render
      ->add_option("scene", args->scene,
                   "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  render
      ->add_option("-o,--output", args->outputs,
                   "Output image, .exr (linear, with layers) or .png (sRGB); repeatable")
      ->required();
  render->add_option("--method", args->options.method, methodHelp);
  render->add_option("--width", args->options.width, "Image width in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  render->add_option("--height", args->options.height, "Image height in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  render->add_option("--spp", args->options.spp, "Samples per pixel (overrides the scene's)")
      ->check(CLI::PositiveNumber);
  args->seedOpt = render->add_option("--seed", args->seed, "Random seed (same seed: bit-identical image)");
  render->add_option("--threads", args->options.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  render
      ->add_option("--mirror-depth", args->options.mirrorDepth,
                   "whitted, hybrid, radiosity: longest chain of mirror reflections a camera ray follows "
                   "(default: the scene's render.max_depth, 8)")
      ->check(CLI::NonNegativeNumber);
  args->pathDepthOpt =
      render
          ->add_option("--path-depth", args->pathDepth,
                       "path: most bounces on a path (0: emitters only; -1: unlimited, Russian "
                       "roulette ends paths; default: the scene's render.path_depth, unlimited)")
          ->check(CLI::Range(-1, 1 << 20));
  render
      ->add_option("--time-budget", args->options.timeBudget,
                   "Render for about this many seconds (passes of doubling spp; --spp ignored)")
      ->check(CLI::PositiveNumber);
  addRadiosityOptions(*render, args->options);
  render
      ->add_option("--shading", args->options.shading,
                   "Shading model of every shape: flat (faceted), gouraud (lighting at vertices, "
                   "interpolated) or phong (normals interpolated); the radiosity solution is read "
                   "flat (per element) or interpolated (gouraud, phong). Default: each shape's own")
      ->check(CLI::IsMember(namesOf<ShadingMode>()));
  render
      ->add_option("--mesh-lines", args->options.meshLines,
                   "Draw black mesh lines this many pixels wide: element or polygon edges (radiosity), "
                   "polygon edges (every other method, with --mesh-edges polygons)")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option("--mesh-edges", args->options.meshEdges,
                   "radiosity: which edges --mesh-lines draws: elements or polygons (the input faces)")
      ->check(CLI::IsMember(namesOf<MeshEdges>()));
  render
      ->add_option("--gather", args->options.gather,
                   "hybrid: final-gather rays per diffuse hit instead of reading the solution there")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option(
          "--vertex-gather", args->options.vertexGather,
          "hybrid: final-gather rays per vertex of the radiosity mesh, once after the solve, for the "
          "interreflected light (exact direct light at what they hit; 0: read the elements' values; "
          "default 256)")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option(
          "--local-gather", args->options.localGather,
          "hybrid: with the vertex gather, where an element's corners differ by more than 2x (a dark "
          "corner under a lamp's back, at a block's foot), gather this many rays per sample at the "
          "pixel instead of interpolating the corners (default 0: off)")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option(
          "--adaptive-error", args->options.adaptiveError,
          "Adaptive sampling: a pixel whose relative standard error after --spp samples is above this "
          "takes more, up to 16 times --spp (every method; 0: off; default 0.1)")
      ->check(CLI::NonNegativeNumber);
  render
      ->add_option("--lamp-samples", args->options.lampSamples,
                   "hybrid: points sampled on each area lamp per hit (stratified; default 1)")
      ->check(CLI::Range(1, 256));
  render->add_flag(
      "--closed-form-lamps,!--no-closed-form-lamps", args->options.closedFormLamps,
      "hybrid: where a radiosity element sees a lamp whole (shaft test after the solve), that lamp's "
      "direct light in closed form for a flat lamp, without a shadow ray for a point or directional "
      "one (the default), or sample every lamp everywhere");
  render->add_option("--solution", args->options.solution,
                     "Read this radiosity solution (from `radray solve`) instead of solving");
  render->add_option(
      "--vertex-gather-file", args->options.vertexGatherFile,
      "hybrid, with --solution: read the gather at the solution's vertices from this file (from "
      "`radray solve --vertex-gather-out`, same seed) instead of gathering again");
  render->add_option("--views", args->views,
                     "Views file (JSON: cameras or a camera path): render each after one radiosity solve; "
                     "outputs need {i}, e.g. -o out/view_{i}.exr");
  render->add_option("--exposure", args->exposure, "PNG exposure in stops (pixel values times 2^exposure)");
  render->add_option("--stats", args->statsPath, "Write the run summary as JSON to this file");
  render->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  render->add_flag(
      "--resume", args->resume,
      "With --views: skip every view whose outputs all exist (images are written whole or not at all), "
      "so a run after a failure renders only the rest");
  render
      ->add_option(
          "--mpi-tile", args->mpiTile,
          "Under mpirun without --views: the ranks render the image in tiles of this many pixels square, "
          "each dealt to the next rank that asks (default 128; docs/mpi.md)")
      ->check(CLI::PositiveNumber);
  commands.push_back({render, [args, &cluster] { return runRender(*args, cluster); }});
}

void addRadiosityOptions(CLI::App& cmd, RenderOptions& options) {
  cmd.add_option("--solver", options.solver, "Radiosity solver: dense, progressive or hierarchical")
      ->check(CLI::IsMember(namesOf<SolverKind>()));
  cmd.add_option(
         "--elements", options.elements,
         "Radiosity element budget (default: the solver's, 1024; 2048 for the hybrid's vertex gather)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--tolerance", options.tolerance, "Radiosity solver tolerance (default: the solver's)")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--mirror-bounces", options.mirrorBounces,
                 "Longest chain of mirror reflections the radiosity solve follows (extended form factors; "
                 "0: mirrors are dark to the solve; default 2)")
      ->check(CLI::Range(0, 8));
  cmd.add_option(
         "--mirror-passes", options.mirrorPasses,
         "Most mirror passes of the radiosity solve: its diffuse light gathered through mirrors and "
         "glossy lobes (D S+ D) and solved again, each pass one more mirror hop; they stop once a pass "
         "changes the light by less than 10 times the tolerance (0: none; default 64, and 1 coarser solve "
         "first for the dense and progressive solvers)")
      ->check(CLI::Range(0, 1000));
  cmd.add_option("--link-budget", options.linkBudget,
                 "Hierarchical radiosity: most links before refinement stops and links the rest where they "
                 "stand, with a warning (default: 4000 per budget element + 128 per input patch)")
      ->check(CLI::PositiveNumber);
  cmd.add_option_function<std::string>(
      "--memory-limit",
      [&options](const std::string& v) {
        // A size: digits with an optional K, M, G or T (powers of 1024), e.g. 4G, 512M.
        size_t end = 0;
        double n = 0.0;
        try {
          n = std::stod(v, &end);
        } catch (const std::exception&) {
          end = 0;
        }
        const std::string unit = end > 0 ? v.substr(end) : "";
        const double scale = unit.empty()                 ? 1.0
                             : unit == "K" || unit == "k" ? 1024.0
                             : unit == "M" || unit == "m" ? 1048576.0
                             : unit == "G" || unit == "g" ? 1073741824.0
                             : unit == "T" || unit == "t" ? 1099511627776.0
                                                          : 0.0;
        if (end == 0 || scale == 0.0 || !(n * scale >= 1048576.0) || !(n * scale < 1.8e19))
          throw CLI::ValidationError(
              "--memory-limit",
              "'" + v + "' is not a size of at least 1M (digits with K, M, G or T, e.g. 4G)");
        options.memoryLimit = static_cast<uint64_t>(n * scale);
      },
      "Hierarchical radiosity: memory the run may hold while the solve links, e.g. 4G or 512M; the links are "
      "planned to fit, and refinement that would pass it stops with a warning (default: half the machine's "
      "memory)");
  cmd.add_option(
         "--link-epsilon", options.linkEpsilon,
         "Hierarchical radiosity: a link's error bound (rho B F) relative to the mean source "
         "radiosity; refinement splits links above it (default 1e-3; 2e-2 for the hybrid, which reads the "
         "solution through its vertex gather)")
      ->check(CLI::PositiveNumber);
  cmd.add_flag("--shadow-constraints,!--no-shadow-constraints", options.shadowConstraints,
               "Mesh the radiosity elements along sharp lamps' shadow edges (constrained Delaunay; "
               "the default), or not");
}

}  // namespace radray::cli
