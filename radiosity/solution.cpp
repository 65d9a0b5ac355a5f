#include "radiosity/solution.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <unordered_map>

#include "raytrace/sampler.h"

namespace radray {

namespace {

uint64_t bitsOf(float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  return u;
}

float pointSegmentDistance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const float l2 = glm::dot(ab, ab);
  const float t = l2 > 0.0f ? glm::clamp(glm::dot(p - a, ab) / l2, 0.0f, 1.0f) : 0.0f;
  return glm::length(p - (a + t * ab));
}

}  // namespace

void SceneHasher::add(uint64_t v) { h = hashCombine(h, v); }
void SceneHasher::add(float f) { add(bitsOf(f)); }

void hashShapes(SceneHasher& h, const PreparedScene& scene, ShapeEmission emission) {
  h.add(static_cast<uint64_t>(scene.shapes.size()));
  for (const PreparedShape& s : scene.shapes) {
    h.add(static_cast<uint64_t>(s.positions.size()));
    for (const Vec3& p : s.positions) h.add(p);
    h.add(static_cast<uint64_t>(s.indices.size()));
    for (const UVec3& t : s.indices) h.add((uint64_t(t.x) << 42) ^ (uint64_t(t.y) << 21) ^ t.z);
    if (emission == ShapeEmission::Radiance) {
      h.add(s.emission);
    } else {
      h.add(static_cast<uint64_t>(s.emissive())), h.add(static_cast<uint64_t>(s.emissionMap + 1));
    }
    h.add(static_cast<uint64_t>(s.emitTwoSided));
    const Material& m = scene.materials[static_cast<size_t>(s.material)];
    h.add(m.kd), h.add(m.ks), h.add(m.ns), h.add(m.kr), h.add(m.metalTint);
    h.add(static_cast<uint64_t>(m.twoSided));
    if (m.hasGlass()) {  // panes pass light into the solve (only then: other scenes' hashes stay)
      h.add(static_cast<uint64_t>(m.glass)), h.add(m.ior);
      h.add(m.glassReflect), h.add(m.glassTransmit);
    }
  }
}

