// analyzeScene's decisions (DESIGN.md section 1: model only what a scene needs), each on
// a small scene built in code, and end to end through renderScene: RunStats::decisions,
// the --stats JSON (RunStats::toJson) and the work actually done (no radiosity stage
// when the pass is skipped, no reflection rays in a diffuse-only scene).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "../raytrace/scene_builder.h"
#include "integrate/analysis.h"
#include "radray/radray.h"

namespace radray {
namespace {

/// The reason of one decision ("modelled: ..." or "skipped: ..."), or "" if absent.
std::string reasonOf(const SceneNeeds& n, const std::string& decision) {
  for (const auto& [d, why] : n.decisions)
    if (d == decision) return why;
  return "";
}

bool startsWith(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

/// A floor (material `m`) under a point lamp, unless `lamp` is false.
SceneDesc floorScene(const MaterialDesc& m, bool lamp) {
  SceneDesc d;
  d.materials.push_back(m);
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(2, 2, 1), 0);
  if (lamp) {
    LightDesc l;
    l.type = LightType::Point;
    l.position = DVec3(0, 0, 2);
    l.intensity = Rgb(5.0f);
    d.lights.push_back(l);
  }
  test::lookDown(d, 3.0, 3.0, 8, 8);
  return d;
}

MaterialDesc material(Rgb kd, Rgb ks = Rgb(0.0f), float ns = 0.0f, Rgb kr = Rgb(0.0f)) {
  MaterialDesc m;
  m.name = "m";
  m.kd = kd;
  m.ks = ks;
  m.ns = ns;
  m.kr = kr;
  return m;
}

SceneNeeds analyze(const SceneDesc& d) { return analyzeScene(*prepareScene(d)); }

TEST(Analysis, DecisionsComeInAFixedOrderWithAReasonEach) {
  const SceneNeeds n = analyze(floorScene(material(Rgb(0.5f)), true));
  ASSERT_EQ(n.decisions.size(), 4u);
  EXPECT_EQ(n.decisions[0].first, "radiosity pass");
  EXPECT_EQ(n.decisions[1].first, "per-pixel lamp light");
  EXPECT_EQ(n.decisions[2].first, "mirror rays");
  EXPECT_EQ(n.decisions[3].first, "glossy rays");
  for (const auto& [d, why] : n.decisions)
    EXPECT_TRUE(startsWith(why, "modelled: ") || startsWith(why, "skipped: ")) << d << ": " << why;
}

TEST(Analysis, DiffuseFloorUnderALampNeedsRadiosityAndNoReflectionRays) {
  const SceneNeeds n = analyze(floorScene(material(Rgb(0.5f)), true));
  EXPECT_TRUE(n.radiosityPass);
  EXPECT_TRUE(n.lampShadowRays);
  EXPECT_FALSE(n.mirrorRays);
  EXPECT_FALSE(n.glossyRays);
  EXPECT_EQ(reasonOf(n, "radiosity pass"), "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 1 lamp(s)");
  EXPECT_EQ(reasonOf(n, "mirror rays"), "skipped: no surface is a mirror");
  EXPECT_EQ(reasonOf(n, "glossy rays"), "skipped: no surface has a glossy lobe");
  EXPECT_TRUE(startsWith(reasonOf(n, "per-pixel lamp light"), "modelled: 0 area lamp(s) and 1 point"));
}

TEST(Analysis, NoDiffuseSurfaceSkipsTheRadiosityPass) {
  // A mirror floor: nothing for the solution to hold.
  const SceneNeeds n = analyze(floorScene(material(Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(0.9f)), true));
  EXPECT_FALSE(n.radiosityPass);
  EXPECT_TRUE(n.mirrorRays);
  EXPECT_FALSE(n.glossyRays);
  EXPECT_EQ(reasonOf(n, "radiosity pass"), "skipped: no surface is diffuse");
  EXPECT_EQ(reasonOf(n, "mirror rays"), "modelled: 1 mirror shape(s)");
}

TEST(Analysis, NoLightSkipsTheRadiosityPassAndTheLampRays) {
  const SceneNeeds n = analyze(floorScene(material(Rgb(0.5f)), false));
  EXPECT_FALSE(n.radiosityPass);
  EXPECT_FALSE(n.lampShadowRays);
  EXPECT_EQ(reasonOf(n, "radiosity pass"),
            "skipped: nothing emits light (no emitter, lamp, ambient or environment)");
  EXPECT_EQ(reasonOf(n, "per-pixel lamp light"), "skipped: no lamp or emitter");
}

TEST(Analysis, AmbientLightAloneIsEnoughForTheRadiosityPass) {
  SceneDesc d = floorScene(material(Rgb(0.5f)), false);
  d.render.ambient = Rgb(0.2f);
  const SceneNeeds n = analyze(d);
  EXPECT_TRUE(n.radiosityPass);
  EXPECT_FALSE(n.lampShadowRays);  // the ambient's light is read from the solution
  EXPECT_EQ(reasonOf(n, "radiosity pass"),
            "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 0 lamp(s) and light at infinity");
}

TEST(Analysis, AnEmissiveShapeIsALamp) {
  SceneDesc d = floorScene(material(Rgb(0.5f)), false);
  const int black = test::addMaterial(d, "lamp", Rgb(0.0f));
  auto& lamp = test::addShape(d, "lamp", makeRectangle(), test::translateMatrix(0, 0, 1), black);
  lamp.emission = Rgb(3.0f);
  lamp.flipNormals = true;  // facing the floor
  const SceneNeeds n = analyze(d);
  EXPECT_TRUE(n.radiosityPass);
  EXPECT_TRUE(n.lampShadowRays);
  // The black lamp is not a diffuse shape.
  EXPECT_EQ(reasonOf(n, "radiosity pass"), "modelled: 1 diffuse shape(s) lit by 1 emitter(s), 0 lamp(s)");
  EXPECT_TRUE(startsWith(reasonOf(n, "per-pixel lamp light"), "modelled: 1 area lamp(s) and 0 point"));
}

TEST(Analysis, GlossyAndMirrorLobesAreCountedPerShape) {
  SceneDesc d = floorScene(material(Rgb(0.4f), Rgb(0.3f), 50.0f), true);  // glossy plastic floor
  const int mirror = test::addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(1.0f));
  test::addShape(d, "m1", makeBox(), test::translateMatrix(3, 0, 0), mirror);
  test::addShape(d, "m2", makeBox(), test::translateMatrix(-3, 0, 0), mirror);
  const SceneNeeds n = analyze(d);
  EXPECT_TRUE(n.radiosityPass);  // the plastic's diffuse part
  EXPECT_TRUE(n.glossyRays);
  EXPECT_TRUE(n.mirrorRays);
  EXPECT_EQ(reasonOf(n, "glossy rays"), "modelled: 1 glossy shape(s)");
  EXPECT_EQ(reasonOf(n, "mirror rays"), "modelled: 2 mirror shape(s)");
  EXPECT_EQ(reasonOf(n, "radiosity pass"),
            "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 1 lamp(s); 2 mirror shape(s) in the solve");
}

TEST(Analysis, TheShippedScenesDecideAsExpected) {
  const std::string root = std::string(RADRAY_SOURCE_DIR) + "/scenes/";
  {
    const SceneNeeds n = analyze(loadScene(root + "cornell-box/scene.xml"));
    EXPECT_TRUE(n.radiosityPass);
    EXPECT_FALSE(n.mirrorRays);
    EXPECT_FALSE(n.glossyRays);
    // Seven diffuse shapes; the lamp's black BSDF is not diffuse.
    EXPECT_EQ(reasonOf(n, "radiosity pass"), "modelled: 7 diffuse shape(s) lit by 1 emitter(s), 0 lamp(s)");
  }
  {
    const SceneNeeds n = analyze(loadScene(root + "cornell-mirror/scene.json"));
    EXPECT_TRUE(n.radiosityPass);
    EXPECT_EQ(reasonOf(n, "mirror rays"), "modelled: 1 mirror shape(s)");
    EXPECT_EQ(reasonOf(n, "glossy rays"), "modelled: 1 glossy shape(s)");
    EXPECT_EQ(reasonOf(n, "radiosity pass"),
              "modelled: 6 diffuse shape(s) lit by 1 emitter(s), 0 lamp(s); 1 mirror shape(s) in the solve");
  }
  {
    const SceneNeeds n = analyze(loadScene(root + "window-room/scene.json"));
    EXPECT_EQ(reasonOf(n, "radiosity pass"),
              "modelled: 10 diffuse shape(s) lit by 0 emitter(s), 1 lamp(s) and light at infinity");
  }
  {
    const SceneNeeds n = analyze(loadScene(root + "heightfield/scene.json"));
    EXPECT_EQ(reasonOf(n, "radiosity pass"),
              "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 1 lamp(s) and light at infinity");
    EXPECT_FALSE(n.mirrorRays);
    EXPECT_FALSE(n.glossyRays);
  }
}

// ---- End to end: renderScene's RunStats and its JSON ---------------------------------

class AnalysisEndToEnd : public ::testing::Test {
 protected:
  void SetUp() override {
    mDir = std::filesystem::temp_directory_path() /
           ("radray_analysis_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(mDir);
  }
  void TearDown() override { std::filesystem::remove_all(mDir); }

  std::string write(const std::string& name, const std::string& json) {
    const auto p = mDir / name;
    std::ofstream(p) << json;
    return p.string();
  }

  static RenderResult render(const std::string& path) {
    RenderOptions o;
    o.method = "hybrid";
    o.width = o.height = 8;
    o.spp = 2;
    return renderScene(path, o);
  }

  std::filesystem::path mDir;
};

// A floor seen from above, lit by a point lamp; `mat` is the floor's material.
std::string floorJson(const std::string& mat) {
  return R"({
  "camera": {"fov": 40, "look_at": {"eye": [0, 3, 0.01], "target": [0, 0, 0]}},
  "materials": {"floor": )" +
         mat + R"(},
  "shapes": [{"type": "rectangle", "material": "floor", "size": [4, 4],
              "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}],
  "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 4}]
})";
}

TEST_F(AnalysisEndToEnd, DiffuseOnlySceneRunsNoReflectionRaysAndStatsSaySo) {
  const RenderResult r = render(write("diffuse.json", floorJson(R"({"kd": 0.5})")));
  const SceneNeeds n = analyzeScene(*prepareScene(loadScene((mDir / "diffuse.json").string())));
  // The analysis's decisions, then the hybrid's solve settings for its vertex gather,
  // then what its elements see of the lamp.
  ASSERT_EQ(r.stats.decisions.size(), n.decisions.size() + 2);
  EXPECT_TRUE(std::equal(n.decisions.begin(), n.decisions.end(), r.stats.decisions.begin()));
  EXPECT_EQ(r.stats.decisions[n.decisions.size()].first, "radiosity solve");
  EXPECT_EQ(
      r.stats.decisions[n.decisions.size()].second,
      "2048 elements, link epsilon 0.02 (the radiosity display's: 1024, 0.001): read through the hybrid's "
      "gather at the vertices");
  // Nothing stands between the floor and the point lamp: every element's front sees it
  // whole, every back none of it, and no camera hit casts a shadow ray.
  const uint64_t pairs = r.stats.counter("lamp_visibility.pairs");
  EXPECT_EQ(pairs, 2 * r.stats.counter("radiosity.elements"));
  EXPECT_EQ(r.stats.counter("lamp_visibility.whole"), pairs / 2);
  EXPECT_EQ(r.stats.counter("lamp_visibility.dark"), pairs / 2);
  EXPECT_EQ(r.stats.decisions.back().first, "lamp visibility");
  EXPECT_EQ(r.stats.decisions.back().second,
            fmt::format(
                "of {} element-lamp pairs, {} see the whole lamp (flat lamps: Lambert's closed form; point "
                "lamps: no shadow ray), 0 a flat lamp past at most 24 triangles (exact by clipping), {} none "
                "of it; 0 sampled",
                pairs, pairs / 2, pairs / 2));
  EXPECT_GT(r.stats.stage("radiosity"), 0.0);
  EXPECT_GT(r.stats.counter("radiosity.elements"), 0u);
  EXPECT_EQ(r.stats.counter("rays.reflection"), 0u);  // no mirror, glossy or gather rays
  EXPECT_EQ(r.stats.counter("rays.shadow"), 0u);

  const auto j = nlohmann::json::parse(r.stats.toJson());
  ASSERT_TRUE(j.contains("decisions"));
  EXPECT_EQ(j["decisions"]["mirror rays"], "skipped: no surface is a mirror");
  EXPECT_EQ(j["decisions"]["glossy rays"], "skipped: no surface has a glossy lobe");
  EXPECT_EQ(j["decisions"]["radiosity pass"], "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 1 lamp(s)");
  EXPECT_EQ(j["counters"]["rays.reflection"], 0);
  // The human-readable summary lists them too.
  EXPECT_NE(r.stats.summary().find("mirror rays: skipped: no surface is a mirror"), std::string::npos);
}

// Energy bookkeeping in an open scene: a floor under a lamp, nothing else that reflects,
// so no interreflection. Through the whole pipeline at default settings (the solve, its
// vertex gather, the lamps' closed form), every pixel is exactly the lamp's direct term
// and the interreflected layer is 0: the solution's lamp light is not added twice.
TEST_F(AnalysisEndToEnd, LampOverAnOpenFloorGivesExactlyTheDirectTerm) {
  const std::string common = R"(
  "camera": {"type": "orthographic", "height": 3, "look_at": {"eye": [0, 0.5, 0], "target": [0, 0, 0], "up": [0, 0, -1]}},
  "film": {"filter": "box", "filter_radius": 1e-6},
  "materials": {"floor": {"kd": 0.5}, "black": {"kd": 0}},)";
  const std::string floor = R"({"type": "rectangle", "material": "floor", "size": [4, 4],
              "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}})";
  // A point lamp of 4 W/sr 2 m up; a 1 m square lamp of radiance 10 facing down, 1 m up.
  const std::string point = "{" + common + R"( "shapes": [)" + floor +
                            R"(], "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 4}]})";
  const std::string area = "{" + common + R"( "shapes": [)" + floor + R"(,
     {"type": "rectangle", "material": "black", "emission": 10, "size": [1, 1],
      "transform": [{"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [0, 1, 0]}]}]})";
  // Pixel (x, y)'s floor point, up to the image's orientation (both lamps are symmetric);
  // the camera is under the square lamp, so it sees only the floor.
  const int n = 12;
  auto floorPoint = [&](int x, int y) {
    return DVec3(3.0 * ((x + 0.5) / n - 0.5), 0.0, 3.0 * ((y + 0.5) / n - 0.5));
  };
  // Lambert's corner formula for the square, in double.
  auto squareIrradiance = [](const DVec3& p) {
    const DVec3 c[4] = {{-0.5, 1, -0.5}, {0.5, 1, -0.5}, {0.5, 1, 0.5}, {-0.5, 1, 0.5}};
    double sum = 0.0;
    for (int i = 0; i < 4; ++i) {
      const DVec3 a = glm::normalize(c[i] - p), b = glm::normalize(c[(i + 1) % 4] - p);
      const DVec3 g = glm::cross(a, b);
      sum += std::acos(glm::clamp(glm::dot(a, b), -1.0, 1.0)) * g.y / glm::length(g);
    }
    return 10.0 * 0.5 * std::abs(sum);
  };
  for (const bool isArea : {false, true}) {
    RenderOptions o;
    o.method = "hybrid";
    o.width = o.height = n;
    o.spp = 1;
    const RenderResult r = renderScene(write(isArea ? "area.json" : "point.json", isArea ? area : point), o);
    const Image& img = r.image;
    const int R = img.channelIndex("R"), D = img.channelIndex("direct.R"), I = img.channelIndex("indirect.R");
    double worst = 0.0;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const DVec3 p = floorPoint(x, y);
        const double r2 = glm::dot(p - DVec3(0, 2, 0), p - DVec3(0, 2, 0));
        const double e = isArea ? squareIrradiance(p) : 4.0 * 2.0 / (r2 * std::sqrt(r2));
        const double expected = 0.5 / 3.14159265358979323846 * e;
        for (int c = 0; c < 3; ++c) {
          ASSERT_EQ(img.at(x, y, I + c), 0.0f)
              << (isArea ? "area" : "point") << " lamp, pixel " << x << "," << y;
          EXPECT_EQ(img.at(x, y, R + c), img.at(x, y, D + c));
          worst = std::max(worst, std::abs(img.at(x, y, D + c) - expected) / expected);
        }
      }
    std::printf("[measured] open floor under the %s lamp: worst relative error of the direct term %.2g\n",
                isArea ? "area" : "point", worst);
    EXPECT_LT(worst, 1e-5);                                // float rounding (measured below 1e-6)
    EXPECT_GT(r.stats.counter("radiosity.elements"), 0u);  // the solve ran, and added nothing twice
    EXPECT_EQ(r.stats.counter("rays.shadow"), 0u);         // the lamp seen whole: no shadow ray
  }
}

// A furnace: a closed box of albedo rho whose inside emits 1, so every surface sees the
// lamp fill its whole hemisphere. The lamp is soft: its direct light comes from the
// vertex gather with the interreflection, no pixel samples it, and every pixel is still
// 1 / (1 - rho). A glossy sphere inside takes the lamp's highlights per pixel (the
// glossy lobe still samples a soft lamp), as the path tracer sees it.
std::string furnaceJson(const std::string& extraMaterial, const std::string& extraShape) {
  return R"({
  "camera": {"fov": 90, "look_at": {"eye": [0.1, -0.2, 0.05], "target": [0.4, 0.3, 1.0], "up": [0, 1, 0]}},
  "render": {"max_depth": 64},
  "materials": {"wall": {"kd": 0.5})" +
         extraMaterial + R"(},
  "shapes": [{"type": "box", "id": "furnace", "material": "wall", "min": [-1, -1, -1], "max": [1, 1, 1],
              "flip_normals": true, "emission": 1})" +
         extraShape + R"(]
})";
}

