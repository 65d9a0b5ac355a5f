// Lamps seen whole or past a few blockers (integrate/lamp_visibility.h): the shaft test
// never drops a blocker, and the clipped closed form is the exact irradiance.
#include <gtest/gtest.h>

#include <cmath>

#include "../raytrace/scene_builder.h"
#include "integrate/hybrid.h"
#include "integrate/lamp_visibility.h"
#include "radiosity/radiosity.h"
#include "raytrace/lights.h"
#include "raytrace/sampling.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;
constexpr float kLe = 5.0f;  // the lamp's radiance

/// Form factor from a differential area at a corner below a parallel a x b rectangle at height c.
double cornerFormFactor(double a, double b, double c) {
  const double A = a / c, B = b / c;
  const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPiD);
}
/// ... below a parallel axis-aligned rectangle [x0, x1] x [y0, y1] (relative to the point), by
/// inclusion and exclusion of corner rectangles.
double rectFormFactor(double x0, double x1, double y0, double y1, double c) {
  if (!(x1 > x0) || !(y1 > y0)) return 0.0;
  auto g = [&](double a, double b) {
    const double s = (a < 0 ? -1.0 : 1.0) * (b < 0 ? -1.0 : 1.0);
    return s * cornerFormFactor(std::abs(a), std::abs(b), c);
  };
  return g(x1, y1) - g(x0, y1) - g(x1, y0) + g(x0, y0);
}

/// A 3 x 3 floor at z = 0 (facing +z), a 1 x 1 lamp at z = 2 facing down, and, unless
/// `occluders` is empty, those shapes between them.
struct LampScene {
  std::unique_ptr<PreparedScene> scene;
  std::unique_ptr<RadiositySolution> solution;
  uint32_t floor = 0;
};

LampScene makeLampScene(const std::function<void(SceneDesc&, int)>& addOccluders, int elements = 600) {
  SceneDesc d;
  const int grey = test::addMaterial(d, "grey", Rgb(0.5f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(1.5, 1.5, 1), grey);
  auto& lamp = test::addShape(d, "lamp", makeRectangle(),
                              test::translateMatrix(0, 0, 2) * test::scaleMatrix(0.5, 0.5, 1), grey);
  lamp.flipNormals = true;
  lamp.emission = Rgb(kLe);
  addOccluders(d, grey);
  d.camera.toWorld = lookAtMatrix(DVec3(0, -3, 1), DVec3(0, 0, 0.5), DVec3(0, 0, 1));
  d.film.width = d.film.height = 16;
  LampScene s;
  s.scene = prepareScene(d);
  RadiosityOptions o;
  o.elementBudget = elements;
  RunStats stats;
  s.solution = solveRadiosity(*s.scene, o, nullptr, stats);
  Accel::prepareThread();
  return s;
}

/// The irradiance at p (facing +z) from the lamp (the square [-0.5, 0.5]^2 at z = 2) by
/// the midpoint rule on a grid x grid lattice of it, one Embree shadow ray each: the
/// reference the closed form must meet.
double shadowRayIrradiance(const PreparedScene& scene, const Vec3& p, int grid) {
  SurfacePoint sp;
  sp.p = p;
  sp.pError = Vec3(1e-6f);  // the shadow rays start off the floor
  sp.ng = sp.ns = Vec3(0, 0, 1);
  double sum = 0.0;
  for (int i = 0; i < grid; ++i)
    for (int j = 0; j < grid; ++j) {
      const Vec3 y(-0.5f + (i + 0.5f) / grid, -0.5f + (j + 0.5f) / grid, 2.0f);
      const Vec3 d = y - p;
      const double d2 = glm::dot(d, d), c = d.z / std::sqrt(d2);  // cos at p and at the lamp alike
      if (!scene.accel->occluded(spawnRayTo(sp, y, Vec3(0, 0, -1)))) sum += c * c / d2;
    }
  return kLe * sum / (double(grid) * grid);
}

struct FloorPoint {
  Vec3 p;
  int32_t leaf;
};
FloorPoint floorPoint(const LampScene& s, Pcg32& rng) {
  const Hit h = test::randomHit(*s.scene, s.floor, rng);
  const SurfacePoint sp = s.scene->surfacePoint(h);
  return {sp.p, s.solution->mesh().locate(h.shape, h.prim, Vec2(h.b1, h.b2))};
}

/// The floor leaf containing p.
int32_t leafAt(const LampScene& s, const Vec3& p) {
  const ElementMesh& mesh = s.solution->mesh();
  for (uint32_t prim = 0; prim < s.scene->shapes[s.floor].indices.size(); ++prim) {
    const Vec2 b = mesh.baryOf(s.floor, prim, p);
    if (b.x >= 0.0f && b.y >= 0.0f && b.x + b.y <= 1.0f) return mesh.locate(s.floor, prim, b);
  }
  return kNoNode;
}

TEST(LampVisibility, TheFastAtan2IsLibmsToTheLastBits) {
  // Over sines and cosines from 1e-8 to 1 of either sign of the cosine, and the axes.
  Pcg32 rng(1, 3);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double s = rng.next1D() * std::pow(10.0, -8.0 * rng.next1D());
    const double c = (rng.next1D() - 0.5) * std::pow(10.0, -8.0 * rng.next1D());
    worst = std::max(worst, std::abs(atan2NonNegative(s, c) - std::atan2(s, c)));
  }
  EXPECT_LT(worst, 1e-15);
  EXPECT_EQ(atan2NonNegative(0.0, 1.0), 0.0);
  EXPECT_NEAR(atan2NonNegative(1.0, 0.0), kPiD / 2, 1e-16);
  EXPECT_NEAR(atan2NonNegative(1e-300, -1.0), kPiD, 1e-15);
}

