// The stage API (radray/session.h) and the scene builder (radray/scene_builder.h):
// known answers (the albedo-0.99 furnace), bit-identity with the file path and with
// renderScene, the plan, the walkthrough at no solve cost, per-session progress and
// cancellation across threads, and the builder's errors word for word.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

#include "../bit_identical.h"
#include "radray/radray.h"
#include "radray/scene_builder.h"
#include "radray/session.h"

namespace radray {
namespace {

const std::string kSrc = RADRAY_SOURCE_DIR;
const std::string kFurnace = kSrc + "/scenes/hard/furnace_099.json";
const std::string kCornellMirror = kSrc + "/scenes/cornell-mirror/scene.json";

double meanOf(const Image& img, const std::string& channel) {
  const int c = img.channelIndex(channel);
  double s = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) s += img.at(x, y, c);
  return s / (double(img.width()) * img.height());
}

using test::expectBitIdentical;

/// scenes/hard/furnace_099.json built by hand: a closed box of albedo 0.99 whose inside
/// emits radiance 1, seen from inside.
SceneBuilder furnaceBuilder() {
  SceneBuilder b("furnace");
  MaterialSpec wall;
  wall.name = "wall";
  wall.kd = {0.99f, 0.99f, 0.99f};
  b.addMaterial(wall);
  ShapeSpec box;
  box.material = "wall";
  box.emission = Rgb3{1.0f, 1.0f, 1.0f};
  box.flipNormals = true;
  b.addBox("furnace", box);
  CameraSpec cam = CameraSpec::lookAt({0.1, -0.2, 0.05}, {0.4, 0.3, 1.0}, {0, 1, 0}, 90.0);
  b.setCamera(cam);
  b.setFilm(8, 8);
  b.setSpp(4);
  b.setMirrorDepth(65536);
  return b;
}

/// scenes/cornell-mirror/scene.json built by hand, number for number.
SceneBuilder cornellMirrorBuilder(Rgb3 lightRadiance = {17.0f, 12.0f, 4.0f}) {
  SceneBuilder b("cornell-mirror (built)");
  auto mat = [&](const std::string& name, Rgb3 kd) {
    MaterialSpec m;
    m.name = name;
    m.kd = kd;
    return m;
  };
  b.addMaterial(mat("left", {0.63f, 0.065f, 0.05f}));
  b.addMaterial(mat("right", {0.14f, 0.45f, 0.091f}));
  b.addMaterial(mat("white", {0.725f, 0.71f, 0.68f}));
  MaterialSpec mirror;
  mirror.name = "mirror";
  mirror.kr = {1.0f, 1.0f, 1.0f};
  b.addMaterial(mirror);
  MaterialSpec glossy = mat("glossy", {0.45f, 0.44f, 0.42f});
  glossy.ks = {0.35f, 0.35f, 0.35f};
  glossy.ns = 60.0f;
  glossy.phong = PhongNormalization::Energy;
  b.addMaterial(glossy);
  b.addMaterial(mat("light", {0.0f, 0.0f, 0.0f}));
  auto shape = [](const std::string& material, Matrix4 m) {
    ShapeSpec s;
    s.material = material;
    s.toWorld = m;
    return s;
  };
  b.addRectangle("Floor", shape("white", {-4.37114e-008, 1, 4.37114e-008, 0, 0, -8.74228e-008, 2, 0, 1,
                                          4.37114e-008, 1.91069e-015, 0, 0, 0, 0, 1}));
  b.addRectangle("Ceiling", shape("white", {-1, 7.64274e-015, -1.74846e-007, 0, 8.74228e-008, 8.74228e-008,
                                            -2, 2, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1}));
  b.addRectangle("BackWall", shape("white", {1.91069e-015, 1, 1.31134e-007, 0, 1, 3.82137e-015, -8.74228e-008,
                                             1, -4.37114e-008, 1.31134e-007, -2, -1, 0, 0, 0, 1}));
  b.addRectangle("RightWall",
                 shape("right", {4.37114e-008, -1.74846e-007, 2, 1, 1, 3.82137e-015, -8.74228e-008, 1,
                                 3.82137e-015, 1, 2.18557e-007, 0, 0, 0, 0, 1}));
  b.addRectangle("LeftWall", shape("left", {-4.37114e-008, 8.74228e-008, -2, -1, 1, 3.82137e-015,
                                            -8.74228e-008, 1, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1}));
  b.addBox("ShortBox",
           shape("glossy", {0.0851643, 0.289542, 1.31134e-008, 0.328631, 3.72265e-009, 1.26563e-008, -0.3,
                            0.3, -0.284951, 0.0865363, 5.73206e-016, 0.374592, 0, 0, 0, 1}));
  b.addBox("TallBox",
           shape("mirror", {0.286776, 0.098229, -2.29282e-015, -0.335439, -4.36233e-009, 1.23382e-008, -0.6,
                            0.6, -0.0997984, 0.282266, 2.62268e-008, -0.291415, 0, 0, 0, 1}));
  ShapeSpec light = shape("light", {0.235, -1.66103e-008, -7.80685e-009, -0.005, -2.05444e-008, 3.90343e-009,
                                    -0.0893, 1.98, 2.05444e-008, 0.19, 8.30516e-009, -0.03, 0, 0, 0, 1});
  light.emission = lightRadiance;
  b.addRectangle("Light", light);
  CameraSpec cam;
  cam.matrix = Matrix4{-1, 0, 0, 0, 0, 1, 0, 1, 0, 0, -1, 6.8, 0, 0, 0, 1};
  cam.fovDeg = 19.5;
  cam.fovSpan = FovSpan::X;
  b.setCamera(cam);
  b.setFilm(256, 256, PixelFilter::Tent);
  b.setSpp(64);
  b.setMirrorDepth(8);
  return b;
}

/// scenes/cornell-box/scene.xml (Mitsuba 3, the default scene) built by hand: its
/// walls, blocks and lamp as cornellMirrorBuilder's, all diffuse, with Mitsuba's
/// settings (max_depth 65: 64 bounces; rr_depth 5; near clip 0.01).
SceneBuilder cornellXmlBuilder() {
  SceneBuilder b("cornell-box (built)");
  auto mat = [&](const std::string& name, Rgb3 kd) {
    MaterialSpec m;
    m.name = name;
    m.kd = kd;
    b.addMaterial(m);
  };
  const Rgb3 white{0.725f, 0.71f, 0.68f};
  mat("LeftWallBSDF", {0.63f, 0.065f, 0.05f});
  mat("RightWallBSDF", {0.14f, 0.45f, 0.091f});
  for (const char* n : {"FloorBSDF", "CeilingBSDF", "BackWallBSDF", "ShortBoxBSDF", "TallBoxBSDF"})
    mat(n, white);
  mat("LightBSDF", {0.0f, 0.0f, 0.0f});
  auto shape = [](const std::string& material, Matrix4 m) {
    ShapeSpec s;
    s.material = material;
    s.toWorld = m;
    return s;
  };
  b.addRectangle("Floor", shape("FloorBSDF", {-4.37114e-008, 1, 4.37114e-008, 0, 0, -8.74228e-008, 2, 0, 1,
                                              4.37114e-008, 1.91069e-015, 0, 0, 0, 0, 1}));
  b.addRectangle("Ceiling", shape("CeilingBSDF", {-1, 7.64274e-015, -1.74846e-007, 0, 8.74228e-008,
                                                  8.74228e-008, -2, 2, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1}));
  b.addRectangle("BackWall",
                 shape("BackWallBSDF", {1.91069e-015, 1, 1.31134e-007, 0, 1, 3.82137e-015, -8.74228e-008, 1,
                                        -4.37114e-008, 1.31134e-007, -2, -1, 0, 0, 0, 1}));
  b.addRectangle("RightWall",
                 shape("RightWallBSDF", {4.37114e-008, -1.74846e-007, 2, 1, 1, 3.82137e-015, -8.74228e-008, 1,
                                         3.82137e-015, 1, 2.18557e-007, 0, 0, 0, 0, 1}));
  b.addRectangle("LeftWall", shape("LeftWallBSDF", {-4.37114e-008, 8.74228e-008, -2, -1, 1, 3.82137e-015,
                                                    -8.74228e-008, 1, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1}));
  b.addBox("ShortBox",
           shape("ShortBoxBSDF", {0.0851643, 0.289542, 1.31134e-008, 0.328631, 3.72265e-009, 1.26563e-008,
                                  -0.3, 0.3, -0.284951, 0.0865363, 5.73206e-016, 0.374592, 0, 0, 0, 1}));
  b.addBox("TallBox",
           shape("TallBoxBSDF", {0.286776, 0.098229, -2.29282e-015, -0.335439, -4.36233e-009, 1.23382e-008,
                                 -0.6, 0.6, -0.0997984, 0.282266, 2.62268e-008, -0.291415, 0, 0, 0, 1}));
  ShapeSpec light =
      shape("LightBSDF", {0.235, -1.66103e-008, -7.80685e-009, -0.005, -2.05444e-008, 3.90343e-009, -0.0893,
                          1.98, 2.05444e-008, 0.19, 8.30516e-009, -0.03, 0, 0, 0, 1});
  light.emission = Rgb3{17.0f, 12.0f, 4.0f};
  b.addRectangle("Light", light);
  CameraSpec cam;
  cam.matrix = Matrix4{-1, 0, 0, 0, 0, 1, 0, 1, 0, 0, -1, 6.8, 0, 0, 0, 1};
  cam.fovDeg = 19.5;
  cam.nearClip = 0.01;
  b.setCamera(cam);
  b.setFilm(1024, 1024, PixelFilter::Tent);
  b.setSpp(64);
  b.setMirrorDepth(64);
  b.setPathDepth(64);
  b.setRouletteDepth(5);
  return b;
}

SessionOptions smallHybrid() {
  SessionOptions o;
  o.method = RenderMethod::Hybrid;
  o.width = 32;
  o.height = 32;
  o.spp = 2;
  o.radiosity.elements = 96;
  o.hybrid.vertexGather = 16;
  return o;
}

TEST(Session, BuiltFurnaceGivesOneHundred) {
  SessionOptions o;
  o.method = RenderMethod::Hybrid;
  o.radiosity.elements = 96;
  Session s = Session::build(furnaceBuilder(), o);
  const Frame f = s.render();
  // B = E / (1 - rho) = 1 / 0.01 = 100 (DESIGN.md section 6).
  for (const char* c : {"R", "G", "B"}) EXPECT_NEAR(meanOf(f.image, c), 100.0, 0.5) << c;
  EXPECT_FALSE(f.partial);
}

TEST(Session, BuiltFurnaceIsBitIdenticalToTheFile) {
  SessionOptions o;
  o.method = RenderMethod::Hybrid;
  o.radiosity.elements = 96;
  expectBitIdentical(Session::load(kFurnace, o).render().image,
                     Session::build(furnaceBuilder(), o).render().image);
}

TEST(Session, BuiltCornellBoxIsBitIdenticalToTheFile) {
  for (RenderMethod m : {RenderMethod::Hybrid, RenderMethod::Path}) {
    SessionOptions o = smallHybrid();
    o.method = m;
    SCOPED_TRACE(nameOf(m));
    const Frame fromFile = Session::load(kCornellMirror, o).render();
    const Frame built = Session::build(cornellMirrorBuilder(), o).render();
    EXPECT_GT(meanOf(fromFile.image, "R"), 0.01);  // not a black image compared with a black one
    expectBitIdentical(fromFile.image, built.image);
  }
}

TEST(Session, BuiltMitsubaCornellBoxIsBitIdenticalToTheFile) {
  for (RenderMethod m : {RenderMethod::Hybrid, RenderMethod::Path}) {
    SessionOptions o = smallHybrid();
    o.method = m;
    SCOPED_TRACE(nameOf(m));
    const Frame fromFile = Session::load(kSrc + "/scenes/cornell-box/scene.xml", o).render();
    const Frame built = Session::build(cornellXmlBuilder(), o).render();
    EXPECT_GT(meanOf(fromFile.image, "R"), 0.01);
    expectBitIdentical(fromFile.image, built.image);
  }
}

TEST(Session, RenderIsBitIdenticalToRenderScene) {
  const SessionOptions o = smallHybrid();
  const RenderResult r = renderScene(kCornellMirror, toRenderOptions(o));
  expectBitIdentical(Session::load(kCornellMirror, o).render().image, r.image);
}

TEST(Session, PlanSaysWhatTheAnalysisDecided) {
  const Session mirror = Session::load(kCornellMirror, smallHybrid());
  const Plan& p = mirror.plan();
  EXPECT_EQ(p.method, RenderMethod::Hybrid);
  EXPECT_TRUE(p.radiosityPass);
  EXPECT_TRUE(p.mirrorRays);
  EXPECT_TRUE(p.glossyRays);
  EXPECT_TRUE(p.solve);
  EXPECT_TRUE(p.vertexGather);
  ASSERT_NE(p.find("mirror rays"), nullptr);
  EXPECT_TRUE(p.find("mirror rays")->modelled);
  EXPECT_EQ(p.find("mirror rays")->reason.rfind("1 mirror shape(s)", 0), 0u) << p.find("mirror rays")->reason;
  EXPECT_FALSE(mirror.solved());

  // Nothing lit: no radiosity pass, so solve() has nothing to compute.
  SceneBuilder dark("dark");
  MaterialSpec grey;
  grey.name = "grey";
  grey.kd = {0.5f, 0.5f, 0.5f};
  dark.addMaterial(grey);
  ShapeSpec floor;
  floor.material = "grey";
  dark.addRectangle("floor", floor);
  dark.setCamera(CameraSpec::lookAt({0, 0, 3}, {0, 0, 0}));
  Session s = Session::build(dark, smallHybrid());
  EXPECT_FALSE(s.plan().radiosityPass);
  EXPECT_FALSE(s.plan().solve);
  ASSERT_NE(s.plan().find("radiosity pass"), nullptr);
  EXPECT_FALSE(s.plan().find("radiosity pass")->modelled);
  EXPECT_EQ(s.plan().find("radiosity pass")->reason,
            "nothing emits light (no emitter, lamp, ambient or environment)");
  s.solve();
  EXPECT_EQ(s.stats().stage("radiosity"), 0.0);
  EXPECT_EQ(meanOf(s.render().image, "G"), 0.0);
}

TEST(Session, WalkthroughSolvesOnce) {
  Session s = Session::load(kCornellMirror, smallHybrid());
  s.solve();
  const size_t stagesAfterSolve = s.stats().stageSeconds.size();
  const CameraSpec a = CameraSpec::lookAt({-0.6, 1.2, 5.0}, {0, 1, 0}, {0, 1, 0}, 30.0);
  const CameraSpec b = CameraSpec::lookAt({0.6, 0.8, 5.0}, {0, 1, 0}, {0, 1, 0}, 30.0);
  const Frame fa = s.render(a);
  const Frame fb = s.render(b);
  const Frame fa2 = s.render(a);
  EXPECT_EQ(s.stats().stageSeconds.size(), stagesAfterSolve);  // no solve stage added by a render
  for (const Frame* f : {&fa, &fb}) {
    EXPECT_EQ(f->stats.stage("radiosity"), 0.0);
    EXPECT_GT(f->stats.stage("render"), 0.0);
  }
  expectBitIdentical(fa.image, fa2.image);  // the solution is not changed by rendering
  // Another camera, another image.
  EXPECT_NE(fa.image.data(), fb.image.data());
  // The scene's camera at another size: the frame's size.
  FrameOptions big;
  big.width = 48;
  big.height = 24;
  const Frame f = s.render(big);
  EXPECT_EQ(f.image.width(), 48);
  EXPECT_EQ(f.image.height(), 24);
}

TEST(Session, FrameOptionsApplyToOneRenderOnly) {
  Session s = Session::load(kCornellMirror, smallHybrid());
  FrameOptions other;
  other.seed = 7;
  other.spp = 3;
  const Frame a = s.render();
  const Frame b = s.render(other);
  EXPECT_EQ(b.image.metadata().at("seed"), "7");
  EXPECT_EQ(b.image.metadata().at("spp"), "3");
  EXPECT_NE(a.image.data(), b.image.data());
  expectBitIdentical(s.render().image, a.image);  // the next render is the session's again
  FrameOptions budget;
  budget.timeBudget = 0.2;
  const Frame t = s.render(budget);
  EXPECT_GE(t.stats.spp, 1);
  EXPECT_EQ(t.image.metadata().at("spp"), std::to_string(t.stats.spp));
  FrameOptions bad;
  bad.width = 0;
  try {
    s.render(bad);
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "render: width, height and spp must be positive, got 0 x 32 at 2 spp");
  }
}

