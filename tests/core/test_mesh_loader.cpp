// loadMeshFile on every supported format: geometry as the file has it, materials from
// MTL / glTF, degenerate triangles dropped with a warning, missing files as SceneErrors.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/scene_desc.h"

namespace radray {
namespace {

const std::string kMeshes = std::string(RADRAY_SOURCE_DIR) + "/tests/data/meshes/";
const std::string kScenes = std::string(RADRAY_SOURCE_DIR) + "/scenes/";
const SourceLoc kLoc{"scene.json", 7, 12};

double totalArea(const TriMesh& m) {
  double a = 0.0;
  for (const UVec3& t : m.indices) {
    const glm::dvec3 p0(m.positions[t.x]), p1(m.positions[t.y]), p2(m.positions[t.z]);
    a += 0.5 * glm::length(glm::cross(p1 - p0, p2 - p0));
  }
  return a;
}

double signedVolume(const TriMesh& m) {
  double v = 0.0;
  for (const UVec3& t : m.indices) {
    const glm::dvec3 p0(m.positions[t.x]), p1(m.positions[t.y]), p2(m.positions[t.z]);
    v += glm::dot(p0, glm::cross(p1, p2)) / 6.0;
  }
  return v;
}

void expectRgb(const Rgb& c, float r, float g, float b) {
  EXPECT_FLOAT_EQ(c.x, r);
  EXPECT_FLOAT_EQ(c.y, g);
  EXPECT_FLOAT_EQ(c.z, b);
}

const MaterialDesc& materialOf(const SceneDesc& desc, const ShapeDesc& s) {
  EXPECT_GE(s.material, 0);
  return desc.materials.at(static_cast<size_t>(s.material));
}

const ShapeDesc* findShape(const std::vector<ShapeDesc>& shapes, const SceneDesc& desc,
                           const std::string& material) {
  for (const ShapeDesc& s : shapes) {
    if (s.material >= 0 && desc.materials[static_cast<size_t>(s.material)].name == material) return &s;
  }
  return nullptr;
}

TEST(MeshLoader, CornellBoxObjMaterialsAndEmission) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kScenes + "cornell-mcguire/CornellBox-Original.obj", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 8u);  // floor, ceiling, back, right, left, two boxes, light
  ASSERT_EQ(desc.materials.size(), 8u);
  EXPECT_TRUE(desc.warnings.empty());
  size_t triangles = 0, emitters = 0;
  for (const ShapeDesc& s : shapes) {
    triangles += s.mesh->triangleCount();
    EXPECT_EQ(s.type, ShapeType::Mesh);
    EXPECT_EQ(s.toWorld, DMat4(1.0));
    EXPECT_FALSE(s.mesh->hasNormals());  // the file has none: faceted
    EXPECT_EQ(s.loc.line, 7);
    // Every quad has its own four v lines (relative indices "f -4 -3 -2 -1"), and they
    // stay its own: a block keeps 20 vertices, not the 8 its corners would weld to (20,
    // not 24: the file's bottom faces, "f -12 -11 -10 -9", name the right faces' v lines,
    // so each block holds its right face twice and its own bottom not at all).
    EXPECT_EQ(s.mesh->positions.size(), s.mesh->triangleCount() == 12 ? 20u : 4u) << s.id;
    if (s.emission) ++emitters;
  }
  EXPECT_EQ(triangles, 36u);  // 18 quads
  EXPECT_EQ(emitters, 1u);

  const ShapeDesc* left = findShape(shapes, desc, "leftWall");
  ASSERT_NE(left, nullptr);
  const MaterialDesc& red = materialOf(desc, *left);
  expectRgb(red.kd, 0.63f, 0.065f, 0.05f);  // Kd 0.63 0.065 0.05
  expectRgb(red.ks, 0, 0, 0);
  expectRgb(red.kr, 0, 0, 0);  // illum 2: no mirror
  EXPECT_FLOAT_EQ(red.ns, 10.0f);
  EXPECT_FALSE(left->emission.has_value());
  expectRgb(materialOf(desc, *findShape(shapes, desc, "rightWall")).kd, 0.14f, 0.45f, 0.091f);