/// The scene rendered size x size by the hybrid and by the path tracer, with one seed.
std::pair<RenderResult, RenderResult> hybridAndPath(const std::string& path, int size, uint64_t seed,
                                                    int hybridSpp, int pathSpp) {
  RenderOptions o;
  o.width = o.height = size;
  o.seed = seed;
  o.method = "hybrid";
  o.spp = hybridSpp;
  RenderResult h = renderScene(path, o);
  o.method = "path";
  o.spp = pathSpp;
  return {std::move(h), renderScene(path, o)};
}

std::string decision(const RunStats& st, const std::string& name) {
  for (const auto& [k, v] : st.decisions)
    if (k == name) return v;
  return "(no decision '" + name + "')";
}

TEST_F(AnalysisEndToEnd, AFurnacesLampIsSoftAndLeftToTheGather) {
  RenderOptions o;
  o.method = "hybrid";
  o.width = o.height = 8;
  o.spp = 2;
  const std::string path = write("furnace.json", furnaceJson("", ""));
  const RenderResult r = renderScene(path, o);
  EXPECT_EQ(r.stats.counter("soft_lamps"), 1u);
  EXPECT_EQ(r.stats.counter("rays.shadow"), 0u);  // no pixel samples the lamp
  const std::string text = decision(r.stats, "soft lamps");
  const std::string head =
      "modelled: 1 of 1 area lamp(s) (soft: every diffuse element side it lights sees it fill at least 0.5 "
      "of its "
      "hemisphere; its direct light then comes from the gather, not per-pixel samples); soft: 'furnace' (";
  EXPECT_EQ(text.substr(0, head.size()), head);
  EXPECT_NE(text.find("element sides it lights see it fill 0.5 or more; least 1)"), std::string::npos)
      << text;
  const Image& img = r.image;
  const int R = img.channelIndex("R"), D = img.channelIndex("direct.R");
  double worst = 0.0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(img.at(x, y, D), 0.0f);
      worst = std::max(worst, std::abs(img.at(x, y, R) - 2.0) / 2.0);
    }
  std::printf("[measured] soft furnace lamp, rho 0.5: worst pixel off 1 / (1 - rho) by %.2g\n", worst);
  EXPECT_LT(worst, 5e-3);  // measured 1.1e-3: the solver's tolerance

  // Without a gather the lamp is sampled per pixel, and the decision says why.
  o.vertexGather = 0;
  const RenderResult e = renderScene(path, o);
  EXPECT_EQ(decision(e.stats, "soft lamps"),
            "skipped: without a gather (--vertex-gather 0) the hybrid reads the elements, whose direct light "
            "is not "
            "kept per lamp: every area lamp is sampled per pixel");
  EXPECT_GT(e.stats.counter("rays.shadow"), 0u);
  EXPECT_NEAR(e.image.at(3, 3, e.image.channelIndex("direct.R")), 0.5f, 0.1f);  // rho L_e, sampled

  // With --gather 16 the pixels' own gather rays count the soft lamp's emission.
  o.vertexGather = -1;
  o.gather = 16;
  const RenderResult g = renderScene(path, o);
  EXPECT_EQ(g.stats.counter("soft_lamps"), 1u);
  EXPECT_EQ(g.stats.counter("rays.shadow"), 0u);
  double worstGather = 0.0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(g.image.at(x, y, g.image.channelIndex("direct.R")), 0.0f);
      worstGather = std::max(worstGather, std::abs(g.image.at(x, y, g.image.channelIndex("R")) - 2.0) / 2.0);
    }
  std::printf("[measured] soft furnace lamp with --gather 16: worst pixel off by %.2g\n", worstGather);
  EXPECT_LT(worstGather, 5e-3);
}

