// Tests of loadMitsubaScene: the Bitterli Cornell box as written, Mitsuba's semantics
// (defaults, includes, refs, transforms, plugins), and the exact message and location of
// each malformed input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/scene_desc.h"
#include "radray/image.h"
#include "tests/core/shape_lookup.h"

namespace radray {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kData = std::string(RADRAY_SOURCE_DIR) + "/tests/data/mitsuba/";
const std::string kNoSensor = "scene has no <sensor>; the camera keeps its default placement";
constexpr double kPiD = 3.14159265358979323846;
const std::string kBitterli = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";

/// Element (row, col) of a glm matrix (glm is column-major).
double at(const DMat4& m, int row, int col) { return m[col][row]; }

void expectMatrix(const DMat4& m, const double (&rows)[16], double tol = 1e-9) {
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(at(m, r, c), rows[r * 4 + c], tol) << "row " << r << " col " << c;
  }
}

void expectRgb(const Rgb& c, float r, float g, float b, float tol = 1e-6f) {
  EXPECT_NEAR(c.x, r, tol);
  EXPECT_NEAR(c.y, g, tol);
  EXPECT_NEAR(c.z, b, tol);
}

void expectVec(const DVec3& v, double x, double y, double z, double tol = 1e-9) {
  EXPECT_NEAR(v.x, x, tol);
  EXPECT_NEAR(v.y, y, tol);
  EXPECT_NEAR(v.z, z, tol);
}

using test::shapeById;

const MaterialDesc& materialOf(const SceneDesc& d, const ShapeDesc& s) {
  static const MaterialDesc none;
  if (s.material < 0 || s.material >= static_cast<int>(d.materials.size())) {
    ADD_FAILURE() << "shape " << s.id << " has material index " << s.material;
    return none;
  }
  return d.materials[static_cast<size_t>(s.material)];
}

const MaterialDesc& materialByName(const SceneDesc& d, const std::string& name) {
  const int i = d.findMaterial(name);
  static const MaterialDesc none;
  if (i < 0) {
    ADD_FAILURE() << "no material " << name;
    return none;
  }
  return d.materials[static_cast<size_t>(i)];
}

/// A scratch folder for scenes written by a test, removed afterwards.
class MitsubaScratch : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    mDir = fs::path(::testing::TempDir()) /
           ("radray-mitsuba-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(mDir);
    fs::create_directories(mDir);
  }
  void TearDown() override { fs::remove_all(mDir); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = mDir / name;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }

  /// what() of the SceneError loading `path` throws ("no error" when it loads).
  static std::string errorOf(const std::string& path) {
    try {
      loadMitsubaScene(path);
    } catch (const SceneError& e) {
      return e.what();
    }
    return "no error";
  }

  /// Writes a scene and returns the error it gives.
  std::string errorOfScene(const std::string& text) { return errorOf(write("scene.xml", text)); }
  std::string scenePath() const { return (mDir / "scene.xml").string(); }

  fs::path mDir;
};

// ------------------------------------------------------------------------------------
// The Bitterli Cornell box, as written

TEST(MitsubaBitterli, LoadsShapesMaterialsAndEmission) {
  const SceneDesc d = loadMitsubaScene(kBitterli);
  EXPECT_EQ(d.path, kBitterli);
  const std::vector<std::string> ids = {"Floor",    "Ceiling",  "BackWall", "RightWall",
                                        "LeftWall", "ShortBox", "TallBox",  "Light"};
  ASSERT_EQ(d.shapes.size(), ids.size());
  for (size_t i = 0; i < ids.size(); ++i) {
    EXPECT_EQ(d.shapes[i].id, ids[i]);
    EXPECT_EQ(d.shapes[i].type,
              ids[i].find("Box") != std::string::npos ? ShapeType::Box : ShapeType::Rectangle);
    ASSERT_TRUE(d.shapes[i].mesh);
    EXPECT_EQ(materialOf(d, d.shapes[i]).name, ids[i] + "BSDF");
    EXPECT_EQ(d.shapes[i].emission.has_value(), ids[i] == "Light") << ids[i];
    EXPECT_FALSE(d.shapes[i].flipNormals);
  }
  const ShapeDesc& light = shapeById(d, "Light");
  ASSERT_TRUE(light.emission.has_value());
  expectRgb(*light.emission, 17.0f, 12.0f, 4.0f);
  EXPECT_FALSE(light.emitTwoSided);
  EXPECT_EQ(light.loc.file, kBitterli);
  EXPECT_EQ(light.loc.line, 108);
  EXPECT_EQ(light.loc.column, 2);

  ASSERT_EQ(d.materials.size(), 8u);
  expectRgb(materialByName(d, "LeftWallBSDF").kd, 0.63f, 0.065f, 0.05f);
  expectRgb(materialByName(d, "RightWallBSDF").kd, 0.14f, 0.45f, 0.091f);
  expectRgb(materialByName(d, "FloorBSDF").kd, 0.725f, 0.71f, 0.68f);
  expectRgb(materialByName(d, "TallBoxBSDF").kd, 0.725f, 0.71f, 0.68f);
  expectRgb(materialByName(d, "LightBSDF").kd, 0.0f, 0.0f, 0.0f);
  for (const MaterialDesc& m : d.materials) {
    EXPECT_TRUE(m.twoSided) << m.name;
    expectRgb(m.kr, 0, 0, 0);
    expectRgb(m.ks, 0, 0, 0);
  }
  const MaterialDesc& left = materialByName(d, "LeftWallBSDF");
  EXPECT_EQ(left.loc.line, 26);
  EXPECT_EQ(left.loc.column, 2);
  EXPECT_TRUE(d.lights.empty());
}

TEST(MitsubaBitterli, LoadsCameraFilmAndSettings) {
  const SceneDesc d = loadMitsubaScene(kBitterli);
  const double cam[16] = {-1, 0, 0, 0, 0, 1, 0, 1, 0, 0, -1, 6.8, 0, 0, 0, 1};
  expectMatrix(d.camera.toWorld, cam);
  EXPECT_EQ(d.camera.type, CameraType::Perspective);
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 19.5);
  EXPECT_EQ(d.camera.fovAxis, FovAxis::X);
  EXPECT_DOUBLE_EQ(d.camera.nearClip, 0.01);  // Mitsuba's default
  EXPECT_EQ(d.camera.loc.line, 10);
  EXPECT_EQ(d.film.width, 1024);
  EXPECT_EQ(d.film.height, 1024);
  EXPECT_EQ(d.film.filter, FilterType::Tent);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 1.0);
  EXPECT_EQ(d.film.loc.line, 18);
  EXPECT_EQ(d.render.spp, 64);
  // max_depth 65 counts path vertices: 64 bounces (and mirror reflections); rr_depth
  // absent: Mitsuba's 5.
  EXPECT_EQ(d.render.pathDepth, 64);
  EXPECT_EQ(d.render.mirrorDepth, 64);
  EXPECT_EQ(d.render.rrDepth, 5);
  // The one finding: the integrator is not modelled. file_format and pixel_format of the
  // film are silenced by design.
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].message,
            "integrator 'path' is not modelled; radray renders with its own method (ignored)");
  EXPECT_EQ(d.warnings[0].loc.str(), kBitterli + ":7:2");
}

