// The classic ray tracer against closed forms: Lambert under a point lamp, Blinn-Phong
// at chosen angles, a perfect mirror, emission, ambient.
#include <gtest/gtest.h>

#include <cmath>

#include "raytrace/integrator.h"
#include "raytrace/whitted.h"
#include "scene_builder.h"

namespace radray {
namespace {

using test::addMaterial;
using test::addShape;

Image renderWhitted(const SceneDesc& d, int spp = 1, uint64_t seed = 0, int threads = 0) {
  auto scene = prepareScene(d);
  WhittedIntegrator w(*scene);
  RenderJob job;
  job.width = scene->film.width;
  job.height = scene->film.height;
  job.spp = spp;
  job.seed = seed;
  job.threads = threads;
  job.filter = scene->film.filter;
  job.filterRadius = static_cast<float>(scene->film.filterRadius);
  RunStats stats;
  return renderImage(*scene, w, job, nullptr, stats);
}

TEST(Whitted, PointLampOverLambertianPlaneMatchesClosedForm) {
  SceneDesc d;
  const Rgb kd(0.5f, 0.25f, 0.8f);
  const int mat = addMaterial(d, "plane", kd);
  addShape(d, "plane", makeRectangle(), test::scaleMatrix(10, 10, 1), mat);
  LightDesc lamp;
  lamp.type = LightType::Point;
  lamp.position = DVec3(0.7, -0.4, 1.5);
  lamp.intensity = Rgb(10.0f, 20.0f, 5.0f);  // W/sr
  d.lights.push_back(lamp);
  test::lookDown(d, 5.0, 6.0, 32, 24);
  const Image img = renderWhitted(d);
  double worst = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Vec3 p = test::pixelOnGround(d, x, y);
      const Vec3 l = Vec3(lamp.position) - p;
      const float dist = glm::length(l), cosT = l.z / dist;
      for (int c = 0; c < 3; ++c) {
        // k_d I cos(theta) / (pi d^2)
        const double expected = kd[c] * lamp.intensity[c] * cosT / (kPi * dist * dist);
        worst = std::max(worst, std::abs(img.at(x, y, c) - expected) / expected);
      }
    }
  EXPECT_LT(worst, 2e-5) << "largest relative error over all pixels";
}

TEST(Whitted, BlinnPhongRawMatchesFormulaAtChosenAngles) {
  Material m;
  m.ks = Rgb(0.6f);
  m.ns = 20.0f;
  const Vec3 n(0, 0, 1);
  // wi at 30 degrees, wo at 50 degrees, in planes 180 degrees apart: H is 10 degrees off n.
  const float ti = glm::radians(30.0f), to = glm::radians(50.0f);
  const Vec3 wi(std::sin(ti), 0, std::cos(ti)), wo(-std::sin(to), 0, std::cos(to));
  const double nh = std::cos(glm::radians(10.0));
  EXPECT_NEAR(m.specularCos(n, wo, wi).x, 0.6 * std::pow(nh, 20.0) / M_PI, 1e-6);
  m.phongNorm = PhongNorm::Energy;
  EXPECT_NEAR(m.specularCos(n, wo, wi).x, 0.6 * 28.0 / (8 * M_PI) * std::pow(nh, 20.0) * std::cos(ti), 1e-6);
  // Below the surface on either side: nothing.
  EXPECT_EQ(m.specularCos(n, wo, Vec3(wi.x, 0, -wi.z)).x, 0.0f);
  EXPECT_EQ(m.specularCos(n, Vec3(wo.x, 0, -wo.z), wi).x, 0.0f);
}

TEST(Whitted, BlinnPhongHighlightInImageMatchesFormula) {
  // Orthographic view: wo = +z at every pixel; the highlight peaks where H = n.
  SceneDesc d;
  const int mat = addMaterial(d, "gloss", Rgb(0.0f), Rgb(0.9f), 50.0f);
  addShape(d, "plane", makeRectangle(), test::scaleMatrix(10, 10, 1), mat);
  LightDesc lamp;
  lamp.position = DVec3(0.5, 0.0, 2.0);
  lamp.intensity = Rgb(4.0f);
  d.lights.push_back(lamp);
  test::lookDown(d, 5.0, 4.0, 40, 40);
  const Image img = renderWhitted(d);
  const int spec = img.channelIndex("specular.R");
  ASSERT_GE(spec, 0);
  double worst = 0.0, peak = 0.0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const Vec3 p = test::pixelOnGround(d, x, y);
      const Vec3 l = Vec3(lamp.position) - p;
      const float dist = glm::length(l);
      const Vec3 h = glm::normalize(l / dist + Vec3(0, 0, 1));
      const double expected = 0.9 * std::pow(h.z, 50.0) / M_PI * 4.0 / (dist * dist);
      worst = std::max(worst, std::abs(img.at(x, y, 0) - expected));
      peak = std::max(peak, expected);
      EXPECT_FLOAT_EQ(img.at(x, y, spec), img.at(x, y, 0));  // all light is the highlight
    }
  EXPECT_GT(peak, 0.2);
  EXPECT_LT(worst, 1e-5 * peak + 1e-7);
}

