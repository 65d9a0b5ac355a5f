#include "radiosity/element_mesh.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "radiosity/mesher_cdt.h"

namespace radray {

namespace {

/// Barycentric coordinates (l0, l1, l2) of q in the 2D triangle t (double, so thin
/// triangles deep in the hierarchy stay exact enough).
glm::dvec3 bary2(const Vec2 t[3], Vec2 q) {
  const glm::dvec2 a(t[0]), b(t[1]), c(t[2]), p(q);
  const double det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
  if (det == 0.0) return glm::dvec3(-1.0);
  const double l1 = ((p.x - a.x) * (c.y - a.y) - (c.x - a.x) * (p.y - a.y)) / det;
  const double l2 = ((b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y)) / det;
  return glm::dvec3(1.0 - l1 - l2, l1, l2);
}

/// At most this many contact segments go into one constrained triangulation (its
/// triangles become one node's children, at most 255). A triangle with more (a floor
/// under a furnished room) is first cut 4-way into tiles until each tile has no more.
constexpr size_t kMaxContactSegments = 64;
/// budgetArea: scenes with fewer faces than this have no outliers; a face over this
/// many times the 99th-percentile face area is an outlier (a ground plane of two
/// triangles running far beyond a house).
constexpr size_t kDetailMinFaces = 100;
constexpr double kDetailOutlierRatio = 100.0;
/// Tiles are cut at most this deep (a tile 1/4096 of its triangle's edge); a tile still
/// over kMaxContactSegments there is meshed without its contact lines, with a warning.
constexpr int kMaxTileDepth = 12;

/// The part of segment s (barycentrics of the input triangle) inside the triangle t (its
/// corners in the same barycentrics), by Liang-Barsky against t's three edges; false when
/// nothing of it (beyond a point) lies inside. Points within 1e-7 of an edge count as
/// inside, so a segment along a tile's edge is kept by both tiles that share it.
bool clipToTriangle(const BarySegment& s, const Vec2 t[3], BarySegment& out) {
  const glm::dvec3 la = bary2(t, s[0]), lb = bary2(t, s[1]);
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 3; ++k) {
    const double a = la[k] + 1e-7, d = lb[k] - la[k];  // a + t d >= 0
    if (d == 0.0) {
      if (a < 0.0) return false;
    } else if (d > 0.0) {
      t0 = std::max(t0, -a / d);
    } else {
      t1 = std::min(t1, -a / d);
    }
  }
  if (!(t1 > t0)) return false;
  const glm::dvec2 a(s[0]), e = glm::dvec2(s[1]) - a;
  if (glm::length(e) * (t1 - t0) < 1e-9) return false;
  out = {Vec2(a + t0 * e), Vec2(a + t1 * e)};
  return true;
}

float triArea(const Vec3& a, const Vec3& b, const Vec3& c) {
  return static_cast<float>(0.5 * glm::length(glm::cross(DVec3(b) - DVec3(a), DVec3(c) - DVec3(a))));
}

float longestEdge2(const ElementNode& n) {
  float l2 = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const Vec3 e = n.p[(k + 1) % 3] - n.p[k];
    l2 = std::max(l2, glm::dot(e, e));
  }
  return l2;
}

/// An input face radiosity can use: a finite area that float resolves at its size and a
/// unit normal (its float cross product not zero).
bool usableFace(const Vec3 p[3], float area) {
  const float longest2 = std::max({glm::dot(p[1] - p[0], p[1] - p[0]), glm::dot(p[2] - p[1], p[2] - p[1]),
                                   glm::dot(p[0] - p[2], p[0] - p[2])});
  const float cl = glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
  return area > 1e-10f * longest2 && std::isfinite(area) && cl > 0.0f && std::isfinite(cl);
}

/// longest edge^2 / (2 area): 1.15 for an equilateral triangle, grows as it thins.
float aspectOf(const ElementNode& n) {
  return n.area > 0.0f ? longestEdge2(n) / (2.0f * n.area) : std::numeric_limits<float>::infinity();
}

