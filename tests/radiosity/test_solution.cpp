// The element model and the solution's lookups: aspect splitting, degenerate faces,
// leaf location, flat and Gouraud values (never across a crease), sides, edge
// distances, and the versioned, scene-checked, atomically written file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

SurfacePoint pointOn(const PreparedScene& s, uint32_t shape, uint32_t prim, float b1, float b2) {
  Hit h;
  h.shape = shape;
  h.prim = prim;
  h.b1 = b1;
  h.b2 = b2;
  h.t = 1.0f;
  return s.surfacePoint(h);
}

TEST(ElementMesh, ThinTrianglesAreSplitToABoundedAspect) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  TriMesh m;
  m.positions = {{0, 0, 0}, {20, 0, 0}, {0, 0.5f, 0}};  // aspect 20^2 / (2 * 5) = 40
  m.indices = {{0, 1, 2}};
  test::addShape(d, "sliver", m, DMat4(1.0), mat);
  auto scene = prepareScene(d);
  ElementMeshOptions o;
  o.maxAspect = 4.0f;
  ElementMesh mesh(*scene, o);
  ASSERT_GT(mesh.patches().size(), 4u);
  // Every patch is well shaped or, at the sliver's 1.4 degree corner (which no
  // triangulation can remove), no longer than twice the width 0.4998.
  double area = 0.0, goodArea = 0.0;
  for (int32_t p : mesh.patches()) {
    const ElementNode& n = mesh.node(p);
    float l2 = 0.0f;
    for (int k = 0; k < 3; ++k)
      l2 = std::max(l2, glm::dot(n.p[(k + 1) % 3] - n.p[k], n.p[(k + 1) % 3] - n.p[k]));
    const bool good = l2 / (2.0f * n.area) <= 4.0f;
    EXPECT_TRUE(good || std::sqrt(l2) <= 2.0f * 0.4998f + 1e-4f) << std::sqrt(l2);
    area += n.area;
    goodArea += good ? n.area : 0.0;
  }
  EXPECT_NEAR(area, 5.0, 1e-5);
  EXPECT_GT(goodArea / area, 0.8);
  RecordProperty("patches", static_cast<int>(mesh.patches().size()));
  RecordProperty("well_shaped_area_fraction", std::to_string(goodArea / area));
  // Every point maps to the patch that contains it (checked in world space).
  for (float b1 : {0.05f, 0.3f, 0.6f, 0.9f})
    for (float b2 : {0.02f, 0.05f}) {
      if (b1 + b2 >= 1.0f) continue;
      const SurfacePoint sp = pointOn(*scene, 0, 0, b1, b2);
      const int32_t leaf = mesh.locate(0, 0, mesh.baryOf(0, 0, sp.p));
      ASSERT_NE(leaf, kNoNode);
      const ElementNode& n = mesh.node(leaf);
      // Inside test: the three sub-areas add up to the element's area.
      const auto ar = [](Vec3 a, Vec3 b, Vec3 c) { return 0.5f * glm::length(glm::cross(b - a, c - a)); };
      const float sum = ar(sp.p, n.p[0], n.p[1]) + ar(sp.p, n.p[1], n.p[2]) + ar(sp.p, n.p[2], n.p[0]);
      EXPECT_NEAR(sum, n.area, 1e-4f * n.area + 1e-6f);
    }
}

