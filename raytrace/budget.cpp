#include <chrono>

#include "raytrace/integrator.h"

namespace radray {

void blendImages(Image& a, const Image& b, double wa, double wb) {
  auto& da = a.data();
  const auto& db = b.data();
  const double s = 1.0 / (wa + wb);
  for (size_t i = 0; i < da.size(); ++i) da[i] = static_cast<float>((da[i] * wa + db[i] * wb) * s);
}

Image renderWithinBudget(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                         double seconds, Observer* observer, RunStats& stats) {
  return renderWithinBudget(scene, integrator, job, seconds,
                            RenderContext{ThreadArena(job.threads), observer, &stats});
}

Image renderWithinBudget(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                         double seconds, const RenderContext& context) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  Image acc;
  int total = 0;
  for (int pass = 0;; ++pass) {
    const int spp = pass == 0 ? 1 : total;  // doubles the total each pass
    if (pass > 0) {
      const double perSample = elapsed() / total;
      if (elapsed() + perSample * spp > seconds) break;
    }
    RenderJob j = job;
    j.spp = spp;
    j.seed = hashCombine(job.seed, static_cast<uint64_t>(pass));
    Image img = renderImage(scene, integrator, j, context);  // one arena for every pass
    if (img.metadata().count("radray:partial")) {
      // Cancelled mid-pass: keep the finished passes (a partial pass would darken them).
      if (pass == 0) {
        acc = std::move(img);
        total = spp;
      }
      acc.metadata()["radray:partial"] = "true";
      break;
    }
    if (pass == 0)
      acc = std::move(img);
    else
      blendImages(acc, img, total, spp);
    total += spp;
  }
  acc.metadata()["spp"] = std::to_string(total);
  acc.metadata()["time_budget"] = std::to_string(seconds);
  return acc;
}

}  // namespace radray