/// Contact-edge bits of a child: its edge j is on a contact line when both its ends lie
/// on a flagged edge k of the parent (barycentric coordinate opposite k near 0).
uint8_t inheritedContactEdges(const ElementNode& parent, const ElementNode& child) {
  if (parent.contactEdges == 0) return 0;
  glm::dvec3 l[3];
  for (int j = 0; j < 3; ++j) l[j] = bary2(parent.bary, child.bary[j]);
  uint8_t bits = 0;
  for (int j = 0; j < 3; ++j)
    for (int k = 0; k < 3; ++k) {
      if (!(parent.contactEdges & (1u << k))) continue;
      const int opp = (k + 2) % 3;
      if (std::abs(l[j][opp]) < 1e-4 && std::abs(l[(j + 1) % 3][opp]) < 1e-4)
        bits |= static_cast<uint8_t>(1u << j);
    }
  return bits;
}

}  // namespace

namespace {

/// Calls fn(shape, prim, corners, area) for every input triangle the mesh makes nodes
/// for: of a diffuse or emissive shape, and usable (usableFace).
template <typename Fn>
void forEachMeshedFace(const PreparedScene& scene, Fn&& fn) {
  for (uint32_t s = 0; s < scene.shapes.size(); ++s) {
    const PreparedShape& shape = scene.shapes[s];
    if (!scene.materials[static_cast<size_t>(shape.material)].hasDiffuse() && !shape.emissive()) continue;
    for (uint32_t t = 0; t < shape.indices.size(); ++t) {
      const UVec3 tri = shape.indices[t];
      const Vec3 p[3] = {shape.positions[tri.x], shape.positions[tri.y], shape.positions[tri.z]};
      const float a = triArea(p[0], p[1], p[2]);
      if (usableFace(p, a)) fn(s, t, p, a);
    }
  }
}

}  // namespace

double ElementMesh::meshedArea(const PreparedScene& scene) {
  double area = 0.0;
  forEachMeshedFace(scene, [&](uint32_t, uint32_t, const Vec3*, float a) { area += a; });
  return area;
}

namespace {

/// Area (m^2) of the part of triangle p inside the box [lo, hi] (Sutherland-Hodgman
/// against its six planes, in double).
double clippedArea(const Vec3 p[3], const DVec3& lo, const DVec3& hi) {
  std::vector<DVec3> poly = {DVec3(p[0]), DVec3(p[1]), DVec3(p[2])}, next;
  for (int axis = 0; axis < 3 && !poly.empty(); ++axis)
    for (int side = 0; side < 2 && !poly.empty(); ++side) {
      const double bound = side == 0 ? lo[axis] : hi[axis];
      auto inside = [&](const DVec3& q) { return side == 0 ? q[axis] >= bound : q[axis] <= bound; };
      next.clear();
      for (size_t k = 0; k < poly.size(); ++k) {
        const DVec3& a = poly[k];
        const DVec3& b = poly[(k + 1) % poly.size()];
        if (inside(a)) next.push_back(a);
        if (inside(a) != inside(b)) next.push_back(a + (b - a) * ((bound - a[axis]) / (b[axis] - a[axis])));
      }
      poly.swap(next);
    }
  DVec3 c(0.0);
  for (size_t k = 1; k + 1 < poly.size(); ++k) c += glm::cross(poly[k] - poly[0], poly[k + 1] - poly[0]);
  return 0.5 * glm::length(c);
}

}  // namespace

