// Tests of loadPbrtScene: the Bitterli Cornell box against its Mitsuba 3 version field
// by field, the fixtures of tests/data/pbrt/ (syntax, instancing, shapes, lights,
// materials, camera) with asserted values, and the exact message and location of each
// malformed input.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/pbrt_spectra.h"
#include "core/scene_desc.h"
#include "radray/image.h"

namespace radray {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kData = std::string(RADRAY_SOURCE_DIR) + "/tests/data/pbrt/";
const std::string kPbrtCornell =
    std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-bitterli/pbrt/scene-v4.pbrt";
const std::string kMitsubaCornell = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
constexpr double kPiD = 3.14159265358979323846;

void expectVec(const DVec3& v, double x, double y, double z, double tol = 1e-6) {
  EXPECT_NEAR(v.x, x, tol);
  EXPECT_NEAR(v.y, y, tol);
  EXPECT_NEAR(v.z, z, tol);
}

void expectRgb(const Rgb& c, float r, float g, float b, float tol = 1e-5f) {
  EXPECT_NEAR(c.x, r, tol);
  EXPECT_NEAR(c.y, g, tol);
  EXPECT_NEAR(c.z, b, tol);
}

/// World position of vertex `i` of triangle `t` of a shape.
DVec3 corner(const ShapeDesc& s, size_t t, int i) {
  return transformPoint(s.toWorld, DVec3(s.mesh->positions[s.mesh->indices[t][i]]));
}

/// World-space bounds, area and area-weighted front normal of a shape (radray's front:
/// counter-clockwise after the transform, flipped for a mirroring transform or flipNormals).
struct Footprint {
  DVec3 lo{1e300}, hi{-1e300};
  double area = 0.0;
  DVec3 normal{0.0};
};

Footprint footprint(const ShapeDesc& s) {
  Footprint f;
  const bool mirrored = glm::determinant(glm::dmat3(s.toWorld)) < 0.0;
  for (size_t t = 0; t < s.mesh->indices.size(); ++t) {
    const DVec3 a = corner(s, t, 0), b = corner(s, t, 1), c = corner(s, t, 2);
    for (const DVec3& p : {a, b, c}) f.lo = glm::min(f.lo, p), f.hi = glm::max(f.hi, p);
    DVec3 n = 0.5 * glm::cross(b - a, c - a);
    if (mirrored != s.flipNormals) n = -n;
    f.area += glm::length(n);
    f.normal += n;
  }
  return f;
}

const MaterialDesc& materialOf(const SceneDesc& d, const ShapeDesc& s) {
  EXPECT_GE(s.material, 0);
  return d.materials.at(static_cast<size_t>(s.material));
}

const MaterialDesc& materialNamed(const SceneDesc& d, const std::string& name) {
  const int i = d.findMaterial(name);
  EXPECT_GE(i, 0) << name;
  return d.materials.at(static_cast<size_t>(std::max(i, 0)));
}

bool hasWarning(const SceneDesc& d, const std::string& part) {
  for (const Diagnostic& w : d.warnings)
    if (w.message.find(part) != std::string::npos) return true;
  return false;
}

// ------------------------------------------------------------------------------------
// The Bitterli Cornell box: pbrt-v4 and Mitsuba 3 give the same description

TEST(PbrtBitterli, MatchesTheMitsubaVersionFieldByField) {
  const SceneDesc p = loadScene(kPbrtCornell);
  const SceneDesc m = loadScene(kMitsubaCornell);

  // Camera: the same frame (pbrt's left-handed camera space converted), the same fov
  // on a square film (pbrt: the shorter axis; Mitsuba: x).
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      EXPECT_NEAR(p.camera.toWorld[c][r], m.camera.toWorld[c][r], 1e-9) << c << "," << r;
  EXPECT_EQ(p.camera.type, m.camera.type);
  EXPECT_DOUBLE_EQ(p.camera.fovDeg, m.camera.fovDeg);
  EXPECT_EQ(p.camera.fovAxis, FovAxis::Smaller);
  EXPECT_EQ(m.camera.fovAxis, FovAxis::X);
  EXPECT_EQ(p.film.width, m.film.width);
  EXPECT_EQ(p.film.height, m.film.width);  // square: Smaller is X
  EXPECT_EQ(p.film.height, m.film.height);
  // Mitsuba's near clip is 0.01 by default; pbrt has none. Nothing in the box is that close.
  EXPECT_DOUBLE_EQ(p.camera.nearClip, 0.0);

  // Film, sampler, filter: pbrt's "triangle" radius 1 is Mitsuba's tent.
  EXPECT_EQ(p.film.filter, m.film.filter);
  EXPECT_DOUBLE_EQ(p.film.filterRadius, m.film.filterRadius);
  EXPECT_EQ(p.render.spp, m.render.spp);
  EXPECT_EQ(p.render.seed, m.render.seed);
  // Both files say 65, but pbrt's maxdepth counts bounces and Mitsuba's max_depth path
  // vertices: 65 bounces against 64 (the loaders keep each renderer's meaning).
  EXPECT_EQ(p.render.pathDepth, 65);
  EXPECT_EQ(m.render.pathDepth, 64);
  EXPECT_EQ(p.render.ambient, m.render.ambient);
  EXPECT_EQ(p.environment.type, EnvironmentType::None);
  EXPECT_EQ(m.environment.type, EnvironmentType::None);
  EXPECT_TRUE(p.lights.empty());
  EXPECT_TRUE(m.lights.empty());

  // Materials: eight diffuse two-sided materials in the same order ("Floor" in pbrt is
  // "FloorBSDF" in Mitsuba).
  ASSERT_EQ(p.materials.size(), m.materials.size());
  for (size_t i = 0; i < p.materials.size(); ++i) {
    SCOPED_TRACE(p.materials[i].name);
    EXPECT_EQ(p.materials[i].name + "BSDF", m.materials[i].name);
    expectRgb(p.materials[i].kd, m.materials[i].kd.x, m.materials[i].kd.y, m.materials[i].kd.z, 0.0f);
    EXPECT_EQ(p.materials[i].twoSided, m.materials[i].twoSided);
    EXPECT_EQ(p.materials[i].kr, m.materials[i].kr);
    EXPECT_EQ(p.materials[i].ks, m.materials[i].ks);
    EXPECT_FALSE(p.materials[i].hasMaps());
  }

  // Shapes: the same eight in the same order, with the same triangles' bounds, area
  // and front side, the same material and emission.
  ASSERT_EQ(p.shapes.size(), m.shapes.size());
  for (size_t i = 0; i < p.shapes.size(); ++i) {
    const ShapeDesc& a = p.shapes[i];
    const ShapeDesc& b = m.shapes[i];
    SCOPED_TRACE(b.id);
    EXPECT_EQ(a.mesh->triangleCount(), b.mesh->triangleCount());
    const Footprint fa = footprint(a), fb = footprint(b);
    expectVec(fa.lo, fb.lo.x, fb.lo.y, fb.lo.z, 1e-5);
    expectVec(fa.hi, fb.hi.x, fb.hi.y, fb.hi.z, 1e-5);
    EXPECT_NEAR(fa.area, fb.area, 1e-5);
    expectVec(fa.normal, fb.normal.x, fb.normal.y, fb.normal.z, 1e-5);
    EXPECT_EQ(materialOf(p, a).name + "BSDF", materialOf(m, b).name);
    ASSERT_EQ(a.emission.has_value(), b.emission.has_value());
    if (a.emission) expectRgb(*a.emission, b.emission->x, b.emission->y, b.emission->z, 0.0f);
    EXPECT_EQ(a.emitTwoSided, b.emitTwoSided);
  }
  // The lamp, its corners exactly where both files put them (the same vertex order).
  const ShapeDesc& lp = p.shapes.back();
  const ShapeDesc& lm = m.shapes.back();
  for (size_t t = 0; t < 2; ++t)
    for (int k = 0; k < 3; ++k) {
      const DVec3 a = corner(lp, t, k), b = corner(lm, t, k);
      expectVec(a, b.x, b.y, b.z, 1e-6);
    }
  expectRgb(*lp.emission, 17.0f, 12.0f, 4.0f, 0.0f);

  // The one finding in each: the integrator is not modelled.
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_EQ(p.warnings[0].loc.str(), kPbrtCornell + ":1:1");
  EXPECT_EQ(p.warnings[0].message,
            "integrator 'path' is not modelled; radray renders with its own method (maxdepth read)");
}

TEST(PbrtBitterli, LocationsPointIntoTheFile) {
  const SceneDesc p = loadScene(kPbrtCornell);
  EXPECT_EQ(p.camera.loc.str(), kPbrtCornell + ":13:1");
  EXPECT_EQ(p.film.loc.str(), kPbrtCornell + ":9:1");
  EXPECT_EQ(p.materials.front().loc.str(), kPbrtCornell + ":19:1");
  EXPECT_EQ(p.shapes.front().loc.str(), kPbrtCornell + ":44:1");
  EXPECT_EQ(p.shapes.back().loc.str(), kPbrtCornell + ":148:5");
}

// ------------------------------------------------------------------------------------
// Fixtures

TEST(PbrtSyntax, TransformsIncludesAndBothParameterForms) {
  const SceneDesc d = loadPbrtScene(kData + "syntax.pbrt");
  EXPECT_EQ(d.film.width, 64);   // "integer xresolution" 64
  EXPECT_EQ(d.film.height, 32);  // "integer yresolution" [ 32 ]
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 45.0);
  ASSERT_EQ(d.shapes.size(), 4u);
  // Translate 1 2 3, Rotate 90 about z, Scale 2: p' = T R S p.
  expectVec(corner(d.shapes[0], 0, 0), 1, 4, 3);
  expectVec(corner(d.shapes[0], 0, 1), -1, 2, 3);
  expectVec(corner(d.shapes[0], 0, 2), 1, 2, 5);
  // After AttributeEnd and TransformEnd: the identity; no indices for three vertices.
  expectVec(corner(d.shapes[1], 0, 1), 1, 0, 0);
  // CoordSysTransform to the frame ConcatTransform made (column-major: translation last).
  expectVec(corner(d.shapes[2], 0, 1), 11, 0, 0);
  EXPECT_TRUE(d.shapes[2].flipNormals);  // ReverseOrientation
  EXPECT_FALSE(d.shapes[1].flipNormals);
  EXPECT_FALSE(d.shapes[3].flipNormals);  // ended with its AttributeEnd
  // Transform (replacing the CTM): x -> y, y -> -x, then z + 5.
  expectVec(corner(d.shapes[3], 0, 1), 0, 1, 5);
  expectVec(corner(d.shapes[3], 0, 2), -1, 0, 5);
  // The included file's NamedMaterial stays in effect after the Include.
  for (const ShapeDesc& s : d.shapes) EXPECT_EQ(materialOf(d, s).name, "inc");
  const MaterialDesc& inc = materialNamed(d, "inc");
  expectRgb(inc.kd, 0.1f, 0.2f, 0.3f);
  EXPECT_EQ(inc.loc.str(), kData + "syntax_include.pbrt:2:1");
  EXPECT_TRUE(d.warnings.empty()) << d.warnings.front().message;
}

