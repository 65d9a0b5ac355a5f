// The constrained mesher: boundaries that must be meshed exactly (contact lines where
// other shapes meet a surface) go in as constraints of a constrained Delaunay
// triangulation (CGAL) of the input triangle, so no element straddles them. The
// interface is CGAL-free; mesher_cdt.cpp is the only file that includes CGAL.
#pragma once

#include <array>
#include <vector>

#include "raytrace/prepared_scene.h"

namespace radray {

/// A segment in the barycentric (b1, b2) space of an input triangle.
using BarySegment = std::array<Vec2, 2>;

/// A corner within this fraction of the smaller triangle's longest edge from the other's
/// plane counts as on it (findContactSegments): exports leave faces that are meant to
/// meet a few millimetres apart (the classroom's ceiling tiles, 1.82 m triangles, end
/// 5 mm short of its walls), and a seam that is not meshed lets an element straddle it.
constexpr float kContactSeam = 5e-3f;

/// A face of another shape parallel to a plane within kNearCos (15 degrees) and within
/// kNearGap of its own longest edge from it hovers near the plane: its outline projected
/// onto the plane is a contact line (findContactSegments).
constexpr float kNearGap = 0.1f;
constexpr float kNearCos = 0.9659f;

/// For every input triangle of every shape in `wanted` (wanted[s] true), the contact
/// segments: where a triangle of another shape, or a triangle of its own shape that
/// shares no corner with it, meets its plane (an edge lying in it or within
/// kContactSeam of it, or a triangle crossing it), clipped to the triangle, and the
/// projected outline of another shape's faces hovering near it (kNearGap). Coplanar triangles add nothing
/// themselves: a closed object's contact polygon is bounded by its side faces, which
/// meet the plane along the polygon's edges. Segments along the triangle's own edges
/// are kept (they split the edge where the contact ends, and mark it as a contact line
/// for the display's vertex values). Result: [shape][prim] -> segments.
std::vector<std::vector<std::vector<BarySegment>>> findContactSegments(const PreparedScene& scene,
                                                                       const std::vector<bool>& wanted);

/// For every input triangle of every shape in `wanted`, the shadow boundaries of sharp
/// lamps (point, spot, directional): each silhouette edge of another shape's mesh as seen
/// from the lamp (a boundary edge, or an edge between a face turned to the lamp and one
/// turned away), the part of it between the lamp and the triangle's plane projected from
/// the lamp onto that plane and clipped to the triangle. Occlusion by third objects is
/// not tested (an extra constraint only refines the mesh). Skipped, returning nothing,
/// when receiver triangles x silhouette edges exceed `maxWork`. Result as for
/// findContactSegments.
std::vector<std::vector<std::vector<BarySegment>>> findShadowSegments(const PreparedScene& scene,
                                                                      const std::vector<bool>& wanted,
                                                                      double maxWork = 2e7);

/// Constrained Delaunay triangulation (CGAL::Constrained_Delaunay_triangulation_2 in the
/// triangle's own plane) of the triangle p[0..2] with its edges and `segments` as
/// constraints. Returns the triangles as (b1, b2) corners, counter-clockwise in
/// barycentric space like the input triangle; triangles below 1e-10 of the input's area
/// (rounding slivers along its edges) are dropped. One triangle back: nothing to split.
std::vector<std::array<Vec2, 3>> triangulateWithConstraints(const Vec3 p[3],
                                                            const std::vector<BarySegment>& segments);

/// Bit k set when edge k (corner k to k+1) of the barycentric triangle `t` lies on one
/// of `segments` (both ends within `tol`, in barycentric units, of the same segment).
uint8_t edgesOnSegments(const std::array<Vec2, 3>& t, const std::vector<BarySegment>& segments,
                        float tol = 1e-5f);

}  // namespace radray
