// The hard cases of issue 7 (scenes/hard/): scenes known to break renderers, each with
// the property a correct renderer must keep, for every method that applies. Tolerances
// come from measured values (stated beside each, 2 threads, Release, this machine).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/memory.h"
#include "core/scene_desc.h"
#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "raytrace/lights.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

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

/// Largest |pixel / expected - 1| of the beauty's channels.
double worstRelative(const Image& img, double expected) {
  double w = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x)
      for (int c = 0; c < 3; ++c) w = std::max(w, std::abs(img.at(x, y, c) / expected - 1.0));
  return w;
}

/// Renders `file` with each (method, --gather rays) of `methods` at default settings
/// and checks every pixel within `bound` of 1/(1 - rho), with no warning.
void expectFurnaceEveryPixel(const std::string& file, double rho, double bound,
                             const std::vector<std::pair<std::string, int>>& methods) {
  for (const auto& [method, gather] : methods) {
    RenderOptions o;
    o.method = method;
    o.gather = gather;
    o.threads = 2;
    const RenderResult r = renderScene(kHard + file, o);
    const double expected = 1.0 / (1.0 - rho), worst = worstRelative(r.image, expected);
    std::printf("[measured] %s %s gather %d: mean %.6g, worst pixel %.3g %%\n", file.c_str(), method.c_str(),
                gather, meanChannel(r.image, 1), 100.0 * worst);
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_LE(worst, bound) << file << " " << method << " gather " << gather;
    EXPECT_TRUE(r.stats.warnings.empty()) << r.stats.warnings.front();
  }
}

TEST(HardFurnace, EveryPixelOfTheCubeAtDefaultSettings) {
  // Issue 16: a closed cube seen from near one face, every method that claims
  // convergence at its default settings (no element or epsilon override): every pixel
  // within 1 % of 1/(1 - rho) for rho <= 0.99 and within 2 % at 0.999. Measured at
  // 16 x 16 (2 threads): rho 0.9 all within 0.07 %, 0.99 within 0.02 %, 0.999 within
  // 0.16 % (hybrid, its vertex gather's solve at link epsilon 2e-2) and 0.03 %
  // (radiosity, hybrid --gather). Before the stopping rule looked at four successive
  // ratios, the hybrid at 0.999 was 3.8 % low everywhere: one fast-falling gather after
  // the re-refinement had stopped the solve.
  const std::vector<std::pair<std::string, int>> all = {{"hybrid", 0}, {"hybrid", 16}, {"radiosity", 0}};
  expectFurnaceEveryPixel("furnace_cube_09.json", 0.9, 0.01, all);
  expectFurnaceEveryPixel("furnace_cube_099.json", 0.99, 0.01, all);
  expectFurnaceEveryPixel("furnace_cube_0999.json", 0.999, 0.02, all);
}

TEST(HardFurnace, AMirrorLidReturnsItsLightThroughTheMirrorPasses) {
  // Issue 16: the cube with its lid a perfect mirror (kr = rho, emitting too); every
  // pixel is still 1/(1 - rho). The solve follows the light the lid passes on (D S+ D)
  // by mirror passes until what the rest would add is under its bound: 10 passes at
  // 0.9. Measured worst pixels at default settings: radiosity 1.9 %, hybrid 1.9 %
  // (means 9.93 and 9.99). With one coarser pre-solve they were 7.1 and 7.6.
  expectFurnaceEveryPixel("furnace_mirror_lid_09.json", 0.9, 0.03, {{"hybrid", 0}, {"radiosity", 0}});
  // At 0.99 each pass returns 0.93 of the last one's light: the 64 passes of the
  // default stop short, with a warning. Measured at 128 elements: radiosity 111.2 and
  // hybrid 110.9 (the per-bounce error of reading the walls through the lid, about
  // +0.07 % at this resolution, magnified a hundredfold; at the default 2,048
  // elements radiosity 92.8, hybrid 104.1). With one pre-solve: 12.7 and 14.2.
  for (const std::string method : {"radiosity", "hybrid"}) {
    RecordingObserver obs;
    const RenderResult r = render("furnace_mirror_lid_099.json", method, {}, &obs);
    const double mean = meanChannel(r.image, 1);
    std::printf("[measured] mirror lid 0.99 %s: mean %.4g\n", method.c_str(), mean);
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_NEAR(mean, 100.0, 15.0) << method;
    EXPECT_TRUE(anyContains(obs.warnings, "in the last of its 64 mirror passes")) << method;
  }
}

