// `radray solve`: the radiosity solution of a scene, written once for many renders.
#include <iostream>
#include <memory>

#include "cli_common.h"

namespace radray::cli {

void addSolveCommand(CLI::App& parent, std::vector<Command>& commands) {
  struct Args {
    std::string scene, output, statsPath;
    RenderOptions options;
    uint64_t seed = 0;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  auto* solve = parent.add_subcommand("solve",
                                      "Solve a scene's radiosity once and write the solution file (with the "
                                      "hybrid's defaults: 2048 elements, link epsilon 2e-2)");
  solve
      ->add_option("scene", args->scene,
                   "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  solve->add_option("-o,--output", args->output, "Solution file to write")->required();
  addRadiosityOptions(*solve, args->options);
  solve->add_option(
      "--vertex-gather-out", args->options.vertexGatherOut,
      "Also gather at the solution's vertices as the hybrid does and write the gather to this file, "
      "for `radray render --solution S --vertex-gather-file G` (the same --seed)");
  solve
      ->add_option("--vertex-gather", args->options.vertexGather,
                   "With --vertex-gather-out: gather rays per vertex (default 256)")
      ->check(CLI::PositiveNumber);
  solve->add_option("--threads", args->options.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  auto* seedOpt = solve->add_option("--seed", args->seed, "Random seed of the solver's sampling");
  solve->add_option("--stats", args->statsPath, "Write the run summary as JSON to this file");
  solve->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  commands.push_back({solve, [args, seedOpt] {
                        if (*seedOpt) args->options.seed = args->seed;
                        CliObserver observer(args->quiet);
                        RunStats stats = solveScene(args->scene, args->options, args->output, &observer);
                        if (!args->statsPath.empty()) writeTextAtomically(args->statsPath, stats.toJson());
                        if (!args->quiet) std::cout << stats.summary() << "  wrote " << args->output << "\n";
                        return 0;
                      }});
}

}  // namespace radray::cli
