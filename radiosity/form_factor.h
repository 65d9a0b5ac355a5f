// Form factors: the analytic point-to-polygon form factor (Lambert's contour formula)
// integrated over the receiver by quadrature, times the visible fraction measured with
// stratified shadow rays through the scene's accelerator. Form factors are unitless:
// the fraction of the power leaving the receiver's differential area (or, averaged over
// the receiver, the receiver) that arrives at the source polygon.
#pragma once

#include <cstdint>
#include <vector>

#include "radiosity/element_mesh.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray {

/// Lambert's formula (KNOWN-ANSWERS.md): F = 1/(2 pi) sum_k gamma_k n . (R_k x R_k+1)/|R_k x R_k+1|
/// from a differential area at `x` with unit normal `n` to the polygon `verts` (planar,
/// any winding), after clipping the polygon to the half space above x's tangent plane.
/// The sign is taken so that a visible polygon gives F >= 0.
double pointPolygonFormFactor(const DVec3& x, const DVec3& n, const DVec3* verts, int count);

/// A symmetric quadrature rule on a triangle: points as barycentrics (l0, l1, l2),
/// weights summing to 1. All points are strictly inside (no corner, no edge), so a
/// receiver touching a source never evaluates Lambert's formula on the source's contour.
struct TriangleRule {
  std::vector<glm::dvec3> points;
  std::vector<double> weights;
};
/// `points` = 1 (centroid, degree 1), 3 (degree 2), 6 (degree 3), 7 (degree 5, Dunavant).
const TriangleRule& triangleRule(int points);

/// Unoccluded form factor from triangle `recv` (unit normal `n` on the side that
/// receives) to polygon `src`: the area average of Lambert's formula with `rule` on each
/// of the 4^subdivisions midpoint sub-triangles of the receiver.
double triangleToPolygonFormFactor(const DVec3 recv[3], const DVec3& n, const DVec3* src, int count,
                                   int rulePoints = 7, int subdivisions = 0);

struct FormFactorOptions {
  int rulePoints = 3;  ///< receiver quadrature points per element (1, 3, 6 or 7)
  int raysPerPoint =
      4;  ///< stratified shadow rays per receiver point (rounded up to a square); 0: no visibility test
  uint64_t seed = 0;
};

/// One receiver-to-source estimate.
struct FormFactorSample {
  double f = 0.0;           ///< with visibility
  double unoccluded = 0.0;  ///< without
  double spread = 0.0;      ///< max - min of the unoccluded point values over the receiver points
  int grid = 0;             ///< side of the stratification grid of shadow rays per point (0: none cast)
  bool partial = false;     ///< some but not all shadow rays passed
  uint32_t rays = 0;        ///< shadow rays cast
};

/// Estimates element-to-element form factors of an ElementMesh on its scene. Side 0 is
/// the element's front (along its geometric normal), side 1 its back. Thread-safe.
class FormFactorEstimator {
 public:
  FormFactorEstimator(const PreparedScene& scene, const ElementMesh& mesh, const FormFactorOptions& options);

  /// F from node `recv` (side `recvSide`) to node `src` (side `srcSide`), averaged over
  /// the receiver; 0 when the source side faces away or lies in the receiver's plane.
  /// The unoccluded part by at least the 7-point rule, the visible fraction from the
  /// shadow rays of the `rulePoints` points.
  FormFactorSample estimate(int32_t recv, int recvSide, int32_t src, int srcSide) const;
  /// The same with the shadow rays scaled to what the link can carry: `raysPerUnitF` is
  /// the stratification grid's side per unit of unoccluded F (the caller's rho B / eps),
  /// so a point gets ceil(F raysPerUnitF)^2 rays, at least 1 and at most raysPerPoint.
  /// The visible fraction's standard error, about 1 / (2 grid), then stays below half
  /// the error bound in the transfer rho B F; <= 0: raysPerPoint everywhere.
  FormFactorSample estimate(int32_t recv, int recvSide, int32_t src, int srcSide, double raysPerUnitF) const;
  /// Cheap unoccluded value at the receiver's `rulePoints` points (for refinement oracles).
  FormFactorSample estimateUnoccluded(int32_t recv, int recvSide, int32_t src, int srcSide) const;
  /// True when the two sides can exchange light at all (each is partly in front of the other).
  bool mayInteract(int32_t recv, int recvSide, int32_t src, int srcSide) const;
  /// Side of the stratification grid of shadow rays per receiver point that estimate()
  /// uses for a link of unoccluded F `unoccluded`: ceil(F raysPerUnitF), at least 1, at
  /// most the full grid of raysPerPoint (also for raysPerUnitF <= 0 or NaN).
  int gridFor(double unoccluded, double raysPerUnitF) const;

 private:
  /// `link`: the value a link carries (estimate(): the 7-point unoccluded part), not
  /// the oracle's (estimateUnoccluded()).
  FormFactorSample run(int32_t recv, int recvSide, int32_t src, int srcSide, bool visibility, bool link,
                       double raysPerUnitF = 0.0) const;

  const PreparedScene& mScene;
  const ElementMesh& mMesh;
  FormFactorOptions mOptions;
  int mGrid = 2;
};

/// The receiver-side point of node `n` at barycentrics `l` of the node, as the scene's
/// SurfacePoint (position with error bound, for offsetting rays).
SurfacePoint nodeSurfacePoint(const PreparedScene& scene, const ElementNode& n, const glm::dvec3& l);

/// The share of the light along a shadow ray that reaches its end, for the solve's
/// scalar visibility: 0 when an opaque surface is in the way, else the mean over the
/// channels of the thin panes' transmittance (shadowTransmittance, raytrace/lights.h):
/// the sky and the ground outside reach a room through its windows. One occlusion query
/// when the scene has no pane.
float paneVisibility(const PreparedScene& scene, const Ray& shadowRay);

}  // namespace radray