TEST(ElementMesh, PatchLengthBoundsTheNeedlesPieces) {
  // A 10 m x 1 mm needle (aspect 1e4, area 5e-3 m^2): cut into pieces as long as it is
  // wide, it is hundreds of patches (measured 401); with a patch length of 0.5 m, about 10 / 0.5.
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  TriMesh m;
  m.positions = {{0, 0, 0}, {10, 0, 0}, {0, 0.001f, 0}};
  m.indices = {{0, 1, 2}};
  test::addShape(d, "rail", m, DMat4(1.0), mat);
  auto scene = prepareScene(d);
  ElementMeshOptions o;
  o.maxAspect = 4.0f;
  const ElementMesh fine(*scene, o);
  EXPECT_GT(fine.patches().size(), 300u);
  o.patchLength = 0.5;
  const ElementMesh mesh(*scene, o);
  EXPECT_LE(mesh.patches().size(), 40u);
  EXPECT_GE(mesh.patches().size(), 10u);  // still cut: 10 m is 20 patch lengths
  double area = 0.0;
  for (int32_t p : mesh.patches()) {
    const ElementNode& n = mesh.node(p);
    float l2 = 0.0f;
    for (int k = 0; k < 3; ++k)
      l2 = std::max(l2, glm::dot(n.p[(k + 1) % 3] - n.p[k], n.p[(k + 1) % 3] - n.p[k]));
    EXPECT_LE(std::sqrt(l2), 1.5f * 0.5f + 1e-4f);
    area += n.area;
  }
  EXPECT_NEAR(area, 5e-3, 1e-7);
  EXPECT_NEAR(ElementMesh::meshedArea(*scene), 5e-3, 1e-7);
  RecordProperty("patches_without_floor", static_cast<int>(fine.patches().size()));
  RecordProperty("patches", static_cast<int>(mesh.patches().size()));
  // Points along it still find the patch that holds them.
  for (float b1 : {0.01f, 0.3f, 0.55f, 0.9f}) {
    const SurfacePoint sp = pointOn(*scene, 0, 0, b1, 0.3f * (1.0f - b1));
    const int32_t leaf = mesh.locate(0, 0, mesh.baryOf(0, 0, sp.p));
    ASSERT_NE(leaf, kNoNode);
    const ElementNode& n = mesh.node(leaf);
    EXPECT_LE(std::abs(sp.p.x - n.centroid().x), 0.75f);
  }
}

TEST(ElementMesh, DegenerateFacesAreReportedAndSkipped) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  TriMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {2, 1e-12f, 0}};
  m.indices = {{0, 1, 2}, {0, 1, 3}};  // the second is a sliver of area 5e-13
  test::addShape(d, "floor", m, DMat4(1.0), mat);
  auto scene = prepareScene(d);
  ASSERT_EQ(scene->shapes[0].indices.size(), 2u);  // prepareScene keeps it (area > 0)
  ElementMesh mesh(*scene, {});
  ASSERT_EQ(mesh.diagnostics().size(), 1u);
  EXPECT_EQ(mesh.diagnostics()[0].message,
            "shape 'floor' triangle 1: degenerate (zero-area) face skipped by radiosity");
  EXPECT_EQ(mesh.topNode(0, 1), kNoNode);
  // The solver runs and reports it; no value is NaN.
  LightDesc lamp;
  lamp.position = DVec3(0.5, 0.3, 1.0);
  lamp.intensity = Rgb(1.0f);
  d.lights.push_back(lamp);
  scene = prepareScene(d);
  RunStats stats;
  struct Obs : Observer {
    int warnings = 0;
    void diagnostic(Severity s, const std::string&) override { warnings += s == Severity::Warning; }
  } obs;
  const auto sol = solveRadiosity(*scene, RadiosityOptions{}, &obs, stats);
  EXPECT_EQ(obs.warnings, 1);
  ASSERT_EQ(sol->diagnostics().size(), 1u);
  for (int32_t e : sol->leaves()) EXPECT_TRUE(isFinite(sol->values(e, 0).total));
  EXPECT_EQ(sol->radiosity(pointOn(*scene, 0, 1, 0.3f, 0.3f), true, Shading::Gouraud), Rgb(0.0f));
}

/// A 2 x 2 floor (normal +z, albedo 0.6) and a darker 2 x 1 wall (albedo 0.15) standing
/// on its edge y = 1 (normal -y), lit by a point lamp near the crease.
SceneDesc floorAndWall(bool twoSided = true) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.6f));
  d.materials[mat].twoSided = twoSided;
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), mat);
  const DMat4 wall = test::translateMatrix(0.0, 1.0, 0.5) *
                     glm::rotate(DMat4(1.0), kPiD / 2, DVec3(1, 0, 0)) * test::scaleMatrix(1.0, 0.5, 1.0);
  const int dark = test::addMaterial(d, "dark", Rgb(0.15f));
  d.materials[dark].twoSided = twoSided;
  test::addShape(d, "wall", makeRectangle(), wall, dark);
  LightDesc lamp;
  lamp.position = DVec3(0.2, 0.8, 0.3);
  lamp.intensity = Rgb(5.0f, 4.0f, 3.0f);
  d.lights.push_back(lamp);
  return d;
}

