// Glass (GlassType): the dielectric and thin-pane Fresnel functions against Fresnel's
// equations in their other (sine / tangent) form, total internal reflection, the lobes'
// energy balance, the sampling of the two delta lobes (choice probabilities by exact
// stratified counts and a chi-square test, refracted directions by Snell's law), and the
// known answer of a slab at normal incidence, T = (1 - R)^2 / (1 - R^2), through the path
// tracer and the classic ray tracer. Noise figures in the comments were measured on this
// machine with the seeds below.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "raytrace/integrator.h"
#include "raytrace/material.h"
#include "raytrace/microfacet.h"
#include "raytrace/path.h"
#include "raytrace/sampler.h"
#include "raytrace/whitted.h"
#include "scene_builder.h"

namespace radray {
namespace {

/// Fresnel's equations in the sine / tangent form (Born and Wolf 1.5 (21a)), independent
/// of the cosine form fresnelDielectric uses: R = (sin^2(i - t) / sin^2(i + t) +
/// tan^2(i - t) / tan^2(i + t)) / 2, t by Snell's law.
double fresnelByAngles(double thetaI, double eta) {
  const double thetaT = std::asin(std::sin(thetaI) / eta);
  const double rs = std::sin(thetaI - thetaT) / std::sin(thetaI + thetaT);
  const double rp = std::tan(thetaI - thetaT) / std::tan(thetaI + thetaT);
  return 0.5 * (rs * rs + rp * rp);
}

Material glassMaterial(GlassType type, float ior) {
  MaterialDesc d;
  d.glass = type;
  d.ior = ior;
  return Material::fromDesc(d);
}

TEST(Glass, FresnelDielectricMatchesFresnelsEquations) {
  // Normal incidence: ((n - 1) / (n + 1))^2 from either side.
  EXPECT_NEAR(fresnelDielectric(1.0f, 1.5f), 0.04f, 1e-7f);
  EXPECT_NEAR(fresnelDielectric(1.0f, 1.0f / 1.5f), 0.04f, 1e-7f);
  EXPECT_NEAR(fresnelDielectric(-1.0f, 1.5f), 0.04f, 1e-7f);  // from the inside, by the sign
  EXPECT_NEAR(fresnelDielectric(1.0f, 1.33f), (0.33f / 2.33f) * (0.33f / 2.33f), 1e-7f);
  EXPECT_FLOAT_EQ(fresnelDielectric(1.0f, 1.0f), 0.0f);  // no interface
  for (double deg = 5.0; deg < 90.0; deg += 5.0) {
    const double th = deg * M_PI / 180.0;
    for (const double eta : {1.33, 1.5, 2.4}) {
      EXPECT_NEAR(fresnelDielectric(float(std::cos(th)), float(eta)), fresnelByAngles(th, eta), 2e-6)
          << deg << " deg, eta " << eta;
    }
  }
  // 45 degrees from air into n = 1.5, worked by hand: R_s 0.092013, R_p 0.008466.
  EXPECT_NEAR(fresnelDielectric(float(std::cos(M_PI / 4)), 1.5f), 0.5 * (0.092013 + 0.008466), 2e-6);
  // Brewster's angle tan(theta_B) = n: the p-polarised part vanishes, R = R_s / 2.
  const double brewster = std::atan(1.5), tB = std::asin(std::sin(brewster) / 1.5);
  const double rsB = std::sin(brewster - tB) / std::sin(brewster + tB);
  EXPECT_NEAR(fresnelDielectric(float(std::cos(brewster)), 1.5f), 0.5 * rsB * rsB, 1e-6);
  // Grazing: everything is reflected.
  EXPECT_NEAR(fresnelDielectric(1e-6f, 1.5f), 1.0f, 1e-4f);
}

TEST(Glass, TotalInternalReflectionBeyondTheCriticalAngle) {
  // From inside n = 1.5: sin(theta_c) = 1 / 1.5, theta_c = 41.81 degrees.
  const double critical = std::asin(1.0 / 1.5);
  EXPECT_NEAR(critical * 180.0 / M_PI, 41.8103, 1e-4);
  for (double deg = 42.0; deg < 90.0; deg += 3.0)
    EXPECT_EQ(fresnelDielectric(float(std::cos(deg * M_PI / 180.0)), 1.0f / 1.5f), 1.0f) << deg;
  // Just inside the critical angle some light still leaves, and the transmittance is
  // reciprocal: 1 - R is the same for (theta_i, eta) and (theta_t, 1 / eta).
  const float below = float(std::cos(critical - 0.01));
  EXPECT_LT(fresnelDielectric(below, 1.0f / 1.5f), 1.0f);
  for (double deg = 10.0; deg < 40.0; deg += 7.0) {
    const double ti = deg * M_PI / 180.0, tt = std::asin(std::sin(ti) / 1.5);
    EXPECT_NEAR(1.0f - fresnelDielectric(float(std::cos(ti)), 1.5f),
                1.0f - fresnelDielectric(float(std::cos(tt)), 1.0f / 1.5f), 2e-6)
        << deg;
  }
  // The material: past the critical angle sampleGlass always reflects, with weight 1.
  const Material m = glassMaterial(GlassType::Dielectric, 1.5f);
  const Vec3 n(0, 0, 1);
  const float th = float(50.0 * M_PI / 180.0);
  const Vec3 wo(std::sin(th), 0.0f, std::cos(th));
  EXPECT_EQ(m.glassReflectance(wo.z, false), 1.0f);
  for (const float u : {0.0f, 0.5f, 0.999999f}) {
    LobeSample ls;
    ASSERT_TRUE(m.sampleGlass(n, wo, false, u, ls));
    EXPECT_FALSE(ls.transmitted);
    EXPECT_TRUE(ls.delta);
    EXPECT_FLOAT_EQ(ls.pdf, 1.0f);
    EXPECT_NEAR(ls.wi.x, -wo.x, 1e-6f);
    EXPECT_NEAR(ls.wi.z, wo.z, 1e-6f);
    EXPECT_EQ(ls.weight, Rgb(1.0f));
  }
}

TEST(Glass, ThinPaneSumsBothFacesInterreflections) {
  for (double deg = 0.0; deg < 89.0; deg += 8.0) {
    const float c = float(std::cos(deg * M_PI / 180.0));
    const double r = fresnelDielectric(c, 1.5f), t = 1.0 - r;
    const double series = r + t * t * r / (1.0 - r * r);  // R' = R + T^2 R (1 + R^2 + R^4 + ...)
    EXPECT_NEAR(fresnelThinDielectric(c, 1.5f), series, 1e-6) << deg;
    EXPECT_NEAR(fresnelThinDielectric(c, 1.5f), 2.0 * r / (1.0 + r), 1e-6);  // the same, closed
    EXPECT_NEAR(fresnelThinDielectric(-c, 1.5f), series, 1e-6);              // both sides alike
  }
  EXPECT_NEAR(fresnelThinDielectric(1.0f, 1.5f), 0.08 / 1.04, 1e-7);  // 2R / (1 + R), R = 0.04
}

TEST(Glass, LobesConserveEnergyAndRefractBySnellsLaw) {
  // Over a stratified grid of uLobe the reflected share is exactly the Fresnel R (to the
  // grid's 1/N), the weights are the tints, and reflected plus transmitted flux is 1: the
  // transmitted radiance's 1 / eta^2 is the compression of the solid angle (n^2 L
  // invariant), not a loss, so weight * eta^2 (flux) sums with R to 1.
  const Vec3 n(0, 0, 1);
  constexpr int kN = 100000;
  for (const GlassType type : {GlassType::Dielectric, GlassType::Thin})
    for (const bool entering : {true, false})
      for (double deg = 0.0; deg < 88.0; deg += 11.0) {
        const Material m = glassMaterial(type, 1.5f);
        const float th = float(deg * M_PI / 180.0);
        const Vec3 wo(std::sin(th) * std::cos(0.7f), std::sin(th) * std::sin(0.7f), std::cos(th));
        const float r = m.glassReflectance(wo.z, entering);
        int reflected = 0;
        double flux = 0.0;
        for (int i = 0; i < kN; ++i) {
          LobeSample ls;
          if (!m.sampleGlass(n, wo, entering, (i + 0.5f) / kN, ls)) {
            ADD_FAILURE() << "no sample at " << deg << " deg";
            break;
          }
          EXPECT_TRUE(ls.delta);
          if (!ls.transmitted) {
            ++reflected;
            flux += ls.weight.x;
            EXPECT_NEAR(glm::dot(ls.wi, glm::reflect(-wo, n)), 1.0f, 1e-6f);
            continue;
          }
          flux += ls.weight.x * ls.eta * ls.eta;
          EXPECT_LT(ls.wi.z, 0.0f);  // the other side
          if (type == GlassType::Thin) {
            EXPECT_EQ(ls.wi, -wo);  // straight through
            EXPECT_EQ(ls.eta, 1.0f);
            continue;
          }
          // Snell: n_i sin(theta_i) = n_t sin(theta_t), in the plane of wo and n, on the
          // far side of the normal.
          const float eta = entering ? 1.5f : 1.0f / 1.5f;
          EXPECT_FLOAT_EQ(ls.eta, eta);
          const float sinI = std::sqrt(wo.x * wo.x + wo.y * wo.y);
          const float sinT = std::sqrt(ls.wi.x * ls.wi.x + ls.wi.y * ls.wi.y);
          EXPECT_NEAR(sinI, eta * sinT, 2e-6f) << deg;
          EXPECT_NEAR(glm::dot(glm::cross(n, wo), ls.wi), 0.0f, 1e-6f);
          EXPECT_LE(glm::dot(Vec3(wo.x, wo.y, 0.0f), ls.wi), 0.0f);
          EXPECT_NEAR(glm::length(ls.wi), 1.0f, 1e-6f);
        }
        EXPECT_NEAR(double(reflected) / kN, r, 1.0 / kN) << deg << " deg";
        EXPECT_NEAR(flux / kN, 1.0, 1e-5) << deg << " deg";
      }
}

TEST(Glass, ReflectRefractChoiceChiSquare) {
  // Random uLobe (what the path tracer draws): the counts of the two delta lobes against
  // N R and N (1 - R), chi-square with one degree of freedom; 10.83 is its p = 0.001 point.
  const Vec3 n(0, 0, 1);
  const Material m = glassMaterial(GlassType::Dielectric, 1.5f);
  Pcg32 rng(2026, 18);
  constexpr int kN = 200000;
  for (const bool entering : {true, false})
    for (const double deg : {0.0, 30.0, 40.0, 60.0, 80.0}) {  // 60 and 80 from inside: TIR
      const float th = float(deg * M_PI / 180.0);
      const Vec3 wo(std::sin(th), 0.0f, std::cos(th));
      const double r = m.glassReflectance(wo.z, entering);
      int reflected = 0;
      for (int i = 0; i < kN; ++i) {
        LobeSample ls;
        ASSERT_TRUE(m.sampleGlass(n, wo, entering, rng.next1D(), ls));
        reflected += !ls.transmitted;
      }
      if (r >= 1.0) {
        EXPECT_EQ(reflected, kN);
        continue;
      }
      const double er = kN * r, et = kN * (1.0 - r);
      const double chi2 =
          (reflected - er) * (reflected - er) / er + ((kN - reflected) - et) * ((kN - reflected) - et) / et;
      EXPECT_LT(chi2, 10.83) << deg << " deg, entering " << entering << ": " << reflected << " of " << kN
                             << " reflected, expected " << er;
    }
}

/// A 20 x 20 m slab or pane of glass (ior 1.5) at z = 2 over an emitter of radiance 1 at
/// z = 0 facing up, seen straight down: every camera ray meets the glass at normal
/// incidence, so the pixels are T L_e with T = (1 - R)^2 / (1 - R^2) = (1 - R) / (1 + R).
SceneDesc slabScene(GlassType type) {
  SceneDesc d;
  MaterialDesc g;
  g.name = "glass";
  g.glass = type;
  g.ior = 1.5f;
  d.materials.push_back(g);
  if (type == GlassType::Dielectric)  // two parallel faces 0.2 m apart (a flattened box)
    test::addShape(d, "slab", makeBox(), test::translateMatrix(0, 0, 2) * test::scaleMatrix(10, 10, 0.1), 0);
  else
    test::addShape(d, "pane", makeRectangle(), test::translateMatrix(0, 0, 2) * test::scaleMatrix(10, 10, 1),
                   0);
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  auto& lamp = test::addShape(d, "lamp", makeRectangle(), test::scaleMatrix(10, 10, 1), black);
  lamp.emission = Rgb(1.0f);
  test::lookDown(d, 5.0, 4.0, 32, 32);
  return d;
}

constexpr double kR = 0.04;                                           // ((1.5 - 1) / (1.5 + 1))^2
constexpr double kSlabT = (1.0 - kR) * (1.0 - kR) / (1.0 - kR * kR);  // 0.923077

TEST(Glass, SlabAtNormalIncidenceTransmitsTheKnownAnswer) {
  // Path tracer: each sample is 1 (reached the lamp) or 0 (reflected out), so the image
  // mean is a binomial proportion: 32 x 32 x 64 = 65536 samples, sigma = sqrt(T (1 - T)
  // / N) = 1.04e-3, and the measured standard error is that (1.04e-3, 1.05e-3). Measured
  // with seed 1: dielectric slab 0.92119, thin pane 0.92233 (-1.8 and -0.7 sigma); at
  // 1024 spp over seeds 1-6 the means were 0.923202 and 0.922998 (+1.2 and -0.7 of
  // their 1.06e-4), so no bias shows at 1e-4. The bound is 4 sigma: 4.2e-3.
  for (const GlassType type : {GlassType::Dielectric, GlassType::Thin}) {
    const SceneDesc d = slabScene(type);
    auto scene = prepareScene(d);
    PathIntegrator path(*scene);
    RunStats stats;
    const Image img = renderImage(*scene, path, test::jobFor(*scene, 64, 1), nullptr, stats);
    double s = 0.0, s2 = 0.0;
    const int n = img.width() * img.height();
    for (int y = 0; y < img.height(); ++y)
      for (int x = 0; x < img.width(); ++x) {
        s += img.at(x, y, 1);
        s2 += double(img.at(x, y, 1)) * img.at(x, y, 1);
      }
    const double mean = s / n, sem = std::sqrt((s2 / n - mean * mean) / (n - 1));
    std::printf("slab %s: path tracer T = %.5f +- %.5f (known %.5f)\n",
                type == GlassType::Thin ? "thin pane" : "dielectric", mean, sem, kSlabT);
    EXPECT_NEAR(mean, kSlabT, 4.2e-3);
    EXPECT_NEAR(mean, kSlabT, 4.0 * sem);
  }
}

TEST(Glass, WhittedTracesBothRaysToTheSlabsKnownAnswer) {
  // Whitted splits at each face: the series (1 - R)^2 (1 + R^2 + R^4 + ...) cut at the
  // mirror depth (8: R^8 = 7e-12 left out), deterministic to float rounding.
  for (const GlassType type : {GlassType::Dielectric, GlassType::Thin}) {
    const SceneDesc d = slabScene(type);
    auto scene = prepareScene(d);
    WhittedIntegrator w(*scene);
    RunStats stats;
    const Image img = renderImage(*scene, w, test::jobFor(*scene, 1, 1), nullptr, stats);
    for (int y = 0; y < img.height(); y += 7)
      for (int x = 0; x < img.width(); x += 7) EXPECT_NEAR(img.at(x, y, 1), kSlabT, 2e-6) << x << "," << y;
  }
}

TEST(Glass, PathTracerSeesTheLampThroughGlassWithoutLightSampling) {
  // Delta lobes are never light-sampled: a glass-only scene casts no shadow rays, and the
  // lamp seen through the pane is counted fully (emission term: no diffuse bounce).
  const SceneDesc d = slabScene(GlassType::Thin);
  auto scene = prepareScene(d);
  PathIntegrator path(*scene);
  RunStats stats;
  const Image img = renderImage(*scene, path, test::jobFor(*scene, 4, 3), nullptr, stats);
  EXPECT_EQ(stats.counter("rays.shadow"), 0u);
  EXPECT_GT(stats.counter("rays.reflection"), 0u);
  const int em = img.channelIndex("emission.G");
  for (int y = 0; y < img.height(); y += 5)
    for (int x = 0; x < img.width(); x += 5) EXPECT_FLOAT_EQ(img.at(x, y, em), img.at(x, y, 1));
}

/// A Lambertian plane (k_d 0.5) at z = 0 lit through a thin pane (ior 1.5) at z = 2 by a
/// point lamp (10 W/sr at (0.5, 0.3, 4)) or a small area lamp facing down there, seen
/// straight down through the same pane.
SceneDesc paneRoom(bool areaLamp) {
  SceneDesc d;
  MaterialDesc g;
  g.name = "pane";
  g.glass = GlassType::Thin;
  g.ior = 1.5f;
  d.materials.push_back(g);
  test::addShape(d, "pane", makeRectangle(), test::translateMatrix(0, 0, 2) * test::scaleMatrix(10, 10, 1),
                 0);
  const int plane = test::addMaterial(d, "plane", Rgb(0.5f));
  test::addShape(d, "plane", makeRectangle(), test::scaleMatrix(10, 10, 1), plane);
  if (areaLamp) {
    const int black = test::addMaterial(d, "black", Rgb(0.0f));
    auto& lamp = test::addShape(d, "lamp", makeRectangle(),
                                test::translateMatrix(0.5, 0.3, 4) * test::scaleMatrix(0.3, 0.3, 1) *
                                    glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)),
                                black);
    lamp.emission = Rgb(30.0f);
  } else {
    LightDesc lamp;
    lamp.type = LightType::Point;
    lamp.position = DVec3(0.5, 0.3, 4);
    lamp.intensity = Rgb(10.0f);
    d.lights.push_back(lamp);
  }
  test::lookDown(d, 5.0, 4.0, 32, 32);
  return d;
}