TEST(MitsubaBitterli, LightFacesDownWithItsArea) {
  const SceneDesc d = loadMitsubaScene(kBitterli);
  const ShapeDesc& light = shapeById(d, "Light");
  ASSERT_TRUE(light.mesh);
  double area = 0.0;
  for (const UVec3& t : light.mesh->indices) {
    const DVec3 a = transformPoint(light.toWorld, DVec3(light.mesh->positions[t[0]]));
    const DVec3 b = transformPoint(light.toWorld, DVec3(light.mesh->positions[t[1]]));
    const DVec3 c = transformPoint(light.toWorld, DVec3(light.mesh->positions[t[2]]));
    const DVec3 n = glm::cross(b - a, c - a);  // front side: counter-clockwise
    area += 0.5 * glm::length(n);
    const DVec3 unit = glm::normalize(n);
    EXPECT_NEAR(unit.y, -1.0, 1e-6);
  }
  EXPECT_NEAR(area, 0.235 * 2 * 0.19 * 2, 1e-4);
  // And the world position: centred below the ceiling (y = 2).
  const DVec3 centre = transformPoint(light.toWorld, DVec3(0.0));
  expectVec(centre, -0.005, 1.98, -0.03, 1e-9);
}

TEST(MitsubaBitterli, WallsSitWhereTheFilePutsThem) {
  const SceneDesc d = loadMitsubaScene(kBitterli);
  // Centre and front-side (+z of the rectangle) normal of each wall as the file writes
  // them. Floor and ceiling face into the box; the back, left and right walls face out,
  // which Mitsuba does not mind because their bsdfs are twosided.
  struct Wall {
    const char* id;
    DVec3 centre, normal;
  };
  const Wall walls[] = {{"Floor", {0, 0, 0}, {0, 1, 0}},
                        {"Ceiling", {0, 2, 0}, {0, -1, 0}},
                        {"BackWall", {0, 1, -1}, {0, 0, -1}},
                        {"RightWall", {1, 1, 0}, {1, 0, 0}},
                        {"LeftWall", {-1, 1, 0}, {-1, 0, 0}}};
  for (const Wall& w : walls) {
    SCOPED_TRACE(w.id);
    const ShapeDesc& s = shapeById(d, w.id);
    const DVec3 c = transformPoint(s.toWorld, DVec3(0.0));
    expectVec(c, w.centre.x, w.centre.y, w.centre.z, 1e-6);
    const DVec3 n = glm::normalize(transformNormal(s.toWorld, DVec3(0, 0, 1)));
    expectVec(n, w.normal.x, w.normal.y, w.normal.z, 1e-6);
    EXPECT_TRUE(materialOf(d, s).twoSided);
  }
}

// ------------------------------------------------------------------------------------
// Mitsuba's scene language

TEST(MitsubaSyntax, DefaultsAndSubstitution) {
  const SceneDesc d = loadMitsubaScene(kData + "defaults.xml");
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 10.5);              // "$res.5"
  EXPECT_EQ(d.film.width, 320);                         // the first <default name="resx"> wins
  EXPECT_EQ(d.film.height, 100);                        // "$resy0": the longest name, then "0"
  const MaterialDesc& m = materialByName(d, "mat_10");  // substituted in the id too
  expectRgb(m.kd, 0.25f, 0.5f, 0.75f);
  EXPECT_FALSE(m.twoSided);  // Mitsuba's diffuse is one-sided
}

TEST(MitsubaSyntax, IncludeKeepsEachFilesLocations) {
  const std::string main = kData + "include_main.xml";
  const SceneDesc d = loadMitsubaScene(main);
  ASSERT_EQ(d.shapes.size(), 2u);
  const ShapeDesc& floor = d.shapes[0];
  EXPECT_EQ(floor.id, "Floor");
  const MaterialDesc& red = materialOf(d, floor);
  EXPECT_EQ(red.name, "Red");
  expectRgb(red.kd, 0.8f, 0.1f, 0.1f);  // "$red" from the including file
  EXPECT_EQ(red.loc.str(), kData + "parts/materials.xml:2:2");
  EXPECT_EQ(floor.loc.str(), main + ":4:2");
  // parts/mesh_shape.xml has a bare <shape> root; its quad.obj sits next to it.
  const ShapeDesc& quad = d.shapes[1];
  EXPECT_EQ(quad.id, "Quad");
  EXPECT_EQ(quad.loc.str(), kData + "parts/mesh_shape.xml:1:1");
  EXPECT_EQ(quad.material, floor.material);
  ASSERT_TRUE(quad.mesh);
  EXPECT_EQ(quad.mesh->triangleCount(), 2u);
}

TEST(MitsubaSyntax, RefsForwardBackwardAndDefaults) {
  const SceneDesc d = loadMitsubaScene(kData + "refs.xml");
  ASSERT_EQ(d.shapes.size(), 5u);
  const MaterialDesc& later = materialOf(d, shapeById(d, "Before"));  // a forward <ref>
  EXPECT_EQ(later.name, "Later");
  expectRgb(later.kd, 0.2f, 0.2f, 0.2f);
  EXPECT_TRUE(later.twoSided);
  const MaterialDesc& wrapped = materialOf(d, shapeById(d, "Box"));  // twosided around a <ref>
  EXPECT_EQ(wrapped.name, "Wrapped");
  expectRgb(wrapped.kd, 0.4f, 0.4f, 0.4f);
  EXPECT_TRUE(wrapped.twoSided);
  EXPECT_FALSE(materialByName(d, "OneSided").twoSided);
  const MaterialDesc& nested = materialOf(d, shapeById(d, "Nested"));
  EXPECT_EQ(nested.name, "<anonymous>@20");
  expectRgb(nested.kd, 0.1f, 0.2f, 0.3f);
  // Mitsuba's default bsdf: one-sided diffuse 0.5, shared by the shapes that name none.
  const ShapeDesc& bare = shapeById(d, "NoBsdf");
  EXPECT_EQ(bare.material, shapeById(d, "AlsoNoBsdf").material);
  const MaterialDesc& def = materialOf(d, bare);
  expectRgb(def.kd, 0.5f, 0.5f, 0.5f);
  EXPECT_FALSE(def.twoSided);
  // One material per bsdf that can be referred to, nested ones folded into their parent.
  EXPECT_EQ(d.materials.size(), 5u);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].message, kNoSensor);
}

