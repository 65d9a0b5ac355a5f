// Vertex sharing as the file has it (issue 16 item 5): a box written with four separate
// vertices per face stays faceted, one with eight shared vertices is smoothed, through
// the Mitsuba loader (whose obj plugin keys a vertex by its v/vt/vn triple) and through
// the JSON format's mesh files (loadMeshFile); readObj's triangulation, its warnings and
// the exact message and location of each malformed OBJ.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>

#include "core/scene_desc.h"
#include "tests/core/shape_lookup.h"
#include "tests/temp_dir.h"

namespace radray {
namespace {

namespace fs = std::filesystem;

const std::string kTopology = std::string(RADRAY_SOURCE_DIR) + "/tests/data/meshes/topology/";
const std::string kTopologyXml = std::string(RADRAY_SOURCE_DIR) + "/tests/data/mitsuba/topology.xml";
const SourceLoc kLoc{"scene.json", 7, 12};

using test::shapeById;

DVec3 faceNormal(const TriMesh& m, size_t t) {
  const UVec3 tri = m.indices[t];
  const DVec3 p0(m.positions[tri.x]), p1(m.positions[tri.y]), p2(m.positions[tri.z]);
  return glm::normalize(glm::cross(p1 - p0, p2 - p0));
}

/// The shading normal at barycentrics (b0, b1, b2) of triangle t: the normalised
/// interpolation of its vertex normals (what Phong shading and the ray pass use).
DVec3 shadingNormal(const TriMesh& m, size_t t, double b0, double b1, double b2) {
  const UVec3 tri = m.indices[t];
  return glm::normalize(b0 * DVec3(m.normals[tri.x]) + b1 * DVec3(m.normals[tri.y]) +
                        b2 * DVec3(m.normals[tri.z]));
}

void expectVec(const DVec3& v, const DVec3& e, double tol, const std::string& what) {
  EXPECT_NEAR(v.x, e.x, tol) << what;
  EXPECT_NEAR(v.y, e.y, tol) << what;
  EXPECT_NEAR(v.z, e.z, tol) << what;
}

/// Every shading normal of a faceted box equals its face's normal, at the corners and
/// inside, and the six faces are the six axis directions, two triangles each.
void expectFlatBox(const TriMesh& m, const std::string& who) {
  ASSERT_EQ(m.triangleCount(), 12u) << who;
  ASSERT_TRUE(m.hasNormals()) << who;
  std::map<std::tuple<int, int, int>, int> faces;
  const double bary[4][3] = {{1.0 / 3, 1.0 / 3, 1.0 / 3}, {0.2, 0.3, 0.5}, {1, 0, 0}, {0, 0.5, 0.5}};
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const DVec3 n = faceNormal(m, t);
    ++faces[{static_cast<int>(std::lround(n.x)), static_cast<int>(std::lround(n.y)),
             static_cast<int>(std::lround(n.z))}];
    for (const auto& b : bary)
      expectVec(shadingNormal(m, t, b[0], b[1], b[2]), n, 1e-6, who + " triangle " + std::to_string(t));
  }
  EXPECT_EQ(faces.size(), 6u) << who;
  for (const auto& [n, count] : faces) EXPECT_EQ(count, 2) << who;
}

/// Each vertex of a box of eight shared corners (+-1, +-1, +-1) has the angle-weighted
/// normal of its three faces, each meeting it at a right angle: p / sqrt(3).
void expectSmoothBox(const TriMesh& m, const std::string& who) {
  ASSERT_EQ(m.positions.size(), 8u) << who;
  ASSERT_EQ(m.triangleCount(), 12u) << who;
  ASSERT_TRUE(m.hasNormals()) << who;
  for (size_t i = 0; i < 8; ++i)
    expectVec(DVec3(m.normals[i]), DVec3(m.positions[i]) / std::sqrt(3.0), 1e-6,
              who + " vertex " + std::to_string(i));
}

// ------------------------------------------------------------------------------------
// Through the Mitsuba loader

TEST(MeshTopology, MitsubaObjWithSeparateVerticesPerFaceIsFlat) {
  const SceneDesc d = loadMitsubaScene(kTopologyXml);
  const TriMesh& m = *shapeById(d, "SeparateObj").mesh;
  EXPECT_EQ(m.positions.size(), 24u);  // the file's 24 v lines, none merged
  expectFlatBox(m, "SeparateObj");
  // A convex quad is split as Mitsuba splits it: a fan from its first corner.
  for (uint32_t f = 0; f < 6; ++f) {
    EXPECT_EQ(m.indices[2 * f], UVec3(4 * f, 4 * f + 1, 4 * f + 2));
    EXPECT_EQ(m.indices[2 * f + 1], UVec3(4 * f, 4 * f + 2, 4 * f + 3));
  }
}

TEST(MeshTopology, MitsubaObjWithSharedVerticesIsSmoothedOverThem) {
  const SceneDesc d = loadMitsubaScene(kTopologyXml);
  const TriMesh& m = *shapeById(d, "SharedObj").mesh;
  expectSmoothBox(m, "SharedObj");
  // Inside the +x face's first triangle, (1,-1,-1) (1,1,-1) (1,1,1), the normal at the
  // centroid is (3, 1, -1) / sqrt(11), not the face's (1, 0, 0).
  expectVec(faceNormal(m, 0), DVec3(1, 0, 0), 1e-12, "face");
  expectVec(shadingNormal(m, 0, 1.0 / 3, 1.0 / 3, 1.0 / 3), DVec3(3, 1, -1) / std::sqrt(11.0), 1e-6,
            "centroid");
}

TEST(MeshTopology, MitsubaObjVertexIsTheIndexTriple) {
  const SceneDesc d = loadMitsubaScene(kTopologyXml);
  // Eight v, one vn per face: 24 distinct v//vn triples, each with the file's normal.
  const TriMesh& vn = *shapeById(d, "PerFaceVnObj").mesh;
  EXPECT_EQ(vn.positions.size(), 24u);
  expectFlatBox(vn, "PerFaceVnObj");
  // Eight v in six groups: Mitsuba's vertex table spans the file, so the groups share
  // the corners (relative indices resolved).
  expectSmoothBox(*shapeById(d, "GroupsObj").mesh, "GroupsObj");
}

TEST(MeshTopology, MitsubaPlyKeepsTheFileVertexList) {
  const SceneDesc d = loadMitsubaScene(kTopologyXml);
  const TriMesh& sep = *shapeById(d, "SeparatePly").mesh;
  EXPECT_EQ(sep.positions.size(), 24u);
  expectFlatBox(sep, "SeparatePly");
  expectSmoothBox(*shapeById(d, "SharedPly").mesh, "SharedPly");
}

// ------------------------------------------------------------------------------------
// Through loadMeshFile (the JSON format's mesh files)

/// True when every vertex belongs to triangles of one plane only (no vertex is shared
/// across the box's edges).
bool verticesStayOnOneFace(const TriMesh& m) {
  std::vector<DVec3> normalOf(m.positions.size(), DVec3(0.0));
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const DVec3 n = faceNormal(m, t);
    for (int k = 0; k < 3; ++k) {
      DVec3& seen = normalOf[m.indices[t][k]];
      if (seen != DVec3(0.0) && glm::dot(seen, n) < 1.0 - 1e-12) return false;
      seen = n;
    }
  }
  return true;
}