TEST(PbrtSyntax, InstancesAreFlattenedCopies) {
  const SceneDesc d = loadPbrtScene(kData + "instancing.pbrt");
  ASSERT_EQ(d.shapes.size(), 3u);
  // The sphere after ObjectEnd: ObjectBegin's Translate ended with the object.
  expectVec(transformPoint(d.shapes[0].toWorld, DVec3(0.0)), 0, 0, 0);
  // Each instance: CTM(instance) * CTM(definition).
  expectVec(corner(d.shapes[1], 0, 1), 6, 0, 1);
  expectVec(corner(d.shapes[2], 0, 1), 2, 5, 2);
  EXPECT_EQ(d.shapes[1].mesh, d.shapes[2].mesh);  // one mesh, shared
  EXPECT_EQ(d.shapes[1].id, "tri[0]/trianglemesh@7");
  EXPECT_EQ(d.shapes[2].id, "tri[1]/trianglemesh@7");
  for (const ShapeDesc& s : d.shapes) expectRgb(materialOf(d, s).kd, 0.2f, 0.4f, 0.6f);
}

TEST(PbrtShapes, EachShapeKind) {
  const SceneDesc d = loadPbrtScene(kData + "shapes.pbrt");
  ASSERT_EQ(d.shapes.size(), 7u);
  // sphere radius 2 at z = 10
  const Footprint sphere = footprint(d.shapes[0]);
  EXPECT_EQ(d.shapes[0].type, ShapeType::Sphere);
  expectVec(sphere.lo, -2, -2, 8, 1e-5);
  expectVec(sphere.hi, 2, 2, 12, 1e-5);
  EXPECT_NEAR(sphere.area, 4 * kPiD * 4, 0.01 * 4 * kPiD * 4);  // tessellated
  // pbrt's sphere uv: v = 1 - theta / pi, 1 at the +z pole
  for (size_t i = 0; i < d.shapes[0].mesh->positions.size(); ++i) {
    const Vec3& pos = d.shapes[0].mesh->positions[i];
    if (pos.z > 0.999f) EXPECT_NEAR(d.shapes[0].mesh->uvs[i].y, 1.0f, 1e-6f);
  }
  // disk: radius 3 at height 1, facing +z
  const Footprint disk = footprint(d.shapes[1]);
  EXPECT_NEAR(disk.lo.z, 1.0, 1e-9);
  EXPECT_NEAR(disk.hi.x, 3.0, 1e-6);
  EXPECT_GT(disk.normal.z, 0.0);
  // bilinear patch p00, p10, p01, p11: two triangles (p00, p10, p11), (p00, p11, p01)
  ASSERT_EQ(d.shapes[2].mesh->triangleCount(), 2u);
  expectVec(corner(d.shapes[2], 0, 2), 1, 1, 0);
  expectVec(corner(d.shapes[2], 1, 2), 0, 1, 0);
  EXPECT_NEAR(footprint(d.shapes[2]).area, 1.0, 1e-9);
  EXPECT_NEAR(footprint(d.shapes[2]).normal.z, 1.0, 1e-9);
  ASSERT_TRUE(d.shapes[2].mesh->hasUvs());  // pbrt's patch (u, v): p11 is (1, 1)
  EXPECT_EQ(d.shapes[2].mesh->uvs[3], Vec2(1, 1));
  EXPECT_EQ(d.shapes[2].mesh->uvs[2], Vec2(0, 1));
  // the disk's uv: u = phi / 2 pi, v = 1 - r (its centre at v = 1)
  for (size_t i = 0; i < d.shapes[1].mesh->positions.size(); ++i) {
    const Vec3& pos = d.shapes[1].mesh->positions[i];
    EXPECT_NEAR(d.shapes[1].mesh->uvs[i].y, 1.0f - glm::length(pos), 1e-6f);
  }
  // loopsubdiv: the control mesh, with a warning
  EXPECT_EQ(d.shapes[3].mesh->triangleCount(), 4u);
  EXPECT_TRUE(hasWarning(d, "Loop subdivision is not applied"));
  // plymesh and plymesh .ply.gz: the same quad, 2 x 1, as two triangles
  for (int i : {4, 5}) {
    SCOPED_TRACE(i);
    const Footprint f = footprint(d.shapes[static_cast<size_t>(i)]);
    EXPECT_EQ(d.shapes[static_cast<size_t>(i)].mesh->triangleCount(), 2u);
    expectVec(f.hi, 2, 1, 0);
    EXPECT_NEAR(f.area, 2.0, 1e-6);
    EXPECT_NEAR(f.normal.z, 2.0, 1e-6);
  }
  // trianglemesh wound clockwise with N = +z: re-wound so that its front is N's side
  const ShapeDesc& t = d.shapes[6];
  EXPECT_NEAR(footprint(t).normal.z, 0.5, 1e-9);
  ASSERT_TRUE(t.mesh->hasUvs());
  EXPECT_EQ(t.mesh->uvs[1], Vec2(0, 1));
  EXPECT_TRUE(d.warnings.size() == 1u) << d.warnings.size();
}

