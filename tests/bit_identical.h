// Two images equal bit for bit: every channel of every pixel, and the same channel names.
#pragma once

#include <gtest/gtest.h>

#include <cstring>

#include "radray/image.h"

namespace radray::test {

inline void expectBitIdentical(const Image& a, const Image& b) {
  ASSERT_EQ(a.width(), b.width());
  ASSERT_EQ(a.height(), b.height());
  ASSERT_EQ(a.channelNames(), b.channelNames());
  size_t differ = 0;
  for (size_t i = 0; i < a.data().size(); ++i)
    if (std::memcmp(&a.data()[i], &b.data()[i], sizeof(float)) != 0) ++differ;
  EXPECT_EQ(differ, 0u) << "of " << a.data().size() << " values";
}

}  // namespace radray::test
