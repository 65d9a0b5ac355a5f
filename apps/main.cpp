// radray: the command-line program. Thin: parse flags, call the library, report.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include "apps/cluster_start.h"
#include "cli_common.h"
#include "core/atomic_file.h"

namespace radray::cli {

void writeTextAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  writeFileAtomically(path, text);
}

void addExportCyclesCommand(CLI::App& parent, std::vector<Command>& commands);  // cmd_export_cycles.cpp

}  // namespace radray::cli

namespace {

/// The program after MPI's start (if any): parse, run the command, report an error. Under
/// mpirun only rank 0 reports what every rank finds alike (a bad flag, a bad scene); a
/// failure of one rank alone is reported by that rank through Cluster::fail.
int runProgram(int argc, char** argv, radray::Cluster& cluster) {
  using namespace radray::cli;
  const bool report = cluster.rank() == 0;
  CLI::App app{"radray: a hybrid radiosity and ray-tracing renderer"};
  app.require_subcommand(1);
  std::vector<Command> commands;
  addRenderCommand(app, commands, cluster);
  addCompareCommand(app, commands);
  addSolveCommand(app, commands);
  addBakeCommand(app, commands);
  addProbeCommand(app, commands);
  addExportCyclesCommand(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::ostringstream quiet;
    return report ? app.exit(e) : app.exit(e, quiet, quiet);
  }
  installInterruptHandler();
  try {
    for (auto& c : commands)
      if (*c.app) {
        if (cluster.size() > 1 && c.app->get_name() != "render")
          throw radray::Error("under mpirun only `radray render` works across ranks; run `radray " +
                              c.app->get_name() + "` as one process (or mpirun -np 1)");
        return c.run();
      }
  } catch (const radray::PeerFailed&) {
    return 1;  // rank 0 reported it
  } catch (const radray::SceneError& e) {
    if (report) std::cerr << e.what() << "\n";
    return 1;
  } catch (const radray::Cancelled&) {
    if (report) std::cerr << "radray: cancelled\n";
    return 130;
  } catch (const std::exception& e) {
    if (report) std::cerr << "radray: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::unique_ptr<radray::Cluster> cluster;
  try {
    cluster = radray::cli::startCluster(argc, argv);
  } catch (const radray::PeerFailed&) {
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "radray: error: " << e.what() << "\n";
    return 1;
  }
  const int status = runProgram(argc, argv, *cluster);
  radray::cli::stopCluster();
  return status;
}