TEST(Session, SceneCameraRoundTripsThroughCameraSpec) {
  Session s = Session::load(kCornellMirror, smallHybrid());
  expectBitIdentical(s.render().image, s.render(s.camera()).image);
}

TEST(Session, CancelFromAnotherThreadLeavesAPartialImage) {
  SessionOptions o = smallHybrid();
  o.method = RenderMethod::Path;
  o.width = 512;
  o.height = 512;
  o.spp = 64;  // 256 tiles of 32 x 32 pixels, about a minute uncancelled on 2 cores
  o.threads = 2;
  Session s = Session::load(kCornellMirror, o);
  const CancelToken token = s.cancelToken();
  std::atomic<int> reports{0};
  s.setProgress([&](const Progress& p) {
    if (p.stage == "render") ++reports;
  });
  std::chrono::steady_clock::time_point cancelledAt;
  std::thread canceller([&] {
    while (reports.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    cancelledAt = std::chrono::steady_clock::now();
    token.cancel();
  });
  const Frame f = s.render();
  const auto returned = std::chrono::steady_clock::now();
  canceller.join();
  const double latency = std::chrono::duration<double>(returned - cancelledAt).count();
  // The render stops once the tiles in flight (one a thread, each 1/256 of the image)
  // are done: stated bound 5 s on this shared machine (measured 0.1-0.3 s).
  EXPECT_LT(latency, 5.0);
  RecordProperty("cancel_latency_seconds", std::to_string(latency));
  std::printf("cancel latency %.3f s\n", latency);
  EXPECT_TRUE(f.partial);
  EXPECT_EQ(f.image.metadata().at("radray:partial"), "true");
  EXPECT_EQ(f.image.width(), 512);
  size_t black = 0, lit = 0;
  for (int y = 0; y < f.image.height(); ++y)
    for (int x = 0; x < f.image.width(); ++x) (f.image.at(x, y, 1) == 0.0f ? black : lit)++;
  EXPECT_GT(black, 0u);
  for (float v : f.image.data()) ASSERT_TRUE(std::isfinite(v));
  // Reset, and the session renders again in full.
  token.reset();
  FrameOptions quick;
  quick.spp = 1;
  quick.width = 16;
  quick.height = 16;
  EXPECT_FALSE(s.render(quick).partial);
}

TEST(Session, ACancelledSolveThrowsAndASecondSolveEqualsAFreshOne) {
  const Image fresh = Session::load(kCornellMirror, smallHybrid()).render().image;
  // Cancelled before it starts, and cancelled in the hybrid's set-up (the vertex
  // gather, after the radiosity solve): solve() throws Cancelled, the session stays usable.
  for (const std::string stage : {std::string(), std::string("vertex gather")}) {
    SCOPED_TRACE(stage);
    Session s = Session::load(kCornellMirror, smallHybrid());
    const CancelToken token = s.cancelToken();
    if (stage.empty()) token.cancel();
    s.setProgress([&](const Progress& p) {
      if (p.stage == stage) token.cancel();
    });
    EXPECT_THROW(s.solve(), Cancelled);
    EXPECT_FALSE(s.solved());
    token.reset();
    s.setProgress({});
    s.solve();
    expectBitIdentical(s.render().image, fresh);
  }
}

TEST(Session, TwoSessionsInTwoThreadsShareNoProgressOrCancel) {
  SessionOptions o = smallHybrid();
  o.method = RenderMethod::Path;
  o.threads = 1;
  SessionOptions slow = o;
  slow.width = 128;
  slow.height = 128;
  slow.spp = 512;
  Session a = Session::load(kCornellMirror, slow);
  Session b = Session::load(kCornellMirror, o);
  std::atomic<int> aReports{0}, bReports{0};
  std::atomic<bool> bOtherStage{false};
  a.setProgress([&](const Progress& p) {
    ++aReports;
    if (p.stage == "render") a.cancelToken().cancel();  // a cancels itself, never b
  });
  b.setProgress([&](const Progress&) { ++bReports; });
  Frame fa, fb;
  std::thread ta([&] { fa = a.render(); });
  std::thread tb([&] { fb = b.render(); });
  ta.join();
  tb.join();
  EXPECT_TRUE(fa.partial);
  EXPECT_FALSE(fb.partial);
  EXPECT_FALSE(b.cancelToken().cancelled());
  EXPECT_GT(bReports.load(), 0);
  // b's image is the one it renders alone.
  expectBitIdentical(fb.image, Session::load(kCornellMirror, o).render().image);
}

TEST(Session, ProgressHasFractionAndEta) {
  Session s = Session::load(kCornellMirror, smallHybrid());
  std::vector<Progress> seen;
  s.setProgress([&](const Progress& p) { seen.push_back(p); });
  s.render();
  bool render1 = false, eta = false;
  for (const Progress& p : seen) {
    EXPECT_GE(p.fraction, 0.0);
    EXPECT_LE(p.fraction, 1.0);
    if (p.stage == "render" && p.fraction == 1.0) render1 = true;
    if (p.etaSeconds) {
      eta = true;
      EXPECT_GE(*p.etaSeconds, 0.0);
    }
  }
  EXPECT_TRUE(render1);
  EXPECT_TRUE(eta);
}

TEST(Session, TypedOptionsRoundTripAndNamesAreShared) {
  EXPECT_EQ(nameOf(RenderMethod::Hybrid), "hybrid");
  EXPECT_EQ(parseName<SolverKind>("solver", "dense"), SolverKind::Dense);
  try {
    parseName<MeshEdges>("mesh edges", "faces");
    FAIL() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "unknown mesh edges 'faces'; valid values: elements, polygons");
  }
  // Every method renderScene knows has a name in the table, in the same order.
  std::vector<std::string> names;
  for (const auto& [n, e] : enumNames<RenderMethod>()) names.push_back(n);
  EXPECT_EQ(names, availableMethods());
  SessionOptions o = smallHybrid();
  o.radiosity.solver = SolverKind::Progressive;
  o.display.shading = ShadingMode::Flat;
  o.pathUnlimited = true;
  const RenderOptions r = toRenderOptions(o);
  EXPECT_EQ(r.method, "hybrid");
  EXPECT_EQ(r.solver, "progressive");
  EXPECT_EQ(r.shading, "flat");
  EXPECT_EQ(r.pathDepth, std::optional<int>(-1));
  EXPECT_EQ(r.vertexGather, 16);
  // A value that is set must mean something (unset asks for the scene's).
  SessionOptions zero;
  zero.width = 0;
  try {
    Session::load(kFurnace, zero);
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "SessionOptions::width must be positive, got 0");
  }
  SessionOptions neg;
  neg.hybrid.vertexGather = -1;
  EXPECT_THROW(Session::build(furnaceBuilder(), neg), Error);
  const RenderOptions back = toRenderOptions(fromRenderOptions(r));
  EXPECT_EQ(back.method, r.method);
  EXPECT_EQ(back.solver, r.solver);
  EXPECT_EQ(back.elements, 96);
  EXPECT_EQ(back.pathDepth, r.pathDepth);
  EXPECT_EQ(back.adaptiveError, r.adaptiveError);
}