TEST(PbrtLights, EachLightKindWithScaleAndPower) {
  const SceneDesc d = loadPbrtScene(kData + "lights.pbrt");
  ASSERT_EQ(d.lights.size(), 4u);
  // point: "rgb I" times scale, 'from' moved by the CTM
  EXPECT_EQ(d.lights[0].type, LightType::Point);
  expectVec(d.lights[0].position, 1, 1, 0);
  expectRgb(d.lights[0].intensity, 2, 4, 6);
  // point with power: I of unit luminance times power / (4 pi)
  EXPECT_NEAR(luminance(d.lights[1].intensity), 100.0 / (4 * kPiD), 1e-4);
  EXPECT_GT(d.lights[1].intensity.z, 0.9f * d.lights[1].intensity.x);  // 6500 K: nearly white
  // spot: from (0, 3, 0) toward the origin; cone 40, falloff from 30; D65 is white
  EXPECT_EQ(d.lights[2].type, LightType::Spot);
  expectVec(d.lights[2].direction, 0, -1, 0);
  EXPECT_DOUBLE_EQ(d.lights[2].cutoffDeg, 40.0);
  EXPECT_DOUBLE_EQ(d.lights[2].falloffDeg, 30.0);
  EXPECT_EQ(d.lights[2].falloffCurve, SpotFalloff::Smooth);
  expectRgb(d.lights[2].intensity, 1, 1, 1);
  // distant: travels from 'from' to 'to'; irradiance L * scale
  EXPECT_EQ(d.lights[3].type, LightType::Directional);
  expectVec(d.lights[3].direction, 1, 0, 0);
  expectRgb(d.lights[3].irradiance, 1.5f, 1.5f, 1.5f);
  // infinite, constant: the ambient radiance
  expectRgb(d.render.ambient, 0.1f, 0.2f, 0.3f);
  // area light with power 10 W on two triangles of area 1 each (pbrt-v4 gives each
  // triangle the power): L = 10 / (pi * 1)
  ASSERT_EQ(d.shapes.size(), 3u);
  ASSERT_TRUE(d.shapes[0].emission);
  const float l = static_cast<float>(10.0 / kPiD);
  expectRgb(*d.shapes[0].emission, l, l, l);
  EXPECT_FALSE(d.shapes[0].emitTwoSided);
  // blackbody 3000 K, scale 4, two-sided: luminance 4, reddish
  ASSERT_TRUE(d.shapes[1].emission);
  EXPECT_NEAR(luminance(*d.shapes[1].emission), 4.0f, 1e-4f);
  EXPECT_GT(d.shapes[1].emission->x, d.shapes[1].emission->z);
  EXPECT_TRUE(d.shapes[1].emitTwoSided);
  // The area light ended with its AttributeEnd.
  EXPECT_FALSE(d.shapes[2].emission);
}

