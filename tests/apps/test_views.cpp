// Walkthroughs: many views after one solve; solve once, render from the saved solution.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "radray/image.h"

namespace fs = std::filesystem;

namespace {

struct Out {
  int code = -1;
  std::string text;
};

Out run(const std::string& args) {
  Out r;
  FILE* p = popen((std::string(RADRAY_CLI) + " " + args + " 2>&1").c_str(), "r");
  std::array<char, 4096> buf{};
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.text.append(buf.data(), n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string data(const std::string& f) { return std::string(RADRAY_SOURCE_DIR) + "/tests/data/cli/" + f; }

fs::path fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("radray_views_" + name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

bool sameImage(const radray::Image& a, const radray::Image& b) {
  return a.data().size() == b.data().size() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(Views, ThreeViewsAfterOneSolve) {
  const fs::path d = fresh("three");
  const Out r = run("render " + data("room.json") + " --method hybrid --elements 200 --seed 3 --views " +
                    data("room_views.json") + " -o " + (d / "v_{i}.exr").string());
  ASSERT_EQ(r.code, 0) << r.text;
  EXPECT_EQ(count(r.text, "\n  radiosity    "), 1u) << r.text;  // one solve
  for (int i = 0; i < 3; ++i) EXPECT_NE(r.text.find("view " + std::to_string(i)), std::string::npos) << r.text;
  const radray::Image v0 = radray::readImage((d / "v_0.exr").string());
  const radray::Image v1 = radray::readImage((d / "v_1.exr").string());
  EXPECT_FALSE(sameImage(v0, v1));
  // View 0 is the scene's own camera: the same image as a plain render with that seed.
  const Out single = run("render " + data("room.json") + " --method hybrid --elements 200 --seed 3 -q -o " +
                         (d / "single.exr").string());
  ASSERT_EQ(single.code, 0) << single.text;
  EXPECT_TRUE(sameImage(v0, radray::readImage((d / "single.exr").string())));
}

TEST(Views, OutputsNeedTheIndexPlaceholder) {
  const fs::path d = fresh("noindex");
  const Out r = run("render " + data("room.json") + " --views " + data("room_views.json") + " -o " +
                    (d / "v.exr").string());
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.text.find("with --views every output needs '{i}'"), std::string::npos) << r.text;
  EXPECT_TRUE(fs::is_empty(d));
}

TEST(Views, SolveOnceThenRenderFromTheSolution) {
  const fs::path d = fresh("solve");
  const Out s = run("solve " + data("room.json") + " --elements 200 --seed 1 -o " + (d / "room.sol").string());
  ASSERT_EQ(s.code, 0) << s.text;
  ASSERT_TRUE(fs::exists(d / "room.sol"));
  const Out a = run("render " + data("room.json") + " --method hybrid --elements 200 --seed 1 -q -o " +
                    (d / "a.exr").string());
  const Out b = run("render " + data("room.json") + " --method hybrid --seed 1 --solution " +
                    (d / "room.sol").string() + " -o " + (d / "b.exr").string());
  ASSERT_EQ(a.code, 0) << a.text;
  ASSERT_EQ(b.code, 0) << b.text;
  EXPECT_EQ(b.text.find("\n  radiosity    "), std::string::npos) << "no solve when the solution is given";
  EXPECT_TRUE(sameImage(radray::readImage((d / "a.exr").string()), radray::readImage((d / "b.exr").string())));
  // Against another scene: a clear error.
  const Out c = run("render " + data("lamp_plane.json") + " --method hybrid --solution " +
                    (d / "room.sol").string() + " -o " + (d / "c.exr").string());
  EXPECT_EQ(c.code, 1);
  EXPECT_NE(c.text.find("was made for another scene"), std::string::npos) << c.text;
  EXPECT_FALSE(fs::exists(d / "c.exr"));
}

}  // namespace