TEST(Session, LampEditEqualsAFreshRun) {
  // An area lamp's colour, after a solve, on the full path (no solver state kept): the
  // session re-prepares and solves again from the mesh up, which equals a fresh session
  // bit for bit. (With the state kept, the default, such an edit re-solves by linearity
  // over the kept links instead: LampEditReSolvesByLinearity and the tests after it.)
  SessionOptions full = smallHybrid();
  full.radiosity.keepSolverState = false;
  Session s = Session::load(kCornellMirror, full);
  const Frame before = s.render();
  EXPECT_TRUE(s.solved());
  const Rgb3 warm{8.5f, 6.0f, 2.0f};
  s.setEmission("Light", warm);
  EXPECT_FALSE(s.solved());
  const Frame after = s.render();
  EXPECT_GT(s.stats().stage("radiosity"), 0.0);  // the cost: a new solve (no file read)
  EXPECT_GT(s.stats().stage("radiosity.mesh"), 0.0);
  EXPECT_EQ(s.stats().stage("load"), 0.0);
  const Frame fresh = Session::build(cornellMirrorBuilder(warm), smallHybrid()).render();
  expectBitIdentical(after.image, fresh.image);
  EXPECT_NE(after.image.data(), before.image.data());

  // A point lamp's intensity: whitted's direct light is linear in it.
  auto floorUnder = [](Rgb3 intensity) {
    SceneBuilder b("edit");
    MaterialSpec grey;
    grey.name = "grey";
    grey.kd = {0.5f, 0.5f, 0.5f};
    b.addMaterial(grey);
    ShapeSpec floor;
    floor.material = "grey";
    b.addRectangle("floor", floor);
    LampSpec l;
    l.position = {0, 0, 2};
    l.intensity = intensity;
    b.addLamp(l);
    b.setCamera(CameraSpec::lookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 2.0));
    b.setFilm(4, 4, PixelFilter::Box);
    return b;
  };
  for (RenderMethod m : {RenderMethod::Whitted, RenderMethod::Hybrid}) {
    SCOPED_TRACE(nameOf(m));
    SessionOptions o = smallHybrid();
    o.method = m;
    o.width = o.height = 4;
    o.radiosity.keepSolverState = false;
    Session p = Session::build(floorUnder({8, 8, 8}), o);
    EXPECT_EQ(p.lampCount(), 1u);
    const double e8 = meanOf(p.render().image, "G");
    p.setLampPower(0, {16, 16, 16});
    const Frame f16 = p.render();
    expectBitIdentical(f16.image, Session::build(floorUnder({16, 16, 16}), o).render().image);
    // E = I / d^2: 2 and 4 W/m^2 at the centre, radiance kd E / pi.
    EXPECT_NEAR(e8, 2.0 * 0.5 / 3.14159265358979, 2e-3);
    EXPECT_NEAR(meanOf(f16.image, "G"), 2.0 * e8, 1e-5 * e8);
  }
  Session p = Session::build(floorUnder({8, 8, 8}));
  try {
    p.setLampPower(3, {1, 1, 1});
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "setLampPower: lamp 3 out of range (1 lamps)");
  }
  try {
    p.setEmission("lamp", {1, 1, 1});
    ADD_FAILURE() << "no throw";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "setEmission: the scene has no shape 'lamp'");
  }
  try {
    p.setLampPower(0, {-1, 1, 1});
    ADD_FAILURE() << "no throw";
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("edit: error: light 0: intensity", 0), 0u) << e.what();
  }
  EXPECT_NEAR(meanOf(p.render().image, "G"), 2.0 * 0.5 / 3.14159265358979,
              2e-3);  // the bad edit left no trace
}