TEST_F(AnalysisEndToEnd, AMirrorLidOnASoftFurnaceShowsTheFurnacesLight) {
  // The furnace without its top face, which a perfect mirror closes instead: nothing
  // stands between the five emitting faces and the walls (the lamp stays soft), and a
  // lossless mirror keeps every radiance at 1 / (1 - rho) = 2. The camera looks at the
  // mirror, so most pixels are the walls seen in it: the soft lamp's light through the
  // vertex gather, whose rays follow the mirror too.
  const std::string path = write("lid.json", R"({
  "camera": {"fov": 90, "look_at": {"eye": [0.1, -0.2, 0.05], "target": [0.4, 0.3, 1.0], "up": [0, 1, 0]}},
  "render": {"max_depth": 64},
  "materials": {"wall": {"kd": 0.5}, "mirror": {"kd": 0, "kr": 1}},
  "shapes": [
    {"type": "triangles", "id": "furnace", "material": "wall", "emission": 1,
     "positions": [[-1,-1,-1],[-1,1,-1],[-1,1,1],[-1,-1,1],  [1,-1,-1],[1,-1,1],[1,1,1],[1,1,-1],
                   [-1,-1,-1],[-1,-1,1],[1,-1,1],[1,-1,-1],  [-1,1,-1],[1,1,-1],[1,1,1],[-1,1,1],
                   [-1,-1,-1],[1,-1,-1],[1,1,-1],[-1,1,-1]],
     "indices": [[0,1,2],[0,2,3],[4,5,6],[4,6,7],[8,9,10],[8,10,11],[12,13,14],[12,14,15],[16,17,18],[16,18,19]]},
    {"type": "rectangle", "id": "lid", "material": "mirror", "size": [2, 2],
     "transform": [{"rotate": {"axis": [0, 1, 0], "angle": 180}}, {"translate": [0, 0, 1]}]}
  ]
})");
  const auto [h, p] = hybridAndPath(path, 16, 5, 4, 512);
  EXPECT_EQ(h.stats.counter("soft_lamps"), 1u);
  const int F = h.image.channelIndex("reflection.R");
  double hy = 0.0, pt = 0.0, mirrorPixels = 0.0, worstMirror = 0.0;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      hy += h.image.at(x, y, 0) / 256.0, pt += p.image.at(x, y, 0) / 256.0;
      const float r = h.image.at(x, y, F);
      if (r == h.image.at(x, y, 0)) {  // all of the pixel through the mirror
        ++mirrorPixels;
        worstMirror = std::max(worstMirror, std::abs(r - 2.0) / 2.0);
      }
    }
  std::printf(
      "[measured] mirror lid on a soft furnace: hybrid mean %.4f, path %.4f; %g pixels wholly in the mirror, "
      "worst %.2g off 2\n",
      hy, pt, mirrorPixels, worstMirror);
  EXPECT_GT(mirrorPixels, 100.0);
  // Measured 1.984 against 2.000, the mirror's pixels at most 1.0 % off: the solve's
  // light through the mirror comes from one coarser pass (docs/hybrid.md, "Not yet").
  // Sampling the lamp per pixel instead (--vertex-gather 0) gave 1.96.
  EXPECT_LT(worstMirror, 0.02);
  EXPECT_NEAR(hy, pt, 0.02 * pt);
}