  const ShapeDesc* light = findShape(shapes, desc, "light");
  ASSERT_NE(light, nullptr);
  expectRgb(materialOf(desc, *light).kd, 0.78f, 0.78f, 0.78f);
  ASSERT_TRUE(light->emission.has_value());
  expectRgb(*light->emission, 17, 12, 4);  // Ke 17 12 4
  // The light's quad as written: y = 1.98, x in [-0.24, 0.23].
  for (const Vec3& p : light->mesh->positions) {
    EXPECT_FLOAT_EQ(p.y, 1.98f);
    EXPECT_GE(p.x, -0.24f);
    EXPECT_LE(p.x, 0.23f);
  }
  // Materials take the scene location where the file was named.
  EXPECT_EQ(red.loc.str(), "scene.json:7:12");
}

TEST(MeshLoader, ObjIllum3IsAMirrorKeIsEmissionDegenerateDropped) {
  SceneDesc desc;
  const std::string path = kMeshes + "two_quads.obj";
  const auto shapes = loadMeshFile(path, kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_EQ(shapes[0].id, "left");
  EXPECT_EQ(shapes[1].id, "right");
  const MaterialDesc& glow = materialOf(desc, shapes[0]);
  EXPECT_EQ(glow.name, "glow");
  expectRgb(glow.kd, 0.5f, 0.5f, 0.5f);
  ASSERT_TRUE(shapes[0].emission.has_value());
  expectRgb(*shapes[0].emission, 2, 3, 4);
  const MaterialDesc& chrome = materialOf(desc, shapes[1]);
  EXPECT_EQ(chrome.name, "chrome");
  expectRgb(chrome.kd, 0.1f, 0.1f, 0.1f);
  expectRgb(chrome.kr, 0.8f, 0.7f, 0.6f);  // illum 3: Ks is the mirror reflectance
  expectRgb(chrome.ks, 0, 0, 0);
  EXPECT_FLOAT_EQ(chrome.ns, 200.0f);
  EXPECT_FALSE(shapes[1].emission.has_value());

  for (const ShapeDesc& s : shapes) {
    EXPECT_EQ(s.mesh->triangleCount(), 2u);
    EXPECT_EQ(s.mesh->positions.size(), 4u);  // the dropped triangle's extra vertex is gone
    EXPECT_DOUBLE_EQ(totalArea(*s.mesh), 1.0);
    ASSERT_TRUE(s.mesh->hasNormals());  // vn in the file: kept
    for (const Vec3& n : s.mesh->normals) EXPECT_EQ(n, Vec3(0, 0, 1));
  }
  ASSERT_EQ(desc.warnings.size(), 1u);
  EXPECT_EQ(desc.warnings[0].loc.str(), "scene.json:7:12");
  EXPECT_EQ(desc.warnings[0].message,
            "dropped 1 degenerate triangle (zero area or non-finite) of mesh 'right' in '" + path + "'");
}

TEST(MeshLoader, MtlIllumModesNiOpacityAndPbrExtension) {
  SceneDesc desc;
  const std::string path = kMeshes + "mtl_models.obj";
  const auto shapes = loadMeshFile(path, kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 4u);
  // illum 5: Ks is a mirror with Schlick's Fresnel, f0 = ((1.5 - 1) / (1.5 + 1))^2 = 0.04.
  const MaterialDesc& fresnel = materialOf(desc, shapes[0]);
  expectRgb(fresnel.kr, 1, 1, 1);
  expectRgb(fresnel.ks, 0, 0, 0);
  EXPECT_EQ(fresnel.fresnel, FresnelModel::Schlick);
  EXPECT_NEAR(fresnel.f0.x, 0.04f, 1e-6f);
  // illum 7: radray's dielectric glass of index Ni 1.33, its transmission tinted by Tf;
  // Kd and Ks are not used (no mirror or Phong lobe on top of the Fresnel lobes).
  const MaterialDesc& glass = materialOf(desc, shapes[1]);
  EXPECT_EQ(glass.glass, GlassType::Dielectric);
  EXPECT_FLOAT_EQ(glass.ior, 1.33f);
  expectRgb(glass.glassTransmit, 0.9f, 0.8f, 0.7f);
  expectRgb(glass.glassReflect, 1, 1, 1);
  expectRgb(glass.kr, 0, 0, 0);
  expectRgb(glass.ks, 0, 0, 0);
  expectRgb(glass.kd, 0, 0, 0);
  EXPECT_TRUE(glass.twoSided);
  // d < 1: opaque, with a warning.
  expectRgb(materialOf(desc, shapes[2]).kd, 0.6f, 0.6f, 0.6f);
  // Pr / Pm: Torrance-Sparrow GGX, alpha = Pr^2, f0 = mix(0.04, Kd, Pm), kd (1 - Pm).
  const MaterialDesc& brass = materialOf(desc, shapes[3]);
  EXPECT_EQ(brass.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(brass.distribution, MicrofacetDistribution::GGX);
  EXPECT_FLOAT_EQ(brass.roughness, 0.25f);
  EXPECT_EQ(brass.fresnel, FresnelModel::Schlick);
  expectRgb(brass.f0, 0.01f + 0.6f, 0.01f + 0.45f, 0.01f + 0.15f);
  expectRgb(brass.kd, 0.2f, 0.15f, 0.05f);
  expectRgb(brass.ks, 1, 1, 1);

  ASSERT_EQ(desc.warnings.size(), 2u);
  EXPECT_EQ(desc.warnings[0].message,
            "material 'glass' of '" + path +
                "': illum 7 is read as glass of ior 1.33; its Kd, Ks, Ns and d are not "
                "used (glass reflects and transmits by Fresnel)");
  EXPECT_EQ(
      desc.warnings[1].message,
      "material 'veil' of '" + path + "': d = 0.25: transparency is not modelled (the surface is opaque)");
}

TEST(MeshLoader, WithoutFileMaterialsShapesGetTheDefault) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "two_quads.obj", kLoc, desc, false);
  ASSERT_EQ(shapes.size(), 2u);
  EXPECT_TRUE(desc.materials.empty());
  for (const ShapeDesc& s : shapes) {
    EXPECT_EQ(s.material, -1);
    EXPECT_FALSE(s.emission.has_value());
  }
}

