#include "raytrace/render_context.h"

#include <tbb/task_arena.h>

namespace radray {

struct ThreadArena::Impl {
  explicit Impl(int n) : threads(n), arena(n) {}
  int threads;
  tbb::task_arena arena;
};

ThreadArena::ThreadArena(int threads)
    : mImpl(std::make_shared<Impl>(threads > 0 ? threads : tbb::this_task_arena::max_concurrency())) {}

int ThreadArena::threads() const { return mImpl->threads; }

void ThreadArena::run(const std::function<void()>& work) const { mImpl->arena.execute(work); }

}  // namespace radray