TEST_F(AnalysisEndToEnd, GlossyFurnaceWallsKeepTheSoftLampsHighlights) {
  // Glossy walls (k_d 0.3, Blinn-Phong k_s 0.4, n_s 20) in the closed furnace: the lamp
  // is soft, but its highlights on the walls are view dependent, so the glossy lobe
  // still samples it per pixel. The image is the same as with the lamp sampled per
  // pixel for both lobes (--vertex-gather 0, where it stays sharp): the soft lamp's
  // diffuse light moved to the gather, its highlights stayed.
  std::string json = furnaceJson("", "");
  const std::string kd = R"("wall": {"kd": 0.5})";
  json.replace(json.find(kd), kd.size(), R"("wall": {"kd": 0.3, "ks": 0.4, "ns": 20, "phong": "energy"})");
  const std::string path = write("glossy.json", json);
  RenderOptions o;
  o.method = "hybrid";
  o.width = o.height = 8;
  o.seed = 3;
  o.spp = 64;
  const RenderResult soft = renderScene(path, o);
  o.vertexGather = 0;
  const RenderResult sharp = renderScene(path, o);
  EXPECT_EQ(soft.stats.counter("soft_lamps"), 1u);
  EXPECT_EQ(sharp.stats.counter("soft_lamps"), 0u);
  auto mean = [](const Image& img, const char* channel) {
    const int c = img.channelIndex(channel);
    double m = 0.0;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) m += img.at(x, y, c) / 64.0;
    return m;
  };
  const double a = mean(soft.image, "R"), b = mean(sharp.image, "R");
  const double sa = mean(soft.image, "specular.R"), sb = mean(sharp.image, "specular.R");
  std::printf("[measured] glossy furnace: soft %.4f (highlights %.4f), sharp %.4f (highlights %.4f)\n", a, sa,
              b, sb);
  // Measured 2.0736 against 2.0726, highlights 0.3096 both (a fifth of the image: without
  // them the soft image would be 15 % darker). The path tracer gives 2.29: the hybrid
  // has no glossy-to-glossy chains (docs/hybrid.md, "Not yet"), either way.
  EXPECT_GT(sa, 0.2);
  EXPECT_NEAR(sa, sb, 0.02 * sb);
  EXPECT_NEAR(a, b, 0.01 * b);
}