TEST(MitsubaSyntax, TransformsComposeInOrder) {
  const SceneDesc d = loadMitsubaScene(kData + "transforms.xml");
  // scale(2,3,4), then rotate 90 about z (x -> y, y -> -x), then translate (1,2,3).
  const double composed[16] = {0, -3, 0, 1, 2, 0, 0, 2, 0, 0, 4, 3, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "Composed").toWorld, composed, 1e-12);
  const double uniform[16] = {0.5, 0, 0, 1, 0, 0.5, 0, -2, 0, 0, 0.5, 3, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "Uniform").toWorld, uniform, 1e-15);
  // 180 degrees about (1,1,0)/sqrt(2): 2 a a^T - I swaps x and y and negates z.
  const double halfTurn[16] = {0, 1, 0, 0, 1, 0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "HalfTurn").toWorld, halfTurn, 1e-12);
  const double m3[16] = {1, 2, 0, 0, 0, 1, 0, 0, 3, 0, 1, 0, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "Matrix3").toWorld, m3, 0.0);
  const double identity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "Identity").toWorld, identity, 0.0);
  // lookat (1,1,1) -> (4,5,1), up +z: dir = (0.6, 0.8, 0), left = normalize(up x dir) =
  // (-0.8, 0.6, 0), up' = dir x left = (0, 0, 1); then translate z by 2.
  const double camera[16] = {-0.8, 0, 0.6, 1, 0.6, 0, 0.8, 1, 0, 1, 0, 3, 0, 0, 0, 1};
  expectMatrix(d.camera.toWorld, camera, 1e-12);
}

TEST(MitsubaSyntax, UpgradesPre2Files) {
  const SceneDesc d = loadMitsubaScene(kData + "legacy_v06.xml");
  EXPECT_EQ(d.render.pathDepth, 4);  // maxDepth 5: 4 bounces
  EXPECT_EQ(d.render.spp, 32);
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Y);
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 45.0);
  const double camera[16] = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 5, 0, 0, 0, 1};
  expectMatrix(d.camera.toWorld, camera, 1e-12);
  expectRgb(materialByName(d, "Old").kd, 0.5f, 0.25f, 0.125f);  // diffuseReflectance
  ASSERT_EQ(d.warnings.size(), 1u);  // the integrator; no parameter was left unread
  EXPECT_THAT(d.warnings[0].message, HasSubstr("integrator 'path' is not modelled"));
}

// ------------------------------------------------------------------------------------
// Plugins

TEST(MitsubaPlugins, MeshesAndAnalyticShapes) {
  const SceneDesc d = loadMitsubaScene(kData + "meshes.xml");
  ASSERT_EQ(d.shapes.size(), 8u);

  // OBJ without normals: Mitsuba computes vertex normals; texture v flipped by default.
  const ShapeDesc& quad = shapeById(d, "Quad");
  EXPECT_EQ(quad.type, ShapeType::Mesh);
  ASSERT_TRUE(quad.mesh);
  EXPECT_EQ(quad.mesh->triangleCount(), 2u);
  ASSERT_EQ(quad.mesh->positions.size(), 4u);
  ASSERT_TRUE(quad.mesh->hasNormals());
  ASSERT_TRUE(quad.mesh->hasUvs());
  for (size_t i = 0; i < quad.mesh->positions.size(); ++i) {
    const Vec3 p = quad.mesh->positions[i];
    expectRgb(quad.mesh->normals[i], 0, 0, 1);
    EXPECT_FLOAT_EQ(quad.mesh->uvs[i].x, p.x);         // the file's uv is (x, y)
    EXPECT_FLOAT_EQ(quad.mesh->uvs[i].y, 1.0f - p.y);  // flip_tex_coords (default true for obj)
  }

  // Angle-weighted vertex normals: the ridge of the tent points straight up.
  const ShapeDesc& tent = shapeById(d, "Tent");
  ASSERT_TRUE(tent.mesh && tent.mesh->hasNormals());
  EXPECT_EQ(tent.mesh->positions.size(), 6u);
  const float s = std::sqrt(0.5f);
  for (size_t i = 0; i < tent.mesh->positions.size(); ++i) {
    const float x = tent.mesh->positions[i].x;
    const Vec3 n = tent.mesh->normals[i];
    if (x == 0.0f) expectRgb(n, 0, 0, 1, 1e-6f);
    if (x < 0.0f) expectRgb(n, -s, 0, s, 1e-6f);
    if (x > 0.0f) expectRgb(n, s, 0, s, 1e-6f);
  }
  EXPECT_FALSE(shapeById(d, "FacetedTent").mesh->hasNormals());  // face_normals="TRUE"

  // PLY: the file's normals are kept unless face_normals; flip_normals is passed on.
  const ShapeDesc& tri = shapeById(d, "Tri");
  ASSERT_TRUE(tri.mesh && tri.mesh->hasNormals());
  EXPECT_TRUE(tri.flipNormals);
  for (const Vec3& n : tri.mesh->normals) expectRgb(n, 0.6f, 0, 0.8f, 1e-6f);
  EXPECT_FALSE(shapeById(d, "FacetedTri").mesh->hasNormals());
  EXPECT_FALSE(shapeById(d, "FacetedTri").flipNormals);

  // Spheres: to_world * translate(center) * scale(radius).
  const ShapeDesc& ball = shapeById(d, "Ball");
  EXPECT_EQ(ball.type, ShapeType::Sphere);
  const double b[16] = {0.5, 0, 0, 1, 0, 0.5, 0, 2, 0, 0, 0.5, 3, 0, 0, 0, 1};
  expectMatrix(ball.toWorld, b, 0.0);
  const double pb[16] = {2, 0, 0, 1, 0, 2, 0, 0, 0, 0, 2, 10, 0, 0, 0, 1};
  expectMatrix(shapeById(d, "PlacedBall").toWorld, pb, 0.0);
  EXPECT_EQ(shapeById(d, "Disk").type, ShapeType::Disk);

  // No bsdf anywhere: every shape shares Mitsuba's default.
  ASSERT_EQ(d.materials.size(), 1u);
  for (const ShapeDesc& sh : d.shapes) EXPECT_EQ(sh.material, 0) << sh.id;
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].message, kNoSensor);
}

