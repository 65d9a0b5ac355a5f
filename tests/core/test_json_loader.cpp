// radray's JSON scene format: good files parse to the values they spell; every malformed
// file fails with its exact message and file:line:column.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "core/scene_desc.h"
#include "radray/image.h"

namespace radray {
namespace {

const std::string kJson = std::string(RADRAY_SOURCE_DIR) + "/tests/data/json/";
const std::string kMeshDir = std::string(RADRAY_SOURCE_DIR) + "/tests/data/meshes/";
constexpr double kPiD = 3.14159265358979323846;

void expectRgb(const Rgb& c, float r, float g, float b) {
  EXPECT_FLOAT_EQ(c.x, r);
  EXPECT_FLOAT_EQ(c.y, g);
  EXPECT_FLOAT_EQ(c.z, b);
}

void expectVec(const DVec3& v, double x, double y, double z, double tol = 1e-12) {
  EXPECT_NEAR(v.x, x, tol);
  EXPECT_NEAR(v.y, y, tol);
  EXPECT_NEAR(v.z, z, tol);
}

/// A matrix from its four columns (the CameraDesc / Mitsuba layout: left, up, dir, origin).
DMat4 fromColumns(DVec3 c0, DVec3 c1, DVec3 c2, DVec3 c3) {
  DMat4 m(1.0);
  m[0] = glm::dvec4(c0, 0);
  m[1] = glm::dvec4(c1, 0);
  m[2] = glm::dvec4(c2, 0);
  m[3] = glm::dvec4(c3, 1);
  return m;
}

void expectMatrix(const DMat4& actual, const DMat4& expected, double tol = 1e-12) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(actual[c][r], expected[c][r], tol) << "column " << c << " row " << r;
  }
}

const ShapeDesc& shapeById(const SceneDesc& d, const std::string& id) {
  for (const ShapeDesc& s : d.shapes) {
    if (s.id == id) return s;
  }
  throw std::runtime_error("no shape " + id);
}

std::string errorOf(const std::string& path) {
  try {
    loadJsonScene(path);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "no error";
}

// ----------------------------------------------------------------------------------------

TEST(JsonLoader, FullSceneCameraFilmRender) {
  const SceneDesc d = loadJsonScene(kJson + "full.json");
  EXPECT_EQ(d.path, kJson + "full.json");
  const CameraDesc& cam = d.camera;
  EXPECT_EQ(cam.loc.str(), kJson + "full.json:3:3");
  EXPECT_EQ(cam.type, CameraType::Perspective);
  EXPECT_DOUBLE_EQ(cam.fovDeg, 45.0);
  EXPECT_EQ(cam.fovAxis, FovAxis::Y);
  EXPECT_DOUBLE_EQ(cam.nearClip, 0.01);
  // look_at eye 0, target +x, up +z: dir = +x, left = up x dir = +y, up' = dir x left = +z.
  expectMatrix(cam.toWorld, fromColumns({0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 0, 0}));

  EXPECT_EQ(d.film.width, 320);
  EXPECT_EQ(d.film.height, 240);
  EXPECT_EQ(d.film.filter, FilterType::Gaussian);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 2.0);  // gaussian default: 4 sigma, sigma 0.5

  EXPECT_EQ(d.render.spp, 4);
  EXPECT_EQ(d.render.mirrorDepth, 3);            // max_depth: the mirror recursion limit
  EXPECT_FALSE(d.render.pathDepth.has_value());  // path_depth absent: unlimited
  EXPECT_EQ(d.render.rrDepth, 3);
  expectRgb(d.render.ambient, 0.1f, 0.1f, 0.1f);
  EXPECT_EQ(d.render.seed, 7u);
  EXPECT_EQ(d.render.method, "whitted");
}

TEST(JsonLoader, FullSceneMaterials) {
  const SceneDesc d = loadJsonScene(kJson + "full.json");
  // Three named in the scene, then the two of two_quads.obj (the second use of the file
  // names its own material, the third turns file materials off).
  ASSERT_EQ(d.materials.size(), 5u);
  EXPECT_EQ(d.findMaterial("red"), 0);
  EXPECT_EQ(d.findMaterial("shiny"), 1);
  EXPECT_EQ(d.findMaterial("mirror"), 2);
  EXPECT_EQ(d.findMaterial("glow"), 3);
  EXPECT_EQ(d.findMaterial("chrome"), 4);
  EXPECT_EQ(d.findMaterial("nope"), -1);
  const MaterialDesc& red = d.materials[0];
  EXPECT_EQ(red.loc.str(), kJson + "full.json:13:5");
  expectRgb(red.kd, 0.6f, 0.1f, 0.1f);
  expectRgb(red.ks, 0, 0, 0);
  expectRgb(red.kr, 0, 0, 0);
  EXPECT_TRUE(red.twoSided);
  const MaterialDesc& shiny = d.materials[1];
  expectRgb(shiny.kd, 0.2f, 0.2f, 0.2f);
  expectRgb(shiny.ks, 0.5f, 0.4f, 0.3f);
  EXPECT_FLOAT_EQ(shiny.ns, 80.0f);
  EXPECT_EQ(shiny.phongNorm, PhongNorm::Energy);
  EXPECT_FLOAT_EQ(shiny.metalTint, 0.5f);
  const MaterialDesc& mirror = d.materials[2];
  expectRgb(mirror.kd, 0, 0, 0);
  expectRgb(mirror.kr, 0.9f, 0.9f, 0.9f);
  EXPECT_EQ(mirror.phongNorm, PhongNorm::Raw);
  EXPECT_FALSE(mirror.twoSided);
  expectRgb(d.materials[4].kr, 0.8f, 0.7f, 0.6f);
}

