#include "raytrace/sampler.h"

#include <algorithm>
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
      mCols(static_cast<uint32_t>(std::floor(std::sqrt(static_cast<double>(std::max(count, 1u)))))),
      mRows(static_cast<uint32_t>((uint64_t(std::max(count, 1u)) + mCols - 1) / mCols)) {
  startSample(0);
}

void PixelSampler::startSample(uint32_t s) {
  mSample = s;
  mDim = 0;
  mRng.reset(hashCombine(mKey, s), mKey);
}

Vec2 PixelSampler::next2D() {
  // Correlated multi-jittered sampling (Kensler 2013): sample s takes cell (col, row)
  // of a cols x rows grid and lands in column sx (a permutation of the columns) at
  // sub-column sy (a permutation of the rows), and in row `row` at sub-row `col`. The
  // 2D cells (sx, row) are each taken once, and so are the cols*rows strata of each
  // axis on its own: an edge crossing the pixel is sampled as a 1D integral, with an
  // error that falls as 1/count instead of 1/sqrt(count).
  const uint64_t h = hashCombine(mKey, 0x5a5a0000ull + mDim);
  ++mDim;
  const uint32_t seedCell = static_cast<uint32_t>(h), seedCol = static_cast<uint32_t>(h >> 32);
  const uint32_t seedRow = seedCell * 0x68bc21ebu + 0x02e5be93u;
  // The cell, from all cols*rows of them (not the first `count`), so that each sample on
  // its own is uniform over the square when count is not a product cols*rows.
  const uint32_t cells = mCols * mRows;
  const uint32_t cell = permuteIndex(mSample % cells, cells, seedCell);
  const uint32_t col = cell % mCols, row = cell / mCols;
  const uint32_t sx = permuteIndex(col, mCols, seedCol), sy = permuteIndex(row, mRows, seedRow);
  const Vec2 j = mRng.next2D();
  const float cols = static_cast<float>(mCols), rows = static_cast<float>(mRows);
  Vec2 u((static_cast<float>(sx) + (static_cast<float>(sy) + j.x) / rows) / cols,
         (static_cast<float>(row) + (static_cast<float>(col) + j.y) / cols) / rows);
  // Guard against rounding up to 1.
  u.x = glm::min(u.x, 0x1.fffffep-1f);
  u.y = glm::min(u.y, 0x1.fffffep-1f);
  return u;
}

}  // namespace radray
