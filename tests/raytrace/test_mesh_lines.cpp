// The black mesh over the polygons, for any method: polygon edges drawn, the diagonals
// that split a polygon into triangles not.
#include <gtest/gtest.h>

#include "raytrace/whitted.h"
#include "scene_builder.h"

namespace radray {
namespace {

TEST(MeshLines, PolygonEdgesAreBlackDiagonalsAreNot) {
  SceneDesc d;
  const int m = test::addMaterial(d, "white", Rgb(0.0f));
  auto& quad = test::addShape(d, "quad", makeRectangle(), DMat4(1.0), m);
  quad.emission = Rgb(1.0f);
  test::lookDown(d, 3.0, 4.0, 40, 40);  // the quad [-1,1]^2 spans pixels 10..29
  const auto scene = prepareScene(d);
  ASSERT_EQ(scene->shapes[0].polygonEdges.size(), 2u);
  WhittedIntegrator w(*scene);
  RenderJob job;
  job.width = job.height = 40;
  job.spp = 1;
  job.filter = FilterType::Box;
  job.filterRadius = 1e-6f;
  job.meshLines = 2.0f;  // 2 pixels: the pixel centres 0.5 px from an edge are black
  RunStats stats;
  const Image img = renderImage(*scene, w, job, nullptr, stats);
  EXPECT_EQ(img.at(10, 20, 0), 0.0f) << "left edge";
  EXPECT_EQ(img.at(29, 20, 0), 0.0f) << "right edge";
  EXPECT_EQ(img.at(20, 10, 0), 0.0f) << "top edge";
  EXPECT_EQ(img.at(12, 20, 0), 1.0f) << "inside";
  for (int i = 12; i < 28; ++i) EXPECT_EQ(img.at(i, i, 0), 1.0f) << "the diagonal is not a polygon edge";
  EXPECT_EQ(img.at(5, 5, 0), 0.0f) << "background";
}

}  // namespace
}  // namespace radray