TEST(MeshTopology, MeshFileObjKeepsTheFileSharing) {
  SceneDesc d;
  const auto sep = loadMeshFile(kTopology + "box_separate.obj", kLoc, d, true);
  ASSERT_EQ(sep.size(), 1u);
  EXPECT_EQ(sep[0].id, "defaultobject");
  EXPECT_EQ(sep[0].mesh->positions.size(), 24u);
  EXPECT_EQ(sep[0].mesh->triangleCount(), 12u);
  EXPECT_FALSE(sep[0].mesh->hasNormals());  // no vn: faceted
  EXPECT_TRUE(verticesStayOnOneFace(*sep[0].mesh));

  const auto shared = loadMeshFile(kTopology + "box_shared.obj", kLoc, d, true);
  ASSERT_EQ(shared.size(), 1u);
  EXPECT_EQ(shared[0].mesh->positions.size(), 8u);
  EXPECT_FALSE(verticesStayOnOneFace(*shared[0].mesh));

  const auto vn = loadMeshFile(kTopology + "box_vn.obj", kLoc, d, true);
  ASSERT_EQ(vn.size(), 1u);
  EXPECT_EQ(vn[0].mesh->positions.size(), 24u);
  expectFlatBox(*vn[0].mesh, "box_vn.obj");

  // A shape per group, each with its own four corners.
  const auto groups = loadMeshFile(kTopology + "box_groups.obj", kLoc, d, true);
  ASSERT_EQ(groups.size(), 6u);
  const char* names[6] = {"px", "nx", "py", "ny", "pz", "nz"};
  for (size_t g = 0; g < 6; ++g) {
    EXPECT_EQ(groups[g].id, names[g]);
    EXPECT_EQ(groups[g].mesh->positions.size(), 4u);
    EXPECT_EQ(groups[g].mesh->triangleCount(), 2u);
  }
  EXPECT_TRUE(d.warnings.empty());
}

