// One stage's progress for the embedding program's Observer, from any thread.
#pragma once

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>

#include "radray/observer.h"

namespace radray {

/// Reports the fraction done of one stage ("radiosity sources", ...) to an Observer:
/// fractions may come from several threads at once; the observer sees them one at a
/// time, in increasing order, at most every 1/kSteps of the stage, and the stage's 0 on
/// construction. Throws radray::Cancelled from report()/advance() once the observer
/// returns false (inside a TBB loop the exception cancels the loop and reaches its
/// caller).
class StageProgress {
 public:
  static constexpr int kSteps = 200;

  /// `total`: the items advance() counts (0: only report() moves it).
  StageProgress(Observer* observer, std::string stage, size_t total = 0);
  /// The stage at `fraction` (clamped to [0, 1]; a smaller fraction than the last one
  /// reported is ignored).
  void report(double fraction);
  /// `n` more of the total items done: the fraction moves from the range's start to its
  /// end as they add up to the total.
  void advance(size_t n = 1);
  /// A part of the stage: the next `total` items advance() counts take the fraction from
  /// `lo` to `hi` (call between parallel loops, not during one).
  void range(double lo, double hi, size_t total);
  /// The stage complete (reports 1).
  void finish() { report(1.0); }
  const std::string& stage() const { return mStage; }

 private:
  Observer* mObserver;
  std::string mStage;
  size_t mTotal;
  double mLo = 0.0, mHi = 1.0;
  std::atomic<size_t> mDone{0};
  std::atomic<int> mStep{-1};  ///< last kSteps step reported
  std::mutex mMutex;           ///< serialises the observer's calls
  std::atomic<bool> mCancelled{false};
};

}  // namespace radray