TEST_F(AnalysisEndToEnd, ABoxUnderAnEmittingDomeKeepsTheDomeSharp) {
  // An emitting sphere around a ground with a box on it fills every surface's hemisphere,
  // but the box and the ground stand between it and what it lights: the contact shadow
  // at the box's foot is finer than the solution's mesh, so the dome stays per pixel.
  const std::string path = write("dome.json", R"({
  "camera": {"fov": 50, "look_at": {"eye": [3, 2, 4], "target": [0, 0.5, 0], "up": [0, 1, 0]}},
  "materials": {"ground": {"kd": 0.5}, "box": {"kd": 0.7}, "sky": {"kd": 0}},
  "shapes": [
    {"type": "rectangle", "material": "ground", "size": [10, 10], "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}},
    {"type": "box", "id": "block", "material": "box", "min": [-0.5, 0, -0.5], "max": [0.5, 1, 0.5]},
    {"type": "sphere", "id": "sky", "material": "sky", "center": [0, 0, 0], "radius": 30, "segments": [48, 24],
     "flip_normals": true, "emission": 1}
  ]
})");
  RenderOptions o;
  o.method = "hybrid";
  o.width = o.height = 4;
  o.spp = 1;
  const RenderResult r = renderScene(path, o);
  EXPECT_EQ(r.stats.counter("soft_lamps"), 0u);
  EXPECT_GT(r.stats.counter("rays.shadow"), 0u);
  const std::string text = decision(r.stats, "soft lamps");
  EXPECT_EQ(text.rfind("none (", 0), 0u) << text;
  EXPECT_NE(text.find("least 1; something stands between it and what it lights)"), std::string::npos) << text;
}

