// `radray compare`: every method at a ladder of quality settings, timed and measured
// against a converged reference (issue 4, item 3), with the report's files. A library
// function so bench/ can run it too; it never prints (progress goes to the observer).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/metrics.h"
#include "radray/image.h"
#include "radray/observer.h"
#include "radray/radray.h"

namespace radray {

struct CompareOptions {
  std::string scenePath;
  std::vector<std::string> methods;  ///< each must be in availableMethods()
  /// An existing reference EXR (read with readImage); empty: render one with the path
  /// tracer and write it as <outDir>/reference.exr.
  std::string referencePath;
  double referenceRelMse = 1e-3;    ///< the made reference's target noise (estimated relMSE)
  double referenceSeconds = 300.0;  ///< the made reference's wall-time cap (0 = none)
  int width = 0;                    ///< 0: the scene's film
  int height = 0;
  /// The quality ladder: samples per pixel, or, when timeBudgets is not empty, time budgets
  /// in seconds (RenderOptions::timeBudget) instead.
  std::vector<int> sppLadder = {1, 2, 4, 8, 16, 32, 64};
  std::vector<double> timeBudgets;
  std::optional<uint64_t> seed;  ///< unset: the scene's render.seed
  int threads = 0;               ///< 0: all cores
  std::string outDir;
  /// Settings every run starts from (radiosity solver, elements, shading, gather...);
  /// method, size, spp, time budget, seed and threads are set per run from the above.
  RenderOptions render;
};

/// One render of the ladder.
struct CompareRun {
  std::string method;
  std::string setting;   ///< "spp4" or "t0.5s"; the file names' suffix
  int spp = 0;           ///< the samples per pixel it rendered
  double seconds = 0.0;  ///< wall time of load + prepare + render, this process, this run
  ImageMetrics error;    ///< against the reference
  std::string image;     ///< file names in outDir: <method>_<setting>.png (and .exr)
  std::string errorMap;  ///< <method>_<setting>_error.png
};

struct CompareResult {
  std::vector<CompareRun> runs;
  bool referenceMade = false;  ///< rendered here (else read from referencePath)
  int referenceSpp = 0;        ///< from the reference's metadata ("spp"), 0 if absent
  double referenceNoise = -1;  ///< estimated relMSE of the reference ("noise_relmse"), -1 if absent
  double referenceSeconds = 0.0;
  std::string referenceSource;  ///< the path the reference came from
  int width = 0, height = 0;
  std::vector<std::string> files;  ///< every file written, relative to outDir
};

/// The fixed log scale of every error map (per-pixel relMSE 1e-4 .. 1): maps of different
/// runs and methods are comparable at a glance.
inline constexpr double kErrorMapLo = 1e-4;
inline constexpr double kErrorMapHi = 1.0;

/// Where index.html puts the plot and the reference, in CSS pixels from the page's top
/// left (a fixed layout, so a screenshot test knows where to look): {left, top, width, height}.
inline constexpr int kReportPlotBox[4] = {16, 80, 760, 480};
inline constexpr int kReportReferenceBox[4] = {800, 80, 256, 256};  ///< the image scaled to 256 wide
/// Where the runs' images start: below this y (CSS pixels), in rows per method.
inline constexpr int kReportRunsTop = 580;
/// Width in CSS pixels each run's image and error map are shown at (pixelated scaling).
inline constexpr int kReportThumbWidth = 160;

/// Runs the comparison and writes, into options.outDir (created if missing; every file
/// written to a temporary name and renamed): reference.exr/.png (when made),
/// <method>_<setting>.exr/.png, <method>_<setting>_error.png, error_scale.png,
/// results.csv, plot.svg, plot.png and index.html. Throws Error for an unknown method
/// (the message lists the valid ones, as renderScene's), a bad ladder, or a reference of
/// the wrong size; SceneError for a bad scene.
CompareResult runCompare(const CompareOptions& options, Observer* observer = nullptr);

/// results.csv's text: a header "method,setting,spp,seconds,relmse,rmse,ssim", one row a run.
std::string compareCsv(const CompareResult& result);
/// index.html's text: plot, reference, every run's image and error map, a results table.
std::string compareHtml(const CompareOptions& options, const CompareResult& result);

}  // namespace radray
