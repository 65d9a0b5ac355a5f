// Deterministic random numbers: each pixel and sample has its own stream, so an image
// depends on the seed only, never on the thread count or the tile order.
#pragma once

#include <cstdint>

#include "core/math.h"

namespace radray {

/// 64-bit mix (SplitMix64's finaliser).
inline uint64_t mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}
inline uint64_t hashCombine(uint64_t a, uint64_t b) { return mix64(a ^ mix64(b)); }

/// PCG32 (O'Neill 2014): small state, good statistics.
class Pcg32 {
 public:
  explicit Pcg32(uint64_t seed = 0, uint64_t stream = 0) { reset(seed, stream); }
  void reset(uint64_t seed, uint64_t stream) {
    mState = 0;
    mInc = (stream << 1u) | 1u;
    nextU32();
    mState += seed;
    nextU32();
  }
  uint32_t nextU32() {
    const uint64_t old = mState;
    mState = old * 6364136223846793005ull + mInc;
    const uint32_t xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
    const uint32_t rot = static_cast<uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((-rot) & 31));
  }
  /// Uniform in [0, 1).
  float next1D() { return static_cast<float>(nextU32() >> 8) * 0x1p-24f; }
  Vec2 next2D() {
    const float a = next1D();
    return Vec2(a, next1D());
  }

 private:
  uint64_t mState = 0;
  uint64_t mInc = 1;
};

/// A bijection of [0, n) chosen by `seed`, evaluated without storage (cycle-walking
/// over an invertible hash on the next power of two, after Kensler 2013).
uint32_t permuteIndex(uint32_t i, uint32_t n, uint32_t seed);

/// Stratified 2D samples for one pixel, correlated multi-jittered (Kensler 2013): in each
/// dimension, sample s of `count` falls in a distinct cell of a cols x rows grid (cols =
/// floor(sqrt(count)), rows = ceil(count / cols); cells shuffled per pixel and
/// dimension) and in a distinct one of the cols*rows strata of x and of y. Every sample
/// is uniform on [0,1)^2 on its own.
class PixelSampler {
 public:
  PixelSampler(uint64_t seed, uint64_t pixel, uint32_t count);
  void startSample(uint32_t s);
  /// The next 2D dimension of the current sample.
  Vec2 next2D();
  /// The next 1D dimension (independent, unstratified).
  float next1D() { return mRng.next1D(); }

 private:
  uint64_t mKey;
  uint32_t mCols;
  uint32_t mRows;
  uint32_t mSample = 0;
  uint32_t mDim = 0;
  Pcg32 mRng;
};

}  // namespace radray
