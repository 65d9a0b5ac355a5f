// Texture, bump and reflection mapping against hand-computed values: a textured quad and
// a bump-mapped plane under lamps, a mirror sphere with a reflection map, the no-uv error,
// and the radiosity solve's per-element mean albedo.
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "raytrace/integrator.h"
#include "raytrace/path.h"
#include "raytrace/whitted.h"
#include "scene_builder.h"
#include "tests/temp_dir.h"

namespace radray {
namespace {

using test::addMaterial;
using test::addShape;

using test::TempDir;

/// Writes a float image (row 0 = the image's top) with OIIO.
void writeFloatImage(const std::string& path, int w, int h, int nc, const std::vector<float>& px) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(w, h, nc, OIIO::TypeDesc::FLOAT);
  ASSERT_TRUE(out->open(path, spec));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, px.data()));
  out->close();
}

/// A 16 x 16 RGB texture of 2 x 2 blocks of 8 x 8 texels: top-left, top-right,
/// bottom-left, bottom-right colours.
const Rgb kBlocks[4] = {{0.9f, 0.1f, 0.1f}, {0.1f, 0.8f, 0.2f}, {0.2f, 0.3f, 0.9f}, {0.7f, 0.7f, 0.05f}};
void writeChecker(const std::string& path) {
  std::vector<float> px(16 * 16 * 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) px[(y * 16 + x) * 3 + c] = kBlocks[(y / 8) * 2 + x / 8][c];
  writeFloatImage(path, 16, 16, 3, px);
}
/// The block under (u, v) (v up: v > 0.5 is the image's top half).
Rgb blockAt(Vec2 uv) { return kBlocks[(uv.y > 0.5f ? 0 : 2) + (uv.x > 0.5f ? 1 : 0)]; }

Image render(const PreparedScene& scene, const Integrator& integrator) {
  RunStats stats;
  return renderImage(scene, integrator, test::jobFor(scene, 1, 0), nullptr, stats);
}

TEST(Mapping, TexturedQuadUnderPointLampMatchesHandComputedPixels) {
  TempDir tmp("mapping");
  writeChecker(tmp.file("checker.exr"));
  SceneDesc d;
  const int mat = addMaterial(d, "checker", Rgb(0.0f));
  d.materials[mat].kdMap.path = tmp.file("checker.exr");
  // The rectangle scaled by 2: world [-2, 2]^2, uv = (x / 2 + 1) / 2.
  addShape(d, "quad", makeRectangle(), test::scaleMatrix(2, 2, 1), mat);
  LightDesc lamp;
  lamp.position = DVec3(0.3, -0.2, 2.0);
  lamp.intensity = Rgb(12.0f);  // W/sr
  d.lights.push_back(lamp);
  test::lookDown(d, 5.0, 4.0, 32, 32);  // 0.5 texel per pixel: no MIP blur
  auto scene = prepareScene(d);
  const Image img = render(*scene, WhittedIntegrator(*scene));
  int checked = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      const Vec3 p = test::pixelOnGround(d, x, y);
      const Vec2 uv((p.x / 2 + 1) / 2, (p.y / 2 + 1) / 2);
      // Only pixels 2 texels (1/8 in uv) or more inside a block: there the filter sees one colour.
      const auto inside = [](float t) { return std::abs(t - 0.5f) > 0.125f && t > 0.125f && t < 0.875f; };
      if (!inside(uv.x) || !inside(uv.y)) continue;
      const Vec3 l = Vec3(lamp.position) - p;
      const float dist = glm::length(l), cosT = l.z / dist;
      const Rgb kd = blockAt(uv);
      for (int c = 0; c < 3; ++c) {
        const double expected =
            kd[c] * lamp.intensity[c] * cosT / (kPi * dist * dist);  // k_d I cos / (pi d^2)
        ASSERT_NEAR(img.at(x, y, c), expected, 1e-5 + 1e-4 * expected)
            << "pixel " << x << "," << y << " ch " << c;
      }
      ++checked;
    }
  EXPECT_EQ(checked, 4 * 8 * 8);  // 8 x 8 pixels per block
}

