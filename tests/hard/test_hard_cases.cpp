// The hard cases of issue 7 (scenes/hard/): scenes known to break renderers, each with
// the property a correct renderer must keep, for every method that applies. Tolerances
// come from measured values (stated beside each, 2 threads, Release, this machine).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/scene_desc.h"
#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "raytrace/prepared_scene.h"

namespace radray {
namespace {

const std::string kHard = std::string(RADRAY_SOURCE_DIR) + "/scenes/hard/";
const std::vector<std::string> kAllMethods = {"whitted", "path", "hybrid", "radiosity"};

struct RecordingObserver : Observer {
  std::vector<std::string> warnings;
  void diagnostic(Severity, const std::string& m) override { warnings.push_back(m); }
};

RenderResult render(const std::string& scene, const std::string& method, RenderOptions o = {},
                    RecordingObserver* obs = nullptr) {
  o.method = method;
  if (o.threads == 0) o.threads = 2;
  if (o.elements == 0) o.elements = 128;  // keeps the radiosity cases to a second each
  return renderScene(kHard + scene, o, obs);
}

bool allFinite(const Image& img) {
  for (float v : img.data())
    if (!std::isfinite(v)) return false;
  return true;
}

/// Largest |value| of the beauty R, G, B.
double maxBeauty(const Image& img) {
  double m = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      for (int c = 0; c < 3; ++c) m = std::max(m, std::abs(static_cast<double>(img.at(x, y, c))));
  return m;
}

double meanChannel(const Image& img, int c) {
  double s = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) s += img.at(x, y, c);
  return s / (static_cast<double>(img.width()) * img.height());
}

/// relMSE of the beauty (DESIGN.md section 7): mean of (x - r)^2 / (r^2 + 0.01).
double relMse(const Image& a, const Image& ref) {
  double s = 0.0;
  for (int y = 0; y < ref.height(); ++y)
    for (int x = 0; x < ref.width(); ++x)
      for (int c = 0; c < 3; ++c) {
        const double r = ref.at(x, y, c), d = a.at(x, y, c) - r;
        s += d * d / (r * r + 0.01);
      }
  return s / (3.0 * ref.width() * ref.height());
}

bool anyContains(const std::vector<std::string>& v, const std::string& needle) {
  for (const auto& s : v)
    if (s.find(needle) != std::string::npos) return true;
  return false;
}

// ---------------------------------------------------------------------------------
// High albedo in a closed room: B = E / (1 - rho).

TEST(HardFurnace, RadiositySolversConvergeAtAlbedo099) {
  // Measured (8x8, 96 elements): dense 100.0001 (GMRES, 1 restart cycle), hierarchical
  // 99.978 (419 gathers), progressive 99.972 (230 shots): all within 0.03%; asserted 0.1%.
  // The residual history is reported as radiosity.iterations and residual counters.
  for (const std::string solver : {"dense", "hierarchical", "progressive"}) {
    RenderOptions o;
    o.solver = solver;
    o.elements = 96;
    RecordingObserver obs;
    const RenderResult r = render("furnace_099.json", "radiosity", o, &obs);
    const double g = meanChannel(r.image, 1);
    std::printf("[measured] furnace 0.99 radiosity %s: mean %.6f iterations %llu\n", solver.c_str(), g,
                static_cast<unsigned long long>(r.stats.counter("radiosity.iterations")));
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_GT(r.stats.counter("radiosity.iterations"), 0u) << solver;
    // progressive stops at its shot budget with a warning (report it; the value is then
    // a lower bound); dense and hierarchical converge to their 1e-4 tolerance.
    if (solver == "progressive" && !r.stats.warnings.empty()) {
      EXPECT_TRUE(anyContains(r.stats.warnings, "budget")) << r.stats.warnings.front();
      EXPECT_LE(g, 100.0 * 1.001);
    } else {
      EXPECT_NEAR(g, 100.0, 0.001 * 100.0) << solver;
    }
  }
}

TEST(HardFurnace, HybridAtAlbedo099) {
  RenderOptions o;
  o.elements = 96;
  o.spp = 16;
  const RenderResult r = render("furnace_099.json", "hybrid", o);
  const double g = meanChannel(r.image, 1);
  std::printf("[measured] furnace 0.99 hybrid: mean %.6f\n", g);
  EXPECT_TRUE(allFinite(r.image));
  // Lamp-sample noise only (the walls are the lamp): measured 99.989 (0.01%); asserted 0.5%.
  EXPECT_NEAR(g, 100.0, 0.005 * 100.0);
}

TEST(HardFurnace, DenseAtAlbedo0999) {
  RenderOptions o;
  o.solver = "dense";
  o.elements = 96;
  const RenderResult r = render("furnace_0999.json", "radiosity", o);
  const double g = meanChannel(r.image, 1);
  std::printf("[measured] furnace 0.999 dense: mean %.6f\n", g);
  // Measured 1000.013 (1.3e-5 relative); asserted 0.1% (the solver's 1e-4 tolerance x 10).
  EXPECT_NEAR(g, 1000.0, 0.001 * 1000.0);
}

TEST(HardFurnace, PathTracerStaysUnbiasedAtAlbedo099) {
  // Russian roulette, no depth cut (max_depth 65536): E[L] = 100. Measured mean over
  // 64 pixels x 64 spp: 99.83 (0.17% low); asserted 3% (several standard errors).
  RenderOptions o;
  o.spp = 64;
  const RenderResult r = render("furnace_099.json", "path", o);
  const double g = meanChannel(r.image, 1);
  std::printf("[measured] furnace 0.99 path: mean %.6f\n", g);
  EXPECT_TRUE(allFinite(r.image));
  EXPECT_NEAR(g, 100.0, 0.03 * 100.0);
}

TEST(HardFurnace, SolversStopAtTheirBudgetWithAWarning) {
  const auto scene = prepareScene(loadScene(kHard + "furnace_0999.json"));
  for (RadiosityMethod m : {RadiosityMethod::Dense, RadiosityMethod::Hierarchical, RadiosityMethod::Progressive}) {
    RadiosityOptions o;
    o.method = m;
    o.elementBudget = 96;
    o.maxIterations = 2;
    o.dense = DenseMethod::GaussSeidel;
    RecordingObserver obs;
    RunStats stats;
    const auto sol = solveRadiosity(*scene, o, &obs, stats);
    EXPECT_TRUE(anyContains(obs.warnings, "budget")) << static_cast<int>(m);
    EXPECT_FALSE(sol->residuals().empty()) << static_cast<int>(m);
    for (double res : sol->residuals()) EXPECT_TRUE(std::isfinite(res));
  }
}

// ---------------------------------------------------------------------------------
// Touching patches: a closed box standing on a lit floor. The camera is inside the box
// looking down at the floor under it: no light may get there.

TEST(HardContact, NoLightUnderABoxStandingOnTheFloor) {
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("box_on_floor.json", m);
    const double mx = maxBeauty(r.image);
    std::printf("[measured] box_on_floor %s: max %.3g\n", m.c_str(), mx);
    EXPECT_TRUE(allFinite(r.image)) << m;
    if (m == "radiosity" || m == "hybrid") continue;  // see the DISABLED_ test below
    EXPECT_EQ(mx, 0.0) << m;  // measured exactly 0 for whitted and path
  }
}