TEST_F(AnalysisEndToEnd, ALambertExponentKeepsASurroundingLampSharp) {
  std::string json = furnaceJson("", "");
  const std::string kd = R"("wall": {"kd": 0.5})";
  json.replace(json.find(kd), kd.size(), R"("wall": {"kd": 0.5, "nd": 2})");
  RenderOptions o;
  o.method = "hybrid";
  o.width = o.height = 4;
  o.spp = 1;
  const RenderResult r = renderScene(write("exponent.json", json), o);
  EXPECT_EQ(r.stats.counter("soft_lamps"), 0u);
  EXPECT_GT(r.stats.counter("rays.shadow"), 0u);
  const std::string text = decision(r.stats, "soft lamps");
  EXPECT_EQ(text.rfind("none (", 0), 0u) << text;
  EXPECT_NE(text.find("least 1; "), std::string::npos) << text;
  EXPECT_NE(text.find(" have a Lambert exponent other than 1)"), std::string::npos) << text;
}

TEST_F(AnalysisEndToEnd, MirrorOnlySceneRunsNoRadiosityAndStatsSaySo) {
  const RenderResult r = render(write("mirror.json", floorJson(R"({"kr": 0.9})")));
  EXPECT_EQ(r.stats.stage("radiosity"), 0.0);
  EXPECT_EQ(r.stats.counter("radiosity.elements"), 0u);
  EXPECT_EQ(r.stats.counter("rays.radiosity_form_factors"), 0u);
  EXPECT_GT(r.stats.counter("rays.reflection"), 0u);  // the camera rays follow the mirror

  const auto j = nlohmann::json::parse(r.stats.toJson());
  EXPECT_EQ(j["decisions"]["radiosity pass"], "skipped: no surface is diffuse");
  EXPECT_EQ(j["decisions"]["mirror rays"], "modelled: 1 mirror shape(s)");
  EXPECT_FALSE(j["seconds"].contains("radiosity"));
  // The image is still made: the mirror shows the (black) sky, the lamp is not visible.
  EXPECT_EQ(r.image.width(), 8);
}

