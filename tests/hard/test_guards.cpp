// Guards of issue 7: a non-finite sample never reaches a pixel (and is reported once),
// limits refuse what would exhaust memory, and SIGINT writes a valid partial EXR.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "../raytrace/scene_builder.h"
#include "radray/radray.h"
#include "raytrace/integrator.h"

namespace radray {
namespace {

struct RecordingObserver : Observer {
  std::vector<std::string> warnings;
  int progressCalls = 0;
  int cancelAfter = -1;  ///< progress() returns false from this call on (-1: never)
  bool progress(const std::string&, double) override {
    return cancelAfter < 0 || ++progressCalls <= cancelAfter;
  }
  void diagnostic(Severity, const std::string& m) override { warnings.push_back(m); }
};

/// Returns a NaN, an Inf or a finite 1 by pixel: x == 3 NaN, x == 5 +Inf, else 1.
class PoisonIntegrator : public Integrator {
 public:
  std::string name() const override { return "poison"; }
  std::vector<std::string> termNames() const override { return {"direct"}; }
  void sample(const Ray& ray, const PixelFootprint&, PixelSampler&, SampleResult& out,
              RayCounters&) const override {
    // The camera is orthographic looking down -z; the ray's x tells the pixel column.
    const float col = ray.origin.x;
    out.shape = 0;
    if (col > 1.0f && col < 2.0f) {
      out.terms[0] = Rgb(std::nanf(""));
      ++poisoned;
    } else if (col > 6.0f && col < 7.0f) {
      out.terms[0] = Rgb(std::numeric_limits<float>::infinity());
      ++poisoned;
    } else {
      out.terms[0] = Rgb(1.0f);
    }
  }
  mutable std::atomic<uint64_t> poisoned{0};
};

std::unique_ptr<PreparedScene> poisonScene() {
  SceneDesc d;
  test::addShape(d, "poisoned_floor", makeRectangle(), DMat4(1.0), test::addMaterial(d, "m", Rgb(0.5f)));
  d.camera.type = CameraType::Orthographic;
  d.camera.toWorld = lookAtMatrix(DVec3(4, 4, 5), DVec3(4, 4, 0), DVec3(0, 1, 0));
  d.camera.orthoHeight = 8;
  d.film.width = d.film.height = 8;
  d.film.filter = FilterType::Box;
  d.film.filterRadius = 1e-6;
  return prepareScene(d);
}

TEST(HardGuards, NonFiniteSamplesAreDroppedCountedAndReportedOnce) {
  const auto scene = poisonScene();
  PoisonIntegrator poison;
  RenderJob job;
  job.width = job.height = 8;
  job.spp = 4;
  job.filter = FilterType::Box;
  job.filterRadius = 1e-6f;
  job.threads = 2;
  RecordingObserver obs;
  RunStats stats;
  const Image img = renderImage(*scene, poison, job, &obs, stats);
  for (float v : img.data()) ASSERT_TRUE(std::isfinite(v));
  // Two columns of pixels poisoned: every such sample counted and dropped.
  EXPECT_GE(poison.poisoned.load(), 64u);
  EXPECT_EQ(stats.counter("samples.nonfinite"), poison.poisoned.load());
  ASSERT_EQ(obs.warnings.size(), 1u);  // the first one only
  EXPECT_NE(obs.warnings[0].find("non-finite sample dropped at pixel ("), std::string::npos)
      << obs.warnings[0];
  EXPECT_NE(obs.warnings[0].find("method poison"), std::string::npos) << obs.warnings[0];
  EXPECT_NE(obs.warnings[0].find("shape 'poisoned_floor'"), std::string::npos) << obs.warnings[0];
  // A pixel whose every sample was dropped is black, not NaN; the others are 1.
  int black = 0, one = 0;
  for (int x = 0; x < 8; ++x) {
    black += img.at(x, 2, 0) == 0.0f;
    one += img.at(x, 2, 0) == 1.0f;
  }
  EXPECT_EQ(black, 2);
  EXPECT_EQ(one, 6);
}

TEST(HardGuards, CancelledRenderReturnsAPartialImageWhenAsked) {
  const auto scene = poisonScene();
  PoisonIntegrator poison;
  RenderJob job;
  job.width = job.height = 64;
  job.tileSize = 8;
  job.spp = 1;
  job.threads = 1;
  job.partialOnCancel = true;
  RecordingObserver obs;
  obs.cancelAfter = 3;
  RunStats stats;
  const Image img = renderImage(*scene, poison, job, &obs, stats);
  EXPECT_EQ(img.metadata().at("radray:partial"), "true");
  EXPECT_EQ(stats.counter("render.cancelled"), 1u);
  for (float v : img.data()) ASSERT_TRUE(std::isfinite(v));
  job.partialOnCancel = false;
  RecordingObserver obs2;
  obs2.cancelAfter = 3;
  EXPECT_THROW(renderImage(*scene, poison, job, &obs2, stats), Cancelled);
}

const std::string kScene = std::string(RADRAY_SOURCE_DIR) + "/scenes/hard/scale_1.json";

std::string errorOf(const RenderOptions& o) {
  try {
    renderScene(kScene, o);
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

TEST(HardLimits, HugeImageIsRefusedBeforeAllocating) {
  RenderOptions o;
  o.width = o.height = 1000000;
  EXPECT_EQ(errorOf(o),
            "image size 1000000 x 1000000 exceeds the limit of 67108864 pixels "
            "(RenderOptions::maxPixels)");
}

TEST(HardLimits, TriangleAndElementLimits) {
  RenderOptions o;
  o.maxTriangles = 10;  // the scene has 2 + 12 + 2
  EXPECT_EQ(errorOf(o), "the scene has 16 triangles, over the limit of 10 (RenderOptions::maxTriangles)");
  RenderOptions e;
  e.method = "radiosity";
  e.elements = 100000000;
  EXPECT_EQ(errorOf(e),
            "element budget 100000000 exceeds the limit of 4194304 elements "
            "(RenderOptions::maxElements)");
}

const std::string kCli = RADRAY_CLI;  // built before test_hard (tests/CMakeLists.txt)

TEST(HardCli, HugeImageIsRefusedWithAClearMessage) {
  const std::string out = std::string(RADRAY_BINARY_DIR) + "/hard_huge.exr";
  const std::string cmd =
      kCli + " render " + kScene + " -o " + out + " --width 1000000 --height 1000000 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string text;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) text += buf;
  const int status = pclose(p);
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(text.find("image size 1000000 x 1000000 exceeds the limit"), std::string::npos) << text;
  EXPECT_FALSE(std::filesystem::exists(out));
}

/// Runs the CLI with `args` (stderr captured), sends SIGINT once stderr shows
/// `marker`, and returns the exit code (-1: not a normal exit) with stderr's text.
std::pair<int, std::string> interruptWhen(const std::vector<std::string>& args, const std::string& marker) {
  int err[2];
  if (pipe(err) != 0) return {-1, "pipe failed"};
  const pid_t pid = fork();
  if (pid < 0) return {-1, "fork failed"};
  if (pid == 0) {
    dup2(err[1], STDERR_FILENO);
    close(err[0]);
    close(err[1]);
    std::vector<char*> argv{const_cast<char*>(kCli.c_str())};
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(kCli.c_str(), argv.data());
    _exit(127);
  }
  close(err[1]);
  std::string text;
  char buf[256];
  std::FILE* f = fdopen(err[0], "r");
  while (text.find(marker) == std::string::npos && std::fgets(buf, sizeof buf, f)) text += buf;
  if (text.find(marker) != std::string::npos) kill(pid, SIGINT);
  while (std::fgets(buf, sizeof buf, f)) text += buf;
  std::fclose(f);
  int status = 0;
  if (waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return {-1, text};
  return {WEXITSTATUS(status), text};
}

TEST(HardCli, SigintWritesAValidPartialExrAndExits130) {
  const std::filesystem::path dir = std::filesystem::path(RADRAY_BINARY_DIR) / "hard_sigint";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string out = (dir / "partial.exr").string();
  // Long enough to be interrupted (tens of seconds unless stopped), one thread; the
  // first progress line ("render: 0%") is the cue.
  const auto [code, text] = interruptWhen({"render", kScene, "-o", out, "--method", "path", "--width", "512",
                                           "--height", "512", "--spp", "512", "--threads", "1"},
                                          "render: ");
  ASSERT_NE(text.find("render: "), std::string::npos) << text;
  EXPECT_EQ(code, 130) << text;
  EXPECT_NE(text.find("radray: interrupted: wrote the partial image"), std::string::npos) << text;
  const Image img = readImage(out);
  EXPECT_EQ(img.width(), 512);
  EXPECT_EQ(img.metadata().at("radray:partial"), "true");
  for (float v : img.data()) ASSERT_TRUE(std::isfinite(v));
  // Nothing half-written: the directory holds the image only (no temporary).
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    EXPECT_EQ(e.path().filename(), "partial.exr");
  }
  EXPECT_EQ(files, 1);
}

TEST(HardCli, SigintStopsASolveCleanlyWithItsStagesReported) {
  const std::filesystem::path dir = std::filesystem::path(RADRAY_BINARY_DIR) / "hard_sigint_solve";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // A solve of minutes on one thread (100,000 elements, a fine bound), stopped while it
  // links: each stage reports its start (stderr is not a terminal: one line, then its
  // tens after a second), and Ctrl-C ends it with exit 130 and no solution file.
  const std::string box = std::string(RADRAY_SOURCE_DIR) + "/scenes/cornell-box/scene.xml";
  const auto [code, text] = interruptWhen({"solve", box, "-o", (dir / "s.sol").string(), "--elements",
                                           "100000", "--link-epsilon", "1e-5", "--threads", "1"},
                                          "radiosity links: ");
  EXPECT_EQ(code, 130) << text;
  const size_t mesh = text.find("radiosity mesh: 0%"), sources = text.find("radiosity sources: 0%"),
               links = text.find("radiosity links: 0%");
  ASSERT_NE(mesh, std::string::npos) << text;
  ASSERT_NE(sources, std::string::npos) << text;
  ASSERT_NE(links, std::string::npos) << text;
  EXPECT_LT(mesh, sources);
  EXPECT_LT(sources, links);
  EXPECT_NE(text.find("radray: cancelled"), std::string::npos) << text;
  EXPECT_TRUE(std::filesystem::is_empty(dir)) << "a solution or a temporary was left behind";
}

}  // namespace
}  // namespace radray
