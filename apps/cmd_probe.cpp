// `radray probe`: irradiance at given points, direct and interreflected, as CSV.
#include <iostream>
#include <memory>

#include "cli_common.h"

namespace radray::cli {

void addProbeCommand(CLI::App& parent, std::vector<Command>& commands) {
  struct Args {
    std::string scene, points, output, statsPath;
    RenderOptions options;
    ProbeOptions probe;
    uint64_t seed = 0;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = parent.add_subcommand(
      "probe", "Irradiance (W/m^2) at points, direct and interreflected separately, from a radiosity solve");
  cmd->add_option("scene", args->scene,
                  "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  cmd->add_option("--points", args->points, "Points CSV with the header x,y,z,nx,ny,nz")->required();
  cmd->add_option("-o,--output", args->output,
                  "Output CSV: x,y,z,direct_r,direct_g,direct_b,indirect_r,indirect_g,indirect_b")
      ->required();
  addRadiosityOptions(*cmd, args->options);
  cmd->add_option("--solution", args->options.solution,
                  "Read this radiosity solution (from `radray solve`) instead of solving");
  cmd->add_option("--direct-samples", args->probe.directSamples,
                  "Light samples per point for the direct part (default 4096)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gather-rays", args->probe.gatherRays,
                  "Cosine-weighted rays per point into the solution (default 4096)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--threads", args->options.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  auto* seedOpt = cmd->add_option("--seed", args->seed, "Random seed (solver and probe sampling)");
  cmd->add_option("--stats", args->statsPath, "Write the run summary as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  commands.push_back({cmd, [args, seedOpt] {
                        if (*seedOpt) args->options.seed = args->seed;
                        CliObserver observer(args->quiet);
                        RunStats stats = probeScene(args->scene, args->options, args->points, args->output,
                                                    args->probe, &observer);
                        if (!args->statsPath.empty()) writeTextAtomically(args->statsPath, stats.toJson());
                        if (!args->quiet)
                          std::cout << stats.summary() << "  wrote " << args->output << " ("
                                    << stats.counter("probe.points") << " points)\n";
                        return 0;
                      }});
}

}  // namespace radray::cli