TEST(HardFurnace, EveryPixelOfTheSphereAtDefaultSettings) {
  // Issue 16: a closed sphere of 528 flat facets, albedo 0.9, where every patch sees every
  // other and cluster links carry most of the light. Measured worst pixels: hybrid
  // 0.09 %, hybrid --gather 16 0.01 %, radiosity 0.02 %. With the 26-direction cluster
  // tables the hybrid was 2.3 % low (their quantised cosines lit the outside of the
  // sphere's own patches), 13 % low at 1,224 facets.
  expectFurnaceEveryPixel("furnace_sphere_09.json", 0.9, 0.01,
                          {{"hybrid", 0}, {"hybrid", 16}, {"radiosity", 0}});
}

TEST(HardFurnace, ASmallMemoryLimitCapsTheLinks) {
  // Issue 17: the solve plans its links to fit --memory-limit. The furnace sphere (528
  // facets, albedo 0.9) with a limit 4 MB over what the test process holds before it
  // loads the scene: at 80 bytes a link, about 10,000 (hybrid) and 52,000 (radiosity) in a Release build,
  // against the 1.2 M it makes unlimited. Refinement stops there with a warning naming
  // the limit. What is left past the budget is linked where it stands, its near pairs
  // by sampled links (solve_hierarchical.cpp, sampleNear), and the light stays: measured
  // mean 10.02 (hybrid) and 10.01 (radiosity) for 1/(1 - rho) = 10, where the clusters'
  // point kernel for near pairs had kept 2.5 and 1.8.
  for (const char* method : {"hybrid", "radiosity"}) {
    RenderOptions o;
    o.method = method;
    o.threads = 2;
    o.memoryLimit = residentBytes() + (uint64_t(4) << 20);
    const RenderResult r = renderScene(kHard + "furnace_sphere_09.json", o);
    const double mean = meanChannel(r.image, 1);
    std::printf(
        "[measured] furnace sphere, memory limit +4 MB, %s: link budget %llu, links %llu, mean %.6g\n",
        method, static_cast<unsigned long long>(r.stats.counter("radiosity.link_budget")),
        static_cast<unsigned long long>(r.stats.counter("radiosity.links")), mean);
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_TRUE(anyContains(r.stats.warnings, "links: set by the memory limit of ")) << method;
    // The budget depends on what the process holds when linking begins (under
    // AddressSanitizer the load alone passes the 4 MB: a budget of 1 link, all of it
    // linked where it stands), so only its ceiling is asserted.
    EXPECT_LT(r.stats.counter("radiosity.link_budget"), 200000u);
    EXPECT_NEAR(mean, 10.0, 0.2) << method;
  }
}

TEST(HardFurnace, TheLightStaysWhenRefinementStopsAtTheLinkBudget) {
  // Issue 16's budget item: past the link budget every pair is linked where it stands.
  // Near pairs (bounding spheres that overlap: neighbours on the sphere, the cube's
  // faces at an edge) took the clusters' point kernel between centres, which carries a
  // few percent of their exchange: the sphere at albedo 0.9 rendered 1.43 (radiosity,
  // budget 2,000) for 10. Their sampled links keep it. Measured (radiosity / hybrid),
  // mean and worst pixel: sphere at budget 1 -0.03 % / 0.21 %, at 2,000 -0.57 % / 0.72 %;
  // cube at 1 -0.52 % / 0.55 % and -0.44 % / 0.70 %; at 2,000 -0.01 % and -0.10 % / 0.54 %.
  // (Albedo 0.99 magnifies what the far links' kernel still misses: at budget 2,000 the
  // sphere is 6.5 % low, docs/hard-cases.md.)
  for (const char* file : {"furnace_sphere_09.json", "furnace_cube_09.json"})
    for (const char* method : {"radiosity", "hybrid"})
      for (const uint64_t budget : {uint64_t(1), uint64_t(2000)}) {
        RenderOptions o;
        o.method = method;
        o.threads = 2;
        o.linkBudget = budget;
        const RenderResult r = renderScene(kHard + file, o);
        const double mean = meanChannel(r.image, 1), worst = worstRelative(r.image, 10.0);
        std::printf(
            "[measured] %s %s link budget %llu: mean %.6g, worst pixel %.3g %%, sampled near pairs %llu\n",
            file, method, static_cast<unsigned long long>(budget), mean, 100.0 * worst,
            static_cast<unsigned long long>(r.stats.counter("radiosity.near_pairs")));
        EXPECT_TRUE(allFinite(r.image));
        EXPECT_TRUE(anyContains(r.stats.warnings, "link budget")) << file << " " << method << " " << budget;
        if (budget == 1) EXPECT_GT(r.stats.counter("radiosity.near_pairs"), 0u);
        EXPECT_NEAR(mean, 10.0, 0.1) << file << " " << method << " " << budget;
        EXPECT_LE(worst, 0.02) << file << " " << method << " " << budget;
      }
}

