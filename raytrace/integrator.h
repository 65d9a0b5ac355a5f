// The per-pixel interface every ray-based method implements, and the tiled renderer
// that drives it.
#pragma once

#include <array>
#include <atomic>
#include <string>
#include <vector>

#include "radray/image.h"
#include "radray/observer.h"
#include "radray/stats.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/render_context.h"
#include "raytrace/sampler.h"

namespace radray {

inline constexpr int kMaxTerms = 8;

/// Rays a thread cast; summed into RunStats at the end.
struct RayCounters {
  uint64_t camera = 0;
  uint64_t shadow = 0;
  uint64_t reflection = 0;
  uint64_t localGather = 0;  ///< the hybrid's hits that gathered themselves (HybridOptions::localGatherRays)
  void operator+=(const RayCounters& o) {
    camera += o.camera;
    shadow += o.shadow;
    reflection += o.reflection;
    localGather += o.localGather;
  }
};

/// What one camera sample found: the beauty as a sum of named terms (each light path
/// lands in exactly one), plus the first hit's auxiliary values.
struct SampleResult {
  std::array<Rgb, kMaxTerms> terms{};
  Rgb albedo{0.0f};
  Vec3 normal{0.0f};
  float depth = 0.0f;  ///< distance along the camera ray; 0 where it escapes
  uint32_t shape = kInvalidId;

  Rgb beauty(int termCount) const {
    Rgb s(0.0f);
    for (int i = 0; i < termCount; ++i) s += terms[i];
    return s;
  }
};

class Integrator {
 public:
  virtual ~Integrator() = default;
  virtual std::string name() const = 0;
  /// Names of the terms, written as EXR layers; at most kMaxTerms.
  virtual std::vector<std::string> termNames() const = 0;
  /// Radiance along a camera ray, split into terms. `footprint`: a pixel of the camera
  /// that made the ray (texture filtering, PreparedScene::materialAt).
  virtual void sample(const Ray& ray, const PixelFootprint& footprint, PixelSampler& sampler,
                      SampleResult& out, RayCounters& counters) const = 0;
};

struct RenderJob {
  int width = 0;
  int height = 0;
  int spp = 1;
  uint64_t seed = 0;
  int threads = 0;  ///< 0 = all cores; read only by the overloads without a RenderContext
  FilterType filter = FilterType::Tent;
  float filterRadius = 1.0f;
  int tileSize = 32;
  /// Another view than the scene's camera (walkthroughs). Its rays and its pixel
  /// footprint (texture filtering) are this camera's, at width x height.
  const CameraDesc* camera = nullptr;
  /// When the observer cancels: return the pixels done so far (the rest black) with
  /// metadata radray:partial = "true" instead of throwing Cancelled.
  bool partialOnCancel = false;
  /// > 0: black lines this many pixels wide over the input polygons' edges, for any
  /// method (the text's "black mesh over the polygons").
  float meshLines = 0.0f;
  /// > 0: adaptive sampling, in two passes. Every pixel takes spp samples; then a pixel
  /// where the largest standard error of the mean luminance within the filter's reach
  /// (its own and its neighbours' first-pass samples), relative to max(its own mean,
  /// 0.1), is above this takes a second, independently stratified set, sized to bring it
  /// there, of at most kAdaptiveMaxFactor x spp samples; the pixel is the mean of all.
  /// The edges of a bright lamp seen directly are where a few pixels hold most of an
  /// image's noise, including pixels whose own samples all missed it. 0: every pixel
  /// takes spp samples.
  float adaptiveError = 0.0f;
  /// One rectangle of the width x height image, [x0, x1) x [y0, y1) (x1 <= x0: the whole
  /// image): the image returned is this rectangle, each pixel bit for bit the one the whole
  /// image holds there (pixels draw their samples from their own streams; adaptive
  /// sampling's first pass also covers the neighbours within the filter's reach, whose
  /// errors decide the second). A tile of a distributed render (docs/mpi.md).
  struct Region {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool whole() const { return x1 <= x0 || y1 <= y0; }
  } region;
};

/// The most extra samples adaptive sampling gives a pixel, in units of the job's spp.
constexpr int kAdaptiveMaxFactor = 16;

/// Renders the image in tiles over TBB (raytrace/render.cpp). Pixel samples are drawn
/// from the reconstruction filter (filter importance sampling), each pixel with its own
/// random stream: the image depends on the seed only, not on threads or tile order.
/// The samples go to a Film (raytrace/film.h: channels R,G,B, one layer per term
/// ("direct.R", ...), albedo.RGB, N.XYZ, Z); a non-finite sample is dropped, counted,
/// and its first occurrence reported. job.adaptiveError adds AdaptiveSampling's second
/// pass (raytrace/adaptive_sampling.h), job.meshLines wraps the integrator in a
/// MeshLineOverlay (raytrace/mesh_line_overlay.h).
/// Runs in `context`'s arena (job.threads is not read), reports to its observer and
/// stats.
Image renderImage(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                  const RenderContext& context);
/// The same in an arena of job.threads of its own (tests, one-off renders).
Image renderImage(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                  Observer* observer, RunStats& stats);

/// a = (a wa + b wb) / (wa + wb), every channel (images of the same size and channels).
void blendImages(Image& a, const Image& b, double wa, double wb);

/// Renders for about `seconds` of wall time: passes of 1, 1, 2, 4, ... spp (each with its
/// own seed derived from job.seed), averaged by their sample counts; a pass that would
/// not finish in the time left (predicted from the passes so far) is not started. At
/// least one pass always runs. job.spp is ignored; the metadata "spp" is the total.
Image renderWithinBudget(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                         double seconds, const RenderContext& context);
/// The same in an arena of job.threads of its own.
Image renderWithinBudget(const PreparedScene& scene, const Integrator& integrator, const RenderJob& job,
                         double seconds, Observer* observer, RunStats& stats);

/// Offset from the pixel centre, drawn with density proportional to the filter.
Vec2 sampleFilter(FilterType filter, float radius, Vec2 u);

}  // namespace radray