/// cornellMirrorBuilder's box with a point lamp as well: two lamps, the area lamp
/// "Light" and lamp 0 (W/sr) under the ceiling.
SceneBuilder twoLampBox(Rgb3 lamp = {2.0f, 2.0f, 2.0f}, Rgb3 light = {17.0f, 12.0f, 4.0f}) {
  SceneBuilder b = cornellMirrorBuilder(light);
  LampSpec l;
  l.position = {0.5, 1.5, 0.3};
  l.intensity = lamp;
  b.addLamp(l);
  return b;
}

std::string decisionOf(const RunStats& stats, const std::string& what) {
  for (const auto& [w, text] : stats.decisions)
    if (w == what) return text;
  return "(none)";
}

const std::string kByLinearity =
    "modelled: by linearity over the kept links (the lamps' power changed, nothing else): the elements' "
    "sources evaluated again and the change of the radiosity gathered over the same links; no meshing, "
    "refinement or link visibility";

/// sum |a - k b| / sum k b over the pixels and channels R, G, B: the solver's own
/// measure of a change (area-weighted there, pixel-weighted here).
double scaledDifference(const Image& a, const Image& b, double k) {
  double diff = 0.0, sum = 0.0;
  for (const char* ch : {"R", "G", "B"}) {
    const int ca = a.channelIndex(ch), cb = b.channelIndex(ch);
    for (int y = 0; y < a.height(); ++y)
      for (int x = 0; x < a.width(); ++x) {
        diff += std::abs(double(a.at(x, y, ca)) - k * b.at(x, y, cb));
        sum += k * b.at(x, y, cb);
      }
  }
  return diff / sum;
}