TEST(MeshTopology, MeshFilePlyKeepsItsVertexListAndStlIsWelded) {
  SceneDesc d;
  const auto sep = loadMeshFile(kTopology + "box_separate.ply", kLoc, d, true);
  ASSERT_EQ(sep.size(), 1u);
  EXPECT_EQ(sep[0].mesh->positions.size(), 24u);
  EXPECT_TRUE(verticesStayOnOneFace(*sep[0].mesh));
  const auto shared = loadMeshFile(kTopology + "box_shared.ply", kLoc, d, true);
  EXPECT_EQ(shared[0].mesh->positions.size(), 8u);
  // STL has no indices: its equal corners (position and facet normal) are welded, the
  // square's six corners to four.
  const auto stl =
      loadMeshFile(std::string(RADRAY_SOURCE_DIR) + "/tests/data/meshes/square.stl", kLoc, d, true);
  EXPECT_EQ(stl[0].mesh->positions.size(), 4u);
}

TEST(MeshTopology, NonConvexPolygonIsEarClipped) {
  for (const MeshFileParts parts : {MeshFileParts::ByMesh, MeshFileParts::Whole}) {
    SceneDesc d;
    const auto shapes = loadMeshFile(kTopology + "l_shape.obj", kLoc, d, false, parts);
    ASSERT_EQ(shapes.size(), 1u);
    const TriMesh& m = *shapes[0].mesh;
    ASSERT_EQ(m.triangleCount(), 4u);
    double area = 0.0;
    for (size_t t = 0; t < 4; ++t) {
      const UVec3 tri = m.indices[t];
      const DVec3 c = glm::cross(DVec3(m.positions[tri.y] - m.positions[tri.x]),
                                 DVec3(m.positions[tri.z] - m.positions[tri.x]));
      EXPECT_GT(c.z, 0.0) << "triangle " << t << " is folded over";
      area += 0.5 * c.z;
    }
    EXPECT_DOUBLE_EQ(area, 3.0);
  }
}

// ------------------------------------------------------------------------------------
// Written OBJ files: triples, warnings and errors

class ObjScratch : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) { return mTmp.write(name, text); }

  /// what() of the SceneError that loading `text` as m.obj throws ("no error" when it loads).
  std::string errorOf(const std::string& text) {
    const std::string path = write("m.obj", text);
    try {
      SceneDesc d;
      loadMeshFile(path, kLoc, d, true);
    } catch (const SceneError& e) {
      return e.what();
    }
    return "no error";
  }
  std::string obj() const { return mTmp.file("m.obj"); }

  test::TempDir mTmp{"obj"};
};

TEST_F(ObjScratch, JsonMeshShadingHoldsForEveryShapeOfTheFile) {
  const std::string scene =
      write("box.json", "{\"shapes\": [{\"type\": \"mesh\", \"id\": \"box\", \"file\": \"" + kTopology +
                            "box_groups.obj\", \"shading\": \"gouraud\"}]}");
  const SceneDesc d = loadJsonScene(scene);
  ASSERT_EQ(d.shapes.size(), 6u);
  for (const ShapeDesc& s : d.shapes) EXPECT_EQ(s.shading, ShadingModel::Gouraud) << s.id;
  EXPECT_EQ(d.shapes[0].id, "box/px");
}

TEST_F(ObjScratch, ATextureSeamSplitsAVertex) {
  // v 1 is used with vt 1 and vt 4: two vertices at one position, each with its own uv.
  const std::string path = write("seam.obj",
                                 "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                                 "vt 0 0\nvt 1 0\nvt 1 1\nvt 0.5 0.5\nvt 0 1\n"
                                 "f 1/1 2/2 3/3\nf 1/4 3/3 4/5\n");
  SceneDesc d;
  const auto shapes = loadMeshFile(path, kLoc, d, true);
  ASSERT_EQ(shapes.size(), 1u);
  const TriMesh& m = *shapes[0].mesh;
  ASSERT_EQ(m.positions.size(), 5u);
  ASSERT_TRUE(m.hasUvs());
  EXPECT_EQ(m.positions[0], m.positions[3]);
  EXPECT_EQ(m.uvs[0], Vec2(0, 0));
  EXPECT_EQ(m.uvs[3], Vec2(0.5f, 0.5f));
  EXPECT_EQ(m.indices[1], UVec3(3, 2, 4));
}

