// The one FNV-1a (core/hash.h): cache file names and hash-map keys.
#include <gtest/gtest.h>

#include "core/hash.h"

namespace radray {
namespace {

TEST(Fnv1a, KnownValues) {
  // The published 64-bit FNV-1a values (Fowler, Noll, Vo: the test suite's "" and "a").
  EXPECT_EQ(fnv1a("", 0), 0xcbf29ce484222325ull);
  EXPECT_EQ(fnv1a("a", 1), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(fnv1a("foobar", 6), 0x85944171f73967e8ull);
  // Continuing from a hash is hashing the concatenation.
  EXPECT_EQ(fnv1a("bar", 3, fnv1a("foo", 3)), fnv1a("foobar", 6));
  const uint32_t v = 0x01020304u;
  EXPECT_EQ(fnv1aOf(v), fnv1a(&v, sizeof v));
}

}  // namespace
}  // namespace radray
