// The three solvers against closed forms: the furnace B = E / (1 - rho), a lamp in a
// 4 x 4 x 4 m room, per-channel interreflection, the direct / indirect split, the
// iteration budget, and their agreement on the Cornell box.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "radiosity/radiosity.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

const char* methodName(RadiosityMethod m) {
  return m == RadiosityMethod::Dense         ? "dense"
         : m == RadiosityMethod::Progressive ? "progressive"
                                             : "hierarchical";
}

/// A closed box [-h, h]^3, normals inward, albedo rho, emitting radiance L on the inside.
SceneDesc closedBox(Rgb rho, Rgb radiance, double h = 1.0) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "walls", rho);
  ShapeDesc& s = test::addShape(d, "box", makeBox(), test::scaleMatrix(h, h, h), mat);
  s.flipNormals = true;
  if (maxComponent(radiance) > 0.0f) s.emission = radiance;
  return d;
}

RadiosityOptions smallOptions(RadiosityMethod m) {
  RadiosityOptions o;
  o.method = m;
  o.elementBudget = 96;  // box faces of 2 triangles -> 16 elements per triangle (dense, progressive)
  o.tolerance = 1e-5;
  o.threads = 2;
  return o;
}

struct Recorder : Observer {
  std::vector<std::string> warnings;
  void diagnostic(Severity s, const std::string& m) override {
    if (s == Severity::Warning) warnings.push_back(m);
  }
};

/// Largest relative deviation of the inside (front) radiosity of every leaf from `expected`.
double worstFront(const RadiositySolution& sol, const Rgb& expected, int quantity = 0) {
  double worst = 0.0;
  for (int32_t e : sol.leaves()) {
    const SideValues& v = sol.values(e, 0);
    const Rgb got = quantity == 0 ? v.total : quantity == 1 ? v.direct : v.emitted;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(got[c]) / expected[c] - 1.0));
  }
  return worst;
}

class Furnace : public ::testing::TestWithParam<std::tuple<RadiosityMethod, float>> {};

TEST_P(Furnace, ClosedBoxGivesEmissionOverOneMinusAlbedo) {
  const auto [method, rho] = GetParam();
  const Rgb L(1.0f, 2.0f, 0.5f);  // W/(m^2 sr); emitted radiosity pi L
  SceneDesc d = closedBox(Rgb(rho), L);
  auto scene = prepareScene(d);
  RunStats stats;
  Recorder obs;
  const auto sol = solveRadiosity(*scene, smallOptions(method), &obs, stats);
  const Rgb E = kPi * L;
  const double worst = worstFront(*sol, E / (1.0f - rho));
  EXPECT_LT(worst, 1e-3) << methodName(method) << " rho " << rho;
  EXPECT_TRUE(obs.warnings.empty()) << obs.warnings.front();
  // The outside of the box sees nothing: dark.
  for (int32_t e : sol->leaves()) EXPECT_EQ(maxComponent(sol->values(e, 1).total), 0.0f);
  // Direct = rho * (first bounce of the emitters) = rho E in a closed box; emitted = E.
  EXPECT_LT(worstFront(*sol, rho * E, 1), 1e-3);
  EXPECT_LT(worstFront(*sol, E, 2), 1e-6);
  EXPECT_GT(sol->iterations(), 0);
  EXPECT_EQ(stats.counter("radiosity.iterations"), static_cast<uint64_t>(sol->iterations()));
  RecordProperty("iterations", sol->iterations());
  RecordProperty("elements", static_cast<int>(sol->elementCount()));
  RecordProperty("links", static_cast<int>(sol->linkCount()));
  RecordProperty("worst_relative_error", std::to_string(worst));
  std::printf("[furnace] %-12s rho %.2f: %zu elements, %llu links, %d iterations, worst rel. error %.2e\n",
              methodName(method), rho, sol->elementCount(), static_cast<unsigned long long>(sol->linkCount()),
              sol->iterations(), worst);
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, Furnace,
                         ::testing::Combine(::testing::Values(RadiosityMethod::Dense,
                                                              RadiosityMethod::Progressive,
                                                              RadiosityMethod::Hierarchical),
                                            ::testing::Values(0.5f, 0.9f, 0.99f)));