TEST(JsonLoader, FullSceneShapes) {
  const SceneDesc d = loadJsonScene(kJson + "full.json");
  ASSERT_EQ(d.shapes.size(), 11u);

  const ShapeDesc& floor = d.shapes[0];
  EXPECT_EQ(floor.id, "floor");
  EXPECT_EQ(floor.loc.str(), kJson + "full.json:18:5");
  EXPECT_EQ(floor.type, ShapeType::Rectangle);
  EXPECT_EQ(floor.material, 0);
  EXPECT_EQ(floor.mesh->triangleCount(), 2u);
  // size [4, 2] and centre (0, 0, 1) first, then the rotation by -90 degrees about x.
  expectVec(transformPoint(floor.toWorld, {1, 1, 0}), 2, 1, -1);
  expectVec(transformPoint(floor.toWorld, {-1, -1, 0}), -2, 1, 1);

  const ShapeDesc& box = d.shapes[1];
  EXPECT_EQ(box.type, ShapeType::Box);
  EXPECT_EQ(box.material, 1);
  expectVec(transformPoint(box.toWorld, {1, 1, 1}), 1, 2, 3);
  expectVec(transformPoint(box.toWorld, {-1, -1, -1}), -1, 0, -1);

  const ShapeDesc& sphere = d.shapes[2];
  EXPECT_EQ(sphere.type, ShapeType::Sphere);
  EXPECT_EQ(sphere.material, 2);
  expectVec(transformPoint(sphere.toWorld, {0, 0, 1}), 1, 2, 3.5);

  const ShapeDesc& disk = d.shapes[3];
  EXPECT_EQ(disk.type, ShapeType::Disk);
  EXPECT_EQ(disk.material, -1);  // none named: the default grey
  ASSERT_TRUE(disk.emission.has_value());
  expectRgb(*disk.emission, 10, 20, 30);
  EXPECT_TRUE(disk.emitTwoSided);
  EXPECT_FALSE(disk.flipNormals);
  expectMatrix(disk.toWorld, glm::translate(DMat4(1.0), DVec3(0, 3, 0)));

  const ShapeDesc& hf = d.shapes[4];
  EXPECT_EQ(hf.type, ShapeType::HeightField);
  ASSERT_EQ(hf.mesh->positions.size(), 6u);  // 3 x 2 samples
  EXPECT_EQ(hf.mesh->triangleCount(), 4u);
  // Row j of "values" is y index j; z = value * z_scale.
  EXPECT_EQ(hf.mesh->positions[0], Vec3(0, 0, 0));
  EXPECT_EQ(hf.mesh->positions[1], Vec3(1, 0, 0.5f));
  EXPECT_EQ(hf.mesh->positions[4], Vec3(1, 1, 1.0f));
  EXPECT_EQ(hf.mesh->positions[5], Vec3(2, 1, 0.5f));

  const ShapeDesc& tri = d.shapes[5];
  EXPECT_EQ(tri.type, ShapeType::Mesh);
  EXPECT_TRUE(tri.flipNormals);
  ASSERT_EQ(tri.mesh->triangleCount(), 1u);
  EXPECT_EQ(tri.mesh->indices[0], UVec3(0, 1, 2));
  EXPECT_EQ(tri.mesh->positions[1], Vec3(1, 0, 0));
  ASSERT_EQ(tri.mesh->normals.size(), 3u);
  EXPECT_EQ(tri.mesh->normals[0], Vec3(0, 0, 1));  // [0, 0, 2] normalised
  ASSERT_EQ(tri.mesh->uvs.size(), 3u);
  EXPECT_EQ(tri.mesh->uvs[2], Vec2(0, 1));

  // two_quads.obj with its own materials: one shape per mesh of the file.
  EXPECT_EQ(d.shapes[6].id, "left");
  EXPECT_EQ(d.shapes[6].material, 3);
  ASSERT_TRUE(d.shapes[6].emission.has_value());  // Ke of the file
  expectRgb(*d.shapes[6].emission, 2, 3, 4);
  EXPECT_EQ(d.shapes[6].loc.str(), kJson + "full.json:26:5");
  EXPECT_EQ(d.shapes[7].id, "right");
  EXPECT_EQ(d.shapes[7].material, 4);
  // The same file with "material" and "emission" given: those win, ids get the prefix.
  EXPECT_EQ(d.shapes[8].id, "plain/left");
  EXPECT_EQ(d.shapes[9].id, "plain/right");
  for (int i : {8, 9}) {
    EXPECT_EQ(d.shapes[i].material, 0);
    ASSERT_TRUE(d.shapes[i].emission.has_value());
    expectRgb(*d.shapes[i].emission, 1, 1, 1);
  }
  // quad.gltf with "use_file_materials": false: default material, no emission; its node
  // transform is kept.
  const ShapeDesc& quad = d.shapes[10];
  EXPECT_EQ(quad.id, "quad");
  EXPECT_EQ(quad.material, -1);
  EXPECT_FALSE(quad.emission.has_value());
  expectMatrix(quad.toWorld, glm::translate(DMat4(1.0), DVec3(0, 0, 5)));
}

