#include <gtest/gtest.h>

#include "core/tri_mesh.h"
TEST(Smoke, Builds) { EXPECT_EQ(radray::TriMesh{}.triangleCount(), 0u); }
