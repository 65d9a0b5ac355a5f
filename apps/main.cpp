// radray: the command-line program. Thin: parse flags, call the library, report.
#include <filesystem>
#include <fstream>
#include <iostream>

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

int main(int argc, char** argv) {
  using namespace radray::cli;
  CLI::App app{"radray: a hybrid radiosity and ray-tracing renderer"};
  app.require_subcommand(1);
  std::vector<Command> commands;
  addRenderCommand(app, commands);
  addCompareCommand(app, commands);
  addSolveCommand(app, commands);
  addBakeCommand(app, commands);
  addProbeCommand(app, commands);
  addExportCyclesCommand(app, commands);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  installInterruptHandler();
  try {
    for (auto& c : commands)
      if (*c.app) return c.run();
  } catch (const radray::SceneError& e) {
    std::cerr << e.what() << "\n";
    return 1;
  } catch (const radray::Cancelled&) {
    std::cerr << "radray: cancelled\n";
    return 130;
  } catch (const std::exception& e) {
    std::cerr << "radray: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
