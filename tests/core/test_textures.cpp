// Texture maps: sRGB decoding of 8-bit colour maps (before filtering), MIP-mapped lookups
// over a footprint, the loaders' map keys (JSON, OBJ/MTL, Mitsuba bitmap) and their errors.
#include <OpenImageIO/imageio.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/scene_desc.h"
#include "core/texture.h"
#include "tests/temp_dir.h"

namespace radray {
namespace {

using test::TempDir;

/// An 8-bit image (row 0 on top), written with OIIO.
void writeU8(const std::string& path, int w, int h, int nc, const std::vector<unsigned char>& px) {
  auto out = OIIO::ImageOutput::create(path);
  ASSERT_TRUE(out) << OIIO::geterror();
  ASSERT_TRUE(out->open(path, OIIO::ImageSpec(w, h, nc, OIIO::TypeDesc::UINT8)));
  ASSERT_TRUE(out->write_image(OIIO::TypeDesc::UINT8, px.data()));
  out->close();
}

/// The sRGB decoding (IEC 61966-2-1).
double srgbToLinear(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

TEST(Textures, EightBitColourMapIsDecodedFromSrgbAndDataMapIsNot) {
  TempDir tmp("textures");
  const unsigned char rgb[3] = {200, 128, 30};
  std::vector<unsigned char> px;
  for (int i = 0; i < 16; ++i) px.insert(px.end(), rgb, rgb + 3);
  writeU8(tmp.file("c.png"), 4, 4, 3, px);
  TextureStore store;
  TextureDesc d;
  d.path = tmp.file("c.png");
  const int colour = store.add(d, TextureUse::Color, "material 'm'");
  const int data = store.add(d, TextureUse::Data, "material 'm'");
  d.encoding = TextureEncoding::Linear;
  const int forcedLinear = store.add(d, TextureUse::Color, "material 'm'");
  const TextureSample c = store.lookup(colour, Vec2(0.4f, 0.6f), Vec2(0.01f, 0), Vec2(0, 0.01f));
  const TextureSample r = store.lookup(data, Vec2(0.4f, 0.6f), Vec2(0.01f, 0), Vec2(0, 0.01f));
  const TextureSample f = store.lookup(forcedLinear, Vec2(0.4f, 0.6f), Vec2(0.01f, 0), Vec2(0, 0.01f));
  for (int k = 0; k < 3; ++k) {
    // sRGB 200 -> 0.5776, 128 -> 0.2158, 30 -> 0.0130; OIIO's conversion is within 1e-4.
    EXPECT_NEAR(c.value[k], srgbToLinear(rgb[k] / 255.0), 1e-4) << k;
    EXPECT_NEAR(store.mean(colour)[k], srgbToLinear(rgb[k] / 255.0), 1e-4) << k;
    EXPECT_NEAR(r.value[k], rgb[k] / 255.0, 1e-6) << k;
    EXPECT_NEAR(f.value[k], rgb[k] / 255.0, 1e-6) << k;
  }
}

TEST(Textures, FootprintOfManyTexelsAveragesLinearValues) {
  // An 8 x 8 black / white (0 / 255) checker. A pixel covering the whole map must read the
  // mean of the linear values, 0.5; filtering the sRGB values and decoding after would
  // give srgbToLinear(0.5) = 0.214. A tiny footprint reads the texel itself.
  TempDir tmp("textures");
  std::vector<unsigned char> px;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) px.push_back((x + y) % 2 ? 255 : 0);
  writeU8(tmp.file("checker.png"), 8, 8, 1, px);
  TextureStore store;
  TextureDesc d;
  d.path = tmp.file("checker.png");
  const int id = store.add(d, TextureUse::Color, "material 'm'");
  EXPECT_EQ(store.channels(id), 1);
  const TextureSample wide = store.lookup(id, Vec2(0.5f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f));
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(wide.value[k], 0.5, 0.02) << k;  // grey in all three
  // Texel (0, 0) (top-left, black) and (1, 0) (white): centres at u = 1/16, 3/16, v = 15/16.
  EXPECT_NEAR(store.lookup(id, Vec2(1.0f / 16, 15.0f / 16), Vec2(1e-4f, 0), Vec2(0, 1e-4f)).value.x, 0.0,
              0.02);
  EXPECT_NEAR(store.lookup(id, Vec2(3.0f / 16, 15.0f / 16), Vec2(1e-4f, 0), Vec2(0, 1e-4f)).value.x, 1.0,
              0.02);
}

TEST(Textures, UnreadableTextureIsASceneErrorAtTheMap) {
  TempDir tmp("textures");
  TextureStore store;
  TextureDesc d;
  d.path = tmp.file("missing.png");
  d.loc = SourceLoc{"scene.json", 3, 9};
  try {
    store.add(d, TextureUse::Color, "material 'm'");
    FAIL() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              "scene.json:3:9: error: material 'm': cannot read texture '" + d.path + "': no such file");
  }
  tmp.write("garbage.png", "not an image");
  d.path = tmp.file("garbage.png");
  EXPECT_THROW(store.add(d, TextureUse::Color, "material 'm'"), SceneError);
}

std::string jsonScene(const std::string& material) {
  return "{\n  \"materials\": {\n    \"m\": " + material +
         "\n  },\n  \"shapes\": [{\"type\": \"rectangle\", \"material\": \"m\"}]\n}\n";
}

std::string errorOf(const std::string& path) {
  try {
    loadJsonScene(path);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "no error";
}

TEST(Textures, JsonMapsParseRelativeToTheSceneFile) {
  TempDir tmp("textures");
  std::filesystem::create_directories(tmp.path / "tex");
  writeU8(tmp.file("tex/a.png"), 1, 1, 3, {10, 20, 30});
  const std::string path = tmp.write(
      "s.json",
      jsonScene(
          "{\"kd\": {\"texture\": \"tex/a.png\", \"scale\": 0.5, \"wrap\": \"clamp\"},\n"
          "      \"ks\": {\"texture\": \"tex/a.png\", \"scale\": 0.4, \"encoding\": \"linear\"}, \"ns\": "
          "{\"texture\": \"tex/a.png\", \"scale\": 200},\n"
          "      \"bump\": {\"texture\": \"tex/a.png\"}, \"bump_scale\": 0.002}"));
  const SceneDesc d = loadJsonScene(path);
  ASSERT_EQ(d.materials.size(), 1u);
  const MaterialDesc& m = d.materials[0];
  EXPECT_EQ(m.kdMap.path, tmp.file("tex/a.png"));
  EXPECT_EQ(m.kdMap.scale, Rgb(0.5f));
  EXPECT_EQ(m.kdMap.wrap, TextureWrap::Clamp);
  EXPECT_EQ(m.kdMap.loc.line, 3);
  EXPECT_EQ(m.ksMap.encoding, TextureEncoding::Linear);
  EXPECT_EQ(m.nsMap.scale, Rgb(200.0f));
  EXPECT_EQ(m.bumpMap.path, tmp.file("tex/a.png"));
  EXPECT_FLOAT_EQ(m.bumpScale, 0.002f);
  EXPECT_TRUE(m.hasMaps());
  for (const Diagnostic& w : d.warnings) ADD_FAILURE() << w.message;
}

TEST(Textures, JsonMapErrorsNameFileLineAndWhatIsWrong) {
  TempDir tmp("textures");
  writeU8(tmp.file("a.png"), 1, 1, 3, {10, 20, 30});
  const std::string missing = tmp.write("missing.json", jsonScene("{\"kd\": {\"texture\": \"nope.png\"}}"));
  EXPECT_EQ(errorOf(missing),
            missing + ":3:29: error: texture file '" + tmp.file("nope.png") + "' does not exist");
  const std::string noScale = tmp.write("noscale.json", jsonScene("{\"bump\": {\"texture\": \"a.png\"}}"));
  EXPECT_EQ(errorOf(noScale), noScale + ":3:11: error: 'bump' needs 'bump_scale' (metres per unit height)");
  const std::string badKey =
      tmp.write("badkey.json", jsonScene("{\"kd\": {\"texture\": \"a.png\", \"scael\": 1}}"));
  EXPECT_EQ(errorOf(badKey),
            badKey +
                ":3:38: error: unknown key 'scael' in kd texture; valid keys: encoding, scale, "
                "texture, uv_scale, wrap");
  const std::string albedo =
      tmp.write("albedo.json", jsonScene("{\"kd\": {\"texture\": \"a.png\", \"scale\": 2}}"));
  EXPECT_EQ(errorOf(albedo), albedo + ":3:47: error: 'scale' must be at most 1 (an albedo), got 2");
}

TEST(Textures, LatLongMapsWithoutAFileNameTheirObject) {
  // The reflection map and the map environment share one reader: each message names its own.
  TempDir tmp("textures");
  const std::string refl =
      tmp.write("refl.json", jsonScene("{\"kr\": 1, \"reflection_map\": {\"scale\": 2}}"));
  EXPECT_NE(errorOf(refl).find("error: 'reflection_map' needs 'file' (a lat-long image)"), std::string::npos)
      << errorOf(refl);
  const std::string env = tmp.write("env.json", "{\"environment\": {\"type\": \"map\", \"scale\": 2}}\n");
  EXPECT_NE(errorOf(env).find("error: map environment needs 'file' (a lat-long image)"), std::string::npos)
      << errorOf(env);
}

TEST(Textures, MtlMapsLoadWithKdScaleAndBumpMultiplier) {
  TempDir tmp("textures");
  writeU8(tmp.file("wood.png"), 1, 1, 3, {10, 20, 30});
  writeU8(tmp.file("height.png"), 1, 1, 1, {128});
  tmp.write("m.mtl",
            "newmtl wood\nKd 0.8 0.6 0.4\nKs 0.1 0.1 0.1\nNs 50\nmap_Kd wood.png\nmap_Ns height.png\n"
            "bump -bm 0.02 height.png\nmap_Ke wood.png\nmap_Ks gone.png\n");
  const std::string obj = tmp.write("m.obj",
                                    "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\n"
                                    "usemtl wood\nf 1/1 2/2 3/3\n");
  SceneDesc d;
  const auto shapes = loadMeshFile(obj, SourceLoc{"scene.json", 7, 12}, d, true);
  ASSERT_EQ(shapes.size(), 1u);
  ASSERT_EQ(d.materials.size(), 1u);
  const MaterialDesc& m = d.materials[0];
  EXPECT_EQ(m.kdMap.path, tmp.file("wood.png"));
  EXPECT_EQ(m.kdMap.scale, Rgb(0.8f, 0.6f, 0.4f));  // the map times Kd
  EXPECT_EQ(m.nsMap.path, tmp.file("height.png"));
  EXPECT_EQ(m.nsMap.scale, Rgb(50.0f));
  EXPECT_EQ(m.bumpMap.path, tmp.file("height.png"));
  EXPECT_FLOAT_EQ(m.bumpScale, 0.02f);
  EXPECT_FALSE(m.ksMap.present());
  EXPECT_TRUE(shapes[0].mesh->hasUvs());
  std::vector<std::string> messages;
  for (const Diagnostic& w : d.warnings) messages.push_back(w.message);
  const std::string who = "material 'wood' of '" + obj + "': ";
  // map_Ke without Ke: the map itself is the radiance (scale 1).
  EXPECT_EQ(shapes[0].emissionMap.path, tmp.file("wood.png"));
  EXPECT_EQ(shapes[0].emissionMap.scale, Rgb(1.0f));
  ASSERT_TRUE(shapes[0].emission.has_value());
  EXPECT_EQ(*shapes[0].emission, Rgb(1.0f));
  EXPECT_THAT(messages, ::testing::Not(::testing::Contains(::testing::HasSubstr("map_Ke"))));
  EXPECT_THAT(messages, ::testing::Contains(who + "map_Ks file '" + tmp.file("gone.png") +
                                            "' does not exist; the map is ignored"));
}

TEST(Textures, MitsubaBitmapIsTheDiffuseMap) {
  TempDir tmp("textures");
  writeU8(tmp.file("wood.png"), 1, 1, 3, {10, 20, 30});
  const std::string xml = tmp.write("s.xml",
                                    "<scene version=\"3.0.0\">\n"
                                    "  <bsdf type=\"diffuse\" id=\"wood\">\n"
                                    "    <texture type=\"bitmap\" name=\"reflectance\">\n"
                                    "      <string name=\"filename\" value=\"wood.png\"/>\n"
                                    "      <string name=\"wrap_mode\" value=\"clamp\"/>\n"
                                    "    </texture>\n"
                                    "  </bsdf>\n"
                                    "  <shape type=\"rectangle\"><ref id=\"wood\"/></shape>\n"
                                    "</scene>\n");
  const SceneDesc d = loadMitsubaScene(xml);
  const int wood = d.findMaterial("wood");
  ASSERT_GE(wood, 0);
  const MaterialDesc& m = d.materials[static_cast<size_t>(wood)];
  EXPECT_EQ(m.kdMap.path, tmp.file("wood.png"));
  EXPECT_EQ(m.kdMap.wrap, TextureWrap::Clamp);
  EXPECT_TRUE(m.kdMap.vDown);  // Mitsuba's v runs down the image
  EXPECT_EQ(m.kdMap.loc.line, 3);
}

TEST(Textures, MitsubaAreaEmitterRadianceBitmapIsTheEmissionMap) {
  TempDir tmp("textures");
  writeU8(tmp.file("sign.png"), 1, 1, 3, {200, 100, 50});
  const std::string xml = tmp.write("s.xml",
                                    "<scene version=\"3.0.0\">\n"
                                    "  <shape type=\"rectangle\">\n"
                                    "    <emitter type=\"area\">\n"
                                    "      <texture type=\"bitmap\" name=\"radiance\">\n"
                                    "        <string name=\"filename\" value=\"sign.png\"/>\n"
                                    "      </texture>\n"
                                    "      <texture type=\"bitmap\" name=\"glow\">\n"
                                    "        <string name=\"filename\" value=\"sign.png\"/>\n"
                                    "      </texture>\n"
                                    "    </emitter>\n"
                                    "  </shape>\n"
                                    "</scene>\n");
  const SceneDesc d = loadMitsubaScene(xml);
  ASSERT_EQ(d.shapes.size(), 1u);
  const ShapeDesc& s = d.shapes[0];
  EXPECT_EQ(s.emissionMap.path, tmp.file("sign.png"));
  EXPECT_EQ(s.emissionMap.scale, Rgb(1.0f));
  EXPECT_TRUE(s.emissionMap.vDown);
  EXPECT_EQ(s.emissionMap.loc.line, 4);
  ASSERT_TRUE(s.emission.has_value());
  std::vector<std::string> messages;
  for (const Diagnostic& w : d.warnings) messages.push_back(w.message);
  EXPECT_THAT(messages,
              ::testing::Contains("<texture name='glow'> in emitter 'area' is not mapped (supported: a "
                                  "bitmap texture named radiance); ignored"));
  // A colour map: the radiance is the decoded texel, sRGB 200 / 255 -> 0.5776 linear.
  TextureStore store;
  const int id = store.add(s.emissionMap, TextureUse::Color, "emission");
  EXPECT_NEAR(store.mean(id)[0], 0.5776f, 2e-4f);
}

}  // namespace
}  // namespace radray
