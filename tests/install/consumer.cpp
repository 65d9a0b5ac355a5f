// Renders the albedo-0.99 furnace (scenes/hard/furnace_099.json: radiance 1/(1 - 0.99) =
// 100 everywhere) through the installed library with the hybrid and prints the mean.
// Exit 0 only when the mean is within 0.5% of 100 and every pixel is finite.
#include <radray/radray.h>

#include <cmath>
#include <cstdio>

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
    const int g = r.image.channelIndex("G");
    double sum = 0.0;
    for (int y = 0; y < r.image.height(); ++y)
      for (int x = 0; x < r.image.width(); ++x) {
        const float v = r.image.at(x, y, g);
        if (!std::isfinite(v)) {
          std::fprintf(stderr, "non-finite pixel %d,%d\n", x, y);
          return 1;
        }
        sum += v;
      }
    const double mean = sum / (double(r.image.width()) * r.image.height());
    std::printf("consumer: %s mean %.4f\n", argv[1], mean);
    return std::abs(mean - 100.0) <= 0.5 ? 0 : 1;
  } catch (const radray::Error& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
