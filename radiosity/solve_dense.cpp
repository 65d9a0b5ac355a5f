// The dense reference solver: the full form-factor matrix of the leaf elements' sides,
// then (I - rho F) B = B0 per colour channel by restarted GMRES (or Gauss-Seidel/SOR).
#include <atomic>
#include <cmath>

#include "radiosity/form_factor.h"
#include "radiosity/solver_common.h"

namespace radray::detail {

PatchSystem buildPatches(const PreparedScene& scene, const ElementMesh& mesh, const RadiosityOptions& options,
                         RunStats& stats) {
  PatchSystem ps;
  SourceEvaluator se(scene, mesh, options);
  for (int32_t e : mesh.collectLeaves())
    for (int side = 0; side < 2; ++side) {
      if (!se.material(e, side).active()) continue;
      ps.node.push_back(e);
      ps.side.push_back(static_cast<uint8_t>(side));
      ps.area.push_back(mesh.node(e).area);
    }
  ps.src.resize(ps.size());
  std::atomic<uint64_t> rays{0};
  parallelFor(ps.size(), options.threads, [&](size_t i) {
    uint64_t r = 0;
    ps.src[i] = se.evaluate(ps.node[i], ps.side[i], r);
    rays += r;
  });
  stats.add("rays.radiosity_sources", rays.load());
  return ps;
}

void storePatchValues(RadiositySolution& sol, const PatchSystem& ps, const std::vector<Rgb>& total,
                      const std::vector<Rgb>& direct) {
  for (size_t i = 0; i < ps.size(); ++i) {
    SideValues v;
    v.total = total[i];
    v.direct = direct[i];
    v.emitted = ps.src[i].emit;
    sol.setValues(ps.node[i], ps.side[i], v);
  }
}

namespace {

/// Restarted GMRES(m) for A x = b (Saad and Schultz 1986), with Givens rotations.
/// Appends ||r_k|| / ||b|| after every inner iteration to `history`; returns true when
/// the relative residual reached `tol`.
template <class MatVec>
bool gmres(const MatVec& apply, const std::vector<double>& b, std::vector<double>& x, double tol, int maxIter,
           int restart, std::vector<double>& history) {
  const size_t n = b.size();
  auto dot = [&](const std::vector<double>& a, const std::vector<double>& c) {
    double s = 0.0;
    for (size_t i = 0; i < n; ++i) s += a[i] * c[i];
    return s;
  };
  const double bnorm = std::sqrt(dot(b, b));
  if (bnorm == 0.0) {
    std::fill(x.begin(), x.end(), 0.0);
    return true;
  }
  std::vector<double> r(n), w(n);
  int total = 0;
  while (true) {
    apply(x, r);
    for (size_t i = 0; i < n; ++i) r[i] = b[i] - r[i];
    const double beta = std::sqrt(dot(r, r));
    if (beta / bnorm <= tol) return true;
    if (total >= maxIter) return false;
    const int m = restart;
    std::vector<std::vector<double>> v(1, std::vector<double>(n));
    for (size_t i = 0; i < n; ++i) v[0][i] = r[i] / beta;
    std::vector<std::vector<double>> h(m + 1, std::vector<double>(m, 0.0));
    std::vector<double> cs(m), sn(m), g(m + 1, 0.0);
    g[0] = beta;
    int k = 0;
    bool done = false;
    for (; k < m && total < maxIter; ++k) {
      apply(v[k], w);
      for (int j = 0; j <= k; ++j) {  // modified Gram-Schmidt
        h[j][k] = dot(w, v[j]);
        for (size_t i = 0; i < n; ++i) w[i] -= h[j][k] * v[j][i];
      }
      h[k + 1][k] = std::sqrt(dot(w, w));
      for (int j = 0; j < k; ++j) {
        const double t = cs[j] * h[j][k] + sn[j] * h[j + 1][k];
        h[j + 1][k] = -sn[j] * h[j][k] + cs[j] * h[j + 1][k];
        h[j][k] = t;
      }
      const double den = std::hypot(h[k][k], h[k + 1][k]);
      cs[k] = den > 0.0 ? h[k][k] / den : 1.0;
      sn[k] = den > 0.0 ? h[k + 1][k] / den : 0.0;
      const double hk1 = h[k + 1][k];
      h[k][k] = cs[k] * h[k][k] + sn[k] * hk1;
      h[k + 1][k] = 0.0;
      g[k + 1] = -sn[k] * g[k];
      g[k] = cs[k] * g[k];
      ++total;
      history.push_back(std::abs(g[k + 1]) / bnorm);
      if (std::abs(g[k + 1]) / bnorm <= tol || hk1 == 0.0) {
        ++k;
        done = true;
        break;
      }
      v.emplace_back(n);
      for (size_t i = 0; i < n; ++i) v[k + 1][i] = w[i] / hk1;
    }
    // Back substitution for y, then x += V y.
    std::vector<double> y(k, 0.0);
    for (int i = k - 1; i >= 0; --i) {
      double s = g[i];
      for (int j = i + 1; j < k; ++j) s -= h[i][j] * y[j];
      y[i] = h[i][i] != 0.0 ? s / h[i][i] : 0.0;
    }
    for (int j = 0; j < k; ++j)
      for (size_t i = 0; i < n; ++i) x[i] += y[j] * v[j][i];
    if (done) {
      apply(x, r);  // the true residual, not the recurrence's
      for (size_t i = 0; i < n; ++i) r[i] = b[i] - r[i];
      if (std::sqrt(dot(r, r)) / bnorm <= tol * 10.0) return true;
    }
  }
}

}  // namespace

std::unique_ptr<RadiositySolution> solveDense(const PreparedScene& scene, ElementMesh mesh,
                                              const RadiosityOptions& options, Observer* observer,
                                              RunStats& stats) {
  auto sol = std::make_unique<RadiositySolution>(scene, std::move(mesh));
  const ElementMesh& m = sol->mesh();
  reportProgress(observer, "radiosity", 0.0);
  const PatchSystem ps = buildPatches(scene, m, options, stats);
  const size_t n = ps.size();
  if (n > 40000)
    throw Error("dense radiosity: " + std::to_string(n) + " element sides need a " +
                std::to_string(n * n * 4 / (1u << 20)) + " MB matrix; use the hierarchical solver");
  // F[i * n + j]: receiver side i to source side j (rows only for reflecting receivers).
  std::vector<float> F(n * n, 0.0f);
  FormFactorOptions fo;
  fo.rulePoints = options.rulePoints;
  fo.raysPerPoint = options.raysPerPoint;
  fo.seed = options.seed;
  FormFactorEstimator est(scene, m, fo);
  std::atomic<uint64_t> rays{0}, links{0};
  std::atomic<size_t> rowsDone{0};
  parallelFor(n, options.threads, [&](size_t i) {
    if (maxComponent(ps.src[i].rho) <= 0.0f) return;
    uint64_t r = 0, l = 0;
    for (size_t j = 0; j < n; ++j) {
      if (!est.mayInteract(ps.node[i], ps.side[i], ps.node[j], ps.side[j])) continue;
      const FormFactorSample f = est.estimate(ps.node[i], ps.side[i], ps.node[j], ps.side[j]);
      r += f.rays;
      if (f.f > 0.0) {
        F[i * n + j] = static_cast<float>(f.f);
        ++l;
      }
    }
    rays += r;
    links += l;
    ++rowsDone;
  });
  stats.add("rays.radiosity_form_factors", rays.load());
  sol->setLinkCount(links.load());
  reportProgress(observer, "radiosity", 0.5);

  std::vector<Rgb> B(n), direct(n);
  float rhoMax = 0.0f;
  for (size_t i = 0; i < n; ++i) rhoMax = std::max(rhoMax, maxComponent(ps.src[i].rho));
  std::vector<double> history;
  bool converged = true;
  if (options.dense == DenseMethod::Gmres) {
    // Residual target, relative to the first bounce rho F B0 (not to B0, which a small
    // bright lamp dominates): tol (1 - rho_max) / (1 + rho_max) bounds the error by about tol.
    const double tol = options.tolerance * (1.0 - rhoMax) / (1.0 + rhoMax);
    std::vector<std::vector<double>> hist(3);
    for (int c = 0; c < 3; ++c) {
      std::vector<double> b(n), x(n), rho(n);
      for (size_t i = 0; i < n; ++i) b[i] = x[i] = ps.src[i].b0()[c], rho[i] = ps.src[i].rho[c];
      double bounce2 = 0.0, b2 = 0.0;
      for (size_t i = 0; i < n; ++i) {
        b2 += b[i] * b[i];
        if (rho[i] <= 0.0) continue;
        double s = 0.0;
        for (size_t j = 0; j < n; ++j) s += F[i * n + j] * b[j];
        bounce2 += rho[i] * s * rho[i] * s;
      }
      const double scale = bounce2 > 0.0 ? std::sqrt(bounce2 / b2) : 1.0;  // ||rho F b|| / ||b||
      auto apply = [&](const std::vector<double>& in, std::vector<double>& out) {
        parallelFor((n + 63) / 64, options.threads, [&](size_t blk) {
          for (size_t i = blk * 64; i < std::min(n, blk * 64 + 64); ++i) {
            double s = 0.0;
            if (rho[i] > 0.0) {
              const float* row = &F[i * n];
              for (size_t j = 0; j < n; ++j) s += row[j] * in[j];
            }
            out[i] = in[i] - rho[i] * s;
          }
        });
      };
      std::vector<double> h;
      converged &= gmres(apply, b, x, tol * scale, options.maxIterations, 30, h);
      for (double& r : h) r /= scale;
      hist[c] = std::move(h);
      for (size_t i = 0; i < n; ++i) B[i][c] = static_cast<float>(x[i]);
    }
    const size_t len = std::max({hist[0].size(), hist[1].size(), hist[2].size()});
    for (size_t k = 0; k < len; ++k) {
      double r = 0.0;
      for (int c = 0; c < 3; ++c)
        if (!hist[c].empty()) r = std::max(r, hist[c][std::min(k, hist[c].size() - 1)]);
      history.push_back(r);
    }
  } else {
    // Gauss-Seidel with over-relaxation; stops when the geometric estimate of the
    // remaining error is below tol (ConvergenceTest).
    for (size_t i = 0; i < n; ++i) B[i] = ps.src[i].b0();
    const float w = options.sorOmega;
    ConvergenceTest test;
    converged = false;
    for (int it = 0; it < options.maxIterations; ++it) {
      double maxd = 0.0, maxb = 0.0;  // area-weighted change and reflected radiosity
      for (size_t i = 0; i < n; ++i) {
        if (maxComponent(ps.src[i].rho) <= 0.0f) continue;
        Rgb g(0.0f);
        const float* row = &F[i * n];
        for (size_t j = 0; j < n; ++j)
          if (row[j] != 0.0f) g += row[j] * B[j];
        const Rgb nb = ps.src[i].b0() + ps.src[i].rho * g;
        const Rgb d = w * (nb - B[i]);
        B[i] += d;
        maxd += ps.area[i] * double(maxComponent(glm::abs(d)));
        maxb += ps.area[i] * double(maxComponent(B[i] - ps.src[i].emit));
      }
      const double delta = maxb > 0.0 ? maxd / maxb : 0.0;
      history.push_back(delta);
      if (test.converged(delta, options.tolerance)) {
        converged = true;
        break;
      }
    }
  }
  if (!converged)
    warn(observer, stats, sol.get(),
         "dense radiosity stopped at its iteration budget (" + std::to_string(options.maxIterations) +
             ") before reaching tolerance " + std::to_string(options.tolerance));
  // Direct: the first bounce of emitters and lamps, rho (F E + H_lamp); what the ray pass
  // computes per pixel. The ambient light's first bounce stays in the indirect part.
  for (size_t i = 0; i < n; ++i) {
    Rgb fe(0.0f);
    if (maxComponent(ps.src[i].rho) > 0.0f)
      for (size_t j = 0; j < n; ++j)
        if (F[i * n + j] != 0.0f && maxComponent(ps.src[j].emit) > 0.0f) fe += F[i * n + j] * ps.src[j].emit;
    direct[i] = ps.src[i].rho * (fe + ps.src[i].directH());
  }
  storePatchValues(*sol, ps, B, direct);
  sol->setResiduals(std::move(history));
  sol->finalize();
  reportProgress(observer, "radiosity", 1.0);
  return sol;
}

}  // namespace radray::detail