TEST_F(AnalysisEndToEnd, UnlitSceneRunsNoRadiosityAndIsBlack) {
  const std::string path = write("dark.json", R"({
  "camera": {"fov": 40, "look_at": {"eye": [0, 3, 0.01], "target": [0, 0, 0]}},
  "shapes": [{"type": "rectangle", "size": [4, 4], "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}]
})");
  const RenderResult r = render(path);
  EXPECT_EQ(r.stats.stage("radiosity"), 0.0);
  const auto j = nlohmann::json::parse(r.stats.toJson());
  EXPECT_EQ(j["decisions"]["radiosity pass"],
            "skipped: nothing emits light (no emitter, lamp, ambient or environment)");
  EXPECT_EQ(j["decisions"]["per-pixel lamp light"], "skipped: no lamp or emitter");
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(r.image.at(x, y, c), 0.0f);
}

TEST_F(AnalysisEndToEnd, GlossySceneRunsGlossyRays) {
  const RenderResult r =
      render(write("glossy.json", floorJson(R"({"kd": 0.4, "ks": 0.4, "ns": 30, "phong": "energy"})")));
  const auto j = nlohmann::json::parse(r.stats.toJson());
  EXPECT_EQ(j["decisions"]["glossy rays"], "modelled: 1 glossy shape(s)");
  EXPECT_GT(r.stats.counter("rays.reflection"), 0u);  // one lobe-sampled ray per diffuse hit
  EXPECT_GT(r.stats.stage("radiosity"), 0.0);
}

// A floor under a sky gradient only (no ambient, no lamp).
std::string skyJson() {
  return R"({
  "camera": {"fov": 20, "look_at": {"eye": [0, 3, 0.01], "target": [0, 0, 0]}},
  "materials": {"floor": {"kd": 0.5}},
  "shapes": [{"type": "rectangle", "material": "floor", "size": [40, 40],
              "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}],
  "environment": {"type": "gradient", "sky": [0.4, 0.6, 1.0], "ground": 0.1}
})";
}

TEST_F(AnalysisEndToEnd, AnEnvironmentGradientAloneLightsTheSolve) {
  // History: the solve once modelled only the uniform ambient, so a gradient-lit scene
  // skipped the pass and the hybrid's floor came out black (0 against the path tracer's
  // 0.26). The solve now gathers the whole light at infinity, and the reason says which.
  const RenderResult r = render(write("sky.json", skyJson()));
  const auto j = nlohmann::json::parse(r.stats.toJson());
  EXPECT_EQ(
      j["decisions"]["radiosity pass"],
      "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 0 lamp(s) and light at infinity (sky gradient)");
  EXPECT_GT(r.stats.stage("radiosity"), 0.0);

  std::string withAmbient = skyJson();
  withAmbient.insert(withAmbient.find("\"environment\""), R"("render": {"ambient": 0.1},)");
  const RenderResult r2 = render(write("sky_ambient.json", withAmbient));
  const auto j2 = nlohmann::json::parse(r2.stats.toJson());
  EXPECT_EQ(
      j2["decisions"]["radiosity pass"],
      "modelled: 1 diffuse shape(s) lit by 0 emitter(s), 0 lamp(s) and light at infinity (sky gradient)");
}

// The floor lit as the path tracer lights it: rho times the cosine-weighted sky
// (Environment::ambientCos), read from the solution (the one owner of the light at
// infinity's first diffuse bounce: the ray pass adds none of it at a diffuse hit).
TEST_F(AnalysisEndToEnd, EnvironmentLightReachesDiffuseSurfacesInTheHybrid) {
  const RenderResult r = render(write("sky.json", skyJson()));
  const double expected = 0.5 * (0.1 + (0.6 - 0.1) * (5.0 / 6.0));
  // Measured: within 0.4% (64 stratified cosine rays per element of a smooth gradient).
  EXPECT_NEAR(r.image.at(4, 4, 1), expected, 0.02 * expected);
  EXPECT_EQ(r.image.at(4, 4, r.image.channelIndex("direct.G")), 0.0f);
  EXPECT_NEAR(r.image.at(4, 4, r.image.channelIndex("indirect.G")), expected, 0.02 * expected);
}

}  // namespace
}  // namespace radray