TEST(PbrtSpectra, BlackbodyHasUnitLuminanceAndTheRightHue) {
  for (double t : {1500.0, 3000.0, 6504.0, 10000.0})
    EXPECT_NEAR(luminance(pbrt::blackbodyRgb(t)), 1.0f, 1e-5f) << t;
  const Rgb warm = pbrt::blackbodyRgb(2700.0), d65 = pbrt::blackbodyRgb(6504.0),
            cold = pbrt::blackbodyRgb(12000.0);
  EXPECT_GT(warm.x, warm.y);
  EXPECT_GT(warm.y, warm.z);
  EXPECT_GT(cold.z, cold.x);
  // A 6504 K blackbody is close to D65's white (it is not D65: within a few percent).
  EXPECT_NEAR(d65.x / d65.z, 1.0, 0.1);
  // A constant reflectance spectrum is grey.
  const Rgb grey = pbrt::reflectanceRgb({400.0, 700.0}, {0.3, 0.3});
  expectRgb(grey, 0.3f, 0.3f, 0.3f, 2e-3f);
}

TEST(PbrtMaterials, EachMaterialKindAndTextures) {
  const SceneDesc d = loadPbrtScene(kData + "materials.pbrt");
  // Definition order; the anonymous Material in between.
  ASSERT_EQ(d.materials.size(), 9u);
  const MaterialDesc& tex = materialNamed(d, "textured");
  ASSERT_TRUE(tex.kdMap.present());
  EXPECT_EQ(tex.kdMap.path, kData + "tex.ppm");
  expectRgb(tex.kdMap.scale, 0.25f, 0.25f, 0.25f);  // imagemap scale 0.5 times scale 0.5
  expectRgb(tex.kd, 1, 1, 1);
  EXPECT_FALSE(tex.kdMap.vDown);  // pbrt's v runs up the image, as radray's
  // conductor with named spectra: radray's table; roughness 0.01 remapped to alpha 0.1
  const MaterialDesc& gold = materialNamed(d, "gold");
  const MetalIor* au = findMetal("Au");
  ASSERT_TRUE(au);
  EXPECT_EQ(gold.eta, au->eta);
  EXPECT_EQ(gold.k, au->k);
  EXPECT_EQ(gold.fresnel, FresnelModel::Conductor);
  EXPECT_EQ(gold.model, SpecularModel::TorranceSparrow);
  EXPECT_EQ(gold.distribution, MicrofacetDistribution::GGX);
  EXPECT_NEAR(gold.roughness, 0.1f, 1e-6f);
  expectRgb(gold.ks, 1, 1, 1);
  // conductor defaults: copper, smooth (a mirror with the conductor's Fresnel)
  const MaterialDesc& cu = materialNamed(d, "copper");
  EXPECT_EQ(cu.eta, findMetal("Cu")->eta);
  expectRgb(cu.kr, 1, 1, 1);
  expectRgb(cu.ks, 0, 0, 0);
  // coateddiffuse, smooth: diffuse + a Schlick mirror with f0 = ((1.5-1)/(1.5+1))^2
  const MaterialDesc& pl = materialNamed(d, "plastic");
  expectRgb(pl.kd, 0.5f, 0.1f, 0.1f);
  EXPECT_EQ(pl.fresnel, FresnelModel::Schlick);
  expectRgb(pl.f0, 0.04f, 0.04f, 0.04f);
  expectRgb(pl.kr, 1, 1, 1);
  EXPECT_TRUE(hasWarning(
      d,
      "material 'plastic' (coateddiffuse) is approximated as diffuse + Schlick-Fresnel specular (f0 0.04)"));
  // dielectric: radray's glass of eta 1.5; smooth, so nothing is approximated
  const MaterialDesc& glass = materialNamed(d, "glass");
  EXPECT_EQ(glass.glass, GlassType::Dielectric);
  EXPECT_FLOAT_EQ(glass.ior, 1.5f);
  expectRgb(glass.kd, 0, 0, 0);
  expectRgb(glass.kr, 0, 0, 0);
  EXPECT_FALSE(hasWarning(d, "material 'glass' (dielectric)"));
  // mix with amount 0.8: the second material
  const MaterialDesc& mixed = materialNamed(d, "mixed");
  expectRgb(mixed.kd, 0.5f, 0.1f, 0.1f);
  EXPECT_EQ(mixed.name, "mixed");
  // conductor "reflectance" 0.5: eta 1, k = 2 sqrt(r) / sqrt(1 - r) = 2 (F(0) = r);
  // remaproughness false: alpha is the roughness
  const MaterialDesc& refl = materialNamed(d, "refl");
  expectRgb(refl.eta, 1, 1, 1);
  expectRgb(refl.k, 2, 2, 2);
  EXPECT_NEAR(refl.roughness, 0.2f, 1e-6f);
  // The unnamed diffusetransmission: its reflectance, warned about its transmittance.
  ASSERT_EQ(d.shapes.size(), 2u);
  expectRgb(materialOf(d, d.shapes[0]).kd, 0.3f, 0.3f, 0.3f);
  EXPECT_EQ(materialOf(d, d.shapes[0]).name, "<anonymous>@15");
  EXPECT_TRUE(hasWarning(d, "transmittance is not modelled"));
  // NamedMaterial before its MakeNamedMaterial (pbrt-v4 resolves names at the end);
  // a constant sampled spectrum is grey.
  const MaterialDesc& later = materialOf(d, d.shapes[1]);
  EXPECT_EQ(later.name, "later");
  expectRgb(later.kd, 0.5f, 0.5f, 0.5f, 3e-3f);
  for (const MaterialDesc& m : d.materials) EXPECT_TRUE(m.twoSided) << m.name;
}

