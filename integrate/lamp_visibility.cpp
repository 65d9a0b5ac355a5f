#include "integrate/lamp_visibility.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <functional>

#include "raytrace/lights.h"
#include "raytrace/sampler.h"

namespace radray {

using namespace lamp_geometry;  // the geometry kernel (lamp_geometry.h)

namespace {

/// exactIrradiance's per-thread scratch: nothing large is built or copied per call.
struct ClipScratch {
  PieceList bufA, bufB;
  Poly3 poly[2];
  Poly2 shadow, restA, restB;
  DVec3 w[32];
};

}  // namespace

LampVisibility::LampVisibility(const PreparedScene& scene, const RadiositySolution& solution,
                               const RenderContext& context) {
  const ElementMesh& mesh = solution.mesh();
  mNodes = mesh.nodeCount();
  mAreaCount = std::min(scene.areaLights.size(), kMaxLamps);
  mPointCount = std::min(scene.lights.size(), kMaxLamps);
  const size_t lamps = mAreaCount + mPointCount;
  mEntries.assign(mNodes * lamps * 2, Entry{});
  mLamps.resize(mAreaCount);
  if (lamps == 0 || mNodes == 0) return;

  const double sceneSize = std::max(1e-30, double(glm::length(scene.boundsMax - scene.boundsMin)));
  std::vector<LampShape> shapes(lamps);
  for (size_t i = 0; i < mAreaCount; ++i) {
    const AreaLight& al = scene.areaLights[i];
    const PreparedShape& s = scene.shapes[al.shape];
    LampShape& ls = shapes[i];
    ls.shape = al.shape;
    ls.hasPlane = al.planar;
    ls.normal = DVec3(al.normal);
    ls.offset = al.offset;
    ls.twoSided = s.emitTwoSided;
    for (const UVec3& t : s.indices) {
      ls.tris.push_back({DVec3(s.positions[t.x]), DVec3(s.positions[t.y]), DVec3(s.positions[t.z])});
      for (int k = 0; k < 3; ++k) {
        const DVec3 a(s.positions[t[k]]), b(s.positions[t[(k + 1) % 3]]);
        ls.edges.emplace_back(a, b);
        if (std::find(ls.points.begin(), ls.points.end(), a) == ls.points.end()) ls.points.push_back(a);
      }
    }
    FlatLamp& fl = mLamps[i];
    fl.closedForm = al.planar && s.emissionMap < 0 && !s.indices.empty();
    if (!fl.closedForm) continue;
    fl.twoSided = s.emitTwoSided;
    fl.emission = s.emission;
    fl.N = glm::normalize(DVec3(al.normal));
    fl.o = ls.points[0];
    fl.offset = glm::dot(fl.N, fl.o);
    const DVec3 ref = std::abs(fl.N.x) < 0.9 ? DVec3(1, 0, 0) : DVec3(0, 1, 0);
    fl.U = glm::normalize(glm::cross(ref, fl.N));
    fl.V = glm::cross(fl.N, fl.U);  // (U, V, N) right-handed: counter-clockwise seen from the front
    fl.vertices = ls.points;
    auto to2 = [&](const DVec3& p) { return DVec2(glm::dot(p - fl.o, fl.U), glm::dot(p - fl.o, fl.V)); };
    for (const UVec3& t : s.indices) {
      std::array<DVec3, 3> w = {DVec3(s.positions[t.x]), DVec3(s.positions[t.y]), DVec3(s.positions[t.z])};
      std::array<DVec2, 3> q = {to2(w[0]), to2(w[1]), to2(w[2])};
      if (cross2(q[1] - q[0], q[2] - q[0]) < 0.0) std::swap(q[1], q[2]), std::swap(w[1], w[2]);
      fl.tris.push_back(w);
      fl.tris2d.push_back(q);
    }
    std::vector<DVec2> pts;
    for (const DVec3& p : fl.vertices) pts.push_back(to2(p));
    for (size_t h : convexHull2(pts)) {
      fl.hull.push_back(fl.vertices[h]);
      fl.hull2d.push_back(pts[h]);
    }
    double trisArea2 = 0.0;
    for (const auto& q : fl.tris2d) trisArea2 += cross2(q[1] - q[0], q[2] - q[0]);
    Poly2 hull;
    for (const DVec2& q : fl.hull2d) hull.push(q);
    fl.convex = !hull.bad && std::abs(area2(hull) - trisArea2) <= 1e-9 * trisArea2;
  }
  for (size_t j = 0; j < mPointCount; ++j) {
    const PointLight& pl = scene.lights[j];
    if (pl.type != LightType::Directional) shapes[mAreaCount + j].points.push_back(DVec3(pl.position));
  }

  std::vector<uint8_t> closedShape(scene.shapes.size(), 0);
  for (size_t i = 0; i < scene.shapes.size(); ++i) closedShape[i] = isClosed(scene.shapes[i]);

  std::vector<int32_t> tops;
  for (size_t i = 0; i < mNodes; ++i)
    if (mesh.node(static_cast<int32_t>(i)).parent == kNoNode) tops.push_back(static_cast<int32_t>(i));
  // Per job (top node x lamp x side): the leaves with blockers, merged in job order afterwards
  // (the same layout on any thread count).
  struct LeafBlockers {
    int32_t node;
    std::vector<BlockerTriangle> tris;
  };
  const size_t jobs = tops.size() * lamps * 2;
  std::vector<std::vector<LeafBlockers>> found(jobs);
  std::vector<Stats> jobStats(jobs);
  context.arena.run([&] {
    tbb::parallel_for(size_t(0), jobs, [&](size_t job) {
      const int32_t top = tops[job / (2 * lamps)];
      const size_t lamp = (job / 2) % lamps;
      const int side = static_cast<int>(job % 2);  // 0: the elements' fronts, 1: their backs
      const double sign = side == 0 ? 1.0 : -1.0;
      const size_t slot = lamp * 2 + static_cast<size_t>(side);
      const bool isPoint = lamp >= mAreaCount;
      if (!isPoint && !mLamps[lamp].closedForm) return;  // left Sampled
      const PointLight* pl = isPoint ? &scene.lights[lamp - mAreaCount] : nullptr;
      const bool directional = pl && pl->type == LightType::Directional;
      const DVec3 toSun = directional ? -glm::normalize(DVec3(pl->direction)) : DVec3(0.0);
      Stats& st = jobStats[job];
      const double tol = 1e-6 * sceneSize;
      auto setBelow = [&](int32_t node, LampView v) {
        std::vector<int32_t> stack{node};
        while (!stack.empty()) {
          const int32_t i = stack.back();
          stack.pop_back();
          mEntries[static_cast<size_t>(i) * lamps * 2 + slot].view = v;
          const ElementNode& el = mesh.node(i);
          if (el.leaf()) (v == LampView::Dark ? st.dark : st.whole)++;
          for (int c = 0; c < el.childCount; ++c) stack.push_back(el.firstChild + c);
        }
      };
      // Depth first; `candidates` null: the BVH's.
      std::function<void(int32_t, const std::vector<BlockerTriangle>*)> visit =
          [&](int32_t i, const std::vector<BlockerTriangle>* candidates) {
            const ElementNode& el = mesh.node(i);
            auto below = [&](const std::vector<BlockerTriangle>* c) {
              if (el.leaf()) {
                ++st.sampled;
                return;
              }
              for (int k = 0; k < el.childCount; ++k) visit(el.firstChild + k, c);
            };
            LampShape local;
            const LampShape* ls = &shapes[lamp];
            if (directional) {
              // The element moved out of the scene's bounds toward the sun: its shadow's prism.
              // One length for every node (the bounds' diagonal), so a child's prism lies in
              // its parent's and the parent's blockers are all the child can have (the exit
              // distance from a triangle's corners is no bound for its inside).
              const double far = 1.001 * sceneSize;
              for (int k = 0; k < 3; ++k) local.points.push_back(DVec3(el.p[k]) + far * toSun);
              for (int k = 0; k < 3; ++k)
                local.edges.emplace_back(local.points[k], local.points[(k + 1) % 3]);
              ls = &local;
            }
            // A sliver (the constrained triangulation's, along contact lines) has no shaft
            // worth its name: its faces' normals are rounding. Sampled.
            double edge2 = 0.0;
            for (int k = 0; k < 3; ++k)
              edge2 =
                  std::max(edge2, double(glm::dot(el.p[(k + 1) % 3] - el.p[k], el.p[(k + 1) % 3] - el.p[k])));
            const DVec3 cr = glm::cross(DVec3(el.p[1]) - DVec3(el.p[0]), DVec3(el.p[2]) - DVec3(el.p[0]));
            if (!(glm::length(cr) > 1e-6 * edge2)) return below(candidates);
            LampShape part;
            const LampPart onSide = lampOnSide(el, *ls, sign, tol, part);
            if (onSide == LampPart::None) return setBelow(i, LampView::Dark);
            if (onSide == LampPart::Unknown) return below(candidates);
            const LampView v = LampView::Exact;
            bool elementSide = true;
            if (part.hasPlane) elementSide = glm::dot(part.normal, DVec3(el.p[0])) - part.offset > 0.0;
            const Shaft shaft = makeShaft(el, part, sign, elementSide);
            std::vector<BlockerTriangle> blockers;
            const bool okc = collectBlockers(scene, closedShape, shaft, part, candidates, kMaxCandidates,
                                             kMaxBlockers, blockers, st.triangleTests);
            if (!okc) return below(nullptr);
            if (blockers.empty()) return setBelow(i, v);
            // One blocker that every segment from a corner of the element to a corner of the
            // lamp crosses inside hides the whole lamp from the whole element (the points a
            // convex blocker hides, seen from a fixed end, are convex): dark, no clipping.
            for (const BlockerTriangle& b : blockers) {
              bool all = true;
              for (int k = 0; k < 3 && all; ++k) {
                const DVec3 e(el.p[k]);
                if (directional)
                  all = segmentCrossesInside(e, part.points[static_cast<size_t>(k)], b);
                else
                  for (size_t j = 0; j < part.points.size() && all; ++j)
                    all = segmentCrossesInside(e, part.points[j], b);
              }
              if (all) return setBelow(i, LampView::Dark);
            }
            if (!el.leaf()) return below(&blockers);
            if (isPoint) {
              ++st.sampled;  // a point lamp's shadow ray is as cheap as clipping
              return;
            }
            // A closed blocker's back faces may be left out only where the element is outside
            // it: test a point just off the element on this side.
            const DVec3 q = DVec3(el.centroid()) + sign * 1e-4 * std::sqrt(double(el.area)) * DVec3(el.n);
            std::vector<std::pair<uint32_t, bool>> insideOf;  // per closed shape met
            for (BlockerTriangle& b : blockers) {
              if (!b.closed) continue;
              auto it = std::find_if(insideOf.begin(), insideOf.end(),
                                     [&](const auto& p) { return p.first == b.shape; });
              if (it == insideOf.end()) {
                insideOf.emplace_back(b.shape, insideClosed(scene.shapes[b.shape], q));
                it = insideOf.end() - 1;
              }
              b.closed = !it->second;
            }
            mEntries[static_cast<size_t>(i) * lamps * 2 + slot].view = v;
            ++st.blocked;
            found[job].push_back({i, std::move(blockers)});
          };
      visit(top, nullptr);
    });
  });
  for (size_t job = 0; job < found.size(); ++job) {
    const size_t slot = job % (2 * lamps);
    for (LeafBlockers& lb : found[job]) {
      Entry& e = mEntries[static_cast<size_t>(lb.node) * lamps * 2 + slot];
      e.first = static_cast<uint32_t>(mBlockers.size());
      e.count = static_cast<uint32_t>(lb.tris.size());
      mBlockers.insert(mBlockers.end(), lb.tris.begin(), lb.tris.end());
    }
    const Stats& st = jobStats[job];
    mStats.whole += st.whole;
    mStats.blocked += st.blocked;
    mStats.dark += st.dark;
    mStats.sampled += st.sampled;
    mStats.triangleTests += st.triangleTests;
  }
  mStats.pairs = mStats.whole + mStats.blocked + mStats.dark + mStats.sampled;
}

const LampVisibility::Entry& LampVisibility::entry(int32_t node, size_t lamp, bool front) const {
  static const Entry kNone{};
  if (node < 0 || static_cast<size_t>(node) >= mNodes) return kNone;
  return mEntries[(static_cast<size_t>(node) * (mAreaCount + mPointCount) + lamp) * 2 + (front ? 0 : 1)];
}

LampView LampVisibility::areaLampView(int32_t node, size_t areaLamp, bool front) const {
  return areaLamp < mAreaCount ? entry(node, areaLamp, front).view : LampView::Sampled;
}

LampView LampVisibility::pointLampView(int32_t node, size_t pointLamp, bool front) const {
  return pointLamp < mPointCount ? entry(node, mAreaCount + pointLamp, front).view : LampView::Sampled;
}

size_t LampVisibility::blockerCount(int32_t node, size_t areaLamp, bool front) const {
  return areaLamp < mAreaCount ? entry(node, areaLamp, front).count : 0;
}

bool LampVisibility::exactIrradiance(size_t areaLamp, int32_t leaf, bool front, const Vec3& x, const Vec3& n,
                                     const Vec3& ng, Rgb& irradiance) const {
  if (!closedForm(areaLamp)) return false;
  const Entry& e = entry(leaf, areaLamp, front);
  if (e.view != LampView::Exact) return false;
  const FlatLamp& fl = mLamps[areaLamp];
  const DVec3 dx(x), dn(n), dng(ng);
  const double hx = glm::dot(fl.N, dx) - fl.offset;  // height above the lamp's plane
  if (!(hx > 0.0) && !(fl.twoSided && hx < 0.0)) return false;
  bool whole = true;  // the whole lamp above both horizons (shading and geometric)
  for (const DVec3& v : fl.vertices)
    whole = whole && glm::dot(dn, v - dx) > 0.0 && glm::dot(dng, v - dx) > 0.0;
  double sum = 0.0;
  if (e.count == 0 && whole) {
    if (fl.convex)
      sum = lambertPolygonSum(dx, dn, fl.hull.data(), fl.hull.size());
    else
      for (const auto& t : fl.tris) sum += lambertPolygonSum(dx, dn, t.data(), 3);
    irradiance = fl.emission * static_cast<float>(0.5 * std::abs(sum));
    return true;
  }
  // The lamp as convex pieces in its plane, cut to what lies above x's horizons, each
  // blocker's shadow from x cut out.
  thread_local ClipScratch sc;
  PieceList* pieces = &sc.bufA;
  PieceList* next = &sc.bufB;
  pieces->n = 0;
  pieces->full = false;
  const double side = hx > 0.0 ? 1.0 : -1.0, h = side * hx;
  double lampArea2 = 0.0;
  if (fl.convex) {
    Poly2& p = *pieces->add();
    p.n = 0;
    p.bad = false;
    for (const DVec2& q : fl.hull2d) p.push(q);
    lampArea2 = area2(p);
  } else {
    for (const auto& t : fl.tris2d) {
      Poly2& p = *pieces->add();
      p.n = 0;
      p.bad = false;
      for (const DVec2& q : t) p.push(q);
      lampArea2 += area2(p);
    }
  }
  // Pieces under 1e-10 of the lamp are dropped: they are slivers that rounding leaves
  // along the shared edges of adjacent blockers' shadows (a box's faces meeting), and
  // any real light in one is below a float's resolution of the lamp's.
  const double minArea2 = 1e-10 * lampArea2;
  if (!whole) {
    // m . (o + u U + v V - x) > 0 for m = n and ng: half-planes of the lamp's plane.
    for (const DVec3& m : {dn, dng}) {
      const double a = glm::dot(m, fl.U), b = glm::dot(m, fl.V), c = glm::dot(m, fl.o - dx);
      const double len2 = a * a + b * b;
      if (!(len2 > 0.0)) {
        if (c > 0.0) continue;  // the lamp's plane parallel to the horizon, above it
        return false;
      }
      const DVec2 p0 = -c / len2 * DVec2(a, b),
                  dir(b, -a);  // the line, the kept side (a u + b v + c > 0) on its left
      next->n = 0;
      for (int i = 0; i < pieces->n; ++i) {
        Poly2* kept = next->add();
        clip2(pieces->v[i], p0, p0 + dir, 1.0, *kept);
        if (kept->n < 3 || !(area2(*kept) > minArea2)) --next->n;
      }
      std::swap(pieces, next);
    }
  }
  // The cone from x over the lamp's convex hull: planes through x and each hull edge; and
  // the slab between x and the lamp's plane, along the lamp's normal.
  Plane clip[2 + 16];
  int planes = 0;
  clip[planes++] = {-side * fl.N, -side * fl.offset};                   // negative: in front of the lamp
  clip[planes++] = {side * fl.N, side * fl.offset + h * (1.0 - 1e-9)};  // negative: nearer the lamp than x
  if (e.count > 0) {
    const size_t nh = fl.hull.size();
    DVec3 centroid(0.0);
    for (const DVec3& p : fl.hull) centroid += p;
    centroid /= double(nh);
    for (size_t i = 0; i < nh && planes < 18; ++i) {
      DVec3 m = glm::cross(fl.hull[i] - dx, fl.hull[(i + 1) % nh] - dx);
      const double len = glm::length(m);
      if (!(len > 0.0)) continue;
      m /= len;
      Plane pl{m, glm::dot(m, dx)};
      if (pl.at(centroid) > 0.0) pl = {-m, -pl.d};
      clip[planes++] = pl;
    }
  }
  Poly2& shadow = sc.shadow;
  for (uint32_t b = 0; b < e.count && pieces->n > 0; ++b) {
    const BlockerTriangle& t = mBlockers[e.first + b];
    // A closed shape's triangles facing away from x: its facing ones block the same
    // segments (x and the lamp are outside it).
    if (t.closed && glm::dot(glm::cross(t.v[1] - t.v[0], t.v[2] - t.v[0]), dx - t.v[0]) < 0.0) continue;
    // Clipped to the cone and the slab; a plane with all three corners inside is skipped,
    // one with all outside drops the blocker.
    Poly3* cur = &sc.poly[0];
    Poly3* other = &sc.poly[1];
    cur->n = 3;
    cur->bad = false;
    cur->p[0] = t.v[0], cur->p[1] = t.v[1], cur->p[2] = t.v[2];
    bool gone = false;
    for (int k = 0; k < planes && !gone; ++k) {
      int inside = 0;
      for (int i = 0; i < cur->n; ++i) inside += clip[k].at(cur->p[i]) < 0.0;
      if (inside == cur->n) continue;
      if (inside == 0) {
        gone = true;
        break;
      }
      clip3(*cur, clip[k], *other);
      std::swap(cur, other);
    }
    const Poly3& poly = *cur;
    if (gone || poly.n < 3) continue;
    if (poly.bad) return false;
    // Projected from x onto the lamp's plane: x + (v - x) h / (h - h_v).
    shadow.n = 0;
    shadow.bad = false;
    for (int i = 0; i < poly.n; ++i) {
      const DVec3& v = poly.p[i];
      const double hv = side * (glm::dot(fl.N, v) - fl.offset);
      const DVec3 y = dx + (v - dx) * (h / (h - hv));
      shadow.push(DVec2(glm::dot(y - fl.o, fl.U), glm::dot(y - fl.o, fl.V)));
    }
    const double a = area2(shadow);
    if (!(std::abs(a) > minArea2)) continue;
    if (a < 0.0) std::reverse(shadow.p, shadow.p + shadow.n);
    DVec2 lo(INFINITY), hi(-INFINITY);
    for (int i = 0; i < shadow.n; ++i) lo = glm::min(lo, shadow.p[i]), hi = glm::max(hi, shadow.p[i]);
    next->n = 0;
    next->full = false;
    for (int i = 0; i < pieces->n; ++i) {
      const Poly2& p = pieces->v[i];
      DVec2 plo(INFINITY), phi(-INFINITY);
      for (int k = 0; k < p.n; ++k) plo = glm::min(plo, p.p[k]), phi = glm::max(phi, p.p[k]);
      if (plo.x >= hi.x || phi.x <= lo.x || plo.y >= hi.y || phi.y <= lo.y) {
        if (Poly2* o = next->add()) o->assign(p);
        continue;
      }
      subtractConvex(p, shadow, minArea2, *next, sc.restA, sc.restB);
    }
    if (next->full) return false;  // too many pieces: sample it
    std::swap(pieces, next);
  }
  DVec3* w = sc.w;
  for (int i = 0; i < pieces->n; ++i) {
    const Poly2& p = pieces->v[i];
    if (p.bad) return false;
    for (int k = 0; k < p.n; ++k) w[k] = fl.o + p.p[k].x * fl.U + p.p[k].y * fl.V;
    sum += lambertPolygonSum(dx, dn, w, static_cast<size_t>(p.n));
  }
  irradiance = fl.emission * static_cast<float>(0.5 * std::abs(sum));
  return true;
}

LampSoftness judgeLampSoftness(const PreparedScene& scene, const RadiositySolution& solution,
                               const RenderContext& context) {
  LampSoftness out;
  const size_t nArea = std::min(scene.areaLights.size(), LampVisibility::kMaxLamps);
  out.leastViewFactor.assign(scene.areaLights.size(), -1.0);
  out.judged.assign(scene.areaLights.size(), false);
  out.litSides.assign(scene.areaLights.size(), 0);
  out.filledSides.assign(scene.areaLights.size(), 0);
  out.exponentSides.assign(scene.areaLights.size(), 0);
  out.occluded.assign(scene.areaLights.size(), false);
  if (nArea == 0) return out;
  const ElementMesh& mesh = solution.mesh();
  // The receivers: every leaf side the solve lights (its front, and its back where the
  // material is two-sided) whose material reflects diffusely.
  struct Side {
    DVec3 x, n;
    bool exponent;  ///< a Lambert exponent other than 1: the gather cannot stand for its direct light
  };
  std::vector<Side> sides;
  for (size_t i = 0; i < mesh.nodeCount(); ++i) {
    const ElementNode& el = mesh.node(static_cast<int32_t>(i));
    if (!el.leaf()) continue;
    const Material& mat = scene.materials[scene.shapes[el.shape].material];
    if (!mat.hasDiffuse()) continue;
    const bool exponent = mat.nd != 1.0f;
    sides.push_back({DVec3(el.centroid()), DVec3(el.n), exponent});
    if (mat.twoSided) sides.push_back({DVec3(el.centroid()), -DVec3(el.n), exponent});
  }
  for (size_t i = 0; i < nArea; ++i) {
    const AreaLight& al = scene.areaLights[i];
    const PreparedShape& s = scene.shapes[al.shape];
    if (uint64_t(s.indices.size()) * sides.size() > kMaxSoftnessPairs) continue;  // not judged: sharp
    out.judged[i] = true;
    // Per side: F = |sum over the lamp's triangles facing it of Lambert's sum over the
    // part above its plane| / 2 pi, the unoccluded view factor to the lamp.
    std::vector<double> f(sides.size(), 0.0);
    context.arena.run([&] {
      tbb::parallel_for(size_t(0), sides.size(), [&](size_t k) {
        const Side& sd = sides[k];
        const Plane above{-sd.n, -glm::dot(sd.n, sd.x)};  // negative: n . (p - x) > 0
        double sum = 0.0;
        Poly3 tri, clipped;
        for (size_t t = 0; t < s.indices.size(); ++t) {
          const UVec3& ix = s.indices[t];
          const DVec3 a(s.positions[ix.x]), b(s.positions[ix.y]), c(s.positions[ix.z]);
          if (!s.emitTwoSided && glm::dot(DVec3(s.faceNormals[t]), sd.x - a) <= 0.0) continue;  // its back
          tri.n = 3;
          tri.bad = false;
          tri.p[0] = a, tri.p[1] = b, tri.p[2] = c;
          clip3(tri, above, clipped, 1e-9 * (1.0 + glm::length(sd.x)));
          if (clipped.n >= 3)
            sum += std::abs(lambertPolygonSum(sd.x, sd.n, clipped.p, static_cast<size_t>(clipped.n)));
        }
        f[k] = sum / (2.0 * 3.14159265358979323846);
      });
    });
    double least = 2.0;
    for (size_t k = 0; k < f.size(); ++k)
      if (f[k] > kGrazingViewFactor) {
        least = std::min(least, f[k]);
        ++out.litSides[i];
        out.filledSides[i] += f[k] >= kSoftViewFactor;
        out.exponentSides[i] += sides[k].exponent;
      }
    if (least > 1.0) continue;  // it lights nothing
    out.leastViewFactor[i] = std::min(least, 1.0);
    if (least < kSoftViewFactor || out.exponentSides[i] > 0) continue;
    // Unoccluded from every side it lights: kSoftnessRays shadow rays per side to points
    // on the lamp, none blocked. An occluder's contact shadow (a box on the ground under
    // an emitting dome) is finer than the solution's mesh; per-pixel samples show it.
    std::atomic<bool> blocked{false};
    context.arena.run([&] {
      tbb::parallel_for(size_t(0), sides.size(), [&](size_t k) {
        if (!(f[k] > kGrazingViewFactor) || blocked.load(std::memory_order_relaxed)) return;
        Accel::prepareThread();
        SurfacePoint sp;
        sp.p = Vec3(sides[k].x);
        sp.ng = sp.ns = Vec3(sides[k].n);
        sp.pError = Vec3(1e-5f * (1.0f + glm::length(sp.p)));
        PixelSampler sampler(0x50f7, hashCombine(i, k), kSoftnessRays);
        LightSample ls;
        for (uint32_t r = 0; r < kSoftnessRays; ++r) {
          sampler.startSample(r);
          if (!sampleAreaLamp(scene, al, sp, sampler.next2D(), ls) || glm::dot(sp.ng, ls.wi) <= 0.0f)
            continue;
          if (scene.accel->occluded(ls.shadowRay)) {
            blocked.store(true, std::memory_order_relaxed);
            return;
          }
        }
      });
    });
    out.occluded[i] = blocked.load();
    if (!out.occluded[i]) out.soft.insert(i);
  }
  return out;
}

}  // namespace radray
