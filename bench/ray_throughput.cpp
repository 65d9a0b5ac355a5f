// Ray throughput: raw Embree against radray's own ray loops on the same rays, in one
// run, reported as ratios (absolute rates on a shared machine are noise).
//
//   build/bin/bench_ray_throughput [SCENE] [--width W --height H] [--reps N]
//
// Rays: the camera rays of a W x H image (one per pixel, at the pixel centre) and, for
// each camera hit, one shadow ray to a point on the first area lamp (or to the first
// point lamp). Each variant runs `reps` times, interleaved; the median is reported.
#include <embree3/rtcore.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "core/scene_desc.h"
#include "raytrace/integrator.h"
#include "raytrace/lights.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/whitted.h"

using namespace radray;

namespace {

using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

RTCRayHit toEmbree(const Ray& r) {
  RTCRayHit rh;
  rh.ray.org_x = r.origin.x;
  rh.ray.org_y = r.origin.y;
  rh.ray.org_z = r.origin.z;
  rh.ray.dir_x = r.dir.x;
  rh.ray.dir_y = r.dir.y;
  rh.ray.dir_z = r.dir.z;
  rh.ray.tnear = r.tMin;
  rh.ray.tfar = r.tMax;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scenePath = "scenes/cornell-box/scene.xml";
  int width = 512, height = 512, reps = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--width" && i + 1 < argc)
      width = std::stoi(argv[++i]);
    else if (a == "--height" && i + 1 < argc)
      height = std::stoi(argv[++i]);
    else if (a == "--reps" && i + 1 < argc)
      reps = std::stoi(argv[++i]);
    else if (a.rfind("--", 0) != 0)
      scenePath = a;
    else {
      std::fprintf(stderr, "usage: %s [SCENE] [--width W --height H] [--reps N]\n", argv[0]);
      return 2;
    }
  }
  SceneDesc desc = loadScene(scenePath);
  PrepareOptions po;
  po.width = width;
  po.height = height;
  auto scene = prepareScene(desc, po);
  Accel::prepareThread();
  RTCScene raw = static_cast<RTCScene>(scene->accel->rawScene());

  // The rays, made once.
  Camera camera(scene->cameraDesc, width, height);
  std::vector<Ray> primary;
  primary.reserve(static_cast<size_t>(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) primary.push_back(camera.generateRay(x + 0.5f, y + 0.5f));
  std::vector<Ray> shadow;
  Pcg32 rng(1, 2);
  for (const Ray& r : primary) {
    Hit h;
    if (!scene->accel->intersect(r, h)) continue;
    const SurfacePoint sp = scene->surfacePoint(h);
    LightSample ls;
    if (!scene->areaLights.empty()) {
      if (sampleAreaLamp(*scene, scene->areaLights[0], sp, rng.next2D(), ls)) shadow.push_back(ls.shadowRay);
    } else if (!scene->lights.empty() && sampleLamp(scene->lights[0], sp, ls)) {
      shadow.push_back(ls.shadowRay);
    }
  }
  std::printf("scene %s: %llu triangles, %zu camera rays, %zu shadow rays, %d reps\n", scenePath.c_str(),
              static_cast<unsigned long long>(scene->triangleCount()), primary.size(), shadow.size(), reps);

  std::vector<double> tRawI, tOwnI, tMapI, tRawO, tOwnO;
  volatile uint64_t sink = 0;
  for (int rep = 0; rep < reps; ++rep) {
    {  // raw Embree intersection
      auto t0 = Clock::now();
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      uint64_t hits = 0;
      for (const Ray& r : primary) {
        RTCRayHit rh = toEmbree(r);
        rtcIntersect1(raw, &ctx, &rh);
        hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
      }
      tRawI.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      sink = sink + hits;
    }
    {  // radray's intersection loop: Accel::intersect, hits mapped to shape and triangle
      auto t0 = Clock::now();
      uint64_t hits = 0;
      for (const Ray& r : primary) {
        Hit h;
        hits += scene->accel->intersect(r, h);
      }
      tOwnI.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      sink = sink + hits;
    }
    {  // the same plus the full surface point (position with error bound, normals, uv)
      auto t0 = Clock::now();
      uint64_t hits = 0;
      for (const Ray& r : primary) {
        Hit h;
        if (scene->accel->intersect(r, h)) hits += scene->surfacePoint(h).material >= 0;
      }
      tMapI.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      sink = sink + hits;
    }
    {  // raw Embree occlusion
      auto t0 = Clock::now();
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      uint64_t occ = 0;
      for (const Ray& r : shadow) {
        RTCRayHit rh = toEmbree(r);
        rtcOccluded1(raw, &ctx, &rh.ray);
        occ += rh.ray.tfar < 0.0f;
      }
      tRawO.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      sink = sink + occ;
    }
    {  // radray's occlusion
      auto t0 = Clock::now();
      uint64_t occ = 0;
      for (const Ray& r : shadow) occ += scene->accel->occluded(r);
      tOwnO.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
      sink = sink + occ;
    }
  }
  const double rawI = primary.size() / median(tRawI), ownI = primary.size() / median(tOwnI);
  const double mapI = primary.size() / median(tMapI);
  const double rawO = shadow.size() / median(tRawO), ownO = shadow.size() / median(tOwnO);
  std::printf("%-34s %10s %10s %8s\n", "single thread", "raw Mray/s", "radray", "ratio");
  std::printf("%-34s %10.2f %10.2f %8.3f\n", "intersect (camera rays)", rawI * 1e-6, ownI * 1e-6,
              ownI / rawI);
  std::printf("%-34s %10.2f %10.2f %8.3f\n", "intersect + surface point", rawI * 1e-6, mapI * 1e-6,
              mapI / rawI);
  std::printf("%-34s %10.2f %10.2f %8.3f\n", "occluded (shadow rays)", rawO * 1e-6, ownO * 1e-6, ownO / rawO);

  // Thread scaling of the whole Whitted renderer on this scene.
  WhittedIntegrator whitted(*scene);
  RenderJob job;
  job.width = width;
  job.height = height;
  job.spp = 4;
  job.filter = scene->film.filter;
  job.filterRadius = static_cast<float>(scene->film.filterRadius);
  std::vector<double> t1, t2;
  for (int rep = 0; rep < reps; ++rep)
    for (int threads : {1, 2}) {
      job.threads = threads;
      RunStats st;
      auto t0 = Clock::now();
      renderImage(*scene, whitted, job, nullptr, st);
      (threads == 1 ? t1 : t2).push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
  std::printf("%-34s %10.3f s %8.3f s %8.3f\n", "whitted render, 1 vs 2 threads", median(t1), median(t2),
              median(t1) / median(t2));
  std::printf("ratios: intersect %.3f, intersect+surface point %.3f, occluded %.3f, 2-thread speed-up %.3f\n",
              ownI / rawI, mapI / rawI, ownO / rawO, median(t1) / median(t2));
  return sink == 0xffffffffffffffffull;
}