ElementMesh::BudgetArea ElementMesh::budgetArea(const PreparedScene& scene) {
  struct Face {
    uint32_t shape, prim;
    float area;
  };
  std::vector<Face> faces;
  BudgetArea out;
  forEachMeshedFace(scene, [&](uint32_t s, uint32_t t, const Vec3*, float a) {
    faces.push_back({s, t, a});
    out.meshed += a;
  });
  out.area = out.meshed;
  if (faces.size() < kDetailMinFaces) return out;
  // The typical large face: the 99th percentile by count.
  std::vector<float> areas(faces.size());
  for (size_t k = 0; k < faces.size(); ++k) areas[k] = faces[k].area;
  const size_t q = faces.size() * 99 / 100;
  std::nth_element(areas.begin(), areas.begin() + static_cast<std::ptrdiff_t>(q), areas.end());
  const double outlier = kDetailOutlierRatio * double(areas[q]);
  auto corner = [&](const Face& f, int k) {
    return scene.shapes[f.shape].positions[scene.shapes[f.shape].indices[f.prim][k]];
  };
  DVec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const Face& f : faces)
    if (f.area <= outlier)
      for (int k = 0; k < 3; ++k)
        lo = glm::min(lo, DVec3(corner(f, k))), hi = glm::max(hi, DVec3(corner(f, k)));
  // The outliers' corners near the detail (a room's walls around its furniture) widen it.
  const double reach = 0.5 * glm::length(hi - lo);
  DVec3 lo2 = lo, hi2 = hi;
  for (const Face& f : faces)
    if (f.area > outlier) {
      ++out.outliers;
      for (int k = 0; k < 3; ++k) {
        const DVec3 c(corner(f, k));
        const DVec3 d = glm::max(glm::max(lo - c, c - hi), DVec3(0.0));
        if (glm::length(d) <= reach) lo2 = glm::min(lo2, c), hi2 = glm::max(hi2, c);
      }
    }
  if (out.outliers == 0) return out;
  const DVec3 margin(0.05 * glm::length(hi2 - lo2));
  out.lo = Vec3(lo2 - margin);
  out.hi = Vec3(hi2 + margin);
  out.outlierArea = outlier;
  out.area = 0.0;
  for (const Face& f : faces) {
    const Vec3 p[3] = {corner(f, 0), corner(f, 1), corner(f, 2)};
    out.area += out.counted(p, f.area);
  }
  return out;
}

double ElementMesh::BudgetArea::counted(const Vec3 p[3], double a) const {
  return a > outlierArea ? clippedArea(p, DVec3(lo), DVec3(hi)) : a;
}

