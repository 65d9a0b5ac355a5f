// Runs the program as a user would, for the end-to-end tests of tests/apps/.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace radray::test {

struct CliRun {
  int exitCode = -1;
  std::string out;  ///< stdout and stderr together
};

/// A shell command line, waited for, its stdout and stderr together.
inline CliRun runCommand(const std::string& commandLine) {
  CliRun r;
  FILE* p = popen((commandLine + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// `radray ARGS` (RADRAY_CLI is the program's path), waited for.
inline CliRun runCli(const std::string& args) { return runCommand(std::string(RADRAY_CLI) + " " + args); }

/// A new empty directory for one test's files.
inline std::filesystem::path freshDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("radray_" + name + "_" + std::to_string(getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace radray::test
