// The file's vertex sharing, seen in the prepared scene and in the image (issue 16 item
// 5): the Bitterli box with its tall block an OBJ of four separate vertices per face and
// no normals renders as the same block with face_normals set; written with eight shared
// vertices it renders smooth, as Mitsuba renders it. The JSON format's "shading": "phong"
// averages normals only over the vertices the file shares.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "core/metrics.h"
#include "core/scene_desc.h"
#include "radray/radray.h"
#include "raytrace/prepared_scene.h"
#include "tests/temp_dir.h"

namespace radray {
namespace {

namespace fs = std::filesystem;

const std::string kTopology = std::string(RADRAY_SOURCE_DIR) + "/tests/data/meshes/topology/";

class MeshTopologyRender : public ::testing::Test {
 protected:
  std::string write(const std::string& name, const std::string& text) { return mTmp.write(name, text); }

  /// scenes/cornell-box/scene.xml with its tall block (a Mitsuba cube of the same
  /// [-1,1]^3 and to_world) replaced by an OBJ shape with `params`.
  std::string cornellWithObjBlock(const std::string& name, const std::string& params) {
    std::ifstream in(std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml");
    std::stringstream ss;
    ss << in.rdbuf();
    std::string xml = ss.str();
    const std::string cube = "<shape type=\"cube\" id=\"TallBox\">";
    const size_t at = xml.find(cube);
    EXPECT_NE(at, std::string::npos);
    xml.replace(at, cube.size(), "<shape type=\"obj\" id=\"TallBox\">" + params);
    return write(name, xml);
  }

  test::TempDir mTmp{"topology"};
};

TEST_F(MeshTopologyRender, SeparateVerticesRenderAsFaceNormalsSharedOnesSmooth) {
  const std::string sep = "<string name=\"filename\" value=\"" + kTopology + "box_separate.obj\"/>";
  const std::string shared = "<string name=\"filename\" value=\"" + kTopology + "box_shared.obj\"/>";
  const std::string faceted = sep + "<boolean name=\"face_normals\" value=\"true\"/>";
  RenderOptions o;
  o.method = "hybrid";
  o.width = 24;
  o.height = 24;
  o.spp = 4;
  o.seed = 7;
  o.elements = 256;  // the block's normals are what differs: a coarse solve keeps the test cheap
  const Image flat = renderScene(cornellWithObjBlock("faceted.xml", faceted), o).image;
  const Image separate = renderScene(cornellWithObjBlock("separate.xml", sep), o).image;
  const Image smooth = renderScene(cornellWithObjBlock("shared.xml", shared), o).image;
  // Measured: 1.0e-16 (the same normals, interpolated) and 1.3e-2 at 64 x 64, 64 spp
  // (before the fix the separate block gave the shared one's 1.3e-2). The separate
  // block's vertex normals, each computed from its one face, differ from the face normals
  // in their last bits, and the vertex gather's cosine rays follow the shading normal: a
  // ray grazing an edge may land elsewhere. Measured 1.9e-6 with the solve's area lamps
  // sampled and corners-only vertex values, 1.1e-9 with the leaves' means; the solutions
  // are byte-identical and the radiosity display's images bit-identical.
  const double same = relMse(separate, flat);
  const double differ = relMse(smooth, flat);
  std::printf("[measured] separate vs face_normals relMSE %.3g, shared vs face_normals %.3g\n", same, differ);
  EXPECT_LT(same, 1e-5);
  EXPECT_GT(differ, 1e-3);
}

TEST_F(MeshTopologyRender, JsonPhongAveragesOnlyOverSharedVertices) {
  const std::string scene = write("box.json",
                                  "{\"shapes\": [\n"
                                  " {\"type\": \"mesh\", \"id\": \"sep\", \"file\": \"" +
                                      kTopology +
                                      "box_separate.obj\", \"shading\": \"phong\"},\n"
                                      " {\"type\": \"mesh\", \"id\": \"shared\", \"file\": \"" +
                                      kTopology + "box_shared.obj\", \"shading\": \"phong\"}]}");
  const auto prepared = prepareScene(loadScene(scene));
  ASSERT_EQ(prepared->shapes.size(), 2u);
  const PreparedShape& sep = prepared->shapes[0];
  const PreparedShape& shared = prepared->shapes[1];
  ASSERT_EQ(sep.shading, ShadingModel::Phong);
  ASSERT_EQ(sep.normals.size(), 24u);
  for (size_t t = 0; t < sep.indices.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 n = sep.normals[sep.indices[t][k]];
      EXPECT_NEAR(glm::length(n - sep.faceNormals[t]), 0.0f, 1e-6f) << "triangle " << t << " corner " << k;
    }
  // Shared corners get the area-weighted average of the faces around them: off every axis.
  ASSERT_EQ(shared.normals.size(), 8u);
  for (const Vec3& n : shared.normals) {
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
    EXPECT_LT(std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)}), 0.95f);
  }
}

}  // namespace
}  // namespace radray