TEST(JsonLoader, FullSceneLights) {
  const SceneDesc d = loadJsonScene(kJson + "full.json");
  ASSERT_EQ(d.lights.size(), 4u);
  const LightDesc& point = d.lights[0];
  EXPECT_EQ(point.type, LightType::Point);
  EXPECT_EQ(point.loc.str(), kJson + "full.json:31:5");
  expectVec(point.position, 0, 5, 0);
  expectRgb(point.intensity, 100, 200, 300);
  const LightDesc& sun = d.lights[1];
  EXPECT_EQ(sun.type, LightType::Directional);
  expectVec(sun.direction, 0, -1, 0);  // normalised
  expectRgb(sun.irradiance, 3, 3, 3);
  const LightDesc& spot = d.lights[2];
  EXPECT_EQ(spot.type, LightType::Spot);
  expectVec(spot.position, 0, 4, 0);
  expectVec(spot.direction, 0, 0, -1);
  expectRgb(spot.intensity, 50, 50, 50);
  EXPECT_DOUBLE_EQ(spot.cutoffDeg, 40.0);
  EXPECT_DOUBLE_EQ(spot.falloffDeg, 30.0);
  EXPECT_DOUBLE_EQ(d.lights[3].cutoffDeg, 20.0);
  EXPECT_DOUBLE_EQ(d.lights[3].falloffDeg, 15.0);  // 3/4 of the cutoff, as Mitsuba's beam_width
}

TEST(JsonLoader, FullSceneWarnsOnlyAboutTheDegenerateTriangles) {
  const SceneDesc d = loadJsonScene(kJson + "full.json");
  const std::string msg = "dropped 1 degenerate triangle (zero area or non-finite) of mesh 'right' in '" +
                          kMeshDir + "two_quads.obj'";
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].loc.str(), kJson + "full.json:26:30");  // the "file" value
  EXPECT_EQ(d.warnings[0].message, msg);
  EXPECT_EQ(d.warnings[1].loc.str(), kJson + "full.json:27:45");
  EXPECT_EQ(d.warnings[1].message, msg);
}

TEST(JsonLoader, TransformsApplyInListedOrderAfterConveniences) {
  const SceneDesc d = loadJsonScene(kJson + "transforms.json");
  ASSERT_EQ(d.shapes.size(), 7u);
  // [scale 2, translate +x]: scaling acts first.
  const ShapeDesc& st = shapeById(d, "scale-then-translate");
  expectVec(transformPoint(st.toWorld, {1, 0, 0}), 3, 0, 0);
  expectMatrix(st.toWorld, glm::translate(DMat4(1.0), DVec3(1, 0, 0)) * glm::scale(DMat4(1.0), DVec3(2)));
  // [translate +x, rotate 90 about z (axis given unnormalised)]: the origin ends on +y.
  const ShapeDesc& tr = shapeById(d, "translate-then-rotate");
  expectVec(transformPoint(tr.toWorld, {0, 0, 0}), 0, 1, 0);
  expectVec(transformPoint(tr.toWorld, {1, 0, 0}), 0, 2, 0);
  // Sphere centre 1 radius 2, then the rotation: (1,0,0) -> (3,0,0) -> (0,3,0).
  expectVec(transformPoint(shapeById(d, "convenience-first").toWorld, {1, 0, 0}), 0, 3, 0);
  const ShapeDesc& box = shapeById(d, "min-max");
  expectVec(transformPoint(box.toWorld, {-1, -1, -1}), 0, 0, 0);
  expectVec(transformPoint(box.toWorld, {1, 1, 1}), 2, 4, 6);
  // "matrix" is row-major: the last column of the rows is the translation.
  const ShapeDesc& m = shapeById(d, "matrix");
  expectMatrix(m.toWorld, fromColumns({1, 0, 0}, {0, 2, 0}, {0, 0, 3}, {5, 6, 7}));
  expectVec(transformPoint(m.toWorld, {1, 1, 1}), 6, 8, 10);
  expectMatrix(shapeById(d, "look-at").toWorld, fromColumns({0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 0, 0}));
  expectMatrix(shapeById(d, "scale-vector").toWorld, glm::scale(DMat4(1.0), DVec3(1, 2, 3)));
  EXPECT_TRUE(d.warnings.empty());
}

TEST(JsonLoader, CameraMatrixIsRowMajorAndMatchesLookAt) {
  // eye (1,2,3) looking down -z with up +y: left = up x dir = -x (Mitsuba's look_at).
  const DMat4 expected = fromColumns({-1, 0, 0}, {0, 1, 0}, {0, 0, -1}, {1, 2, 3});
  const SceneDesc m = loadJsonScene(kJson + "camera_matrix.json");
  expectMatrix(m.camera.toWorld, expected);
  EXPECT_DOUBLE_EQ(m.camera.fovDeg, 30.0);
  EXPECT_EQ(m.camera.fovAxis, FovAxis::X);  // the default, as Mitsuba's
  const SceneDesc f = loadJsonScene(kJson + "camera_focal.json");
  expectMatrix(f.camera.toWorld, expected);  // "up" defaults to +y
}