RadiosityOptions denseOptions() {
  RadiosityOptions o;
  o.method = RadiosityMethod::Dense;
  o.elementBudget = 128;
  o.threads = 2;
  return o;
}

TEST(Solution, FlatIsTheElementValueAndGouraudAveragesOnlyItsOwnSurface) {
  SceneDesc d = floorAndWall();
  auto scene = prepareScene(d);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
  const ElementMesh& mesh = sol->mesh();
  // Flat: the leaf's value at its centroid.
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = mesh.node(e);
    const Vec2 bc = (n.bary[0] + n.bary[1] + n.bary[2]) / 3.0f;
    const SurfacePoint sp = pointOn(*scene, n.shape, n.prim, bc.x, bc.y);
    EXPECT_EQ(sol->radiosity(sp, true, Shading::Flat), sol->values(e, 0).total);
  }
  // Gouraud at a floor vertex on the crease: the area-weighted mean of the floor leaves
  // that share it, never pulled toward the (brighter) wall.
  int checked = 0;
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = mesh.node(e);
    if (n.shape != 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(n.p[k].y - 1.0f) > 1e-6f || std::abs(n.p[k].x) > 0.9f) continue;
      Rgb sum(0.0f), wallSum(0.0f);
      float area = 0.0f, wallArea = 0.0f;
      for (int32_t o : sol->leaves()) {
        const ElementNode& m = mesh.node(o);
        for (int j = 0; j < 3; ++j)
          if (m.p[j] == n.p[k]) {
            if (m.shape == 0)
              sum += m.area * sol->values(o, 0).total, area += m.area;
            else
              wallSum += m.area * sol->values(o, 0).total, wallArea += m.area;
          }
      }
      const Vec2 bv = n.bary[k];
      const SurfacePoint sp = pointOn(*scene, n.shape, n.prim, bv.x, bv.y);
      const Rgb g = sol->radiosity(sp, true, Shading::Gouraud);
      const Rgb expect = sum / area;
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(g[c], expect[c], 1e-4f * expect[c] + 1e-7f);
      ASSERT_GT(wallArea, 0.0f);
      EXPECT_GT(std::abs(maxComponent(wallSum / wallArea) / maxComponent(expect) - 1.0f), 0.2f)
          << "the test needs a wall that differs from the floor along the crease";
      ++checked;
    }
  }
  EXPECT_GT(checked, 2);
  // Gouraud is continuous across an element edge inside a surface; flat is not.
  const SurfacePoint a = pointOn(*scene, 0, 0, 0.5f - 1e-4f, 0.25f),
                     b = pointOn(*scene, 0, 0, 0.5f + 1e-4f, 0.25f);
  const Rgb ga = sol->radiosity(a, true, Shading::Gouraud), gb = sol->radiosity(b, true, Shading::Gouraud);
  EXPECT_LT(maxComponent(glm::abs(ga - gb)), 2e-3f * maxComponent(ga));
  EXPECT_EQ(sol->vertexCount() > 0, true);
}

TEST(Solution, SidesAreKeptApart) {
  // Two-sided floor lit from above only: the back (underside) stays dark.
  {
    SceneDesc d = floorAndWall(true);
    auto scene = prepareScene(d);
    RunStats stats;
    const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
    const SurfacePoint sp = pointOn(*scene, 0, 0, 0.4f, 0.3f);
    EXPECT_GT(maxComponent(sol->radiosity(sp, true, Shading::Flat)), 0.0f);
    EXPECT_EQ(sol->radiosity(sp, false, Shading::Flat), Rgb(0.0f));
  }
  // One-sided material lit from behind: nothing reflects.
  {
    SceneDesc d = floorAndWall(false);
    d.lights[0].position = DVec3(0.2, 0.3, -0.5);  // below the floor
    auto scene = prepareScene(d);
    RunStats stats;
    const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
    const SurfacePoint sp = pointOn(*scene, 0, 0, 0.4f, 0.3f);
    EXPECT_EQ(sol->radiosity(sp, false, Shading::Flat), Rgb(0.0f));
    EXPECT_EQ(sol->radiosity(sp, true, Shading::Flat), Rgb(0.0f));
  }
}

