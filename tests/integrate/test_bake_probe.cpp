// Bake (lit mesh with vertex colours, read back through assimp) and probes (irradiance
// at points, direct and interreflected) against closed forms.
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "integrate/bake.h"
#include "integrate/pipeline_internal.h"
#include "integrate/probe.h"
#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace fs = std::filesystem;

namespace radray {
namespace {

std::string data(const std::string& f) {
  return std::string(RADRAY_SOURCE_DIR) + "/tests/data/radiosity/" + f;
}

fs::path fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("radray_bake_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

RenderOptions smallSolve(int elements = 200) {
  RenderOptions o;
  o.elements = elements;
  o.threads = 2;
  o.seed = 1;
  return o;
}

struct Vertex {
  Vec3 p;
  Rgb c;
};

std::vector<Vertex> readVertices(const std::string& path, size_t& faces) {
  Assimp::Importer importer;
  const aiScene* s = importer.ReadFile(path, 0);
  EXPECT_NE(s, nullptr) << importer.GetErrorString();
  std::vector<Vertex> out;
  faces = 0;
  if (!s) return out;
  for (unsigned m = 0; m < s->mNumMeshes; ++m) {
    const aiMesh* mesh = s->mMeshes[m];
    EXPECT_TRUE(mesh->HasVertexColors(0)) << path << " mesh " << m;
    faces += mesh->mNumFaces;
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      const aiColor4D c = mesh->HasVertexColors(0) ? mesh->mColors[0][i] : aiColor4D(-1, -1, -1, -1);
      out.push_back({Vec3(v.x, v.y, v.z), Rgb(c.r, c.g, c.b)});
    }
  }
  return out;
}

/// Gouraud value of `leaf`'s corner k, read just inside the corner (the leaf's own side).
Rgb cornerFromSolution(const RadiositySolution& sol, int32_t leaf, int k, bool front) {
  const ElementNode& n = sol.mesh().node(leaf);
  SurfacePoint sp;
  sp.p = n.p[k] + 1e-4f * (n.centroid() - n.p[k]);
  sp.ng = sp.ns = n.n;
  sp.shape = n.shape;
  sp.prim = n.prim;
  return sol.radiosity(sp, front, Shading::Gouraud);
}

/// The floor leaf with the largest radiosity (the lit spot under the lamp).
int32_t brightestLeaf(const SolvedScene& s, const std::string& shapeId) {
  int32_t best = kNoNode;
  float bestB = -1.0f;
  for (int32_t l : s.solution->leaves()) {
    const ElementNode& n = s.solution->mesh().node(l);
    if (s.scene->shapes[n.shape].id != shapeId) continue;
    const float b = maxComponent(s.solution->values(l, 0).total);
    if (b > bestB) bestB = b, best = l;
  }
  return best;
}

/// Checks that every corner of `leaf` has a vertex at its position whose colour is
/// within `tol` of the solution's Gouraud value there (after `toColour`).
void expectCornerColours(const std::vector<Vertex>& verts, const RadiositySolution& sol, int32_t leaf,
                         double tol, const std::function<Rgb(Rgb)>& toColour) {
  const ElementNode& n = sol.mesh().node(leaf);
  for (int k = 0; k < 3; ++k) {
    const Rgb expected = toColour(cornerFromSolution(sol, leaf, k, true));
    double bestErr = 1e30;
    for (const Vertex& v : verts) {
      if (glm::length(v.p - n.p[k]) > 1e-4f) continue;
      double err = 0.0;
      for (int c = 0; c < 3; ++c) err = std::max(err, std::abs(double(v.c[c]) - expected[c]));
      bestErr = std::min(bestErr, err);
    }
    EXPECT_LE(bestErr, tol) << "corner " << k << " of leaf " << leaf << " expected " << expected[0] << " "
                            << expected[1] << " " << expected[2];
  }
}

TEST(Bake, PlyRoundTripThroughAssimp) {
  const fs::path d = fresh("ply");
  RunStats stats;
  const SolvedScene s = loadPrepareAndSolve(data("box_on_floor.json"), smallSolve(), nullptr, stats);
  BakeOptions bo;
  const fs::path out = d / "lit.ply";
  const BakeCounts c = writeBakedMesh(*s.scene, *s.solution, out.string(), bo);
  EXPECT_EQ(c.triangles, s.solution->elementCount());
  EXPECT_EQ(c.meshes, 2u);
  EXPECT_EQ(c.clampedVertices, 0u);
  size_t faces = 0;
  const std::vector<Vertex> verts = readVertices(out.string(), faces);
  EXPECT_EQ(verts.size(), c.vertices);
  EXPECT_EQ(faces, c.triangles);
  // Nothing but the file itself in the directory (the temporary was renamed).
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
  // The lit spot of the floor: colours = B / pi in 8 bits (the importer returns n / 255).
  const int32_t leaf = brightestLeaf(s, "floor");
  ASSERT_NE(leaf, kNoNode);
  EXPECT_GT(maxComponent(s.solution->values(leaf, 0).total) * kInvPi, 0.2f);  // a value 8 bits resolve well
  expectCornerColours(verts, *s.solution, leaf, 0.5 / 255 + 1e-3, [](Rgb b) { return b * kInvPi; });
}

TEST(Bake, GlbKeepsFloatColoursAndExposure) {
  const fs::path d = fresh("glb");
  RunStats stats;
  const SolvedScene s = loadPrepareAndSolve(data("box_on_floor.json"), smallSolve(), nullptr, stats);
  BakeOptions bo;
  bo.exposure = 3.0;  // x 8: some colours above 1, kept as floats in glTF
  const fs::path out = d / "lit.glb";
  const BakeCounts c = writeBakedMesh(*s.scene, *s.solution, out.string(), bo);
  size_t faces = 0;
  const std::vector<Vertex> verts = readVertices(out.string(), faces);
  EXPECT_EQ(verts.size(), c.vertices);
  EXPECT_EQ(faces, c.triangles);
  float maxColour = 0.0f;
  for (const Vertex& v : verts) maxColour = std::max(maxColour, maxComponent(v.c));
  EXPECT_GT(maxColour, 1.0f);
  const int32_t leaf = brightestLeaf(s, "floor");
  expectCornerColours(verts, *s.solution, leaf, 2e-3 * 8, [](Rgb b) { return b * (8.0f * kInvPi); });
  const int32_t boxLeaf = brightestLeaf(s, "box");
  expectCornerColours(verts, *s.solution, boxLeaf, 2e-3 * 8, [](Rgb b) { return b * (8.0f * kInvPi); });
}

TEST(Bake, FurnaceColoursAreRadianceOverOneMinusAlbedo) {
  const fs::path d = fresh("furnace");
  SceneDesc desc;
  const float rho = 0.5f;
  const Rgb L(0.1f, 0.2f, 0.3f);
  const int mat = test::addMaterial(desc, "walls", Rgb(rho));
  ShapeDesc& box = test::addShape(desc, "box", makeBox(), test::scaleMatrix(1, 1, 1), mat);
  box.flipNormals = true;
  box.emission = L;
  auto scene = prepareScene(desc);
  RadiosityOptions ro;
  ro.elementBudget = 96;
  ro.tolerance = 1e-5;
  ro.threads = 2;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, ro, nullptr, stats);
  const BakeCounts c = writeBakedMesh(*scene, *sol, (d / "f.ply").string(), BakeOptions{});
  size_t faces = 0;
  const std::vector<Vertex> verts = readVertices((d / "f.ply").string(), faces);
  ASSERT_EQ(verts.size(), c.vertices);
  const Rgb expected = L / (1.0f - rho);  // B / pi = L / (1 - rho)
  for (const Vertex& v : verts)
    for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(v.c[ch], expected[ch], 0.5 / 255 + 1e-4);
}

TEST(Bake, RefusesUnknownFormatsAndEncodings) {
  const fs::path d = fresh("refuse");
  RunStats stats;
  const SolvedScene s = loadPrepareAndSolve(data("box_on_floor.json"), smallSolve(64), nullptr, stats);
  try {
    writeBakedMesh(*s.scene, *s.solution, (d / "x.obj").string(), BakeOptions{});
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot write '" + (d / "x.obj").string() +
                                         "': unsupported mesh format; valid formats: .ply, .glb");
  }
  BakeOptions bad;
  bad.colors = "hdr";
  EXPECT_THROW(writeBakedMesh(*s.scene, *s.solution, (d / "x.ply").string(), bad), Error);
  EXPECT_TRUE(fs::is_empty(d));
}

