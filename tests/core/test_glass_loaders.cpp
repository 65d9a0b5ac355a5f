// Glass in every scene format: each loader maps its glass onto GlassType field by field
// (type, ior, tints, no other lobe) and warns, in exact words, where it approximates.
#include <gtest/gtest.h>

#include <string>

#include "core/scene_desc.h"
#include "radray/error.h"
#include "tests/temp_dir.h"

namespace radray {
namespace {

void expectRgb(const Rgb& c, float r, float g, float b, float tol = 1e-6f) {
  EXPECT_NEAR(c.x, r, tol);
  EXPECT_NEAR(c.y, g, tol);
  EXPECT_NEAR(c.z, b, tol);
}

const MaterialDesc& named(const SceneDesc& d, const std::string& name) {
  for (const MaterialDesc& m : d.materials)
    if (m.name == name) return m;
  ADD_FAILURE() << "no material " << name;
  static const MaterialDesc none;
  return none;
}

/// Glass and nothing else: no diffuse, glossy or mirror lobe, both sides.
void expectOnlyGlass(const MaterialDesc& m) {
  expectRgb(m.kd, 0, 0, 0);
  expectRgb(m.ks, 0, 0, 0);
  expectRgb(m.kr, 0, 0, 0);
  EXPECT_TRUE(m.twoSided) << m.name;
}

std::vector<std::string> messages(const SceneDesc& d) {
  std::vector<std::string> out;
  for (const Diagnostic& w : d.warnings) out.push_back(w.message);
  return out;
}

TEST(GlassLoaders, MitsubaDielectricThinAndRough) {
  const test::TempDir dir("glass-mitsuba");
  const std::string path = dir.write("glass.xml", R"(<scene version="3.0.0">
	<bsdf type="dielectric" id="Water">
		<string name="int_ior" value="water"/>
		<rgb name="specular_transmittance" value="0.9, 0.95, 1"/>
	</bsdf>
	<bsdf type="dielectric" id="Bk7"/>
	<bsdf type="thindielectric" id="Pane">
		<float name="int_ior" value="1.5"/>
		<float name="ext_ior" value="1"/>
		<rgb name="specular_reflectance" value="0.5, 0.5, 0.5"/>
	</bsdf>
	<bsdf type="roughdielectric" id="Frosted">
		<float name="alpha" value="0.2"/>
		<string name="distribution" value="ggx"/>
	</bsdf>
	<sensor type="perspective"/>
</scene>
)");
  const SceneDesc d = loadMitsubaScene(path);
  // Mitsuba's ior table: water 1.333 against air 1.000277.
  const MaterialDesc& water = named(d, "Water");
  EXPECT_EQ(water.glass, GlassType::Dielectric);
  EXPECT_NEAR(water.ior, 1.333 / 1.000277, 1e-6);
  expectRgb(water.glassTransmit, 0.9f, 0.95f, 1.0f);
  expectRgb(water.glassReflect, 1, 1, 1);
  expectOnlyGlass(water);
  // Mitsuba's defaults: bk7 1.5046 in air.
  EXPECT_NEAR(named(d, "Bk7").ior, 1.5046 / 1.000277, 1e-6);
  const MaterialDesc& pane = named(d, "Pane");
  EXPECT_EQ(pane.glass, GlassType::Thin);
  EXPECT_FLOAT_EQ(pane.ior, 1.5f);
  expectRgb(pane.glassReflect, 0.5f, 0.5f, 0.5f);
  expectRgb(pane.glassTransmit, 1, 1, 1);
  expectOnlyGlass(pane);
  const MaterialDesc& frosted = named(d, "Frosted");
  EXPECT_EQ(frosted.glass, GlassType::Dielectric);
  EXPECT_NEAR(frosted.ior, 1.5046 / 1.000277, 1e-6);
  expectOnlyGlass(frosted);
  ASSERT_EQ(d.warnings.size(), 1u) << ::testing::PrintToString(messages(d));
  EXPECT_EQ(d.warnings[0].message,
            "bsdf 'roughdielectric' is approximated as a smooth dielectric (its roughness alpha 0.2 is not "
            "modelled)");
  EXPECT_EQ(d.warnings[0].loc.str(), path + ":12:2");
}

TEST(GlassLoaders, PbrtDielectricAndThinDielectric) {
  const test::TempDir dir("glass-pbrt");
  const std::string path = dir.write("glass.pbrt", R"(Camera "perspective"
WorldBegin
MakeNamedMaterial "water" "string type" "dielectric" "float eta" 1.33
MakeNamedMaterial "pane" "string type" "thindielectric"
MakeNamedMaterial "frosted" "string type" "dielectric" "bool remaproughness" false "float roughness" 0.25
MakeNamedMaterial "crown" "string type" "dielectric" "spectrum eta" "glass-BK7"
NamedMaterial "water"
Shape "sphere"
NamedMaterial "pane"
Shape "sphere"
NamedMaterial "frosted"
Shape "sphere"
NamedMaterial "crown"
Shape "sphere"
)");
  const SceneDesc d = loadPbrtScene(path);
  const MaterialDesc& water = named(d, "water");
  EXPECT_EQ(water.glass, GlassType::Dielectric);
  EXPECT_FLOAT_EQ(water.ior, 1.33f);
  expectRgb(water.glassReflect, 1, 1, 1);
  expectRgb(water.glassTransmit, 1, 1, 1);
  expectOnlyGlass(water);
  const MaterialDesc& pane = named(d, "pane");
  EXPECT_EQ(pane.glass, GlassType::Thin);
  EXPECT_FLOAT_EQ(pane.ior, 1.5f);  // pbrt's default eta
  expectOnlyGlass(pane);
  const MaterialDesc& frosted = named(d, "frosted");
  EXPECT_EQ(frosted.glass, GlassType::Dielectric);
  expectOnlyGlass(frosted);
  // pbrt's named glass spectrum, at its mean over the visible range (no dispersion).
  EXPECT_NEAR(named(d, "crown").ior, 1.52, 0.01);
  int rough = 0;
  for (const Diagnostic& w : d.warnings) {
    EXPECT_EQ(w.message.find("radray has no glass"), std::string::npos) << w.message;
    if (w.message.find("smooth dielectric") == std::string::npos) continue;
    ++rough;
    EXPECT_EQ(
        w.message,
        "material 'frosted' (dielectric) is approximated as a smooth dielectric (its roughness, alpha 0.25, "
        "is not modelled)");
    EXPECT_EQ(w.loc.str(), path + ":5:1");
  }
  EXPECT_EQ(rough, 1) << ::testing::PrintToString(messages(d));
}

TEST(GlassLoaders, BadIorIsAnErrorAtItsValue) {
  const test::TempDir dir("glass-bad-ior");
  const std::string pbrt =
      dir.write("bad.pbrt",
                "Camera \"perspective\"\nWorldBegin\nMakeNamedMaterial \"g\" \"string type\" \"dielectric\" "
                "\"float eta\" -1\nNamedMaterial \"g\"\nShape \"sphere\"\n");
  try {
    loadPbrtScene(pbrt);
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              pbrt + ":3:62: error: 'eta' of material 'g' (dielectric) must be positive, got -1");
  }
  const std::string xml = dir.write(
      "bad.xml",
      "<scene version=\"3.0.0\">\n<bsdf type=\"thindielectric\">\n<float name=\"int_ior\" value=\"0.5\"/>\n"
      "</bsdf>\n</scene>\n");
  try {
    loadMitsubaScene(xml);
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              xml + ":3:30: error: parameter 'int_ior' of bsdf 'thindielectric' must be in [1, 10)");
  }
}

