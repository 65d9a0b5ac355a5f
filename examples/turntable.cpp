// A turntable of a scene built in memory: a grey room, a red box and a mirror sphere,
// lit by a ceiling lamp; solved once, then rendered from 8 cameras on a circle around
// the box (the radiosity solution is view-independent, so no view re-solves).
//   turntable [OUTPUT_DIR [SIZE [SPP]]]   writes OUTPUT_DIR/view_0.png ... view_7.png
#include <radray/scene_builder.h>
#include <radray/session.h>

#include <cmath>
#include <cstdio>
#include <string>

namespace {

radray::Matrix4 placed(double sx, double sy, double sz, double tx, double ty, double tz) {
  return {sx, 0, 0, tx, 0, sy, 0, ty, 0, 0, sz, tz, 0, 0, 0, 1};
}

radray::SceneBuilder makeRoom() {
  radray::SceneBuilder b("turntable room");
  radray::MaterialSpec grey, red, mirror;
  grey.name = "grey", grey.kd = {0.7f, 0.7f, 0.7f};
  red.name = "red", red.kd = {0.7f, 0.15f, 0.1f};
  mirror.name = "mirror", mirror.kr = {0.9f, 0.9f, 0.9f};
  b.addMaterial(grey).addMaterial(red).addMaterial(mirror);

  // The room, 6 x 3 x 6, from arrays: a box seen from inside (normals inward).
  radray::ShapeSpec room;
  room.material = "grey";
  room.flipNormals = true;
  room.toWorld = placed(3, 1.5, 3, 0, 1.5, 0);
  b.addBox("room", room);

  // A red block on the floor, as a caller's own triangle arrays (12 triangles).
  const std::vector<float> p = {-0.5f, 0, -0.5f, 0.5f, 0, -0.5f, 0.5f, 0, 0.5f, -0.5f, 0, 0.5f,
                                -0.5f, 1, -0.5f, 0.5f, 1, -0.5f, 0.5f, 1, 0.5f, -0.5f, 1, 0.5f};
  const std::vector<uint32_t> tri = {0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6, 0, 4, 5, 0, 5, 1,
                                     1, 5, 6, 1, 6, 2, 2, 6, 7, 2, 7, 3, 3, 7, 4, 3, 4, 0};
  radray::ShapeSpec block;
  block.material = "red";
  b.addMesh("block", p, tri, block);

  radray::ShapeSpec ball;
  ball.material = "mirror";
  ball.toWorld = placed(0.4, 0.4, 0.4, 1.2, 0.4, 0.6);
  b.addSphere("ball", ball);

  // The ceiling lamp: a rectangle facing down (its +z turned to -y), 20 W/(m^2 sr).
  radray::ShapeSpec lamp;
  lamp.toWorld = {0.5, 0, 0, 0, 0, 0, -1, 2.99, 0, 0.5, 0, 0, 0, 0, 0, 1};
  lamp.emission = radray::Rgb3{20.0f, 20.0f, 20.0f};
  b.addRectangle("lamp", lamp);
  b.setCamera(radray::CameraSpec::lookAt({0, 1.5, 2.8}, {0, 0.5, 0}));
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string out = argc > 1 ? argv[1] : ".";
  const int size = argc > 2 ? std::stoi(argv[2]) : 256;
  const int spp = argc > 3 ? std::stoi(argv[3]) : 16;
  try {
    radray::SessionOptions o;
    o.method = radray::RenderMethod::Hybrid;
    o.width = o.height = size;
    o.spp = spp;
    radray::Session session = radray::Session::build(makeRoom(), o);
    for (const radray::Decision& d : session.plan().decisions)
      std::printf("plan: %s: %s (%s)\n", d.what.c_str(), d.modelled ? "modelled" : "skipped",
                  d.reason.c_str());
    session.setProgress([](const radray::Progress& p) {
      if (p.fraction == 1.0) std::printf("  %s done in %.2f s\n", p.stage.c_str(), p.elapsedSeconds);
    });
    session.solve();
    std::printf("solved: %.2f s\n", session.stats().stage("radiosity"));
    constexpr int kViews = 8;
    for (int i = 0; i < kViews; ++i) {
      const double a = 2.0 * 3.14159265358979 * i / kViews;
      const radray::CameraSpec cam = radray::CameraSpec::lookAt({2.6 * std::sin(a), 1.6, 2.6 * std::cos(a)},
                                                                {0, 0.5, 0}, {0, 1, 0}, 60.0);
      const radray::Frame f = session.render(cam);
      if (f.stats.stage("radiosity") != 0.0) {
        std::fprintf(stderr, "view %d re-solved\n", i);
        return 1;
      }
      const std::string path = out + "/view_" + std::to_string(i) + ".png";
      radray::writeImage(f.image, path);
      std::printf("view %d: %s (%.2f s)\n", i, path.c_str(), f.stats.stage("render"));
    }
    return 0;
  } catch (const radray::Error& e) {
    std::fprintf(stderr, "turntable: %s\n", e.what());
    return 1;
  }
}
