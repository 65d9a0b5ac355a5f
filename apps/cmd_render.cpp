// `radray render`: one scene, one method, images out.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"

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
  CLI::Option* seedOpt = nullptr;
};

int runRender(RenderArgs& a) {
  if (*a.seedOpt) a.options.seed = a.seed;
  for (const auto& o : a.outputs)
    if (!hasImageExtension(o))
      throw Error("cannot write '" + o + "': unsupported image format; valid formats: .exr, .png");
  CliObserver observer(a.quiet);
  RenderResult result = renderScene(a.scene, a.options, &observer);
  const auto t0 = std::chrono::steady_clock::now();
  ImageWriteOptions wo;
  wo.exposure = a.exposure;
  for (const auto& o : a.outputs) writeImage(result.image, o, wo);
  result.stats.addStage("write", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!a.statsPath.empty()) writeTextAtomically(a.statsPath, result.stats.toJson());
  if (!a.quiet) {
    std::cout << result.stats.summary();
    for (const auto& o : a.outputs) std::cout << "  wrote " << o << "\n";
  }
  return 0;
}

}  // namespace

void addRenderCommand(CLI::App& parent, std::vector<Command>& commands) {
  auto args = std::make_shared<RenderArgs>();
  auto* render = parent.add_subcommand("render", "Render a scene (.json or Mitsuba .xml) to images");
  std::string methodHelp = "Rendering method (default: the scene's, else " + defaultMethod() + "):";
  for (const auto& m : availableMethods()) methodHelp += "\n  " + m + ": " + describeMethod(m);

  render->add_option("scene", args->scene, "Scene file (.json or Mitsuba 3 .xml)")->required();
  render->add_option("-o,--output", args->outputs,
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
  render->add_option("--max-depth", args->options.maxDepth,
                     "Mirror recursion depth (whitted) or path length (path); default: the scene's")
      ->check(CLI::NonNegativeNumber);
  render->add_option("--time-budget", args->options.timeBudget,
                     "Render for about this many seconds (passes of doubling spp; --spp ignored)")
      ->check(CLI::PositiveNumber);
  render->add_option("--exposure", args->exposure, "PNG exposure in stops (pixel values times 2^exposure)");
  render->add_option("--stats", args->statsPath, "Write the run summary as JSON to this file");
  render->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  commands.push_back({render, [args] { return runRender(*args); }});
}

}  // namespace radray::cli