TEST(HardFurnaceSlow, EveryPixelOfTheSphereAtAlbedo099) {
  // Measured worst pixel: hybrid 0.06 % (15 s under load). --gather 16 and radiosity
  // (0.02 %, 0.01 %) reach the link budget here, with a warning, so they are left out.
  expectFurnaceEveryPixel("furnace_sphere_099.json", 0.99, 0.01, {{"hybrid", 0}});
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
  for (RadiosityMethod m :
       {RadiosityMethod::Dense, RadiosityMethod::Hierarchical, RadiosityMethod::Progressive}) {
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
    EXPECT_EQ(mx, 0.0) << m;  // measured exactly 0 for every method
  }
}

TEST(HardContact, NoLightUnderABoxAtCoarseLinkBounds) {
  // Coarse link bounds keep cluster links high in the tree, where a few random ray pairs
  // missed the floor under the box (0.0018 from a bound of 7e-3 up, before the contact
  // patches got their own rays in the clusters' visibility).
  for (double eps : {7e-3, 2e-2, 1e-1})
    for (const std::string m : {"radiosity", "hybrid"}) {
      RenderOptions o;
      o.linkEpsilon = eps;
      const RenderResult r = render("box_on_floor.json", m, o);
      EXPECT_EQ(maxBeauty(r.image), 0.0) << m << " link epsilon " << eps;
    }
}

// The floor under the box, for every solver, both displays and a coarse and a fine mesh.
// Before: 1.22 (radiosity) and 0.96 (hybrid) at 128 elements: Gouraud vertex values on the
// contact line averaged the lit floor outside with the dark floor inside, and at 1024
// elements 5e-5 (flat, every solver): shadow rays stopping 1e-4 of their length short
// of source points within ~3e-5 m of the box passed under its side. Now the vertex
// values are split along the contact line and the rays reach their (offset) targets:
// measured exactly 0 in every case below (the lit floor is ~1.5-3). Asserted <= 1e-6,
// far below any visible leak and far above float rounding.
/// Max pixel of `scene` for every solver, both displays, a coarse and a finer mesh.
void expectDarkEverySolver(const std::string& scene, double tol, bool shadowConstraints = false) {
  struct Case {
    std::string solver;
    int elements;
  };
  // One file per test: ctest -j runs the two variants of a scene at once.
  const std::string sol =
      std::string(RADRAY_BINARY_DIR) + "/hard_" + scene + (shadowConstraints ? "_sc" : "") + ".sol";
  for (const Case& c : {Case{"hierarchical", 128}, Case{"hierarchical", 1024}, Case{"dense", 128},
                        Case{"progressive", 128}}) {
    RenderOptions so;
    so.solver = c.solver;
    so.elements = c.elements;
    so.threads = 2;
    so.shadowConstraints = shadowConstraints;
    solveScene(kHard + scene, so, sol);  // one solve, four displays of it
    for (const std::string m : {"radiosity", "hybrid"})
      for (const std::string sh : {"flat", "gouraud"}) {
        RenderOptions o = so;
        o.solution = sol;
        o.shading = sh;
        const RenderResult r = render(scene, m, o);
        const double mx = maxBeauty(r.image);
        std::printf("[measured] %s %s %d %s %s%s: max %.3g\n", scene.c_str(), c.solver.c_str(), c.elements,
                    m.c_str(), sh.c_str(), shadowConstraints ? " shadow-constraints" : "", mx);
        EXPECT_TRUE(allFinite(r.image));
        EXPECT_LE(mx, tol) << scene << " " << c.solver << " " << c.elements << " " << m << " " << sh;
      }
  }
  std::remove(sol.c_str());
}

TEST(HardContact, RadiosityNoLightUnderABoxStandingOnTheFloor) {
  expectDarkEverySolver("box_on_floor.json", 1e-6);
}

// The same with the point lamp's shadow edges in the mesh (issue 3). Before: hierarchical
// max 0.00219 at 128 and 0.00226 at 1024 elements (every display), dense and progressive
// 0: one visible fraction per cluster pair lit the inside of the (two-sided) box through
// cluster links whose receiver held its walls, and the floor under it sees that inside.
// Now partly visible cluster links are split (docs/radiosity.md section 8): measured
// exactly 0 in every case.
TEST(HardContact, RadiosityNoLightUnderABoxStandingOnTheFloorWithShadowConstraints) {
  expectDarkEverySolver("box_on_floor.json", 1e-6, true);
}