uint64_t hashSceneForRadiosity(const PreparedScene& scene) {
  SceneHasher h;
  hashShapes(h, scene, ShapeEmission::Radiance);
  h.add(static_cast<uint64_t>(scene.lights.size()));
  for (const PointLight& l : scene.lights) {
    h.add(static_cast<uint64_t>(l.type));
    h.add(l.position), h.add(l.direction), h.add(l.intensity), h.add(l.cosCutoff), h.add(l.cosFalloff);
  }
  h.add(scene.render.ambient);
  // Texture maps (kd and emission maps feed the solve): each file's bytes, so a changed
  // texture invalidates a saved solution.
  for (const std::string& f : scene.textures ? scene.textures->files() : std::vector<std::string>{}) {
    std::ifstream in(f, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    h.add(static_cast<uint64_t>(bytes.size())), h.add(static_cast<uint64_t>(std::hash<std::string>{}(bytes)));
  }
  // The light at infinity lights the solve: its radiance in the 26 box directions.
  for (int k = 0; k < 27 && scene.environment.varies(); ++k)
    if (k != 13)
      h.add(scene.environment.radiance(Vec3(float(k % 3) - 1, float(k / 3 % 3) - 1, float(k / 9) - 1)));
  return h.h;
}

RadiositySolution::RadiositySolution(const PreparedScene& scene, ElementMesh mesh)
    : mMesh(std::move(mesh)), mSceneHash(hashSceneForRadiosity(scene)) {
  mValues.assign(mMesh.nodeCount() * 2, SideValues{});
  mDiagnostics = mMesh.diagnostics();
}

void RadiositySolution::setValues(int32_t node, int side, const SideValues& v) {
  const size_t need = mMesh.nodeCount() * 2;
  if (mValues.size() < need) mValues.resize(need);
  mValues[static_cast<size_t>(node) * 2 + side] = v;
}

namespace {

/// A sliver (the constrained mesher's, where a contact line and shadow edges cross):
/// area below 1e-4 of its longest edge squared, an aspect ratio over 10^4. Its edges
/// are long but its value rests on quadrature points micrometres apart, often against
/// a wall, so it never passes its edges' interpolation to the corners of the elements
/// along them (ordered by area, slivers came last and darkened their neighbours'
/// vertices: a dark mark on the window room's floor by the back wall).
bool isSliver(const ElementNode& n) {
  float longest = 0.0f;
  for (int k = 0; k < 3; ++k) {
    const Vec3 d = n.p[(k + 1) % 3] - n.p[k];
    longest = std::max(longest, glm::dot(d, d));
  }
  return !(n.area > 1e-4f * longest);
}

// Leaf corners grouped by (shape, exact position): children's corners are exact
// midpoints of their parents', so a shared vertex has the same bits in every element.
struct CornerKey {
  uint32_t shape;
  uint32_t x, y, z;
  bool operator==(const CornerKey& o) const { return shape == o.shape && x == o.x && y == o.y && z == o.z; }
};
struct CornerKeyHash {
  size_t operator()(const CornerKey& k) const {
    return static_cast<size_t>(hashCombine(hashCombine(k.shape, k.x), hashCombine(k.y, k.z)));
  }
};
using CornerGroups = std::unordered_map<CornerKey, std::vector<std::pair<int32_t, int>>, CornerKeyHash>;

/// The most leaf corners at one position whose fans are worked out (finalize()).
constexpr size_t kMaxFanCorners = 256;

CornerKey cornerKey(uint32_t shape, const Vec3& p) {
  return CornerKey{shape, static_cast<uint32_t>(bitsOf(p.x)), static_cast<uint32_t>(bitsOf(p.y)),
                   static_cast<uint32_t>(bitsOf(p.z))};
}

CornerGroups groupCorners(const ElementMesh& mesh, const std::vector<int32_t>& leaves) {
  CornerGroups groups;
  groups.reserve(leaves.size() * 2);
  for (int32_t e : leaves) {
    const ElementNode& n = mesh.node(e);
    for (int k = 0; k < 3; ++k) groups[cornerKey(n.shape, n.p[k])].emplace_back(e, k);
  }
  return groups;
}

SideValues half(const SideValues& a, const SideValues& b) {
  SideValues m;
  m.total = 0.5f * (a.total + b.total);
  m.direct = 0.5f * (a.direct + b.direct);
  m.emitted = 0.5f * (a.emitted + b.emitted);
  return m;
}
Rgb half(const Rgb& a, const Rgb& b) { return 0.5f * (a + b); }

/// T-vertices: a finer leaf's corner in the middle of a coarser leaf's edge takes the
/// coarse edge's interpolated value, so Gouraud shading has no crack there. Coarse
/// leaves first, so the values they pass down are final; recursion covers level
/// differences of more than one (quarter points, ...). `corners`: per node, 2 sides,
/// 3 corners.
template <class T>
void fixTVertices(const ElementMesh& mesh, const std::vector<int32_t>& leaves, const CornerGroups& groups,
                  float cosCrease, std::vector<T>& corners) {
  std::vector<int32_t> order = leaves;
  std::stable_sort(order.begin(), order.end(),
                   [&](int32_t a, int32_t b) { return mesh.node(a).area > mesh.node(b).area; });
  const std::function<void(const ElementNode&, const Vec3&, const Vec3&, const T*, const T*, int)> fixEdge =
      [&](const ElementNode& coarse, const Vec3& a, const Vec3& b, const T* va, const T* vb, int depth) {
        if (a == b || depth > 20) return;  // a degenerate edge has no midpoint to fix (a corrupt file's)
        const Vec3 m = 0.5f * (a + b);
        if (m == a || m == b) return;  // below float resolution
        auto it = groups.find(cornerKey(coarse.shape, m));
        if (it == groups.end()) return;
        const T vm[2] = {half(va[0], vb[0]), half(va[1], vb[1])};
        for (const auto& [o, ko] : it->second) {
          if (glm::dot(coarse.n, mesh.node(o).n) < cosCrease) continue;
          for (int side = 0; side < 2; ++side)
            corners[(static_cast<size_t>(o) * 2 + side) * 3 + ko] = vm[side];
        }
        fixEdge(coarse, a, m, va, vm, depth + 1);
        fixEdge(coarse, m, b, vm, vb, depth + 1);
      };
  for (int32_t e : order) {
    const ElementNode& n = mesh.node(e);
    if (isSliver(n)) continue;
    for (int k = 0; k < 3; ++k) {
      if (n.contactEdges >> k & 1u) continue;  // a contact line: the far side keeps its own values
      const int k1 = (k + 1) % 3;
      const T va[2] = {corners[(static_cast<size_t>(e) * 2 + 0) * 3 + k],
                       corners[(static_cast<size_t>(e) * 2 + 1) * 3 + k]};
      const T vb[2] = {corners[(static_cast<size_t>(e) * 2 + 0) * 3 + k1],
                       corners[(static_cast<size_t>(e) * 2 + 1) * 3 + k1]};
      fixEdge(n, n.p[k], n.p[k1], va, vb, 0);
    }
  }
}

}  // namespace

void RadiositySolution::finalize() {
  mValues.resize(mMesh.nodeCount() * 2);
  mLeaves = mMesh.collectLeaves();
  mCorners.assign(mMesh.nodeCount() * 6, SideValues{});
  mCornerFan.assign(mMesh.nodeCount() * 3, -1);
  mFans.clear();
  const CornerGroups groups = groupCorners(mMesh, mLeaves);
  mVertexCount = groups.size();
  const float cosCrease = std::cos(kCreaseDegrees * kPi / 180.0f);
  // Around a vertex, elements form fans; two are in the same fan when they have an edge
  // leaving the vertex in the same direction (a shared edge, or a T-vertex's collinear
  // one) that is not a contact line and their normals are within the crease angle. A
  // corner's value averages its own fan only: across a contact line (the floor under a
  // box and the open floor) or a crease the vertex is split.
  std::vector<int> fan;
  std::vector<int32_t> fanIndex;
  // Deterministic fan numbering: groups in the order of their first corner's leaf.
  std::vector<const CornerGroups::value_type*> ordered;
  ordered.reserve(groups.size());
  for (const auto& g : groups) ordered.push_back(&g);
  std::sort(ordered.begin(), ordered.end(),
            [](const auto* a, const auto* b) { return a->second.front() < b->second.front(); });
  for (const auto* g : ordered) {
    const auto& members = g->second;
    const size_t m = members.size();
    fan.resize(m);
    for (size_t i = 0; i < m; ++i) fan[i] = static_cast<int>(i);
    const std::function<int(int)> root = [&](int i) { return fan[i] == i ? i : fan[i] = root(fan[i]); };
    struct Spoke {
      DVec3 d;
      bool contact;
    };
    auto spokes = [&](int32_t e, int k, Spoke out[2]) {
      const ElementNode& n = mMesh.node(e);
      const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
      const DVec3 a = DVec3(n.p[k1]) - DVec3(n.p[k]), b = DVec3(n.p[k2]) - DVec3(n.p[k]);
      out[0] = {a / std::max(glm::length(a), 1e-300), (n.contactEdges >> k & 1u) != 0};
      out[1] = {b / std::max(glm::length(b), 1e-300), (n.contactEdges >> k2 & 1u) != 0};
    };
    // Joining is quadratic in the corners at one position: a real vertex has a few
    // dozen at most, a corrupt solution file may stack thousands (then each corner keeps
    // its own fan, and the file still loads in linear time).
    for (size_t i = 0; i < m && m <= kMaxFanCorners; ++i) {
      Spoke si[2];
      spokes(members[i].first, members[i].second, si);
      for (size_t j = i + 1; j < m; ++j) {
        if (root(static_cast<int>(i)) == root(static_cast<int>(j))) continue;
        if (glm::dot(mMesh.node(members[i].first).n, mMesh.node(members[j].first).n) < cosCrease) continue;
        Spoke sj[2];
        spokes(members[j].first, members[j].second, sj);
        bool joined = false;
        for (const Spoke& x : si)
          for (const Spoke& y : sj)
            joined = joined || (!x.contact && !y.contact && glm::dot(x.d, y.d) > 1.0 - 1e-9);
        if (joined) fan[root(static_cast<int>(i))] = root(static_cast<int>(j));
      }
    }
    // One Fan per root: its largest element (not a sliver, when it has another) holds
    // the gather point, a twentieth of the way from the vertex to that element's centroid.
    fanIndex.assign(m, -1);
    for (size_t i = 0; i < m; ++i) {
      const int r = root(static_cast<int>(i));
      const auto [e, k] = members[i];
      const ElementNode& ne = mMesh.node(e);
      if (fanIndex[r] < 0) {
        fanIndex[r] = static_cast<int32_t>(mFans.size());
        mFans.push_back(Fan{ne.p[k], Vec3(0.0f), Vec3(0.0f), ne.shape, kNoNode, Vec2(0.0f)});
      }
      Fan& f = mFans[static_cast<size_t>(fanIndex[r])];
      f.n += ne.area * ne.n;
      const bool better =
          f.element == kNoNode || (isSliver(mMesh.node(f.element)) && !isSliver(ne)) ||
          (isSliver(mMesh.node(f.element)) == isSliver(ne) && ne.area > mMesh.node(f.element).area);
      if (better) {
        constexpr float kInto = 0.05f;
        f.element = e;
        f.inside = ne.p[k] + kInto * (ne.centroid() - ne.p[k]);
        const Vec2 cb = (ne.bary[0] + ne.bary[1] + ne.bary[2]) * (1.0f / 3.0f);
        f.insideBary = ne.bary[k] + kInto * (cb - ne.bary[k]);
      }
      mCornerFan[static_cast<size_t>(e) * 3 + k] = fanIndex[r];
    }
    for (size_t i = 0; i < m; ++i) {
      const auto [e, k] = members[i];
      const ElementNode& ne = mMesh.node(e);
      for (int side = 0; side < 2; ++side) {
        SideValues sum;
        double w = 0.0;
        for (size_t j = m <= kMaxFanCorners ? 0 : i; j < (m <= kMaxFanCorners ? m : i + 1); ++j) {
          const int32_t o = members[j].first;
          const ElementNode& no = mMesh.node(o);
          if (root(static_cast<int>(j)) != root(static_cast<int>(i))) continue;  // another fan
          if (glm::dot(ne.n, no.n) < cosCrease) continue;                        // never across a crease
          const SideValues& v = values(o, side);
          sum.total += no.area * v.total;
          sum.direct += no.area * v.direct;
          sum.emitted += no.area * v.emitted;
          w += no.area;
        }
        const float inv = w > 0.0 ? static_cast<float>(1.0 / w) : 0.0f;
        SideValues& c = mCorners[(static_cast<size_t>(e) * 2 + side) * 3 + k];
        c.total = sum.total * inv;
        c.direct = sum.direct * inv;
        c.emitted = sum.emitted * inv;
      }
    }
  }
  for (Fan& f : mFans) {
    const float l = glm::length(f.n);
    f.n = l > 0.0f ? f.n / l : mMesh.node(f.element).n;
  }
  fixTVertices(mMesh, mLeaves, groups, cosCrease, mCorners);
}

std::vector<Rgb> RadiositySolution::spreadToCorners(const std::vector<Rgb>& perFanSide) const {
  if (perFanSide.size() != mFans.size() * 2)
    throw Error("spreadToCorners: " + std::to_string(perFanSide.size()) + " values for " +
                std::to_string(mFans.size()) + " fans (two sides each)");
  if (mCornerFan.size() != mMesh.nodeCount() * 3)
    throw Error("spreadToCorners: the solution was not finalized");
  std::vector<Rgb> corners(mMesh.nodeCount() * 6, Rgb(0.0f));
  for (int32_t e : mLeaves)
    for (int k = 0; k < 3; ++k) {
      const int32_t f = mCornerFan[static_cast<size_t>(e) * 3 + k];
      if (f < 0) continue;
      for (int side = 0; side < 2; ++side)
        corners[(static_cast<size_t>(e) * 2 + side) * 3 + k] = perFanSide[static_cast<size_t>(f) * 2 + side];
    }
  const float cosCrease = std::cos(kCreaseDegrees * kPi / 180.0f);
  fixTVertices(mMesh, mLeaves, groupCorners(mMesh, mLeaves), cosCrease, corners);
  return corners;
}

Vec3 RadiositySolution::cornerWeights(int32_t leaf, const Vec2& b) const {
  glm::dvec3 l = ElementMesh::barycentricIn(mMesh.node(leaf).bary, b);
  l = glm::max(l, glm::dvec3(0.0));
  const double s = l.x + l.y + l.z;
  l = s > 0.0 ? l / s : glm::dvec3(1.0 / 3.0);
  return Vec3(static_cast<float>(l.x), static_cast<float>(l.y), static_cast<float>(l.z));
}

SolutionPoint RadiositySolution::place(const SurfacePoint& sp) const {
  SolutionPoint at;
  at.b = mMesh.baryOf(sp.shape, sp.prim, sp.p);
  at.leaf = mMesh.locate(sp.shape, sp.prim, at.b);
  if (at.leaf != kNoNode) at.w = cornerWeights(at.leaf, at.b);
  return at;
}

Rgb RadiositySolution::lookup(const SurfacePoint& sp, bool frontSide, Shading mode, Quantity q) const {
  const Vec2 b = mMesh.baryOf(sp.shape, sp.prim, sp.p);
  const int32_t leaf = mMesh.locate(sp.shape, sp.prim, b);
  if (leaf == kNoNode || static_cast<size_t>(leaf) * 2 + 1 >= mValues.size()) return Rgb(0.0f);
  const int side = frontSide ? 0 : 1;
  if (mode == Shading::Flat || mCorners.empty()) return pick(values(leaf, side), q);
  const Vec3 w = cornerWeights(leaf, b);
  const SideValues* c = &mCorners[(static_cast<size_t>(leaf) * 2 + side) * 3];
  return w.x * pick(c[0], q) + w.y * pick(c[1], q) + w.z * pick(c[2], q);
}

SideValues RadiositySolution::at(const SurfacePoint& sp, bool frontSide, Shading mode) const {
  return at(place(sp), frontSide, mode);
}

SideValues RadiositySolution::at(const SolutionPoint& at, bool frontSide, Shading mode) const {
  const int32_t leaf = at.leaf;
  if (leaf == kNoNode || static_cast<size_t>(leaf) * 2 + 1 >= mValues.size()) return SideValues{};
  const int side = frontSide ? 0 : 1;
  if (mode == Shading::Flat || mCorners.empty()) return values(leaf, side);
  const Vec3& w = at.w;
  const SideValues* c = &mCorners[(static_cast<size_t>(leaf) * 2 + side) * 3];
  const float w0 = w.x, w1 = w.y, w2 = w.z;
  SideValues out;
  out.total = w0 * c[0].total + w1 * c[1].total + w2 * c[2].total;
  out.direct = w0 * c[0].direct + w1 * c[1].direct + w2 * c[2].direct;
  out.emitted = w0 * c[0].emitted + w1 * c[1].emitted + w2 * c[2].emitted;
  return out;
}

Rgb RadiositySolution::radiosity(const SurfacePoint& sp, bool frontSide, Shading mode) const {
  return lookup(sp, frontSide, mode, kTotal);
}
Rgb RadiositySolution::direct(const SurfacePoint& sp, bool frontSide, Shading mode) const {
  return lookup(sp, frontSide, mode, kDirect);
}
Rgb RadiositySolution::emitted(const SurfacePoint& sp, bool frontSide, Shading mode) const {
  return lookup(sp, frontSide, mode, kEmitted);
}

float RadiositySolution::elementSize(const SurfacePoint& sp) const {
  const int32_t leaf = mMesh.locate(sp.shape, sp.prim, mMesh.baryOf(sp.shape, sp.prim, sp.p));
  return leaf == kNoNode ? 0.0f : std::sqrt(mMesh.node(leaf).area);
}

float RadiositySolution::edgeDistance(const SurfacePoint& sp, EdgeKind kind) const {
  const int32_t top = mMesh.topNode(sp.shape, sp.prim);
  if (top == kNoNode) return std::numeric_limits<float>::infinity();
  if (kind == EdgeKind::Elements) {
    // The leaf contains sp, so no other element's edge is nearer than its own boundary.
    const int32_t leaf = mMesh.locate(sp.shape, sp.prim, mMesh.baryOf(sp.shape, sp.prim, sp.p));
    const ElementNode& n = mMesh.node(leaf);
    float d = std::numeric_limits<float>::infinity();
    for (int k = 0; k < 3; ++k) d = std::min(d, pointSegmentDistance(sp.p, n.p[k], n.p[(k + 1) % 3]));
    return d;
  }
  // Polygon edges: the input triangle's, and across a quad diagonal its neighbour's.
  const ElementNode& t = mMesh.node(top);
  float d = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (mMesh.polygonEdge(sp.shape, sp.prim, k)) {
      d = std::min(d, pointSegmentDistance(sp.p, t.p[k], t.p[(k + 1) % 3]));
      continue;
    }
    const int32_t nb = mMesh.neighbourPrim(sp.shape, sp.prim, k);
    const int32_t nt = nb >= 0 ? mMesh.topNode(sp.shape, static_cast<uint32_t>(nb)) : kNoNode;
    if (nt == kNoNode) {
      d = std::min(d, pointSegmentDistance(sp.p, t.p[k], t.p[(k + 1) % 3]));
      continue;
    }
    const ElementNode& o = mMesh.node(nt);
    for (int j = 0; j < 3; ++j)
      if (mMesh.polygonEdge(sp.shape, static_cast<uint32_t>(nb), j))
        d = std::min(d, pointSegmentDistance(sp.p, o.p[j], o.p[(j + 1) % 3]));
  }
  return d;
}

}  // namespace radray
