// The hybrid reads texture, bump and reflection maps from the same place as the ray
// tracers: a kd-mapped, bump-mapped plane under a lamp gives the hybrid's direct term
// equal to Whitted's at every pixel; a reflection-mapped mirror sphere shows the map.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "../raytrace/scene_builder.h"
#include "integrate/hybrid.h"
#include "raytrace/path.h"
#include "raytrace/whitted.h"

namespace radray {
namespace {

std::string writeTexture(const std::string& name, int w, int h, int nc, const std::vector<float>& px) {
  const auto path = (std::filesystem::temp_directory_path() / name).string();
  auto out = OIIO::ImageOutput::create(path);
  EXPECT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, nc, OIIO::TypeDesc::FLOAT)));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
  out->close();
  return path;
}

Image render(const PreparedScene& scene, const Integrator& integrator) {
  RunStats stats;
  return renderImage(scene, integrator, test::jobFor(scene, 1, 0), nullptr, stats);
}

/// A kd-mapped, bump-mapped 2 x 2 plane under a point lamp, seen from above at 24 x 24:
/// an 8 x 8 kd map of a smooth colour ramp and a bump map of a bump. The maps' files are
/// in d.materials[0]; the caller removes them.
SceneDesc mappedPlane() {
  std::vector<float> kd(8 * 8 * 3), h(8 * 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      kd[(y * 8 + x) * 3 + 0] = 0.1f + 0.1f * x;
      kd[(y * 8 + x) * 3 + 1] = 0.1f + 0.1f * y;
      kd[(y * 8 + x) * 3 + 2] = 0.5f;
      h[y * 8 + x] = 0.5f + 0.5f * std::sin(0.8f * x) * std::cos(0.6f * y);
    }
  SceneDesc d;
  const int mat = test::addMaterial(d, "mapped", Rgb(0.0f));
  d.materials[mat].kdMap.path = writeTexture("radray-hybrid-mapping-kd.exr", 8, 8, 3, kd);
  d.materials[mat].bumpMap.path = writeTexture("radray-hybrid-mapping-h.exr", 8, 8, 1, h);
  d.materials[mat].bumpScale = 0.3f;
  test::addShape(d, "plane", makeRectangle(), test::scaleMatrix(2, 2, 1), mat);
  LightDesc lamp;
  lamp.position = DVec3(0.5, 0.3, 1.5);
  lamp.intensity = Rgb(8.0f);
  d.lights.push_back(lamp);
  test::lookDown(d, 5.0, 4.0, 24, 24);
  return d;
}

TEST(HybridMapping, DirectLightOfAMappedPlaneEqualsWhittedsAtEveryPixel) {
  // Both methods call PreparedScene::materialAt, so the direct terms agree to rounding.
  const SceneDesc d = mappedPlane();
  const int mat = 0;
  auto scene = prepareScene(d);
  const Image w = render(*scene, WhittedIntegrator(*scene));
  const Image hy = render(*scene, HybridIntegrator(*scene, nullptr, HybridOptions{}));
  const int wd = w.channelIndex("direct.R"), hd = hy.channelIndex("direct.R");
  ASSERT_GE(wd, 0);
  ASSERT_GE(hd, 0);
  double spread = 0.0;
  for (int y = 0; y < 24; ++y)
    for (int x = 0; x < 24; ++x)
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(hy.at(x, y, hd + c), w.at(x, y, wd + c), 1e-6 + 1e-5 * w.at(x, y, wd + c));
        spread = std::max(spread, std::abs(double(w.at(x, y, wd + c)) - w.at(0, 0, wd + c)));
      }
  EXPECT_GT(spread, 0.01);  // the maps do vary across the image
  std::filesystem::remove(d.materials[mat].kdMap.path);
  std::filesystem::remove(d.materials[mat].bumpMap.path);
}

TEST(HybridMapping, FirstHitLayersAreTheSameInEveryMethod) {
  // ShadingFrame (raytrace/shading_frame.h) records the first hit for the hybrid, the
  // path tracer, Whitted and the radiosity display alike: the same albedo (the kd map's
  // value), bumped normal and depth at every pixel, bit for bit.
  const SceneDesc d = mappedPlane();
  auto scene = prepareScene(d);
  const Image ref = render(*scene, HybridIntegrator(*scene, nullptr, HybridOptions{}));
  const Image others[] = {
      render(*scene, PathIntegrator(*scene)), render(*scene, WhittedIntegrator(*scene)),
      render(*scene, RadiosityDisplayIntegrator(*scene, nullptr, RadiosityDisplayOptions{}))};
  double spread = 0.0;
  for (const Image& other : others)
    for (const char* layer : {"albedo.R", "albedo.G", "albedo.B", "N.X", "N.Y", "N.Z", "Z"}) {
      const int a = ref.channelIndex(layer), b = other.channelIndex(layer);
      ASSERT_GE(a, 0) << layer;
      ASSERT_GE(b, 0) << layer;
      for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 24; ++x) {
          ASSERT_EQ(other.at(x, y, b), ref.at(x, y, a)) << layer << " at " << x << ", " << y;
          spread = std::max(spread, std::abs(double(ref.at(x, y, a)) - ref.at(0, 0, a)));
        }
    }
  EXPECT_GT(spread, 0.01);  // the maps do vary across the image
  std::filesystem::remove(d.materials[0].kdMap.path);
  std::filesystem::remove(d.materials[0].bumpMap.path);
}

TEST(HybridMapping, ReflectionMappedMirrorShowsTheMap) {
  // A lat-long map: red above the horizon, blue below. An orthographic view straight
  // down at a mirror sphere: at the centre r = +z (horizon, mixed), near the top of the
  // image r points up (red), near the bottom down (blue).
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 32;
  img->height = 16;
  img->rgb.resize(32 * 16 * 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x) {
      img->rgb[(y * 32 + x) * 3 + 0] = y < 8 ? 0.8f : 0.05f;
      img->rgb[(y * 32 + x) * 3 + 2] = y < 8 ? 0.05f : 0.8f;
    }
  SceneDesc d;
  const int chrome = test::addMaterial(d, "chrome", Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(1.0f));
  d.materials[chrome].reflectionMap.type = EnvironmentType::Map;
  d.materials[chrome].reflectionMap.image = img;
  test::addShape(d, "ball", makeSphere(), DMat4(1.0), chrome);
  test::lookDown(d, 5.0, 2.4, 24, 24);
  auto scene = prepareScene(d);
  const Image hy = render(*scene, HybridIntegrator(*scene, nullptr, HybridOptions{}));
  // Pixel (12, 5): world y = 0.65 -> n = (0.05, 0.65, 0.76), r = 2 n_z n - z has r.y = 0.99 > 0: red.
  EXPECT_NEAR(hy.at(12, 5, 0), 0.8, 1e-4);
  EXPECT_NEAR(hy.at(12, 5, 2), 0.05, 1e-4);
  EXPECT_NEAR(hy.at(12, 18, 0), 0.05, 1e-4);  // mirrored below: blue
  EXPECT_NEAR(hy.at(12, 18, 2), 0.8, 1e-4);
}

}  // namespace
}  // namespace radray
