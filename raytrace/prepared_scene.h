// PreparedScene: world-space meshes, materials, lights and one Embree BVH, built once
// from a SceneDesc and immutable afterwards (every pass reads the same one).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/scene_desc.h"
#include "core/texture.h"
#include "raytrace/accel.h"
#include "raytrace/camera.h"
#include "raytrace/environment.h"
#include "raytrace/material.h"
#include "raytrace/ray.h"

namespace radray {

struct PreparedShape {
  std::string id;
  SourceLoc loc;
  std::vector<Vec3> positions;  ///< world space
  std::vector<Vec3> normals;    ///< world space, unit; empty = faceted
  std::vector<Vec2> uvs;
  std::vector<UVec3> indices;
  std::vector<Vec3> faceNormals;  ///< per triangle: unit geometric normal of its front (CCW) side
  std::vector<float> faceErrors;  ///< per triangle: bound on the rounding error of points on it
  /// Per triangle, bit k set: edge (v_k, v_k+1) is an edge of the input polygon (not a
  /// diagonal shared with a coplanar neighbour of the same shape).
  std::vector<uint8_t> polygonEdges;
  /// Resolved: Flat (no vertex normals), Gouraud or Phong (vertex normals, averaged from
  /// the faces where the mesh had none).
  ShadingModel shading = ShadingModel::Flat;
  int material = 0;      ///< index into PreparedScene::materials (always valid)
  Rgb emission{0.0f};    ///< radiance W/(m^2 sr) of the front side (with a map: its mean)
  int emissionMap = -1;  ///< TextureStore id of the emission map (radiance = its value), or -1
  bool emitTwoSided = false;
  double area = 0.0;  ///< m^2 (world units squared)

  bool emissive() const { return maxComponent(emission) > 0.0f; }
};

/// An extended lamp: one emissive shape, sampled by area over its triangles.
struct AreaLight {
  uint32_t shape = 0;
  std::vector<float> cdf;  ///< cumulative triangle areas, normalised to end at 1
  double area = 0.0;
  Vec3 center{0.0f};    ///< bounding sphere: centre of the shape's bounding box
  float radius = 0.0f;  ///< and the farthest vertex from it
  /// A flat lamp of at most kMaxSphericalLampTriangles triangles, all wound alike (a
  /// rectangle, a triangle, a small polygon): sampled by solid angle where that pays
  /// (sampleAreaLamp). `normal` is its emitting (front) side, `offset` = normal . p.
  bool planar = false;
  Vec3 normal{0.0f};
  float offset = 0.0f;
};
constexpr size_t kMaxSphericalLampTriangles = 8;

struct PointLight {
  SourceLoc loc;
  LightType type = LightType::Point;
  Vec3 position{0.0f};
  Vec3 direction{0.0f, -1.0f, 0.0f};               ///< unit, the way light travels
  Rgb intensity{0.0f};                             ///< point, spot: W/sr; directional: irradiance W/m^2
  float cosCutoff = 0.0f;                          ///< spot
  float cosFalloff = 1.0f;                         ///< spot
  SpotFalloff falloffCurve = SpotFalloff::Smooth;  ///< spot
  float cutoffRad = 0.0f, falloffRad = 0.0f;       ///< spot, for the Linear profile
};

class PreparedScene {
 public:
  std::string path;
  std::vector<Material> materials;
  std::vector<PreparedShape> shapes;
  std::vector<AreaLight> areaLights;
  std::vector<PointLight> lights;  ///< point, directional and spot lamps
  /// The scene's world position of this prepared scene's (0, 0, 0): positions, lamps and
  /// cameras here are relative to it, so that a scene far from its world's origin keeps
  /// float precision (0 for a scene near the origin). World coordinates from outside
  /// (views, probe points) go through toLocal; coordinates written out (bake, export)
  /// get it added back.
  DVec3 origin{0.0};
  /// A camera-to-world (or any object-to-world) matrix of the scene's world, made
  /// relative to `origin`.
  DMat4 toLocal(const DMat4& toWorld) const {
    DMat4 m = toWorld;
    m[3] -= glm::dvec4(origin, 0.0);
    return m;
  }
  CameraDesc cameraDesc;  ///< relative to `origin`
  FilmDesc film;
  RenderSettings render;
  Environment environment;  ///< the light at infinity: render.ambient + the scene's environment
  Vec3 boundsMin{0.0f}, boundsMax{0.0f};
  std::unique_ptr<Accel> accel;
  /// Some shape is a thin glass pane (GlassType::Thin): shadow rays cross panes
  /// (shadowTransmittance, raytrace/lights.h) instead of a plain occlusion test.
  bool thinPanes = false;
  /// The texture maps of every material: one OIIO TextureSystem for the scene.
  std::shared_ptr<const TextureStore> textures;
  /// The scene's own camera's pixel footprint at the film size, for work that has no
  /// rendering camera (the hybrid's view-independent gather at the vertices, tests).
  /// A render reads the footprint of the camera it renders with (RenderJob::camera).
  PixelFootprint cameraFootprint;
  /// Geometry that prepare skipped or repaired (zero-area triangles, empty shapes,
  /// zero-length normals), one line per shape, naming it.
  std::vector<Diagnostic> warnings;

