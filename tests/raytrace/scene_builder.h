// Small scenes made in code for the raytrace tests.
#pragma once

#include <memory>

#include "core/scene_desc.h"
#include "raytrace/integrator.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray::test {

inline int addMaterial(SceneDesc& d, const std::string& name, Rgb kd, Rgb ks = Rgb(0.0f), float ns = 0.0f,
                       Rgb kr = Rgb(0.0f)) {
  MaterialDesc m;
  m.name = name;
  m.kd = kd;
  m.ks = ks;
  m.ns = ns;
  m.kr = kr;
  d.materials.push_back(m);
  return static_cast<int>(d.materials.size()) - 1;
}

inline ShapeDesc& addShape(SceneDesc& d, const std::string& id, TriMesh mesh, const DMat4& toWorld,
                           int material) {
  ShapeDesc s;
  s.id = id;
  s.type = ShapeType::Mesh;
  s.toWorld = toWorld;
  s.material = material;
  s.mesh = std::make_shared<TriMesh>(std::move(mesh));
  d.shapes.push_back(s);
  return d.shapes.back();
}

/// Orthographic camera at height `h` above z = 0 looking down -z; image right is +x,
/// image up is +y; the view spans `size` world units vertically.
inline void lookDown(SceneDesc& d, double h, double size, int w, int hgt) {
  d.camera.type = CameraType::Orthographic;
  d.camera.toWorld = lookAtMatrix(DVec3(0, 0, h), DVec3(0, 0, 0), DVec3(0, 1, 0));
  d.camera.orthoHeight = size;
  d.film.width = w;
  d.film.height = hgt;
  d.film.filter = FilterType::Box;
  d.film.filterRadius = 1e-6;  // sample pixel centres only
}

/// World position where the camera ray through pixel (x, y)'s centre meets z = 0.
inline Vec3 pixelOnGround(const SceneDesc& d, int x, int y) {
  const double halfH = d.camera.orthoHeight / 2, halfW = halfH * d.film.width / d.film.height;
  const double u = 2.0 * (x + 0.5) / d.film.width - 1.0, v = 2.0 * (y + 0.5) / d.film.height - 1.0;
  return Vec3(static_cast<float>(u * halfW), static_cast<float>(-v * halfH), 0.0f);
}

inline DMat4 scaleMatrix(double sx, double sy, double sz) {
  return glm::scale(DMat4(1.0), DVec3(sx, sy, sz));
}
inline DMat4 translateMatrix(double x, double y, double z) {
  return glm::translate(DMat4(1.0), DVec3(x, y, z));
}

/// A render job over the scene's film, filter and size.
inline RenderJob jobFor(const PreparedScene& scene, int spp, uint64_t seed) {
  RenderJob job;
  job.width = scene.film.width;
  job.height = scene.film.height;
  job.spp = spp;
  job.seed = seed;
  job.filter = scene.film.filter;
  job.filterRadius = static_cast<float>(scene.film.filterRadius);
  return job;
}

/// A hit at a uniformly random point of a random triangle of shape `shape`.
inline Hit randomHit(const PreparedScene& scene, uint32_t shape, Pcg32& rng) {
  Hit h;
  h.shape = shape;
  h.prim = rng.nextU32() % static_cast<uint32_t>(scene.shapes[shape].indices.size());
  float a = rng.next1D(), b = rng.next1D();
  if (a + b > 1.0f) {
    a = 1.0f - a;
    b = 1.0f - b;
  }
  h.b1 = a;
  h.b2 = b;
  return h;
}

/// A 64 x 32 lat-long map of uniform `sky` with one texel (20, 8) at `sun`: with the
/// defaults a map that has a sun (Environment::hasSun).
inline std::shared_ptr<EnvironmentImage> skyWithSun(float sky = 0.2f, float sun = 400.0f) {
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 64;
  img->height = 32;
  img->rgb.assign(64 * 32 * 3, sky);
  for (int c = 0; c < 3; ++c) img->rgb[(8 * 64 + 20) * 3 + c] = sun;
  return img;
}

}  // namespace radray::test
