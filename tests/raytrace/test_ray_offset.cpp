// Secondary-ray origins: no self-intersection at any scene scale.
#include <gtest/gtest.h>

#include "raytrace/sampler.h"
#include "scene_builder.h"

namespace radray {
namespace {

struct OffsetResult {
  uint64_t outwardHits = 0;   // an outward ray from a convex closed mesh must hit nothing
  uint64_t inwardMisses = 0;  // an inward ray must hit the far side...
  uint64_t inwardSelf = 0;    // ...and never its own triangle
};

OffsetResult shootFromSphere(double scale, int rays) {
  SceneDesc d;
  // Off-centre, so coordinates are large relative to the sphere at every scale.
  test::addShape(
      d, "ball", makeSphere(48, 24),
      test::translateMatrix(3 * scale, -2 * scale, 5 * scale) * test::scaleMatrix(scale, scale, scale), -1);
  auto scene = prepareScene(d);
  Pcg32 rng(1234, 5);
  OffsetResult r;
  Accel::prepareThread();
  for (int i = 0; i < rays; ++i) {
    const Hit h = test::randomHit(*scene, 0, rng);
    const SurfacePoint sp = scene->surfacePoint(h);
    // Uniform direction on the hemisphere around ng (outward) or -ng (inward).
    Vec3 t, bt;
    makeBasis(sp.ng, t, bt);
    const float z = rng.next1D(), phi = 2 * kPi * rng.next1D();
    const float rr = std::sqrt(std::max(0.0f, 1 - z * z));
    const Vec3 local = rr * std::cos(phi) * t + rr * std::sin(phi) * bt;
    const bool outward = (i & 1) == 0;
    const Vec3 w = local + (outward ? z : -z) * sp.ng;
    Hit hit;
    const bool any = scene->accel->intersect(spawnRay(sp, w), hit);
    if (outward) {
      r.outwardHits += any;
    } else if (!any) {
      ++r.inwardMisses;
    } else if (hit.prim == h.prim) {
      ++r.inwardSelf;
    }
  }
  return r;
}

class RayOffset : public ::testing::TestWithParam<double> {};

TEST_P(RayOffset, MillionSecondaryRaysNeverHitTheirOwnSurface) {
  const OffsetResult r = shootFromSphere(GetParam(), 1000000);
  EXPECT_EQ(r.outwardHits, 0u);
  EXPECT_EQ(r.inwardMisses, 0u);
  EXPECT_EQ(r.inwardSelf, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scales, RayOffset, ::testing::Values(1e-3, 1.0, 1e4));

TEST(RayOffset, OffsetIsTinyRelativeToTheScene) {
  // The offset must stay far below anything visible: at most ~1e-5 of the coordinates.
  SurfacePoint sp;
  sp.p = Vec3(1000.0f, -2000.0f, 500.0f);
  sp.pError = 7 * 6e-8f * glm::abs(sp.p);
  sp.ng = Vec3(0, 0, 1);
  const Vec3 o = offsetRayOrigin(sp.p, sp.pError, sp.ng, Vec3(0, 0, 1));
  EXPECT_GT(o.z, sp.p.z);
  EXPECT_LT(o.z - sp.p.z, 1e-5f * 2000.0f);
}

}  // namespace
}  // namespace radray
