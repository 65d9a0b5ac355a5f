// The one Embree scene of a PreparedScene: the only code that includes Embree.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "core/math.h"
#include "raytrace/ray.h"

namespace radray {

/// A triangle mesh as the accelerator sees it (world space).
struct AccelMesh {
  const std::vector<Vec3>* positions = nullptr;
  const std::vector<UVec3>* indices = nullptr;
};

/// Bounding volume hierarchy over all meshes (Embree 3, robust build, high quality).
/// Safe to query from many threads at once once built; immutable.
class Accel {
 public:
  explicit Accel(const std::vector<AccelMesh>& meshes);
  ~Accel();
  Accel(const Accel&) = delete;
  Accel& operator=(const Accel&) = delete;

  /// Closest hit along the ray within [tMin, tMax]; returns false on a miss.
  bool intersect(const Ray& ray, Hit& hit) const;
  /// True when anything lies on the ray within [tMin, tMax] (occlusion query).
  bool occluded(const Ray& ray) const;

  /// Calls `visit(shape, prim)` for triangles whose bounding boxes meet the sphere
  /// (centre, radius): a superset of the triangles in it (one may come more than once),
  /// found through the BVH (rtcPointQuery). The caller tests each triangle exactly;
  /// `visit` returning false ends the search.
  void trianglesNear(const Vec3& centre, float radius,
                     const std::function<bool(uint32_t shape, uint32_t prim)>& visit) const;

  /// Sets flush-to-zero and denormals-are-zero for the calling thread, as Embree
  /// wants in every thread that traces.
  static void prepareThread();

  /// Opaque handle for bench/: the RTCScene, to time raw Embree on the same BVH.
  void* rawScene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> mImpl;
};

}  // namespace radray
