// A set of lamps by index: which lamps a caller has handled, which are soft, which a
// point sees whole. The one place the rule for lamps past the first 64 lives.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>

namespace radray {

/// A set of lamps of one list (PreparedScene::areaLights, or PreparedScene::lights), by
/// index. The first kSingles lamps are members one by one; the lamps past them are
/// members all together or not at all (one flag for the rest). Whatever classifies lamps
/// one by one (the hybrid's lamp visibility, the soft-lamp judgement) therefore handles
/// the first kSingles only, and leaves the rest out: sampled per pixel, sharp.
class LampSet {
 public:
  /// Lamps held one by one.
  static constexpr size_t kSingles = 64;

  /// No lamp.
  LampSet() = default;
  /// Every lamp, those past kSingles too.
  static LampSet all() { return LampSet(~uint64_t(0), true); }

  bool contains(size_t lamp) const { return lamp < kSingles ? ((mSingles >> lamp) & 1u) != 0 : mRest; }
  /// Adds lamp `lamp` when it is one of the first kSingles; false (nothing added) for a
  /// lamp past them, which only all() or complement() hold.
  bool insert(size_t lamp) {
    if (lamp >= kSingles) return false;
    mSingles |= uint64_t(1) << lamp;
    return true;
  }
  /// Every lamp that is not in this set.
  LampSet complement() const { return LampSet(~mSingles, !mRest); }
  bool empty() const { return mSingles == 0 && !mRest; }
  /// Every lamp of a list of `lamps` lamps is in the set.
  bool containsFirst(size_t lamps) const {
    const uint64_t beyond = lamps >= kSingles ? 0 : ~((uint64_t(1) << lamps) - 1);
    return (lamps <= kSingles || mRest) && (mSingles | beyond) == ~uint64_t(0);
  }
  /// How many lamps of a list of `lamps` lamps are in the set.
  size_t count(size_t lamps) const {
    const uint64_t within = lamps >= kSingles ? ~uint64_t(0) : (uint64_t(1) << lamps) - 1;
    return static_cast<size_t>(std::popcount(mSingles & within)) +
           (mRest && lamps > kSingles ? lamps - kSingles : 0);
  }
  bool operator==(const LampSet& o) const { return mSingles == o.mSingles && mRest == o.mRest; }

 private:
  LampSet(uint64_t singles, bool rest) : mSingles(singles), mRest(rest) {}
  uint64_t mSingles = 0;  ///< bit i: lamp i (i < kSingles)
  bool mRest = false;     ///< the lamps past kSingles
};

}  // namespace radray