class LampRoom : public ::testing::TestWithParam<std::tuple<RadiosityMethod, float>> {};

TEST_P(LampRoom, AverageIrradianceIsFluxOverAreaTimesInterreflection) {
  const auto [method, rho] = GetParam();
  SceneDesc d = closedBox(Rgb(rho), Rgb(0.0f), 2.0);  // 4 x 4 x 4 m, 96 m^2
  const double flux = 10000.0;                        // W
  LightDesc lamp;
  lamp.type = LightType::Point;
  lamp.position = DVec3(0.3, -0.5, 0.2);
  lamp.intensity = Rgb(static_cast<float>(flux / (4 * kPiD)));  // W/sr
  d.lights.push_back(lamp);
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o = smallOptions(method);
  o.elementBudget = 384;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  // Irradiance H = B / rho (nothing emits); direct irradiance = direct / rho.
  double sumH = 0.0, sumD = 0.0, area = 0.0;
  for (int32_t e : sol->leaves()) {
    const double a = sol->mesh().node(e).area;
    sumH += a * sol->values(e, 0).total.x / rho;
    sumD += a * sol->values(e, 0).direct.x / rho;
    area += a;
  }
  EXPECT_NEAR(area, 96.0, 1e-3);
  const double expected = flux / (96.0 * (1.0 - rho));
  EXPECT_NEAR(sumH / area / expected, 1.0, 0.01) << methodName(method);
  EXPECT_NEAR(sumD / area / (flux / 96.0), 1.0, 0.01) << "all of the lamp's flux lands once";
  EXPECT_GT(stats.counter("rays.radiosity_sources"), 0u);
  std::printf("[lamp room] %-12s rho %.2f: average irradiance %.3f (exact %.3f), direct %.3f (exact %.3f)\n",
              methodName(method), rho, sumH / area, expected, sumD / area, flux / 96.0);
}

INSTANTIATE_TEST_SUITE_P(AllSolvers, LampRoom,
                         ::testing::Combine(::testing::Values(RadiosityMethod::Dense,
                                                              RadiosityMethod::Progressive,
                                                              RadiosityMethod::Hierarchical),
                                            ::testing::Values(0.5f, 0.8f)));

TEST(LampRoom, AClosedRoomReflectsTheLampsFluxTimesRhoOverOneMinusRho) {
  // Energy balance at the hybrid's default bound: a closed 4 x 4 x 3 m room of albedo
  // rho lit by a point lamp 0.8 m under the ceiling, off centre, absorbs all of the
  // lamp's flux, so its reflected power sum(A B) is rho / (1 - rho) times the flux,
  // whatever the light's distribution. The hierarchical solve's links integrated
  // Lambert's formula by the 3-point rule, low toward near sources by the same fraction
  // at every level: measured 0.9937, 0.9890, 0.9912 of the answer at rho 0.3, 0.75, 0.9.
  // With the 7-point rule for the transfer: 0.9976, 0.9964, 1.0005 (the LampRoom test
  // above, a cube lit from its centre with 384 elements, did not show it).
  for (const float rho : {0.3f, 0.75f, 0.9f}) {
    SceneDesc d = closedBox(Rgb(rho), Rgb(0.0f));
    d.shapes[0].toWorld = test::scaleMatrix(2.0, 2.0, 1.5);
    LightDesc lamp;
    lamp.type = LightType::Point;
    lamp.position = DVec3(1.2, 0.7, 0.7);
    lamp.intensity = Rgb(10.0f);  // W/sr
    d.lights.push_back(lamp);
    auto scene = prepareScene(d);
    RadiosityOptions o;  // hierarchical, with the hybrid's default budget and bound
    o.elementBudget = 2048;
    o.bfEpsilon = 2e-2;
    o.threads = 2;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    double power = 0.0;
    for (int32_t e : sol->leaves()) power += sol->mesh().node(e).area * sol->values(e, 0).total.x;
    const double exact = rho / (1.0 - rho) * 4.0 * kPiD * 10.0;
    std::printf(
        "[lamp room] off centre, rho %.2f: reflected power %.4f of rho / (1 - rho) flux, %zu elements\n", rho,
        power / exact, sol->elementCount());
    EXPECT_NEAR(power / exact, 1.0, 0.005) << "rho " << rho;
  }
}

