// Cost against input size on a real interior (issue 17, "Cost that grows n log n"): the
// scene (by default the classroom, scenes/classroom), then 2 and 4 copies of it side
// by side, generated here (not committed). Each size runs the default hybrid's whole
// set-up (mesh, sources, links, visibility, gather, vertex gather) and a tiny view in a
// child process of its own, so the peak resident memory is that size's alone. Prints
// per size: input triangles, patches, elements, links, solve rays, solve and vertex
// gather seconds, peak MB; then the growth exponents of seconds and memory against
// triangles (log-log least squares).
//
//   bench_scene_scaling [--scene FILE] [--copies 1,2,4] [--threads N] [--csv FILE]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "core/scene_desc.h"
#include "integrate/pipeline_internal.h"
#include "radray/radray.h"

using namespace radray;

namespace {

struct Row {
  int copies = 0;
  double triangles = 0, patches = 0, elements = 0, links = 0, clusterLinks = 0, rays = 0;
  double solveSeconds = 0, gatherSeconds = 0, totalSeconds = 0, peakMb = 0;
  bool budgetHit = false;
};

/// `copies` copies of the scene, each moved along x by 1.25 times the scene's extent
/// there (the gap leaves each copy's windows some sky).
SceneDesc replicate(const SceneDesc& one, int copies) {
  DVec3 lo(1e300), hi(-1e300);
  for (const ShapeDesc& s : one.shapes)
    for (const Vec3& p : s.mesh->positions) {
      const DVec3 w = DVec3(s.toWorld * glm::dvec4(DVec3(p), 1.0));
      lo = glm::min(lo, w), hi = glm::max(hi, w);
    }
  const double step = 1.25 * (hi.x - lo.x);
  SceneDesc out = one;
  for (int k = 1; k < copies; ++k) {
    const DMat4 t = glm::translate(DMat4(1.0), DVec3(k * step, 0.0, 0.0));
    for (const ShapeDesc& s : one.shapes) {
      ShapeDesc c = s;
      c.id += "_copy" + std::to_string(k);
      c.toWorld = t * s.toWorld;
      out.shapes.push_back(c);
    }
    for (const LightDesc& l : one.lights) {
      LightDesc c = l;
      c.position += DVec3(k * step, 0.0, 0.0);
      out.lights.push_back(c);
    }
  }
  return out;
}

/// The child's part: render a 32 x 18 view with the default hybrid, print the row.
int runChild(const std::string& scene, int copies, int threads, int fd) {
  const SceneDesc desc = replicate(loadScene(scene), copies);
  RenderOptions o;
  o.method = "hybrid";
  o.width = 32;
  o.height = 18;
  o.spp = 1;
  o.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  const RenderResult r = renderSceneDesc(desc, scene, o);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const RunStats& s = r.stats;
  bool budget = false;
  for (const std::string& w : s.warnings) budget |= w.find("link budget") != std::string::npos;
  std::ostringstream line;
  line.precision(17);
  line << s.triangles << ' ' << s.counter("radiosity.patches") << ' ' << s.counter("radiosity.elements")
       << ' ' << s.counter("radiosity.links") << ' ' << s.counter("radiosity.cluster_links") << ' '
       << s.counter("rays.radiosity_form_factors") + s.counter("rays.radiosity_sources") << ' '
       << s.stage("radiosity") << ' ' << s.stage("vertex gather") << ' ' << total << ' ' << budget << '\n';
  const std::string text = line.str();
  return write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size()) ? 0 : 1;
}

bool runSize(const std::string& scene, int copies, int threads, Row& row) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fds[0]);
    int rc = 1;
    try {
      rc = runChild(scene, copies, threads, fds[1]);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "copies %d: %s\n", copies, e.what());
    }
    _exit(rc);
  }
  close(fds[1]);
  std::string text;
  char buf[512];
  ssize_t n;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) text.append(buf, static_cast<size_t>(n));
  close(fds[0]);
  int status = 0;
  rusage ru{};
  if (wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return false;
  std::istringstream in(text);
  int budget = 0;
  in >> row.triangles >> row.patches >> row.elements >> row.links >> row.clusterLinks >> row.rays >>
      row.solveSeconds >> row.gatherSeconds >> row.totalSeconds >> budget;
  row.budgetHit = budget != 0;
  row.copies = copies;
  row.peakMb = ru.ru_maxrss / 1024.0;  // kB on Linux
  return static_cast<bool>(in);
}

/// Least-squares slope of log(y) against log(x).
double exponent(const std::vector<Row>& rows, double Row::*y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Row& r : rows) {
    const double lx = std::log(r.triangles), ly = std::log(r.*y);
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  const double n = double(rows.size());
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene = std::string(RADRAY_SOURCE_DIR) + "/scenes/classroom/scene_v3.xml", csv;
  std::vector<int> copies{1, 2, 4};
  int threads = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i], v = argv[i + 1];
    if (a == "--scene") {
      scene = v;
    } else if (a == "--copies") {
      copies.clear();
      std::stringstream ss(v);
      std::string item;
      while (std::getline(ss, item, ',')) copies.push_back(std::atoi(item.c_str()));
    } else if (a == "--threads") {
      threads = std::atoi(v.c_str());
    } else if (a == "--csv") {
      csv = v;
    } else {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::vector<Row> rows;
  std::printf(
      "| copies | triangles | patches | elements | links (cluster) | solve rays | solve s | vertex gather s "
      "| "
      "whole run s | peak MB |\n|---|---|---|---|---|---|---|---|---|---|\n");
  for (int c : copies) {
    Row r;
    if (!runSize(scene, c, threads, r)) {
      std::fprintf(stderr, "copies %d failed\n", c);
      return 1;
    }
    rows.push_back(r);
    std::printf("| %d | %.0f | %.0f | %.0f | %.0f (%.0f) | %.3g | %.1f | %.1f | %.1f | %.0f%s |\n", r.copies,
                r.triangles, r.patches, r.elements, r.links, r.clusterLinks, r.rays, r.solveSeconds,
                r.gatherSeconds, r.totalSeconds, r.peakMb, r.budgetHit ? " (link budget hit)" : "");
    std::fflush(stdout);
  }
  if (rows.size() >= 2)
    std::printf(
        "\ngrowth against triangles: solve seconds n^%.2f, links n^%.2f, solve rays n^%.2f, peak MB n^%.2f "
        "(n log n over this range is about n^%.2f)\n",
        exponent(rows, &Row::solveSeconds), exponent(rows, &Row::links), exponent(rows, &Row::rays),
        exponent(rows, &Row::peakMb),
        1.0 + std::log(std::log(rows.back().triangles) / std::log(rows.front().triangles)) /
                  std::log(rows.back().triangles / rows.front().triangles));
  if (!csv.empty()) {
    std::ofstream f(csv);
    f << "copies,triangles,patches,elements,links,cluster_links,solve_rays,solve_s,vertex_gather_s,total_s,"
         "peak_mb,"
         "budget_hit\n";
    for (const Row& r : rows)
      f << r.copies << ',' << r.triangles << ',' << r.patches << ',' << r.elements << ',' << r.links << ','
        << r.clusterLinks << ',' << r.rays << ',' << r.solveSeconds << ',' << r.gatherSeconds << ','
        << r.totalSeconds << ',' << r.peakMb << ',' << r.budgetHit << '\n';
  }
  return 0;
}