TEST_F(ObjScratch, NormalsOnSomeCornersOnlyAreIgnoredWithAWarning) {
  const std::string path = write("partial.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3\n");
  SceneDesc d;
  const auto shapes = loadMeshFile(path, kLoc, d, true);
  EXPECT_FALSE(shapes[0].mesh->hasNormals());
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_EQ(d.warnings[0].loc.str(), "scene.json:7:12");
  EXPECT_EQ(d.warnings[0].message, "ignored the normals of mesh 'defaultobject' in '" + path +
                                       "': 1 of its 3 vertices have none (vn)");
}

TEST_F(ObjScratch, UnknownStatementsAreNamedOnceFreeFormOnce) {
  const std::string path = write(
      "odd.obj", "s 1\nv 0 0 0\nv 1 0 0\nfoo 1\nv 0 1 0\nfoo 2\ncstype bspline\ncurv 0 1 1 2\nf 1 2 3\n");
  SceneDesc d;
  loadMeshFile(path, kLoc, d, true);
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].loc.str(), path + ":4:1");
  EXPECT_EQ(d.warnings[0].message, "unknown statement 'foo' ignored");
  EXPECT_EQ(d.warnings[1].loc.str(), path + ":7:1");
  EXPECT_EQ(d.warnings[1].message,
            "free-form curves and surfaces are not supported; 'cstype' and the like are ignored");
}

TEST_F(ObjScratch, MalformedFilesFailAtTheirLineAndColumn) {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  EXPECT_EQ(errorOf("v 0 0 0\nv 1 0 0\nf 1 2  3\n"),
            obj() + ":3:8: error: face corner '3' refers to v 3, but the file defines 2");
  EXPECT_EQ(errorOf("v 0 0 0\nf -2 1 1\n"),
            obj() + ":2:3: error: face corner '-2' refers to v -2, but only 1 are defined before this line");
  EXPECT_EQ(errorOf(tri + "f 1 2 0\n"),
            obj() +
                ":4:7: error: face corner '0': index 0 refers to no v (OBJ counts from 1; negative indices "
                "count back from the last)");
  EXPECT_EQ(errorOf(tri + "f 1/1 2/1 3/5\nvt 0 0\n"),
            obj() + ":4:11: error: face corner '3/5' refers to vt 5, but the file defines 1");
  EXPECT_EQ(errorOf(tri + "f 1//2 2 3\nvn 0 0 1\n"),
            obj() + ":4:3: error: face corner '1//2' refers to vn 2, but the file defines 1");
  EXPECT_EQ(errorOf(tri + "f 1/2/3/4 2 3\n"),
            obj() + ":4:3: error: face corner '1/2/3/4' is not v, v/vt, v//vn or v/vt/vn");
  EXPECT_EQ(errorOf(tri + "f 1 x 3\n"),
            obj() + ":4:5: error: face corner 'x' is not v, v/vt, v//vn or v/vt/vn");
  EXPECT_EQ(errorOf("v 0 0 abc\n"), obj() + ":1:7: error: cannot read 'abc' as a number");
  EXPECT_EQ(errorOf("# two numbers\nv 0\t0\n"), obj() + ":2:1: error: 'v' needs 3 numbers, got 2");
  EXPECT_EQ(errorOf("vt\n"), obj() + ":1:1: error: 'vt' needs at least 1 number, got 0");
  // A line continued with a backslash counts from its first line.
  EXPECT_EQ(errorOf(tri + "f 1 \\\n 2 4\n"),
            obj() + ":4:9: error: face corner '4' refers to v 4, but the file defines 3");
}

TEST_F(ObjScratch, MitsubaObjErrorsPointIntoTheObj) {
  write("bad.obj", "v 0 0 0\nf 1 1 7\n");
  const std::string scene =
      write("scene.xml",
            "<scene version=\"3.0.0\">\n  <shape type=\"obj\">\n    <string name=\"filename\" "
            "value=\"bad.obj\"/>\n  </shape>\n</scene>");
  try {
    loadMitsubaScene(scene);
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(),
                 (mTmp.file("bad.obj") + ":2:7: error: face corner '7' refers to v 7, but the file defines 1")
                     .c_str());
    EXPECT_EQ(e.text(), "7");
  }
}

}  // namespace
}  // namespace radray
