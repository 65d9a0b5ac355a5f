#include "raytrace/accel.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <string>

#include "radray/error.h"

namespace radray {

namespace {

void deviceError(void* user, RTCError code, const char* str) {
  auto* message = static_cast<std::string*>(user);
  if (message->empty()) message->assign(str ? str : "unknown Embree error");
  (void)code;
}

}  // namespace

struct Accel::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::string error;
};

Accel::Accel(const std::vector<AccelMesh>& meshes) : mImpl(std::make_unique<Impl>()) {
  prepareThread();
  // No "threads=N" here: Embree turns it into a process-wide tbb::global_control
  // that would also cap radray's own render threads.
  mImpl->device = rtcNewDevice(nullptr);
  if (!mImpl->device) throw Error("cannot create the Embree device");
  rtcSetDeviceErrorFunction(mImpl->device, deviceError, &mImpl->error);
  mImpl->scene = rtcNewScene(mImpl->device);
  rtcSetSceneFlags(mImpl->scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(mImpl->scene, RTC_BUILD_QUALITY_HIGH);

  for (size_t id = 0; id < meshes.size(); ++id) {
    const auto& m = meshes[id];
    if (!m.positions || !m.indices || m.indices->empty()) continue;  // nothing to hit
    RTCGeometry geom = rtcNewGeometry(mImpl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    // Embree owns the copies; its buffers carry the padding its SSE loads need.
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                          3 * sizeof(float), m.positions->size()));
    for (size_t i = 0; i < m.positions->size(); ++i) {
      v[3 * i + 0] = (*m.positions)[i].x;
      v[3 * i + 1] = (*m.positions)[i].y;
      v[3 * i + 2] = (*m.positions)[i].z;
    }
    auto* idx = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), m.indices->size()));
    for (size_t i = 0; i < m.indices->size(); ++i) {
      idx[3 * i + 0] = (*m.indices)[i].x;
      idx[3 * i + 1] = (*m.indices)[i].y;
      idx[3 * i + 2] = (*m.indices)[i].z;
    }
    rtcCommitGeometry(geom);
    rtcAttachGeometryByID(mImpl->scene, geom, static_cast<unsigned>(id));
    rtcReleaseGeometry(geom);
  }
  rtcCommitScene(mImpl->scene);
  if (!mImpl->error.empty()) {
    std::string e = mImpl->error;
    rtcReleaseScene(mImpl->scene);
    rtcReleaseDevice(mImpl->device);
    throw Error("Embree failed to build the scene: " + e);
  }
}

Accel::~Accel() {
  if (mImpl->scene) rtcReleaseScene(mImpl->scene);
  if (mImpl->device) rtcReleaseDevice(mImpl->device);
}

void Accel::prepareThread() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

void* Accel::rawScene() const { return mImpl->scene; }

bool Accel::intersect(const Ray& ray, Hit& hit) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  rh.ray.org_x = ray.origin.x;
  rh.ray.org_y = ray.origin.y;
  rh.ray.org_z = ray.origin.z;
  rh.ray.dir_x = ray.dir.x;
  rh.ray.dir_y = ray.dir.y;
  rh.ray.dir_z = ray.dir.z;
  rh.ray.tnear = ray.tMin;
  rh.ray.tfar = ray.tMax;
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(mImpl->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit.t = rh.ray.tfar;
  hit.shape = rh.hit.geomID;
  hit.prim = rh.hit.primID;
  hit.b1 = rh.hit.u;
  hit.b2 = rh.hit.v;
  return true;
}

bool Accel::occluded(const Ray& ray) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRay r;
  r.org_x = ray.origin.x;
  r.org_y = ray.origin.y;
  r.org_z = ray.origin.z;
  r.dir_x = ray.dir.x;
  r.dir_y = ray.dir.y;
  r.dir_z = ray.dir.z;
  r.tnear = ray.tMin;
  r.tfar = ray.tMax;
  r.time = 0.0f;
  r.mask = 0xffffffffu;
  r.id = 0;
  r.flags = 0;
  rtcOccluded1(mImpl->scene, &ctx, &r);
  return r.tfar < 0.0f;  // Embree sets tfar to -inf on an occluded ray
}

namespace {

bool visitTriangle(RTCPointQueryFunctionArguments* args) {
  const auto& visit = *static_cast<const std::function<bool(uint32_t, uint32_t)>*>(args->userPtr);
  if (visit(args->geomID, args->primID)) return false;  // the query sphere stays as it is
  args->query->radius = 0.0f;  // done: the traversal has (almost) nothing left to visit
  return true;
}

}  // namespace

void Accel::trianglesNear(const Vec3& centre, float radius,
                          const std::function<bool(uint32_t shape, uint32_t prim)>& visit) const {
  RTCPointQuery q;
  q.x = centre.x;
  q.y = centre.y;
  q.z = centre.z;
  q.radius = radius;
  q.time = 0.0f;
  RTCPointQueryContext ctx;
  rtcInitPointQueryContext(&ctx);
  rtcPointQuery(mImpl->scene, &q, &ctx, visitTriangle, const_cast<void*>(static_cast<const void*>(&visit)));
}

}  // namespace radray
