// Shadow rays between surface points: inside a convex closed box nothing may occlude.
#include <gtest/gtest.h>

#include "raytrace/lights.h"
#include "scene_builder.h"

namespace radray {
namespace {

TEST(ShadowRays, InsideAConvexBoxNoSampleIsOccluded) {
  for (double scale : {1e-3, 1.0, 1e4}) {
    SceneDesc d;
    auto& box = test::addShape(d, "box", makeBox(), test::scaleMatrix(scale, scale, scale), -1);
    box.flipNormals = true;
    box.emission = Rgb(1.0f);
    const auto scene = prepareScene(d);
    Pcg32 rng(7, 1);
    Accel::prepareThread();
    int tested = 0, occluded = 0;
    for (int i = 0; i < 200000; ++i) {
      const Hit h = test::randomHit(*scene, 0, rng);
      const SurfacePoint sp = scene->surfacePoint(h);
      LightSample ls;
      if (!sampleAreaLamp(*scene, scene->areaLights[0], sp, rng.next2D(), ls)) continue;
      if (glm::dot(sp.ng, ls.wi) <= 0.0f) continue;
      ++tested;
      occluded += scene->accel->occluded(ls.shadowRay);
    }
    EXPECT_GT(tested, 100000);
    EXPECT_EQ(occluded, 0) << "scale " << scale << ": " << occluded << " of " << tested;
  }
}

}  // namespace
}  // namespace radray