TEST(Mapping, BumpRampTiltsTheNormalByTheHandComputedAngle) {
  // Height h(u, v) = u (a linear ramp, 64 texels, clamped); the plane spans 4 m per unit u,
  // so dP/du = (4, 0, 0), dP/dv = (0, 4, 0) and with bump_scale s:
  // n' = normalize((4, 0, s) x (0, 4, 0)) = normalize(-s, 0, 4): s = 4 tilts it 45 deg to -x.
  TempDir tmp("mapping");
  std::vector<float> ramp(64 * 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 64; ++x) ramp[y * 64 + x] = (x + 0.5f) / 64.0f;
  writeFloatImage(tmp.file("ramp.exr"), 64, 4, 1, ramp);
  SceneDesc d;
  const Rgb kd(0.6f, 0.5f, 0.4f);
  const int mat = addMaterial(d, "bumpy", kd);
  d.materials[mat].bumpMap.path = tmp.file("ramp.exr");
  d.materials[mat].bumpMap.wrap = TextureWrap::Clamp;
  d.materials[mat].bumpScale = 4.0f;
  addShape(d, "plane", makeRectangle(), test::scaleMatrix(2, 2, 1), mat);
  LightDesc sun;
  sun.type = LightType::Directional;
  const Vec3 wi = glm::normalize(Vec3(-0.6f, 0.0f, 0.8f));  // toward the light
  sun.direction = DVec3(-wi);
  sun.irradiance = Rgb(3.0f);  // W/m^2
  d.lights.push_back(sun);
  test::lookDown(d, 5.0, 4.0, 32, 32);
  auto scene = prepareScene(d);
  const Image img = render(*scene, WhittedIntegrator(*scene));
  const Vec3 nb = glm::normalize(Vec3(-1.0f, 0.0f, 1.0f));
  const float cosBumped = glm::dot(nb, wi);  // 0.98995; the flat plane would give 0.8
  for (int y = 4; y < 28; y += 5)
    for (int x = 4; x < 28; x += 5)
      for (int c = 0; c < 3; ++c) {
        const double expected = kd[c] * 3.0 * cosBumped / kPi;  // k_d E cos' / pi
        EXPECT_NEAR(img.at(x, y, c), expected, 2e-4 * expected) << "pixel " << x << "," << y;
      }
  // The shading normal is what the bump made it.
  SurfacePoint sp = scene->surfacePoint([&] {
    Hit h;
    h.shape = 0;
    h.prim = 0;
    h.b1 = 0.3f;
    h.b2 = 0.3f;
    return h;
  }());
  scene->materialAt(sp, Vec3(0, 0, -1), scene->cameraFootprint);
  EXPECT_NEAR(sp.ns.x, nb.x, 1e-4f);
  EXPECT_NEAR(sp.ns.z, nb.z, 1e-4f);
}

/// A 64 x 32 lat-long map of 8 x 4 blocks, each its own colour.
std::shared_ptr<const EnvironmentImage> blockMap() {
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 64;
  img->height = 32;
  img->rgb.resize(64 * 32 * 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const int b = (y / 8) * 8 + x / 8;
      img->rgb[(y * 64 + x) * 3 + 0] = 0.1f + 0.8f * static_cast<float>(b % 8) / 7.0f;
      img->rgb[(y * 64 + x) * 3 + 1] = 0.1f + 0.8f * static_cast<float>(b / 8) / 3.0f;
      img->rgb[(y * 64 + x) * 3 + 2] = 0.5f;
    }
  return img;
}

TEST(Mapping, MirrorSphereReflectsTheReflectionMapInTheHandComputedDirection) {
  SceneDesc d;
  const int mat = addMaterial(d, "chrome", Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(1.0f));
  d.materials[mat].reflectionMap.type = EnvironmentType::Map;
  d.materials[mat].reflectionMap.image = blockMap();
  addShape(d, "ball", makeSphere(192, 96), DMat4(1.0), mat);
  d.render.ambient = Rgb(0.25f);  // the scene's own light at infinity: NOT what the mirror shows
  test::lookDown(d, 5.0, 2.4, 48, 48);
  auto scene = prepareScene(d);
  const Environment reference(d.materials[mat].reflectionMap, Rgb(0.0f));
  const Image whitted = render(*scene, WhittedIntegrator(*scene));
  const Image path = render(*scene, PathIntegrator(*scene));
  int checked = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      const Vec3 g = test::pixelOnGround(d, x, y);
      const float r2 = g.x * g.x + g.y * g.y;
      if (r2 > 0.6f) continue;  // well inside the silhouette
      // Hit point on the unit sphere seen from +z, n = p, wo = +z: r = 2 (n.wo) n - wo.
      const Vec3 n(g.x, g.y, std::sqrt(1.0f - r2));
      const Vec3 r = 2.0f * n.z * n - Vec3(0, 0, 1);
      const Rgb expected = reference.radiance(r);
      // Only where the map is constant around r (the tessellated normal is ~1e-4 off).
      bool flat = true;
      for (const Vec3 e : {Vec3(0.03f, 0, 0), Vec3(-0.03f, 0, 0), Vec3(0, 0.03f, 0), Vec3(0, -0.03f, 0),
                           Vec3(0, 0, 0.03f), Vec3(0, 0, -0.03f)})
        flat = flat && glm::length(reference.radiance(r + e) - expected) < 1e-6f;
      if (!flat) continue;
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(whitted.at(x, y, c), expected[c], 1e-4) << "whitted pixel " << x << "," << y;
        ASSERT_NEAR(path.at(x, y, c), expected[c], 1e-4) << "path pixel " << x << "," << y;
      }
      ++checked;
    }
  EXPECT_GT(checked, 200);
  // A traced mirror would show the ambient 0.25 instead: the map is what is read.
  const Rgb centre = reference.radiance(Vec3(0, 0, 1));
  EXPECT_GT(std::abs(centre.x - 0.25f), 0.05f);
}

