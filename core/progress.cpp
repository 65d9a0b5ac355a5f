#include "core/progress.h"

#include <algorithm>

#include "radray/error.h"

namespace radray {

StageProgress::StageProgress(Observer* observer, std::string stage, size_t total)
    : mObserver(observer), mStage(std::move(stage)), mTotal(total) {
  report(0.0);
}

void StageProgress::report(double fraction) {
  if (!mObserver) return;
  fraction = std::clamp(fraction, 0.0, 1.0);
  const int step = static_cast<int>(fraction * kSteps);
  int last = mStep.load(std::memory_order_relaxed);
  if (step <= last && !mCancelled) return;
  std::lock_guard<std::mutex> lock(mMutex);
  if (!mCancelled) {
    last = mStep.load(std::memory_order_relaxed);
    if (step <= last) return;
    mStep.store(step, std::memory_order_relaxed);
    if (!mObserver->progress(mStage, fraction)) mCancelled = true;
  }
  if (mCancelled) throw Cancelled();
}

void StageProgress::advance(size_t n) {
  const size_t done = mDone.fetch_add(n, std::memory_order_relaxed) + n;
  if (mTotal > 0) report(mLo + (mHi - mLo) * double(std::min(done, mTotal)) / double(mTotal));
}

void StageProgress::range(double lo, double hi, size_t total) {
  report(lo);
  mLo = lo, mHi = hi, mTotal = total;
  mDone.store(0, std::memory_order_relaxed);
}

}  // namespace radray