TEST(LampVisibility, TheWholeLampIsLambertsFormulaAndTheCornerFormula) {
  const LampScene s = makeLampScene([](SceneDesc&, int) {});
  const LampVisibility lv(*s.scene, *s.solution);
  ASSERT_TRUE(lv.closedForm(0));
  Pcg32 rng(7, 1);
  for (int i = 0; i < 200; ++i) {
    const FloorPoint fp = floorPoint(s, rng);
    ASSERT_EQ(lv.areaLampView(fp.leaf, 0, true), LampView::Exact) << i;
    EXPECT_EQ(lv.blockerCount(fp.leaf, 0, true), 0u);
    EXPECT_EQ(lv.areaLampView(fp.leaf, 0, false), LampView::Dark);  // the lamp is above the floor's front
    Rgb e;
    ASSERT_TRUE(lv.exactIrradiance(0, fp.leaf, true, fp.p, Vec3(0, 0, 1), Vec3(0, 0, 1), e));
    const double expected =
        kPiD * kLe * rectFormFactor(-0.5 - fp.p.x, 0.5 - fp.p.x, -0.5 - fp.p.y, 0.5 - fp.p.y, 2.0);
    EXPECT_NEAR(e.x, expected, 1e-5 * expected) << fp.p.x << " " << fp.p.y;
  }
  // A tilted normal: the lamp clipped to its horizon, as the samples see it.
  const Vec3 n = glm::normalize(Vec3(1, 0, 0.2f)), x(1.2f, 0.3f, 0.0f);
  const int32_t leaf = leafAt(s, x);
  ASSERT_NE(leaf, kNoNode);
  Rgb e;
  ASSERT_TRUE(lv.exactIrradiance(0, leaf, true, x, n, Vec3(0, 0, 1), e));
  SurfacePoint sp;
  sp.p = x;
  sp.ng = Vec3(0, 0, 1);
  sp.ns = n;
  double sum = 0.0;
  const int g = 256;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j) {
      LightSample ls;
      if (!sampleAreaLamp(*s.scene, s.scene->areaLights[0], sp, Vec2((i + 0.5f) / g, (j + 0.5f) / g),
                          LampSampling::Area, ls))
        continue;
      sum += double(ls.irradiance.x) * std::max(0.0f, glm::dot(n, ls.wi)) * (ls.wi.z > 0.0f);
    }
  const double mc = sum / (g * g);
  // Stratified 256 x 256 by area: measured |mc - exact| / exact 2e-5.
  EXPECT_NEAR(e.x, mc, 2e-4 * mc);
}