/// relMSE of a against the reference r over R, G, B (docs: mean of (x - r)^2 / (r^2 + 0.01)).
double relMse(const Image& a, const Image& r) {
  double sum = 0.0;
  int n = 0;
  for (const char* ch : {"R", "G", "B"}) {
    const int ca = a.channelIndex(ch), cr = r.channelIndex(ch);
    for (int y = 0; y < a.height(); ++y)
      for (int x = 0; x < a.width(); ++x, ++n) {
        const double d = double(a.at(x, y, ca)) - r.at(x, y, cr), v = r.at(x, y, cr);
        sum += d * d / (v * v + 0.01);
      }
  }
  return sum / n;
}

TEST(Session, LampEditReSolvesByLinearity) {
  // Every lamp scaled by k: the radiosity (the radiosity display reads it straight) is
  // k times as much. No meshing, refinement or link rays: the cost is the sources
  // evaluated again and the correction's gathers, and the mirror passes (the box has a
  // mirror and a glossy block) run again unless they are off. Adaptive sampling is off:
  // its threshold has an absolute floor, so a brighter image samples its pixels
  // differently (with it, single pixels differed by 2.4e-3 of the brightest).
  // The difference is the solver's tolerance at work (the first solve's error and the
  // correction's; the mirror passes stop at 10 times it): sum |after - k before| /
  // sum k before measured 1.4e-4 with the mirror passes and 1.9e-5 without at the
  // default tolerance 1e-4, and 1.6e-6 and 1.1e-7 at 1e-6, which this test uses.
  for (int passes : {-1, 0}) {
    SCOPED_TRACE(passes);
    SessionOptions o = smallHybrid();
    o.method = RenderMethod::Radiosity;
    o.adaptiveError = 0.0f;
    o.radiosity.tolerance = 1e-6;
    if (passes >= 0) o.radiosity.mirrorPasses = passes;
    Session s = Session::build(twoLampBox(), o);
    const Frame before = s.render();
    const uint64_t links = s.stats().counter("radiosity.links");
    EXPECT_EQ(decisionOf(s.stats(), "solver state").rfind("modelled: kept for lamp edits: ", 0), 0u)
        << decisionOf(s.stats(), "solver state");
    constexpr float k = 3.0f;
    s.setEmission("Light", {17.0f * k, 12.0f * k, 4.0f * k});
    s.setLampPower(0, {2.0f * k, 2.0f * k, 2.0f * k});
    EXPECT_FALSE(s.solved());
    EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"), kByLinearity);
    const Frame after = s.render();
    EXPECT_EQ(s.stats().counter("radiosity.resolves"), 1u);
    EXPECT_EQ(s.stats().stage("radiosity.mesh"), 0.0);
    EXPECT_EQ(s.stats().stage("radiosity.refine"), 0.0);
    EXPECT_EQ(s.stats().stage("radiosity.form_factors"), 0.0);
    EXPECT_EQ(s.stats().counter("rays.radiosity_form_factors"), 0u);
    EXPECT_GT(s.stats().counter("radiosity.iterations"), 0u);
    EXPECT_EQ(s.stats().counter("radiosity.links"), links);
    EXPECT_EQ(s.stats().counter("radiosity.mirror_passes") > 0, passes != 0);
    const double d = scaledDifference(after.image, before.image, k);
    std::printf("k-scaling, mirror passes %s: sum |after - k before| / sum k before = %.3g\n",
                passes ? "on" : "off", d);
    EXPECT_LT(d, passes ? 1e-5 : 1e-6);
    EXPECT_GT(scaledDifference(after.image, before.image, 1.0), 1.0);  // the edit changed the image
  }
}

