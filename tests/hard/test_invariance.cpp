// Scene-perturbation properties (issue 16): a shipped scene, changed in a way that does
// not change the light (the whole scene scaled by 1e-4 and 1e5, moved by 1e4 units, a
// face duplicated in place, every triangle cut in four or into a fan of slivers),
// renders the unperturbed image with every method at the same settings. The scenes
// are loaded once and perturbed in memory (renderSceneDesc), so the loaders are not
// what is tested here. The bound is relMSE 1e-3 over the sampling noise, which is
// measured as the relMSE between two seeds of the unperturbed scene (a perturbation
// that changes which triangles a lamp sample lands on decorrelates the samples).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <functional>
#include <glm/gtc/matrix_transform.hpp>
#include <memory>
#include <string>
#include <vector>

#include "core/metrics.h"
#include "core/scene_desc.h"
#include "core/tri_mesh.h"
#include "integrate/pipeline_internal.h"
#include "radray/radray.h"
#include "raytrace/prepared_scene.h"

namespace radray {
namespace {

const std::string kScenes = std::string(RADRAY_SOURCE_DIR) + "/scenes/";

/// Applies `m` (a similarity: uniform scale s and a translation) to everything placed
/// in the world, and scales point and spot intensities by s^2 so that irradiance, and
/// so the image, stays the same.
void placeWorld(SceneDesc& d, const DMat4& m, double s) {
  for (ShapeDesc& sh : d.shapes) sh.toWorld = m * sh.toWorld;
  // The camera stays rigid: its frame's axes keep unit length, its position moves.
  d.camera.toWorld = m * d.camera.toWorld * glm::scale(DMat4(1.0), DVec3(1.0 / s));
  d.camera.orthoHeight *= s;
  d.camera.nearClip *= s;
  for (LightDesc& l : d.lights) {
    l.position = DVec3(m * glm::dvec4(l.position, 1.0));
    l.intensity *= static_cast<float>(s * s);
  }
}

/// Every triangle of every shape replaced by the triangles `bary` cuts it into (three
/// barycentric corners each; positions, normals and uvs
/// interpolated linearly, so the surface and its shading are the same).
void retriangulate(SceneDesc& d, const std::vector<glm::dvec3>& bary) {
  for (ShapeDesc& sh : d.shapes) {
    const TriMesh& in = *sh.mesh;
    auto out = std::make_shared<TriMesh>();
    for (const UVec3& t : in.indices) {
      for (size_t k = 0; k < bary.size(); ++k) {
        const glm::dvec3& b = bary[k];
        Vec3 p(0.0f), n(0.0f);
        Vec2 uv(0.0f);
        for (int c = 0; c < 3; ++c) {
          p += static_cast<float>(b[c]) * in.positions[t[c]];
          if (in.hasNormals()) n += static_cast<float>(b[c]) * in.normals[t[c]];
          if (in.hasUvs()) uv += static_cast<float>(b[c]) * in.uvs[t[c]];
        }
        out->positions.push_back(p);
        if (in.hasNormals()) out->normals.push_back(glm::normalize(n));
        if (in.hasUvs()) out->uvs.push_back(uv);
        if (k % 3 == 2) {
          const uint32_t base = static_cast<uint32_t>(out->positions.size()) - 3;
          out->indices.push_back(UVec3(base, base + 1, base + 2));
        }
      }
    }
    sh.mesh = out;
  }
}

/// Midpoint split: four triangles a triangle.
std::vector<glm::dvec3> gridSplit() {
  const glm::dvec3 a(1, 0, 0), b(0, 1, 0), c(0, 0, 1), ab = 0.5 * (a + b), bc = 0.5 * (b + c),
                                                       ca = 0.5 * (c + a);
  return {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca};
}

/// A fan of eight slivers from the first corner to points along the opposite edge.
std::vector<glm::dvec3> sliverFan() {
  std::vector<glm::dvec3> v;
  const int k = 8;
  for (int i = 0; i < k; ++i) {
    const double t0 = double(i) / k, t1 = double(i + 1) / k;
    v.push_back({1, 0, 0});
    v.push_back({0, 1 - t0, t0});
    v.push_back({0, 1 - t1, t1});
  }
  return v;
}

/// The first triangle of the first shape again, as a shape of its own.
void duplicateFace(SceneDesc& d) {
  ShapeDesc copy = d.shapes.front();
  const TriMesh& in = *copy.mesh;
  auto one = std::make_shared<TriMesh>();
  const UVec3 t = in.indices.front();
  for (int c = 0; c < 3; ++c) {
    one->positions.push_back(in.positions[t[c]]);
    if (in.hasNormals()) one->normals.push_back(in.normals[t[c]]);
    if (in.hasUvs()) one->uvs.push_back(in.uvs[t[c]]);
  }
  one->indices.push_back(UVec3(0, 1, 2));
  copy.mesh = one;
  copy.id += "_copy";
  d.shapes.push_back(copy);
}

struct Perturbation {
  std::string name;
  std::function<void(SceneDesc&)> apply;
};

const std::vector<Perturbation>& perturbations() {
  static const std::vector<Perturbation> all = {
      {"scale 1e-4", [](SceneDesc& d) { placeWorld(d, glm::scale(DMat4(1.0), DVec3(1e-4)), 1e-4); }},
      {"scale 1e5", [](SceneDesc& d) { placeWorld(d, glm::scale(DMat4(1.0), DVec3(1e5)), 1e5); }},
      {"translate 1e4",
       [](SceneDesc& d) { placeWorld(d, glm::translate(DMat4(1.0), DVec3(1e4, -1e4, 1e4)), 1.0); }},
      {"duplicate face", duplicateFace},
      {"grid split", [](SceneDesc& d) { retriangulate(d, gridSplit()); }},
      {"sliver fan", [](SceneDesc& d) { retriangulate(d, sliverFan()); }},
  };
  return all;
}

RenderOptions options(const std::string& method, uint64_t seed) {
  RenderOptions o;
  o.method = method;
  o.width = 24;
  o.height = 24;
  o.spp = method == "path" ? 64 : 8;
  o.seed = seed;
  o.threads = 2;
  return o;
}

/// Renders the scene and each perturbation of it with `method`; checks each within the
/// bound except those listed in `gaps` (measured and printed, not asserted: the open
/// items of docs/hard-cases.md).
void expectInvariant(const std::string& scene, const std::string& method,
                     const std::vector<std::string>& gaps = {}) {
  const SceneDesc base = loadScene(kScenes + scene);
  const Image ref = renderSceneDesc(base, scene, options(method, 1)).image;
  const double noise = relMse(renderSceneDesc(base, scene, options(method, 2)).image, ref);
  for (const Perturbation& p : perturbations()) {
    SceneDesc d = base;
    p.apply(d);
    const Image img = renderSceneDesc(d, scene, options(method, 1)).image;
    const double e = relMse(img, ref);
    const bool gap = std::find(gaps.begin(), gaps.end(), p.name) != gaps.end();
    std::printf("[measured] %s %s %s: relMSE %.3g (noise between seeds %.3g)%s\n", scene.c_str(),
                method.c_str(), p.name.c_str(), e, noise, gap ? " [open: docs/hard-cases.md]" : "");
    if (!gap) EXPECT_LE(e, 1e-3 + noise) << scene << " " << method << " " << p.name;
  }
}

// The Cornell box (Mitsuba XML: rectangles, cubes, a quad lamp).
TEST(Invariance, CornellBoxWhitted) { expectInvariant("cornell-box/scene.xml", "whitted"); }
TEST(Invariance, CornellBoxPath) { expectInvariant("cornell-box/scene.xml", "path"); }
// Re-triangulation (issue 16): the link bound is per link, and a lamp in many pieces gave
// each receiver one link per piece, each under it, where the uncut lamp's one link
// refined the receiver: sliver fan 1.9e-3 (hybrid) and 0.14 (radiosity). The lamp's
// straight light is now sampled into the elements' source terms (RadiosityOptions::
// sampleAreaLamps), so the receivers' refinement no longer depends on its cut: measured
// at 24 x 24 grid split 1.7e-4 and 2.5e-4, sliver fan 7.7e-4 and 9.1e-4, noise 5e-4.
TEST(Invariance, CornellBoxHybrid) { expectInvariant("cornell-box/scene.xml", "hybrid"); }
TEST(Invariance, CornellBoxRadiosity) { expectInvariant("cornell-box/scene.xml", "radiosity"); }
// The window room (JSON: a sky through a window, a sun). Moved by 1e4 units, before the
// prepared scene was re-centred (PreparedScene::origin), its floats held positions to
// about 1 mm and the image changed by relMSE 3.7e-3 (hybrid) and 7.9e-3 (path).
TEST(Invariance, WindowRoomHybrid) { expectInvariant("window-room/scene.json", "hybrid"); }
TEST(Invariance, WindowRoomPath) { expectInvariant("window-room/scene.json", "path"); }

double meanRgb(const Image& im) {
  double sum = 0.0;
  for (int y = 0; y < im.height(); ++y)
    for (int x = 0; x < im.width(); ++x)
      for (int c = 0; c < 3; ++c) sum += im.at(x, y, c);
  return sum / (3.0 * im.width() * im.height());
}

/// The Cornell box's lamp (shape "Light", a rectangle: [-1, 1]^2 in its own frame) cut
/// into `n` x `n` squares of two triangles, or into 2 `n` slivers (n strips of two).
void cutLamp(SceneDesc& d, int n, bool strips) {
  for (ShapeDesc& sh : d.shapes) {
    if (sh.id != "Light") continue;
    auto out = std::make_shared<TriMesh>();
    auto corner = [](double u, double v) { return Vec3(float(2 * u - 1), float(2 * v - 1), 0.0f); };
    auto quad = [&](double u0, double u1, double v0, double v1) {
      const uint32_t b = static_cast<uint32_t>(out->positions.size());
      for (const Vec3& p : {corner(u0, v0), corner(u1, v0), corner(u1, v1), corner(u0, v1)}) {
        out->positions.push_back(p);
        out->normals.push_back(Vec3(0, 0, 1));
        out->uvs.push_back(Vec2(0.5f * (p.x + 1), 0.5f * (p.y + 1)));
      }
      out->indices.push_back(UVec3(b, b + 1, b + 2));
      out->indices.push_back(UVec3(b, b + 2, b + 3));
    };
    for (int i = 0; i < n; ++i)
      if (strips)
        quad(double(i) / n, double(i + 1) / n, 0.0, 1.0);
      else
        for (int j = 0; j < n; ++j) quad(double(i) / n, double(i + 1) / n, double(j) / n, double(j + 1) / n);
    sh.type = ShapeType::Mesh;
    sh.mesh = out;
  }
}

// Issue 16, "a lamp cut into many triangles": the Cornell box's lamp as a 16 x 16 grid
// (512 triangles) or as 200 slivers (aspect 100), hybrid at 64 x 64, against the one-quad
// lamp at the same settings. Through the links the hybrid was 1.5 % / 2.5 % brighter at
// 128 x 128 (relMSE 2.2e-3 / 3.4e-3, seeds 7.5e-5 apart); with the lamp sampled into the
// source terms the solve's receivers no longer depend on the cut.
TEST(Invariance, TheCornellBoxsLampCutIntoAGridOrSliversRendersAsTheQuad) {
  const std::string scene = "cornell-box/scene.xml";
  const SceneDesc base = loadScene(kScenes + scene);
  for (const int vertexGather : {-1, 0}) {
    auto opts = [&](uint64_t seed) {
      RenderOptions o = options("hybrid", seed);
      o.width = o.height = 64;
      o.spp = 16;
      o.vertexGather = vertexGather;
      return o;
    };
    const Image ref = renderSceneDesc(base, scene, opts(1)).image;
    const double noise = relMse(renderSceneDesc(base, scene, opts(2)).image, ref);
    const double refMean = meanRgb(ref);
    for (const bool strips : {false, true}) {
      SceneDesc d = base;
      cutLamp(d, strips ? 100 : 16, strips);
      const Image img = renderSceneDesc(d, scene, opts(1)).image;
      const double e = relMse(img, ref);
      const double mean = meanRgb(img);
      std::printf(
          "[measured] Cornell lamp as %s, vertex gather %d: relMSE %.3g, mean %.4f of the quad's "
          "(noise between seeds %.3g)\n",
          strips ? "200 slivers" : "16 x 16 grid", vertexGather, e, mean / refMean, noise);
      EXPECT_LE(e, 1e-3 + noise) << (strips ? "slivers" : "grid") << " vertex gather " << vertexGather;
      EXPECT_NEAR(mean / refMean, 1.0, 0.005)
          << (strips ? "slivers" : "grid") << " vertex gather " << vertexGather;
    }
  }
}

TEST(Invariance, AFarSceneIsPreparedRelativeToItsCentre) {
  // The window room moved by (1e4, -1e4, 1e4): prepared relative to its bounds' centre,
  // its vertices, lamps and camera are the unmoved scene's less that centre; the
  // unmoved room (near the origin) keeps the world's coordinates exactly.
  const SceneDesc base = loadScene(kScenes + "window-room/scene.json");
  const auto near = prepareScene(base);
  EXPECT_EQ(near->origin, DVec3(0.0));
  SceneDesc moved = base;
  const DVec3 t(1e4, -1e4, 1e4);
  placeWorld(moved, glm::translate(DMat4(1.0), t), 1.0);
  const auto far = prepareScene(moved);
  const DVec3 centre = 0.5 * (DVec3(near->boundsMin) + DVec3(near->boundsMax)) + t;
  EXPECT_NEAR(glm::length(far->origin - centre), 0.0, 1e-9);
  const double size = glm::length(DVec3(near->boundsMax) - DVec3(near->boundsMin));
  ASSERT_EQ(far->shapes.size(), near->shapes.size());
  double worst = 0.0;
  for (size_t s = 0; s < near->shapes.size(); ++s)
    for (size_t v = 0; v < near->shapes[s].positions.size(); ++v)
      worst = std::max(worst, glm::length(DVec3(far->shapes[s].positions[v]) + far->origin - t -
                                          DVec3(near->shapes[s].positions[v])));
  // Float rounding at the room's own size (about 10 units), not at 1e4.
  EXPECT_LE(worst, 1e-6 * size);
  const DVec3 eyeNear = transformPoint(near->cameraDesc.toWorld, DVec3(0.0));
  const DVec3 eyeFar = transformPoint(far->cameraDesc.toWorld, DVec3(0.0)) + far->origin - t;
  EXPECT_LE(glm::length(eyeFar - eyeNear), 1e-9 * size);
}

}  // namespace
}  // namespace radray