// ---------------------------------------------------------------------------------
// Perpendicular walls sharing an edge (shared_edge.json): the edge is the line between
// image rows 23 and 24. A seam is a strip along the edge darker or brighter than the
// trend a little way off it; the trend is the path tracer's.

double rowMean(const Image& img, int y) {
  double s = 0.0;
  for (int x = 0; x < img.width(); ++x) s += img.at(x, y, 1);
  return s / img.width();
}

/// Mean of the two rows along the edge over the mean of rows 3-4 pixels off it (both sides).
double seamContrast(const Image& img) {
  const double strip = 0.5 * (rowMean(img, 23) + rowMean(img, 24));
  const double off = 0.25 * (rowMean(img, 19) + rowMean(img, 20) + rowMean(img, 27) + rowMean(img, 28));
  return strip / off;
}

TEST(HardSharedEdge, NoSeamAlongTheEdgeOfPerpendicularWalls) {
  RenderOptions ref;
  ref.spp = 512;
  const RenderResult p = render("shared_edge.json", "path", ref);
  const double cRef = seamContrast(p.image);
  // The edge strip is darker than the rows off it (the lamp's 1/r^3 falls toward the
  // edge): measured 0.903 at 1024 spp, rows 23 and 24 equal to 0.2% (the floor and the
  // wall are mirror images), so the path noise in the contrast is ~0.002.
  std::printf("[measured] shared_edge path: contrast %.4f (rows 23 %.4f 24 %.4f 19 %.4f 28 %.4f)\n", cRef,
              rowMean(p.image, 23), rowMean(p.image, 24), rowMean(p.image, 19), rowMean(p.image, 28));
  // Measured contrast (reference 0.903) at 128 / 512 / 2048 / 8192 elements: radiosity flat
  // 0.976 / 0.947 / 0.920 / 0.905, Gouraud 0.957 / 0.954 / 0.930 / 0.913, hybrid 0.925 /
  // 0.920 / 0.913 / 0.907: the element average of a gradient, converging on the reference
  // as the mesh refines, never a strip off the trend. A seam (a point-to-point form factor's
  // 1/r^2 at the edge, or shadow rays self-occluded in the corner) moves the strip alone.
  // Asserted at 2048: radiosity within 0.04 of the reference, hybrid (exact direct) 0.02.
  struct Case {
    std::string method, shading;
    double tol;
  };
  for (const Case& c : {Case{"radiosity", "flat", 0.04}, Case{"radiosity", "gouraud", 0.04},
                        Case{"hybrid", "gouraud", 0.02}}) {
    RenderOptions o;
    o.elements = 2048;
    o.shading = c.shading;
    const RenderResult r = render("shared_edge.json", c.method, o);
    const double cm = seamContrast(r.image);
    std::printf(
        "[measured] shared_edge %s %s: contrast %.4f (ref %.4f), rows 23 %.4f 24 %.4f 19 %.4f 28 %.4f\n",
        c.method.c_str(), c.shading.c_str(), cm, cRef, rowMean(r.image, 23), rowMean(r.image, 24),
        rowMean(r.image, 19), rowMean(r.image, 28));
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_NEAR(cm, cRef, c.tol) << c.method << " " << c.shading;
    // Floor and wall are mirror images: the rows either side of the edge agree (no
    // one-sided seam); measured within 0.1% for every method, asserted 1%.
    EXPECT_NEAR(rowMean(r.image, 23) / rowMean(r.image, 24), 1.0, 0.01) << c.method << " " << c.shading;
  }
}

// ---------------------------------------------------------------------------------
// T-junctions (t_junction.json): a coarse and a fine mesh of one plane side by side,
// the seam between image columns 23 and 24.

double colMean(const Image& img, int x, int y0, int y1) {
  double s = 0.0;
  for (int y = y0; y < y1; ++y) s += img.at(x, y, 1);
  return s / (y1 - y0);
}

/// Seam columns (23, 24) over the columns 3-4 pixels off it on both sides, rows 4-43.
double seamOverOff(const Image& img) {
  const double seam = 0.5 * (colMean(img, 23, 4, 44) + colMean(img, 24, 4, 44));
  const double off = 0.25 * (colMean(img, 19, 4, 44) + colMean(img, 20, 4, 44) + colMean(img, 27, 4, 44) +
                             colMean(img, 28, 4, 44));
  return seam / off;
}

