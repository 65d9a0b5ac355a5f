// Pieces every subcommand of the program shares.
#pragma once

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "radray/radray.h"

namespace radray::cli {

/// Set by the SIGINT handler (the program's only global: a signal handler needs one);
/// CliObserver::progress then returns false, which cancels the library's work.
inline volatile std::sig_atomic_t gInterrupted = 0;

/// First SIGINT: ask the work to stop (render writes the image so far); a second one
/// gets the default action (immediate exit).
inline void installInterruptHandler() {
  std::signal(SIGINT, [](int) {
    gInterrupted = 1;
    std::signal(SIGINT, SIG_DFL);
  });
}

/// Progress on stderr: a bar when it is a terminal, plain lines every 10% when not.
class CliObserver : public radray::Observer {
 public:
  explicit CliObserver(bool quiet) : mQuiet(quiet), mTty(isatty(STDERR_FILENO) != 0) {}

  bool progress(const std::string& stage, double fraction) override {
    if (gInterrupted) return false;
    if (mQuiet) return true;
    const int pct = static_cast<int>(fraction * 100.0 + 1e-9);
    if (mTty) {
      const int width = 40, filled = static_cast<int>(fraction * width);
      std::fprintf(stderr, "\r%-8s [%s%s] %3d%%", stage.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), pct);
      if (fraction >= 1.0) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else if (pct / 10 != mLastDecile || stage != mLastStage) {
      mLastDecile = pct / 10;
      mLastStage = stage;
      std::fprintf(stderr, "%s: %d%%\n", stage.c_str(), pct);
    }
    return true;
  }

  void diagnostic(radray::Severity severity, const std::string& message) override {
    if (mTty) std::fputc('\r', stderr);
    std::fprintf(stderr, "%s\n", message.c_str());
  }

 private:
  bool mQuiet;
  bool mTty;
  int mLastDecile = -1;
  std::string mLastStage;
};

/// A subcommand: its CLI11 app and what runs when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Writes text to a temporary name beside `path`, then renames it into place.
void writeTextAtomically(const std::string& path, const std::string& text);

void addRenderCommand(CLI::App& parent, std::vector<Command>& commands);
void addCompareCommand(CLI::App& parent, std::vector<Command>& commands);
void addSolveCommand(CLI::App& parent, std::vector<Command>& commands);
void addBakeCommand(CLI::App& parent, std::vector<Command>& commands);
void addProbeCommand(CLI::App& parent, std::vector<Command>& commands);
/// --solver, --elements, --tolerance.
void addRadiosityOptions(CLI::App& cmd, RenderOptions& options);

}  // namespace radray::cli
