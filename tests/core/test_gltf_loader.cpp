// Tests of loadGltfScene (docs/gltf.md): hand-made fixtures of tests/data/gltf/ (written
// by make_fixtures.py) with the values they must give, the Blender-exported lamps and
// Cornell box (scenes/cornell-gltf/make_gltf.py) against the Mitsuba original, and the
// exact message and location of each malformed file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/gltf_loader.h"
#include "core/scene_desc.h"
#include "tests/core/shape_lookup.h"

namespace radray {
namespace {

using test::shapeById;
using ::testing::HasSubstr;

const std::string kData = std::string(RADRAY_SOURCE_DIR) + "/tests/data/gltf/";
const std::string kScenes = std::string(RADRAY_SOURCE_DIR) + "/scenes/";
constexpr double kPiD = 3.14159265358979323846;

void expectVec(const DVec3& v, double x, double y, double z, double tol = 1e-6) {
  EXPECT_NEAR(v.x, x, tol);
  EXPECT_NEAR(v.y, y, tol);
  EXPECT_NEAR(v.z, z, tol);
}
void expectRgb(const Rgb& c, double r, double g, double b, double tol = 1e-5) {
  EXPECT_NEAR(c.x, r, tol);
  EXPECT_NEAR(c.y, g, tol);
  EXPECT_NEAR(c.z, b, tol);
}
DVec3 worldVertex(const ShapeDesc& s, size_t i) {
  return transformPoint(s.toWorld, DVec3(s.mesh->positions.at(i)));
}
bool hasWarning(const SceneDesc& d, const std::string& part) {
  for (const Diagnostic& w : d.warnings)
    if (w.message.find(part) != std::string::npos) return true;
  return false;
}
const MaterialDesc& materialOf(const SceneDesc& d, const std::string& shape) {
  return d.materials.at(static_cast<size_t>(shapeById(d, shape).material));
}

TEST(GltfLoader, TrsHierarchyPlacesTheChildsVertices) {
  const SceneDesc d = loadScene(kData + "hierarchy.gltf");
  ASSERT_EQ(d.shapes.size(), 1u);
  const ShapeDesc& s = shapeById(d, "child");
  ASSERT_EQ(s.mesh->indices.size(), 1u);
  EXPECT_EQ(s.mesh->indices[0], UVec3(0, 1, 2));
  // T(1,2,3) R_z(90) S(2) of the parent, then T(1,0,0) of the child.
  expectVec(worldVertex(s, 0), 1.0, 4.0, 3.0);
  expectVec(worldVertex(s, 1), 1.0, 6.0, 3.0);
  expectVec(worldVertex(s, 2), -1.0, 4.0, 3.0);
  EXPECT_EQ(s.loc.file, kData + "hierarchy.gltf");
  EXPECT_GT(s.loc.line, 0);
}

TEST(GltfLoader, MatrixNodeAndNonIndexedMesh) {
  const SceneDesc d = loadScene(kData + "matrix_non_indexed.gltf");
  const ShapeDesc& s = shapeById(d, "m");
  ASSERT_EQ(s.mesh->indices.size(), 1u);
  EXPECT_EQ(s.mesh->indices[0], UVec3(0, 1, 2));
  expectVec(worldVertex(s, 1), 3.0, 0.0, -5.0);
  expectVec(worldVertex(s, 2), 0.0, 1.0, -5.0);
  ASSERT_TRUE(s.mesh->hasNormals());
  EXPECT_EQ(s.mesh->normals[0], Vec3(0, 0, 1));
}

TEST(GltfLoader, FirstCameraGivesFovAspectAndFrame) {
  const SceneDesc d = loadScene(kData + "camera.gltf");
  const CameraDesc& c = d.camera;
  EXPECT_EQ(c.type, CameraType::Perspective);
  EXPECT_EQ(c.fovAxis, FovAxis::Y);
  EXPECT_NEAR(c.fovDeg, 0.5 * 180.0 / kPiD, 1e-9);
  EXPECT_NEAR(c.nearClip, 0.05, 1e-12);
  EXPECT_EQ(d.film.width, 768);
  EXPECT_EQ(d.film.height, 512);
  // radray's camera looks along its +z: the glTF camera's -z, turned 90 degrees about +y
  // (glTF -z -> world -x); radray's +x (the image's left) is glTF's -x -> world +z.
  expectVec(transformPoint(c.toWorld, DVec3(0.0)), 0.0, 1.0, 5.0);
  expectVec(transformDir(c.toWorld, DVec3(0, 0, 1)), -1.0, 0.0, 0.0);
  expectVec(transformDir(c.toWorld, DVec3(0, 1, 0)), 0.0, 1.0, 0.0);
  expectVec(transformDir(c.toWorld, DVec3(1, 0, 0)), 0.0, 0.0, 1.0);
  EXPECT_TRUE(hasWarning(d, "more than one camera in the scene: the first one is used"));
}

TEST(GltfLoader, NoCameraFramesTheScenesBoundingSphere) {
  // hierarchy.gltf's triangle spans (-1, 4, 3) - (1, 6, 3): centre (0, 5, 3), radius sqrt(2).
  const SceneDesc d = loadScene(kData + "hierarchy.gltf");
  EXPECT_TRUE(hasWarning(d, "the file has no camera in its scene"));
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Smaller);
  const double dist = std::sqrt(2.0) / std::sin(d.camera.fovDeg * kPiD / 360.0);
  expectVec(transformPoint(d.camera.toWorld, DVec3(0.0)), 0.0, 5.0, 3.0 + dist, 1e-9);
  expectVec(transformDir(d.camera.toWorld, DVec3(0, 0, 1)), 0.0, 0.0, -1.0);
}

TEST(GltfLoader, PunctualLightsConvertCandelaAndLuxAt683LumensPerWatt) {
  const SceneDesc d = loadScene(kData + "lights.gltf");
  ASSERT_EQ(d.lights.size(), 3u);
  const LightDesc& point = d.lights[0];
  EXPECT_EQ(point.type, LightType::Point);
  expectVec(point.position, 1.0, 2.0, 3.0);
  expectRgb(point.intensity, 1.0, 0.5, 0.25);  // 683 cd x colour -> W/sr
  const LightDesc& spot = d.lights[1];
  EXPECT_EQ(spot.type, LightType::Spot);
  expectVec(spot.position, 0.0, 4.0, 0.0);
  expectVec(spot.direction, 0.0, -1.0, 0.0);
  expectRgb(spot.intensity, 2.0, 2.0, 2.0);  // 1366 cd
  EXPECT_NEAR(spot.cutoffDeg, 0.4 * 180.0 / kPiD, 1e-9);
  EXPECT_NEAR(spot.falloffDeg, 0.2 * 180.0 / kPiD, 1e-9);
  const LightDesc& sun = d.lights[2];
  EXPECT_EQ(sun.type, LightType::Directional);
  expectVec(sun.direction, 0.0, -1.0, 0.0);
  expectRgb(sun.irradiance, 2.0, 4.0, 10.0, 1e-4);  // 6830 lx x colour -> W/m^2
  EXPECT_TRUE(hasWarning(d, "light 'range' is not modelled"));
}

TEST(GltfLoader, BlenderLampsComeBackWithTheirWattage) {
  // Blender 3.4's exporter writes a P-watt point or spot as P 683 / (4 pi) cd and a sun
  // of E W/m^2 as 683 E lx: the loader gives P / (4 pi) W/sr and E W/m^2.
  const SceneDesc d = loadScene(kData + "blender_lamps.gltf");
  ASSERT_EQ(d.lights.size(), 3u);
  const double p100 = 100.0 / (4.0 * kPiD), p50 = 50.0 / (4.0 * kPiD);
  EXPECT_EQ(d.lights[0].type, LightType::Point);
  expectRgb(d.lights[0].intensity, p100, 0.5 * p100, 0.25 * p100, 1e-4);
  expectVec(d.lights[0].position, 1.0, 3.0, -2.0, 1e-6);  // Blender (1, 2, 3), z up
  EXPECT_EQ(d.lights[1].type, LightType::Spot);
  expectRgb(d.lights[1].intensity, p50, 0.5 * p50, 0.25 * p50, 1e-4);
  expectVec(d.lights[1].direction, 0.0, -1.0, 0.0, 1e-6);
  EXPECT_NEAR(d.lights[1].cutoffDeg, 30.0, 1e-4);
  EXPECT_EQ(d.lights[2].type, LightType::Directional);
  expectRgb(d.lights[2].irradiance, 3.0, 1.5, 0.75, 1e-5);
}

TEST(GltfLoader, BlenderMaterialsTextureInTheBinChunkGoldAndSun) {
  const SceneDesc d = loadScene(kData + "blender_materials.glb");
  const MaterialDesc& floor = materialOf(d, "Floor");
  ASSERT_TRUE(floor.kdMap.present());
  EXPECT_TRUE(std::filesystem::exists(floor.kdMap.path)) << floor.kdMap.path;
  EXPECT_EQ(floor.kdMap.encoding, TextureEncoding::Srgb);
  expectRgb(floor.kdMap.scale, 0.96, 0.96, 0.96);
  EXPECT_NEAR(floor.roughness, 0.64f, 1e-5f);  // Blender roughness 0.8
  const MaterialDesc& gold = materialOf(d, "Sphere");
  expectRgb(gold.kd, 0, 0, 0);
  expectRgb(gold.f0, 1.0, 0.766, 0.336, 1e-5);
  EXPECT_NEAR(gold.roughness, 0.09f, 1e-5f);
  EXPECT_TRUE(gold.twoSided);
  ASSERT_EQ(d.lights.size(), 1u);
  EXPECT_EQ(d.lights[0].type, LightType::Directional);
  expectRgb(d.lights[0].irradiance, 3.0, 3.0, 3.0);  // Blender's 3 W/m^2 sun, written as 2049 lx
  EXPECT_EQ(d.film.width, 683);                      // aspect 4:3 at radray's default height 512
  EXPECT_EQ(d.film.height, 512);
  EXPECT_NEAR(d.camera.fovDeg, 0.5329701873765126 * 180.0 / kPiD, 1e-9);
}

TEST(GltfLoader, MetallicRoughnessMapsOntoRadraysModel) {
  const SceneDesc d = loadScene(kData + "materials.gltf");
  const MaterialDesc& gold = materialOf(d, "gold");
  expectRgb(gold.kd, 0.0, 0.0, 0.0);
  expectRgb(gold.ks, 1.0, 1.0, 1.0);
  expectRgb(gold.f0, 0.9, 0.6, 0.2);
  EXPECT_EQ(gold.fresnel, FresnelModel::Schlick);
  EXPECT_EQ(gold.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(gold.distribution, MicrofacetDistribution::GGX);
  EXPECT_NEAR(gold.roughness, 0.25f, 1e-6f);
  EXPECT_FALSE(gold.twoSided);

  const MaterialDesc& plastic = materialOf(d, "plastic");
  expectRgb(plastic.kd, 0.2 * 0.96, 0.4 * 0.96, 0.8 * 0.96);  // base (1 - f0)
  expectRgb(plastic.f0, 0.04, 0.04, 0.04);                    // ((1.5 - 1) / (1.5 + 1))^2
  EXPECT_NEAR(plastic.roughness, 0.09f, 1e-6f);
  EXPECT_TRUE(plastic.twoSided);

  const MaterialDesc& mirror = materialOf(d, "mirror");
  expectRgb(mirror.kr, 1.0, 1.0, 1.0);
  expectRgb(mirror.ks, 0.0, 0.0, 0.0);
  expectRgb(mirror.f0, 1.0, 1.0, 1.0);

  const MaterialDesc& matte = materialOf(d, "matte");  // KHR_materials_specular factor 0
  expectRgb(matte.kd, 0.5, 0.5, 0.5);
  expectRgb(matte.ks, 0.0, 0.0, 0.0);
  expectRgb(matte.kr, 0.0, 0.0, 0.0);

  const ShapeDesc& glow = shapeById(d, "glow");
  ASSERT_TRUE(glow.emission.has_value());
  expectRgb(*glow.emission, 10.0, 5.0, 0.0);  // emissiveFactor x KHR_materials_emissive_strength
  EXPECT_TRUE(glow.emitTwoSided);
  EXPECT_FALSE(shapeById(d, "gold").emission.has_value());
}

void expectTextured(const std::string& file) {
  const SceneDesc d = loadScene(kData + file);
  const MaterialDesc& m = materialOf(d, "tri");
  ASSERT_TRUE(m.kdMap.present());
  EXPECT_TRUE(std::filesystem::exists(m.kdMap.path)) << m.kdMap.path;
  EXPECT_EQ(m.kdMap.encoding, TextureEncoding::Srgb);
  EXPECT_TRUE(m.kdMap.vDown);
  EXPECT_EQ(m.kdMap.wrap, TextureWrap::Clamp);
  EXPECT_EQ(m.kdMap.uvScale, Vec2(2.0f, 3.0f));  // KHR_texture_transform
  // metallicRoughnessTexture: metallic B = 0 -> metallicFactor 1 x 0: a dielectric; the
  // baked alpha map is G^2 = 1 times roughnessFactor^2.
  expectRgb(m.kdMap.scale, 0.96, 0.96, 0.96);  // (1 - f0) of the dielectric
  expectRgb(m.f0, 0.04, 0.04, 0.04);
  ASSERT_TRUE(m.roughnessMap.present());
  EXPECT_TRUE(std::filesystem::exists(m.roughnessMap.path)) << m.roughnessMap.path;
  expectRgb(m.roughnessMap.scale, 0.25, 0.25, 0.25);
  EXPECT_NEAR(m.roughness, 0.25f, 1e-6f);
  EXPECT_TRUE(hasWarning(d, "normalTexture is not modelled"));
  ASSERT_TRUE(shapeById(d, "tri").mesh->hasUvs());
  EXPECT_EQ(shapeById(d, "tri").mesh->uvs[1], Vec2(1.0f, 0.0f));
}

TEST(GltfLoader, TexturesFromDataUris) { expectTextured("textured.gltf"); }
TEST(GltfLoader, TexturesFromTheGlbBinaryChunk) { expectTextured("textured.glb"); }

TEST(GltfLoader, PointsPrimitiveIsSkippedWithAWarning) {
  const SceneDesc d = loadScene(kData + "points.gltf");
  EXPECT_TRUE(d.shapes.empty());
  ASSERT_FALSE(d.warnings.empty());
  bool found = false;
  for (const Diagnostic& w : d.warnings) {
    if (w.message == "primitive mode 0 (points) is not a surface: skipped") {
      found = true;
      EXPECT_GT(w.loc.line, 0);
    }
  }
  EXPECT_TRUE(found);
}

// The Blender-exported Cornell box against the Mitsuba file it was built from: the same
// camera, the same lamp (radiance (17, 12, 4) on the same one-sided quad) and albedos,
// the same geometry to float precision.
TEST(GltfLoader, BlenderCornellBoxMatchesTheMitsubaOne) {
  for (const char* file : {"cornell-gltf/cornell-box.gltf", "cornell-gltf/cornell-box.glb"}) {
    SCOPED_TRACE(file);
    const SceneDesc g = loadScene(kScenes + file);
    const SceneDesc x = loadScene(kScenes + "cornell-box/scene.xml");
    ASSERT_EQ(g.shapes.size(), x.shapes.size());
    EXPECT_TRUE(g.lights.empty());
    for (const ShapeDesc& xs : x.shapes) {
      SCOPED_TRACE(xs.id);
      const ShapeDesc& gs = shapeById(g, xs.id);
      const MaterialDesc& gm = g.materials.at(gs.material);
      const MaterialDesc& xm = x.materials.at(xs.material);
      expectRgb(gm.kd, xm.kd.x, xm.kd.y, xm.kd.z, 1e-6);
      expectRgb(gm.ks, 0, 0, 0);
      EXPECT_EQ(gs.emission.has_value(), xs.emission.has_value());
      if (xs.emission) {
        expectRgb(*gs.emission, xs.emission->x, xs.emission->y, xs.emission->z, 1e-5);
        EXPECT_FALSE(gs.emitTwoSided);
      }
      // Same world-space bounding box.
      DVec3 gmin(1e9), gmax(-1e9), xmin(1e9), xmax(-1e9);
      for (size_t i = 0; i < gs.mesh->positions.size(); ++i) {
        gmin = glm::min(gmin, worldVertex(gs, i));
        gmax = glm::max(gmax, worldVertex(gs, i));
      }
      for (size_t i = 0; i < xs.mesh->positions.size(); ++i) {
        xmin = glm::min(xmin, worldVertex(xs, i));
        xmax = glm::max(xmax, worldVertex(xs, i));
      }
      expectVec(gmin, xmin.x, xmin.y, xmin.z, 2e-6);
      expectVec(gmax, xmax.x, xmax.y, xmax.z, 2e-6);
    }
    // The Mitsuba camera's to_world, column by column (radray's camera frame is Mitsuba's).
    for (int c = 0; c < 4; ++c) {
      const DVec3 want(x.camera.toWorld[c]);
      expectVec(DVec3(g.camera.toWorld[c]), want.x, want.y, want.z, 1e-6);
    }
    EXPECT_NEAR(g.camera.fovDeg, 19.5, 1e-5);  // square film: fov y = fov x
    EXPECT_EQ(g.film.width, g.film.height);
  }
}

// ----------------------------------------------------------------------------------------
// Malformed files: the exact message and location ("{dir}" is the bad files' folder).

struct BadFile {
  const char* file;
  const char* expected;  // after "<path>"
};
void PrintTo(const BadFile& b, std::ostream* os) { *os << b.file; }

class GltfBadFile : public testing::TestWithParam<BadFile> {};

TEST_P(GltfBadFile, FailsWithExactMessage) {
  const std::string path = kData + "bad/" + GetParam().file;
  try {
    loadScene(path);
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.what(), path + GetParam().expected);
  }
}

const BadFile kBadFiles[] = {
    {"syntax.gltf",
     ":4:16: error: invalid JSON: syntax error while parsing object key - unexpected '}'; "
     "expected string literal"},
    {"no_version.gltf",
     ":2:11: error: missing asset.version (a glTF 2.0 file has \"asset\": {\"version\": \"2.0\"})"},
    {"version1.gltf", ":2:23: error: unsupported glTF version \"1.0\"; radray reads glTF 2.x"},
    {"not_object.gltf", ":1:1: error: a glTF file's JSON must be an object"},
    {"index_range.gltf", ":87:17: error: index 7 at position 2 is out of range (3 vertices)"},
    {"missing_accessor.gltf", ":85:17: error: accessor 9 does not exist (the file has 3)"},
    {"required_ext.gltf",
     ":10:3: error: the file requires extension 'KHR_draco_mesh_compression', which radray does not read; it "
     "reads KHR_lights_punctual, KHR_materials_emissive_strength, KHR_materials_ior, KHR_materials_specular, "
     "KHR_materials_transmission, KHR_materials_volume, KHR_texture_transform"},
    {"light_type.gltf", ":18:14: error: unknown light type 'area'; valid types: directional, point, spot"},
    {"cycle.gltf", ":22:5: error: node 0 is its own ancestor (a cycle in the node hierarchy)"},
    {"roughness.gltf", ":102:24: error: roughnessFactor must be in [0, 1], got 1.5"},
    {"short_buffer.gltf", ":40:3: error: accessor 0 needs 36 bytes, its bufferView has 24"},
    // tinygltf's own structural check, located at the first accessor without the property.
    {"no_componenttype.gltf", ":40:3: error: glTF: 'componentType' property is missing in Accessor."},
    // Found by fuzz_gltf_scene: nlohmann's out_of_range carries no position; the token does.
    {"overflow.gltf", ":3:29: error: invalid JSON: number overflow parsing '1e999'"},
    {"deep.gltf", ":1:1: error: JSON nested deeper than 128 levels"},
    {"truncated.glb", ": error: truncated .glb file: the header gives 4000 bytes, the file has 22"},
};

INSTANTIATE_TEST_SUITE_P(Gltf, GltfBadFile, testing::ValuesIn(kBadFiles),
                         [](const testing::TestParamInfo<BadFile>& info) {
                           std::string name = info.param.file;
                           for (char& c : name)
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           return name;
                         });

TEST(GltfLoader, MissingFileIsAnError) {
  try {
    loadScene(kData + "nope.glb");
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()), kData + "nope.glb: error: cannot open glTF file");
  }
}

}  // namespace
}  // namespace radray