TEST(HardTJunction, NoCrackOrLeakAtTheSeamOfACoarseAndAFineMesh) {
  RenderOptions ref;
  ref.spp = 16;
  const double cRef = seamOverOff(render("t_junction.json", "path", ref).image);
  std::printf("[measured] t_junction path: seam/off %.4f\n", cRef);
  for (const std::string m : {"whitted", "path", "radiosity", "hybrid"})
    for (const std::string sh : {"", "flat", "gouraud"}) {
      // whitted and path shade the shape as it says; the solution is read flat or Gouraud.
      if ((sh.empty()) != (m == "whitted" || m == "path")) continue;
      RenderOptions o;
      o.shading = sh;
      o.elements = 256;
      const RenderResult r = render("t_junction.json", m, o);
      EXPECT_TRUE(allFinite(r.image)) << m;
      // Over the plane (rows and columns 4-43 of 48 are inside it): no background
      // (black, nothing hit) shows through the seam. Measured min 0.114-0.154; asserted > 0.05.
      double minPix = 1e30;
      for (int y = 4; y < 44; ++y)
        for (int x = 4; x < 44; ++x) minPix = std::min(minPix, static_cast<double>(r.image.at(x, y, 1)));
      // No crack (a darker seam) and no leak of the lamp under the plane (a brighter one):
      // the seam follows the reference's trend. Measured: the reference 1.0311 is exact
      // (point lamps, one plane: direct light only, so path has no noise and whitted, path
      // and hybrid agree to 4 digits); radiosity flat 1.035 and Gouraud 1.048 (element
      // averages across the lamp's gradient); asserted within 0.03.
      const double c = seamOverOff(r.image);
      std::printf("[measured] t_junction %s %s: min %.4g seam/off %.4f cols 22-25 %.4f %.4f %.4f %.4f\n",
                  m.c_str(), sh.c_str(), minPix, c, colMean(r.image, 22, 4, 44), colMean(r.image, 23, 4, 44),
                  colMean(r.image, 24, 4, 44), colMean(r.image, 25, 4, 44));
      EXPECT_GT(minPix, 0.05) << m << " " << sh;
      EXPECT_NEAR(c, cRef, 0.03) << m << " " << sh;
    }
}

// ---------------------------------------------------------------------------------
// Thin and coincident walls between a lit and an unlit room.

void expectDarkRoom(const std::string& scene, bool withSolution, double tol = 0.0) {
  for (const auto& m : kAllMethods) {
    if ((m == "radiosity" || m == "hybrid") != withSolution) continue;
    const RenderResult r = render(scene, m);
    const double mx = maxBeauty(r.image);
    std::printf("[measured] %s %s: max %.3g\n", scene.c_str(), m.c_str(), mx);
    EXPECT_TRUE(allFinite(r.image)) << m;
    EXPECT_LE(mx, tol) << scene << " " << m;
  }
}

TEST(HardThinWall, NoLightThroughAThinWall) { expectDarkRoom("thin_wall.json", false); }
TEST(HardThinWall, NoLightThroughCoincidentFaces) { expectDarkRoom("coincident_wall.json", false); }
// Measured: 0 (dense, progressive); hierarchical a uniform 2.5e-18 over the unlit room
// (the lit room's radiosity is ~100: float rounding of a cluster-level exchange, 1e-20
// relative). Asserted <= 1e-9: nothing visible, but any real leak fails.
TEST(HardThinWall, RadiosityNoLightThroughAThinWall) { expectDarkRoom("thin_wall.json", true, 1e-9); }
// A zero-thickness wall (two coincident faces back to back, splitting the shell's floor,
// ceiling and sides along contact lines). Before: 0.0089 for radiosity and hybrid, from
// Gouraud vertex values on those contact lines averaging the lit room's elements with the
// unlit room's; the elements themselves were dark. Now the vertices are split along the
// contact lines: measured exactly 0; asserted <= 1e-9 as above.
TEST(HardThinWall, RadiosityNoLightThroughCoincidentFaces) {
  expectDarkRoom("coincident_wall.json", true, 1e-9);
  expectDarkEverySolver("coincident_wall.json", 1e-9);
}

// ---------------------------------------------------------------------------------
// Slivers and near-zero-area triangles.

