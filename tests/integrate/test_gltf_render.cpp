// glTF scenes rendered (issue 18). The Cornell box exported from Blender as glTF (scenes/cornell-gltf, built
// from scenes/cornell-box/scene.xml by make_gltf.py) renders as the Mitsuba original (issue 18): relMSE <=
// 1e-3 between the two loads at the same seed, with the path tracer and the hybrid, after the loader's unit
// conversions (emission: emissiveFactor x emissiveStrength = the Mitsuba radiance (17, 12, 4)).
#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "core/metrics.h"
#include "radray/radray.h"

namespace radray {
namespace {

const std::string kScenes = std::string(RADRAY_SOURCE_DIR) + "/scenes/";

/// Mean of the first three channels: the image's power, where a unit mistake would show.
double meanRgb(const Image& img) {
  double sum = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      for (int c = 0; c < 3; ++c) sum += img.at(x, y, c);
  return sum / (3.0 * img.width() * img.height());
}

/// relMSE of the glTF render against the Mitsuba one (same seed); `noise`: of the Mitsuba
/// render at another seed against it, the error two renders of one scene show.
double gltfAgainstMitsuba(const std::string& gltf, const std::string& method, int spp, double& noise,
                          double& meanRatio) {
  RenderOptions o;
  o.method = method;
  o.width = o.height = 48;
  o.spp = spp;
  o.seed = 11;
  const Image xml = renderScene(kScenes + "cornell-box/scene.xml", o).image;
  const Image g = renderScene(kScenes + gltf, o).image;
  meanRatio = meanRgb(g) / meanRgb(xml);
  o.seed = 12;
  noise = relMse(renderScene(kScenes + "cornell-box/scene.xml", o).image, xml);
  return relMse(g, xml);
}

TEST(GltfCornell, PathTracedGltfMatchesMitsuba) {
  // Measured (48 x 48, 256 spp): 3.9e-4, against 6.5e-4 between two Mitsuba renders at
  // seeds 11 and 12: the export's float geometry decorrelates some paths, and what is
  // left is the path tracer's noise. Mean brightness: see the printed ratio.
  double noise = 0.0, ratio = 0.0;
  const double e = gltfAgainstMitsuba("cornell-gltf/cornell-box.gltf", "path", 256, noise, ratio);
  std::printf("[measured] path: glTF vs Mitsuba relMSE %.3g (Mitsuba seed 11 vs 12: %.3g), mean ratio %.5f\n",
              e, noise, ratio);
  EXPECT_LE(e, 1e-3);
  EXPECT_LE(e, 1.5 * noise);
  EXPECT_NEAR(ratio, 1.0, 5e-3);
}

TEST(GltfCornell, HybridGlbMatchesMitsuba) {
  double noise = 0.0, ratio = 0.0;
  const double e = gltfAgainstMitsuba("cornell-gltf/cornell-box.glb", "hybrid", 16, noise, ratio);
  std::printf(
      "[measured] hybrid: glb vs Mitsuba relMSE %.3g (Mitsuba seed 11 vs 12: %.3g), mean ratio %.5f\n", e,
      noise, ratio);
  EXPECT_LE(e, 1e-3);
  EXPECT_NEAR(ratio, 1.0, 5e-3);
}

// An emissive checker texture seen head-on: glTF's uv (0, 0) is the image's top-left
// corner, so the top row of the PNG (red, green) is the top of the render, and +x is the
// image's right.
TEST(GltfRender, EmissiveTextureIsUprightAndUnmirrored) {
  RenderOptions o;
  o.method = "path";
  o.width = o.height = 32;
  o.spp = 4;
  o.seed = 1;
  const Image img =
      renderScene(std::string(RADRAY_SOURCE_DIR) + "/tests/data/gltf/emissive_quad.gltf", o).image;
  struct Expect {
    int x, y;
    float r, g, b;
  };
  for (const Expect& e :
       {Expect{8, 8, 1, 0, 0}, Expect{24, 8, 0, 1, 0}, Expect{8, 24, 0, 0, 1}, Expect{24, 24, 1, 1, 1}}) {
    SCOPED_TRACE(::testing::Message() << "pixel " << e.x << ", " << e.y);
    // Bilinear filtering of the 2 x 2 texture leaves about 4% of the neighbours there.
    EXPECT_NEAR(img.at(e.x, e.y, 0), e.r, 0.15f);
    EXPECT_NEAR(img.at(e.x, e.y, 1), e.g, 0.15f);
    EXPECT_NEAR(img.at(e.x, e.y, 2), e.b, 0.15f);
  }
}

// KHR_texture_transform, the spec's own example (offset [0, 1], rotation pi/2, scale 0.5:
// "only the lower left quadrant of the source image, rotated clockwise 90 degrees").
TEST(GltfRender, TextureTransformRotatesAndOffsetsAsTheSpecsExample) {
  RenderOptions o;
  o.method = "path";
  o.width = o.height = 32;
  o.spp = 4;
  o.seed = 1;
  const Image img =
      renderScene(std::string(RADRAY_SOURCE_DIR) + "/tests/data/gltf/emissive_quad_transform.gltf", o).image;
  // Centre: uv (0.5, 0.5) -> (0.25, 0.75), the blue texel's centre.
  EXPECT_LT(img.at(16, 16, 0), 0.1f);
  EXPECT_LT(img.at(16, 16, 1), 0.1f);
  EXPECT_GT(img.at(16, 16, 2), 0.85f);
  // Top-right corner: uv (1, 0) -> (0, 0.5), the edge between red (row 0) and blue (row 1);
  // the opposite rotation would read (0, 1.5), clamped to pure blue.
  EXPECT_NEAR(img.at(30, 1, 0), 0.45f, 0.2f);
  EXPECT_LT(img.at(30, 1, 1), 0.1f);
  EXPECT_NEAR(img.at(30, 1, 2), 0.55f, 0.2f);
}

}  // namespace
}  // namespace radray