ElementMesh::ElementMesh(const PreparedScene& scene, const ElementMeshOptions& options) {
  mPatchLength = static_cast<float>(std::max(0.0, options.patchLength));
  const size_t ns = scene.shapes.size();
  mRaw.top.resize(ns);
  mRaw.neighbours.resize(ns);
  mRaw.polyEdges.resize(ns);
  std::vector<std::vector<std::vector<BarySegment>>> contacts;
  if (options.contactConstraints) {
    std::vector<bool> wanted(ns);
    for (uint32_t s = 0; s < ns; ++s)
      wanted[s] = scene.materials[static_cast<size_t>(scene.shapes[s].material)].hasDiffuse() ||
                  scene.shapes[s].emissive();
    contacts = findContactSegments(scene, wanted);
  }
  if (options.shadowConstraints) {
    std::vector<bool> wanted(ns);
    for (uint32_t s = 0; s < ns; ++s)
      wanted[s] = scene.materials[static_cast<size_t>(scene.shapes[s].material)].hasDiffuse() ||
                  scene.shapes[s].emissive();
    const auto shadows = findShadowSegments(scene, wanted);
    if (contacts.size() < ns) contacts.resize(ns);
    for (uint32_t s = 0; s < ns; ++s) {
      if (shadows[s].empty()) continue;
      if (contacts[s].size() < shadows[s].size()) contacts[s].resize(shadows[s].size());
      for (size_t t = 0; t < shadows[s].size(); ++t)
        if (contacts[s][t].size() + shadows[s][t].size() <= kMaxContactSegments)
          contacts[s][t].insert(contacts[s][t].end(), shadows[s][t].begin(), shadows[s][t].end());
    }
  }
  for (uint32_t s = 0; s < ns; ++s) {
    const PreparedShape& shape = scene.shapes[s];
    const Material& mat = scene.materials[static_cast<size_t>(shape.material)];
    if (!mat.hasDiffuse() && !shape.emissive()) continue;  // not part of the radiosity solve
    const size_t nt = shape.indices.size();
    mRaw.top[s].assign(nt, kNoNode);
    // Edge adjacency by vertex index, for input-polygon edges (a quad's diagonal is not one).
    std::map<std::pair<uint32_t, uint32_t>, std::pair<uint32_t, int>> edges;
    mRaw.neighbours[s].assign(nt * 3, -1);
    mRaw.polyEdges[s].assign(nt * 3, 1);
    std::vector<Vec3> normals(nt, Vec3(0.0f));
    for (uint32_t t = 0; t < nt; ++t) {
      const UVec3 tri = shape.indices[t];
      const Vec3 c = glm::cross(shape.positions[tri.y] - shape.positions[tri.x],
                                shape.positions[tri.z] - shape.positions[tri.x]);
      const float cl = glm::length(c);
      if (cl > 0.0f && std::isfinite(cl)) normals[t] = c / cl;
      for (int k = 0; k < 3; ++k) {
        const uint32_t a = tri[k], b = tri[(k + 1) % 3];
        const auto key = std::make_pair(std::min(a, b), std::max(a, b));
        auto it = edges.find(key);
        if (it == edges.end()) {
          edges.emplace(key, std::make_pair(t, k));
        } else {
          const auto [u, ku] = it->second;
          mRaw.neighbours[s][t * 3 + k] = static_cast<int32_t>(u);
          mRaw.neighbours[s][u * 3 + ku] = static_cast<int32_t>(t);
          if (glm::dot(normals[t], normals[u]) > 1.0f - 1e-5f) {
            mRaw.polyEdges[s][t * 3 + k] = 0;
            mRaw.polyEdges[s][u * 3 + ku] = 0;
          }
        }
      }
    }
    for (uint32_t t = 0; t < nt; ++t) {
      const UVec3 tri = shape.indices[t];
      ElementNode n;
      n.shape = s;
      n.prim = t;
      n.bary[0] = Vec2(0.0f, 0.0f);
      n.bary[1] = Vec2(1.0f, 0.0f);
      n.bary[2] = Vec2(0.0f, 1.0f);
      for (int k = 0; k < 3; ++k) n.p[k] = shape.positions[tri[k]];
      n.area = triArea(n.p[0], n.p[1], n.p[2]);
      // Zero area in float, or below what float can resolve at this size: no usable normal.
      if (!usableFace(n.p, n.area)) {
        mDiagnostics.push_back({shape.loc, "shape '" + shape.id + "' triangle " + std::to_string(t) +
                                               ": degenerate (zero-area) face skipped by radiosity"});
        continue;
      }
      n.n = normals[t];
      const int32_t id = addNode(n);
      mRaw.top[s][t] = id;
      if (s < contacts.size() && t < contacts[s].size() && !contacts[s][t].empty()) {
        const size_t unmeshed = meshAlongContacts(id, contacts[s][t], options.maxAspect, 0);
        if (unmeshed > 0)
          mDiagnostics.push_back(
              {shape.loc, "shape '" + shape.id + "' triangle " + std::to_string(t) + ": " +
                              std::to_string(contacts[s][t].size()) +
                              " contact segments: " + std::to_string(unmeshed) + " tiles of 1/" +
                              std::to_string(1 << kMaxTileDepth) + " its size still hold over " +
                              std::to_string(kMaxContactSegments) + " and are meshed without contact lines"});
        continue;
      }
      splitAspect(id, options.maxAspect, 0);
    }
  }
  // Uniform subdivision of the patches down to maxElementArea.
  if (options.maxElementArea > 0.0) {
    std::vector<int32_t> stack(mRaw.patches.rbegin(), mRaw.patches.rend());
    while (!stack.empty()) {
      const int32_t i = stack.back();
      stack.pop_back();
      if (mRaw.nodes[i].area <= options.maxElementArea || mRaw.nodes[i].level >= options.maxLevel) continue;
      const int32_t c = subdivide(i);
      for (int k = 3; k >= 0; --k) stack.push_back(c + k);
    }
  }
}

