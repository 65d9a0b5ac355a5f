// `radray compare`: every method at a ladder of quality settings against a reference.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "integrate/compare.h"

namespace radray::cli {

namespace {

struct CompareArgs {
  CompareOptions options;
  uint64_t seed = 0;
  bool quiet = false;
  CLI::Option* seedOpt = nullptr;
};

int runCompareCommand(CompareArgs& a) {
  if (*a.seedOpt) a.options.seed = a.seed;
  CliObserver observer(a.quiet);
  const CompareResult r = runCompare(a.options, &observer);
  if (!a.quiet) {
    std::cout << "reference: " << r.referenceSource << " (" << r.referenceSpp << " spp";
    if (r.referenceNoise >= 0) std::cout << ", estimated relMSE " << r.referenceNoise;
    std::cout << ")\n";
    std::cout << compareCsv(r);
    std::cout << "  wrote " << r.files.size() << " files to " << a.options.outDir << " (open "
              << a.options.outDir << "/index.html)\n";
  }
  return 0;
}

}  // namespace

void addCompareCommand(CLI::App& parent, std::vector<Command>& commands) {
  auto args = std::make_shared<CompareArgs>();
  auto& o = args->options;
  auto* cmd = parent.add_subcommand(
      "compare",
      "Render a scene with several methods at a ladder of settings; measure time and error "
      "against a reference; write images, error maps, results.csv, a plot and index.html");
  std::string methods = "Methods to compare, comma-separated; valid:";
  for (const auto& m : availableMethods()) methods += " " + m;
  cmd->add_option("scene", o.scenePath,
                  "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  cmd->add_option("--methods", o.methods, methods)->required()->delimiter(',');
  cmd->add_option("--out", o.outDir, "Output directory (created if missing)")->required();
  cmd->add_option("--reference", o.referencePath,
                  "Reference EXR (same size as the renders); default: render one with the path tracer "
                  "and write DIR/reference.exr");
  cmd->add_option("--reference-relmse", o.referenceRelMse,
                  "Target estimated relMSE (noise) of the reference made here")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--reference-time", o.referenceSeconds,
                  "Wall-time cap in seconds for making the reference (0 = none)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--width", o.width, "Image width in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--height", o.height, "Image height in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--ladder", o.sppLadder, "Samples per pixel of each run, comma-separated")
      ->delimiter(',')
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option(
         "--time-budgets", o.timeBudgets,
         "Time budgets in seconds, comma-separated: the ladder is then equal-time runs (--ladder ignored)")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  args->seedOpt = cmd->add_option("--seed", args->seed, "Random seed (default: the scene's)");
  cmd->add_option("--threads", o.threads, "Worker threads (default: all cores)")->check(CLI::PositiveNumber);
  addRadiosityOptions(*cmd, o.render);
  cmd->add_option("--gather", o.render.gather, "hybrid: final-gather rays per diffuse hit")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--adaptive-error", o.render.adaptiveError,
                  "Adaptive sampling threshold, every method (0: off; default 0.1)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--vertex-gather", o.render.vertexGather,
                  "hybrid: final-gather rays per vertex of the radiosity mesh (0: off; default 256)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option(
         "--local-gather", o.render.localGather,
         "hybrid: rays per sample gathered at the pixel where an element's corners differ by more than "
         "2x (default 0: off)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--closed-form-lamps,!--no-closed-form-lamps", o.render.closedFormLamps,
                "hybrid: closed-form direct light where an element sees a lamp whole (default), or sample "
                "every lamp");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  commands.push_back({cmd, [args] { return runCompareCommand(*args); }});
}

}  // namespace radray::cli
