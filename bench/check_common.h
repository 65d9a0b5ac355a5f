// What the bench_check_* diagnostics share: their first two arguments (SCENE SOLUTION),
// the usage line, the scene loaded and prepared with its solution read (or solved, when
// the file is missing) as solveScene does, and the error line. Header only: every .cpp in
// bench/ is a program of its own.
#pragma once

#include <cstdio>
#include <exception>

#include "integrate/pipeline_internal.h"

namespace radray::bench {

/// Runs `check(scene, solution)` for the command line `SCENE SOLUTION` + `moreArgs`:
/// prints "usage: PROGRAM SCENE SOLUTION moreArgs" and returns 2 when the first two are
/// missing, prints "name: message" and returns 1 when anything throws, else returns 0.
template <class Check>
int runCheck(int argc, char** argv, const char* name, const char* moreArgs, Check&& check) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s SCENE SOLUTION %s\n", argv[0], moreArgs);
    return 2;
  }
  try {
    RenderOptions o;
    o.solution = argv[2];
    RunStats stats;
    const SolvedScene solved = loadPrepareAndSolve(argv[1], o, nullptr, stats);
    check(*solved.scene, *solved.solution);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "%s: %s\n", name, ex.what());
    return 1;
  }
  return 0;
}

}  // namespace radray::bench