// ---------------------------------------------------------------------------------
// Probes.

constexpr double kPiD = 3.14159265358979323846;

/// KNOWN-ANSWERS.md: a differential area at a corner below a parallel a x b rectangle
/// at height c.
double cornerFormFactor(double a, double b, double c) {
  const double A = a / c, B = b / c;
  const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPiD);
}

TEST(Probe, PointUnderASquareLampMatchesTheCornerFormula) {
  RunStats stats;
  const SolvedScene s = loadPrepareAndSolve(data("square_lamp.json"), smallSolve(64), nullptr, stats);
  const double L = 5.0;
  // The corner (0, 0, 0) and the centre (1, 0.5, 0): four 1 x 0.5 corner rectangles.
  std::vector<ProbePoint> pts = {{Vec3(0, 0, 0), Vec3(0, 0, 1)},
                                 {Vec3(1, 0.5f, 0), Vec3(0, 0, 1)},
                                 {Vec3(0.5f, 0.25f, 0.5f), Vec3(0, 0, 1)}};
  const double expected[3] = {kPiD * L * cornerFormFactor(2, 1, 1),
                              kPiD * L * 4 * cornerFormFactor(1, 0.5, 1),
                              kPiD * L *
                                  (cornerFormFactor(0.5, 0.25, 0.5) + cornerFormFactor(1.5, 0.25, 0.5) +
                                   cornerFormFactor(0.5, 0.75, 0.5) + cornerFormFactor(1.5, 0.75, 0.5))};
  ProbeSettings ps;
  RayCounters rc;
  const std::vector<ProbeValue> v =
      probeIrradiance(*s.scene, s.solution.get(), pts, ps, rc, RenderContext{ThreadArena(2)});
  for (size_t i = 0; i < pts.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(v[i].direct[c] / expected[i], 1.0, 5e-3) << "point " << i;
      EXPECT_EQ(v[i].indirect[c], 0.0f) << "point " << i;
    }
    RecordProperty("relative_error_" + std::to_string(i), std::to_string(v[i].direct[0] / expected[i] - 1.0));
  }
  // Facing away from the lamp: nothing.
  const std::vector<ProbeValue> away =
      probeIrradiance(*s.scene, s.solution.get(), {{Vec3(1, 0.5f, 0), Vec3(0, 0, -1)}}, ps, rc,
                      RenderContext{ThreadArena(2)});
  EXPECT_EQ(maxComponent(away[0].direct), 0.0f);
}

