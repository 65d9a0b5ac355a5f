#include "core/tri_mesh.h"
#include <gtest/gtest.h>
TEST(Smoke, Builds) { EXPECT_EQ(radray::TriMesh{}.triangleCount(), 0u); }