  uint64_t triangleCount() const;
  /// World-space surface geometry at a hit (position with its error bound, normals, uv).
  /// The surface point of triangle `prim` of `shape` at barycentrics b = (b1, b2), as
  /// for a hit there (no ray: t 0).
  SurfacePoint surfacePoint(uint32_t shape, uint32_t prim, const Vec2& b) const {
    Hit h;
    h.shape = shape;
    h.prim = prim;
    h.b1 = b.x;
    h.b2 = b.y;
    h.t = 0.0f;
    return surfacePoint(h);
  }
  SurfacePoint surfacePoint(const Hit& hit) const;
  /// World distance from `sp` to the nearest input-polygon edge of its triangle.
  float polygonEdgeDistance(const SurfacePoint& sp) const;
  /// Samples a point on an area light uniformly by area: returns the point and its
  /// geometric normal; `pdfArea` = 1 / area of the lamp. `radiance` (optional): the
  /// emitted radiance at the sampled point (emissionAt).
  void sampleAreaLight(const AreaLight& light, Vec2 u, Vec3& p, Vec3& n, float& pdfArea,
                       Rgb* radiance = nullptr) const;
  /// The radiance W/(m^2 sr) a shape emits at a point (its emitting side; the caller
  /// checks the side): the constant emission, or the emission map at the point's uv,
  /// point-sampled (bilinear in the finest MIP level), the same value whether the point
  /// is reached by a camera, reflection or shadow ray, so MIS-combined estimators agree.
  Rgb emissionAt(const SurfacePoint& sp) const { return emissionAt(sp.shape, sp.prim, sp.b1, sp.b2); }
  Rgb emissionAt(uint32_t shape, uint32_t prim, float b1, float b2) const;
  /// The emission averaged over a part of a triangle, as meanAlbedo (16 strata of the
  /// emission map; the constant without one). The radiosity solve's element emission.
  Rgb meanEmission(uint32_t shape, uint32_t prim, const Vec2 bary[3]) const;

  /// The material at a hit, the one place texture maps are read: kd, ks, ns and roughness
  /// maps looked up at sp.uv, filtered over the pixel's footprint there (the rendering
  /// camera's pixel width at the point, `footprint`.width(sp.p), stretched by 1 / cos
  /// along the incoming direction `rayDir`, mapped into uv by the triangle's dP/du,
  /// dP/dv); a bump map tilts sp.ns (n' = normalize(dP'/du x dP'/dv), P' = P + bump_scale
  /// h(u, v) n). Without maps: the material as prepared, and sp untouched.
  Material materialAt(SurfacePoint& sp, const Vec3& rayDir, const PixelFootprint& footprint) const;
  /// k_d averaged over a part of triangle `prim` of `shape` given by its corners in the
  /// triangle's barycentrics (b1, b2): 16 equal-area stratified kd-map lookups (one at
  /// each centroid of the 4 x 4 sub-triangles of two 4-way splits), each filtered over
  /// about its stratum; the constant k_d without a map. The radiosity solve's reflectance.
  Rgb meanAlbedo(uint32_t shape, uint32_t prim, const Vec2 bary[3]) const;
  /// dP/du and dP/dv of a triangle from its uvs (pbrt-v3 eq. 3.8); false when its uvs are
  /// degenerate (then any tangent frame of the face normal).
  bool triangleTangents(const PreparedShape& s, uint32_t prim, Vec3& dpdu, Vec3& dpdv) const;
};

struct PrepareOptions {
  int width = 0;  ///< 0: the scene's film
  int height = 0;
  /// Default: each shape's own (else the scene's render.shading); else this for all.
  ShadingModel shading = ShadingModel::Default;
};

/// Places every shape in the world, resolves materials, collects lamps and builds the BVH.
/// Throws SceneError (with the shape's location) for geometry that cannot be used.
std::unique_ptr<PreparedScene> prepareScene(const SceneDesc& desc, const PrepareOptions& options = {});

}  // namespace radray