TEST(PbrtCamera, ExportersMirrorGivesMitsubasFrame) {
  const SceneDesc d = loadPbrtScene(kData + "camera.pbrt");
  // Scale -1 1 1 then LookAt from (0, 1, 5) to (0, 1, 0): radray's frame has +x to the
  // image's left, which is world -x here (looking down -z, +x is on the right).
  expectVec(DVec3(d.camera.toWorld[0]), -1, 0, 0, 1e-12);
  expectVec(DVec3(d.camera.toWorld[1]), 0, 1, 0, 1e-12);
  expectVec(DVec3(d.camera.toWorld[2]), 0, 0, -1, 1e-12);
  expectVec(DVec3(d.camera.toWorld[3]), 0, 1, 5, 1e-12);
  const DMat4 mitsuba = lookAtMatrix(DVec3(0, 1, 5), DVec3(0, 1, 0), DVec3(0, 1, 0));
  for (int c = 0; c < 4; ++c)
    expectVec(DVec3(d.camera.toWorld[c]), mitsuba[c].x, mitsuba[c].y, mitsuba[c].z, 1e-12);
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 30.0);
  EXPECT_EQ(d.camera.fovAxis, FovAxis::Smaller);  // the 100-pixel height here
  EXPECT_EQ(d.film.width, 200);
  EXPECT_EQ(d.film.height, 100);
  EXPECT_EQ(d.render.spp, 8);
  EXPECT_EQ(d.render.pathDepth, 7);
  EXPECT_EQ(d.render.mirrorDepth, 7);
  EXPECT_EQ(d.film.filter, FilterType::Gaussian);
  EXPECT_DOUBLE_EQ(d.film.filterRadius, 2.0);  // sigma 0.5 kept (radray: radius = 4 sigma)
  EXPECT_TRUE(
      hasWarning(d, "depth of field is not modelled: 'lensradius' 0.1 of Camera 'perspective' is ignored"));
  EXPECT_TRUE(hasWarning(d, "radray's gaussian is cut at 4 sigma"));
  EXPECT_TRUE(hasWarning(d, "integrator 'volpath' is not modelled"));
}

// ------------------------------------------------------------------------------------
// Scenes written by the tests

class PbrtScratch : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    mDir =
        fs::path(::testing::TempDir()) / ("radray-pbrt-" + std::to_string(::getpid()) + "-" + info->name());
    fs::remove_all(mDir);
    fs::create_directories(mDir);
  }
  void TearDown() override { fs::remove_all(mDir); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = mDir / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string scenePath() const { return (mDir / "scene.pbrt").string(); }

  std::string errorOf(const std::string& text) {
    try {
      loadPbrtScene(write("scene.pbrt", text));
    } catch (const SceneError& e) {
      return e.what();
    }
    return "no error";
  }

  fs::path mDir;
};

TEST_F(PbrtScratch, CameraWithoutTheMirrorIsMirrored) {
  // pbrt's LookAt alone puts world +x on the image's left (pbrt renders such a file
  // mirrored against Mitsuba's lookat); the loader keeps pbrt's image.
  const SceneDesc d =
      loadPbrtScene(write("scene.pbrt", "LookAt 0 1 5  0 1 0  0 1 0\nCamera \"perspective\"\nWorldBegin\n"));
  expectVec(DVec3(d.camera.toWorld[0]), 1, 0, 0, 1e-12);
  expectVec(DVec3(d.camera.toWorld[2]), 0, 0, -1, 1e-12);
  EXPECT_DOUBLE_EQ(d.camera.fovDeg, 90.0);  // pbrt's default
}