TEST(JsonLoader, FovFromFocalLengthSpansTheFilmDiagonal) {
  // Mitsuba: fov = 2 atan(diagonal / 2f) across a 36 x 24 mm film, fov_axis diagonal.
  const SceneDesc d = loadJsonScene(kJson + "camera_focal.json");
  EXPECT_NEAR(d.camera.fovDeg, 63.43996659541458, 1e-9);
  EXPECT_NEAR(d.camera.fovDeg, 2.0 * std::atan(std::sqrt(36.0 * 36.0 + 24.0 * 24.0) / 70.0) * 180.0 / kPiD,
              1e-12);
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Diagonal);
  EXPECT_TRUE(d.warnings.empty());
  const std::string f = kJson + "camera_focal_film.json";  // 50 mm on 24 x 24
  const SceneDesc s = loadJsonScene(f);
  EXPECT_NEAR(s.camera.fovDeg, 37.49558122422919, 1e-9);
  EXPECT_EQ(s.camera.fovAxis, FovAxis::Diagonal);
  ASSERT_EQ(s.warnings.size(), 1u);  // a focal length fixes the axis
  EXPECT_EQ(s.warnings[0].loc.str(), f + ":2:57");
  EXPECT_EQ(s.warnings[0].message, "unused key 'fov_axis' (likely a typo)");
}

TEST(JsonLoader, ZeroEmissionMeansNoneAndTurnsAFilesKeOff) {
  const SceneDesc d = loadJsonScene(kJson + "emission_off.json");
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Smaller);  // applies to the default fov too
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, CameraDesc{}.fovDeg);
  ASSERT_EQ(d.shapes.size(), 3u);
  EXPECT_EQ(d.shapes[0].id, "left");
  EXPECT_EQ(d.materials.at(static_cast<size_t>(d.shapes[0].material)).name, "glow");  // materials still used
  for (const ShapeDesc& s : d.shapes) EXPECT_FALSE(s.emission.has_value()) << s.id;
}

TEST(JsonLoader, InapplicableKeysAreWarningsNotErrors) {
  const std::string f = kJson + "camera_ortho.json";
  const SceneDesc d = loadJsonScene(f);
  EXPECT_EQ(d.camera.type, CameraType::Orthographic);
  EXPECT_DOUBLE_EQ(d.camera.orthoHeight, 5.0);
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, CameraDesc{}.fovDeg);  // "fov" was not applied
  EXPECT_EQ(d.film.filter, FilterType::Box);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 0.5);
  ASSERT_EQ(d.warnings.size(), 5u);
  const std::pair<std::string, std::string> expected[] = {
      {f + ":2:51", "unused key 'fov' (likely a typo)"},
      {f + ":2:62", "unused key 'fov_axis' (likely a typo)"},
      {f + ":4:30", "unused key 'radius' (likely a typo)"},
      {f + ":6:79", "unused key 'position' (likely a typo)"},
      {f + ":5:17",
       "material 'grey': kd + ks + kr = 1.1 in the red channel exceeds 1 (reflects more light than it "
       "receives)"},
  };
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(d.warnings[i].loc.str(), expected[i].first);
    EXPECT_EQ(d.warnings[i].message, expected[i].second);
  }
}

TEST(JsonLoader, HeightFieldFromImage) {
  const SceneDesc d = loadJsonScene(kJson + "heightfield_image.json");
  ASSERT_EQ(d.shapes.size(), 1u);
  const TriMesh& m = *d.shapes[0].mesh;
  ASSERT_EQ(m.positions.size(), 6u);  // hf.pgm is 3 x 2
  // The image's top row is the largest y: row 0 (0 51 255) lands at j = 1; z_scale 2.
  EXPECT_EQ(m.positions[3], Vec3(0, 1, 0));
  EXPECT_NEAR(m.positions[4].z, 2.0f * 51.0f / 255.0f, 1e-6f);
  EXPECT_EQ(m.positions[4].x, 1.0f);
  EXPECT_NEAR(m.positions[5].z, 2.0f, 1e-6f);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.positions[static_cast<size_t>(i)].z, 2.0f, 1e-6f);
  EXPECT_TRUE(d.warnings.empty());
}

TEST(JsonLoader, MinimalSceneTakesTheDefaults) {
  const std::string f = kJson + "minimal.json";
  const SceneDesc d = loadScene(f);
  EXPECT_EQ(d.camera.loc.str(), f);  // no camera in the file: only the file is known
  EXPECT_EQ(d.camera.toWorld, DMat4(1.0));
  EXPECT_EQ(d.film.width, 512);
  EXPECT_EQ(d.film.filter, FilterType::Tent);
  EXPECT_EQ(d.render.spp, 16);
  ASSERT_EQ(d.shapes.size(), 1u);
  EXPECT_EQ(d.shapes[0].material, -1);
  EXPECT_EQ(d.shapes[0].toWorld, DMat4(1.0));
  EXPECT_EQ(d.shapes[0].loc.str(), f + ":1:13");
  EXPECT_TRUE(d.materials.empty());
  EXPECT_TRUE(d.lights.empty());
  EXPECT_TRUE(d.warnings.empty());
}

TEST(JsonLoader, SceneErrorCarriesLocationAndOffendingText) {
  try {
    loadJsonScene(kJson + "bad/unknown_key.json");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_EQ(e.loc().file, kJson + "bad/unknown_key.json");
    EXPECT_EQ(e.loc().line, 3);
    EXPECT_EQ(e.loc().column, 5);
    EXPECT_EQ(e.text(), "fovv");
    EXPECT_EQ(e.message().rfind("unknown key 'fovv' in camera", 0), 0u);
  }
}

