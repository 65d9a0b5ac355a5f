// RadiositySolution: the view-independent result of a radiosity solve. It holds the
// element hierarchy and, for each element and side, the radiosity B (W/m^2: power per
// unit area leaving the surface, B = pi L for a Lambertian surface of radiance L
// W/(m^2 sr)) split into what it emits, what is the first bounce of light the ray pass
// computes itself (direct), and the rest (indirect = total - direct - emitted).
//
// Sides: every element has a front (side of its geometric normal, CCW winding) and a
// back. A side reflects when the material has kd > 0 and is two-sided or it is the
// front; it emits when the shape emits on that side. Each side keeps its own values,
// so a two-sided wall lit on one face is dark on the other.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "radiosity/element_mesh.h"
#include "raytrace/prepared_scene.h"

namespace radray {

enum class Shading { Flat, Gouraud };
enum class EdgeKind { Elements, Polygons };

/// Values of one element side, W/m^2.
struct SideValues {
  Rgb total{0.0f};    ///< B: everything leaving the side
  Rgb direct{0.0f};   ///< rho * irradiance straight from lamps and area emitters (first bounce; not the light
                      ///< at infinity, nothing via mirrors)
  Rgb emitted{0.0f};  ///< pi * L_e of the shape's emission on that side
};

/// A 64-bit hash of what a solution depends on: world geometry, materials, emission,
/// lamps and the ambient light (not the camera or the film).
uint64_t hashSceneForRadiosity(const PreparedScene& scene);

/// The hash hashSceneForRadiosity and a kept solve's check (RadiosityState) build on.
struct SceneHasher {
  uint64_t h = 0x5ad1a7e5u;
  void add(uint64_t v);
  void add(float f);
  void add(const Vec3& v) { add(v.x), add(v.y), add(v.z); }
};
/// What of the shapes' emission goes into hashShapes: its radiance (a solution depends
/// on it), or only whether and how a shape emits (a kept solve's links do not depend on
/// how much).
enum class ShapeEmission { Radiance, Presence };
/// Adds every shape's geometry, emission (as `emission` says) and material to `h`: the
/// one walk over the shapes of hashSceneForRadiosity and of the kept solve's fixed part.
void hashShapes(SceneHasher& h, const PreparedScene& scene, ShapeEmission emission);

/// Where a surface point lies in the element hierarchy (RadiositySolution::place): its
/// leaf and its barycentrics in the input triangle, found once for several lookups.
struct SolutionPoint {
  int32_t leaf = kNoNode;
  Vec2 b{0.0f};
  Vec3 w{1.0f / 3.0f};  ///< Gouraud weights of the leaf's corners at b (cornerWeights)
};

class RadiositySolution {
 public:
  /// Vertex values average only elements of the same shape whose geometric normals
  /// differ by less than this angle (a crease is never smoothed over).
  static constexpr float kCreaseDegrees = 30.0f;

  RadiositySolution() = default;
  /// A solution with zero values over `mesh` for `scene`.
  RadiositySolution(const PreparedScene& scene, ElementMesh mesh);

  /// Total radiosity B (W/m^2) leaving side `frontSide` of the surface at `sp` (the
  /// front is the side of sp.ng). Zero for surfaces outside the solution.
  Rgb radiosity(const SurfacePoint& sp, bool frontSide, Shading mode) const;
  /// The part of radiosity() that is the first bounce of lamp and area-emitter light:
  /// rho * direct irradiance (W/m^2), what the hybrid's ray pass computes per pixel. The
  /// ambient light's first bounce is not in it (the ray pass leaves it to the solution).
  Rgb direct(const SurfacePoint& sp, bool frontSide, Shading mode) const;
  /// The emitted part, pi * L_e (W/m^2).
  Rgb emitted(const SurfacePoint& sp, bool frontSide, Shading mode) const;
  /// radiosity(), direct() and emitted() at once (one search of the element hierarchy).
  SideValues at(const SurfacePoint& sp, bool frontSide, Shading mode) const;
  /// The leaf and barycentrics of sp (leaf kNoNode off the solution), for the overloads
  /// below: one search of the hierarchy for every lookup at a hit.
  SolutionPoint place(const SurfacePoint& sp) const;
  SideValues at(const SolutionPoint& at, bool frontSide, Shading mode) const;
  /// Square root of the area of the leaf element at sp (its size), 0 off the solution.
  float elementSize(const SurfacePoint& sp) const;
  /// World-space distance from sp to the nearest element edge or input-polygon edge.
  float edgeDistance(const SurfacePoint& sp, EdgeKind kind) const;