TEST(HardThinWall, CoincidentDuplicatesAddNoLight) {
  // Issue 16: a floor patch and a block each present twice (the copy's corners in
  // another order, the floor copy red): one surface each. Before the duplicates were
  // dropped, the Cornell box with its floor twice was 4 % brighter in the hybrid (11 %
  // with --vertex-gather 0), the path tracer unchanged. Every method now renders the
  // scene without the copies, bit for bit, and says what it dropped.
  const std::string file = kHard + "duplicate_faces.json";
  for (const std::string& method : kAllMethods) {
    RenderOptions o;
    o.method = method;
    o.threads = 2;
    const RenderResult ref = renderScene(kHard + "duplicate_none.json", o);
    const RenderResult dup = renderScene(file, o);
    ASSERT_EQ(dup.image.data().size(), ref.image.data().size());
    EXPECT_TRUE(dup.image.data() == ref.image.data())
        << method << ": relMSE " << relMse(dup.image, ref.image);
    ASSERT_EQ(dup.stats.warnings.size(), 2u) << method;
    EXPECT_EQ(dup.stats.warnings[0],
              file +
                  ":146:3: warning: shape 'floor_again': 2 of 2 triangles coincide with shape "
                  "'floor's (same corners, same facing) and were dropped: a coincident "
                  "duplicate would add its light twice");
    EXPECT_EQ(dup.stats.warnings[1],
              file +
                  ":185:3: warning: shape 'block_again': 12 of 12 triangles coincide with "
                  "shape 'block's (same corners, same facing) and were dropped: a coincident "
                  "duplicate would add its light twice");
  }
}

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