size_t ElementMesh::meshAlongContacts(int32_t id, const std::vector<BarySegment>& segs, float maxAspect,
                                      int depth) {
  const ElementNode n = mRaw.nodes[id];
  // The node's own contact segments, in the input triangle's barycentrics.
  std::vector<BarySegment> mine;
  if (depth == 0) {
    mine = segs;
  } else {
    for (const BarySegment& g : segs) {
      BarySegment c;
      if (clipToTriangle(g, n.bary, c)) mine.push_back(c);
    }
  }
  if (mine.empty()) {
    splitAspect(id, maxAspect, 0);
    return 0;
  }
  if (mine.size() <= kMaxContactSegments) {
    // The tile's segments in its own barycentrics, for the constrained triangulation.
    std::vector<BarySegment> local(mine.size());
    for (size_t k = 0; k < mine.size(); ++k)
      for (int e = 0; e < 2; ++e) {
        const glm::dvec3 l = bary2(n.bary, mine[k][e]);
        local[k][e] = Vec2(static_cast<float>(l.y), static_cast<float>(l.z));
      }
    mRaw.nodes[id].contactEdges =
        edgesOnSegments({Vec2(0.0f, 0.0f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f)}, local);
    const auto tris = triangulateWithConstraints(n.p, local);
    if (tris.size() <= 1) {
      splitAspect(id, maxAspect, 0);
      return 0;
    }
    if (tris.size() <= 255) {
      // Contact lines: the constrained triangulation's triangles, then the aspect bound.
      const int32_t first = static_cast<int32_t>(mRaw.nodes.size());
      const DVec3 a(n.p[0]), e1 = DVec3(n.p[1]) - a, e2 = DVec3(n.p[2]) - a;
      const glm::dvec2 b0(n.bary[0]), f1 = glm::dvec2(n.bary[1]) - b0, f2 = glm::dvec2(n.bary[2]) - b0;
      for (const auto& tri : tris) {
        ElementNode ch = n;
        ch.parent = id;
        for (int k = 0; k < 3; ++k) {
          ch.bary[k] = Vec2(b0 + double(tri[k].x) * f1 + double(tri[k].y) * f2);
          ch.p[k] = Vec3(a + double(tri[k].x) * e1 + double(tri[k].y) * e2);
        }
        ch.area = triArea(ch.p[0], ch.p[1], ch.p[2]);
        ch.contactEdges = edgesOnSegments(tri, local);
        addNode(ch);
      }
      mRaw.nodes[id].firstChild = first;
      mRaw.nodes[id].childCount = static_cast<uint8_t>(tris.size());
      // The size bound of the aspect split is the input triangle's width, not the
      // child's: a CDT sliver (a contact line passing near a corner) is accepted as a
      // patch when short, instead of being split into ever thinner needles.
      for (int32_t c = 0; c < static_cast<int32_t>(tris.size()); ++c) {
        mWidth = 2.0f * n.area / std::sqrt(longestEdge2(n));
        splitAspect(first + c, maxAspect, 1);
      }
      return 0;
    }
  }
  if (depth >= kMaxTileDepth) {
    mRaw.nodes[id].contactEdges = 0;  // not meshed along the contact lines: nothing to keep apart
    splitAspect(id, maxAspect, 0);
    return 1;
  }
  // Too many segments for one triangulation: cut the tile 4-way (midpoints) and mesh
  // each quarter along the segments that cross it. The quarters stay above the patches
  // (level 0, not patches): they are tiles of the input triangle, as the CDT's are.
  // The tiles inherit their edges' contact bits from the triangle's (subdivide); a
  // tile's own come from its triangulation.
  if (depth == 0)
    mRaw.nodes[id].contactEdges =
        edgesOnSegments({Vec2(0.0f, 0.0f), Vec2(1.0f, 0.0f), Vec2(0.0f, 1.0f)}, mine);
  const int32_t first = subdivide(id);
  for (int c = 0; c < 4; ++c) mRaw.nodes[first + c].level = 0;
  size_t unmeshed = 0;
  for (int c = 0; c < 4; ++c) unmeshed += meshAlongContacts(first + c, mine, maxAspect, depth + 1);
  return unmeshed;
}

int32_t ElementMesh::addNode(const ElementNode& n) {
  mRaw.nodes.push_back(n);
  return static_cast<int32_t>(mRaw.nodes.size()) - 1;
}