TEST(GlassLoaders, ObjIllumFourIsAThinPaneWithoutNi) {
  const test::TempDir dir("glass-obj");
  dir.write("pane.mtl", "newmtl window\nKd 0.5 0.5 0.5\nKs 0.2 0.2 0.2\nd 0.3\nillum 4\n");
  const std::string path =
      dir.write("pane.obj", "mtllib pane.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl window\nf 1 2 3\n");
  SceneDesc desc;
  const SourceLoc loc{"scene.json", 3, 7};
  const auto shapes = loadMeshFile(path, loc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const MaterialDesc& m = desc.materials.at(static_cast<size_t>(shapes[0].material));
  EXPECT_EQ(m.glass, GlassType::Thin);
  EXPECT_FLOAT_EQ(m.ior, 1.5f);
  expectRgb(m.glassTransmit, 1, 1, 1);
  expectOnlyGlass(m);
  ASSERT_EQ(desc.warnings.size(), 1u) << ::testing::PrintToString(messages(desc));
  EXPECT_EQ(
      desc.warnings[0].message,
      "material 'window' of '" + path +
          "': illum 4 is read as a thin glass pane of ior 1.5 (no Ni other than 1 given); its Kd, Ks, Ns "
          "and d are not used (glass reflects and transmits by Fresnel)");
}

TEST(GlassLoaders, JsonGlassObject) {
  const test::TempDir dir("glass-json");
  const std::string path = dir.write("glass.json", R"({
  "materials": {
    "ball": {"glass": {"type": "dielectric", "ior": 1.33, "transmittance": [0.9, 1, 0.9]}},
    "pane": {"glass": {"type": "thin", "reflectance": 0.5}},
    "plain": {"glass": {"type": "dielectric"}}
  },
  "shapes": [{"type": "sphere", "material": "ball"}, {"type": "rectangle", "material": "pane"},
             {"type": "rectangle", "material": "plain"}]
})");
  const SceneDesc d = loadJsonScene(path);
  const MaterialDesc& ball = named(d, "ball");
  EXPECT_EQ(ball.glass, GlassType::Dielectric);
  EXPECT_FLOAT_EQ(ball.ior, 1.33f);
  expectRgb(ball.glassTransmit, 0.9f, 1.0f, 0.9f);
  expectRgb(ball.glassReflect, 1, 1, 1);
  expectOnlyGlass(ball);
  const MaterialDesc& pane = named(d, "pane");
  EXPECT_EQ(pane.glass, GlassType::Thin);
  EXPECT_FLOAT_EQ(pane.ior, 1.5f);
  expectRgb(pane.glassReflect, 0.5f, 0.5f, 0.5f);
  EXPECT_FLOAT_EQ(named(d, "plain").ior, 1.5f);
  EXPECT_TRUE(d.warnings.empty()) << ::testing::PrintToString(messages(d));
}