TEST_F(PbrtScratch, EqualAreaEnvironmentBecomesLatLong) {
  // An 8 x 8 equal-area map: red on the inner diamond (the +z hemisphere), blue outside.
  const int n = 8;
  Image img(n, n, {"R", "G", "B"});
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double u = 2.0 * (x + 0.5) / n - 1.0, v = 2.0 * (y + 0.5) / n - 1.0;
      const bool upper = std::abs(u) + std::abs(v) < 1.0;
      img.at(x, y, 0) = upper ? 1.0f : 0.0f;
      img.at(x, y, 1) = u > 0.0 ? 1.0f : 0.0f;  // and green where x > 0 (the map's u > 0)
      img.at(x, y, 2) = upper ? 0.0f : 1.0f;
    }
  writeImage(img, (mDir / "sky.exr").string());
  const SceneDesc d = loadPbrtScene(write("scene.pbrt",
                                          "WorldBegin\nRotate -90 1 0 0\nLightSource \"infinite\" \"string "
                                          "filename\" \"sky.exr\" \"float scale\" 2\n"));
  ASSERT_EQ(d.environment.type, EnvironmentType::Map);
  ASSERT_TRUE(d.environment.image);
  const EnvironmentImage& e = *d.environment.image;
  EXPECT_EQ(e.width, 2 * n);
  EXPECT_EQ(e.height, n);
  EXPECT_FLOAT_EQ(d.environment.scale, 2.0f);
  // Rotate -90 about x takes the light's +z to the world's +y (up).
  expectVec(transformDir(d.environment.toWorld, DVec3(0, 0, 1)), 0, 1, 0, 1e-12);
  int checked = 0;
  for (int j = 0; j < e.height; ++j)
    for (int i = 0; i < e.width; ++i) {
      // radray's lat-long direction of the pixel, in the map's frame.
      const double phi = 2 * kPiD * (i + 0.5) / e.width, theta = kPiD * (j + 0.5) / e.height;
      const double z = -std::sin(theta) * std::cos(phi);
      const double x = std::sin(theta) * std::sin(phi);
      const size_t k = (static_cast<size_t>(j) * e.width + i) * 3;
      if (std::abs(x) > 0.6) EXPECT_FLOAT_EQ(e.rgb[k + 1], x > 0 ? 1.0f : 0.0f) << i << "," << j;
      if (std::abs(z) < 0.6) continue;
      EXPECT_FLOAT_EQ(e.rgb[k], z > 0 ? 1.0f : 0.0f) << i << "," << j;
      EXPECT_FLOAT_EQ(e.rgb[k + 2], z > 0 ? 0.0f : 1.0f) << i << "," << j;
      ++checked;
    }
  EXPECT_GT(checked, 8);
}

TEST_F(PbrtScratch, UnusedAndUnmodelledParametersAreWarnings) {
  const SceneDesc d = loadPbrtScene(write("scene.pbrt",
                                          "Camera \"perspective\" \"float fovv\" 30\nWorldBegin\n"
                                          "Shape \"sphere\" \"float alpha\" 0.5\n"));
  ASSERT_EQ(d.warnings.size(), 2u);
  EXPECT_EQ(d.warnings[0].loc.str(), scenePath() + ":1:22");
  EXPECT_EQ(d.warnings[0].message, "unused parameter 'fovv' of Camera 'perspective' (ignored)");
  EXPECT_EQ(d.warnings[1].loc.str(), scenePath() + ":3:16");
  EXPECT_EQ(d.warnings[1].message, "Shape 'sphere': 'alpha' (cut-outs) is not modelled; the shape is opaque");
}

TEST_F(PbrtScratch, OrthographicAttributesMotionAndInterface) {
  write("part.pbrt", "Shape \"trianglemesh\" \"point3 P\" [ 0 0 0  1 0 0  0 1 0 ]\n");
  const SceneDesc d =
      loadPbrtScene(write("scene.pbrt",
                          "Camera \"orthographic\"\n"
                          "Film \"rgb\" \"integer xresolution\" 100 \"integer yresolution\" 200\n"
                          "WorldBegin\n"
                          "Attribute \"shape\" \"float radius\" 3\n"
                          "Shape \"sphere\"\n"  // radius from Attribute
                          "ActiveTransform EndTime\nTranslate 100 0 0\nActiveTransform All\n"
                          "Translate 0 0 2\nIdentity\nTranslate 0 0 1\n"  // Identity resets the CTM
                          "Import \"part.pbrt\"\n"
                          "Material \"interface\"\n"
                          "Shape \"sphere\"\n"  // a media boundary: not added
                          "Material \"coatedconductor\" \"float conductor.roughness\" 0.04\n"
                          "AttributeBegin\n"
                          "  AreaLightSource \"diffuse\" \"spectrum L\" [ 400 1  700 1 ]\n"
                          "  Shape \"disk\"\n"
                          "AttributeEnd\n"));
  EXPECT_EQ(d.camera.type, CameraType::Orthographic);
  EXPECT_DOUBLE_EQ(d.camera.orthoHeight, 4.0);  // [-1, 1] on the shorter (x) axis: height 2 x 200/100
  ASSERT_EQ(d.shapes.size(), 3u);
  EXPECT_NEAR(footprint(d.shapes[0]).hi.x, 3.0, 1e-6);
  expectVec(corner(d.shapes[1], 0, 1), 1, 0, 1);  // EndTime's Translate ignored, Identity honoured
  EXPECT_TRUE(hasWarning(d, "motion blur is not modelled"));
  EXPECT_TRUE(hasWarning(d, "shape with material 'interface'"));
  // coatedconductor: its conductor (copper by default), roughness 0.04 -> alpha 0.2
  const MaterialDesc& cc = materialOf(d, d.shapes[2]);
  EXPECT_EQ(cc.fresnel, FresnelModel::Conductor);
  EXPECT_NEAR(cc.roughness, 0.2f, 1e-6f);
  EXPECT_TRUE(hasWarning(d, "is approximated by its conductor alone"));
  // A flat sampled spectrum as an emitter: unit luminance, about white.
  ASSERT_TRUE(d.shapes[2].emission);
  EXPECT_NEAR(luminance(*d.shapes[2].emission), 1.0f, 1e-5f);
}