TEST(Radiosity, InterreflectionHappensPerChannel) {
  // Same luminous reflectance, stronger colour: brighter, and B_c = E / (1 - rho_c).
  const Rgb coloured(0.9f, 0.3f, 0.1f);
  const Rgb grey(luminance(coloured));
  const Rgb L(1.0f);
  RunStats stats;
  auto sc = prepareScene(closedBox(coloured, L));
  auto sg = prepareScene(closedBox(grey, L));
  const auto solC = solveRadiosity(*sc, smallOptions(RadiosityMethod::Dense), nullptr, stats);
  const auto solG = solveRadiosity(*sg, smallOptions(RadiosityMethod::Dense), nullptr, stats);
  const Rgb E = kPi * L;
  EXPECT_LT(worstFront(*solC, E / (Rgb(1.0f) - coloured)), 1e-3);
  EXPECT_LT(worstFront(*solG, E / (Rgb(1.0f) - grey)), 1e-3);
  const int32_t e = solC->leaves().front();
  EXPECT_GT(luminance(solC->values(e, 0).total), 1.2f * luminance(solG->values(e, 0).total));
}

TEST(Radiosity, IterationBudgetStopsWithAWarning) {
  auto scene = prepareScene(closedBox(Rgb(0.99f), Rgb(1.0f)));
  for (RadiosityMethod m :
       {RadiosityMethod::Dense, RadiosityMethod::Progressive, RadiosityMethod::Hierarchical}) {
    RadiosityOptions o = smallOptions(m);
    o.dense = DenseMethod::GaussSeidel;
    o.maxIterations = 3;
    RunStats stats;
    Recorder obs;
    const auto sol = solveRadiosity(*scene, o, &obs, stats);
    ASSERT_EQ(obs.warnings.size(), 1u) << methodName(m);
    EXPECT_NE(obs.warnings[0].find("budget"), std::string::npos) << obs.warnings[0];
    EXPECT_EQ(stats.warnings.size(), 1u);
    EXPECT_LE(sol->iterations(), 3 * (m == RadiosityMethod::Hierarchical ? o.refineRounds : 1));
  }
}

TEST(Radiosity, SorConvergesFasterThanGaussSeidelAtHighAlbedo) {
  auto scene = prepareScene(closedBox(Rgb(0.99f), Rgb(1.0f)));
  RadiosityOptions o = smallOptions(RadiosityMethod::Dense);
  o.dense = DenseMethod::GaussSeidel;
  RunStats stats;
  const auto gs = solveRadiosity(*scene, o, nullptr, stats);
  o.sorOmega = 1.9f;
  const auto sor = solveRadiosity(*scene, o, nullptr, stats);
  o.dense = DenseMethod::Gmres;
  const auto gm = solveRadiosity(*scene, o, nullptr, stats);
  const Rgb E(kPi);
  EXPECT_LT(worstFront(*gs, E / 0.01f), 2e-3);
  EXPECT_LT(worstFront(*sor, E / 0.01f), 2e-3);
  EXPECT_LT(sor->iterations(), gs->iterations());
  EXPECT_LT(gm->iterations(), gs->iterations());
  std::printf("[rho 0.99] iterations: Gauss-Seidel %d, SOR(1.9) %d, GMRES %d\n", gs->iterations(),
              sor->iterations(), gm->iterations());
}

