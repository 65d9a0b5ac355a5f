#include "raytrace/camera.h"

#include <cmath>

namespace radray {

Camera::Camera(const CameraDesc& d, int width, int height)
    : mType(d.type), mToWorld(d.toWorld), mNear(static_cast<float>(d.nearClip)) {
  mOrigin = Vec3(transformPoint(d.toWorld, DVec3(0.0)));
  mBasis = glm::mat3(glm::dmat3(d.toWorld));
  mInvW = 1.0f / static_cast<float>(width);
  mInvH = 1.0f / static_cast<float>(height);
  const double w = width, h = height;
  const double t = std::tan(glm::radians(d.fovDeg) * 0.5);
  FovAxis axis = d.fovAxis;
  if (axis == FovAxis::Smaller) axis = w < h ? FovAxis::X : FovAxis::Y;
  if (axis == FovAxis::Larger) axis = w > h ? FovAxis::X : FovAxis::Y;
  double tx = t, ty = t;
  switch (axis) {
    case FovAxis::X:
      ty = t * h / w;
      break;
    case FovAxis::Y:
      tx = t * w / h;
      break;
    case FovAxis::Diagonal: {
      const double diag = std::sqrt(w * w + h * h);
      tx = t * w / diag;
      ty = t * h / diag;
      break;
    }
    default:
      break;
  }
  mTanX = static_cast<float>(tx);
  mTanY = static_cast<float>(ty);
  mHalfH = static_cast<float>(d.orthoHeight * 0.5);
  mHalfW = static_cast<float>(d.orthoHeight * 0.5 * w / h);
  mFootprint.origin = mOrigin;
  mFootprint.orthographic = d.type == CameraType::Orthographic;
  mFootprint.spread = mFootprint.orthographic ? static_cast<float>(d.orthoHeight) / static_cast<float>(height)
                                              : 2.0f * mTanY / static_cast<float>(height);
}

Ray Camera::generateRay(float x, float y) const {
  const float u = 2.0f * x * mInvW - 1.0f;  // -1 at the left edge
  const float v = 2.0f * y * mInvH - 1.0f;  // -1 at the top edge
  Ray r;
  if (mType == CameraType::Perspective) {
    const Vec3 dc(-u * mTanX, -v * mTanY, 1.0f);  // camera +x is the image's left
    const Vec3 dw = mBasis * dc;
    const float len = glm::length(dw);
    r.origin = mOrigin;
    r.dir = dw / len;
    // The near clip is a distance along the view axis (world units, as in Mitsuba).
    r.tMin = mNear * glm::length(dc);
  } else {
    const Vec3 pc(-u * mHalfW, -v * mHalfH, mNear);
    r.origin = Vec3(transformPoint(mToWorld, DVec3(pc)));
    r.dir = glm::normalize(mBasis * Vec3(0.0f, 0.0f, 1.0f));
    r.tMin = 0.0f;
  }
  return r;
}

}  // namespace radray