TEST(MitsubaPlugins, ConductorsAndDiffuse) {
  const std::string path = kData + "materials.xml";
  const SceneDesc d = loadMitsubaScene(path);
  const MaterialDesc& mirror = materialByName(d, "Mirror");  // material "none": F = 1
  expectRgb(mirror.kr, 1, 1, 1);
  expectRgb(mirror.kd, 0, 0, 0);
  EXPECT_FALSE(mirror.twoSided);
  EXPECT_EQ(mirror.fresnel, FresnelModel::None);  // eta 0, k 1: exactly F = 1
  expectRgb(materialByName(d, "DimMirror").kr, 0.9f, 0.8f, 0.7f);
  // Named metals: the mirror k_r = specular_reflectance, its Fresnel the exact conductor
  // term with the table's complex IOR (Tungsten's RGB values).
  const MaterialDesc& gold = materialByName(d, "Gold");
  expectRgb(gold.kr, 1, 1, 1);
  EXPECT_EQ(gold.fresnel, FresnelModel::Conductor);
  expectRgb(gold.eta, 0.1431189557f, 0.3749570432f, 1.4424785571f);
  expectRgb(gold.k, 3.9831604247f, 2.3857207478f, 1.6032152899f);
  const MaterialDesc& measured = materialByName(d, "Measured");
  EXPECT_EQ(measured.fresnel, FresnelModel::Conductor);
  expectRgb(measured.eta, 0.2f, 1.5f, 1.0f);
  expectRgb(measured.k, 3.0f, 0.0f, 0.0f);
  expectRgb(measured.kr, 1, 1, 1);
  const MaterialDesc& two = materialByName(d, "TwoSidedMirror");
  expectRgb(two.kr, 1, 1, 1);
  EXPECT_TRUE(two.twoSided);
  expectRgb(materialByName(d, "Grey").kd, 0.3f, 0.3f, 0.3f);
  expectRgb(materialByName(d, "Default").kd, 0.5f, 0.5f, 0.5f);

  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].message, kNoSensor);
}

TEST(MitsubaPlugins, RoughConductorsPlasticsAndConstant) {
  const std::string path = kData + "rough_materials.xml";
  const SceneDesc d = loadMitsubaScene(path);
  const MaterialDesc& gold = materialByName(d, "RoughGold");
  EXPECT_EQ(gold.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(gold.distribution, MicrofacetDistribution::GGX);
  EXPECT_FLOAT_EQ(gold.roughness, 0.2f);
  EXPECT_EQ(gold.fresnel, FresnelModel::Conductor);
  expectRgb(gold.eta, 0.1431189557f, 0.3749570432f, 1.4424785571f);
  expectRgb(gold.ks, 1, 1, 1);
  expectRgb(gold.kr, 0, 0, 0);
  EXPECT_FALSE(gold.twoSided);
  // Mitsuba's defaults: beckmann, alpha 0.1, material "none" (F = 1).
  const MaterialDesc& def = materialByName(d, "DefaultRough");
  EXPECT_EQ(def.distribution, MicrofacetDistribution::Beckmann);
  EXPECT_FLOAT_EQ(def.roughness, 0.1f);
  EXPECT_EQ(def.fresnel, FresnelModel::None);
  const MaterialDesc& aniso = materialByName(d, "Aniso");
  EXPECT_FLOAT_EQ(aniso.roughness, 0.2f);  // the mean of alpha_u and alpha_v
  expectRgb(aniso.k, 3.9f, 2.4f, 2.1f);
  // plastic: k_d plus a Schlick-Fresnel mirror, f0 = ((1.5 - 1) / (1.5 + 1))^2 = 0.04.
  const MaterialDesc& plastic = materialByName(d, "Plastic");
  expectRgb(plastic.kd, 0.1f, 0.2f, 0.6f);
  expectRgb(plastic.kr, 1, 1, 1);
  EXPECT_EQ(plastic.fresnel, FresnelModel::Schlick);
  expectRgb(plastic.f0, 0.04f, 0.04f, 0.04f);
  // roughplastic: a Torrance-Sparrow lobe (Mitsuba's default beckmann); polypropylene
  // 1.49 against air 1.000277.
  const MaterialDesc& rp = materialByName(d, "RoughPlastic");
  EXPECT_EQ(rp.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(rp.distribution, MicrofacetDistribution::Beckmann);
  EXPECT_FLOAT_EQ(rp.roughness, 0.3f);
  expectRgb(rp.kd, 0.5f, 0.5f, 0.5f);
  expectRgb(rp.ks, 1, 1, 1);
  const double n = 1.49 / 1.000277, f0 = (n - 1) * (n - 1) / ((n + 1) * (n + 1));
  EXPECT_NEAR(rp.f0.x, f0, 1e-6);
  // constant: the uniform ambient.
  expectRgb(d.render.ambient, 0.1f, 0.2f, 0.3f);

  // Warnings: the anisotropy and each plastic's approximation, at their bsdfs.
  ASSERT_EQ(d.warnings.size(), 3u);
  EXPECT_EQ(d.warnings[0].message,
            "bsdf 'roughconductor': anisotropic roughness (alpha_u 0.1, alpha_v 0.3) is not modelled; using "
            "their mean 0.2");
  EXPECT_EQ(d.warnings[0].loc.str(), path + ":9:2");
  EXPECT_EQ(d.warnings[1].message,
            "bsdf 'plastic' is approximated as diffuse + Schlick-Fresnel specular (f0 0.04); the coating's "
            "transmission and internal reflections are not modelled");
  EXPECT_THAT(d.warnings[2].message, HasSubstr("bsdf 'roughplastic' is approximated"));
}

TEST_F(MitsubaScratch, EnvmapEmitter) {
  Image img(4, 2, {"R", "G", "B"});
  for (float& v : img.data()) v = 0.5f;
  writeImage(img, (mDir / "sky.exr").string());
  const std::string path = write(
      "scene.xml",
      "<scene version=\"3.0.0\">\n  <emitter type=\"envmap\">\n    <string name=\"filename\" "
      "value=\"sky.exr\"/>\n    <float name=\"scale\" value=\"3\"/>\n    <transform name=\"to_world\">"
      "<rotate y=\"1\" angle=\"90\"/></transform>\n  </emitter>\n  <sensor type=\"perspective\"/>\n</scene>");
  const SceneDesc d = loadMitsubaScene(path);
  EXPECT_EQ(d.environment.type, EnvironmentType::Map);
  ASSERT_TRUE(d.environment.image);
  EXPECT_EQ(d.environment.image->width, 4);
  EXPECT_FLOAT_EQ(d.environment.scale, 3.0f);
  EXPECT_NEAR(d.environment.toWorld[0][2], -1.0, 1e-9);  // rotate y 90: +x -> -z
  EXPECT_TRUE(d.warnings.empty());
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <emitter type=\"envmap\">\n    <string name=\"filename\" "
                   "value=\"none.exr\"/>\n  </emitter>\n</scene>"),
      scenePath() + ":3:5: error: environment image 'none.exr' not found (looked in " + mDir.string() + ")");
}