TEST(Session, LampColourEditAgreesWithAFreshRun) {
  // One lamp's colour on a box with two: re-solved by linearity over the links the
  // first solve refined for the old colour, against a fresh session that meshes and
  // refines for the new one. Not the same links, so not the same bits: measured relMSE
  // against the fresh image 1.2e-6 (radiosity display) and 9.1e-6 (hybrid), mean red
  // 4.9e-4 and 7.3e-4 off, where the edit itself moved the image by a relMSE of 0.93;
  // the bounds are about 10 times those.
  const Rgb3 orange{4.0f, 1.0f, 0.25f};
  for (RenderMethod m : {RenderMethod::Radiosity, RenderMethod::Hybrid}) {
    SCOPED_TRACE(nameOf(m));
    SessionOptions o = smallHybrid();
    o.method = m;
    Session s = Session::build(twoLampBox(), o);
    const Frame before = s.render();
    s.setLampPower(0, orange);
    EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"), kByLinearity);
    const Frame after = s.render();
    EXPECT_EQ(s.stats().counter("radiosity.resolves"), 1u);
    const Frame fresh = Session::build(twoLampBox(orange), o).render();
    const double edit = relMse(before.image, fresh.image), err = relMse(after.image, fresh.image);
    const double meanErr = std::abs(meanOf(after.image, "R") / meanOf(fresh.image, "R") - 1.0);
    std::printf("%s: relMSE re-solve vs fresh %.3g (the edit itself %.3g), mean R %.3g\n", nameOf(m).c_str(),
                err, edit, meanErr);
    EXPECT_LT(err, m == RenderMethod::Radiosity ? 1.5e-5 : 1e-4);
    EXPECT_LT(meanErr, 5e-3);
    EXPECT_GT(edit, 20.0 * err);
  }
}

