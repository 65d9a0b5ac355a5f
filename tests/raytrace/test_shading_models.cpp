// Flat, Gouraud and Phong shading on a coarse sphere differ as the text says: faceted
// steps; smooth interpolated values that miss a highlight inside a polygon; per-pixel
// highlights.
#include <gtest/gtest.h>

#include <set>

#include "raytrace/whitted.h"
#include "scene_builder.h"

namespace radray {
namespace {

struct Shot {
  std::set<float> diffuseValues;  // distinct values of the direct (Lambert) term on the sphere
  float peakSpecular = 0.0f;
  float maxStep = 0.0f;  // largest jump of the direct term between neighbours
};

Shot render(ShadingModel model) {
  SceneDesc d;
  const int m = test::addMaterial(d, "plastic", Rgb(0.5f), Rgb(0.5f), 400.0f);
  test::addShape(d, "ball", makeSphere(12, 6), DMat4(1.0), m);
  LightDesc sun;
  sun.type = LightType::Directional;
  sun.direction = -glm::normalize(DVec3(0.35, 0.25, 1.0));  // travels toward -z, a little sideways
  sun.irradiance = Rgb(3.0f);
  d.lights.push_back(sun);
  d.camera.type = CameraType::Orthographic;
  d.camera.toWorld = lookAtMatrix(DVec3(0, 0, 5), DVec3(0, 0, 0), DVec3(0, 1, 0));
  d.camera.orthoHeight = 2.4;
  d.film.width = d.film.height = 96;
  d.film.filter = FilterType::Box;
  d.film.filterRadius = 1e-6;
  PrepareOptions po;
  po.shading = model;
  const auto scene = prepareScene(d, po);
  WhittedIntegrator w(*scene);
  RenderJob job;
  job.width = job.height = 96;
  job.spp = 1;
  job.filter = FilterType::Box;
  job.filterRadius = 1e-6f;
  RunStats stats;
  const Image img = renderImage(*scene, w, job, nullptr, stats);
  const int dir = img.channelIndex("direct.R"), spec = img.channelIndex("specular.R");
  const int z = img.channelIndex("Z");
  Shot s;
  for (int y = 30; y < 66; ++y)
    for (int x = 30; x < 66; ++x) {  // the middle of the disc: every pixel on the sphere
      EXPECT_GT(img.at(x, y, z), 0.0f);
      s.diffuseValues.insert(img.at(x, y, dir));
      s.peakSpecular = std::max(s.peakSpecular, img.at(x, y, spec));
      s.maxStep = std::max(s.maxStep, std::abs(img.at(x + 1, y, dir) - img.at(x, y, dir)));
    }
  return s;
}

TEST(ShadingModels, FlatGouraudAndPhongDifferAsTheTextSays) {
  const Shot flat = render(ShadingModel::Flat), gouraud = render(ShadingModel::Gouraud),
             phong = render(ShadingModel::Phong);
  std::printf(
      "distinct: flat %zu gouraud %zu phong %zu; max step flat %.3g gouraud %.3g; peak specular "
      "gouraud %.3g phong %.3g\n",
      flat.diffuseValues.size(), gouraud.diffuseValues.size(), phong.diffuseValues.size(), flat.maxStep,
      gouraud.maxStep, gouraud.peakSpecular, phong.peakSpecular);
  // Flat: one value per facet (a directional lamp: the Lambert term is constant on a
  // plane), so few distinct values and visible steps between facets.
  EXPECT_LE(flat.diffuseValues.size(), 40u);
  // Gouraud and Phong: smooth, a different value at nearly every pixel.
  EXPECT_GT(gouraud.diffuseValues.size(), 1000u);
  EXPECT_GT(phong.diffuseValues.size(), 1000u);
  EXPECT_LT(gouraud.maxStep, 0.5f * flat.maxStep) << "interpolated values have no steps";
  // The highlight (n_s = 400, narrower than a facet) lies inside a polygon: Phong finds
  // it per pixel; Gouraud, lighting only the vertices, misses most of it.
  EXPECT_GT(phong.peakSpecular, 0.3f);
  EXPECT_LT(gouraud.peakSpecular, 0.5f * phong.peakSpecular);
}

}  // namespace
}  // namespace radray