TEST(MitsubaPlugins, Emitters) {
  const SceneDesc d = loadMitsubaScene(kData + "lights.xml");
  ASSERT_EQ(d.lights.size(), 6u);
  const LightDesc& p0 = d.lights[0];
  EXPECT_EQ(p0.type, LightType::Point);
  expectVec(p0.position, 1, 2, 3);
  expectRgb(p0.intensity, 10, 20, 30);
  EXPECT_EQ(p0.loc.line, 2);
  const LightDesc& p1 = d.lights[1];
  expectVec(p1.position, -1, 5, 0);  // to_world's translation
  expectRgb(p1.intensity, 1, 1, 1);  // Mitsuba's default
  const LightDesc& d0 = d.lights[2];
  EXPECT_EQ(d0.type, LightType::Directional);
  expectVec(d0.direction, 0, -1, 0);  // normalised
  expectRgb(d0.irradiance, 3, 3, 3);
  expectVec(d.lights[3].direction, 1, 0, 0, 1e-12);  // to_world's +z (lookat without up)
  const LightDesc& s0 = d.lights[4];
  EXPECT_EQ(s0.type, LightType::Spot);
  expectVec(s0.position, 0, 5, 0);
  expectVec(s0.direction, 0, -1, 0, 1e-12);
  EXPECT_DOUBLE_EQ(s0.cutoffDeg, 30.0);
  EXPECT_DOUBLE_EQ(s0.falloffDeg, 22.5);            // beam_width = 3/4 cutoff_angle
  EXPECT_EQ(s0.falloffCurve, SpotFalloff::Linear);  // Mitsuba's profile: linear in the angle
  expectRgb(s0.intensity, 100, 100, 100);
  const LightDesc& s1 = d.lights[5];
  expectVec(s1.direction, 0, 0, 1);
  EXPECT_DOUBLE_EQ(s1.cutoffDeg, 20.0);
  EXPECT_DOUBLE_EQ(s1.falloffDeg, 5.0);
  ASSERT_EQ(d.shapes.size(), 2u);
  ASSERT_TRUE(d.shapes[0].emission && d.shapes[1].emission);
  expectRgb(*d.shapes[0].emission, 1, 2, 3);
  expectRgb(*d.shapes[1].emission, 1, 1, 1);
}

TEST_F(MitsubaScratch, SensorFilmSamplerDefaults) {
  // Nothing but a sensor: Mitsuba's 50 mm lens, 768 x 576 film, gaussian filter, 4 spp,
  // unlimited depth.
  SceneDesc d =
      loadMitsubaScene(write("a.xml", "<scene version=\"3.0.0\"><sensor type=\"perspective\"/></scene>"));
  EXPECT_NEAR(d.camera.fovDeg, 2.0 * std::atan(std::sqrt(36.0 * 36.0 + 24.0 * 24.0) / 100.0) * 180.0 / kPiD,
              1e-12);
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Diagonal);
  EXPECT_EQ(d.film.width, 768);
  EXPECT_EQ(d.film.height, 576);
  EXPECT_EQ(d.film.filter, FilterType::Gaussian);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 2.0);
  EXPECT_EQ(d.render.spp, 4);
  EXPECT_FALSE(d.render.pathDepth.has_value());  // no <integrator>: unlimited, as Mitsuba's path
  EXPECT_EQ(d.render.rrDepth, 5);
  EXPECT_EQ(d.render.mirrorDepth, 64);
  EXPECT_TRUE(d.warnings.empty());

  d = loadMitsubaScene(write("b.xml", R"(<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="-1"/>
    <integer name="rr_depth" value="3"/></integrator>
  <sensor type="perspective">
    <string name="focal_length" value="35mm"/>
    <float name="near_clip" value="0.5"/>
    <film type="hdrfilm">
      <integer name="width" value="64"/><integer name="height" value="32"/>
      <rfilter type="gaussian"><float name="stddev" value="1"/></rfilter>
    </film>
    <sampler type="stratified"><integer name="sample_count" value="9"/>
      <integer name="seed" value="7"/></sampler>
  </sensor>
</scene>)"));
  EXPECT_NEAR(d.camera.fovDeg, 2.0 * std::atan(std::sqrt(36.0 * 36.0 + 24.0 * 24.0) / 70.0) * 180.0 / kPiD,
              1e-12);
  EXPECT_DOUBLE_EQ(d.camera.nearClip, 0.5);
  EXPECT_EQ(d.film.width, 64);
  EXPECT_EQ(d.film.height, 32);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 4.0);  // 4 stddev
  EXPECT_EQ(d.render.spp, 9);
  EXPECT_EQ(d.render.seed, 7u);
  EXPECT_FALSE(d.render.pathDepth.has_value());  // -1: unlimited
  EXPECT_EQ(d.render.rrDepth, 3);
  ASSERT_EQ(d.warnings.size(), 1u);  // rr_depth is read; the integrator is not modelled
  EXPECT_EQ(d.warnings[0].loc.line, 2);

  for (const auto& [axis, expected] :
       std::vector<std::pair<std::string, FovAxis>>{{"x", FovAxis::X},
                                                    {"Y", FovAxis::Y},
                                                    {"diagonal", FovAxis::Diagonal},
                                                    {"smaller", FovAxis::Smaller},
                                                    {"larger", FovAxis::Larger}}) {
    d = loadMitsubaScene(write("c.xml", R"(<scene version="3.0.0"><sensor type="perspective">
  <float name="fov" value="30"/><string name="fov_axis" value=")" +
                                            axis + R"("/>
  <film type="hdrfilm"><rfilter type="box"/></film></sensor></scene>)"));
    EXPECT_EQ(d.camera.fovAxis, expected) << axis;
    EXPECT_DOUBLE_EQ(d.camera.fovDeg, 30.0);
    EXPECT_EQ(d.film.filter, FilterType::Box);
    EXPECT_DOUBLE_EQ(d.film.filterRadius, 0.5);
  }
}