TEST(Solution, DirectIndirectAndEmittedSplit) {
  // A lamp over a floor facing a wall: direct = rho E_lamp exactly (shadow-free
  // closed form at the element's samples), indirect > 0 only through the wall.
  SceneDesc d = floorAndWall();
  auto scene = prepareScene(d);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
  const SurfacePoint sp = pointOn(*scene, 0, 1, 0.3f, 0.3f);
  const Rgb total = sol->radiosity(sp, true, Shading::Flat), dir = sol->direct(sp, true, Shading::Flat);
  const Rgb em = sol->emitted(sp, true, Shading::Flat);
  EXPECT_EQ(em, Rgb(0.0f));
  const Rgb indirect = total - dir - em;
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(indirect[c], 0.0f);
    EXPECT_LT(indirect[c], dir[c]);
  }
  // The direct part at a floor element: rho * I cos / d^2 averaged over the element.
  const Vec3 lp(d.lights[0].position);
  const Vec3 l = lp - sp.p;
  const float dist2 = glm::dot(l, l), cosT = l.z / std::sqrt(dist2);
  const float expectR = 0.6f * 5.0f * cosT / dist2;
  EXPECT_NEAR(dir.x / expectR, 1.0f, 0.25f) << "element average vs. point value";
}

TEST(Solution, EdgeDistances) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), mat);  // [-1,1]^2, diagonal (-1,-1)-(1,1)
  auto scene = prepareScene(d);
  ElementMesh mesh(*scene, {});  // no subdivision: elements are the two triangles
  RadiositySolution sol(*scene, std::move(mesh));
  sol.finalize();
  EXPECT_EQ(sol.elementCount(), 2u);
  EXPECT_EQ(sol.vertexCount(), 4u);
  // (0.2, 0.1) is 0.1/sqrt(2) from the diagonal, 0.8 from the edge x = 1.
  SurfacePoint sp;
  for (uint32_t prim = 0; prim < 2; ++prim) {
    const Vec2 b = sol.mesh().baryOf(0, prim, Vec3(0.2f, 0.1f, 0.0f));
    if (b.x >= 0 && b.y >= 0 && b.x + b.y <= 1) sp = pointOn(*scene, 0, prim, b.x, b.y);
  }
  ASSERT_NE(sp.shape, kInvalidId);
  EXPECT_NEAR(sol.edgeDistance(sp, EdgeKind::Elements), 0.1f / std::sqrt(2.0f), 1e-5f);
  EXPECT_NEAR(sol.edgeDistance(sp, EdgeKind::Polygons), 0.8f, 1e-5f);
  // Subdivided: the nearest element edge is the one of the leaf.
  ElementMeshOptions o;
  o.maxElementArea = 0.5;  // each triangle (area 2) -> 4 elements of 0.5
  RadiositySolution fine(*scene, ElementMesh(*scene, o));
  fine.finalize();
  EXPECT_EQ(fine.elementCount(), 8u);
  EXPECT_EQ(fine.vertexCount(), 9u);
  EXPECT_LE(fine.edgeDistance(sp, EdgeKind::Elements), 0.1f / std::sqrt(2.0f) + 1e-6f);
  EXPECT_NEAR(fine.edgeDistance(sp, EdgeKind::Polygons), 0.8f, 1e-5f);
}

class SolutionFile : public ::testing::Test {
 protected:
  void SetUp() override {
    mDir = std::filesystem::path(RADRAY_BINARY_DIR) / "tests" / "radiosity-files";
    std::filesystem::remove_all(mDir);
    std::filesystem::create_directories(mDir);
  }
  std::filesystem::path mDir;
};

