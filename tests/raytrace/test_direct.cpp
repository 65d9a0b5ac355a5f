// estimateDirect with several points per area lamp (HybridOptions::lampSamples): the
// same expected value as one point, by the corner formula of KNOWN-ANSWERS.md, and the
// variance of k stratified points well below one point's.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "raytrace/direct.h"
#include "raytrace/lights.h"
#include "scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

/// A differential area at a corner below a parallel a x b rectangle at height c.
double cornerFormFactor(double a, double b, double c) {
  const double A = a / c, B = b / c;
  const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
  return (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * kPiD);
}

struct Moments {
  double mean = 0.0, variance = 0.0;  // of one estimate
};

/// n estimates of the diffuse radiance (kd = 1) at p facing +z under the 2 x 1 lamp of
/// radiance 5 whose corner is 1 m above the origin (tests/data/radiosity/square_lamp.json).
Moments estimates(const PreparedScene& scene, const Material& white, const Vec3& p, int k, int n) {
  SurfacePoint sp;
  sp.p = p;
  sp.ng = sp.ns = Vec3(0, 0, 1);
  sp.pError = Vec3(0.0f);
  RayCounters rc;
  double sum = 0.0, sum2 = 0.0;
  for (int i = 0; i < n; ++i) {
    PixelSampler s(11, static_cast<uint64_t>(i), 1);
    const double v = estimateDirect(scene, sp, sp.ns, sp.ng, Vec3(0, 0, 1), white, s, rc, k).diffuse.x;
    sum += v, sum2 += v * v;
  }
  Moments m;
  m.mean = sum / n;
  m.variance = std::max(0.0, sum2 / n - m.mean * m.mean);
  return m;
}

/// tests/data/radiosity/square_lamp.json with a white (kd = 1) material added.
struct SquareLamp {
  std::unique_ptr<PreparedScene> scene;
  int white = 0;
  SquareLamp() {
    SceneDesc d = loadScene(std::string(RADRAY_SOURCE_DIR) + "/tests/data/radiosity/square_lamp.json");
    white = test::addMaterial(d, "white", Rgb(1.0f));
    scene = prepareScene(d);
    Accel::prepareThread();
  }
};

TEST(DirectLight, SeveralPointsPerAreaLampKeepTheMeanAndCutTheVariance) {
  const SquareLamp lamp;
  const auto& scene = lamp.scene;
  const Material& white = scene->materials[static_cast<size_t>(lamp.white)];
  const double L = 5.0;
  // Under the lamp's corner at 1 m, and half a metre below it off-centre (four corner
  // rectangles), where the material sample's MIS weight matters.
  const Vec3 points[2] = {Vec3(0, 0, 0), Vec3(0.5f, 0.25f, 0.5f)};
  const double expected[2] = {L * cornerFormFactor(2, 1, 1),
                              L * (cornerFormFactor(0.5, 0.25, 0.5) + cornerFormFactor(1.5, 0.25, 0.5) +
                                   cornerFormFactor(0.5, 0.75, 0.5) + cornerFormFactor(1.5, 0.75, 0.5))};
  const int n = 40000;
  for (int i = 0; i < 2; ++i) {
    const Moments one = estimates(*scene, white, points[i], 1, n);
    const Moments four = estimates(*scene, white, points[i], 4, n);
    const Moments nine = estimates(*scene, white, points[i], 9, n);
    std::printf(
        "[measured] point %d: expected %.5f, k=1 %.5f (sd %.4f), k=4 %.5f (sd %.4f), k=9 %.5f (sd %.4f)\n", i,
        expected[i], one.mean, std::sqrt(one.variance), four.mean, std::sqrt(four.variance), nine.mean,
        std::sqrt(nine.variance));
    // Unbiased: each mean within 4 standard errors of the corner formula.
    for (const Moments& m : {one, four, nine})
      EXPECT_NEAR(m.mean, expected[i], 4.0 * std::sqrt(m.variance / n) + 1e-6) << "point " << i;
    // k independent points cut the area samples' variance by k; the one material
    // sample's is left, which matters most close to the lamp. Measured: 0.33 and 0.15
    // of one point's variance under the corner, 0.51 and 0.28 at half a metre below;
    // asserted with a third more.
    const double cut4[2] = {0.45, 0.68}, cut9[2] = {0.2, 0.37};
    EXPECT_LT(four.variance, cut4[i] * one.variance) << "point " << i;
    EXPECT_LT(nine.variance, cut9[i] * one.variance) << "point " << i;
  }
}