TEST_F(MitsubaScratch, PathFoldersCrlfAndByteOrderMark) {
  // <path> adds a folder to search; a mesh found there loads.
  fs::create_directories(mDir / "lib");
  fs::copy_file(kData + "meshes/quad.obj", mDir / "lib" / "m.obj");
  const std::string path = write("p.xml",
                                 "\xEF\xBB\xBF<scene version=\"3.0.0\">\r\n\t<path value=\"lib\"/>\r\n"
                                 "\t<shape type=\"obj\" id=\"M\">\r\n\t\t<string name=\"filename\" "
                                 "value=\"m.obj\"/>\r\n\t\t<float name=\"unused\" value=\"1\"/>\r\n"
                                 "\t</shape>\r\n</scene>\r\n");
  const SceneDesc d = loadMitsubaScene(path);
  ASSERT_EQ(d.shapes.size(), 1u);
  EXPECT_EQ(d.shapes[0].mesh->triangleCount(), 2u);
  // Positions survive CR LF line ends and the byte order mark (which takes no column).
  EXPECT_EQ(d.shapes[0].loc.str(), path + ":3:2");
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].loc.str(), path + ":5:3");
  EXPECT_EQ(errorOf(write("q.xml", "\xEF\xBB\xBF<scene/>")),
            (mDir / "q.xml").string() + ":1:1: error: missing attribute 'version' in <scene>");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <path value=\"nowhere\"/>\n</scene>"),
            scenePath() + ":2:16: error: folder 'nowhere' not found");
}

TEST_F(MitsubaScratch, UnusedParametersAreWarnings) {
  const std::string path = write("w.xml", R"(<scene version="3.0.0">
  <shape type="rectangle">
    <float name="foo" value="1"/>
  </shape>
  <sensor type="perspective">
    <float name="far_clip" value="100"/>
    <film type="hdrfilm">
      <string name="file_format" value="openexr"/>
      <string name="pixel_format" value="rgb"/>
      <boolean name="banner" value="false"/>
    </film>
    <sampler type="independent"/>
  </sensor>
  <bsdf type="twosided">
    <bsdf type="diffuse">
      <rgb name="reflectance" value="0.5"/>
      <float name="alpha" value="0.1"/>
    </bsdf>
  </bsdf>
</scene>)");
  const SceneDesc d = loadMitsubaScene(path);
  ASSERT_EQ(d.warnings.size(), 4u);
  EXPECT_EQ(d.warnings[0].message, "unused parameter 'foo' of shape 'rectangle' (ignored)");
  EXPECT_EQ(d.warnings[0].loc.str(), path + ":3:5");
  EXPECT_EQ(d.warnings[1].message, "unused parameter 'banner' of film 'hdrfilm' (ignored)");
  EXPECT_EQ(d.warnings[1].loc.str(), path + ":10:7");
  EXPECT_EQ(d.warnings[2].message, "unused parameter 'far_clip' of sensor 'perspective' (ignored)");
  EXPECT_EQ(d.warnings[2].loc.str(), path + ":6:5");
  EXPECT_EQ(d.warnings[3].message, "unused parameter 'alpha' of bsdf 'diffuse' (ignored)");
  EXPECT_EQ(d.warnings[3].loc.str(), path + ":17:7");
  EXPECT_GE(d.findMaterial("<anonymous>@14"), 0);  // the twosided bsdf of line 14
}

// ------------------------------------------------------------------------------------
// Malformed input: exact message and location

TEST_F(MitsubaScratch, MalformedXml) {
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <shape type=\"rectangle\">\n  </bsdf>\n</scene>\n"),
            scenePath() + ":3:5: error: invalid XML: Start-end tags mismatch");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <shape type=\"rectangle/>\n</scene>\n"),
            scenePath() + ":2:16: error: invalid XML: Error parsing element attribute");
  EXPECT_EQ(errorOfScene(""), scenePath() + ":1:1: error: invalid XML: No document element found");
}

TEST_F(MitsubaScratch, UnknownElementsAndTypes) {
  const std::string head = "<scene version=\"3.0.0\">\n";
  EXPECT_EQ(errorOfScene(head + "  <shap type=\"rectangle\"/>\n</scene>"),
            scenePath() +
                ":2:3: error: unknown element 'shap' in <scene>; valid elements: bsdf, default, emitter, "
                "include, integrator, path, sensor, shape");
  EXPECT_EQ(errorOfScene(head + "  <!-- \xC3\xA9 --><shap/>\n</scene>"),  // columns count characters
            scenePath() +
                ":2:13: error: unknown element 'shap' in <scene>; valid elements: bsdf, default, emitter, "
                "include, integrator, path, sensor, shape");
  EXPECT_EQ(errorOfScene(head + "  <texture type=\"bitmap\"/>\n</scene>"),
            scenePath() +
                ":2:3: error: unsupported element 'texture' in <scene>; valid elements: bsdf, default, "
                "emitter, include, integrator, path, sensor, shape");
  EXPECT_EQ(errorOfScene(head + "  <shape type=\"cylinder\"/>\n</scene>"),
            scenePath() +
                ":2:16: error: unsupported shape type 'cylinder'; supported types: cube, disk, obj, ply, "
                "rectangle, sphere");
  EXPECT_EQ(errorOfScene(head + "  <bsdf type=\"principled\" id=\"P\"/>\n</scene>"),
            scenePath() +
                ":2:15: error: unsupported bsdf type 'principled'; supported types: conductor, dielectric, "
                "diffuse, plastic, roughconductor, roughdielectric, roughplastic, thindielectric, twosided");
  EXPECT_EQ(
      errorOfScene(head + "  <bsdf type=\"diffuse\">\n    <texture type=\"bitmap\" name=\"reflectance\"/>\n"
                          "  </bsdf>\n</scene>"),
      scenePath() + ":3:5: error: texture 'bitmap' needs parameter 'filename'");  // bitmaps are read now
  EXPECT_EQ(errorOfScene(head + "  <emitter type=\"area\"/>\n</scene>"),
            scenePath() + ":2:18: error: an 'area' emitter must be nested in a <shape>");
  EXPECT_EQ(errorOfScene(head + "  <emitter type=\"skysun\"/>\n</scene>"),
            scenePath() +
                ":2:18: error: unsupported emitter type 'skysun'; supported types: constant, directional, "
                "envmap, point, "
                "spot (and 'area' inside a <shape>)");
  EXPECT_EQ(
      errorOfScene(head + "  <shape type=\"cube\">\n    <emitter type=\"point\"/>\n  </shape>\n</scene>"),
      scenePath() + ":3:20: error: emitter 'point' cannot be nested in a shape; only 'area' can");
  EXPECT_EQ(
      errorOfScene(head + "  <sensor type=\"orthographic\"/>\n</scene>"),
      scenePath() + ":2:17: error: unsupported sensor type 'orthographic'; supported types: perspective");
  EXPECT_EQ(errorOfScene(head + "  <sensor type=\"perspective\">\n    <film type=\"hdrfilm\">\n"
                                "      <rfilter type=\"mitchell\"/>\n    </film>\n  </sensor>\n</scene>"),
            scenePath() +
                ":4:22: error: unsupported rfilter type 'mitchell'; supported types: box, gaussian, tent");
  EXPECT_EQ(errorOfScene(head + "  <shape type=\"cube\">oops</shape>\n</scene>"),
            scenePath() + ":2:22: error: unexpected text 'oops' in <shape>");
}