TEST_F(SolutionFile, RoundTripsAndChecksTheScene) {
  SceneDesc d = floorAndWall();
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o = denseOptions();
  o.method = RadiosityMethod::Hierarchical;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const std::string path = (mDir / "floor.rrsol").string();
  sol->save(path);
  // Only the file itself is left: the temporary was renamed.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(mDir)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "floor.rrsol");
  }
  EXPECT_EQ(files, 1);
  const auto back = RadiositySolution::load(path, *scene);
  EXPECT_EQ(back->elementCount(), sol->elementCount());
  EXPECT_EQ(back->vertexCount(), sol->vertexCount());
  EXPECT_EQ(back->linkCount(), sol->linkCount());
  EXPECT_EQ(back->iterations(), sol->iterations());
  for (float b1 : {0.1f, 0.37f, 0.7f})
    for (float b2 : {0.05f, 0.2f})
      for (uint32_t shape : {0u, 1u}) {
        const SurfacePoint sp = pointOn(*scene, shape, 0, b1, b2);
        for (Shading m : {Shading::Flat, Shading::Gouraud}) {
          EXPECT_EQ(back->radiosity(sp, true, m), sol->radiosity(sp, true, m));
          EXPECT_EQ(back->direct(sp, true, m), sol->direct(sp, true, m));
        }
        EXPECT_EQ(back->edgeDistance(sp, EdgeKind::Elements), sol->edgeDistance(sp, EdgeKind::Elements));
      }
  // Another scene (one albedo changed): a clear error.
  SceneDesc other = floorAndWall();
  other.materials[0].kd = Rgb(0.61f);
  auto otherScene = prepareScene(other);
  try {
    RadiositySolution::load(path, *otherScene);
    FAIL() << "loaded against another scene";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "solution file '" + path + "' was made for another scene");
  }
  // A moved lamp changes the solution too.
  SceneDesc moved = floorAndWall();
  moved.lights[0].position.x += 0.01;
  EXPECT_THROW(RadiositySolution::load(path, *prepareScene(moved)), Error);
}

TEST_F(SolutionFile, AnOlderFileIsRefusedWhereTheSunMovedToTheRayPass) {
  // Version 3 keeps the environment map's sun in "direct" (the hybrid lights with it per
  // pixel); a version-2 file of a scene with a sun held it as indirect light and would
  // count it twice, so it is refused; without a sun it still loads.
  const auto img = test::skyWithSun();
  for (const bool sun : {false, true}) {
    SceneDesc d = floorAndWall();
    if (sun) {
      d.environment.type = EnvironmentType::Map;
      d.environment.image = img;
    }
    auto scene = prepareScene(d);
    ASSERT_EQ(scene->environment.hasSun(), sun);
    RunStats stats;
    const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
    const std::string path = (mDir / (sun ? "sun.rrsol" : "nosun.rrsol")).string();
    sol->save(path);
    {
      std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(8);  // after the magic: the version
      const uint32_t v2 = 2;
      f.write(reinterpret_cast<const char*>(&v2), sizeof v2);
    }
    if (!sun) {
      EXPECT_EQ(RadiositySolution::load(path, *scene)->elementCount(), sol->elementCount());
      continue;
    }
    try {
      RadiositySolution::load(path, *scene);
      FAIL() << "loaded a version-2 file of a scene with a sun";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()),
                "solution file '" + path +
                    "' has version 2, which kept the environment's sun in the indirect light; "
                    "the hybrid now lights with it per pixel: solve again");
    }
  }
}

TEST_F(SolutionFile, TruncatedAndForeignFilesAreErrors) {
  SceneDesc d = floorAndWall();
  auto scene = prepareScene(d);
  RunStats stats;
  const auto sol = solveRadiosity(*scene, denseOptions(), nullptr, stats);
  const std::string path = (mDir / "s.rrsol").string();
  sol->save(path);
  const auto size = std::filesystem::file_size(path);
  std::filesystem::resize_file(path, size / 2);
  try {
    RadiositySolution::load(path, *scene);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "solution file '" + path + "' is truncated or corrupt");
  }
  const std::string text = (mDir / "t.txt").string();
  std::ofstream(text) << "hello";
  try {
    RadiositySolution::load(text, *scene);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "'" + text + "' is not a radray radiosity solution file");
  }
  EXPECT_THROW(sol->save((mDir / "no-such-dir" / "x.rrsol").string()), Error);
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

