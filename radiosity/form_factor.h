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

/// Extended form factors through perfect mirrors (DESIGN.md section 2: radiosity holds
/// L(D|S)*D): the light that lamps and area emitters send onto a diffuse point after one
/// or more reflections off planar perfect-mirror (k_r) facets, by virtual images. For a
/// chain of facets f_1..f_k (f_1 the one the receiver sees), the source seen through the
/// chain is its image M = R_1 R_2 ... R_k (R_j: reflection in f_j's plane), seen only
/// through the frustum of f_1 and of the images of f_2..f_k. Unoccluded, that is exact:
/// a point lamp's irradiance is k_r I cos / d_virtual^2, an emitter's is
/// pi L_e F(x -> the image clipped to the frustum) by Lambert's formula. Occlusion
/// (before, between and after the mirrors) is tested by tracing the reflected path.
/// Every triangle of a flat shape (its vertex normals, if any, within 0.5 degrees of
/// the face normals) whose material has k_r > 0 (and no reflection map) is a facet, reflective on its front,
/// and on its back too when the material is two-sided. Curved mirrors (interpolated normals) are left out:
/// their facets' images are not what the ray pass reflects (the solve's stochastic rays still follow them).
/// Immutable after construction; thread-safe.
class SpecularImages {
 public:
  /// `maxBounces`: longest chain (0: none). Chains of two or more facets are kept only
  /// when each facet is partly in front of the next; at most `maxChains` chains.
  SpecularImages(const PreparedScene& scene, int maxBounces, size_t maxChains = 4096);

  bool empty() const { return mChains.empty(); }
  size_t facetCount() const { return mFacets.size(); }
  size_t chainCount() const { return mChains.size(); }
  /// True when the facets or chains were cut at maxChains (some light is missing).
  bool truncated() const { return mTruncated; }
  /// Mirror shapes left out because they are curved (vertex normals off the faces').
  int curvedShapes() const { return mCurvedShapes; }

  /// Irradiance W/m^2 at `sp` on the side of unit normal `n` from every point, spot and
  /// directional lamp and every area emitter seen through a mirror chain (L S+ x).
  /// Emitter images are shadow-tested with `raysPerImage` kernel-weighted rays (0: no
  /// occlusion test), lamp images with one ray. Adds the rays it casts to `rays`.
  Rgb irradiance(const SurfacePoint& sp, const Vec3& n, Pcg32& rng, int raysPerImage, uint64_t& rays) const;

 private:
  struct Facet {
    uint32_t shape = 0, prim = 0;
    int plane = 0;  ///< facets of one shape in one plane share an id
    DVec3 p[3];
    DVec3 n;  ///< unit normal of the reflective side
  };
  /// An affine map y -> A y + b (a product of reflections).
  struct Affine {
    glm::dmat3 a{1.0};
    DVec3 b{0.0};
    DVec3 point(const DVec3& y) const { return a * y + b; }
    DVec3 vector(const DVec3& v) const { return a * v; }
  };
  struct EmitterImage {
    int emitter = 0;  ///< index into mEmitters
    DVec3 v[3];       ///< the emitter triangle's image
    DVec3 n;          ///< its emitting normal's image (front side)
  };
  struct LampImage {
    int lamp = 0;
    PointLight light;  ///< the image lamp (position and direction mirrored)
  };
  struct Chain {
    std::vector<int> facets;          ///< f_1..f_k
    std::vector<DVec3> imageFacets;   ///< 3 per facet: f_j's image under R_1..R_{j-1}
    std::vector<DVec3> imageNormals;  ///< the reflective normals of those images
    Affine toImage;                   ///< M = R_1 ... R_k (real -> image)
    Affine toReal;                    ///< M^-1 = R_k ... R_1
    std::vector<EmitterImage> emitters;
    std::vector<LampImage> lamps;
  };
  struct Emitter {
    uint32_t shape = 0, prim = 0;
    DVec3 p[3];
    DVec3 n;
    Rgb radiance{0.0f};
    bool twoSided = false;
  };

  /// Follows the path from `x` along `dir` off the chain's facets in order; on success
  /// `kr` holds the product of the mirrors' reflectances and the last reflection point
  /// sees `target` (or, `toInfinity`, escapes along the last direction). `exactFacet`:
  /// each hit must be the chain's own triangle, not a coplanar neighbour (a lamp's image
  /// is the same through both triangles of a quad: its one ray must count once); emitter
  /// samples, drawn inside the facet's frustum, accept the neighbour along a shared edge.
  bool tracePath(const Chain& c, const SurfacePoint& x, Vec3 dir, const Vec3& target,
                 const Vec3* targetNormal, bool toInfinity, bool exactFacet, Rgb& kr, uint64_t& rays) const;

  const PreparedScene& mScene;
  std::vector<Facet> mFacets;
  std::vector<Emitter> mEmitters;
  std::vector<Chain> mChains;
  std::vector<std::vector<int>> mPlaneOf;  ///< per shape, per triangle: plane id (-1: no mirror)
  bool mTruncated = false;
  int mCurvedShapes = 0;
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
