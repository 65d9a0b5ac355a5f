// `radray bake`: solve, then export the lit mesh with per-vertex radiance as colours.
#include <filesystem>
#include <iostream>
#include <memory>

#include "cli_common.h"

namespace radray::cli {

void addBakeCommand(CLI::App& parent, std::vector<Command>& commands) {
  struct Args {
    std::string scene, output, statsPath;
    RenderOptions options;
    BakeOptions bake;
    uint64_t seed = 0;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = parent.add_subcommand(
      "bake",
      "Solve a scene's radiosity and export the lit mesh (.ply or .glb) with per-vertex radiance colours");
  cmd->add_option("scene", args->scene,
                  "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  cmd->add_option("-o,--output", args->output, "Mesh file to write: .ply or .glb")->required();
  addRadiosityOptions(*cmd, args->options);
  cmd->add_option("--solution", args->options.solution,
                  "Read this radiosity solution (from `radray solve`) instead of solving");
  cmd->add_option("--exposure", args->bake.exposure,
                  "Colour = radiance B/pi (W/(m^2 sr)) times 2^exposure (default 0)");
  cmd->add_option("--colors", args->bake.colors,
                  "linear: the scaled radiance as floats (default); srgb: clamped to [0,1], sRGB-encoded")
      ->check(CLI::IsMember({"linear", "srgb"}));
  cmd->add_option("--threads", args->options.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  auto* seedOpt = cmd->add_option("--seed", args->seed, "Random seed of the solver's sampling");
  cmd->add_option("--stats", args->statsPath, "Write the run summary as JSON to this file");
  cmd->add_flag("-q,--quiet", args->quiet, "No progress and no summary");
  commands.push_back({cmd, [args, seedOpt] {
                        if (*seedOpt) args->options.seed = args->seed;
                        CliObserver observer(args->quiet);
                        RunStats stats =
                            bakeScene(args->scene, args->options, args->output, args->bake, &observer);
                        if (!args->statsPath.empty()) writeTextAtomically(args->statsPath, stats.toJson());
                        if (!args->quiet)
                          std::cout << stats.summary() << "  wrote " << args->output << " ("
                                    << stats.counter("bake.triangles") << " triangles, "
                                    << stats.counter("bake.vertices") << " vertices)\n";
                        return 0;
                      }});
}

}  // namespace radray::cli