// RADIOSITY BUG (reported, radiosity/ is not ours to edit): the solution leaks light
// under a box standing on the floor. Measured max under the box at 128 elements:
// radiosity 1.22, hybrid 0.96 (1.49 and 1.25 at the default 1024; the lit floor is ~1.5-3): floor elements straddling the contact line
// (and the box's bottom face, coincident with the floor) get a lit value that Gouraud
// interpolation carries under the box. Expected: 0 (whitted and path give exactly 0).
TEST(HardContact, DISABLED_RadiosityNoLightUnderABoxStandingOnTheFloor) {
  for (const std::string m : {"radiosity", "hybrid"}) {
    const RenderResult r = render("box_on_floor.json", m);
    EXPECT_LE(maxBeauty(r.image), 1e-3) << m;
  }
}

// ---------------------------------------------------------------------------------
// Thin and coincident walls between a lit and an unlit room.

void expectDarkRoom(const std::string& scene, bool withSolution) {
  for (const auto& m : kAllMethods) {
    if ((m == "radiosity" || m == "hybrid") != withSolution) continue;
    const RenderResult r = render(scene, m);
    const double mx = maxBeauty(r.image);
    std::printf("[measured] %s %s: max %.3g\n", scene.c_str(), m.c_str(), mx);
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(mx, 0.0) << scene << " " << m;
  }
}