TEST_F(PbrtScratch, CylinderIsAnOpenTubeFacingOut) {
  const SceneDesc d = loadPbrtScene(write(
      "scene.pbrt", "WorldBegin\nShape \"cylinder\" \"float radius\" 2 \"float zmin\" 0 \"float zmax\" 3\n"));
  ASSERT_EQ(d.shapes.size(), 1u);
  const Footprint f = footprint(d.shapes[0]);
  expectVec(f.lo, -2, -2, 0, 1e-5);
  expectVec(f.hi, 2, 2, 3, 1e-5);
  EXPECT_NEAR(f.area, 2 * kPiD * 2 * 3, 0.01 * 2 * kPiD * 2 * 3);  // 64 segments
  // Every triangle's front faces away from the axis.
  const ShapeDesc& s = d.shapes[0];
  for (size_t t = 0; t < s.mesh->indices.size(); ++t) {
    const DVec3 a = corner(s, t, 0), b = corner(s, t, 1), c = corner(s, t, 2);
    const DVec3 centre = (a + b + c) / 3.0;
    EXPECT_GT(glm::dot(glm::cross(b - a, c - a), DVec3(centre.x, centre.y, 0.0)), 0.0) << t;
  }
}

TEST_F(PbrtScratch, RelativeNamesResolveAgainstTheMainFileFirst) {
  // parts/part.pbrt names "part2.pbrt": the main file's folder has one (a sphere of radius
  // 2), the including file's folder another (radius 5); pbrt's search directory wins.
  // "only_here.pbrt" exists beside the including file alone: the fallback finds it.
  fs::create_directories(mDir / "parts");
  write("parts/part.pbrt", "Include \"part2.pbrt\"\nInclude \"only_here.pbrt\"\n");
  write("part2.pbrt", "Shape \"sphere\" \"float radius\" 2\n");
  write("parts/part2.pbrt", "Shape \"sphere\" \"float radius\" 5\n");
  write("parts/only_here.pbrt", "Shape \"sphere\" \"float radius\" 7\n");
  const SceneDesc d = loadPbrtScene(write("scene.pbrt", "WorldBegin\nInclude \"parts/part.pbrt\"\n"));
  ASSERT_EQ(d.shapes.size(), 2u);
  EXPECT_NEAR(footprint(d.shapes[0]).hi.x, 2.0, 1e-5);
  EXPECT_NEAR(footprint(d.shapes[1]).hi.x, 7.0, 1e-5);
  EXPECT_EQ(d.shapes[1].loc.str(), (mDir / "parts" / "only_here.pbrt").string() + ":1:1");
}

TEST_F(PbrtScratch, PbrtV3SpectralScaleIsAColour) {
  const SceneDesc d = loadPbrtScene(write(
      "scene.pbrt", "WorldBegin\nLightSource \"point\" \"rgb I\" [ 2 2 2 ] \"rgb scale\" [ 1 0.5 0.25 ]\n"));
  ASSERT_EQ(d.lights.size(), 1u);
  expectRgb(d.lights[0].intensity, 2.0f, 1.0f, 0.5f);
  EXPECT_TRUE(hasWarning(d, "pbrt-v3's spectral 'scale' of LightSource 'point' is read as a colour"));
}

TEST_F(PbrtScratch, LatLongEnvironmentIsResampled) {
  // A 2:1 map, pbrt-v3's lat-long: the top half (theta < 90 degrees from +z) red.
  Image img(8, 4, {"R", "G", "B"});
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 8; ++x) img.at(x, y, y < 2 ? 0 : 2) = 1.0f;
  writeImage(img, (mDir / "sky.exr").string());
  const SceneDesc d = loadPbrtScene(
      write("scene.pbrt", "WorldBegin\nLightSource \"infinite\" \"string filename\" \"sky.exr\"\n"));
  ASSERT_TRUE(d.environment.image);
  EXPECT_EQ(d.environment.image->width, 8);
  EXPECT_TRUE(hasWarning(d, "read as pbrt-v3's lat-long map"));
  const EnvironmentImage& e = *d.environment.image;
  // radray's row 0 looks along the map frame's +y; its middle column along +z at the
  // equator rows. Check a pixel whose direction has z = -sin(theta) cos(phi) near 1.
  const int i = e.width / 2, j = e.height / 2;  // phi ~ pi: d ~ (0, 0, +1) -> red
  const size_t k = (static_cast<size_t>(j) * e.width + i) * 3;
  EXPECT_GT(e.rgb[k], 0.5f);
}

// ------------------------------------------------------------------------------------
// Malformed input: exact message and location