TEST(Radiosity, ProgressiveAmbientCorrectionImprovesAnEarlyStop) {
  auto scene = prepareScene(closedBox(Rgb(0.9f), Rgb(1.0f)));
  RadiosityOptions o = smallOptions(RadiosityMethod::Progressive);
  o.tolerance = 0.2;  // stop early: 20% of the power unshot
  RunStats stats;
  const auto plain = solveRadiosity(*scene, o, nullptr, stats);
  o.ambientCorrection = true;
  const auto corrected = solveRadiosity(*scene, o, nullptr, stats);
  const Rgb exact = Rgb(kPi) / 0.1f;
  const double ep = worstFront(*plain, exact), ec = worstFront(*corrected, exact);
  EXPECT_GT(ep, 0.05);
  EXPECT_LT(ec, 0.25 * ep);
}

/// Area-weighted mean radiosity per shape, both sides added (one of them is dark).
std::map<uint32_t, Rgb> shapeMeans(const RadiositySolution& sol) {
  std::map<uint32_t, Rgb> sum;
  std::map<uint32_t, double> area;
  for (int32_t e : sol.leaves()) {
    const ElementNode& n = sol.mesh().node(e);
    sum[n.shape] += n.area * (sol.values(e, 0).total + sol.values(e, 1).total);
    area[n.shape] += n.area;
  }
  for (auto& [s, v] : sum) v /= static_cast<float>(area[s]);
  return sum;
}

TEST(Radiosity, SolversAgreeOnTheCornellBox) {
  SceneDesc d = loadScene(RADRAY_SOURCE_DIR "/scenes/cornell-box/scene.xml");
  auto scene = prepareScene(d);
  std::map<RadiosityMethod, std::map<uint32_t, Rgb>> means;
  for (RadiosityMethod m :
       {RadiosityMethod::Dense, RadiosityMethod::Progressive, RadiosityMethod::Hierarchical}) {
    RadiosityOptions o;
    o.method = m;
    o.elementBudget = 256;
    o.threads = 2;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    means[m] = shapeMeans(*sol);
    for (const auto& [s, v] : means[m])
      std::printf("  %-12s %-10s B = (%.4f, %.4f, %.4f) W/m^2\n", methodName(m), scene->shapes[s].id.c_str(),
                  v.x, v.y, v.z);
    std::printf("[cornell] %-12s %zu elements, %llu links, %d iterations, %.2f s\n", methodName(m),
                sol->elementCount(), static_cast<unsigned long long>(sol->linkCount()), sol->iterations(),
                stats.stage("radiosity"));
  }
  const auto& ref = means[RadiosityMethod::Dense];
  ASSERT_GE(ref.size(), 7u);
  double worstP = 0.0, worstH = 0.0;
  for (const auto& [s, v] : ref) {
    if (maxComponent(v) <= 0.0f) continue;
    for (int c = 0; c < 3; ++c) {
      if (v[c] < 1e-3f * maxComponent(v)) continue;
      worstP = std::max(worstP, std::abs(double(means[RadiosityMethod::Progressive][s][c]) / v[c] - 1.0));
      worstH = std::max(worstH, std::abs(double(means[RadiosityMethod::Hierarchical][s][c]) / v[c] - 1.0));
    }
  }
  std::printf("[cornell] per-shape mean radiosity vs dense: progressive %.4f, hierarchical %.4f\n", worstP,
              worstH);
  // Measured (budget 256, 738 elements): progressive 2e-4 (same mesh and form factors,
  // different convergence), hierarchical 1.0e-2 (coarser links where the oracle allows).
  EXPECT_LT(worstP, 2e-3);
  EXPECT_LT(worstH, 0.02);
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

/// A large floor (20 x 20, albedo rho) and nothing else: no interreflection.
SceneDesc openFloor(float rho) {
  SceneDesc d;
  const int mat = test::addMaterial(d, "floor", Rgb(rho));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(10, 10, 1), mat);
  return d;
}