TEST(HardThinWall, NoLightThroughAThinWall) { expectDarkRoom("thin_wall.json", false); }
TEST(HardThinWall, NoLightThroughCoincidentFaces) { expectDarkRoom("coincident_wall.json", false); }
TEST(HardThinWall, RadiosityNoLightThroughAThinWall) { expectDarkRoom("thin_wall.json", true); }
// RADIOSITY BUG (reported): with a zero-thickness wall (two coincident faces back to
// back) light crosses into the unlit room: measured max 0.0089 for radiosity and hybrid
// (whitted and path: exactly 0; the 1 mm wall: 0 for every method).
TEST(HardThinWall, DISABLED_RadiosityNoLightThroughCoincidentFaces) { expectDarkRoom("coincident_wall.json", true); }

// ---------------------------------------------------------------------------------
// Slivers and near-zero-area triangles.

TEST(HardSlivers, FiniteWithTheZeroAreaTriangleWarnedAbout) {
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("slivers.json", m);
    std::printf("[measured] slivers %s: max %.4g nonfinite %llu\n", m.c_str(), maxBeauty(r.image),
                static_cast<unsigned long long>(r.stats.counter("samples.nonfinite")));
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u) << m;
    EXPECT_TRUE(anyContains(r.stats.warnings, "degenerate triangle")) << m;
    EXPECT_GT(maxBeauty(r.image), 0.0) << m;  // the floor is lit
  }
}

// ---------------------------------------------------------------------------------
// Scale: radiance is scale-free with area lamps.

TEST(HardScale, SameImageAt1em4And1And1e5) {
  // Measured relMSE against scale 1: whitted and path < 6e-15, hybrid < 3e-9, radiosity
  // < 2e-7; asserted 1e-2 (the seeds are the same, so only float rounding differs).
  for (const auto& m : kAllMethods) {
    RenderOptions o;
    o.elements = 256;
    const RenderResult ref = render("scale_1.json", m, o);
    for (const std::string s : {"scale_1e-4.json", "scale_1e5.json"}) {
      const RenderResult r = render(s, m, o);
      const double e = relMse(r.image, ref.image);
      std::printf("[measured] %s %s: relMSE vs scale 1 %.3g, mean %.5f vs %.5f\n", s.c_str(), m.c_str(), e,
                  meanChannel(r.image, 0), meanChannel(ref.image, 0));
      EXPECT_TRUE(allFinite(r.image)) << m << " " << s;
      EXPECT_LT(e, 1e-2) << m << " " << s;
    }
  }
}

// ---------------------------------------------------------------------------------
// Extreme materials and grazing angles.

TEST(HardMaterials, WhiteFurnaceIsEnergyBounded) {
  // Uniform ambient radiance 1: no surface may send back more than it receives.
  RenderOptions o;
  o.spp = 64;
  const RenderResult r = render("extreme_materials.json", "path", o);
  EXPECT_TRUE(allFinite(r.image));
  EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u);
  // Per sphere quadrant: mean over its pixels (sky pixels are exactly 1). Measured at
  // 64 spp: n_s 1e5 0.858, GGX 1e-4 0.978, GGX 1 0.686, Beckmann 1e-4 0.973; asserted 1.03.
  const int w = r.image.width(), h = r.image.height();
  for (int q = 0; q < 4; ++q) {
    double sum = 0.0;
    int n = 0;
    for (int y = (q / 2) * h / 2; y < (q / 2 + 1) * h / 2; ++y)
      for (int x = (q % 2) * w / 2; x < (q % 2 + 1) * w / 2; ++x) {
        sum += r.image.at(x, y, 1);
        ++n;
      }
    std::printf("[measured] extreme material quadrant %d: mean %.5f\n", q, sum / n);
    EXPECT_LE(sum / n, 1.0 + 0.03) << "quadrant " << q;
  }
  const RenderResult rw = render("extreme_materials.json", "whitted");
  EXPECT_TRUE(allFinite(rw.image));
  EXPECT_EQ(rw.stats.counter("samples.nonfinite"), 0u);
}

