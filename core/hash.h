// FNV-1a, 64 bits: the one byte hash for names and keys that must not change between
// runs (cache file names, hash-map keys). Not for security.
#pragma once

#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace radray {

inline constexpr uint64_t kFnv1aOffsetBasis = 14695981039346656037ull;
inline constexpr uint64_t kFnv1aPrime = 1099511628211ull;

/// FNV-1a over `size` bytes at `data`, continued from `h` (the offset basis to start).
inline uint64_t fnv1a(const void* data, size_t size, uint64_t h = kFnv1aOffsetBasis) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) h = (h ^ p[i]) * kFnv1aPrime;
  return h;
}

/// FNV-1a over the bytes of a trivially copyable value, continued from `h`.
template <class T>
uint64_t fnv1aOf(const T& value, uint64_t h = kFnv1aOffsetBasis) {
  static_assert(std::is_trivially_copyable_v<T>);
  return fnv1a(&value, sizeof(T), h);
}

}  // namespace radray
