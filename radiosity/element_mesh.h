// The radiosity element hierarchy: the input triangles of a scene's diffuse and
// emissive shapes, split to a bounded aspect ratio (root patches) and subdivided
// 4-way (barycentric midpoints) into elements. Each node keeps its corners both in
// world space and in the barycentric (b1, b2) space of its input triangle, so a hit
// maps to its leaf in O(depth).
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "core/scene_desc.h"
#include "radiosity/mesher_cdt.h"
#include "raytrace/prepared_scene.h"

namespace radray {

inline constexpr int32_t kNoNode = -1;

/// One node of the element hierarchy: an input triangle, a root patch or an element.
struct ElementNode {
  uint32_t shape = 0;        ///< index into PreparedScene::shapes
  uint32_t prim = 0;         ///< input triangle within the shape
  Vec2 bary[3];              ///< corners as (b1, b2) of the input triangle
  Vec3 p[3];                 ///< corners in world space (midpoints of the parent's, exactly)
  Vec3 n{0.0f, 0.0f, 1.0f};  ///< unit geometric normal of the front (CCW) side
  float area = 0.0f;         ///< m^2
  int32_t parent = kNoNode;
  int32_t firstChild = kNoNode;  ///< children are stored contiguously
  uint8_t childCount = 0;        ///< 0 (leaf), 2 or 3 (aspect split), 4 (subdivision), or the triangles of a
                                 ///< contact-line CDT (<= 255)
  uint8_t level = 0;             ///< 4-way subdivisions below the root patch
  bool isPatch = false;          ///< a root patch: aspect ratio bounded, level 0
  /// Bit k set: edge k (corner k to corner k+1) lies on a contact line (mesher_cdt.h).
  /// Gouraud vertex values never average across such an edge: the floor under a box
  /// keeps its own (dark) vertex values along the box's footprint.
  uint8_t contactEdges = 0;

  bool leaf() const { return childCount == 0; }
  Vec3 centroid() const { return (p[0] + p[1] + p[2]) * (1.0f / 3.0f); }
};

struct ElementMeshOptions {
  /// Root patches have longest edge^2 / (2 area) <= maxAspect (equilateral: 1.15), or,
  /// at a needle's sharp corner, are no longer than twice the input triangle's width.
  /// Caps (an angle > 120 degrees) are split at the altitude's foot into two needles;
  /// needles lose, one after another, trapezoids as long as their short end is wide.
  float maxAspect = 4.0f;
  double maxElementArea = 0.0;  ///< m^2: subdivide patches uniformly down to this; 0: no uniform subdivision
  /// m: a piece of an aspect split whose longest edge is at most this is a patch, however
  /// thin, and a needle is cut into pieces at least this long. Without the floor, a needle
  /// is cut into pieces as long as it is wide: the classroom's 124-triangle curtain rail
  /// made 3.1 million patches (10.3 million for its 103,830 triangles), far below the
  /// solver's finest element, which its clusters then had to carry. 0: no floor.
  double patchLength = 0.0;
  int maxLevel = 12;  ///< deepest 4-way subdivision below a patch
  /// Contact lines (where another shape's faces meet an input triangle's plane, e.g. a
  /// box standing on a floor) become constraints of a constrained Delaunay triangulation
  /// of the triangle (radiosity/mesher_cdt.h), whose triangles are then aspect-split into
  /// the patches: no element straddles a contact line.
  bool contactConstraints = true;
  /// Shadow boundaries of point, spot and directional lamps (silhouettes of other shapes
  /// projected from the lamp, mesher_cdt.h findShadowSegments) become constraints too, so
  /// element edges follow the sharp shadow edges. Dropped on a triangle whose contact
  /// and shadow segments together exceed the constraint budget (contacts are kept).
  /// Edges on them are flagged like contact edges: vertex values do not blur the shadow.
  /// Off by default for now: the Cornell box (area lamp) is unchanged, the gallery (3
  /// lamps) gains 24% elements, but the hierarchical solver's cluster links then leak
  /// 0.0022 under the box of scenes/hard/box_on_floor.json (dense, progressive: 0).
  bool shadowConstraints = false;
};

/// The element hierarchy of one scene. Nodes are only ever appended (subdivide()),
/// so indices stay valid while a solver refines.
class ElementMesh {
 public:
  ElementMesh() = default;
  /// Builds input-triangle nodes for every shape whose material has kd > 0 or that
  /// emits, splits thin ones to `maxAspect` and subdivides to `maxElementArea`.
  /// Degenerate (zero-area, non-finite) triangles are skipped and listed in diagnostics().
  ElementMesh(const PreparedScene& scene, const ElementMeshOptions& options);
  /// The area (m^2) of the input triangles the constructor makes nodes for (diffuse or
  /// emissive shapes, degenerate faces left out), without building the mesh.
  static double meshedArea(const PreparedScene& scene);
  /// The area over which a solve spreads its element budget. All of meshedArea, except
  /// in a scene (100 faces or more) with outlier faces, over 100 times the area of the
  /// 99th-percentile face: a ground plane of two triangles 221 m wide under a 9 m
  /// classroom made its finest element 6 m^2. Their area then counts inside the box of
  /// the other faces' corners (grown to take in the outliers' corners within half its
  /// diagonal, as a room's walls around its furniture, then by 5 %) only.
  struct BudgetArea {
    double area = 0.0;    ///< m^2: the budget's area
    double meshed = 0.0;  ///< m^2: meshedArea
    size_t outliers = 0;  ///< outlier faces, clipped to [lo, hi]
    Vec3 lo{0.0f}, hi{0.0f};
    double outlierArea = std::numeric_limits<double>::infinity();  ///< m^2: faces over this are outliers
    /// What a face of area `a` with corners p counts for: all of it, or an outlier's
    /// part inside [lo, hi]. (Other area-weighted decisions use it too: the mirror
    /// pre-pass's glossy share.)
    double counted(const Vec3 p[3], double a) const;
  };
  static BudgetArea budgetArea(const PreparedScene& scene);