  size_t elementCount() const { return mLeaves.size(); }
  size_t vertexCount() const { return mVertexCount; }
  uint64_t linkCount() const { return mLinkCount; }
  uint64_t sceneHash() const { return mSceneHash; }
  const ElementMesh& mesh() const { return mMesh; }
  const std::vector<int32_t>& leaves() const { return mLeaves; }
  /// Diagnostics of the build and the solve (skipped faces, iteration budgets hit).
  const std::vector<Diagnostic>& diagnostics() const { return mDiagnostics; }
  /// Residual after each iteration of the solver (relative; see docs/radiosity.md).
  const std::vector<double>& residuals() const { return mResiduals; }
  int iterations() const { return static_cast<int>(mResiduals.size()); }

  /// Values of node `node`, side 0 (front) or 1 (back).
  const SideValues& values(int32_t node, int side) const {
    return mValues[static_cast<size_t>(node) * 2 + side];
  }
  /// Solver side: set values (any node; lookups read leaves), then finalize().
  void setValues(int32_t node, int side, const SideValues& v);
  void setLinkCount(uint64_t n) { mLinkCount = n; }
  void addDiagnostic(const Diagnostic& d) { mDiagnostics.push_back(d); }
  void setResiduals(std::vector<double> r) { mResiduals = std::move(r); }
  /// Collects the leaves and computes the Gouraud vertex values.
  void finalize();

  /// A vertex fan (finalize()): the corners of leaves around one vertex that Gouraud
  /// shading joins (same shape, no contact line or crease between them). The final
  /// gather at vertices (gatherAtVertices, integrate/hybrid.h) estimates one value per fan and side.
  struct Fan {
    Vec3 p;           ///< the vertex
    Vec3 n;           ///< unit mean geometric normal of the fan's front sides
    Vec3 inside;      ///< a point a little way into the fan's largest element, off every edge
    uint32_t shape;   ///< the fan's shape
    int32_t element;  ///< the fan's largest element (its prim and barycentrics place `inside`)
    Vec2 insideBary;  ///< `inside` as (b1, b2) of the element's input triangle
  };
  const std::vector<Fan>& fans() const { return mFans; }
  /// Values given per fan and side (index 2 fan + side; size 2 fans().size(), else Error)
  /// spread to the leaves' corners as the solution's own vertex values are, T-vertices
  /// interpolated: index (2 node + side) 3 + corner, zero off the leaves. The final
  /// gather at the vertices (integrate/vertex_gather.h) keeps its values this way.
  std::vector<Rgb> spreadToCorners(const std::vector<Rgb>& perFanSide) const;
  /// The fan whose value a leaf's corner k (0..2) takes before T-vertices are
  /// interpolated (spreadToCorners); -1 when it has none or `leaf` is not a leaf.
  int32_t cornerFan(int32_t leaf, int k) const {
    const size_t i = static_cast<size_t>(leaf) * 3 + static_cast<size_t>(k);
    return i < mCornerFan.size() ? mCornerFan[i] : -1;
  }
  /// Gouraud weights of the leaf's corners at input-triangle barycentrics b (clamped
  /// to the leaf, summing to 1).
  Vec3 cornerWeights(int32_t leaf, const Vec2& b) const;

  // The solution file (solution_file.cpp: the format, its version and its checks).
  /// Writes a versioned binary file atomically (temporary name, then rename).
  /// Throws Error when the file cannot be written.
  void save(const std::string& path) const;
  /// Reads a file written by save(); throws Error "solution file 'x' was made for
  /// another scene" when its scene hash differs from `scene`'s.
  static std::unique_ptr<RadiositySolution> load(const std::string& path, const PreparedScene& scene);
  /// The bytes save() writes (the solution file format), e.g. to broadcast to MPI ranks.
  std::string toBytes() const;
  /// A solution from toBytes()'s bytes; `name` stands for the file in load()'s errors.
  static std::unique_ptr<RadiositySolution> fromBytes(const std::string& bytes, const std::string& name,
                                                      const PreparedScene& scene);

 private:
  enum Quantity { kTotal = 0, kDirect = 1, kEmitted = 2 };
  void write(std::ostream& out) const;
  static std::unique_ptr<RadiositySolution> read(std::istream& in, const std::string& path,
                                                 const PreparedScene& scene);
  Rgb lookup(const SurfacePoint& sp, bool frontSide, Shading mode, Quantity q) const;
  static const Rgb& pick(const SideValues& v, Quantity q) {
    return q == kTotal ? v.total : q == kDirect ? v.direct : v.emitted;
  }

  ElementMesh mMesh;
  std::vector<SideValues> mValues;   ///< per node, 2 sides
  std::vector<SideValues> mCorners;  ///< per node, 2 sides, 3 corners (leaves only)
  std::vector<int32_t> mLeaves;
  std::vector<Fan> mFans;           ///< finalize(): every vertex fan
  std::vector<int32_t> mCornerFan;  ///< per node, 3 corners: the corner's fan (leaves only; -1 elsewhere)
  size_t mVertexCount = 0;
  uint64_t mLinkCount = 0;
  uint64_t mSceneHash = 0;
  std::vector<Diagnostic> mDiagnostics;
  std::vector<double> mResiduals;
};

}  // namespace radray