TEST(JsonLoader, LoadSceneDispatchesByExtension) {
  EXPECT_EQ(loadScene(kJson + "minimal.json").shapes.size(), 1u);
  try {
    loadScene("dir/scene.obj");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(),
                 "dir/scene.obj: error: unknown scene file extension '.obj'; valid extensions: .glb, .gltf, "
                 ".json, .pbrt, .xml");
  }
  try {
    loadScene("scene");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(
        e.what(),
        "scene: error: scene file has no extension; valid extensions: .glb, .gltf, .json, .pbrt, .xml");
  }
  // The extension is matched without regard to case: this reaches the JSON reader.
  const std::string missing = kJson + "no_such_scene.JSON";
  try {
    loadScene(missing);
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()),
              missing + ": error: cannot read scene file '" + missing + "': No such file or directory");
  }
}

// ----------------------------------------------------------------------------------------
// Malformed files: the exact message, line and column. "{dir}" stands for the directory
// of the bad files.

struct BadFile {
  const char* file;
  const char* expected;  // after "<path>:"
};

void PrintTo(const BadFile& b, std::ostream* os) { *os << b.file; }

class JsonBadFile : public testing::TestWithParam<BadFile> {};

TEST_P(JsonBadFile, FailsWithExactMessage) {
  const std::string dir = kJson + "bad";
  const std::string path = dir + "/" + GetParam().file;
  std::string expected = path + ":" + GetParam().expected;
  for (size_t at; (at = expected.find("{dir}")) != std::string::npos;) expected.replace(at, 5, dir);
  EXPECT_EQ(errorOf(path), expected);
}

const BadFile kBadFiles[] = {
    {"unknown_key.json",
     "3:5: error: unknown key 'fovv' in camera; valid keys: film_size, focal_length, fov, fov_axis, height, "
     "look_at, "
     "matrix, near, type"},
    {"unknown_metal.json",
     "2:61: error: unknown metal 'Unobtainium'; valid values: Ag, Al, Au, Cr, Cu, Hg, Ni, Ni_palik, W"},
    {"roughness_range.json", "2:62: error: 'roughness' must be in (0, 1], got 1.5"},
    {"metal_and_eta.json", "2:32: error: give either 'metal' or 'eta' and 'k', not both"},
    {"lambert_with_ks.json",
     "2:43: error: model 'lambert' has no specular lobe; remove 'ks' or choose another model"},
    {"unknown_environment.json", "2:27: error: unknown environment type 'sky'; valid types: gradient, map"},
    {"unknown_top_key.json",
     "2:3: error: unknown key 'shape' in scene; valid keys: camera, environment, film, lights, materials, "
     "render, shapes"},
    {"unknown_shape_type.json",
     "3:14: error: unknown shape type 'sphre'; valid types: box, disk, heightfield, mesh, rectangle, sphere, "
     "triangles"},
    {"shape_without_type.json",
     "2:14: error: shape needs a 'type'; valid types: box, disk, heightfield, mesh, rectangle, sphere, "
     "triangles"},
    {"unknown_enum.json", "2:22: error: unknown filter 'boxx'; valid values: box, gaussian, tent"},
    {"wrong_type.json", "2:21: error: 'spp' must be an integer, got string"},
    {"float_for_int.json", "2:21: error: 'spp' must be an integer, got number"},
    {"color_type.json", "2:25: error: 'ambient' must be a number or an array of 3 numbers, got string"},
    {"short_vector.json", "2:33: error: 'eye' must be an array of 3 numbers, got an array of 2"},
    {"not_object.json", "1:1: error: 'scene' must be an object, got array"},
    {"overflow.json", "3:12: error: invalid JSON: number overflow parsing '1e999'"},
    {"negative_albedo.json", "3:25: error: 'kd' must not be negative, got -0.1"},
    {"albedo_above_one.json", "2:29: error: 'ks' must be at most 1 (an albedo), got 1.5"},
    {"negative_radius.json", "2:43: error: 'radius' must be positive, got -2"},
    {"fov_range.json", "1:20: error: 'fov' must be in (0, 180), got 200"},
    {"tab_column.json", "2:27: error: 'max_depth' must be at least 0, got -1"},
    {"utf8_column.json", "2:38: error: 'type' must be a string, got integer"},  // columns count bytes
    {"after_comments.json", "4:35: error: 'spp' must be at least 1, got 0"},
    {"missing_mesh.json",
     "4:14: error: cannot read mesh file '{dir}/no_such_mesh.obj': No such file or directory"},
    {"missing_image.json",
     "2:47: error: cannot read height field image '{dir}/no_such_image.png': Could not open file "
     "\"{dir}/no_such_image.png\""},
    {"unknown_material.json", "3:42: error: unknown material 'rd'; defined materials: blue, red"},
    {"no_materials.json", "3:42: error: unknown material 'rd'; no materials are defined"},
    {"duplicate_key.json", "5:5: error: duplicate key 'spp' (first at line 3, column 5)"},
    {"bom_duplicate.json", "1:49: error: duplicate key 'film' (first at line 1, column 27)"},
    {"transform_two_keys.json",
     "2:45: error: 'transform[0]' must have exactly one key (translate, rotate, scale, matrix or look_at), "
     "got 2"},
    {"transform_unknown.json",
     "2:72: error: unknown key 'rotat' in transform; valid keys: look_at, matrix, rotate, scale, translate"},
    {"projective_matrix.json", "2:24: error: 'matrix' must be affine (last row 0 0 0 1)"},
    {"light_missing_key.json", "3:5: error: point light needs 'intensity'"},
    {"spot_falloff.json", "3:40: error: 'falloff' must not exceed 'cutoff' (20), got 30"},
    {"index_out_of_range.json", "3:34: error: 'indices[0][2]' must be at most 2, got 3"},
    {"fov_and_focal.json", "2:25: error: give either 'fov' or 'focal_length', not both"},
    {"up_parallel.json", "2:25: error: 'up' must not be parallel to the viewing direction"},
    {"empty_box.json", "2:55: error: 'max' must exceed 'min' on every axis"},
    {"ragged_heightfield.json", "2:60: error: 'values[1]' must have 3 numbers like 'values[0]', got 2"},
    // Syntax errors: nlohmann's reason, at the start of the token it stopped on.
    {"syntax_error.json",
     "2:24: error: invalid JSON: syntax error while parsing object - unexpected string literal; expected "
     "'}'"},
    {"trailing_comma.json",
     "2:23: error: invalid JSON: syntax error while parsing object key - unexpected '}'; expected string "
     "literal"},
    {"truncated.json",
     "3:1: error: invalid JSON: syntax error while parsing object key - unexpected end of input; expected "
     "string "
     "literal"},
    {"invalid_literal.json", "2:21: error: invalid JSON: syntax error while parsing value - invalid literal"},
    {"bad_number.json",
     "1:20: error: invalid JSON: syntax error while parsing value - invalid number; expected digit after "
     "'.'"},
    {"newline_in_string.json",
     "2:42: error: invalid JSON: syntax error while parsing value - invalid string: control character U+000A "
     "(LF) "
     "must be escaped to \\u000A or \\n"},
    {"open_comment.json",
     "2:24: error: invalid JSON: syntax error while parsing object - invalid comment; missing closing '*/'; "
     "expected '}'"},
    {"open_comment_eof.json",
     "2:24: error: invalid JSON: syntax error while parsing object - invalid comment; missing closing '*/'; "
     "expected '}'"},
};