// Was a runaway (cluster refinement down to pairs of the spheres' 46,656 patches:
// 5 GB and rising). The hierarchical solve now stops at its link budget (4000 per
// budget element and 128 per input patch) with a warning.
TEST(HardMaterials, HybridOnSpheresUnderAmbientLightFinishes) {
  const RenderResult r = render("extreme_materials.json", "hybrid");
  EXPECT_TRUE(allFinite(r.image));
  EXPECT_EQ(r.stats.counter("samples.nonfinite"), 0u);
  // Pairs examined: the limit is 8 x the link budget (4000 x 128 + 128 x 46,656 patches),
  // plus the queue it drains; asserted within twice that.
  EXPECT_LE(r.stats.counter("radiosity.pairs_examined"), 16u * (4000u * 128u + 128u * 46656u));
  EXPECT_TRUE(anyContains(r.stats.warnings, "refinement stopped at its link budget"));
  std::printf("[measured] spheres hybrid: max %.4g, links %llu\n", maxBeauty(r.image),
              static_cast<unsigned long long>(r.stats.counter("radiosity.links")));
  EXPECT_LE(maxBeauty(r.image), 1.03);  // nothing brighter than the sky (1), as for path above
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

TEST(HardLight, AFlatLampSampledNearItsPlaneAndEdgesKeepsTheFormFactor) {
  // The 2 x 1 m lamp (radiance 5, facing down, z = 1) from points under it, beside it
  // and nearly in its plane (1e-6 m below): where it fills 3e-4 to 6.22 sr it is
  // sampled by solid angle (spherical triangles, double precision), elsewhere by area.
  // Every sample is finite with a positive density, its direction meets the lamp, and
  // the mean matches the form factor by inclusion-exclusion of corner rectangles.
  const auto scene =
      prepareScene(loadScene(std::string(RADRAY_SOURCE_DIR) + "/tests/data/radiosity/square_lamp.json"));
  const AreaLight& al = scene->areaLights.at(0);
  ASSERT_TRUE(al.planar);
  auto corner = [](double a, double b, double c) {  // signed: the rectangle [0, a] x [0, b] at height c
    const double A = std::abs(a) / c, B = std::abs(b) / c;
    const double sa = std::sqrt(1 + A * A), sb = std::sqrt(1 + B * B);
    const double f = (A / sa * std::atan(B / sa) + B / sb * std::atan(A / sb)) / (2 * M_PI);
    return (a < 0) == (b < 0) ? f : -f;
  };
  int solidAngle = 0, area = 0;
  for (double x : {-0.5, 0.0, 1e-6, 0.3, 1.0, 2.0 - 1e-6, 2.5})
    for (double y : {-0.5, 0.0, 0.5, 1.0})
      for (double h : {1e-6, 1e-4, 1e-2, 0.3, 3.0}) {
        SurfacePoint sp;
        sp.p = Vec3(float(x), float(y), float(1.0 - h));
        sp.ng = sp.ns = Vec3(0, 0, 1);
        sp.pError = Vec3(0.0f);
        (lampSamplingAt(al, *scene, sp.p) == LampSampling::SolidAngle ? solidAngle : area)++;
        const double c = 1.0 - double(sp.p.z);
        const double F =
            corner(2 - x, 1 - y, c) - corner(-x, 1 - y, c) - corner(2 - x, -y, c) + corner(-x, -y, c);
        const int n = 4096;
        PixelSampler sampler(3, static_cast<uint64_t>(solidAngle + area), n);  // a stream per point
        double sum = 0.0, sum2 = 0.0;
        for (int i = 0; i < n; ++i) {
          sampler.startSample(static_cast<uint32_t>(i));
          LightSample ls;
          double v = 0.0;
          if (sampleAreaLamp(*scene, al, sp, sampler.next2D(), ls)) {
            ASSERT_TRUE(std::isfinite(ls.pdf) && ls.pdf > 0.0f) << x << ' ' << y << ' ' << h;
            ASSERT_TRUE(isFinite(ls.irradiance) && ls.irradiance.x >= 0.0f) << x << ' ' << y << ' ' << h;
            ASSERT_NEAR(glm::length(ls.wi), 1.0f, 1e-5f);
            if (ls.wi.z > 0.0f) {
              const Vec3 q = sp.p + ls.wi * float(c / ls.wi.z);
              ASSERT_TRUE(q.x > -1e-3f && q.x < 2.001f && q.y > -1e-3f && q.y < 1.001f)
                  << x << ' ' << y << ' ' << h << ": (" << q.x << ", " << q.y << ")";
            }
            v = ls.irradiance.x * std::max(0.0f, ls.wi.z) / (M_PI * 5.0);
          }
          sum += v, sum2 += v * v;
        }
        const double mean = sum / n, sem = std::sqrt(std::max(0.0, sum2 / n - mean * mean) / n);
        EXPECT_NEAR(mean, F, 5.0 * sem + 1e-3 * F + 1e-7)
            << "at (" << x << ", " << y << ") " << h << " below";
      }
  EXPECT_GT(solidAngle, 60);
  EXPECT_GT(area, 10);
  std::printf("[measured] %d points by solid angle, %d by area\n", solidAngle, area);
}

// ---------------------------------------------------------------------------------
// Degenerate input.

TEST(HardDegenerate, InfiniteVertexIsAClearError) {
  try {
    render("degenerate_inf_vertex.json", "whitted");
    FAIL() << "no exception";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("'positions[1]' does not fit a float"), std::string::npos)
        << e.what();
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

TEST(HardSun, TheSunThroughAWindowIsLitPerPixelInTheHybrid) {
  // Issue 17 (light at infinity entering through openings): scenes/hard/sun_window.json
  // is a room with a window in each wall under the classroom's sky map, whose sun (82 %
  // of its light) throws the window's shape onto the floor and a wall. The solution
  // held all of the map's light, so the patch was an element-sized blur: measured at
  // 64 x 48 against a 1024-spp path reference, hybrid relMSE 0.32 (0.24 with
  // --vertex-gather 0). The map's sun is now the ray pass's, a lamp sampled per pixel
  // (Environment::hasSun), and the solution keeps the rest of the sky: 0.010 (0.016).
  // Here (32 x 24) against tests/data/hard/sun_window_ref.exr (path, 16384 spp, seed 7:
  //   radray render scenes/hard/sun_window.json --method path --spp 16384 --seed 7 -o ref.exr
  // whose own noise is about 3e-3 relMSE against a 4096-spp render), measured: hybrid
  // 8.2e-3 (mean 0.979), --vertex-gather 0 1.1e-2 (0.981) with the solve's 3-point
  // transfer and the sun drawn by single samples; with the 7-point transfer and the sun
  // from its moment (session 14), 6.7e-3 (0.987) and 5.3e-3 (1.007); the radiosity
  // method, which shows the solution as it is, 7.1e-2: the sun's edges are the ray pass's.
  const Image ref = readImage(std::string(RADRAY_SOURCE_DIR) + "/tests/data/hard/sun_window_ref.exr");
  struct Case {
    const char* method;
    int vertexGather;
    double lo, hi;  // relMSE bounds
  };
  for (const Case& c :
       {Case{"hybrid", -1, 0.0, 0.012}, Case{"hybrid", 0, 0.0, 0.009}, Case{"radiosity", -1, 0.04, 1e9}}) {
    RenderOptions o;
    o.method = c.method;
    o.vertexGather = c.vertexGather;
    o.threads = 2;
    RecordingObserver obs;
    const RenderResult r = renderScene(kHard + "sun_window.json", o, &obs);
    const double e = relMse(r.image, ref), ratio = meanChannel(r.image, 1) / meanChannel(ref, 1);
    std::printf("[measured] sun window, %s vertex gather %d: relMSE %.3g, mean %.4f of the path tracer's\n",
                c.method, c.vertexGather, e, ratio);
    EXPECT_TRUE(allFinite(r.image));
    EXPECT_GT(e, c.lo) << c.method;
    EXPECT_LT(e, c.hi) << c.method;
    EXPECT_NEAR(ratio, 1.0, 0.03) << c.method;
  }
}

}  // namespace
}  // namespace radray