void ElementMesh::splitAspect(int32_t i, float maxAspect, int depth) {
  const ElementNode n = mRaw.nodes[i];
  // The input triangle's width (smallest altitude). A needle's sharp corner survives any
  // triangulation (a piece at that corner keeps aspect >= 1 / sin(angle)), so the last
  // piece at such a corner is bounded in size instead: no longer than twice the width.
  if (depth == 0) mWidth = 2.0f * n.area / std::sqrt(longestEdge2(n));
  // A piece no longer than the patch length is a patch however thin (the solver's finest
  // element is about that long; the clusters carry what is finer). 1.5: the two triangles
  // of a trapezoid cut that long have a diagonal a little longer.
  const float floor2 = 2.25f * mPatchLength * mPatchLength;
  if (aspectOf(n) <= maxAspect || longestEdge2(n) <= std::max(4.0f * mWidth * mWidth, floor2) ||
      depth >= 200) {
    mRaw.nodes[i].isPatch = true;
    mRaw.patches.push_back(i);
    return;
  }
  float len2[3];
  for (int e = 0; e < 3; ++e) len2[e] = glm::dot(n.p[(e + 1) % 3] - n.p[e], n.p[(e + 1) % 3] - n.p[e]);
  const int kl = static_cast<int>(std::max_element(len2, len2 + 3) - len2);
  const int ks = static_cast<int>(std::min_element(len2, len2 + 3) - len2);
  auto child = [&](const int c[3], const Vec3 cp[3], const Vec2 cb[3]) {
    ElementNode ch = n;
    ch.parent = i;
    ch.firstChild = kNoNode;
    ch.childCount = 0;
    for (int k = 0; k < 3; ++k) ch.p[k] = cp[c[k]], ch.bary[k] = cb[c[k]];
    ch.area = triArea(ch.p[0], ch.p[1], ch.p[2]);
    ch.contactEdges = inheritedContactEdges(n, ch);
    return ch;
  };
  // Largest angle, opposite the longest edge: cos = (a^2 + b^2 - c^2) / (2ab).
  const int o = (kl + 2) % 3;  // vertex opposite the longest edge
  const float a2 = len2[(kl + 1) % 3], b2 = len2[(kl + 2) % 3];
  const float cosMax = (a2 + b2 - len2[kl]) / (2.0f * std::sqrt(a2 * b2));
  std::vector<ElementNode> kids;
  if (cosMax < -0.5f) {
    // A cap (angle > 120 degrees): split the long edge at the foot of the altitude from
    // the obtuse corner, into two needles.
    const int k0 = kl, k1 = (kl + 1) % 3;
    const Vec3 e = n.p[k1] - n.p[k0];
    const float t = glm::clamp(glm::dot(n.p[o] - n.p[k0], e) / glm::dot(e, e), 0.25f, 0.75f);
    const Vec3 cp[4] = {n.p[k0], n.p[k1], n.p[o], n.p[k0] + t * e};
    const Vec2 cb[4] = {n.bary[k0], n.bary[k1], n.bary[o], n.bary[k0] + t * (n.bary[k1] - n.bary[k0])};
    const int c0[3] = {0, 3, 2}, c1[3] = {3, 1, 2};
    kids.push_back(child(c0, cp, cb));
    kids.push_back(child(c1, cp, cb));
  } else {
    // A needle: cut a trapezoid as long as the short edge is wide (or the patch length,
    // if longer) off the short end (two well-shaped triangles, or two patch-length
    // slivers) and keep the rest, a similar smaller needle.
    const int p = ks, q = (ks + 1) % 3, r = (ks + 2) % 3;
    const Vec3 mid = 0.5f * (n.p[p] + n.p[q]);
    const float h = glm::length(n.p[r] - mid);
    const float t = std::min(0.5f, std::max(std::sqrt(len2[ks]), mPatchLength) / h);
    const Vec3 cp[5] = {n.p[p], n.p[q], n.p[r], n.p[p] + t * (n.p[r] - n.p[p]),
                        n.p[q] + t * (n.p[r] - n.p[q])};
    const Vec2 cb[5] = {n.bary[p], n.bary[q], n.bary[r], n.bary[p] + t * (n.bary[r] - n.bary[p]),
                        n.bary[q] + t * (n.bary[r] - n.bary[q])};
    const int c0[3] = {0, 1, 4}, c1[3] = {0, 4, 3}, c2[3] = {3, 4, 2};  // p q q', p q' p', p' q' r
    kids.push_back(child(c0, cp, cb));
    kids.push_back(child(c1, cp, cb));
    kids.push_back(child(c2, cp, cb));
  }
  const int32_t first = static_cast<int32_t>(mRaw.nodes.size());
  for (const ElementNode& k : kids) addNode(k);
  mRaw.nodes[i].firstChild = first;
  mRaw.nodes[i].childCount = static_cast<uint8_t>(kids.size());
  for (int32_t c = 0; c < static_cast<int32_t>(kids.size()); ++c)
    splitAspect(first + c, maxAspect, depth + 1);
}

