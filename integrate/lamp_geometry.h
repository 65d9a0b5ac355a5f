// The geometry kernel of the hybrid's lamp visibility (integrate/lamp_visibility.h):
// Lambert's polygon formula, shafts between an element and a lamp and the separating-axis
// test of blockers against them, convex clipping in 3D and in a lamp's plane, closed
// shapes. Double precision throughout. The classification that uses them is
// lamp_visibility.cpp's.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "core/math.h"
#include "radiosity/element_mesh.h"
#include "raytrace/prepared_scene.h"

namespace radray {

/// A triangle that may come between an element and a lamp (world space, double).
struct BlockerTriangle {
  std::array<DVec3, 3> v;
  /// Its shape is closed (every edge shared by two of its triangles, wound oppositely; at
  /// most 4096 triangles) and the element lies outside it: a segment between two points
  /// outside it that crosses it enters through a triangle facing the point (with either
  /// consistent winding, one facing each end), so the triangles facing away from a
  /// point can be left out there.
  bool closed = false;  ///< and the element's points lie outside it
  uint32_t shape = 0;
  bool operator==(const BlockerTriangle& o) const { return v == o.v; }
};

/// Lambert's polygon formula: the signed sum over the edges of the polygon `p` (n points,
/// planar, convex or not) of theta_i (n . gamma_i), gamma_i the unit normal of the plane
/// through x and the edge, theta_i the edge's angle at x. The irradiance from a polygon
/// of radiance L_e wholly above n's plane is L_e / 2 times its absolute value. Double.
double lambertPolygonSum(const DVec3& x, const DVec3& n, const DVec3* p, size_t count);
/// atan2(s, c) for s >= 0, to within 5e-16 of std::atan2 and about 2.7 times cheaper.
double atan2NonNegative(double s, double c);

/// The shaft and clipping kernel: the classification's building blocks.
namespace lamp_geometry {

/// A plane: m . p - d, negative inside.
struct Plane {
  DVec3 m;  // no initialisers: exactIrradiance keeps an array of them per call
  double d;
  double at(const DVec3& p) const { return glm::dot(m, p) - d; }
};

/// One shaft: its faces, the slab occluders are clipped to, and a sphere around it.
struct Shaft {
  std::vector<Plane> faces;
  Plane clipElement;  ///< the element's plane, negative on the lamp's side
  Plane clipLamp;     ///< the lamp's plane, negative on the element's side
  bool hasLampPlane = false;
  std::vector<DVec3> hull;   ///< the element's and the lamp's vertices
  std::vector<DVec3> edges;  ///< directions of every edge the hull may have: the element's, the lamp's, and
                             ///< element vertex to lamp vertex
  DVec3 centre{0.0};
  double radius = 0.0;
  double tol = 0.0;  ///< 1e-6 of the shaft's size
};

/// The lamp as the shaft sees it: points of its hull and the edges between them.
struct LampShape {
  std::vector<DVec3> points;
  std::vector<std::pair<DVec3, DVec3>> edges;
  bool hasPlane = false;
  DVec3 normal{0.0};
  double offset = 0.0;
  bool twoSided = false;
  uint32_t shape = kInvalidId;             ///< its own triangles are never occluders
  std::vector<std::array<DVec3, 3>> tris;  ///< a flat lamp's triangles
};

using DVec2 = glm::dvec2;

inline double cross2(const DVec2& a, const DVec2& b) { return a.x * b.y - a.y * b.x; }

/// A convex polygon of at most N corners, on the stack; `bad` once a corner did not fit
/// (the caller then samples the lamp).
template <class V, int N>
struct SmallPoly {
  V p[N];
  int n = 0;
  bool bad = false;
  void push(const V& v) {
    if (n < N)
      p[n++] = v;
    else
      bad = true;
  }
  /// Copies only the corners in use (a whole-object copy moves all N).
  void assign(const SmallPoly& o) {
    n = o.n;
    bad = o.bad;
    std::copy(o.p, o.p + o.n, p);
  }
};
using Poly3 = SmallPoly<DVec3, 16>;
using Poly2 = SmallPoly<DVec2, 32>;

/// Keeps the part of `in` with m . p - d < -tol (Sutherland-Hodgman, one plane).
inline void clip3(const Poly3& in, const Plane& pl, Poly3& out, double tol = 0.0) {
  out.n = 0;
  out.bad = in.bad;
  for (int i = 0; i < in.n; ++i) {
    const DVec3& a = in.p[i];
    const DVec3& b = in.p[i + 1 < in.n ? i + 1 : 0];
    const double sa = pl.at(a) + tol, sb = pl.at(b) + tol;
    if (sa < 0.0) out.push(a);
    if ((sa < 0.0) != (sb < 0.0)) out.push(a + (b - a) * (sa / (sa - sb)));
  }
}

/// Keeps the part of `in` where sign * cross(b - a, p - a) >= 0.
inline void clip2(const Poly2& in, const DVec2& a, const DVec2& b, double sign, Poly2& out) {
  out.n = 0;
  out.bad = in.bad;
  const DVec2 e = b - a;
  for (int i = 0; i < in.n; ++i) {
    const DVec2& p = in.p[i];
    const DVec2& q = in.p[i + 1 < in.n ? i + 1 : 0];
    const double sp = sign * cross2(e, p - a), sq = sign * cross2(e, q - a);
    if (sp >= 0.0) out.push(p);
    if ((sp >= 0.0) != (sq >= 0.0)) out.push(p + (q - p) * (sp / (sp - sq)));
  }
}

inline double area2(const Poly2& p) {
  double a = 0.0;
  for (int i = 0; i < p.n; ++i) a += cross2(p.p[i], p.p[i + 1 < p.n ? i + 1 : 0]);
  return a;
}

/// The visible pieces of a lamp at one point (per thread, reused).
struct PieceList {
  static constexpr int kCapacity = 64;
  Poly2 v[kCapacity];
  int n = 0;
  bool full = false;
  Poly2* add() {
    if (n == kCapacity) {
      full = true;
      return nullptr;
    }
    return &v[n++];
  }
};

/// What of a lamp lies strictly on one side of an element's plane (lampOnSide).
enum class LampPart : uint8_t {
  None,     ///< nothing (or the element is behind a one-sided lamp)
  Unknown,  ///< the element straddles the lamp's plane (or lies on it), or only some of a point set is there
  Some,     ///< some of it: the part is known
};

/// What of the lamp lies on side `sign` (+1 front, -1 back) of the element's plane, as
/// the shaft sees it: the lamp's triangles clipped to that half-space (a point lamp's
/// position, or the directional lamp's prism end, kept or not), set in `out` when the
/// result is Some. `tol`: how far inside the half-space a point must be.
LampPart lampOnSide(const ElementNode& el, const LampShape& lamp, double sign, double tol, LampShape& out);

/// The shaft from side `sign` (+1 front, -1 back) of element `el` to `lamp` (its part on
/// that side, lampOnSide): the hull's supporting planes, the slab between the element's
/// and the lamp's planes (`elementSideOfLamp`: the element is on the lamp's normal side),
/// a bounding sphere, and a tolerance of 1e-6 of its size (at most 1e-3 of the element's width).
Shaft makeShaft(const ElementNode& el, const LampShape& lamp, double sign, bool elementSideOfLamp);

/// The triangles that meet the shaft (clipped to its slab), tested against `candidates`
/// (a parent's blockers) or else everything the BVH finds near it. False when there are
/// more than `maxBlockers` of them, or more than `maxCandidates` candidates to test.
bool collectBlockers(const PreparedScene& scene, const std::vector<uint8_t>& closedShape, const Shaft& s,
                     const LampShape& lamp, const std::vector<BlockerTriangle>* candidates,
                     size_t maxCandidates, size_t maxBlockers, std::vector<BlockerTriangle>& out,
                     uint64_t& tests);

/// P minus the convex counter-clockwise polygon T, as convex pieces added to `out`: the
/// part of P outside T's first edge, then of the rest outside its second, ...
void subtractConvex(const Poly2& P, const Poly2& T, double minArea2, PieceList& out, Poly2& restA,
                    Poly2& restB);

/// Every edge (by its corners' positions: vertices split for normals or uvs still meet)
/// shared by exactly two triangles, which run it in opposite directions. Shapes of more
/// than 4096 triangles are not looked at (false): insideClosed tests them one by one.
bool isClosed(const PreparedShape& s);

/// Whether the segment a-b crosses triangle t strictly inside both (1e-9 of the way
/// from either end, and of t's edges): conservative at the edges.
bool segmentCrossesInside(const DVec3& a, const DVec3& b, const BlockerTriangle& t);

/// Whether q lies inside closed shape s: the parity of a ray's crossings of its
/// triangles (the direction is generic, so edges are not grazed).
bool insideClosed(const PreparedShape& s, const DVec3& q);

/// The convex hull of 2D points, counter-clockwise (Andrew's monotone chain); indices.
std::vector<size_t> convexHull2(const std::vector<DVec2>& pts);

}  // namespace lamp_geometry
}  // namespace radray
