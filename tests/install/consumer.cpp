// An outside program embedding the installed radray: renders the albedo-0.99 furnace
// (scenes/hard/furnace_099.json: radiance 1/(1 - 0.99) = 100 everywhere) three ways
//   1. renderScene (radray.h), the one-call facade;
//   2. the stage API (session.h): load, plan, solve once, render two views;
//   3. the same furnace built in memory (scene_builder.h), which must equal 2 bit for bit;
// and prints the means. Exit 0 only when every mean is within 0.5% of 100 and every
// pixel is finite.
#include <radray/radray.h>
#include <radray/scene_builder.h>
#include <radray/session.h>

#include <cmath>
#include <cstdio>
#include <cstring>

namespace {

/// The mean of G, or -1 when a pixel is not finite.
double meanG(const radray::Image& img) {
  const int g = img.channelIndex("G");
  double sum = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const float v = img.at(x, y, g);
      if (!std::isfinite(v)) return -1.0;
      sum += v;
    }
  return sum / (double(img.width()) * img.height());
}

bool near100(const char* what, double mean) {
  std::printf("consumer: %s mean %.4f\n", what, mean);
  return std::abs(mean - 100.0) <= 0.5;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer SCENE\n");
    return 2;
  }
  try {
    radray::RenderOptions o;
    o.method = "hybrid";
    o.elements = 96;
    const radray::RenderResult r = radray::renderScene(argv[1], o);
    bool ok = near100(argv[1], meanG(r.image));

    radray::SessionOptions so;
    so.method = radray::RenderMethod::Hybrid;
    so.radiosity.elements = 96;
    radray::Session loaded = radray::Session::load(argv[1], so);
    ok = ok && loaded.plan().radiosityPass && loaded.plan().solve;
    loaded.solve();
    const radray::Frame scene = loaded.render();
    const radray::Frame other =
        loaded.render(radray::CameraSpec::lookAt({0.0, 0.0, 0.0}, {1.0, 0.2, 0.1}, {0, 1, 0}, 60.0));
    ok = near100("session, scene camera", meanG(scene.image)) && ok;
    ok = near100("session, another camera", meanG(other.image)) && ok;

    radray::SceneBuilder b("furnace (built)");
    radray::MaterialSpec wall;
    wall.name = "wall";
    wall.kd = {0.99f, 0.99f, 0.99f};
    b.addMaterial(wall);
    radray::ShapeSpec box;
    box.material = "wall";
    box.emission = radray::Rgb3{1.0f, 1.0f, 1.0f};
    box.flipNormals = true;
    b.addBox("furnace", box);
    b.setCamera(radray::CameraSpec::lookAt({0.1, -0.2, 0.05}, {0.4, 0.3, 1.0}, {0, 1, 0}, 90.0));
    b.setFilm(8, 8);
    b.setSpp(4);
    b.setMirrorDepth(65536);
    const radray::Frame built = radray::Session::build(b, so).render();
    ok = near100("built", meanG(built.image)) && ok;
    const auto& x = built.image.data();
    const auto& y = scene.image.data();
    const bool same = x.size() == y.size() && std::memcmp(x.data(), y.data(), x.size() * sizeof(float)) == 0;
    std::printf("consumer: built %s the file\n", same ? "is bit-identical to" : "DIFFERS from");
    return ok && same ? 0 : 1;
  } catch (const radray::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