  const std::vector<ElementNode>& nodes() const { return mRaw.nodes; }
  const ElementNode& node(int32_t i) const { return mRaw.nodes[static_cast<size_t>(i)]; }
  size_t nodeCount() const { return mRaw.nodes.size(); }
  /// The root patches (aspect-bounded, level 0), in a deterministic order.
  const std::vector<int32_t>& patches() const { return mRaw.patches; }
  /// Leaves, in node order (recomputed by collectLeaves()).
  std::vector<int32_t> collectLeaves() const;
  /// The top node of input triangle (shape, prim), or kNoNode when it has none.
  int32_t topNode(uint32_t shape, uint32_t prim) const;
  /// Degenerate input faces that were skipped, with the shape's location.
  const std::vector<Diagnostic>& diagnostics() const { return mDiagnostics; }

  /// Splits node i 4-way (midpoints); returns the first child's index. i must be a leaf.
  int32_t subdivide(int32_t i);
  /// The leaf under input triangle (shape, prim) that contains barycentrics (b1, b2);
  /// kNoNode when the triangle has no node. O(depth).
  int32_t locate(uint32_t shape, uint32_t prim, Vec2 b) const;
  /// locate() without its per-thread cache of the last leaf: the descent from the top.
  int32_t locateFromTop(uint32_t shape, uint32_t prim, Vec2 b) const;
  /// Barycentrics (b1, b2) of world point p (projected to the plane) in input
  /// triangle (shape, prim); (1/3, 1/3) when the triangle has no node.
  Vec2 baryOf(uint32_t shape, uint32_t prim, const Vec3& p) const;
  /// Barycentrics (l0, l1, l2) of q in the 2D triangle t (double precision).
  static glm::dvec3 barycentricIn(const Vec2 t[3], Vec2 q);
  /// True when edge k (corner k to corner k+1) of input triangle (shape, prim) is an
  /// edge of the input polygon: false for the diagonal shared with a coplanar neighbour
  /// of the same shape (the two triangles of a quad).
  bool polygonEdge(uint32_t shape, uint32_t prim, int k) const;
  /// The neighbour across edge k (same shape), or kNoNode / -1 when none.
  int32_t neighbourPrim(uint32_t shape, uint32_t prim, int k) const;

  /// For serialisation.
  struct Raw {
    std::vector<ElementNode> nodes;
    std::vector<int32_t> patches;
    std::vector<std::vector<int32_t>> top;
    std::vector<std::vector<int32_t>> neighbours;  ///< per shape, 3 per triangle
    std::vector<std::vector<uint8_t>> polyEdges;   ///< per shape, 3 per triangle
  };
  const Raw& raw() const { return mRaw; }
  void setRaw(Raw raw);

 private:
  int32_t addNode(const ElementNode& n);
  void splitAspect(int32_t i, float maxAspect, int depth);
  /// Meshes node i (an input triangle or a tile of one) along its contact segments `segs`
  /// (barycentrics of the input triangle; clipped to the tile below the top): a
  /// constrained triangulation when it has at most kMaxContactSegments, else 4 tiles,
  /// each meshed in turn. Returns the tiles meshed without their contact lines (too many
  /// segments at the deepest tile).
  size_t meshAlongContacts(int32_t i, const std::vector<BarySegment>& segs, float maxAspect, int depth);

  Raw mRaw;
  float mWidth = 0.0f;        ///< smallest altitude of the input triangle being split
  float mPatchLength = 0.0f;  ///< ElementMeshOptions::patchLength
  std::vector<Diagnostic> mDiagnostics;
};

}  // namespace radray