/// A pane's transmittance at incidence theta, from Fresnel's sine/tangent form: 1 - R',
/// R' = 2R / (1 + R).
double paneT(double cosTheta) {
  const double r = cosTheta >= 1.0 ? kR : fresnelByAngles(std::acos(cosTheta), 1.5);
  return 1.0 - 2.0 * r / (1.0 + r);
}

TEST(Glass, LampsLightARoomThroughAThinPane) {
  // Shadow rays cross thin panes: the plane under the pane gets (1 - R'(theta)) of the
  // point lamp's k_d I cos / (pi d^2), and the camera sees it through the pane at
  // normal incidence, times 1 - R'(0) = 0.923077 again. Whitted traces both rays at the
  // pane, so it is exact per pixel; the path tracer, direct light only (path depth 1:
  // the pane is not a bounce), matches the image mean within its noise: over seeds
  // 20-27 the relative error's spread was sigma = 1.8e-3 (mean 6e-5, no bias); seed 2
  // gives 9.8e-4 (0.5 sigma). Bound 4 sigma = 7.2e-3.
  const SceneDesc d = paneRoom(false);
  auto scene = prepareScene(d);
  EXPECT_TRUE(scene->thinPanes);
  WhittedIntegrator w(*scene);
  PathOptions po;
  po.maxDepth = 1;
  PathIntegrator path(*scene, po);
  RunStats stats;
  const Image wi = renderImage(*scene, w, test::jobFor(*scene, 1, 1), nullptr, stats);
  const Image pi = renderImage(*scene, path, test::jobFor(*scene, 64, 2), nullptr, stats);
  double worst = 0.0, sumExpected = 0.0, sumPath = 0.0;
  for (int y = 0; y < wi.height(); ++y)
    for (int x = 0; x < wi.width(); ++x) {
      const Vec3 p = test::pixelOnGround(d, x, y);
      const DVec3 l = DVec3(0.5, 0.3, 4) - DVec3(p);
      const double dist = glm::length(l), cosT = l.z / dist;
      const double expected = paneT(1.0) * 0.5 * 10.0 * cosT / (M_PI * dist * dist) * paneT(cosT);
      worst = std::max(worst, std::abs(wi.at(x, y, 1) - expected) / expected);
      sumExpected += expected;
      sumPath += pi.at(x, y, 1);
    }
  EXPECT_LT(worst, 2e-5) << "Whitted, largest relative error over all pixels";
  const double rel = sumPath / sumExpected - 1.0;
  std::printf("pane room: path tracer mean / closed form - 1 = %.2e\n", rel);
  EXPECT_NEAR(rel, 0.0, 7.2e-3);
}

