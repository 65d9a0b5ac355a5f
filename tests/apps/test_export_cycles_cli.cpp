// `radray export-cycles` end to end: the prepared scene as JSON for bench/cycles/
// (world-space triangles with their front side, materials, lamps in radray's units, the
// camera as the rays radray makes), and bad input refused with no file written.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace fs = std::filesystem;

namespace {

using radray::test::CliRun;
using radray::test::freshDir;
using radray::test::runCli;

constexpr double kPi = 3.14159265358979323846;

nlohmann::json readJson(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

double dot3(const nlohmann::json& a, const nlohmann::json& b) {
  return a[0].get<double>() * b[0].get<double>() + a[1].get<double>() * b[1].get<double>() +
         a[2].get<double>() * b[2].get<double>();
}

// A camera on +z looking at the origin, a 2 x 2 floor turned to face +y, a one-sided area
// lamp, a mirror block with no material's default, a point lamp and a sun.
const char* kScene = R"({
  "camera": {"fov": 60, "fov_axis": "x", "look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}},
  "film": {"width": 64, "height": 64, "filter": "box"},
  "render": {"spp": 4, "max_depth": 12, "ambient": [0.1, 0.2, 0.3]},
  "materials": {"white": {"kd": [0.8, 0.7, 0.6]}, "mirror": {"kr": 0.9, "two_sided": false},
                "glossy": {"kd": 0.3, "ks": 0.4, "ns": 50, "phong": "energy"}},
  "shapes": [
    {"type": "rectangle", "id": "floor", "material": "white", "size": [2, 2],
     "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}},
    {"type": "rectangle", "id": "lamp", "material": "glossy", "emission": [4, 5, 6], "size": [0.5, 0.5],
     "transform": [{"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [0, 2, 0]}]},
    {"type": "box", "id": "block", "material": "mirror", "min": [0, 0, 0], "max": [0.5, 1, 0.5]},
    {"type": "rectangle", "id": "plain", "size": [1, 1]}
  ],
  "lights": [
    {"type": "point", "position": [1, 3, 2], "intensity": [10, 20, 30]},
    {"type": "directional", "direction": [0, -2, 0], "irradiance": 7}
  ]
})";

fs::path writeScene(const fs::path& d) {
  const fs::path p = d / "scene.json";
  std::ofstream(p) << kScene;
  return p;
}

TEST(ExportCyclesCli, WritesTheCameraAsRadraysRays) {
  const fs::path d = freshDir("exportcycles_camera");
  const CliRun r = runCli("export-cycles " + writeScene(d).string() + " -o " + (d / "x.json").string() +
                          " --width 40 --height 20");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_NE(r.out.find("wrote " + (d / "x.json").string() + " (4 shapes, 18 triangles, 2 lamps)"),
            std::string::npos)
      << r.out;
  const auto j = readJson(d / "x.json");
  EXPECT_EQ(j["format"], "radray-cycles-export");
  EXPECT_EQ(j["version"], 1);
  EXPECT_EQ(j["film"]["width"], 40);  // --width/--height override the film
  EXPECT_EQ(j["film"]["height"], 20);
  EXPECT_EQ(j["film"]["filter"], "box");
  EXPECT_EQ(j["render"]["max_depth"], 12);   // the mirror recursion limit
  EXPECT_EQ(j["render"]["path_depth"], -1);  // path_depth absent: unlimited
  EXPECT_EQ(j["render"]["rr_depth"], 3);
  const auto& c = j["camera"];
  EXPECT_EQ(c["type"], "perspective");
  EXPECT_EQ(c["eye"], nlohmann::json::array({0.0, 0.0, 5.0}));
  // Looking down -z with +y up: the image's right is world +x (camera +x is the image's left).
  EXPECT_NEAR(c["forward"][2].get<double>(), -1.0, 1e-12);
  EXPECT_NEAR(c["right"][0].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(c["up"][1].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(dot3(c["right"], c["up"]), 0.0, 1e-12);
  // fov 60 across x; y spans half as much at 40 x 20 (float in the camera: 1e-7).
  EXPECT_NEAR(c["tan_half_x"].get<double>(), std::tan(kPi / 6), 1e-7);
  EXPECT_NEAR(c["tan_half_y"].get<double>(), std::tan(kPi / 6) / 2, 1e-7);
  EXPECT_EQ(j["environment"]["type"], "none");
  EXPECT_NEAR(j["environment"]["ambient"][2].get<double>(), 0.3, 1e-7);
}

TEST(ExportCyclesCli, WritesWorldTrianglesMaterialsAndLampsInRadraysUnits) {
  const fs::path d = freshDir("exportcycles_content");
  const CliRun r =
      runCli("export-cycles " + writeScene(d).string() + " -o " + (d / "x.json").string() + " -q");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  EXPECT_EQ(r.out, "");
  const auto j = readJson(d / "x.json");
  ASSERT_EQ(j["shapes"].size(), 4u);
  const auto& floor = j["shapes"][0];
  EXPECT_EQ(floor["id"], "floor");
  const auto& p = floor["positions"];
  const auto& idx = floor["indices"];
  ASSERT_EQ(p.size(), 12u);  // 4 corners, world space: the x-z square of side 2 at y = 0
  ASSERT_EQ(idx.size(), 6u);
  for (int v = 0; v < 4; ++v) {
    EXPECT_NEAR(std::abs(p[3 * v].get<double>()), 1.0, 1e-6);
    EXPECT_NEAR(p[3 * v + 1].get<double>(), 0.0, 1e-6);
    EXPECT_NEAR(std::abs(p[3 * v + 2].get<double>()), 1.0, 1e-6);
  }
  // Counter-clockwise winding is the front: the floor's first triangle faces +y.
  auto corner = [&](int k, int a) { return p[3 * idx[k].get<int>() + a].get<double>(); };
  const double e1[3] = {corner(1, 0) - corner(0, 0), corner(1, 1) - corner(0, 1),
                        corner(1, 2) - corner(0, 2)};
  const double e2[3] = {corner(2, 0) - corner(0, 0), corner(2, 1) - corner(0, 1),
                        corner(2, 2) - corner(0, 2)};
  EXPECT_GT(e1[2] * e2[0] - e1[0] * e2[2], 0.0);  // (e1 x e2).y
  // The rectangle has vertex normals (Phong by default), world space: +y at every corner.
  EXPECT_EQ(floor["shading"], "phong");
  ASSERT_EQ(floor["normals"].size(), 12u);
  for (int v = 0; v < 4; ++v) EXPECT_NEAR(floor["normals"][3 * v + 1].get<double>(), 1.0, 1e-6);

  const auto& mats = j["materials"];
  ASSERT_EQ(mats.size(), 4u);  // three named, then the default grey
  EXPECT_EQ(floor["material"], 0);
  EXPECT_NEAR(mats[0]["kd"][1].get<double>(), 0.7, 1e-7);
  EXPECT_NEAR(mats[1]["kr"][0].get<double>(), 0.9, 1e-7);
  EXPECT_EQ(mats[1]["two_sided"], false);
  EXPECT_EQ(mats[2]["phong"], "energy");
  EXPECT_NEAR(mats[2]["ns"].get<double>(), 50.0, 0.0);
  EXPECT_NEAR(mats[2]["specular_color"][0].get<double>(), 0.4, 1e-7);
  EXPECT_EQ(j["shapes"][3]["material"], 3);
  EXPECT_NEAR(mats[3]["kd"][0].get<double>(), 0.5, 0.0);

  const auto& lamp = j["shapes"][1];
  EXPECT_EQ(lamp["emission"], nlohmann::json::array({4.0, 5.0, 6.0}));  // radiance W/(m^2 sr)
  EXPECT_EQ(lamp["emit_two_sided"], false);
  EXPECT_NEAR(lamp["positions"][1].get<double>(), 2.0, 1e-6);
  EXPECT_EQ(j["shapes"][2]["indices"].size(), 36u);  // the box: 12 triangles

  const auto& lights = j["lights"];
  ASSERT_EQ(lights.size(), 2u);
  EXPECT_EQ(lights[0]["type"], "point");
  EXPECT_EQ(lights[0]["position"], nlohmann::json::array({1.0, 3.0, 2.0}));
  EXPECT_EQ(lights[0]["intensity"], nlohmann::json::array({10.0, 20.0, 30.0}));  // W/sr
  EXPECT_EQ(lights[1]["type"], "directional");
  EXPECT_EQ(lights[1]["irradiance"], nlohmann::json::array({7.0, 7.0, 7.0}));  // W/m^2
  EXPECT_NEAR(lights[1]["direction"][1].get<double>(), -1.0, 1e-7);            // normalised
  EXPECT_NE(lights[0]["source"].get<std::string>().find("scene.json:"), std::string::npos);
}

TEST(ExportCyclesCli, WritesGlassForCyclesGlassBsdf) {
  // build_scene.py turns "dielectric" into Cycles' sharp Glass BSDF of index ior.
  const fs::path d = freshDir("exportcycles_glass");
  std::ofstream(d / "glass.json") << R"({
  "materials": {"ball": {"glass": {"type": "dielectric", "ior": 1.33, "transmittance": [0.9, 1, 0.8]}},
                "pane": {"glass": {"type": "thin"}}},
  "shapes": [{"type": "sphere", "material": "ball"}, {"type": "rectangle", "material": "pane"}]
})";
  const CliRun r =
      runCli("export-cycles " + (d / "glass.json").string() + " -o " + (d / "x.json").string() + " -q");
  ASSERT_EQ(r.exitCode, 0) << r.out;
  const auto j = readJson(d / "x.json");
  const auto& ball = j["materials"][0];
  EXPECT_EQ(ball["glass"], "dielectric");
  EXPECT_NEAR(ball["ior"].get<double>(), 1.33, 1e-6);
  EXPECT_NEAR(ball["glass_transmittance"][2].get<double>(), 0.8, 1e-7);
  EXPECT_NEAR(ball["glass_reflectance"][0].get<double>(), 1.0, 0.0);
  EXPECT_NEAR(ball["kd"][0].get<double>(), 0.0, 0.0);
  EXPECT_EQ(j["materials"][1]["glass"], "thin");
  EXPECT_NEAR(j["materials"][1]["ior"].get<double>(), 1.5, 0.0);
  EXPECT_EQ(j["materials"][2]["glass"], "none");  // the default grey
}

TEST(ExportCyclesCli, RefusesABadSceneWithItsLocationAndWritesNothing) {
  const fs::path d = freshDir("exportcycles_bad");
  std::ofstream(d / "bad.json") << "{\n  \"render\": {\"spp\": 0}\n}\n";
  const CliRun r = runCli("export-cycles " + (d / "bad.json").string() + " -o " + (d / "x.json").string());
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("bad.json:2:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("'spp' must be at least 1, got 0"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "x.json"));
  EXPECT_EQ(std::distance(fs::directory_iterator(d), fs::directory_iterator()), 1);
}

}  // namespace
