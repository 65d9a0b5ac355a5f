// Emission maps: an emitter's radiance is scale * texture(u, v) wherever it is read. Seen
// directly it is the map; as a lamp, a half-black map lights a point like the lit half
// alone (the corner formula); the radiosity solve emits the map's mean per element; the
// JSON form loads and the no-uv case is a clear error.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "../raytrace/scene_builder.h"
#include "integrate/hybrid.h"
#include "radiosity/radiosity.h"
#include "raytrace/path.h"
#include "raytrace/whitted.h"

namespace radray {
namespace {

std::string tempFile(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("radray-emission-map-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
           name))
      .string();
}

std::string writeTexture(const std::string& name, int w, int h, int nc, const std::vector<float>& px) {
  const std::string path = tempFile(name);
  auto out = OIIO::ImageOutput::create(path);
  EXPECT_TRUE(out && out->open(path, OIIO::ImageSpec(w, h, nc, OIIO::TypeDesc::FLOAT)));
  EXPECT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
  out->close();
  return path;
}

Image render(const PreparedScene& scene, const Integrator& integrator, int spp = 1, uint64_t seed = 0) {
  RunStats stats;
  return renderImage(scene, integrator, test::jobFor(scene, spp, seed), nullptr, stats);
}

// 2 x 2 blocks of 8 x 8 texels: top-left, top-right, bottom-left, bottom-right.
const Rgb kBlocks[4] = {{0.9f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.2f}, {0.2f, 0.3f, 0.9f}, {0.7f, 0.7f, 0.05f}};

TEST(EmissionMap, SeenDirectlyIsTheMapTimesItsScaleInEveryMethod) {
  std::vector<float> px(16 * 16 * 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) px[(y * 16 + x) * 3 + c] = kBlocks[(y / 8) * 2 + x / 8][c];
  SceneDesc d;
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  auto& panel = test::addShape(d, "panel", makeRectangle(), test::scaleMatrix(2, 2, 1), black);
  panel.emissionMap.path = writeTexture("blocks.exr", 16, 16, 3, px);
  panel.emissionMap.scale = Rgb(2.0f);
  panel.emission = panel.emissionMap.scale;
  test::lookDown(d, 5.0, 4.0, 32, 32);  // 0.5 texel per pixel
  auto scene = prepareScene(d);
  // The lamp's power reads the map's mean: 2 * the mean of the four blocks.
  Rgb mean(0.0f);
  for (const Rgb& b : kBlocks) mean += 0.25f * b;
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(scene->shapes[0].emission[c], 2.0f * mean[c], 1e-4f);
  const Image w = render(*scene, WhittedIntegrator(*scene));
  const Image p = render(*scene, PathIntegrator(*scene));
  const Image h = render(*scene, HybridIntegrator(*scene, nullptr, HybridOptions{}));
  int checked = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const Vec3 g = test::pixelOnGround(d, x, y);
      const Vec2 uv((g.x / 2 + 1) / 2, (g.y / 2 + 1) / 2);
      const auto inside = [](float t) { return std::abs(t - 0.5f) > 0.125f && t > 0.125f && t < 0.875f; };
      if (!inside(uv.x) || !inside(uv.y)) continue;
      const Rgb expected = 2.0f * kBlocks[(uv.y > 0.5f ? 0 : 2) + (uv.x > 0.5f ? 1 : 0)];
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(w.at(x, y, c), expected[c], 1e-5f) << "whitted " << x << "," << y;
        ASSERT_NEAR(p.at(x, y, c), expected[c], 1e-5f) << "path " << x << "," << y;
        ASSERT_NEAR(h.at(x, y, c), expected[c], 1e-5f) << "hybrid " << x << "," << y;
      }
      ++checked;
    }
  EXPECT_EQ(checked, 4 * 8 * 8);
}

/// A floor and, at height 1 facing down, a 2 x 2 lamp over x, y in [0, 2] whose map is 1
/// for u < 1/2 (x < 1) and 0 beyond, times 3: only the 1 x 2 half over [0, 1] x [0, 2]
/// emits. The camera's one pixel looks at the origin, below the lamp's corner.
SceneDesc halfLampScene() {
  std::vector<float> px(256 * 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 256; ++x) px[y * 256 + x] = x < 128 ? 1.0f : 0.0f;
  SceneDesc d;
  const int white = test::addMaterial(d, "floor", Rgb(1.0f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(20, 20, 1), white);
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  auto& lamp = test::addShape(
      d, "lamp", makeRectangle(),
      test::translateMatrix(1.0, 1.0, 1.0) * glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)), black);
  lamp.emissionMap.path = writeTexture("half.exr", 256, 4, 1, px);
  lamp.emissionMap.scale = Rgb(3.0f);
  // Clamped: the default periodic wrap blends texel 0 with texel 255 at u = 0, right
  // above the lit point (measured: -0.1% of E, as the formula for that strip says).
  lamp.emissionMap.wrap = TextureWrap::Clamp;
  lamp.emission = lamp.emissionMap.scale;
  test::lookDown(d, 0.5, 2.0, 1, 1);
  return d;
}

