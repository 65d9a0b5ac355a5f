#include "integrate/probe.h"

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "integrate/bake.h"
#include "integrate/pipeline_internal.h"
#include "raytrace/direct.h"
#include "raytrace/sampler.h"
#include "raytrace/sampling.h"

namespace radray {

namespace {

constexpr const char* kHeader = "x,y,z,nx,ny,nz";

std::vector<std::string> splitCommas(const std::string& s) {
  std::vector<std::string> out(1);
  for (char c : s) {
    if (c == ',')
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

std::string trimmed(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return {};
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

}  // namespace

std::vector<ProbePoint> readProbePoints(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw Error("cannot read points file '" + path + "'");
  const std::string where = path + ":";
  std::vector<ProbePoint> points;
  std::string line;
  int lineNo = 0;
  bool header = false;
  static const char* kColumns[6] = {"x", "y", "z", "nx", "ny", "nz"};
  while (std::getline(f, line)) {
    ++lineNo;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (!header) {
      if (line != kHeader)
        throw Error(where + std::to_string(lineNo) + ": the header must be exactly '" + kHeader + "', got '" +
                    line + "'");
      header = true;
      continue;
    }
    if (trimmed(line).empty()) continue;
    const std::vector<std::string> cells = splitCommas(line);
    if (cells.size() != 6)
      throw Error(where + std::to_string(lineNo) +
                  ": expected 6 comma-separated numbers (x,y,z,nx,ny,nz), got " +
                  std::to_string(cells.size()) + " fields");
    double v[6];
    for (int i = 0; i < 6; ++i) {
      const std::string cell = trimmed(cells[i]);
      char* end = nullptr;
      v[i] = cell.empty() ? 0.0 : std::strtod(cell.c_str(), &end);
      if (cell.empty() || end != cell.c_str() + cell.size())
        throw Error(where + std::to_string(lineNo) + ": column " + kColumns[i] + ": '" + cell +
                    "' is not a number");
      if (!std::isfinite(v[i]))
        throw Error(where + std::to_string(lineNo) + ": column " + kColumns[i] + ": '" + cell +
                    "' is not finite");
    }
    const glm::dvec3 n(v[3], v[4], v[5]);
    const double len = glm::length(n);
    if (!(len > 1e-12) || !std::isfinite(len))
      throw Error(where + std::to_string(lineNo) + ": the normal (" + trimmed(cells[3]) + ", " +
                  trimmed(cells[4]) + ", " + trimmed(cells[5]) + ") has zero length");
    ProbePoint p;
    p.p = Vec3(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
    p.n = Vec3(n / len);
    points.push_back(p);
  }
  if (!header)
    throw Error(where + "1: the header must be exactly '" + std::string(kHeader) + "', got an empty file");
  if (points.empty()) throw Error(where + std::to_string(lineNo) + ": no points after the header");
  return points;
}

std::vector<ProbeValue> probeIrradiance(const PreparedScene& scene, const RadiositySolution* solution,
                                        const std::vector<ProbePoint>& points, const ProbeSettings& settings,
                                        RayCounters& counters, const RenderContext& context) {
  std::vector<ProbeValue> values(points.size());
  std::vector<RayCounters> perPoint(points.size());
  const Vec3 ext = scene.boundsMax - scene.boundsMin;
  const float sceneSize = std::max({std::abs(ext.x), std::abs(ext.y), std::abs(ext.z), 1e-6f});
  const int directN = std::max(1, settings.directSamples);
  const int grid =
      std::max(1, static_cast<int>(std::ceil(std::sqrt(double(std::max(1, settings.gatherRays))))));
  Material white;  // Lambertian, k_d = 1: reflected radiance = irradiance / pi
  white.kd = Rgb(1.0f);

  auto probeOne = [&](size_t i) {
    const ProbePoint& pp = points[i];
    RayCounters& rc = perPoint[i];
    SurfacePoint sp;
    sp.p = Vec3(DVec3(pp.p) - scene.origin);  // the prepared scene is relative to its origin
    const float scale = std::max({sceneSize, std::abs(sp.p.x), std::abs(sp.p.y), std::abs(sp.p.z)});
    sp.pError = Vec3(4e-6f * scale);
    sp.ng = sp.ns = pp.n;
    const Vec3 wo = pp.n;  // the white material has no view dependence

    // Direct: NEE with MIS, as the ray pass computes it.
    PixelSampler sampler(settings.seed, i, static_cast<uint32_t>(directN));
    Rgb sum(0.0f);
    for (int s = 0; s < directN; ++s) {
      sampler.startSample(static_cast<uint32_t>(s));
      sum += estimateDirect(scene, sp, pp.n, pp.n, wo, white, sampler, rc).diffuse;
    }
    values[i].direct = kPi * sum / static_cast<float>(directN);

    // Interreflected: stratified cosine-weighted gather over the solution.
    Pcg32 rng(settings.seed * 0x9E3779B97F4A7C15ull + i, 0x5851F42D4C957F2Dull);
    Rgb gathered(0.0f);
    for (int a = 0; a < grid; ++a)
      for (int b = 0; b < grid; ++b) {
        const Vec2 u((a + rng.next1D()) / grid, (b + rng.next1D()) / grid);
        const Vec3 wi = toWorld(sampleCosineHemisphere(u), pp.n);
        ++rc.reflection;
        Hit hit;
        if (!scene.accel->intersect(spawnRay(sp, wi), hit)) {
          gathered += scene.environment.radiance(wi);
          continue;
        }
        if (!solution) continue;
        const SurfacePoint hp = scene.surfacePoint(hit);
        const bool front = glm::dot(hp.ng, wi) < 0.0f;
        const Rgb bt = solution->radiosity(hp, front, Shading::Gouraud);
        const Rgb be = solution->emitted(hp, front, Shading::Gouraud);
        gathered += glm::max(bt - be, Rgb(0.0f)) * kInvPi;
      }
    values[i].indirect = kPi * gathered / static_cast<float>(grid * grid);
  };

  context.arena.run([&] {
    tbb::parallel_for(size_t(0), points.size(), [&](size_t i) {
      Accel::prepareThread();
      probeOne(i);
    });
  });
  for (const auto& c : perPoint) counters += c;
  return values;
}

std::string probeCsv(const std::vector<ProbePoint>& points, const std::vector<ProbeValue>& values) {
  std::string out = "x,y,z,direct_r,direct_g,direct_b,indirect_r,indirect_g,indirect_b\n";
  char buf[512];
  for (size_t i = 0; i < points.size(); ++i) {
    const Vec3& p = points[i].p;
    const Rgb& d = values[i].direct;
    const Rgb& r = values[i].indirect;
    std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", p.x, p.y, p.z, d[0],
                  d[1], d[2], r[0], r[1], r[2]);
    out += buf;
  }
  return out;
}

RunStats probeScene(const std::string& scenePath, const RenderOptions& options, const std::string& pointsPath,
                    const std::string& outputPath, const ProbeOptions& probe, Observer* observer) {
  if (probe.directSamples <= 0 || probe.gatherRays <= 0)
    throw Error("probe direct samples and gather rays must be positive");
  // The points first: a bad file is reported before any work and nothing is written.
  const std::vector<ProbePoint> points = readProbePoints(pointsPath);
  RunStats stats;
  stats.method = "probe";
  const SolvedScene solved = loadPrepareAndSolve(scenePath, options, observer, stats);
  ProbeSettings ps;
  ps.directSamples = probe.directSamples;
  ps.gatherRays = probe.gatherRays;
  ps.seed = stats.seed;
  RayCounters rc;
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<ProbeValue> values =
      probeIrradiance(*solved.scene, solved.solution.get(), points, ps, rc,
                      RenderContext{ThreadArena(options.threads), observer, &stats});
  stats.addStage("probe", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  stats.add("probe.points", points.size());
  stats.add("rays.probe_shadow", rc.shadow);
  stats.add("rays.probe_gather", rc.reflection);

  const std::filesystem::path target(outputPath);
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  writeFileAtomically(outputPath, probeCsv(points, values));
  return stats;
}

}  // namespace radray