INSTANTIATE_TEST_SUITE_P(Json, JsonBadFile, testing::ValuesIn(kBadFiles),
                         [](const testing::TestParamInfo<BadFile>& info) {
                           std::string name = info.param.file;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return name;
                         });

TEST(JsonLoader, ReflectionModelsFresnelAndTheLightAtInfinity) {
  const std::string path = kJson + "materials_lights.json";
  const SceneDesc d = loadJsonScene(path);
  auto mat = [&](const std::string& name) -> const MaterialDesc& {
    return d.materials[d.findMaterial(name)];
  };
  EXPECT_FLOAT_EQ(mat("plaster").nd, 2.0f);
  const MaterialDesc& plastic = mat("plastic");
  EXPECT_EQ(plastic.model, SpecularModel::BlinnPhong);
  EXPECT_EQ(plastic.phongNorm, PhongNorm::Energy);
  EXPECT_FLOAT_EQ(plastic.metalTint, 0.25f);
  EXPECT_EQ(plastic.fresnel, FresnelModel::None);
  const MaterialDesc& gold = mat("gold");
  EXPECT_EQ(gold.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(gold.distribution, MicrofacetDistribution::Beckmann);
  EXPECT_FLOAT_EQ(gold.roughness, 0.2f);
  EXPECT_EQ(gold.fresnel, FresnelModel::Conductor);  // implied by 'metal'
  expectRgb(gold.eta, 0.1431189557f, 0.3749570432f, 1.4424785571f);
  expectRgb(gold.ks, 1, 1, 1);  // a microfacet lobe without 'ks': 1, the colour is F's
  const MaterialDesc& measured = mat("measured");
  EXPECT_EQ(measured.model, SpecularModel::CookTorrance);
  EXPECT_EQ(measured.distribution, MicrofacetDistribution::GGX);  // the default
  EXPECT_FLOAT_EQ(measured.roughness, 0.1f);                      // the default
  expectRgb(measured.k, 3.9f, 2.4f, 2.1f);
  expectRgb(measured.ks, 0.9f, 0.9f, 0.9f);
  const MaterialDesc& coated = mat("coated");
  EXPECT_EQ(coated.fresnel, FresnelModel::Schlick);  // implied by 'f0'
  expectRgb(coated.f0, 0.04f, 0.04f, 0.04f);
  const MaterialDesc& silver = mat("silver");
  EXPECT_EQ(silver.fresnel, FresnelModel::Conductor);  // the mirror's Fresnel
  expectRgb(silver.kr, 1, 1, 1);
  EXPECT_EQ(mat("white").model, SpecularModel::BlinnPhong);
  expectRgb(mat("white").ks, 0, 0, 0);
  EXPECT_EQ(mat("ideal").fresnel, FresnelModel::None);

  EXPECT_EQ(d.environment.type, EnvironmentType::Gradient);
  expectRgb(d.environment.sky, 0.4f, 0.6f, 1.0f);
  expectRgb(d.environment.ground, 0.1f, 0.1f, 0.1f);
  expectVec(d.environment.up, 0, 0, 1);
  ASSERT_EQ(d.lights.size(), 2u);
  EXPECT_EQ(d.lights[0].falloffCurve, SpotFalloff::Linear);
  EXPECT_EQ(d.lights[1].falloffCurve, SpotFalloff::Smooth);

  // The only warning: n_d != 1 is non-physical, said once where it is used.
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].message,
            "material 'plaster': nd = 2 is the text's non-physical Lambert exponent; it applies to lamps' "
            "direct light only (not to indirect light, the radiosity solve or the path tracer)");
  EXPECT_EQ(d.warnings[0].loc.line, 4);
}