TEST(Solution, GouraudHasNoCrackAtTVertices) {
  // A hierarchical solution refines near the lamp: neighbouring leaves differ in level,
  // and the finer leaves' corners on a coarse edge take that edge's interpolation.
  // A 10 x 10 floor with a low lamp over one corner: fine there, coarse far away.
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.6f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(5, 5, 1), mat);
  LightDesc lamp;
  lamp.position = DVec3(-3.0, -3.5, 0.7);
  lamp.intensity = Rgb(5.0f);
  d.lights.push_back(lamp);
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o;
  o.method = RadiosityMethod::Hierarchical;
  o.elementBudget = 1024;
  o.bfEpsilon = 0.05;
  o.threads = 2;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const ElementMesh& mesh = sol->mesh();
  int minLevel = 99, maxLevel = 0;
  for (int32_t e : sol->leaves())
    minLevel = std::min<int>(minLevel, mesh.node(e).level),
    maxLevel = std::max<int>(maxLevel, mesh.node(e).level);
  EXPECT_GE(maxLevel, minLevel + 2) << "levels " << minLevel << ".." << maxLevel;
  auto near = [&](const ElementNode& n, const Vec3& at) {
    SurfacePoint sp;
    sp.p = at + 1e-4f * (n.centroid() - at);
    sp.shape = n.shape;
    sp.prim = n.prim;
    return sol->radiosity(sp, true, Shading::Gouraud);
  };
  int tVertices = 0;
  double worst = 0.0;
  for (int32_t e : sol->leaves()) {
    const ElementNode& coarse = mesh.node(e);
    for (int k = 0; k < 3; ++k) {
      const Vec3 m = 0.5f * (coarse.p[k] + coarse.p[(k + 1) % 3]);
      for (int32_t f : sol->leaves()) {
        const ElementNode& fine = mesh.node(f);
        if (f == e || fine.shape != coarse.shape) continue;
        if (fine.p[0] != m && fine.p[1] != m && fine.p[2] != m) continue;
        const Rgb a = near(coarse, m), b = near(fine, m);
        worst = std::max(worst, double(maxComponent(glm::abs(a - b)) / std::max(1e-6f, maxComponent(a))));
        ++tVertices;
      }
    }
  }
  EXPECT_GT(tVertices, 4) << "the scene must have level changes";
  EXPECT_LT(worst, 2e-3);
  RecordProperty("t_vertices", tVertices);
}

/// scenes/window-room solved with the defaults (2 threads).
struct SolvedRoom {
  std::unique_ptr<PreparedScene> scene;
  std::unique_ptr<RadiositySolution> solution;
};
SolvedRoom solveWindowRoom() {
  SolvedRoom r;
  r.scene = prepareScene(loadScene(std::string(RADRAY_SOURCE_DIR) + "/scenes/window-room/scene.json"));
  RunStats stats;
  RadiosityOptions o;
  o.threads = 2;
  r.solution = solveRadiosity(*r.scene, o, nullptr, stats);
  return r;
}