TEST(LampVisibility, AParallelOccludersShadowIsCutOutExactly) {
  // A 0.5 x 0.5 plate at z = 1 centred at (0.3, 0.1): from a floor point x it covers the
  // lamp's plane over the plate scaled by 2 about x, so the irradiance is the lamp's
  // rectangle minus its overlap with that one, in corner formulas.
  const LampScene s = makeLampScene([](SceneDesc& d, int m) {
    test::addShape(d, "plate", makeRectangle(),
                   test::translateMatrix(0.3, 0.1, 1) * test::scaleMatrix(0.25, 0.25, 1), m);
  });
  const LampVisibility lv(*s.scene, *s.solution);
  Pcg32 rng(3, 2);
  int exact = 0, blocked = 0, penumbra = 0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const FloorPoint fp = floorPoint(s, rng);
    if (lv.areaLampView(fp.leaf, 0, true) != LampView::Exact) continue;
    ++exact;
    blocked += lv.blockerCount(fp.leaf, 0, true) > 0;
    Rgb e;
    ASSERT_TRUE(lv.exactIrradiance(0, fp.leaf, true, fp.p, Vec3(0, 0, 1), Vec3(0, 0, 1), e));
    const double px = fp.p.x, py = fp.p.y;
    const double sx0 = px + 2 * (0.05 - px), sx1 = px + 2 * (0.55 - px);
    const double sy0 = py + 2 * (-0.15 - py), sy1 = py + 2 * (0.35 - py);
    const double ox0 = std::max(-0.5, sx0), ox1 = std::min(0.5, sx1);
    const double oy0 = std::max(-0.5, sy0), oy1 = std::min(0.5, sy1);
    const double whole = rectFormFactor(-0.5 - px, 0.5 - px, -0.5 - py, 0.5 - py, 2.0);
    const double hidden = rectFormFactor(ox0 - px, ox1 - px, oy0 - py, oy1 - py, 2.0);
    const double expected = kPiD * kLe * (whole - hidden);
    penumbra += hidden > 0.0 && hidden < whole;
    EXPECT_NEAR(e.x, expected, 1e-5 * kPiD * kLe * whole) << px << " " << py;
  }
  // Every floor element side sees the lamp: none straddles it, no shaft is crowded.
  EXPECT_EQ(exact, n);
  EXPECT_GT(blocked, n / 4);
  EXPECT_GT(penumbra, n / 10);
  EXPECT_GT(lv.stats().whole, 0u);
}

TEST(LampVisibility, TheShaftTestNeverDropsABlockerAmongRandomTriangles) {
  // 40 random triangles between the floor and the lamp; at a random point of every floor
  // element that is not Sampled, the clipped closed form against 128 x 128 shadow rays
  // to the lamp (with no blockers it is the whole lamp's: the rays must agree too).
  for (uint64_t seed : {1u, 2u, 3u}) {
    const LampScene s = makeLampScene(
        [seed](SceneDesc& d, int m) {
          Pcg32 rng(seed, 9);
          for (int k = 0; k < 40; ++k) {
            TriMesh t;
            const Vec3 c(rng.next1D() * 2.4f - 1.2f, rng.next1D() * 2.4f - 1.2f, 0.2f + rng.next1D() * 1.6f);
            for (int v = 0; v < 3; ++v)
              t.positions.push_back(
                  c + 0.25f * Vec3(rng.next1D() - 0.5f, rng.next1D() - 0.5f, rng.next1D() - 0.5f));
            t.indices.push_back(UVec3(0, 1, 2));
            test::addShape(d, "tri" + std::to_string(k), std::move(t), DMat4(1.0), m);
          }
        },
        300);
    const LampVisibility lv(*s.scene, *s.solution);
    Pcg32 rng(seed, 4);
    int checked = 0;
    double worst = 0.0;
    for (int32_t leaf : s.solution->leaves()) {
      const ElementNode& el = s.solution->mesh().node(leaf);
      if (el.shape != s.floor || lv.areaLampView(leaf, 0, true) != LampView::Exact) continue;
      {
        float a = rng.next1D(), b = rng.next1D();
        if (a + b > 1.0f) a = 1.0f - a, b = 1.0f - b;
        const Vec3 p = el.p[0] + a * (el.p[1] - el.p[0]) + b * (el.p[2] - el.p[0]);
        Rgb e;
        ASSERT_TRUE(lv.exactIrradiance(0, leaf, true, p, Vec3(0, 0, 1), Vec3(0, 0, 1), e));
        const double full = kPiD * kLe * rectFormFactor(-0.5 - p.x, 0.5 - p.x, -0.5 - p.y, 0.5 - p.y, 2.0);
        const double mc = shadowRayIrradiance(*s.scene, p, 128);
        worst = std::max(worst, std::abs(e.x - mc) / full);
        ++checked;
      }
    }
    // 128 x 128 shadow rays: measured worst |exact - rays| 1.4e-3 of the unoccluded
    // irradiance over 1024 such points (512 x 512 rays: 1e-4); a dropped blocker costs
    // its whole shadow.
    EXPECT_LT(worst, 5e-3) << "seed " << seed;
    EXPECT_GT(checked, 100) << "seed " << seed;
  }
}

