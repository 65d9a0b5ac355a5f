#include "raytrace/sampler.h"

#include <cmath>

namespace radray {

uint32_t permuteIndex(uint32_t i, uint32_t n, uint32_t seed) {
  if (n <= 1) return 0;
  uint32_t mask = n - 1;
  mask |= mask >> 1;
  mask |= mask >> 2;
  mask |= mask >> 4;
  mask |= mask >> 8;
  mask |= mask >> 16;
  // Each step is invertible on the low bits selected by `mask` (xor with a constant,
  // multiplication by an odd number, xor with a right shift of the masked value), so
  // the composition permutes [0, mask]; walking until the value is < n permutes [0, n).
  do {
    i ^= seed;
    i *= 0xe170893du;
    i ^= seed >> 16;
    i ^= (i & mask) >> 4;
    i ^= seed >> 8;
    i *= 0x0929eb3fu;
    i ^= seed >> 23;
    i ^= (i & mask) >> 1;
    i *= 1u | seed >> 27;
    i *= 0x6935fa69u;
    i ^= (i & mask) >> 11;
    i *= 0x74dcb303u;
    i ^= (i & mask) >> 2;
    i *= 0x9e501cc3u;
    i ^= (i & mask) >> 2;
    i *= 0xc860a3dfu;
    i &= mask;
    i ^= i >> 5;
  } while (i >= n);
  return (i + seed) % n;
}

PixelSampler::PixelSampler(uint64_t seed, uint64_t pixel, uint32_t count)
    : mKey(hashCombine(seed, pixel)),
      mCount(count < 1 ? 1 : count),
      mGrid(static_cast<uint32_t>(std::ceil(std::sqrt(static_cast<double>(mCount))))) {
  startSample(0);
}

void PixelSampler::startSample(uint32_t s) {
  mSample = s;
  mDim = 0;
  mRng.reset(hashCombine(mKey, s), mKey);
}

Vec2 PixelSampler::next2D() {
  const uint32_t cells = mGrid * mGrid;
  const uint32_t dimSeed = static_cast<uint32_t>(hashCombine(mKey, 0x5a5a0000ull + mDim));
  ++mDim;
  const uint32_t cell = permuteIndex(mSample % cells, cells, dimSeed);
  const Vec2 j = mRng.next2D();
  const float inv = 1.0f / static_cast<float>(mGrid);
  Vec2 u((static_cast<float>(cell % mGrid) + j.x) * inv, (static_cast<float>(cell / mGrid) + j.y) * inv);
  // Guard against rounding up to 1.
  u.x = glm::min(u.x, 0x1.fffffep-1f);
  u.y = glm::min(u.y, 0x1.fffffep-1f);
  return u;
}

}  // namespace radray
