// Extended form factors through perfect mirrors by virtual images: the light that lamps
// and area emitters send onto a diffuse point after one or more reflections off planar
// mirror facets, for the solve's sources (radiosity.cpp) and the hybrid's gather
// (hybrid.h). Irradiance in W/m^2. Lambert's formula is form_factor.h's.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"

namespace radray {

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

}  // namespace radray
