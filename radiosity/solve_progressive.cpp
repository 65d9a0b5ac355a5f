// Progressive refinement (Cohen, Chen, Wallace and Greenberg 1988): repeatedly shoot
// the element side with the largest unshot power; form-factor columns are computed when
// first needed and cached while they fit a memory budget.
#include <atomic>
#include <cmath>

#include "radiosity/form_factor.h"
#include "radiosity/solver_common.h"

namespace radray::detail {

namespace {
constexpr size_t kCacheFloats = size_t(64) << 20;  // 256 MB of cached form-factor columns
}

std::unique_ptr<RadiositySolution> solveProgressive(const PreparedScene& scene, ElementMesh mesh,
                                                    const RadiosityOptions& options, Observer* observer,
                                                    RunStats& stats) {
  auto sol = std::make_unique<RadiositySolution>(scene, std::move(mesh));
  const ElementMesh& m = sol->mesh();
  reportProgress(observer, "radiosity", 0.0);
  const PatchSystem ps = buildPatches(scene, m, options, stats);
  const size_t n = ps.size();
  FormFactorOptions fo;
  fo.rulePoints = options.rulePoints;
  fo.raysPerPoint = options.raysPerPoint;
  fo.seed = options.seed;
  FormFactorEstimator est(scene, m, fo);

  std::vector<std::vector<float>> cache(n);
  size_t cached = 0;
  std::atomic<uint64_t> rays{0};
  uint64_t links = 0, computedColumns = 0;
  std::vector<float> scratch(n);
  // Column j: F_ij from every reflecting receiver i to source j.
  auto column = [&](size_t j) -> const std::vector<float>& {
    if (!cache[j].empty()) return cache[j];
    std::vector<float>& col = cached + n <= kCacheFloats ? cache[j] : scratch;
    col.assign(n, 0.0f);
    parallelFor(n, options.threads, [&](size_t i) {
      if (maxComponent(ps.src[i].rho) <= 0.0f) return;
      if (!est.mayInteract(ps.node[i], ps.side[i], ps.node[j], ps.side[j])) return;
      const FormFactorSample f = est.estimate(ps.node[i], ps.side[i], ps.node[j], ps.side[j]);
      rays += f.rays;
      col[i] = static_cast<float>(f.f);
    });
    ++computedColumns;
    if (&col != &scratch) {
      cached += n;
      for (float f : col) links += f > 0.0f;
    }
    return col;
  };

  std::vector<Rgb> B(n), unshot(n);
  double initialPower = 0.0;
  for (size_t i = 0; i < n; ++i) {
    B[i] = unshot[i] = ps.src[i].b0();
    initialPower += ps.area[i] * (B[i].x + B[i].y + B[i].z);
  }
  auto powerOf = [&](size_t i) { return ps.area[i] * double(unshot[i].x + unshot[i].y + unshot[i].z); };
  // Stop when the unshot power is below tolerance * the power put in by the sources:
  // what remains would raise B by about that fraction.
  const double stopPower = options.tolerance * initialPower;
  const uint64_t maxShots =
      static_cast<uint64_t>(std::max(1, options.maxIterations)) * std::max<size_t>(n, 1);
  std::vector<double> history;
  uint64_t shots = 0;
  bool converged = initialPower == 0.0;
  while (!converged) {
    // One sweep: n shots, then the exact unshot total (no drift from running sums).
    for (size_t s = 0; s < n && shots < maxShots; ++s, ++shots) {
      size_t j = 0;
      double best = -1.0;
      for (size_t i = 0; i < n; ++i) {
        const double p = powerOf(i);
        if (p > best) best = p, j = i;
      }
      if (best <= 0.0) break;
      const Rgb dB = unshot[j];
      unshot[j] = Rgb(0.0f);
      const std::vector<float>& col = column(j);
      for (size_t i = 0; i < n; ++i) {
        if (col[i] == 0.0f) continue;
        const Rgb d = ps.src[i].rho * (col[i] * dB);  // B_i += rho_i F_ij dB_j
        B[i] += d;
        unshot[i] += d;
      }
    }
    double remaining = 0.0;
    for (size_t i = 0; i < n; ++i) remaining += powerOf(i);
    history.push_back(initialPower > 0.0 ? remaining / initialPower : 0.0);
    reportProgress(observer, "radiosity",
                   std::min(0.99, std::log(std::max(history.back(), 1e-12)) /
                                      std::log(std::max(options.tolerance, 1e-12))));
    if (remaining <= stopPower)
      converged = true;
    else if (shots >= maxShots)
      break;
  }
  if (!converged)
    warn(observer, stats, sol.get(),
         "progressive radiosity stopped at its shot budget (" + std::to_string(maxShots) + ") with " +
             std::to_string(history.empty() ? 1.0 : history.back()) + " of the power unshot");
  if (options.ambientCorrection) {
    // Ambient term (Cohen et al. 1988): the unshot radiosity spread uniformly over the
    // sides that take part in the exchange (received light or emit), times the
    // interreflection factor 1 / (1 - rho_avg), reflected by each of them.
    double area = 0.0;
    Rgb unshotSum(0.0f), rhoSum(0.0f);
    std::vector<char> part(n, 0);
    for (size_t i = 0; i < n; ++i) {
      part[i] = maxComponent(ps.src[i].emit) > 0.0f || maxComponent(glm::abs(B[i] - ps.src[i].b0())) > 0.0f;
      if (!part[i]) continue;
      area += ps.area[i];
      unshotSum += static_cast<float>(ps.area[i]) * unshot[i];
      rhoSum += static_cast<float>(ps.area[i]) * ps.src[i].rho;
    }
    if (area > 0.0) {
      const Rgb rhoAvg = rhoSum / static_cast<float>(area);
      const Rgb ambient = unshotSum / static_cast<float>(area) / glm::max(Rgb(1.0f) - rhoAvg, Rgb(1e-6f));
      for (size_t i = 0; i < n; ++i)
        if (part[i]) B[i] += ps.src[i].rho * ambient;
    }
  }
  // Direct: emitters' columns (rho F E) plus lamps (the ambient's first bounce stays
  // in the indirect part: the ray pass does not compute it per pixel).
  std::vector<Rgb> direct(n);
  for (size_t i = 0; i < n; ++i) direct[i] = ps.src[i].rho * ps.src[i].directH();
  for (size_t j = 0; j < n; ++j) {
    if (maxComponent(ps.src[j].emit) <= 0.0f) continue;
    const std::vector<float>& col = column(j);
    for (size_t i = 0; i < n; ++i)
      if (col[i] != 0.0f) direct[i] += ps.src[i].rho * (col[i] * ps.src[j].emit);
  }
  stats.add("rays.radiosity_form_factors", rays.load());
  stats.add("radiosity.shots", shots);
  stats.add("radiosity.columns", computedColumns);
  sol->setLinkCount(links);
  storePatchValues(*sol, ps, B, direct);
  sol->setResiduals(std::move(history));
  sol->finalize();
  reportProgress(observer, "radiosity", 1.0);
  return sol;
}

}  // namespace radray::detail