TEST(Session, LampEditUndoneGivesTheFirstImage) {
  // The kept state's base is the first solve: an edit undone evaluates the same sources
  // to the bit, the correction is exactly 0, and the image is the first one bit for bit
  // (the lamp visibility, soft lamps and vertex gather run again, as after any edit).
  Session s = Session::build(twoLampBox(), smallHybrid());
  const Frame first = s.render();
  s.setLampPower(0, {0.5f, 3.0f, 1.0f});
  s.setEmission("Light", {10.0f, 12.0f, 14.0f});
  const Frame edited = s.render();
  EXPECT_NE(edited.image.data(), first.image.data());
  s.setLampPower(0, {2.0f, 2.0f, 2.0f});
  s.setEmission("Light", {17.0f, 12.0f, 4.0f});
  EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"), kByLinearity);
  const Frame undone = s.render();
  EXPECT_EQ(s.stats().counter("radiosity.resolves"), 1u);
  EXPECT_EQ(s.stats().counter("radiosity.mirror_passes"), 0u);  // nothing changed: the first's stand
  expectBitIdentical(undone.image, first.image);
}

TEST(Session, LampSetChangeSolvesAfresh) {
  // Edits that change the lamp set (a lamp turned off, a shape that starts to emit), or
  // a session that keeps no state, take the full path: meshing included, and the result
  // a fresh session's bit for bit.
  Session s = Session::build(twoLampBox(), smallHybrid());
  s.setLampPower(0, {1.0f, 1.0f, 1.0f});
  EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"), "skipped: a full solve: nothing solved yet");
  s.solve();
  s.setLampPower(0, {0.0f, 0.0f, 0.0f});
  EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"),
            "skipped: a full solve: lamp 0 turns off (the lamp set changes)");
  const Frame off = s.render();
  EXPECT_GT(s.stats().stage("radiosity.mesh"), 0.0);
  EXPECT_EQ(s.stats().counter("radiosity.resolves"), 0u);
  expectBitIdentical(off.image, Session::build(twoLampBox({0.0f, 0.0f, 0.0f}), smallHybrid()).render().image);
  s.setLampPower(0, {1.0f, 1.0f, 1.0f});
  EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"),
            "skipped: a full solve: lamp 0 turns on (the lamp set changes)");
  s.solve();
  s.setEmission("Floor", {1.0f, 1.0f, 1.0f});
  EXPECT_EQ(decisionOf(s.stats(), "radiosity re-solve"),
            "skipped: a full solve: shape 'Floor' starts to emit (the lamp set changes)");
  s.solve();
  EXPECT_GT(s.stats().stage("radiosity.mesh"), 0.0);

  SessionOptions none = smallHybrid();
  none.radiosity.keepSolverState = false;
  Session n = Session::build(twoLampBox(), none);
  n.solve();
  EXPECT_EQ(decisionOf(n.stats(), "solver state"),
            "skipped: SessionOptions::radiosity.keepSolverState is false: a lamp edit solves afresh");
  n.setLampPower(0, {3.0f, 3.0f, 3.0f});
  EXPECT_EQ(decisionOf(n.stats(), "radiosity re-solve"),
            "skipped: a full solve: SessionOptions::radiosity.keepSolverState is false");
  SessionOptions dense = smallHybrid();
  dense.radiosity.solver = SolverKind::Progressive;
  Session d = Session::build(twoLampBox(), dense);
  d.solve();
  d.setLampPower(0, {3.0f, 3.0f, 3.0f});
  EXPECT_EQ(decisionOf(d.stats(), "radiosity re-solve"),
            "skipped: a full solve: the progressive solver keeps no state");
}

