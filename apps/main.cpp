// radray: the command-line program. Thin: parse flags, call the library, report.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>

#include "radray/radray.h"

namespace {

/// Progress on stderr: a bar when it is a terminal, plain lines every 10% when not.
class CliObserver : public radray::Observer {
 public:
  explicit CliObserver(bool quiet) : mQuiet(quiet), mTty(isatty(STDERR_FILENO) != 0) {}

  bool progress(const std::string& stage, double fraction) override {
    if (mQuiet) return true;
    const int pct = static_cast<int>(fraction * 100.0 + 1e-9);
    if (mTty) {
      const int width = 40, filled = static_cast<int>(fraction * width);
      std::fprintf(stderr, "\r%-8s [%s%s] %3d%%", stage.c_str(), std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), pct);
      if (fraction >= 1.0) std::fputc('\n', stderr);
      std::fflush(stderr);
    } else if (pct / 10 != mLastDecile || stage != mLastStage) {
      mLastDecile = pct / 10;
      mLastStage = stage;
      std::fprintf(stderr, "%s: %d%%\n", stage.c_str(), pct);
    }
    return true;
  }

  void diagnostic(radray::Severity severity, const std::string& message) override {
    if (mTty) std::fputc('\r', stderr);
    std::fprintf(stderr, "%s\n", message.c_str());
  }

 private:
  bool mQuiet;
  bool mTty;
  int mLastDecile = -1;
  std::string mLastStage;
};

bool hasImageExtension(const std::string& path) {
  const std::string ext = std::filesystem::path(path).extension().string();
  return ext == ".exr" || ext == ".png";
}

void writeTextAtomically(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  if (target.has_parent_path()) std::filesystem::create_directories(target.parent_path());
  const std::filesystem::path tmp = target.parent_path() / ("." + target.filename().string() + ".tmp");
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    f << text;
    if (!f) throw radray::Error("cannot write '" + path + "'");
  }
  std::filesystem::rename(tmp, target);
}

int runRender(const std::string& scene, const std::vector<std::string>& outputs,
              const radray::RenderOptions& options, float exposure, const std::string& statsPath,
              bool quiet) {
  for (const auto& o : outputs)
    if (!hasImageExtension(o))
      throw radray::Error("cannot write '" + o + "': unsupported image format; valid formats: .exr, .png");
  CliObserver observer(quiet);
  radray::RenderResult result = radray::renderScene(scene, options, &observer);
  const auto t0 = std::chrono::steady_clock::now();
  radray::ImageWriteOptions wo;
  wo.exposure = exposure;
  for (const auto& o : outputs) radray::writeImage(result.image, o, wo);
  result.stats.addStage("write",
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!statsPath.empty()) writeTextAtomically(statsPath, result.stats.toJson());
  if (!quiet) {
    std::cout << result.stats.summary();
    for (const auto& o : outputs) std::cout << "  wrote " << o << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"radray: a hybrid radiosity and ray-tracing renderer"};
  app.require_subcommand(1);
  auto* render = app.add_subcommand("render", "Render a scene (.json or Mitsuba .xml) to images");

  std::string scene, statsPath;
  std::vector<std::string> outputs;
  radray::RenderOptions options;
  uint64_t seed = 0;
  float exposure = 0.0f;
  bool quiet = false;
  std::string methodHelp = "Rendering method: ";
  for (const auto& m : radray::availableMethods()) methodHelp += m + " ";
  methodHelp += "(default: the scene's, else " + radray::defaultMethod() + ")";

  render->add_option("scene", scene, "Scene file (.json or Mitsuba 3 .xml)")->required();
  render->add_option("-o,--output", outputs, "Output image, .exr (linear, with layers) or .png (sRGB); repeatable")
      ->required();
  render->add_option("--method", options.method, methodHelp);
  render->add_option("--width", options.width, "Image width in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  render->add_option("--height", options.height, "Image height in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  render->add_option("--spp", options.spp, "Samples per pixel (overrides the scene's)")
      ->check(CLI::PositiveNumber);
  auto* seedOpt = render->add_option("--seed", seed, "Random seed (same seed: bit-identical image)");
  render->add_option("--threads", options.threads, "Worker threads (default: all cores)")
      ->check(CLI::PositiveNumber);
  render->add_option("--exposure", exposure, "PNG exposure in stops (pixel values times 2^exposure)");
  render->add_option("--stats", statsPath, "Write the run summary as JSON to this file");
  render->add_flag("-q,--quiet", quiet, "No progress and no summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  if (*seedOpt) options.seed = seed;

  try {
    if (*render) return runRender(scene, outputs, options, exposure, statsPath, quiet);
  } catch (const radray::SceneError& e) {
    std::cerr << e.what() << "\n";
    return 1;
  } catch (const radray::Cancelled&) {
    std::cerr << "radray: cancelled\n";
    return 130;
  } catch (const std::exception& e) {
    std::cerr << "radray: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