class ProbeFurnace : public ::testing::TestWithParam<float> {};

TEST_P(ProbeFurnace, DirectIsPiLAndInterreflectedIsPiLRhoOverOneMinusRho) {
  const float rho = GetParam();
  const Rgb L(1.0f, 2.0f, 0.5f);
  SceneDesc desc;
  const int mat = test::addMaterial(desc, "walls", Rgb(rho));
  ShapeDesc& box = test::addShape(desc, "box", makeBox(), test::scaleMatrix(1, 1, 1), mat);
  box.flipNormals = true;
  box.emission = L;
  auto scene = prepareScene(desc);
  RadiosityOptions ro;
  ro.elementBudget = 96;
  ro.tolerance = 1e-6;
  ro.threads = 2;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, ro, nullptr, stats);
  // Centre, an off-centre tilted normal, and points on the floor and in a corner.
  const std::vector<ProbePoint> pts = {{Vec3(0, 0, 0), Vec3(0, 0, 1)},
                                       {Vec3(0.3f, -0.2f, 0.5f), glm::normalize(Vec3(1, 2, -1))},
                                       {Vec3(0.2f, 0.1f, -1.0f), Vec3(0, 0, 1)},
                                       {Vec3(0.99f, 0.99f, -0.99f), glm::normalize(Vec3(-1, -1, 1))}};
  ProbeSettings ps;
  RayCounters rc;
  const std::vector<ProbeValue> v =
      probeIrradiance(*scene, sol.get(), pts, ps, rc, RenderContext{ThreadArena(2)});
  double worstDirect = 0.0, worstIndirect = 0.0;
  for (size_t i = 0; i < pts.size(); ++i)
    for (int c = 0; c < 3; ++c) {
      worstDirect = std::max(worstDirect, std::abs(v[i].direct[c] / (kPi * L[c]) - 1.0));
      worstIndirect =
          std::max(worstIndirect, std::abs(v[i].indirect[c] / (kPi * L[c] * rho / (1 - rho)) - 1.0));
      EXPECT_NEAR(v[i].direct[c] / (kPi * L[c]), 1.0, 5e-3) << "point " << i << " rho " << rho;
      EXPECT_NEAR(v[i].indirect[c] / (kPi * L[c] * rho / (1 - rho)), 1.0, 2e-3)
          << "point " << i << " rho " << rho;
    }
  RecordProperty("worst_direct_rel", std::to_string(worstDirect));
  RecordProperty("worst_indirect_rel", std::to_string(worstIndirect));
}

