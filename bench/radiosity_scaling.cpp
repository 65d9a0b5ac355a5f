// Radiosity scaling: elements, links and solve seconds over a refinement ladder on the
// Cornell box, hierarchical against dense (and progressive) in the same run, and the
// Stanford bunny (69k triangles) in a box, by growing prefixes of its triangles.
// Prints CSV rows and the fitted growth exponents (log-log least squares).
//
//   bench_radiosity_scaling [--quick] [--csv FILE] [--source DIR] [--bunny-eps E] [--bunny-only N]...
//   [--no-shadow-constraints] [--link-budget N] [--reference-eps E [--reference-cache FILE]]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <string>
#include <vector>

#include "radiosity/radiosity.h"

using namespace radray;

namespace {

struct Row {
  std::string scene, method;
  int budget = 0;
  size_t inputTriangles = 0, elements = 0;
  uint64_t links = 0, rays = 0, clusterLinks = 0, pairs = 0, clusterRays = 0, refineRays = 0;
  bool budgetHit = false;
  int iterations = 0;
  double seconds = 0.0;
  double cpuSeconds = 0.0;  // process CPU time (all threads): less sensitive to other users of the machine
  double meanB = 0.0;       // area-weighted mean radiosity (max channel, both sides), W/m^2
  std::string stages;
  std::vector<double> patchB;  // per root patch and side (max channel): for --reference-eps
  std::vector<double> patchArea;
  double meanError = -1.0, patchError = -1.0;  // against the reference (relative; -1: none)
};

const char* name(RadiosityMethod m) {
  return m == RadiosityMethod::Dense         ? "dense"
         : m == RadiosityMethod::Progressive ? "progressive"
                                             : "hierarchical";
}

bool gShadowConstraints = RadiosityOptions{}.shadowConstraints;  ///< --no-shadow-constraints
uint64_t gLinkBudget = 0;                                        ///< --link-budget N (0: the default)
double gReferenceEps = 0.0;                                      ///< --reference-eps E (0: no reference)
std::string gReferenceCache;  ///< --reference-cache FILE: load it if it exists, else save the reference there

/// The reference's mean and per-patch B, as text: "meanB n" then n lines "area b".
bool loadReference(const std::string& path, size_t triangles, Row& ref) {
  std::ifstream in(path);
  size_t tris = 0, n = 0;
  if (!(in >> tris >> ref.meanB >> n) || tris != triangles) return false;
  ref.patchArea.resize(n);
  ref.patchB.resize(n);
  for (size_t i = 0; i < n; ++i)
    if (!(in >> ref.patchArea[i] >> ref.patchB[i])) return false;
  ref.scene = "bunny-ref (cached " + path + ")";
  return true;
}
void saveReference(const std::string& path, size_t triangles, const Row& ref) {
  std::ofstream out(path);
  out.precision(17);
  out << triangles << " " << ref.meanB << " " << ref.patchB.size() << "\n";
  for (size_t i = 0; i < ref.patchB.size(); ++i) out << ref.patchArea[i] << " " << ref.patchB[i] << "\n";
}

Row run(const std::string& sceneName, const PreparedScene& scene, RadiosityMethod m, int budget,
        double bfEpsilon = RadiosityOptions{}.bfEpsilon, int raysPerPoint = RadiosityOptions{}.raysPerPoint,
        uint64_t linkBudget = 0) {
  RadiosityOptions o;
  o.raysPerPoint = raysPerPoint;
  o.method = m;
  o.elementBudget = budget;
  o.bfEpsilon = bfEpsilon;
  o.shadowConstraints = gShadowConstraints;
  o.linkBudget = linkBudget > 0 ? linkBudget : gLinkBudget;
  RunStats stats;
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  const auto sol = solveRadiosity(scene, o, nullptr, stats);
  Row r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpuSeconds = double(std::clock() - c0) / CLOCKS_PER_SEC;
  r.scene = sceneName;
  r.method = name(m);
  r.budget = budget;
  r.inputTriangles = scene.triangleCount();
  r.elements = sol->elementCount();
  r.links = sol->linkCount();
  r.rays = stats.totalRays();
  r.clusterLinks = stats.counter("radiosity.cluster_links");
  r.pairs = stats.counter("radiosity.pairs_examined");
  r.clusterRays = stats.counter("radiosity.rays_cluster_visibility");
  r.refineRays = stats.counter("radiosity.rays_refinement");
  r.budgetHit = !sol->diagnostics().empty() &&
                std::any_of(sol->diagnostics().begin(), sol->diagnostics().end(), [](const Diagnostic& d) {
                  return d.message.find("link budget") != std::string::npos;
                });
  for (const auto& [n, t] : stats.stageSeconds)
    if (n.rfind("radiosity.", 0) == 0)
      r.stages += n.substr(10) + " " + std::to_string(t).substr(0, 6) + " s  ";
  r.iterations = sol->iterations();
  double sum = 0.0, area = 0.0;
  for (int32_t e : sol->leaves()) {
    const double a = sol->mesh().node(e).area;
    sum += a * maxComponent(sol->values(e, 0).total + sol->values(e, 1).total);
    area += a;
  }
  r.meanB = area > 0.0 ? sum / area : 0.0;
  for (int32_t p : sol->mesh().patches()) {
    r.patchArea.push_back(sol->mesh().node(p).area);
    r.patchB.push_back(maxComponent(sol->values(p, 0).total + sol->values(p, 1).total));
  }
  return r;
}

/// The errors of `r` against the reference `ref` (the same scene): of the mean B, and
/// the area-weighted L1 difference of the root patches' B over the reference's mean,
/// sum A |B - B_ref| / sum A B_ref (the patches are the mesher's, the same in both runs).
void compare(Row& r, const Row& ref) {
  r.meanError = ref.meanB > 0.0 ? (r.meanB - ref.meanB) / ref.meanB : 0.0;
  if (r.patchB.size() != ref.patchB.size()) return;
  double diff = 0.0, sum = 0.0;
  for (size_t i = 0; i < r.patchB.size(); ++i) {
    diff += ref.patchArea[i] * std::abs(r.patchB[i] - ref.patchB[i]);
    sum += ref.patchArea[i] * ref.patchB[i];
  }
  r.patchError = sum > 0.0 ? diff / sum : 0.0;
}

void print(const Row& r, std::FILE* csv) {
  std::printf(
      "%-14s %-12s budget %6d  tris %6zu  elements %7zu  links %10llu (clusters %8llu)  iters %4d  rays "
      "%11llu  %8.3f s (cpu %8.3f s)  meanB %.5f\n",
      r.scene.c_str(), r.method.c_str(), r.budget, r.inputTriangles, r.elements,
      static_cast<unsigned long long>(r.links), static_cast<unsigned long long>(r.clusterLinks), r.iterations,
      static_cast<unsigned long long>(r.rays), r.seconds, r.cpuSeconds, r.meanB);
  if (!r.stages.empty())
    std::printf("    stages: %s pairs examined %llu, rays: cluster visibility %llu, refinement %llu%s\n",
                r.stages.c_str(), static_cast<unsigned long long>(r.pairs),
                static_cast<unsigned long long>(r.clusterRays), static_cast<unsigned long long>(r.refineRays),
                r.budgetHit ? "  LINK BUDGET HIT" : "");
  if (r.meanError > -1.0)
    std::printf("    against the reference: mean B %+.4f%%, patch L1 %.4f%%\n", 100.0 * r.meanError,
                100.0 * r.patchError);
  std::fflush(stdout);
  if (csv)
    std::fprintf(csv, "%s,%s,%d,%zu,%zu,%llu,%d,%llu,%.6f,%.6f,%.6f\n", r.scene.c_str(), r.method.c_str(),
                 r.budget, r.inputTriangles, r.elements, static_cast<unsigned long long>(r.links),
                 r.iterations, static_cast<unsigned long long>(r.rays), r.seconds, r.cpuSeconds, r.meanB);
}

/// Least-squares slope of log(y) against log(x).
double exponent(const std::vector<double>& x, const std::vector<double>& y) {
  const size_t n = x.size();
  if (n < 2) return 0.0;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(std::max(y[i], 1e-9));
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

void exponents(const std::vector<Row>& rows, const std::string& scene, const std::string& method,
               bool byInput, int minBudget = 0) {
  std::vector<double> x, links, secs, cpu;
  for (const Row& r : rows)
    if (r.scene == scene && r.method == method && r.budget >= minBudget) {
      x.push_back(double(byInput ? r.inputTriangles : r.elements));
      links.push_back(double(r.links));
      secs.push_back(r.seconds);
      cpu.push_back(r.cpuSeconds);
    }
  if (x.size() < 2) return;
  std::printf(
      "growth %-14s %-12s links ~ n^%.2f, seconds ~ n^%.2f, cpu seconds ~ n^%.2f (n = %s, %zu points%s)\n",
      scene.c_str(), method.c_str(), exponent(x, links), exponent(x, secs), exponent(x, cpu),
      byInput ? "input triangles" : "elements", x.size(),
      minBudget > 0 ? (", budget >= " + std::to_string(minBudget)).c_str() : "");
}

/// The bunny (its first `triangles` faces) standing in a closed 2 x 2 x 2 box lit by a
/// point lamp under the ceiling; box albedo 0.7, bunny 0.6.
std::unique_ptr<PreparedScene> bunnyInABox(const std::string& plyPath, size_t triangles) {
  SceneDesc d;
  MaterialDesc walls;
  walls.name = "walls";
  walls.kd = Rgb(0.7f);
  d.materials.push_back(walls);
  MaterialDesc fur;
  fur.name = "bunny";
  fur.kd = Rgb(0.6f);
  d.materials.push_back(fur);
  std::vector<ShapeDesc> parts = loadMeshFile(plyPath, SourceLoc{}, d, false);
  ShapeDesc bunny = parts.at(0);
  auto mesh = std::make_shared<TriMesh>(*bunny.mesh);
  if (triangles < mesh->indices.size()) mesh->indices.resize(triangles);
  Vec3 lo(1e30f), hi(-1e30f);
  for (const Vec3& p : mesh->positions) lo = glm::min(lo, p), hi = glm::max(hi, p);
  const float s = 1.2f / maxComponent(hi - lo);
  const Vec3 c = 0.5f * (lo + hi);
  bunny.toWorld = glm::translate(DMat4(1.0), DVec3(0.0, -1.0 + 0.5 * s * (hi.y - lo.y), 0.0)) *
                  glm::scale(DMat4(1.0), DVec3(s)) * glm::translate(DMat4(1.0), -DVec3(c));
  bunny.mesh = mesh;
  bunny.material = 1;
  bunny.id = "bunny";
  d.shapes.push_back(bunny);
  ShapeDesc box;
  box.id = "box";
  box.mesh = std::make_shared<TriMesh>(makeBox());
  box.flipNormals = true;
  box.material = 0;
  d.shapes.push_back(box);
  LightDesc lamp;
  lamp.position = DVec3(0.3, 0.8, 0.2);
  lamp.intensity = Rgb(5.0f);
  d.lights.push_back(lamp);
  return prepareScene(d);
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string csvPath, sourceDir;
  double bunnyEps = 0.2;
  std::vector<size_t> prefixes;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc)
      csvPath = argv[++i];
    else if (!std::strcmp(argv[i], "--source") && i + 1 < argc)
      sourceDir = argv[++i];
    else if (!std::strcmp(argv[i], "--bunny-eps") && i + 1 < argc)
      bunnyEps = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--bunny-only") && i + 1 < argc)
      prefixes.push_back(std::strtoull(argv[++i], nullptr, 10));
    else if (!std::strcmp(argv[i], "--no-shadow-constraints"))
      gShadowConstraints = false;
    else if (!std::strcmp(argv[i], "--link-budget") && i + 1 < argc)
      gLinkBudget = std::strtoull(argv[++i], nullptr, 10);
    else if (!std::strcmp(argv[i], "--reference-eps") && i + 1 < argc)
      gReferenceEps = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--reference-cache") && i + 1 < argc)
      gReferenceCache = argv[++i];
  }
  std::FILE* csv = csvPath.empty() ? nullptr : std::fopen(csvPath.c_str(), "w");
  if (csv)
    std::fprintf(
        csv,
        "scene,method,budget,input_triangles,elements,links,iterations,rays,seconds,cpu_seconds,mean_b\n");
  std::vector<Row> rows;
  try {
    // The source tree: --source DIR, else two levels above this file (CMake passes an absolute path).
    std::string src = sourceDir;
    if (src.empty()) {
      src = __FILE__;
      src = src.substr(0, src.find_last_of('/'));
      src = src.substr(0, src.find_last_of('/'));
    }
    SceneDesc cornell = loadScene(src + "/scenes/cornell-box/scene.xml");
    auto scene = prepareScene(cornell);
    std::vector<int> ladder = quick ? std::vector<int>{64, 256, 1024} : std::vector<int>{64, 256, 1024, 4096};
    if (!prefixes.empty()) ladder.clear();
    for (int budget : ladder) {
      rows.push_back(run("cornell", *scene, RadiosityMethod::Hierarchical, budget));
      print(rows.back(), csv);
      if (budget <= 1024) {
        rows.push_back(run("cornell", *scene, RadiosityMethod::Dense, budget));
        print(rows.back(), csv);
        rows.push_back(run("cornell", *scene, RadiosityMethod::Progressive, budget));
        print(rows.back(), csv);
      }
    }
    exponents(rows, "cornell", "hierarchical", false);
    // From budget 1024 on the finest element is smaller than the input patches, so the
    // refinement (not the input mesh) sets the element count.
    exponents(rows, "cornell", "hierarchical", false, 1024);
    exponents(rows, "cornell", "dense", false);
    exponents(rows, "cornell", "progressive", false);

    const std::string ply = src + "/scenes/meshes-stanford-mitsuba/bunny.ply";
    if (prefixes.empty())
      prefixes =
          quick ? std::vector<size_t>{1000, 4000, 16000} : std::vector<size_t>{1000, 4000, 16000, 69451};
    for (size_t n : prefixes) {
      auto b = bunnyInABox(ply, n);
      Row ref;
      if (gReferenceEps > 0.0 && !(gReferenceCache.size() && loadReference(gReferenceCache, n, ref))) {
        // The reference: a tighter bound, 16 shadow rays per point, no link budget.
        ref = run("bunny-ref", *b, RadiosityMethod::Hierarchical, 256, gReferenceEps, 16, uint64_t(1) << 40);
        print(ref, csv);
        if (!gReferenceCache.empty()) saveReference(gReferenceCache, n, ref);
      }
      rows.push_back(run("bunny-prefix", *b, RadiosityMethod::Hierarchical, 256, bunnyEps));
      if (gReferenceEps > 0.0) compare(rows.back(), ref);
      print(rows.back(), csv);
    }
    exponents(rows, "bunny-prefix", "hierarchical", true);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_radiosity_scaling: %s\n", e.what());
    return 1;
  }
  if (csv) std::fclose(csv);
  return 0;
}
