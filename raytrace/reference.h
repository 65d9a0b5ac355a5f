// Converged references: the ground truth `radray compare` and bench/ measure against.
#pragma once

#include "radray/image.h"
#include "radray/observer.h"
#include "radray/stats.h"
#include "raytrace/integrator.h"

namespace radray {

struct ReferenceOptions {
  /// Stop once the estimated relMSE (DESIGN.md section 7) of the result is at most this.
  double targetRelMse = 1e-3;
  /// Wall-clock budget in seconds; 0 = none. A doubling that would not finish inside
  /// the budget (predicted from the time spent so far) is not started.
  double timeBudgetSeconds = 0.0;
  /// Samples per pixel of each half in the first round.
  int startSpp = 16;
  /// Most samples per pixel in total (both halves); the last doubling stays within it.
  int maxSpp = 1 << 16;
};

/// What renderReference did; the same facts go into the image's metadata.
struct ReferenceReport {
  int spp = 0;               ///< total samples per pixel (both halves)
  double noiseRelMse = 0.0;  ///< estimated relMSE of the result, from its halves
  bool converged = false;    ///< noiseRelMse <= targetRelMse
  int rounds = 0;
  double seconds = 0.0;
};

/// Estimated relMSE of the average M = (A + B) / 2 of two independent renders A, B of
/// the same image with the same sample count:
///   mean over pixels and channels (R, G, B) of [(A - B)^2 / 4] / (M^2 + 0.01).
/// Why: for independent unbiased estimates with per-pixel variance s^2 each,
/// E[(A - B)^2] = 2 s^2 and Var(M) = s^2 / 2, so (A - B)^2 / 4 is an unbiased estimate of
/// M's squared error; M stands in for the unknown reference in the denominator (its
/// variance is then small against M^2 + 0.01, which is what convergence means). It sees
/// noise only, never bias: the estimator must be unbiased (the path tracer is, up to
/// its maximum depth).
double estimateNoiseRelMse(const Image& a, const Image& b);

/// Renders a converged reference with `integrator`: two independent halves (different
/// seeds, derived from job.seed), each doubled in sample count, round after round, by
/// rendering as many samples again with fresh seeds and averaging, until
/// estimateNoiseRelMse of the halves is at most options.targetRelMse, or the time or spp
/// budget ends. job.spp is ignored (options.startSpp per half starts). The result is
/// the average of the halves (every channel) with metadata "spp" (total),
/// "noise_relmse", "reference.target_relmse", "reference.converged" ("true"/"false"),
/// "reference.seconds", "method" and "seed". Stages and ray counts add up in `stats`;
/// each round is reported to `observer` as an Info diagnostic.
Image renderReference(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                      const ReferenceOptions& options, Observer* observer, RunStats& stats,
                      ReferenceReport* report = nullptr);

}  // namespace radray