// Midpoint subdivision: which of a child's edges lie on the parent's edge of the same
// index (child 0 {p0, m01, m20}: edges 0 and 2; child 1 {m01, p1, m12}: 0 and 1; child 2
// {m20, m12, p2}: 1 and 2; the middle child: none).
constexpr uint8_t kEdgesOnParent[4] = {0b101, 0b011, 0b110, 0};

int32_t ElementMesh::subdivide(int32_t i) {
  const ElementNode n = mRaw.nodes[i];
  const Vec3 m01 = 0.5f * (n.p[0] + n.p[1]), m12 = 0.5f * (n.p[1] + n.p[2]), m20 = 0.5f * (n.p[2] + n.p[0]);
  const Vec2 b01 = 0.5f * (n.bary[0] + n.bary[1]), b12 = 0.5f * (n.bary[1] + n.bary[2]),
             b20 = 0.5f * (n.bary[2] + n.bary[0]);
  const Vec3 cp[4][3] = {{n.p[0], m01, m20}, {m01, n.p[1], m12}, {m20, m12, n.p[2]}, {m01, m12, m20}};
  const Vec2 cb[4][3] = {
      {n.bary[0], b01, b20}, {b01, n.bary[1], b12}, {b20, b12, n.bary[2]}, {b01, b12, b20}};
  const int32_t first = static_cast<int32_t>(mRaw.nodes.size());
  for (int c = 0; c < 4; ++c) {
    ElementNode ch = n;
    ch.parent = i;
    ch.firstChild = kNoNode;
    ch.childCount = 0;
    ch.isPatch = false;
    ch.level = static_cast<uint8_t>(n.level + 1);
    for (int k = 0; k < 3; ++k) ch.p[k] = cp[c][k], ch.bary[k] = cb[c][k];
    ch.area = 0.25f * n.area;  // exact for midpoint subdivision
    ch.contactEdges = static_cast<uint8_t>(n.contactEdges & kEdgesOnParent[c]);
    mRaw.nodes.push_back(ch);
  }
  mRaw.nodes[i].firstChild = first;
  mRaw.nodes[i].childCount = 4;
  return first;
}