TEST(Solution, SliversDoNotDarkenTheirNeighboursVertices) {
  // The window room's floor meets the back wall on a contact line that the sun's
  // shadow-edge constraints cross: the CDT leaves slivers there (aspect over 10^4)
  // whose solved B is low. Their edges' T-vertex interpolation used to overwrite the
  // corners of the elements along them, a dark mark by the wall. Along that wall
  // (z < -4.5, away from the sofa) the floor's interreflected light is smooth, so every
  // corner of a proper element stays near the element's own value.
  const SolvedRoom room = solveWindowRoom();
  const PreparedScene* scene = room.scene.get();
  const RadiositySolution* sol = room.solution.get();
  const ElementMesh& mesh = sol->mesh();
  double worst = 1.0;
  int corners = 0, slivers = 0;
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = mesh.node(e);
    if (scene->shapes[n.shape].id != "floor") continue;
    const Vec3 c = n.centroid();
    if (c.z > -4.5f || c.x > 1.0f) continue;
    float longest = 0.0f;
    for (int k = 0; k < 3; ++k) longest = std::max(longest, glm::length(n.p[(k + 1) % 3] - n.p[k]));
    if (n.area < 1e-4f * longest * longest) {
      ++slivers;
      continue;
    }
    const SideValues& v = sol->values(e, 0);
    const float own = maxComponent(v.total - v.direct);
    if (!(own > 0.0f)) continue;
    for (int k = 0; k < 3; ++k) {
      SurfacePoint sp;
      sp.p = n.p[k] + 1e-3f * (c - n.p[k]);
      sp.shape = n.shape;
      sp.prim = n.prim;
      const float g =
          maxComponent(sol->radiosity(sp, true, Shading::Gouraud) - sol->direct(sp, true, Shading::Gouraud));
      worst = std::min(worst, double(g / own));
      ++corners;
    }
  }
  std::printf(
      "[measured] window room floor by the back wall: %d corners, %d slivers, lowest corner / element %.3f\n",
      corners, slivers, worst);
  EXPECT_GT(corners, 30);
  EXPECT_GT(slivers, 0) << "the scene no longer makes slivers there: the test no longer covers them";
  EXPECT_GT(worst, 0.8);  // measured 0.882; 0.001 before the fix
}

TEST(Solution, LocateCacheGivesTheDescentsLeaf) {
  // locate() keeps each thread's last leaf and returns it while a point is strictly
  // inside; it must give the leaf the descent gives, for coherent walks (as camera rays
  // are) and jumps between triangles alike, on a mesh with CDT patches and refinement.
  const SolvedRoom room = solveWindowRoom();
  const PreparedScene* scene = room.scene.get();
  const RadiositySolution* sol = room.solution.get();
  const ElementMesh& mesh = sol->mesh();
  Pcg32 rng(3, 5);
  int checked = 0, mismatches = 0;
  for (uint32_t shape = 0; shape < scene->shapes.size(); ++shape) {
    for (uint32_t prim = 0; prim < scene->shapes[shape].indices.size(); ++prim) {
      if (mesh.topNode(shape, prim) == kNoNode) continue;
      Vec2 b(1.0f / 3.0f);
      for (int i = 0; i < 4000; ++i) {
        // Small steps, and now and then a jump anywhere in the triangle.
        if (i % 97 == 0) {
          const Vec2 u = rng.next2D();
          const float su = std::sqrt(u.x);
          b = Vec2(u.y * su, su * (1.0f - u.y));
        } else {
          b += 0.004f * (rng.next2D() - Vec2(0.5f));
          b = glm::clamp(b, Vec2(0.0f), Vec2(1.0f));
          if (b.x + b.y > 1.0f) b *= 1.0f / (b.x + b.y);
        }
        mismatches += mesh.locate(shape, prim, b) != mesh.locateFromTop(shape, prim, b);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 40000);
  EXPECT_EQ(mismatches, 0);
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

// The bytes a run across MPI ranks broadcasts (docs/mpi.md) are the solution file's, and
// read back to the same values, with the file's errors under the given name.
TEST_F(SolutionFile, BytesAreTheFileFormat) {
  SceneDesc d = floorAndWall();
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o = denseOptions();
  o.method = RadiosityMethod::Hierarchical;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const std::string path = (mDir / "floor.rrsol").string();
  sol->save(path);
  std::ifstream in(path, std::ios::binary);
  const std::string file((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string bytes = sol->toBytes();
  EXPECT_GT(bytes.size(), 1000u);
  EXPECT_EQ(bytes, file);
  const auto back = RadiositySolution::fromBytes(bytes, "the broadcast", *scene);
  EXPECT_EQ(back->toBytes(), bytes);
  for (float b1 : {0.1f, 0.7f}) {
    const SurfacePoint sp = pointOn(*scene, 1, 0, b1, 0.2f);
    EXPECT_EQ(back->radiosity(sp, true, Shading::Gouraud), sol->radiosity(sp, true, Shading::Gouraud));
  }
  try {
    RadiositySolution::fromBytes(bytes.substr(0, bytes.size() / 2), "the broadcast", *scene);
    FAIL() << "read a truncated solution";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "solution file 'the broadcast' is truncated or corrupt");
  }
}

}  // namespace
}  // namespace radray