/// (k_d / pi) E at the origin from the lit 1 x 2 half: E = L pi F, F the corner formula.
double halfLampExpected() {
  const double A = 1.0, B = 2.0;
  const double F = (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
                    B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
                   (2 * M_PI);
  return 3.0 * F;
}

TEST(EmissionMap, HalfBlackLampLightsAPointLikeItsLitHalfAlone) {
  const SceneDesc d = halfLampScene();
  auto scene = prepareScene(d);
  const double expected = halfLampExpected();  // 0.7176; the whole lamp would give 0.9164
  // Measured over seeds 1-8: whitted (and the hybrid, which shares its direct light) at
  // 4096 samples within 0.10%, mean +0.01%; path at 16384 within 0.05%, mean 0.00%.
  // Bounds 3x those; a map read transposed or mirrored is off by 20% or more.
  const Image w = render(*scene, WhittedIntegrator(*scene), 4096, 7);
  EXPECT_NEAR(w.at(0, 0, 0), expected, 0.003 * expected);
  const Image p = render(*scene, PathIntegrator(*scene), 16384, 7);
  EXPECT_NEAR(p.at(0, 0, 0), expected, 0.0015 * expected);
  const Image h = render(*scene, HybridIntegrator(*scene, nullptr, HybridOptions{}), 4096, 7);
  EXPECT_NEAR(h.at(0, 0, 0), expected, 0.003 * expected);
}

TEST(EmissionMap, RadiositySolveEmitsTheMapsMeanPerElement) {
  const SceneDesc d = halfLampScene();
  auto scene = prepareScene(d);
  RadiosityOptions o;
  o.method = RadiosityMethod::Dense;
  o.elementBudget = 400;
  o.threads = 2;
  o.seed = 1;
  RunStats stats;
  auto sol = solveRadiosity(*scene, o, nullptr, stats);
  ASSERT_TRUE(sol);
  // The lamp (black, so not meshed finer) is its two triangles, split along the uv
  // diagonal: the lit half u < 1/2 covers 1/4 of one and 3/4 of the other, so their
  // exitances are pi L / 4 and 3 pi L / 4 (L = 3); the back side emits nothing.
  std::vector<double> exitance;
  double power = 0.0;
  for (int32_t leaf : sol->leaves()) {
    const ElementNode& n = sol->mesh().node(leaf);
    if (n.shape != 1) continue;
    exitance.push_back(sol->values(leaf, 0).emitted[0]);
    EXPECT_EQ(sol->values(leaf, 1).emitted[0], 0.0f);
    power += exitance.back() * n.area;
  }
  ASSERT_EQ(exitance.size(), 2u);
  std::sort(exitance.begin(), exitance.end());
  EXPECT_NEAR(exitance[0], kPi * 3.0 / 4.0, 1e-3 * kPi * 3.0 / 4.0);
  EXPECT_NEAR(exitance[1], kPi * 9.0 / 4.0, 1e-3 * kPi * 9.0 / 4.0);
  EXPECT_NEAR(power, kPi * 3.0 * 2.0, 1e-3 * kPi * 3.0 * 2.0);  // pi L times the lit 2 m^2
}

TEST(EmissionMap, ChangedMapFileInvalidatesASavedSolution) {
  // The scene hash covers every texture file's bytes: same geometry, a different map is
  // another scene.
  SceneDesc d = halfLampScene();
  auto scene = prepareScene(d);
  RadiosityOptions o;
  o.method = RadiosityMethod::Dense;
  o.elementBudget = 64;
  o.threads = 2;
  RunStats stats;
  const std::string file = tempFile("half.sol");
  solveRadiosity(*scene, o, nullptr, stats)->save(file);
  EXPECT_NO_THROW(RadiositySolution::load(file, *scene));
  // The other half lit: the same mean (so the same lamp power), another map.
  std::vector<float> px(256 * 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 256; ++x) px[y * 256 + x] = x < 128 ? 0.0f : 1.0f;
  writeTexture("half.exr", 256, 4, 1, px);
  auto changed = prepareScene(d);
  try {
    RadiositySolution::load(file, *changed);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "solution file '" + file + "' was made for another scene");
  }
  std::filesystem::remove(file);
}

TEST(EmissionMap, JsonEmissionTextureLoadsAndNeedsUvs) {
  std::vector<float> px(4 * 4 * 3, 0.5f);
  const std::string tex = writeTexture("grey.exr", 4, 4, 3, px);
  const std::string json = tempFile("scene.json");
  {
    std::ofstream f(json);
    f << "{\"shapes\": [\n"
         "  {\"type\": \"rectangle\", \"emission\": {\"texture\": \""
      << tex
      << "\", \"scale\": 4}}\n"
         "]}\n";
  }
  const SceneDesc d = loadScene(json);
  ASSERT_EQ(d.shapes.size(), 1u);
  EXPECT_EQ(d.shapes[0].emissionMap.path, tex);
  EXPECT_EQ(d.shapes[0].emissionMap.scale, Rgb(4.0f));
  auto scene = prepareScene(d);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(scene->shapes[0].emission[c], 2.0f, 1e-5f);  // 4 * 0.5

  // A mesh without uvs and an emission map: the message names the shape.
  SceneDesc bad;
  const int black = test::addMaterial(bad, "black", Rgb(0.0f));
  TriMesh m = makeRectangle();
  m.uvs.clear();
  auto& s = test::addShape(bad, "glow", m, DMat4(1.0), black);
  s.emissionMap.path = tex;
  s.emissionMap.scale = Rgb(1.0f);
  s.emission = Rgb(1.0f);
  try {
    prepareScene(bad);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "error: shape 'glow' has no texture coordinates (uv), but an emission map; "
                  "give the mesh uvs or remove the map"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace radray