TEST(Glass, AreaLampThroughAPaneAgreesBetweenPathAndWhitted) {
  // An area lamp through the pane: both methods combine light sampling (shadow rays
  // through the pane) with BSDF sampling (the path passing the pane to the lamp) by MIS;
  // without the pane's pass-through in either, one strategy would miss its share. The
  // image means agree within their noise: over seeds 10-17 (Whitted 64 spp, path 256
  // spp) path / Whitted - 1 had mean -2.5e-5 and sigma 8.5e-4 (Whitted's means within
  // 2e-5 of each other); these seeds give 5.8e-4 (0.7 sigma). Bound 4 sigma = 3.4e-3.
  const SceneDesc d = paneRoom(true);
  auto scene = prepareScene(d);
  WhittedIntegrator w(*scene);
  PathOptions po;
  po.maxDepth = 1;
  PathIntegrator path(*scene, po);
  RunStats stats;
  const Image wi = renderImage(*scene, w, test::jobFor(*scene, 64, 4), nullptr, stats);
  const Image pi = renderImage(*scene, path, test::jobFor(*scene, 256, 5), nullptr, stats);
  double sw = 0.0, sp = 0.0;
  for (int y = 0; y < wi.height(); ++y)
    for (int x = 0; x < wi.width(); ++x) sw += wi.at(x, y, 1), sp += pi.at(x, y, 1);
  const double rel = sp / sw - 1.0;
  std::printf("pane room, area lamp: path / Whitted - 1 = %.2e\n", rel);
  EXPECT_NEAR(rel, 0.0, 3.4e-3);
}

}  // namespace
}  // namespace radray