TEST(LampVisibility, AClosedBoxsFarFacesAreLeftOutOnlyOutsideIt) {
  // A closed box floating between the floor and the lamp and one standing on the floor:
  // outside them, their faces turned away from a point are left out of its clipping (the
  // near ones block the same rays), and the light still meets 128 x 128 shadow rays;
  // under the standing box (inside it) nothing is left out, and the floor is dark.
  const LampScene s = makeLampScene([](SceneDesc& d, int m) {
    // Turned about z, so that their shadows' edges cross the reference's lattice of lamp
    // points (edges along it leave the midpoint rule a half row of error).
    test::addShape(d, "floating", makeBox(),
                   test::translateMatrix(0.35, 0.2, 1.1) * glm::rotate(DMat4(1.0), 0.5, DVec3(0, 0, 1)) *
                       test::scaleMatrix(0.2, 0.15, 0.1),
                   m);
    test::addShape(d, "standing", makeBox(),
                   test::translateMatrix(-0.6, -0.5, 0.3) * glm::rotate(DMat4(1.0), 0.3, DVec3(0, 0, 1)) *
                       test::scaleMatrix(0.2, 0.2, 0.3),
                   m);
  });
  const LampVisibility lv(*s.scene, *s.solution);
  Pcg32 rng(8, 8);
  int outside = 0, under = 0;
  double worst = 0.0;
  for (int32_t leaf : s.solution->leaves()) {
    const ElementNode& el = s.solution->mesh().node(leaf);
    if (el.shape != s.floor || lv.areaLampView(leaf, 0, true) != LampView::Exact) continue;
    if (lv.blockerCount(leaf, 0, true) == 0) continue;
    float a = rng.next1D(), b = rng.next1D();
    if (a + b > 1.0f) a = 1.0f - a, b = 1.0f - b;
    const Vec3 p = el.p[0] + a * (el.p[1] - el.p[0]) + b * (el.p[2] - el.p[0]);
    Rgb e;
    ASSERT_TRUE(lv.exactIrradiance(0, leaf, true, p, Vec3(0, 0, 1), Vec3(0, 0, 1), e));
    const double c = std::cos(0.3), sn = std::sin(0.3), dx = p.x + 0.6, dy = p.y + 0.5;
    const bool inside = std::abs(c * dx + sn * dy) < 0.2 && std::abs(-sn * dx + c * dy) < 0.2;
    if (inside) {
      ++under;
      EXPECT_EQ(e.x, 0.0f) << p.x << " " << p.y;
      continue;
    }
    ++outside;
    const double full = kPiD * kLe * rectFormFactor(-0.5 - p.x, 0.5 - p.x, -0.5 - p.y, 0.5 - p.y, 2.0);
    worst = std::max(worst, std::abs(e.x - shadowRayIrradiance(*s.scene, p, 128)) / full);
  }
  EXPECT_GT(outside, 50);
  EXPECT_GT(under, 4);
  EXPECT_LT(worst, 5e-3);  // as for the random triangles: 128 x 128 rays' own error
}

