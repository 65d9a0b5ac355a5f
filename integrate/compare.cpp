#include "integrate/compare.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/atomic_file.h"
#include "core/scene_desc.h"
#include "core/text.h"
#include "integrate/compare_plot.h"
#include "radray/error.h"
#include "radray/radray.h"
#include "raytrace/integrator.h"
#include "raytrace/path.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/reference.h"
#include "raytrace/sampler.h"

namespace radray {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string formatG(double v, int digits = 6) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

/// Writes to a temporary name beside `path`, then renames it into place.
void writeTextFile(const fs::path& path, const std::string& text) {
  writeFileAtomically(path.string(), text);
}

/// "t0.5s", "t2s": a time budget as a file-name suffix.
std::string budgetSetting(double seconds) { return std::string("t") + formatG(seconds, 4) + "s"; }

void checkOptions(const CompareOptions& o) {
  if (o.methods.empty()) throw Error("compare: no methods given");
  const auto& valid = availableMethods();
  for (const auto& m : o.methods)
    if (std::find(valid.begin(), valid.end(), m) == valid.end())
      throw Error(unknownName("method", m, "methods", valid, NameOrder::AsGiven));
  for (size_t i = 0; i < o.methods.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (o.methods[i] == o.methods[j]) throw Error("compare: method '" + o.methods[i] + "' is given twice");
  if (o.timeBudgets.empty()) {
    if (o.sppLadder.empty()) throw Error("compare: the spp ladder is empty");
    for (int s : o.sppLadder)
      if (s < 1) throw Error("compare: ladder spp must be positive (got " + std::to_string(s) + ")");
  } else {
    for (double t : o.timeBudgets)
      if (!(t > 0.0) || !std::isfinite(t))
        throw Error("compare: time budgets must be positive (got " + formatG(t) + ")");
  }
  if (!(o.referenceRelMse > 0.0)) throw Error("compare: the reference relMSE must be positive");
  if (o.width < 0 || o.height < 0 || o.threads < 0)
    throw Error("compare: width, height and threads must not be negative");
  if (o.outDir.empty()) throw Error("compare: no output directory given");
}

int metaInt(const Image& img, const std::string& key, int fallback) {
  const auto it = img.metadata().find(key);
  if (it == img.metadata().end()) return fallback;
  try {
    return std::stoi(it->second);
  } catch (...) {
    return fallback;
  }
}

double metaDouble(const Image& img, const std::string& key, double fallback) {
  const auto it = img.metadata().find(key);
  if (it == img.metadata().end()) return fallback;
  try {
    return std::stod(it->second);
  } catch (...) {
    return fallback;
  }
}

/// Forwards to the caller's observer, but each distinct warning only once: every run of
/// the ladder loads the scene again and would repeat its warnings.
class OnceObserver : public Observer {
 public:
  explicit OnceObserver(Observer* inner) : mInner(inner) {}
  bool progress(const std::string& stage, double fraction) override {
    return mInner ? mInner->progress(stage, fraction) : true;
  }
  void diagnostic(Severity severity, const std::string& message) override {
    if (!mInner) return;
    if (severity == Severity::Warning && !mSeen.insert(message).second) return;
    mInner->diagnostic(severity, message);
  }

 private:
  Observer* mInner;
  std::set<std::string> mSeen;
};

}  // namespace

CompareResult runCompare(const CompareOptions& options, Observer* callerObserver) {
  checkOptions(options);
  OnceObserver once(callerObserver);
  Observer* observer = &once;
  CompareResult result;
  const fs::path out(options.outDir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (!fs::is_directory(out)) throw Error("cannot create output directory '" + options.outDir + "'");
  auto info = [&](const std::string& msg) {
    if (observer) observer->diagnostic(Severity::Info, msg);
  };
  auto note = [&](const std::string& name) { result.files.push_back(name); };

  // The scene once: its film size (what every render and the reference must match).
  const SceneDesc desc = loadScene(options.scenePath);
  for (const auto& w : desc.warnings)  // as renderScene words them (so each shows once)
    observer->diagnostic(Severity::Warning, w.loc.str() + ": warning: " + w.message);
  PrepareOptions po;
  po.width = options.width;
  po.height = options.height;
  const auto scene = prepareScene(desc, po);
  result.width = scene->film.width;
  result.height = scene->film.height;
  if (result.width <= 0 || result.height <= 0) throw Error("image size must be positive");
  const uint64_t seed = options.seed.value_or(scene->render.seed);

  // The reference: read, or rendered with the path tracer to the requested noise.
  Image reference;
  if (!options.referencePath.empty()) {
    reference = readImage(options.referencePath);
    if (reference.width() != result.width || reference.height() != result.height)
      throw Error("reference '" + options.referencePath + "' is " + std::to_string(reference.width()) + "x" +
                  std::to_string(reference.height()) + " but the renders are " +
                  std::to_string(result.width) + "x" + std::to_string(result.height) +
                  "; give --width and --height to match it");
    if (reference.channelIndex("R") < 0 || reference.channelIndex("G") < 0 || reference.channelIndex("B") < 0)
      throw Error("reference '" + options.referencePath + "' has no R, G, B channels");
    result.referenceSource = options.referencePath;
    result.referenceSpp = metaInt(reference, "spp", 0);
    result.referenceNoise = metaDouble(reference, "noise_relmse", -1.0);
    result.referenceSeconds = metaDouble(reference, "reference.seconds", 0.0);
  } else {
    // Unlimited path length whatever the scene says: a depth cut would be a bias of the
    // ground truth, largest in bright closed rooms. Russian roulette ends the paths.
    PathOptions pathOptions = PathOptions::fromScene(scene->render);
    pathOptions.maxDepth.reset();
    const PathIntegrator path(*scene, pathOptions);
    RenderJob job;
    job.width = result.width;
    job.height = result.height;
    job.seed = hashCombine(seed, 0x7265666572656e63ull);  // "referenc": independent of the runs' seeds
    job.threads = options.threads;
    job.filter = scene->film.filter;
    job.filterRadius = static_cast<float>(scene->film.filterRadius);
    ReferenceOptions ro;
    ro.targetRelMse = options.referenceRelMse;
    ro.timeBudgetSeconds = options.referenceSeconds;
    RunStats stats;
    ReferenceReport report;
    info("compare: rendering the reference (path, unlimited depth, Russian roulette from bounce " +
         std::to_string(path.rouletteDepth()) + ", target relMSE " + formatG(ro.targetRelMse) + ")");
    reference = renderReference(*scene, path, job, ro, observer, stats, &report);
    reference.metadata()["scene"] = options.scenePath;
    reference.metadata()["reference.max_depth"] = "unlimited";
    reference.metadata()["reference.rr_depth"] = std::to_string(path.rouletteDepth());
    writeImage(reference, (out / "reference.exr").string());
    note("reference.exr");
    result.referenceMade = true;
    result.referenceSource = (out / "reference.exr").string();
    result.referenceSpp = report.spp;
    result.referenceNoise = report.noiseRelMse;
    result.referenceSeconds = report.seconds;
    if (!report.converged)
      info("compare: warning: the reference stopped at estimated relMSE " + formatG(report.noiseRelMse) +
           " (target " + formatG(ro.targetRelMse) + ")");
  }
  writeImage(reference, (out / "reference.png").string());
  note("reference.png");

  // The ladder, method by method.
  const ErrorScale scale{kErrorMapLo, kErrorMapHi};
  const size_t steps = options.timeBudgets.empty() ? options.sppLadder.size() : options.timeBudgets.size();
  for (const auto& method : options.methods) {
    for (size_t i = 0; i < steps; ++i) {
      CompareRun run;
      run.method = method;
      RenderOptions ro = options.render;
      ro.method = method;
      ro.width = result.width;
      ro.height = result.height;
      ro.seed = seed;
      ro.threads = options.threads;
      // The path tracer is the reference's own estimator: run it at the reference's
      // (unlimited) path length, so that its rows measure noise against time, not the
      // scene's depth cut (an explicit render.pathDepth in the options still wins).
      if (method == "path" && !ro.pathDepth) ro.pathDepth = -1;
      if (options.timeBudgets.empty()) {
        ro.spp = options.sppLadder[i];
        run.setting = "spp" + std::to_string(ro.spp);
      } else {
        ro.timeBudget = options.timeBudgets[i];
        run.setting = budgetSetting(ro.timeBudget);
      }
      const auto t0 = Clock::now();
      RenderResult r = renderScene(options.scenePath, ro, observer);
      run.seconds = since(t0);
      run.spp = r.stats.spp;
      run.error = compareImages(r.image, reference);
      const std::string base = method + "_" + run.setting;
      auto& md = r.image.metadata();
      md["compare.seconds"] = formatG(run.seconds);
      md["compare.relmse"] = formatG(run.error.relMse);
      md["compare.rmse"] = formatG(run.error.rmse);
      md["compare.ssim"] = formatG(run.error.ssim);
      writeImage(r.image, (out / (base + ".exr")).string());
      writeImage(r.image, (out / (base + ".png")).string());
      writeImage(falseColor(relMseMap(r.image, reference), scale), (out / (base + "_error.png")).string());
      run.image = base + ".png";
      run.errorMap = base + "_error.png";
      note(base + ".exr");
      note(base + ".png");
      note(base + "_error.png");
      info("compare: " + method + " " + run.setting + ": " + std::to_string(run.spp) + " spp, " +
           formatG(run.seconds, 4) + " s, relMSE " + formatG(run.error.relMse, 4) + ", RMSE " +
           formatG(run.error.rmse, 4) + ", SSIM " + formatG(run.error.ssim, 4));
      result.runs.push_back(std::move(run));
    }
  }

  // The report.
  writeImage(colorBar(scale, 360, 44), (out / "error_scale.png").string());
  note("error_scale.png");
  writeTextFile(out / "results.csv", compareCsv(result));
  note("results.csv");
  PlotSpec plot;
  const fs::path scenePath(options.scenePath);
  const std::string parent = scenePath.parent_path().filename().string();
  plot.title =
      "relMSE against wall time: " + (parent.empty() ? "" : parent + "/") + scenePath.filename().string();
  for (const auto& method : options.methods) {
    PlotSeries s;
    s.name = method;
    for (const auto& run : result.runs)
      if (run.method == method) s.points.push_back({run.seconds, run.error.relMse});
    plot.series.push_back(std::move(s));
  }
  const auto shapes = layoutLogLogPlot(plot);
  writeTextFile(out / "plot.svg", plotToSvg(plot, shapes));
  note("plot.svg");
  writeImage(plotToImage(plot, shapes), (out / "plot.png").string());
  note("plot.png");
  writeTextFile(out / "index.html", compareHtml(options, result));
  note("index.html");
  return result;
}

std::string compareCsv(const CompareResult& result) {
  std::string s = "method,setting,spp,seconds,relmse,rmse,ssim\n";
  for (const auto& r : result.runs)
    s += r.method + "," + r.setting + "," + std::to_string(r.spp) + "," + formatG(r.seconds) + "," +
         formatG(r.error.relMse) + "," + formatG(r.error.rmse) + "," + formatG(r.error.ssim) + "\n";
  return s;
}

}  // namespace radray