TEST(JsonLoader, InapplicableMaterialKeysAreWarned) {
  // 'roughness' on a Blinn-Phong material and 'ns' on a microfacet one do nothing.
  const std::string dir =
      std::filesystem::temp_directory_path() / ("radray-json-mat-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/m.json";
  std::ofstream(path) << "{\"materials\": {\"a\": {\"ks\": 0.5, \"roughness\": 0.3},\n"
                         "  \"b\": {\"model\": \"torrance_sparrow\", \"ns\": 20}}}\n";
  const SceneDesc d = loadJsonScene(path);
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].message, "unused key 'roughness' (likely a typo)");
  EXPECT_EQ(d.warnings[1].message, "unused key 'ns' (likely a typo)");
  std::filesystem::remove_all(dir);
}

TEST(JsonLoader, EnvironmentMapFromAnExr) {
  const std::string dir =
      std::filesystem::temp_directory_path() / ("radray-json-env-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  Image img(4, 2, {"R", "G", "B"});
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = float(x + 4 * y + c);
  writeImage(img, dir + "/sky.exr");
  std::ofstream(dir + "/s.json")
      << "{\"environment\": {\"type\": \"map\", \"file\": \"sky.exr\", \"scale\": 2,\n"
         "  \"transform\": {\"rotate\": {\"axis\": [0, 1, 0], \"angle\": 90}}}}\n";
  const SceneDesc d = loadJsonScene(dir + "/s.json");
  EXPECT_EQ(d.environment.type, EnvironmentType::Map);
  ASSERT_TRUE(d.environment.image);
  EXPECT_EQ(d.environment.image->width, 4);
  EXPECT_EQ(d.environment.image->height, 2);
  EXPECT_FLOAT_EQ(d.environment.image->rgb[(1 * 4 + 2) * 3 + 1], 7.0f);  // pixel (2, 1), G
  EXPECT_FLOAT_EQ(d.environment.scale, 2.0f);
  EXPECT_NEAR(d.environment.toWorld[0][2], -1.0, 1e-12);  // +x -> -z
  EXPECT_TRUE(d.warnings.empty());
  // A missing file: the error names it at the 'file' value.
  std::ofstream(dir + "/bad.json") << "{\"environment\": {\"type\": \"map\", \"file\": \"none.exr\"}}\n";
  try {
    loadJsonScene(dir + "/bad.json");
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_THAT(std::string(e.what()),
                ::testing::HasSubstr(":1:41: error: cannot read environment image '" + dir + "/none.exr'"));
  }
  std::filesystem::remove_all(dir);
}

TEST(JsonLoader, EveryBadFileIsInTheTable) {
  // A file under bad/ without an expected message would be dead data.
  size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(kJson + "bad")) {
    const std::string name = entry.path().filename().string();
    bool listed = false;
    for (const BadFile& b : kBadFiles) listed = listed || name == b.file;
    EXPECT_TRUE(listed) << name;
    ++files;
  }
  EXPECT_EQ(files, std::size(kBadFiles));
}

// ----------------------------------------------------------------------------------------
// validateScene on scenes a program builds.

SceneDesc validBase() {
  SceneDesc d;
  MaterialDesc m;
  m.name = "m";
  m.loc = SourceLoc{"x.json", 3, 4};
  m.kd = Rgb(0.5f);
  d.materials.push_back(m);
  ShapeDesc s;
  s.id = "a";
  s.loc = SourceLoc{"x.json", 9, 2};
  s.type = ShapeType::Rectangle;
  s.material = 0;
  s.mesh = std::make_shared<TriMesh>(makeRectangle());
  d.shapes.push_back(s);
  return d;
}