TEST(Whitted, MirrorShowsTheReflectedEmitter) {
  // Looking straight down at a mirror: the reflection goes straight up, to an emitter
  // behind the camera that covers only x < 0.
  SceneDesc d;
  const int mirror = addMaterial(d, "mirror", Rgb(0.0f), Rgb(0.0f), 0.0f, Rgb(0.8f, 0.7f, 0.6f));
  addShape(d, "mirror", makeRectangle(), test::scaleMatrix(10, 10, 1), mirror);
  const int black = addMaterial(d, "black", Rgb(0.0f));
  // Rectangle flipped to face -z, spanning x in [-10, 0], at z = 10.
  auto& lamp = addShape(d, "lamp", makeRectangle(),
                        test::translateMatrix(-5, 0, 10) * test::scaleMatrix(5, 10, 1) *
                            glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)),
                        black);
  lamp.emission = Rgb(2.0f, 3.0f, 4.0f);
  test::lookDown(d, 5.0, 4.0, 20, 10);
  const Image img = renderWhitted(d);
  const int refl = img.channelIndex("reflection.G");
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const bool left = test::pixelOnGround(d, x, y).x < 0.0f;
      EXPECT_FLOAT_EQ(img.at(x, y, 0), left ? 0.8f * 2.0f : 0.0f) << x << "," << y;
      EXPECT_FLOAT_EQ(img.at(x, y, 1), left ? 0.7f * 3.0f : 0.0f);
      EXPECT_FLOAT_EQ(img.at(x, y, refl), img.at(x, y, 1));
    }
}

TEST(Whitted, EmissionIsOneSidedAndAmbientIsKdTimesAmbient) {
  SceneDesc d;
  const int mat = addMaterial(d, "m", Rgb(0.2f, 0.4f, 0.6f));
  auto& up = addShape(d, "up", makeRectangle(), test::translateMatrix(-1, 0, 0), mat);
  up.emission = Rgb(1.0f);
  // Right half: the same emitter turned away from the camera.
  auto& down = addShape(d, "down", makeRectangle(),
                        test::translateMatrix(1, 0, 0) * glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)), mat);
  down.emission = Rgb(1.0f);
  d.render.ambient = Rgb(0.5f);
  test::lookDown(d, 5.0, 2.0, 40, 20);
  const Image img = renderWhitted(d);
  // Left: emission + ambient; right: ambient only (the back of a two-sided diffuse).
  EXPECT_FLOAT_EQ(img.at(5, 10, 0), 1.0f + 0.1f);
  EXPECT_FLOAT_EQ(img.at(35, 10, 2), 0.3f);
  const int amb = img.channelIndex("ambient.B");
  EXPECT_FLOAT_EQ(img.at(35, 10, amb), 0.3f);
}

TEST(Whitted, AreaLampIrradianceMatchesCornerFormula) {
  // A point below the corner of a parallel square lamp: E = L * pi * F with
  // F = 1/(2 pi) [A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2))].
  SceneDesc d;
  const int mat = addMaterial(d, "floor", Rgb(1.0f));
  addShape(d, "floor", makeRectangle(), test::scaleMatrix(20, 20, 1), mat);
  const int black = addMaterial(d, "black", Rgb(0.0f));
  // Lamp: 1 x 2 at height 1, facing down, with one corner above the origin.
  auto& lamp = addShape(d, "lamp", makeRectangle(),
                        test::translateMatrix(0.5, 1.0, 1.0) * test::scaleMatrix(0.5, 1.0, 1) *
                            glm::rotate(DMat4(1.0), M_PI, DVec3(1, 0, 0)),
                        black);
  lamp.emission = Rgb(3.0f);
  test::lookDown(d, 0.5, 2.0, 1, 1);  // below the lamp
  const Image img = renderWhitted(d, 4096, 7);
  const double A = 1.0, B = 2.0;
  const double F = (A / std::sqrt(1 + A * A) * std::atan(B / std::sqrt(1 + A * A)) +
                    B / std::sqrt(1 + B * B) * std::atan(A / std::sqrt(1 + B * B))) /
                   (2 * M_PI);
  const double expected = (1.0 / M_PI) * 3.0 * M_PI * F;  // (k_d / pi) E
  // Area sampling noise at 4096 stratified samples, measured: < 0.2%.
  EXPECT_NEAR(img.at(0, 0, 0), expected, 0.005 * expected);
}

}  // namespace
}  // namespace radray