namespace radray {
namespace {

TEST(HardGround, AGroundPlaneThroughTheWallsKeepsTheOutsideOut) {
  // Issue 16/17: the window room standing on a 400 m ground plane (two triangles) that
  // runs under its walls into the sunlit outside, with 22 stools on it: the classroom's
  // floor in small. The ground counts only near the room in the element budget's area
  // (without that rule it set the finest element to about 20 m^2) and is meshed along
  // its contact lines, so no element straddles a wall. At a link bound fine enough for
  // the room (2e-4: the default's scale is set by the sunlit outside, docs/hard-cases.md,
  // and leaves the hybrid 10 % dark through its vertex gather) the hybrid matches the
  // path tracer. Measured (40 x 30): relMSE 2.1e-3 and mean 0.984 of a 4096-spp
  // reference, 2.7e-3 and 0.985 of this test's 2048-spp one.
  const std::string file = kHard + "ground_through_wall.json";
  RenderOptions p;
  p.method = "path";
  p.width = 40, p.height = 30, p.spp = 2048;
  p.threads = 2;
  const RenderResult ref = renderScene(file, p);
  RenderOptions h = p;
  h.method = "hybrid";
  h.spp = 64;
  h.linkEpsilon = 2e-4;
  const RenderResult r = renderScene(file, h);
  const double e = relMse(r.image, ref.image), ratio = meanChannel(r.image, 1) / meanChannel(ref.image, 1);
  std::printf(
      "[measured] ground through the wall: hybrid at link bound 2e-4 relMSE %.3g, mean %.4f of the path "
      "tracer's\n",
      e, ratio);
  for (const std::string& w : r.stats.warnings) EXPECT_EQ(w.find("contact"), std::string::npos) << w;
  bool spread = false;
  for (const auto& [what, why] : r.stats.decisions) spread |= what == "radiosity resolution";
  EXPECT_TRUE(spread);
  EXPECT_LT(e, 6e-3);
  EXPECT_NEAR(ratio, 1.0, 0.03);
}

TEST(HardSeam, ARoofMeshedWithItsWallsKeepsTheParapetsSunOutside) {
  // Issue 16/17: scenes/hard/parapet_roof.json is a lamp-lit room whose floor, walls and
  // roof are one mesh, the walls (a quad each) running 0.5 m past the roof into a sunlit,
  // sky-lit parapet, the roof ending 5 mm short of them: the classroom's shell in small.
  // Without contact lines between a shape's own faces (and within a seam), the upper
  // walls' elements straddled the roof and carried the parapet's light inside: measured
  // (64 x 48, against a 2048-spp path reference whose own seed-to-seed relMSE is 4.5e-4)
  // hybrid relMSE 1.9e-2 and mean 1.069, radiosity 3.0e-2 and 1.046. Now 1.2e-3 and
  // 0.976, 1.2e-3 and 0.981; in this test (48 x 36, 1024 spp) 1.5e-3 and 0.975, 1.5e-3
  // and 0.980. The path tracer's bright line under the seam (the sun through it) is the
  // hybrid's too: the sun is a lamp, traced per pixel.
  const std::string file = kHard + "parapet_roof.json";
  RenderOptions p;
  p.method = "path";
  p.width = 48, p.height = 36, p.spp = 1024;
  p.threads = 2;
  const RenderResult ref = renderScene(file, p);
  for (const std::string method : {"hybrid", "radiosity"}) {
    RenderOptions o = p;
    o.method = method;
    o.spp = 16;
    const RenderResult r = renderScene(file, o);
    const double e = relMse(r.image, ref.image), ratio = meanChannel(r.image, 1) / meanChannel(ref.image, 1);
    std::printf("[measured] parapet roof, %s: relMSE %.3g, mean %.4f of the path tracer's\n", method.c_str(),
                e, ratio);
    EXPECT_LT(e, 4e-3) << method;
    EXPECT_NEAR(ratio, 1.0, 0.04) << method;
  }
}

}  // namespace
}  // namespace radray