TEST(RadiositySources, DirectionalLampGivesIrradianceTimesCosine) {
  SceneDesc d = openFloor(0.5f);
  LightDesc sun;
  sun.type = LightType::Directional;
  sun.direction = glm::normalize(DVec3(1, 0, -2));  // the way light travels
  sun.irradiance = Rgb(3.0f, 2.0f, 1.0f);           // W/m^2 facing the light
  d.lights.push_back(sun);
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o = smallOptions(RadiosityMethod::Dense);
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  const float cosT = 2.0f / std::sqrt(5.0f);
  const Rgb expected = 0.5f * sun.irradiance * cosT;  // B = rho E_perp cos(theta)
  EXPECT_LT(worstFront(*sol, expected), 1e-5);
  EXPECT_LT(worstFront(*sol, expected, 1), 1e-5) << "all of it is direct";
  for (int32_t e : sol->leaves()) EXPECT_EQ(sol->values(e, 1).total, Rgb(0.0f)) << "the underside is dark";
}

TEST(RadiositySources, SpotLampLightsOnlyInsideItsCone) {
  SceneDesc d = openFloor(0.8f);
  LightDesc spot;
  spot.type = LightType::Spot;
  spot.position = DVec3(0, 0, 2);
  spot.direction = DVec3(0, 0, -1);
  spot.intensity = Rgb(10.0f);
  spot.cutoffDeg = 30.0;
  spot.falloffDeg = 30.0;  // a hard cone: radius 2 tan 30 = 1.155 on the floor
  d.lights.push_back(spot);
  auto scene = prepareScene(d);
  RunStats stats;
  RadiosityOptions o = smallOptions(RadiosityMethod::Hierarchical);
  o.minElementArea = 0.01;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  // Total reflected power = rho * flux into the cone = rho I 2 pi (1 - cos 30).
  double power = 0.0, outside = 0.0;
  for (int32_t e : sol->leaves()) {
    const ElementNode& n = sol->mesh().node(e);
    power += n.area * sol->values(e, 0).total.x;
    float far = 0.0f;
    for (int k = 0; k < 3; ++k) far = std::max(far, glm::length(Vec2(n.p[k])));
    if (glm::length(Vec2(n.centroid())) > 1.6f)
      outside = std::max(outside, double(sol->values(e, 0).total.x));
  }
  const double expected = 0.8 * 10.0 * 2 * kPiD * (1 - std::cos(kPiD / 6));
  EXPECT_NEAR(power / expected, 1.0, 0.02);
  EXPECT_EQ(outside, 0.0);
}