/// The message of the SceneError `f` throws.
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const SceneError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SceneBuilder, ErrorsNameTheObject) {
  const std::vector<float> tri = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  SceneBuilder b("my scene");
  ShapeSpec s;
  s.material = "steel";
  EXPECT_EQ(errorOf([&] {
              b.addMesh("tri", tri, {0, 1, 2}, s);
            }),
            "my scene: error: shape 'tri': unknown material 'steel'; defined: none");
  s.material.clear();
  EXPECT_EQ(errorOf([&] {
              b.addMesh("tri", {0, 0, 0, 1}, {0, 1, 2}, s);
            }),
            "my scene: error: shape 'tri': 4 position values, not a multiple of 3");
  EXPECT_EQ(errorOf([&] {
              b.addMesh("tri", tri, {0, 1, 2}, s, {0, 0, 1});
            }),
            "my scene: error: shape 'tri': 1 normals for 3 vertices");
  // What only the whole scene can check: validateScene, as every loader.
  b.addMesh("tri", tri, {0, 1, 5}, s);
  EXPECT_EQ(errorOf([&] { b.validate(); }), "my scene: error: shape 'tri': triangle 0 uses vertex 5 of 3");
  EXPECT_EQ(errorOf([&] { Session::build(b); }),
            "my scene: error: shape 'tri': triangle 0 uses vertex 5 of 3");

  SceneBuilder c("c");
  MaterialSpec m;
  m.name = "hot";
  m.kd = {1.5f, 0.5f, 0.5f};
  c.addMaterial(m);
  EXPECT_EQ(errorOf([&] { c.addMaterial(m); }), "c: error: material 'hot': defined twice");
  const std::string albedo = errorOf([&] { c.validate(); });
  EXPECT_EQ(albedo.rfind("c: error: material 'hot': kd", 0), 0u) << albedo;
  MaterialSpec gold;
  gold.name = "gold";
  gold.metal = "Xx";
  gold.fresnel = Fresnel::Conductor;
  EXPECT_EQ(errorOf([&] {
              c.addMaterial(gold);
            }).rfind("c: error: material 'gold': unknown metal 'Xx'; valid values: ", 0),
            0u);
  LampSpec spot;
  spot.kind = LampKind::Spot;
  spot.direction = {0, 0, 0};
  EXPECT_EQ(errorOf([&] { c.addLamp(spot); }), "c: error: light 0: direction must not be zero");
  EXPECT_EQ(errorOf([&] {
              c.setCamera(CameraSpec::lookAt({1, 2, 3}, {1, 2, 3}));
            }),
            "c: error: camera: eye and target are the same point");
  ShapeSpec bad;
  bad.toWorld = kIdentity4;
  bad.toWorld[15] = 2.0;
  EXPECT_EQ(errorOf([&] { c.addBox("b", bad); }),
            "c: error: shape 'b': toWorld must be affine (last row 0 0 0 1)");
}

TEST(SceneBuilder, EveryLampKindLights) {
  // A floor of albedo 0.5 under each lamp kind, seen from above by whitted: the floor's
  // centre has the lamp's irradiance E times 0.5 / pi.
  for (LampKind kind : {LampKind::Point, LampKind::Directional, LampKind::Spot}) {
    SceneBuilder b("lamps");
    MaterialSpec grey;
    grey.name = "grey";
    grey.kd = {0.5f, 0.5f, 0.5f};
    b.addMaterial(grey);
    ShapeSpec floor;
    floor.material = "grey";
    b.addRectangle("floor", floor);  // z = 0, normal +z
    LampSpec l;
    l.kind = kind;
    l.position = {0, 0, 2};
    l.direction = {0, 0, -1};
    l.intensity = {8, 8, 8};  // E = I / d^2 = 2 W/m^2 at the centre
    l.irradiance = {2, 2, 2};
    l.cutoffDeg = 80;
    b.addLamp(l);
    CameraSpec cam = CameraSpec::lookAt({0, 0, 1}, {0, 0, 0}, {0, 1, 0}, 2.0);
    b.setCamera(cam);
    b.setFilm(4, 4, PixelFilter::Box);
    SessionOptions o;
    o.method = RenderMethod::Whitted;
    o.spp = 1;
    o.adaptiveError = 0.0f;
    Session s = Session::build(b, o);
    SCOPED_TRACE(static_cast<int>(kind));
    EXPECT_NEAR(meanOf(s.render().image, "G"), 2.0 * 0.5 / 3.14159265358979, 2e-3);
  }
}

}  // namespace
}  // namespace radray
