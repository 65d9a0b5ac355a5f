// RenderContext: what the parallel stages of one run travel with (DESIGN.md section 5):
// the thread arena they run in, the observer (progress, cancel) and the statistics.
// Built once per run (or per Session) and passed down, so no stage builds its own
// thread pool from a thread count.
#pragma once

#include <functional>
#include <memory>

#include "radray/observer.h"
#include "radray/stats.h"

namespace radray {

/// The worker threads a run's parallel loops use (a TBB arena inside; no TBB type here).
/// Copies share the arena. Results never depend on its size (each work item has its own
/// random stream).
class ThreadArena {
 public:
  /// All cores.
  ThreadArena() : ThreadArena(0) {}
  /// `threads` workers; 0: all cores.
  explicit ThreadArena(int threads);
  int threads() const;
  /// Runs `work` inside the arena: its tbb::parallel_for loops use the arena's threads.
  void run(const std::function<void()>& work) const;

 private:
  struct Impl;
  std::shared_ptr<Impl> mImpl;
};

struct RenderContext {
  ThreadArena arena;
  Observer* observer = nullptr;  ///< progress and cancellation; null: neither
  RunStats* stats = nullptr;     ///< where stages and counters go; null: nowhere
};

}  // namespace radray