TEST(LampVisibility, AWallTouchingTheFloorIsNoBlocker) {
  // Walls standing on the floor's edges touch the shafts of the elements along them only
  // on the boundary: every floor element still sees the whole lamp.
  const LampScene s = makeLampScene([](SceneDesc& d, int m) {
    const double r = kPiD / 2;
    test::addShape(d, "wall_x", makeRectangle(),
                   test::translateMatrix(1.5, 0, 1) * glm::rotate(DMat4(1.0), -r, DVec3(0, 1, 0)) *
                       test::scaleMatrix(1, 1.5, 1),
                   m);
    test::addShape(d, "wall_y", makeRectangle(),
                   test::translateMatrix(0, 1.5, 1) * glm::rotate(DMat4(1.0), r, DVec3(1, 0, 0)) *
                       test::scaleMatrix(1.5, 1, 1),
                   m);
  });
  const LampVisibility lv(*s.scene, *s.solution);
  int floorLeaves = 0;
  for (int32_t leaf : s.solution->leaves()) {
    if (s.solution->mesh().node(leaf).shape != s.floor) continue;
    ++floorLeaves;
    EXPECT_EQ(lv.areaLampView(leaf, 0, true), LampView::Exact);
    EXPECT_EQ(lv.blockerCount(leaf, 0, true), 0u) << "leaf at " << s.solution->mesh().node(leaf).centroid().x
                                                  << ", " << s.solution->mesh().node(leaf).centroid().y;
  }
  EXPECT_GT(floorLeaves, 50);
}

TEST(LampVisibility, TrianglesNearASphereIncludesEveryTriangleWithACornerInIt) {
  SceneDesc d;
  const int m = test::addMaterial(d, "grey", Rgb(0.5f));
  Pcg32 rng(5, 5);
  TriMesh t;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 c(rng.next1D() * 10, rng.next1D() * 10, rng.next1D() * 10);
    for (int v = 0; v < 3; ++v)
      t.positions.push_back(c + 0.3f * Vec3(rng.next1D(), rng.next1D(), rng.next1D()));
    t.indices.push_back(UVec3(3 * k, 3 * k + 1, 3 * k + 2));
  }
  test::addShape(d, "soup", std::move(t), DMat4(1.0), m);
  const auto scene = prepareScene(d);
  const PreparedShape& sh = scene->shapes[0];
  for (int q = 0; q < 50; ++q) {
    const Vec3 c(rng.next1D() * 10, rng.next1D() * 10, rng.next1D() * 10);
    const float r = 0.2f + 2.0f * rng.next1D();
    std::vector<uint8_t> seen(sh.indices.size(), 0);
    scene->accel->trianglesNear(c, r, [&](uint32_t shape, uint32_t prim) {
      seen[prim] = 1;
      return shape == 0;
    });
    for (size_t i = 0; i < sh.indices.size(); ++i) {
      const UVec3 tri = sh.indices[i];
      bool inside = false;
      for (int v = 0; v < 3; ++v) inside = inside || glm::length(sh.positions[tri[v]] - c) < r;
      if (inside) EXPECT_TRUE(seen[i]) << "query " << q << " triangle " << i;
    }
  }
}

TEST(LampVisibility, TheHybridTakesTheExactLightAndCastsNoShadowRayWhereItCan) {
  // The plate scene through the hybrid: the closed form (exact) against the sampled
  // estimate (noisy, unbiased) in the direct layer's mean; shadow rays only where an
  // element cannot be classified.
  const LampScene s = makeLampScene([](SceneDesc& d, int m) {
    test::addShape(d, "plate", makeRectangle(),
                   test::translateMatrix(0.3, 0.1, 1) * test::scaleMatrix(0.25, 0.25, 1), m);
  });
  double mean[2] = {0, 0};
  uint64_t shadow[2] = {0, 0};
  for (int closed = 0; closed < 2; ++closed) {
    HybridOptions o;
    o.closedFormLamps = closed == 1;
    HybridIntegrator h(*s.scene, s.solution.get(), o);
    RunStats stats;
    RenderJob job = test::jobFor(*s.scene, 512, 5);
    job.adaptiveError = 0.0f;
    const Image img = renderImage(*s.scene, h, job, nullptr, stats);
    const int c = img.channelIndex("direct.G");
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) mean[closed] += img.at(x, y, c);
    mean[closed] /= img.width() * img.height();
    shadow[closed] = stats.counter("rays.shadow");
  }
  // The sampled mean's noise: measured 0.5 % between seeds at 64 spp; at 1024 spp it met
  // the exact mean to 2e-4 (0.047745 against 0.047746).
  EXPECT_NEAR(mean[1], mean[0], 0.003 * mean[0]);
  EXPECT_LT(shadow[1], shadow[0] / 20);
}