TEST(DirectLight, ASmallLampFromADiffusePointIsSampledByAreaAlone) {
  // The 2 x 1 lamp (bounding sphere radius sqrt(1.25) = 1.118 m) seen from 6 m below
  // its corner subtends 0.11 sr by its sphere (the rule: under 0.25 sr): area sampling
  // alone, one shadow ray per hit, and still the corner formula's mean. Under it at 1 m
  // (2.1 sr) the material sample is cast too: two rays per hit.
  const SquareLamp lamp;
  const auto& scene = lamp.scene;
  const Material& white = scene->materials[static_cast<size_t>(lamp.white)];
  auto run = [&](const Vec3& p, int n, RayCounters& rc) {
    SurfacePoint sp;
    sp.p = p;
    sp.ng = sp.ns = Vec3(0, 0, 1);
    sp.pError = Vec3(0.0f);
    double sum = 0.0;
    for (int i = 0; i < n; ++i) {
      PixelSampler s(11, static_cast<uint64_t>(i), 1);
      sum += estimateDirect(*scene, sp, sp.ns, sp.ng, Vec3(0, 0, 1), white, s, rc).diffuse.x;
    }
    return sum / n;
  };
  const int n = 4000;
  RayCounters far, near;
  const double meanFar = run(Vec3(0, 0, -5), n, far);
  run(Vec3(0, 0, 0), n, near);
  EXPECT_EQ(far.shadow, uint64_t(n));
  EXPECT_EQ(near.shadow, uint64_t(2 * n));
  // A small lamp: the estimate's spread is a few percent; the mean within 1 %.
  const double expected = 5.0 * cornerFormFactor(2, 1, 6);
  EXPECT_NEAR(meanFar, expected, 0.01 * expected);
}

TEST(DirectLight, AFlatLampSampledBySolidAngleHasTheCornerFormulasMeanAndLessSpread) {
  // The 2 x 1 lamp (radiance 5) from points facing it: by area and by solid angle (Arvo's
  // spherical triangles), E = pi L F by the corner formula, and where the lamp is near
  // and wide the solid angle's spread is far below the area sampler's (whose 1 / d^2
  // and cos theta_y vary over the lamp). Far away both are as good, and the lamp is
  // sampled by area (under 3e-4 sr).
  const SquareLamp lamp;
  const auto& scene = *lamp.scene;
  const AreaLight& al = scene.areaLights[0];
  ASSERT_TRUE(al.planar);
  const double L = 5.0, c = 0.1;
  struct Case {
    Vec3 p;
    double expected;  // E / (pi L) = F
    LampSampling at;  // the strategy sampleAreaLamp picks there
  } cases[] = {
      {Vec3(0, 0, 0), cornerFormFactor(2, 1, 1), LampSampling::SolidAngle},
      {Vec3(0.5f, 0.25f, 1.0f - float(c)),
       cornerFormFactor(0.5, 0.25, c) + cornerFormFactor(1.5, 0.25, c) + cornerFormFactor(0.5, 0.75, c) +
           cornerFormFactor(1.5, 0.75, c),
       LampSampling::SolidAngle},
      {Vec3(0, 0, -100), cornerFormFactor(2, 1, 101), LampSampling::Area},
  };
  const int n = 40000;
  for (const Case& k : cases) {
    SurfacePoint sp;
    sp.p = k.p;
    sp.ng = sp.ns = Vec3(0, 0, 1);
    sp.pError = Vec3(0.0f);
    EXPECT_EQ(lampSamplingAt(al, scene, k.p), k.at);
    Moments m[2];
    const LampSampling strategies[2] = {LampSampling::Area, LampSampling::SolidAngle};
    for (int s = 0; s < 2; ++s) {
      Pcg32 rng(7, 3);
      double sum = 0.0, sum2 = 0.0;
      for (int i = 0; i < n; ++i) {
        LightSample ls;
        double v = 0.0;
        if (sampleAreaLamp(scene, al, sp, rng.next2D(), strategies[s], ls)) {
          v = ls.irradiance.x * std::max(0.0f, ls.wi.z) / (kPiD * L);
          // The density it reports is the one areaLampPdf gives the direction (MIS).
          if (strategies[s] == k.at) {
            const Vec3 y = sp.p + ls.wi * ((1.0f - sp.p.z) / ls.wi.z);
            EXPECT_NEAR(areaLampPdf(scene, al, sp.p, y, Vec3(0, 0, -1)), ls.pdf, 1e-3 * ls.pdf);
          }
        }
        sum += v, sum2 += v * v;
      }
      m[s].mean = sum / n;
      m[s].variance = std::max(0.0, sum2 / n - m[s].mean * m[s].mean);
      EXPECT_NEAR(m[s].mean, k.expected, 4.0 * std::sqrt(m[s].variance / n) + 1e-9 * k.expected)
          << "strategy " << s << " at z " << k.p.z;
    }
    std::printf("[measured] z %.1f: F %.5f, by area %.5f (sd %.4f), by solid angle %.5f (sd %.4f)\n", k.p.z,
                k.expected, m[0].mean, std::sqrt(m[0].variance), m[1].mean, std::sqrt(m[1].variance));
    if (k.at == LampSampling::SolidAngle) EXPECT_LT(m[1].variance, 0.5 * m[0].variance) << "at z " << k.p.z;
  }
}