TEST(MeshLoader, NonFiniteAndRepeatedVertexTrianglesAreDropped) {
  SceneDesc desc;
  const std::string path = kMeshes + "non_finite.obj";
  const auto shapes = loadMeshFile(path, kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const TriMesh& m = *shapes[0].mesh;
  EXPECT_EQ(m.triangleCount(), 1u);
  ASSERT_EQ(m.positions.size(), 3u);  // the infinite vertex is not kept
  for (const Vec3& p : m.positions) EXPECT_TRUE(isFinite(p));
  ASSERT_EQ(desc.warnings.size(), 1u);
  EXPECT_EQ(
      desc.warnings[0].message,
      "dropped 2 degenerate triangles (zero area or non-finite) of mesh 'defaultobject' in '" + path + "'");
  validateScene(desc);  // nothing left that breaks the invariants
}

TEST(MeshLoader, PlySphereAsWritten) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kScenes + "meshes-stanford-mitsuba/sphere.ply", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const TriMesh& m = *shapes[0].mesh;
  EXPECT_EQ(m.triangleCount(), 840u);   // "element face 840"
  EXPECT_EQ(m.positions.size(), 422u);  // "element vertex 422"
  EXPECT_FALSE(m.hasNormals());
  EXPECT_EQ(shapes[0].material, -1);  // PLY has no materials: assimp's placeholder is not kept
  EXPECT_TRUE(desc.materials.empty());
  EXPECT_EQ(shapes[0].id, "sphere");
  // Integer coordinates on a sphere of radius about 127 around the origin.
  for (const Vec3& p : m.positions) {
    EXPECT_NEAR(glm::length(p), 127.0f, 2.0f);
  }
  EXPECT_NEAR(std::abs(signedVolume(m)), 4.0 / 3.0 * 3.14159265358979 * std::pow(127.0, 3), 0.03 * 8.6e6);
}

TEST(MeshLoader, PlyBunny) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kScenes + "meshes-stanford-mitsuba/bunny_lowres.ply", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  EXPECT_EQ(shapes[0].mesh->positions.size(), 453u);
  EXPECT_EQ(shapes[0].mesh->triangleCount(), 948u);
  EXPECT_FLOAT_EQ(shapes[0].mesh->positions[0].x, -0.0312216f);  // first vertex of the file
}