INSTANTIATE_TEST_SUITE_P(Albedos, ProbeFurnace, ::testing::Values(0.5f, 0.9f));

TEST(Probe, AmbientLightIsInterreflectedForEscapingRays) {
  SceneDesc desc;
  const int mat = test::addMaterial(desc, "grey", Rgb(0.5f));
  test::addShape(desc, "floor", makeRectangle(), test::scaleMatrix(1, 1, 1), mat);
  desc.render.ambient = Rgb(0.25f);
  auto scene = prepareScene(desc);
  RadiosityOptions ro;
  ro.elementBudget = 16;
  ro.threads = 2;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, ro, nullptr, stats);
  ProbeSettings ps;
  RayCounters rc;
  // Above the floor, looking up: the whole sky, E = pi L_a; no lamps: no direct light.
  const auto v = probeIrradiance(*scene, sol.get(), {{Vec3(0, 0, 0.0f), Vec3(0, 0, 1)}}, ps, rc,
                                 RenderContext{ThreadArena(2)});
  EXPECT_NEAR(v[0].indirect[0], kPi * 0.25f, 1e-5);
  EXPECT_EQ(maxComponent(v[0].direct), 0.0f);
}

void writeFile(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

std::string readError(const fs::path& p) {
  try {
    readProbePoints(p.string());
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(Probe, PointsFileErrorsNameFileAndLine) {
  const fs::path d = fresh("points");
  const std::string f = (d / "p.csv").string();
  writeFile(f, "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n\n1,2,3,0,0,-3\n");
  const auto pts = readProbePoints(f);
  ASSERT_EQ(pts.size(), 2u);
  EXPECT_EQ(pts[1].n, Vec3(0, 0, -1));
  EXPECT_EQ(pts[1].p, Vec3(1, 2, 3));
  writeFile(f, "x,y,z,nx,ny\n0,0,0,0,0,1\n");
  EXPECT_EQ(readError(f), f + ":1: the header must be exactly 'x,y,z,nx,ny,nz', got 'x,y,z,nx,ny'");
  writeFile(f, "x,y,z,nx,ny,nz\n0,0,0,0,0,1\n0,0,0,0,1\n");
  EXPECT_EQ(readError(f), f + ":3: expected 6 comma-separated numbers (x,y,z,nx,ny,nz), got 5 fields");
  writeFile(f, "x,y,z,nx,ny,nz\r\n0,0,0,0,abc,1\r\n");
  EXPECT_EQ(readError(f), f + ":2: column ny: 'abc' is not a number");
  writeFile(f, "x,y,z,nx,ny,nz\n0,0,,0,0,1\n");
  EXPECT_EQ(readError(f), f + ":2: column z: '' is not a number");
  writeFile(f, "x,y,z,nx,ny,nz\n0,0,0,0,0,0\n");
  EXPECT_EQ(readError(f), f + ":2: the normal (0, 0, 0) has zero length");
  writeFile(f, "x,y,z,nx,ny,nz\n0,0,nan,0,0,1\n");
  EXPECT_EQ(readError(f), f + ":2: column z: 'nan' is not finite");
  writeFile(f, "x,y,z,nx,ny,nz\n");
  EXPECT_EQ(readError(f), f + ":1: no points after the header");
  writeFile(f, "");
  EXPECT_EQ(readError(f), f + ":1: the header must be exactly 'x,y,z,nx,ny,nz', got an empty file");
  EXPECT_EQ(readError(d / "missing.csv"), "cannot read points file '" + (d / "missing.csv").string() + "'");
}

}  // namespace
}  // namespace radray