TEST(LampSet, HoldsSixtyFourLampsOneByOneAndTheRestTogether) {
  LampSet s;
  EXPECT_TRUE(s.empty());
  EXPECT_TRUE(s.insert(3));
  EXPECT_TRUE(s.insert(63));
  EXPECT_FALSE(s.insert(64));  // past the singles: only all() or complement() hold it
  EXPECT_TRUE(s.contains(3) && s.contains(63));
  EXPECT_FALSE(s.contains(4) || s.contains(64) || s.contains(1000));
  EXPECT_EQ(s.count(70), 2u);
  EXPECT_EQ(s.count(4), 1u);
  const LampSet c = s.complement();
  EXPECT_FALSE(c.contains(3) || c.contains(63));
  EXPECT_TRUE(c.contains(0) && c.contains(64) && c.contains(1000));
  EXPECT_EQ(c.count(70), 68u);
  EXPECT_FALSE(c.containsFirst(4));
  EXPECT_TRUE(LampSet::all().containsFirst(1000));
  EXPECT_TRUE(LampSet::all().complement().empty());
  LampSet first;
  for (size_t i = 0; i < 64; ++i) first.insert(i);
  EXPECT_TRUE(first.containsFirst(64));
  EXPECT_FALSE(first.containsFirst(65));
  LampSet two;
  two.insert(0);
  two.insert(1);
  EXPECT_TRUE(two.containsFirst(2));
  EXPECT_FALSE(two.containsFirst(3));
}

TEST(DirectLight, LampsPastTheSixtyFourSinglesAreHiddenOnlyByTheWholeSet) {
  // 70 point lamps of 1 W/sr, 1 m over a white point: a LampSet holds 64 of them one by
  // one. All 64 hidden, the 6 past them still shine, each I / r^2 (kd / pi) with a
  // shadow ray; with LampSet::all() nothing is sampled and nothing added (the hybrid's
  // call for its soft lamps alone must not count the others again).
  SceneDesc d;
  const int white = test::addMaterial(d, "white", Rgb(1.0f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(4, 4, 1), white);
  for (int j = 0; j < 70; ++j) {
    LightDesc l;
    l.type = LightType::Point;
    l.position = DVec3(0, 0, 1);
    l.intensity = Rgb(1.0f);
    d.lights.push_back(l);
  }
  const auto scene = prepareScene(d);
  Accel::prepareThread();
  const Material& mat = scene->materials[static_cast<size_t>(white)];
  SurfacePoint sp;
  sp.p = Vec3(0.0f);
  sp.ng = sp.ns = Vec3(0, 0, 1);
  sp.pError = Vec3(1e-6f);
  LampSet first;
  for (size_t j = 0; j < 64; ++j) first.insert(j);
  KnownLamps known;
  for (const bool rest : {false, true}) {
    known.pointHidden = rest ? LampSet::all() : first;
    RayCounters rc;
    PixelSampler s(1, 2, 1);
    const DirectLight dl = estimateDirect(*scene, sp, sp.ns, sp.ng, Vec3(0, 0, 1), mat, s, rc, 1, known);
    const float expected = rest ? 0.0f : 6.0f / static_cast<float>(kPiD);
    EXPECT_NEAR(dl.diffuse.x, expected, 1e-6f) << "all " << rest;
    EXPECT_EQ(rc.shadow, rest ? 0u : 6u) << "all " << rest;
  }
}

}  // namespace
}  // namespace radray