TEST_F(PbrtScratch, BadFiles) {
  struct Case {
    const char* text;
    std::string error;  // after "<path>:"
  };
  const std::string w = "WorldBegin\n";
  const Case cases[] = {
      {"Shap \"sphere\"\n",
       "1:1: error: unknown directive 'Shap'; valid directives: Accelerator, ActiveTransform, "
       "AreaLightSource, Attribute, "
       "AttributeBegin, AttributeEnd, Camera, ColorSpace, ConcatTransform, CoordSysTransform, "
       "CoordinateSystem, Film, Identity, "
       "Import, Include, Integrator, LightSource, LookAt, MakeNamedMaterial, MakeNamedMedium, Material, "
       "MediumInterface, "
       "NamedMaterial, ObjectBegin, ObjectEnd, ObjectInstance, Option, PixelFilter, ReverseOrientation, "
       "Rotate, Sampler, Scale, "
       "Shape, Texture, Transform, TransformBegin, TransformEnd, TransformTimes, Translate, WorldBegin, "
       "WorldEnd"},
      {"WorldBegin\nShape \"cube\"\n",
       "2:7: error: unknown shape 'cube'; valid shapes: bilinearmesh, curve, cylinder, disk, loopsubdiv, "
       "plymesh, sphere, "
       "trianglemesh"},
      {"WorldBegin\nMaterial \"plastic\"\n",
       "2:10: error: unknown material 'plastic'; valid materials: coatedconductor, coateddiffuse, conductor, "
       "dielectric, "
       "diffuse, diffusetransmission, hair, interface, measured, mix, none, subsurface, thindielectric"},
      {"WorldBegin\nLightSource \"sun\"\n",
       "2:13: error: unknown light 'sun'; valid lights: distant, goniometric, infinite, point, projection, "
       "spot"},
      {"Camera \"fisheye\"\n",
       "1:8: error: unknown camera 'fisheye'; valid cameras: orthographic, perspective, realistic, "
       "spherical"},
      {"Camera \"perspective\" \"float fov\" [ 45\n",
       "2:1: error: parameter 'fov' of Camera: expected ']', got the end of the file"},
      {"Camera \"perspective\" \"float fov\" \"wide\"\n",
       "1:34: error: parameter 'fov' of Camera: expected a number, got the string 'wide'"},
      {"Camera \"perspective\" \"float fov\" 1e999\n",
       "1:34: error: parameter 'fov' of Camera: '1e999' is not a finite number"},
      {"Camera \"perspective\" \"float\" 45\n",
       "1:22: error: malformed parameter declaration 'float' (expected \"type name\")"},
      {"Camera \"perspective\" \"real fov\" 45\n",
       "1:22: error: unknown parameter type 'real' in 'real fov'; valid types: blackbody, bool, color, "
       "float, integer, normal, "
       "normal3, point, point2, point3, rgb, spectrum, string, texture, vector, vector2, vector3"},
      {"Camera \"perspective\" \"float fov\" 45 \"float fov\" 30\n",
       "1:37: error: parameter 'fov' of Camera is given twice (first at <path>:1:22)"},
      {"Camera \"perspective\" \"string fov\" \"45\"\n",
       "1:22: error: parameter 'fov' of Camera 'perspective' must be of type 'float' or 'integer', not "
       "'string'"},
      {"Camera \"perspective\" \"float fov\" 200\n",
       "1:34: error: parameter 'fov' of Camera 'perspective' must be in (0, 180) degrees, got 200"},
      {"Film \"rgb\" \"integer xresolution\" 1.5\n",
       "1:34: error: parameter 'xresolution' of Film 'rgb' must be an integer, got 1.5"},
      {"Translate 1 2\nWorldBegin\n", "2:1: error: Translate needs 3 numbers, got 2 before 'WorldBegin'"},
      {"Camera \"perspective\" \"float fov\" 45 WorldBegin\n\"oops\"\n",
       "2:1: error: expected a directive, got a string 'oops'"},
      {"Camera \"perspec\n", "1:8: error: newline in string (a string ends on its line)"},
      {"WorldBegin\nAttributeEnd\n", "2:1: error: AttributeEnd without a matching AttributeBegin"},
      {"WorldBegin\nAttributeBegin\nTransformEnd\n",
       "3:1: error: TransformEnd closes the AttributeBegin at <path>:2:1"},
      {"WorldBegin\nCamera \"perspective\"\n", "2:1: error: Camera must come before WorldBegin"},
      {"Shape \"sphere\"\n", "1:1: error: Shape must come after WorldBegin"},
      {"WorldBegin\nNamedMaterial \"nope\"\nShape \"sphere\"\n",
       "3:1: error: unknown named material 'nope'; defined: (none)"},
      {"WorldBegin\nObjectInstance \"nope\"\n",
       "2:16: error: unknown object 'nope'; defined objects: (none)"},
      {"WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 3]\n",
       "2:71: error: parameter 'indices' of Shape 'trianglemesh': index 3 is out of range (3 vertices)"},
      {"WorldBegin\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0]\n",
       "2:33: error: parameter 'P' of Shape 'trianglemesh' needs a multiple of 3 numbers, got 5"},
      {"WorldBegin\nShape \"plymesh\" \"string filename\" \"missing.ply\"\n",
       "2:35: error: mesh file 'missing.ply' not found"},
      {"WorldBegin\nInclude \"missing.pbrt\"\n", "2:9: error: included file 'missing.pbrt' not found"},
      {"WorldBegin\nInclude \"scene.pbrt\"\n",
       "2:9: error: include cycle: 'scene.pbrt' is already being read"},
      {"WorldBegin\nMaterial \"conductor\" \"spectrum eta\" \"metal-Zz-eta\"\nShape \"sphere\"\n",
       "2:37: error: unknown spectrum 'metal-Zz-eta' (not a file either); named spectra radray knows: "
       "glass-BAF10, glass-BK7, "
       "glass-F10, glass-F11, glass-F5, glass-FK51A, glass-LASF9, metal-Ag-eta, metal-Ag-k, metal-Al-eta, "
       "metal-Al-k, "
       "metal-Au-eta, metal-Au-k, metal-Cu-eta, metal-Cu-k, stdillum-A, stdillum-D65"},
      {"WorldBegin\nMaterial \"diffuse\" \"texture reflectance\" \"nope\"\nShape \"sphere\"\n",
       "2:42: error: unknown spectrum texture 'nope'; defined: (none)"},
      {"WorldBegin\nAreaLightSource \"spot\"\n",
       "2:17: error: unknown area light 'spot'; valid area lights: diffuse"},
      {"WorldBegin\nLightSource \"spot\" \"float coneangle\" 0\n",
       "2:38: error: parameter 'coneangle' of LightSource 'spot' must be in (0, 180] degrees, got 0"},
      {"LookAt 0 0 0  0 0 0  0 1 0\n",
       "1:1: error: LookAt is degenerate: the eye equals the point looked at, or up is parallel to the view"},
      {"WorldBegin\nObjectBegin \"a\"\n", "2:1: error: ObjectBegin 'a' has no ObjectEnd"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text);
    std::string expected = scenePath() + ":" + c.error;
    for (size_t at; (at = expected.find("<path>")) != std::string::npos;)
      expected.replace(at, 6, scenePath());
    EXPECT_EQ(errorOf(c.text), expected);
  }
}

TEST(PbrtErrors, MissingFile) {
  try {
    loadScene(kData + "nope.pbrt");
    FAIL() << "loaded";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()), kData + "nope.pbrt: error: cannot read scene file");
  }
}

}  // namespace
}  // namespace radray