TEST(MeshLoader, StlSquareKeepsFacetNormals) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "square.stl", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const TriMesh& m = *shapes[0].mesh;
  EXPECT_EQ(m.triangleCount(), 2u);
  EXPECT_DOUBLE_EQ(totalArea(m), 4.0);
  ASSERT_TRUE(m.hasNormals());
  for (const Vec3& n : m.normals) EXPECT_EQ(n, Vec3(0, 0, 1));
  EXPECT_EQ(shapes[0].material, -1);
}

TEST(MeshLoader, StlWithZeroNormalsIsFacetedWithoutAWarning) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "zero_normals.stl", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  EXPECT_FALSE(shapes[0].mesh->hasNormals());  // "facet normal 0 0 0" means none
  EXPECT_TRUE(desc.warnings.empty());
}

TEST(MeshLoader, StlNetgenPartHasUnitFacetNormals) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "netgen/part1.stl", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  EXPECT_GT(shapes[0].mesh->triangleCount(), 100u);
  for (const Vec3& n : shapes[0].mesh->normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
  validateScene(desc);
}

TEST(MeshLoader, OffCube) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "geomview/cube.off", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const TriMesh& m = *shapes[0].mesh;
  EXPECT_EQ(m.triangleCount(), 12u);  // 6 quads
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(shapes[0].material, -1);
  // Edge |v0 - v1| = 1.632993 sqrt(2): area 6 e^2 = 32, volume e^3.
  const double e = 1.632993 * std::sqrt(2.0);
  EXPECT_NEAR(totalArea(m), 6.0 * e * e, 1e-4);
  EXPECT_NEAR(std::abs(signedVolume(m)), e * e * e, 1e-4);
}

TEST(MeshLoader, GltfNodeTransformAndPbrBaseColour) {
  SceneDesc desc;
  const auto shapes = loadMeshFile(kMeshes + "quad.gltf", kLoc, desc, true);
  ASSERT_EQ(shapes.size(), 1u);
  const ShapeDesc& s = shapes[0];
  EXPECT_EQ(s.id, "quad");
  EXPECT_EQ(s.mesh->triangleCount(), 2u);
  EXPECT_DOUBLE_EQ(totalArea(*s.mesh), 1.0);
  EXPECT_FALSE(s.mesh->hasNormals());
  // The node's translation [0, 0, 5] becomes the shape's toWorld; vertices stay local.
  EXPECT_EQ(s.toWorld, glm::translate(DMat4(1.0), DVec3(0, 0, 5)));
  for (const Vec3& p : s.mesh->positions) EXPECT_EQ(p.z, 0.0f);
  const MaterialDesc& m = materialOf(desc, s);
  EXPECT_EQ(m.name, "paint");
  expectRgb(m.kd, 0.2f, 0.4f, 0.6f);
  ASSERT_TRUE(s.emission.has_value());
  expectRgb(*s.emission, 1.0f, 0.5f, 0.25f);
}

TEST(MeshLoader, MissingFileIsASceneErrorAtTheGivenLocation) {
  SceneDesc desc;
  // OBJ is read by radray (the system's reason), the other formats by assimp (its reason).
  const std::string obj = kMeshes + "no_such_file.obj", ply = kMeshes + "no_such_file.ply";
  try {
    loadMeshFile(obj, kLoc, desc, true);
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(
        e.what(),
        ("scene.json:7:12: error: cannot read mesh file '" + obj + "': No such file or directory").c_str());
    EXPECT_EQ(e.text(), obj);
  }
  try {
    loadMeshFile(ply, kLoc, desc, true);
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(), ("scene.json:7:12: error: cannot read mesh file '" + ply +
                            "': Unable to open file \"" + ply + "\".")
                               .c_str());
    EXPECT_EQ(e.text(), ply);
  }
}

TEST(MeshLoader, FileWithoutTrianglesIsAnError) {
  SceneDesc desc;
  const std::string path = kMeshes + "lines_only.obj";
  try {
    loadMeshFile(path, kLoc, desc, true);
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_STREQ(e.what(), ("scene.json:7:12: error: mesh file '" + path + "' holds no triangles").c_str());
  }
}

}  // namespace
}  // namespace radray