TEST(LampVisibility, APointLampSeenWholeOrHiddenNeedsNoShadowRay) {
  // A point lamp over a floor, with and without a plate between them: the elements that
  // see it whole add it without a shadow ray, those the plate hides entirely are dark
  // without one, and only those its shadow's edge crosses cast one; the image is the
  // same bit for bit as with a shadow ray everywhere.
  for (bool plate : {false, true}) {
    SceneDesc d;
    const int grey = test::addMaterial(d, "grey", Rgb(0.5f));
    test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(1.5, 1.5, 1), grey);
    if (plate)
      test::addShape(d, "plate", makeRectangle(),
                     test::translateMatrix(0.4, 0.2, 0.8) * test::scaleMatrix(0.3, 0.3, 1), grey);
    LightDesc l;
    l.type = LightType::Point;
    l.position = DVec3(0.2, 0.1, 1.5);
    l.intensity = Rgb(3.0f);
    d.lights.push_back(l);
    d.camera.toWorld = lookAtMatrix(DVec3(0, -3, 1), DVec3(0, 0, 0), DVec3(0, 0, 1));
    d.film.width = d.film.height = 16;
    const auto scene = prepareScene(d);
    RadiosityOptions ro;
    ro.elementBudget = 200;
    RunStats rs;
    const auto sol = solveRadiosity(*scene, ro, nullptr, rs);
    const LampVisibility lv(*scene, *sol);
    int hidden = 0, sampled = 0;
    for (int32_t leaf : sol->leaves())
      if (sol->mesh().node(leaf).shape == 0) {
        hidden += lv.pointLampView(leaf, 0, true) == LampView::Dark;
        sampled += lv.pointLampView(leaf, 0, true) == LampView::Sampled;
      }
    Image img[2];
    uint64_t shadow[2];
    for (int closed = 0; closed < 2; ++closed) {
      HybridOptions o;
      o.closedFormLamps = closed == 1;
      HybridIntegrator h(*scene, sol.get(), o);
      RunStats stats;
      img[closed] = renderImage(*scene, h, test::jobFor(*scene, 4, 5), nullptr, stats);
      shadow[closed] = stats.counter("rays.shadow");
    }
    EXPECT_GT(shadow[0], 0u);
    if (plate) {
      EXPECT_GT(hidden, 5);
      EXPECT_GT(sampled, 0);
      EXPECT_LT(shadow[1], shadow[0] / 2);
    } else {
      EXPECT_EQ(hidden + sampled, 0);
      EXPECT_EQ(shadow[1], 0u);
    }
    const int c = img[0].channelIndex("direct.G");
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) EXPECT_EQ(img[0].at(x, y, c), img[1].at(x, y, c)) << plate;
  }
}

TEST(LampSoftness, TheLeastViewFactorIsTheClosedFormsAtTheFloorsCentroids) {
  // The 1 x 1 lamp 2 m over the 3 x 3 floor: every floor leaf sees it, at a view factor
  // of 0.019 (the floor's corners) to 0.073 (under it), so it is sharp; the least is the
  // corner formula's at the leaves' centroids. The lamp's own leaves, in its plane, see
  // none of it.
  const LampScene s = makeLampScene([](SceneDesc&, int) {});
  const LampSoftness soft = judgeLampSoftness(*s.scene, *s.solution);
  const ElementMesh& mesh = s.solution->mesh();
  double least = 2.0, most = 0.0;
  uint64_t leaves = 0;
  for (size_t i = 0; i < mesh.nodeCount(); ++i) {
    const ElementNode& el = mesh.node(static_cast<int32_t>(i));
    if (!el.leaf() || el.shape != s.floor) continue;
    const DVec3 c(el.centroid());
    const double f = rectFormFactor(-0.5 - c.x, 0.5 - c.x, -0.5 - c.y, 0.5 - c.y, 2.0 - c.z);
    least = std::min(least, f), most = std::max(most, f);
    ++leaves;
  }
  std::printf("[measured] %llu floor leaves, view factors %.4f to %.4f; judged least %.6f\n",
              static_cast<unsigned long long>(leaves), least, most, soft.leastViewFactor[0]);
  ASSERT_TRUE(soft.judged[0]);
  EXPECT_NEAR(soft.leastViewFactor[0], least, 1e-6);
  EXPECT_EQ(soft.litSides[0], leaves);
  EXPECT_EQ(soft.filledSides[0], 0u);
  EXPECT_TRUE(soft.soft.empty());
}

}  // namespace
}  // namespace radray