/// The message of the SceneError loading `text` as a JSON scene throws.
std::string jsonError(const test::TempDir& dir, const std::string& text) {
  const std::string path = dir.write("bad.json", text);
  try {
    loadJsonScene(path);
  } catch (const SceneError& e) {
    std::string s = e.what();
    const size_t at = s.find(path);
    return at == std::string::npos ? s : s.substr(at + path.size());
  }
  return "no error";
}

TEST(GlassLoaders, JsonGlassErrorsNameTheValueAndItsPlace) {
  const test::TempDir dir("glass-json-bad");
  const std::string shapes = R"(, "shapes": [{"type": "sphere", "material": "g"}]})";
  EXPECT_EQ(jsonError(dir, R"({"materials": {"g": {"glass": {"type": "frosted"}}})" + shapes),
            ":1:40: error: unknown glass type 'frosted'; valid values: dielectric, thin");
  EXPECT_EQ(jsonError(dir, R"({"materials": {"g": {"glass": {"ior": 1.5}}})" + shapes),
            ":1:31: error: 'glass' needs 'type' (\"dielectric\" or \"thin\")");
  EXPECT_EQ(jsonError(dir, R"({"materials": {"g": {"glass": {"type": "thin", "ior": -1}}})" + shapes),
            ":1:55: error: 'ior' must be positive, got -1");
  EXPECT_EQ(jsonError(dir, R"({"materials": {"g": {"glass": {"type": "thin", "iro": 1.2}}})" + shapes),
            ":1:48: error: unknown key 'iro' in glass; valid keys: ior, reflectance, transmittance, type");
  EXPECT_EQ(
      jsonError(dir, R"({"materials": {"g": {"kd": 0.5, "glass": {"type": "thin"}}})" + shapes),
      ":1:16: error: material 'g': glass cannot have kd, ks or kr (its lobes are Fresnel reflection and "
      "transmission)");
}

TEST(GlassLoaders, GltfTransmissionIorAndVolume) {
  const std::string path = std::string(RADRAY_SOURCE_DIR) + "/tests/data/gltf/glass.gltf";
  const SceneDesc d = loadScene(path);
  const MaterialDesc& bottle = named(d, "bottle");
  EXPECT_EQ(bottle.glass, GlassType::Dielectric);  // KHR_materials_volume: it has a thickness
  EXPECT_FLOAT_EQ(bottle.ior, 1.33f);
  expectRgb(bottle.glassTransmit, 0.9f, 1.0f, 0.9f);
  expectOnlyGlass(bottle);
  const MaterialDesc& window = named(d, "window");
  EXPECT_EQ(window.glass, GlassType::Thin);  // thin-walled without a volume
  EXPECT_FLOAT_EQ(window.ior, 1.5f);
  expectRgb(window.glassTransmit, 1, 1, 1);
  expectOnlyGlass(window);
  std::vector<std::string> glassWarnings;
  for (const Diagnostic& w : d.warnings)
    if (w.message.find("transmission is read") != std::string::npos) glassWarnings.push_back(w.message);
  ASSERT_EQ(glassWarnings.size(), 2u) << ::testing::PrintToString(messages(d));
  EXPECT_EQ(glassWarnings[0],
            "transmission is read as a smooth dielectric (KHR_materials_volume) of ior 1.33");
  EXPECT_EQ(
      glassWarnings[1],
      "transmission is read as a thin glass pane (thin-walled) of ior 1.5; transmissionFactor 0.8 is read "
      "as 1; roughness 0.2 is read as 0 (smooth)");
}

}  // namespace
}  // namespace radray