std::string validationError(const SceneDesc& d) {
  try {
    validateScene(d);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "no error";
}

TEST(JsonValidate, AcceptsAValidScene) {
  std::vector<Diagnostic> warnings;
  validateScene(validBase(), warnings);
  EXPECT_TRUE(warnings.empty());
}

TEST(JsonValidate, RejectsBadReflectionModelParameters) {
  SceneDesc d = validBase();
  d.materials[0].nd = 0.0f;
  EXPECT_EQ(validationError(d), "x.json:3:4: error: material 'm': nd must be finite and > 0, got 0");
  d = validBase();
  d.materials[0].model = SpecularModel::TorranceSparrow;
  d.materials[0].roughness = 0.0f;
  EXPECT_EQ(validationError(d), "x.json:3:4: error: material 'm': roughness must be in (0, 1], got 0");
  d = validBase();
  d.materials[0].fresnel = FresnelModel::Conductor;
  d.materials[0].eta = Rgb(0.0f, 1.0f, 1.0f);
  EXPECT_EQ(validationError(d),
            "x.json:3:4: error: material 'm': conductor needs eta > 0 and k >= 0, got eta (0, 1, 1) and k "
            "(0, 0, 0)");
  d = validBase();
  d.materials[0].fresnel = FresnelModel::Schlick;
  d.materials[0].f0 = Rgb(1.5f);
  EXPECT_EQ(validationError(d), "x.json:3:4: error: material 'm': f0 must be in [0, 1], got (1.5, 1.5, 1.5)");
  d = validBase();
  d.environment.type = EnvironmentType::Map;
  d.environment.loc = SourceLoc{"x.json", 20, 3};
  EXPECT_EQ(validationError(d), "x.json:20:3: error: environment: map has no image");
  // Warnings: n_d != 1, and a Fresnel term nothing uses.
  d = validBase();
  d.materials[0].nd = 3.0f;
  d.materials[0].ks = Rgb(0.2f);
  d.materials[0].fresnel = FresnelModel::Schlick;
  std::vector<Diagnostic> warnings;
  validateScene(d, warnings);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_EQ(warnings[0].message.rfind("material 'm': nd = 3 is the text's non-physical Lambert exponent", 0),
            0u);
  EXPECT_EQ(
      warnings[1].message,
      "material 'm': its Fresnel term has no effect (it weights microfacet lobes and the mirror kr only; "
      "this material has neither)");
}

TEST(JsonValidate, RejectsOutOfRangeAlbedoAndBadIndices) {
  SceneDesc d = validBase();
  d.materials[0].kd = Rgb(1.5f, 0.0f, 0.0f);
  EXPECT_EQ(validationError(d), "x.json:3:4: error: material 'm': kd must be in [0, 1], got (1.5, 0, 0)");
  d = validBase();
  d.materials[0].kr = Rgb(-0.25f);
  EXPECT_EQ(validationError(d),
            "x.json:3:4: error: material 'm': kr must be in [0, 1], got (-0.25, -0.25, -0.25)");
  d = validBase();
  d.materials[0].ns = NAN;
  EXPECT_EQ(validationError(d), "x.json:3:4: error: material 'm': ns must be finite and >= 0, got nan");
  d = validBase();
  d.shapes[0].material = 3;
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 'a': material index 3 out of range (1 materials)");
  d = validBase();
  d.shapes[0].id.clear();
  d.shapes[0].mesh = nullptr;
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 0: has no mesh");
  d = validBase();
  d.shapes[0].mesh = std::make_shared<TriMesh>();
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 'a': mesh has no triangles");
  d = validBase();
  auto broken = std::make_shared<TriMesh>(makeRectangle());
  broken->indices[1].z = 4;
  d.shapes[0].mesh = broken;
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 'a': triangle 1 uses vertex 4 of 4");
  d = validBase();
  broken = std::make_shared<TriMesh>(makeRectangle());
  broken->normals[2] = Vec3(0, 0, 2);
  d.shapes[0].mesh = broken;
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 'a': normal 2 is not unit length");
  d = validBase();
  d.shapes[0].emission = Rgb(1.0f, -1.0f, 0.0f);
  EXPECT_EQ(validationError(d),
            "x.json:9:2: error: shape 'a': emission must be finite and >= 0, got (1, -1, 0)");
  d = validBase();
  d.shapes[0].toWorld = glm::scale(DMat4(1.0), DVec3(1, 0, 1));
  EXPECT_EQ(validationError(d), "x.json:9:2: error: shape 'a': transform is singular");
}

TEST(JsonValidate, RejectsBadCameraFilmRenderAndLights) {
  SceneDesc d = validBase();
  d.camera.loc = SourceLoc{"x.json", 1, 1};
  d.camera.fovDeg = 180.0;
  EXPECT_EQ(validationError(d),
            "x.json:1:1: error: camera: field of view must be in (0, 180) degrees, got 180");
  d = validBase();
  d.film.width = 0;
  EXPECT_EQ(validationError(d), "<scene>: error: film: size must be at least 1 x 1, got 0 x 512");
  d = validBase();
  d.render.spp = 0;
  EXPECT_EQ(validationError(d), "<scene>: error: render: spp must be at least 1, got 0");
  d = validBase();
  LightDesc spot;
  spot.type = LightType::Spot;
  spot.intensity = Rgb(1.0f);
  spot.cutoffDeg = 10.0;
  spot.falloffDeg = 20.0;
  d.lights.push_back(spot);
  EXPECT_EQ(validationError(d),
            "<scene>: error: light 0: spot angles need 0 <= falloff <= cutoff <= 180 and cutoff > 0, got "
            "falloff 20 "
            "and cutoff 10");
  d.lights[0].falloffDeg = 5.0;
  d.lights[0].direction = DVec3(0, 0, 2);
  EXPECT_EQ(validationError(d), "<scene>: error: light 0: direction must be a unit vector");
}

TEST(JsonValidate, WarnsWhenAMaterialReflectsMoreThanItReceives) {
  SceneDesc d = validBase();
  d.materials[0].kd = Rgb(0.5f, 0.2f, 0.2f);
  d.materials[0].ks = Rgb(0.1f, 0.5f, 0.1f);
  d.materials[0].kr = Rgb(0.0f, 0.5f, 0.0f);
  std::vector<Diagnostic> warnings;
  validateScene(d, warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0].loc.str(), "x.json:3:4");
  EXPECT_EQ(warnings[0].message,
            "material 'm': kd + ks + kr = 1.2 in the green channel exceeds 1 (reflects more light than it "
            "receives)");
  validateScene(d);  // a warning, not an error
}

}  // namespace
}  // namespace radray