// RADIOSITY BUG (reported): the solve of four spheres under ambient light does not
// finish (stuck at "radiosity: 0%" for > 30 s at 128 elements; an earlier run of this
// suite reached 8 GB RSS here). Expected: a solve of a second, finite pixels.
TEST(HardMaterials, DISABLED_HybridOnSpheresUnderAmbientLightFinishes) {
  const RenderResult r = render("extreme_materials.json", "hybrid");
  EXPECT_TRUE(allFinite(r.image));
}

TEST(HardMaterials, GrazingAt899DegreesIsFinite) {
  // Regression: GGX D(h) with alpha 1e-4 rounded its denominator to 0 at h = n (inf).
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("grazing.json", m);
    std::printf("[measured] grazing %s: max %.4g nonfinite %llu\n", m.c_str(), maxBeauty(r.image),
                static_cast<unsigned long long>(r.stats.counter("samples.nonfinite")));
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u) << m;
  }
}

// ---------------------------------------------------------------------------------
// Extreme light.

TEST(HardLight, BrightAndTinyLampsAreFiniteAndConverge) {
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("bright_lamp.json", m);
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u) << m;
  }
  // Converging: the relMSE between two independent path-traced halves falls as 1/spp.
  auto halves = [](int spp) {
    RenderOptions a, b;
    a.spp = b.spp = spp;
    a.seed = 1;
    b.seed = 2;
    return relMse(render("bright_lamp.json", "path", a).image, render("bright_lamp.json", "path", b).image);
  };
  const double e64 = halves(64), e256 = halves(256);
  std::printf("[measured] bright_lamp path halves relMSE 64 spp %.3g, 256 spp %.3g\n", e64, e256);
  // 1/spp predicts a ratio of 0.25; asserted < 0.5 (a non-converging estimator stays ~1).
  EXPECT_LT(e256, 0.5 * e64);
}

// ---------------------------------------------------------------------------------
// Degenerate input.

TEST(HardDegenerate, InfiniteVertexIsAClearError) {
  try {
    render("degenerate_inf_vertex.json", "whitted");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'positions[1]' does not fit a float"), std::string::npos) << e.what();
    EXPECT_GT(e.loc().line, 0);
  }
}

TEST(HardDegenerate, OverflowingTransformIsAClearErrorNamingTheShape) {
  try {
    render("degenerate_overflow_transform.json", "whitted");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("shape 'huge' is too large for single precision"), std::string::npos)
        << e.what();
  }
}

TEST(HardDegenerate, ZeroAreaOnlyShapeIsAClearError) {
  try {
    render("degenerate_zero_area.json", "whitted");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("has no triangle of non-zero area"), std::string::npos) << e.what();
  }
}

TEST(HardDegenerate, InvertedOneSidedFloorIsBlackAndFinite) {
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("degenerate_inverted.json", m);
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(maxBeauty(r.image), 0.0) << m;
  }
}

TEST(HardDegenerate, NanVerticesInAMeshFileAreDroppedWithAWarning) {
  for (const auto& m : kAllMethods) {
    const RenderResult r = render("degenerate_nan_obj.json", m);
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u) << m;
    EXPECT_TRUE(anyContains(r.stats.warnings, "nan_vertex.obj")) << m;
  }
}

TEST(HardDegenerate, EmptyMeshAndZeroNormalsAreWarnedAboutByName) {
  SceneDesc d;
  ShapeDesc empty;
  empty.id = "nothing";
  empty.mesh = std::make_shared<TriMesh>();
  d.shapes.push_back(empty);
  ShapeDesc zn;
  zn.id = "zero_normals";
  auto mesh = std::make_shared<TriMesh>();
  mesh->positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  mesh->normals = {Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
  mesh->indices = {UVec3(0, 1, 2)};
  zn.mesh = mesh;
  d.shapes.push_back(zn);
  const auto scene = prepareScene(d);
  std::vector<std::string> w;
  for (const auto& x : scene->warnings) w.push_back(x.message);
  EXPECT_TRUE(anyContains(w, "shape 'nothing' has no triangles")) << ::testing::PrintToString(w);
  EXPECT_TRUE(anyContains(w, "shape 'zero_normals': 3 zero-length normals")) << ::testing::PrintToString(w);
}

}  // namespace
}  // namespace radray
