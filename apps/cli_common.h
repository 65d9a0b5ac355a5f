// Pieces every subcommand of the program shares.
#pragma once

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "integrate/cluster.h"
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

/// "12 s", "4:05" or "1:02:03".
inline std::string formatDuration(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%ld s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

/// Progress on stderr, per stage with its elapsed time and, once a stage is 1 % along
/// and half a second old, the time left at its rate so far: a bar when stderr is a
/// terminal, plain lines when not: at each stage's start, then every 10 % once the
/// stage has run a second.
class CliObserver : public radray::Observer {
 public:
  explicit CliObserver(bool quiet) : mQuiet(quiet), mTty(isatty(STDERR_FILENO) != 0) {}

  bool progress(const std::string& stage, double fraction) override {
    if (gInterrupted) return false;
    if (mQuiet) return true;
    const auto now = std::chrono::steady_clock::now();
    const bool fresh = stage != mStage || fraction < mLastFraction;
    if (fresh) {
      if (mTty && mOpenLine) std::fputc('\n', stderr);
      mStage = stage;
      mStart = now;
      mLastDecile = -1;
    }
    mLastFraction = fraction;
    const double elapsed = std::chrono::duration<double>(now - mStart).count();
    std::string timing;
    if (elapsed >= 0.5) {
      timing = "(" + formatDuration(elapsed);
      if (fraction >= 0.01 && fraction < 1.0)
        timing += ", " + formatDuration(elapsed * (1.0 - fraction) / fraction) + " left";
      timing += ")";
    }
    const int pct = static_cast<int>(fraction * 100.0 + 1e-9);
    if (mTty) {
      const int width = 30, filled = static_cast<int>(fraction * width);
      std::fprintf(stderr, "\r%-36s [%s%s] %3d%%  %-20s", stage.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), pct, timing.c_str());
      mOpenLine = fraction < 1.0;
      if (!mOpenLine) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else if (fresh || (pct / 10 != mLastDecile && elapsed >= 1.0)) {
      // A stage's first line, then its tens once it has run a second (quick stages stay quiet).
      mLastDecile = pct / 10;
      std::fprintf(stderr, "%s: %d%%%s%s\n", stage.c_str(), pct, timing.empty() ? "" : " ", timing.c_str());
    }
    return true;
  }

  void diagnostic(radray::Severity severity, const std::string& message) override {
    if (mTty && mOpenLine) std::fputc('\n', stderr);
    mOpenLine = false;  // the bar goes on on the next line
    std::fprintf(stderr, "%s\n", message.c_str());
  }

 private:
  bool mQuiet;
  bool mTty;
  bool mOpenLine = false;  ///< a bar without its newline yet
  int mLastDecile = -1;
  double mLastFraction = 0.0;
  std::string mStage;
  std::chrono::steady_clock::time_point mStart;
};

/// A subcommand: its CLI11 app and what runs when it was chosen.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

/// Writes text to a temporary name beside `path`, then renames it into place.
void writeTextAtomically(const std::string& path, const std::string& text);

/// `render`; under mpirun (cluster.size() > 1) its views or tiles go across the ranks.
void addRenderCommand(CLI::App& parent, std::vector<Command>& commands, radray::Cluster& cluster);
void addCompareCommand(CLI::App& parent, std::vector<Command>& commands);
void addSolveCommand(CLI::App& parent, std::vector<Command>& commands);
void addBakeCommand(CLI::App& parent, std::vector<Command>& commands);
void addProbeCommand(CLI::App& parent, std::vector<Command>& commands);
/// --solver, --elements, --tolerance.
void addRadiosityOptions(CLI::App& cmd, RenderOptions& options);

}  // namespace radray::cli