std::vector<int32_t> ElementMesh::collectLeaves() const {
  std::vector<int32_t> out;
  std::vector<int32_t> stack;
  for (auto it = mRaw.patches.rbegin(); it != mRaw.patches.rend(); ++it) {
    stack.push_back(*it);
    while (!stack.empty()) {
      const int32_t i = stack.back();
      stack.pop_back();
      const ElementNode& n = mRaw.nodes[i];
      if (n.leaf()) {
        out.push_back(i);
        continue;
      }
      for (int c = n.childCount - 1; c >= 0; --c) stack.push_back(n.firstChild + c);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

int32_t ElementMesh::topNode(uint32_t shape, uint32_t prim) const {
  if (shape >= mRaw.top.size() || prim >= mRaw.top[shape].size()) return kNoNode;
  return mRaw.top[shape][prim];
}

int32_t ElementMesh::locate(uint32_t shape, uint32_t prim, Vec2 b) const {
  // Camera rays are coherent: a thread's next lookup is mostly in one of the last few
  // leaves it found (a pixel's samples, jittered over the filter, fall in a few). A
  // leaf that holds b strictly inside (by a margin far above rounding) is the one the
  // descent below finds (leaves partition their input triangle), so the cache never
  // changes a result; it spares the descent, whose contact-line CDT patches are linear
  // scans over up to 255 children (20 % of a window-room view with one cached leaf,
  // 2026-12-18; four took a 4-spp window-room view from 0.18 s to 0.16 s on one
  // thread, 2026-12-21). The mesh's address and node count guard against another mesh
  // (a freed one's address reused: the leaf must still be a leaf of this mesh's shape
  // and triangle holding b).
  constexpr int kCached = 4;
  struct Last {
    const ElementMesh* mesh = nullptr;
    size_t nodes = 0;
    int32_t leaf[kCached] = {kNoNode, kNoNode, kNoNode, kNoNode};
    int next = 0;
  };
  thread_local Last last;
  if (last.mesh == this && last.nodes == mRaw.nodes.size()) {
    for (int k = 0; k < kCached; ++k) {
      const int32_t c = last.leaf[k];
      if (c == kNoNode) continue;
      const ElementNode& n = mRaw.nodes[static_cast<size_t>(c)];
      if (n.shape != shape || n.prim != prim || !n.leaf()) continue;
      const glm::dvec3 l = bary2(n.bary, b);
      if (std::min({l.x, l.y, l.z}) > 1e-9) return c;
    }
  } else {
    last = Last{};
    last.mesh = this;
    last.nodes = mRaw.nodes.size();
  }
  const int32_t found = locateFromTop(shape, prim, b);
  last.leaf[last.next] = found;
  last.next = (last.next + 1) % kCached;
  return found;
}

int32_t ElementMesh::locateFromTop(uint32_t shape, uint32_t prim, Vec2 b) const {
  int32_t i = topNode(shape, prim);
  if (i == kNoNode) return kNoNode;
  while (!mRaw.nodes[i].leaf()) {
    const ElementNode& n = mRaw.nodes[i];
    int32_t best = n.firstChild;
    double bestMin = -std::numeric_limits<double>::infinity();
    for (int c = 0; c < n.childCount; ++c) {
      const glm::dvec3 l = bary2(mRaw.nodes[n.firstChild + c].bary, b);
      const double m = std::min({l.x, l.y, l.z});
      if (m > bestMin) bestMin = m, best = n.firstChild + c;
      if (m >= 0.0) break;  // inside (or on the edge of) this child: no other contains it more
    }
    i = best;
  }
  return i;
}

glm::dvec3 ElementMesh::barycentricIn(const Vec2 t[3], Vec2 q) { return bary2(t, q); }

Vec2 ElementMesh::baryOf(uint32_t shape, uint32_t prim, const Vec3& p) const {
  const int32_t top = topNode(shape, prim);
  if (top == kNoNode) return Vec2(1.0f / 3.0f);
  const ElementNode& n = mRaw.nodes[top];  // an input triangle: its corners are the vertices
  const DVec3 a(n.p[0]), e1 = DVec3(n.p[1]) - a, e2 = DVec3(n.p[2]) - a;
  const DVec3 d = DVec3(p) - a;
  // Least squares in the triangle's plane: [e1 e2] (b1 b2)^T = d.
  const double a11 = glm::dot(e1, e1), a12 = glm::dot(e1, e2), a22 = glm::dot(e2, e2);
  const double r1 = glm::dot(e1, d), r2 = glm::dot(e2, d);
  const double det = a11 * a22 - a12 * a12;
  if (!(det > 0.0)) return Vec2(1.0f / 3.0f);
  return Vec2(static_cast<float>((a22 * r1 - a12 * r2) / det),
              static_cast<float>((a11 * r2 - a12 * r1) / det));
}

bool ElementMesh::polygonEdge(uint32_t shape, uint32_t prim, int k) const {
  if (shape >= mRaw.polyEdges.size() || prim * 3 + k >= mRaw.polyEdges[shape].size()) return true;
  return mRaw.polyEdges[shape][prim * 3 + k] != 0;
}

int32_t ElementMesh::neighbourPrim(uint32_t shape, uint32_t prim, int k) const {
  if (shape >= mRaw.neighbours.size() || prim * 3 + k >= mRaw.neighbours[shape].size()) return -1;
  return mRaw.neighbours[shape][prim * 3 + k];
}

void ElementMesh::setRaw(Raw raw) { mRaw = std::move(raw); }

}  // namespace radray