TEST(RadiositySources, AmbientLightArrivesThroughTheOpenSkyOnly) {
  const Rgb La(0.2f, 0.4f, 0.6f);  // W/(m^2 sr) from every direction outside the scene
  {
    SceneDesc d = openFloor(0.5f);
    d.render.ambient = La;
    auto scene = prepareScene(d);
    RunStats stats;
    const auto sol = solveRadiosity(*scene, smallOptions(RadiosityMethod::Dense), nullptr, stats);
    EXPECT_LT(worstFront(*sol, 0.5f * kPi * La), 1e-6) << "open sky: B = rho pi L_a";
    // Not in the direct part: the hybrid's ray pass leaves the ambient's first bounce
    // to the solution (it computes only lamps and emitters per pixel).
    for (int32_t e : sol->leaves()) EXPECT_EQ(sol->values(e, 0).direct, Rgb(0.0f)) << "ambient is not direct";
  }
  {
    SceneDesc d = closedBox(Rgb(0.5f), Rgb(0.0f));
    d.render.ambient = La;
    auto scene = prepareScene(d);
    RunStats stats;
    const auto sol = solveRadiosity(*scene, smallOptions(RadiosityMethod::Dense), nullptr, stats);
    for (int32_t e : sol->leaves()) EXPECT_EQ(sol->values(e, 0).total, Rgb(0.0f)) << "no way in";
  }
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

TEST(Radiosity, NoLightLeaksIntoAClosedBall) {
  // A closed tessellated ball inside an emitting box: its inside (the facets' back
  // sides) must stay exactly dark. Regression: shadow rays toward source points on the
  // wrong side of the receiver's tangent plane used to count as "visible".
  SceneDesc d = closedBox(Rgb(0.5f), Rgb(1.0f), 2.0);
  test::addShape(d, "ball", makeSphere(24, 12), test::scaleMatrix(0.8, 0.8, 0.8), 0);
  auto scene = prepareScene(d);
  RadiosityOptions o = smallOptions(RadiosityMethod::Dense);
  o.elementBudget = 64;
  RunStats stats;
  const auto sol = solveRadiosity(*scene, o, nullptr, stats);
  int ballLeaves = 0;
  for (int32_t e : sol->leaves()) {
    if (sol->mesh().node(e).shape != 1) continue;
    ++ballLeaves;
    EXPECT_EQ(sol->values(e, 1).total, Rgb(0.0f));
    EXPECT_GT(sol->values(e, 0).total.x, 0.0f);
  }
  EXPECT_GE(ballLeaves, 528);  // 528 input triangles, some split for aspect
}

TEST(Clustering, FurnaceWithManySmallPatchesStaysBalanced) {
  // A closed box with a tessellated ball (576 small patches) inside, everything of
  // albedo 0.5 emitting L: still a furnace, B = pi L / (1 - rho) on every visible side.
  // The ball's shadow makes the row sums depend on the shadow rays (4 per point), so
  // single elements scatter; the mean must hold, with and without clusters alike.
  SceneDesc d = closedBox(Rgb(0.5f), Rgb(1.0f), 2.0);
  ShapeDesc& ball = test::addShape(d, "ball", makeSphere(24, 12), test::scaleMatrix(0.8, 0.8, 0.8), 0);
  ball.emission = Rgb(1.0f);
  auto scene = prepareScene(d);
  const float exact = kPi / 0.5f;
  double worstOff = 0.0;
  uint64_t linksOff = 0;
  for (bool clustering : {false, true}) {
    RadiosityOptions o = smallOptions(RadiosityMethod::Hierarchical);
    o.clustering = clustering;
    o.elementBudget = 32;
    o.bfEpsilon = 0.05;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, nullptr, stats);
    double worst = 0.0, sum = 0.0, area = 0.0;
    for (int32_t e : sol->leaves()) {
      const double a = sol->mesh().node(e).area;
      const double b = sol->values(e, 0).total.x;  // front: the box's inside, the ball's outside
      worst = std::max(worst, std::abs(b / exact - 1.0));
      sum += a * b;
      area += a;
    }
    const double mean = std::abs(sum / area / exact - 1.0);
    std::printf(
        "[cluster furnace] clustering %d: %zu elements, %llu links (%llu cluster links), %.2f s, "
        "worst %.2e, mean %.2e\n",
        clustering, sol->elementCount(), static_cast<unsigned long long>(sol->linkCount()),
        static_cast<unsigned long long>(stats.counter("radiosity.cluster_links")), stats.stage("radiosity"),
        worst, mean);
    EXPECT_LT(mean, 1e-2);
    if (clustering) {
      EXPECT_GT(stats.counter("radiosity.cluster_links"), 0u);
      EXPECT_LT(sol->linkCount(), linksOff);
      EXPECT_LT(worst, worstOff + 0.02);
    } else {
      EXPECT_EQ(stats.counter("radiosity.cluster_links"), 0u);
      worstOff = worst;
      linksOff = sol->linkCount();
    }
  }
}

}  // namespace
}  // namespace radray