TEST(Mapping, TextureOnShapeWithoutUvsIsAnErrorNamingFileLineShapeAndMaterial) {
  TempDir tmp("mapping");
  writeChecker(tmp.file("checker.exr"));
  SceneDesc d;
  const int mat = addMaterial(d, "wood", Rgb(0.0f));
  d.materials[mat].kdMap.path = tmp.file("checker.exr");
  TriMesh m = makeRectangle();
  m.uvs.clear();
  ShapeDesc& s = addShape(d, "blob", m, DMat4(1.0), mat);
  s.loc = SourceLoc{"scene.json", 12, 5};
  try {
    prepareScene(d);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(),
                 "scene.json:12:5: error: shape 'blob' has no texture coordinates (uv), but its material "
                 "'wood' has a kd map; give the mesh uvs or remove the map");
  }
}

TEST(Mapping, JsonTexturedMeshWithoutUvsFailsAtTheShapesLine) {
  TempDir tmp("mapping");
  writeChecker(tmp.file("checker.exr"));
  const std::string path = tmp.file("scene.json");
  std::ofstream(path) << "{\n"
                         "  \"materials\": {\"wood\": {\"kd\": {\"texture\": \"checker.exr\"}}},\n"
                         "  \"shapes\": [\n"
                         "    {\"type\": \"triangles\", \"id\": \"blob\", \"material\": \"wood\",\n"
                         "     \"positions\": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], \"indices\": [[0, 1, 2]]}\n"
                         "  ]\n"
                         "}\n";
  const SceneDesc d = loadScene(path);
  try {
    prepareScene(d);
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()), path +
                                         ":4:5: error: shape 'blob' has no texture coordinates (uv), but its "
                                         "material 'wood' has a kd map; give the mesh uvs or remove the map");
  }
}

TEST(Mapping, RadiosityElementAlbedoIsTheMapsMeanOverTheElement) {
  TempDir tmp("mapping");
  writeChecker(tmp.file("checker.exr"));
  SceneDesc d;
  const int mat = addMaterial(d, "checker", Rgb(0.0f));
  d.materials[mat].kdMap.path = tmp.file("checker.exr");
  addShape(d, "quad", makeRectangle(), DMat4(1.0), mat);
  auto scene = prepareScene(d);
  // Triangle 0 is (v0, v1, v2) = uv (0,0), (1,0), (1,1), so uv = (b1 + b2, b2); an element
  // at uv (0.65..0.75, 0.2..0.3), more than 2 texels inside the bottom-right block.
  const Vec2 small[3] = {{0.45f, 0.2f}, {0.55f, 0.2f}, {0.4f, 0.3f}};
  const Rgb a = scene->meanAlbedo(0, 0, small);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], kBlocks[3][c], 1e-4);
  // The whole triangle (uv below the diagonal): by area the bottom-right block holds 1/2
  // of it, bottom-left and top-right 1/4 each (the diagonal halves them), top-left none.
  const Vec2 whole[3] = {{0.0f, 0.0f}, {1.0f, 0.0f}, {0.0f, 1.0f}};
  const Rgb mean = scene->meanAlbedo(0, 0, whole);
  const Rgb exact = 0.5f * kBlocks[3] + 0.25f * kBlocks[2] + 0.25f * kBlocks[1];
  // 16 equal-area strata (their edges fall on the block edges here), each lookup filtered:
  // measured at most 0.013 from the exact area mean (the filters reach across block edges).
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(mean[c], exact[c], 0.02) << c;
  // And the prepared material's constant kd is the map's mean (for lobe choices, analysis).
  for (int c = 0; c < 3; ++c)
    EXPECT_NEAR(scene->materials[mat].kd[c],
                (kBlocks[0][c] + kBlocks[1][c] + kBlocks[2][c] + kBlocks[3][c]) / 4.0f, 1e-5);
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

TEST(Mapping, GalleryScenePreparesWithEveryMapAndRendersFinite) {
  const SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/gallery/gallery.json");
  auto scene = prepareScene(d);
  const auto mat = [&](const std::string& name) -> const Material& {
    const int i = d.findMaterial(name);
    EXPECT_GE(i, 0) << name;
    return scene->materials[static_cast<size_t>(std::max(i, 0))];
  };
  EXPECT_GE(mat("floor").kdMap, 0);
  EXPECT_GE(mat("textured").kdMap, 0);
  EXPECT_GE(mat("wall").bumpMap, 0);
  EXPECT_GE(mat("bumped").bumpMap, 0);
  EXPECT_TRUE(mat("refl_map").reflectionMap != nullptr);
  EXPECT_EQ(scene->textures->size(), 4u);  // two kd maps and the one brick image as two bump maps
  // The 8-bit checker is decoded: its cream tiles (sRGB 0.72 0.62 0.46 written from
  // linear) average with the slate ones, so the mean kd is well below the sRGB mean.
  EXPECT_LT(mat("floor").kd.x, 0.5f);
  WhittedIntegrator w(*scene);
  RunStats stats;
  RenderJob job = test::jobFor(*scene, 1, 0);
  job.width = 32;
  job.height = 16;
  const Image img = renderImage(*scene, w, job, nullptr, stats);
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      for (int c = 0; c < 3; ++c) ASSERT_TRUE(std::isfinite(img.at(x, y, c)));
}

}  // namespace
}  // namespace radray