TEST_F(MitsubaScratch, BadValues) {
  const std::string sensor = "<scene version=\"3.0.0\">\n  <sensor type=\"perspective\">\n";
  const std::string end = "  </sensor>\n</scene>";
  EXPECT_EQ(errorOfScene(sensor + "    <float name=\"fov\" value=\"wide\"/>\n" + end),
            scenePath() + ":3:30: error: parameter 'fov': expected a number, got 'wide'");
  EXPECT_EQ(errorOfScene(sensor + "    <float name=\"fov\" value=\"inf\"/>\n" + end),
            scenePath() + ":3:30: error: parameter 'fov': 'inf' is not a finite number");
  EXPECT_EQ(errorOfScene(sensor + "    <float name=\"fov\" value=\"1e999\"/>\n" + end),
            scenePath() + ":3:30: error: parameter 'fov': '1e999' is not a finite number");
  EXPECT_EQ(errorOfScene(sensor + "    <float name=\"fov\" value=\"200\"/>\n" + end),
            scenePath() +
                ":3:30: error: parameter 'fov' of sensor 'perspective' must be in (0, 180) degrees, got 200");
  EXPECT_EQ(errorOfScene(sensor + "    <string name=\"fov\" value=\"20\"/>\n" + end),
            scenePath() +
                ":3:5: error: parameter 'fov' of sensor 'perspective' must be a float, not a string "
                "(<string>)");
  EXPECT_EQ(errorOfScene(sensor +
                         "    <float name=\"fov\" value=\"30\"/>\n    <string name=\"fov_axis\" "
                         "value=\"z\"/>\n" +
                         end),
            scenePath() +
                ":4:36: error: parameter 'fov_axis' of sensor 'perspective' must be one of diagonal, "
                "larger, smaller, x, y; got 'z'");
  EXPECT_EQ(errorOfScene(sensor +
                         "    <film type=\"hdrfilm\">\n      <integer name=\"width\" value=\"1.5\"/>\n"
                         "    </film>\n" +
                         end),
            scenePath() + ":4:36: error: parameter 'width': expected an integer, got '1.5'");
  EXPECT_EQ(errorOfScene(sensor +
                         "    <transform name=\"to_world\">\n      <scale value=\"2\"/>\n"
                         "    </transform>\n" +
                         end),
            scenePath() +
                ":3:5: error: the to_world of sensor 'perspective' must not scale (its first three columns "
                "must be unit vectors)");
  EXPECT_EQ(errorOfScene(sensor +
                         "    <transform name=\"to_world\">\n      <lookat origin=\"0, 0, 0\" "
                         "target=\"0, 0, 0\"/>\n    </transform>\n" +
                         end),
            scenePath() +
                ":4:7: error: lookat in transform 'to_world' is degenerate: the target equals the origin, "
                "or up is parallel to the viewing direction");
  EXPECT_EQ(errorOfScene(sensor +
                         "    <transform name=\"to_world\">\n      <lookat origin=\"0, 0\" "
                         "target=\"0, 0, 1\"/>\n    </transform>\n" +
                         end),
            scenePath() +
                ":4:23: error: lookat in transform 'to_world': attribute 'origin' needs 3 numbers, got 2");

  const std::string shape = "<scene version=\"3.0.0\">\n  <shape type=\"rectangle\">\n";
  const std::string shapeEnd = "  </shape>\n</scene>";
  EXPECT_EQ(errorOfScene(shape +
                         "    <transform name=\"to_world\">\n      <matrix value=\"1 0 0 0 0 1 0 0 0 0 1 "
                         "0 0 0 0\"/>\n    </transform>\n" +
                         shapeEnd),
            scenePath() + ":4:22: error: matrix in transform 'to_world' needs 16 numbers (or 9), got 15");
  EXPECT_EQ(errorOfScene(shape +
                         "    <transform name=\"to_world\">\n      <matrix value=\"1 0 0 0 0 1 0 0 0 0 1 "
                         "0 0 0 0 one\"/>\n    </transform>\n" +
                         shapeEnd),
            scenePath() + ":4:22: error: matrix in transform 'to_world': expected a number, got 'one'");
  EXPECT_EQ(errorOfScene(shape +
                         "    <transform name=\"to_world\">\n      <rotate x=\"0\" angle=\"30\"/>\n"
                         "    </transform>\n" +
                         shapeEnd),
            scenePath() + ":4:7: error: rotate in transform 'to_world': the rotation axis is zero");
  EXPECT_EQ(errorOfScene(shape +
                         "    <transform name=\"to_world\">\n      <translate value=\"1 2\"/>\n"
                         "    </transform>\n" +
                         shapeEnd),
            scenePath() +
                ":4:25: error: translate in transform 'to_world': 'value' needs 1 or 3 numbers, got 2 "
                "('1 2')");
  EXPECT_EQ(errorOfScene(shape +
                         "    <transform name=\"to_world\">\n      <shear value=\"1\"/>\n"
                         "    </transform>\n" +
                         shapeEnd),
            scenePath() +
                ":4:7: error: unknown element 'shear' in transform 'to_world'; valid elements: lookat, "
                "matrix, rotate, scale, translate");
  EXPECT_EQ(errorOfScene(shape + "    <boolean name=\"flip_normals\" value=\"yes\"/>\n" + shapeEnd),
            scenePath() + ":3:41: error: parameter 'flip_normals': expected true or false, got 'yes'");

  const std::string bsdf = "<scene version=\"3.0.0\">\n  <bsdf type=\"diffuse\">\n";
  const std::string bsdfEnd = "  </bsdf>\n</scene>";
  EXPECT_EQ(
      errorOfScene(bsdf + "    <rgb name=\"reflectance\" value=\"0.5, 0.5\"/>\n" + bsdfEnd),
      scenePath() + ":3:36: error: parameter 'reflectance': rgb needs 1 or 3 numbers, got 2 ('0.5, 0.5')");
  EXPECT_EQ(errorOfScene(bsdf + "    <rgb name=\"reflectance\" value=\"-0.1, 0.5, 0.5\"/>\n" + bsdfEnd),
            scenePath() +
                ":3:36: error: parameter 'reflectance' of bsdf 'diffuse' must not be negative, got (-0.1, "
                "0.5, 0.5)");
  EXPECT_EQ(errorOfScene(bsdf +
                         "    <float name=\"reflectance\" value=\"0.5\"/>\n"
                         "    <float name=\"reflectance\" value=\"0.6\"/>\n" +
                         bsdfEnd),
            scenePath() + ":4:5: error: parameter 'reflectance' of bsdf 'diffuse' is given twice (first at " +
                scenePath() + ":3:5)");
  EXPECT_EQ(
      errorOfScene(bsdf + "    <float nme=\"reflectance\" value=\"0.5\"/>\n" + bsdfEnd),
      scenePath() + ":3:12: error: unexpected attribute 'nme' in <float>; valid attributes: name, value");
  EXPECT_EQ(errorOfScene(bsdf + "    <float value=\"0.5\"/>\n" + bsdfEnd),
            scenePath() + ":3:5: error: missing attribute 'name' in <float>");
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <bsdf type=\"conductor\">\n    <string name=\"material\" "
                   "value=\"Unobtainium\"/>\n" +
                   bsdfEnd),
      scenePath() +
          ":3:36: error: unsupported conductor material 'Unobtainium'; supported materials: Ag, Al, "
          "Au, Cr, Cu, Hg, Ni, Ni_palik, W, none");

  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <emitter type=\"spot\">\n    <float name=\"cutoff_angle\" "
                   "value=\"10\"/>\n    <float name=\"beam_width\" value=\"15\"/>\n  </emitter>\n</scene>"),
      scenePath() +
          ":4:37: error: parameter 'beam_width' of emitter 'spot' must be in [0, cutoff_angle = 10] "
          "degrees, got 15");
}

TEST_F(MitsubaScratch, BadStructure) {
  EXPECT_EQ(errorOfScene("<scene>\n</scene>"),
            scenePath() + ":1:1: error: missing attribute 'version' in <scene>");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0\">\n</scene>"),
            scenePath() + ":1:17: error: invalid version '3.0' in <scene>; expected major.minor.patch");
  EXPECT_EQ(errorOfScene("<shape type=\"cube\"/>"),
            scenePath() + ":1:1: error: root element must be <scene>, not <shape>");
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <default name=\"res\" value=\"64\"/>\n  <sensor "
                   "type=\"perspective\">\n    <float name=\"fov\" value=\"$fov\"/>\n  </sensor>\n</scene>"),
      scenePath() + ":4:30: error: undefined parameter '$fov'; parameters defined with <default>: res");
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <bsdf type=\"diffuse\" id=\"B\"/>\n  <bsdf type=\"diffuse\" "
                   "id=\"A\"/>\n  <shape type=\"rectangle\">\n    <ref id=\"Nope\"/>\n  </shape>\n</scene>"),
      scenePath() + ":5:14: error: unknown bsdf id 'Nope' in <ref>; defined bsdf ids: A, B");
  EXPECT_EQ(
      errorOfScene(
          "<scene version=\"3.0.0\">\n  <shape type=\"rectangle\" id=\"S\"/>\n  <shape type=\"cube\">\n"
          "    <ref id=\"S\"/>\n  </shape>\n</scene>"),
      scenePath() + ":4:14: error: <ref> id 'S' names a shape (at " + scenePath() + ":2:3), not a bsdf");
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <bsdf type=\"diffuse\" id=\"A\"/>\n  <bsdf type=\"diffuse\" "
                   "id=\"A\"/>\n</scene>"),
      scenePath() + ":3:28: error: duplicate id 'A' (first defined at " + scenePath() + ":2:3)");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <shape type=\"cube\">\n    <bsdf type=\"diffuse\"/>\n"
                         "    <bsdf type=\"diffuse\"/>\n  </shape>\n</scene>"),
            scenePath() + ":4:5: error: shape 'cube' has more than one bsdf");
  EXPECT_EQ(
      errorOfScene("<scene version=\"3.0.0\">\n  <bsdf type=\"twosided\" id=\"T\">\n    <ref id=\"T\"/>\n"
                   "  </bsdf>\n</scene>"),
      scenePath() + ":2:3: error: bsdf 'T' contains itself through <ref>");
}

TEST_F(MitsubaScratch, MissingMeshFile) {
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <shape type=\"obj\">\n    <string name=\"filename\" "
                         "value=\"missing.obj\"/>\n  </shape>\n</scene>"),
            scenePath() + ":3:5: error: mesh file 'missing.obj' not found (looked in " + mDir.string() + ")");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <shape type=\"ply\"/>\n</scene>"),
            scenePath() + ":2:3: error: shape 'ply' needs parameter 'filename'");
}

TEST_F(MitsubaScratch, IncludeErrors) {
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <include filename=\"nothere.xml\"/>\n</scene>"),
            scenePath() + ":2:22: error: included file 'nothere.xml' not found");
  // An error inside an included file is located in that file.
  const std::string bad =
      write("sub/bad.xml", "<scene version=\"3.0.0\">\n  <bsdf type=\"principled\"/>\n</scene>");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <include filename=\"sub/bad.xml\"/>\n</scene>"),
            bad +
                ":2:15: error: unsupported bsdf type 'principled'; supported types: conductor, dielectric, "
                "diffuse, "
                "plastic, roughconductor, roughdielectric, roughplastic, thindielectric, twosided");
  const std::string broken = write("sub/broken.xml", "<scene version=\"3.0.0\">\n  <bsdf>\n</scene>");
  EXPECT_EQ(errorOfScene("<scene version=\"3.0.0\">\n  <include filename=\"sub/broken.xml\"/>\n</scene>"),
            broken + ":3:3: error: invalid XML: Start-end tags mismatch");
  // a.xml -> b.xml -> a.xml
  write("b.xml", "<scene version=\"3.0.0\">\n  <include filename=\"a.xml\"/>\n</scene>");
  const std::string a =
      write("a.xml", "<scene version=\"3.0.0\">\n  <include filename=\"b.xml\"/>\n</scene>");
  EXPECT_EQ(errorOf(a),
            (mDir / "b.xml").string() + ":2:22: error: include cycle: 'a.xml' is already being read");
}

}  // namespace
}  // namespace radray
