// What each element of a radiosity solution sees of each lamp, found once per solve
// (view independent, like the solution): the whole lamp, none of it, or part of it past
// a few blockers. Where an element sees a flat lamp whole or past its blockers, the
// hybrid computes that lamp's direct light at its pixels exactly, in closed form
// (Lambert's polygon formula over what the blockers leave of it), and casts no shadow
// ray; where it sees a point, spot or directional lamp whole, or one blocker hides it,
// that lamp needs no shadow ray either. docs/hybrid.md, "Lamps seen whole or past a few
// blockers".
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "integrate/lamp_geometry.h"
#include "radiosity/solution.h"
#include "raytrace/lamp_set.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/render_context.h"

namespace radray {

/// What an element sees of one lamp, per element side (front: the side of ElementNode::n).
enum class LampView : uint8_t {
  Sampled = 0,  ///< not known (the element straddles the lamp's plane, too much in the way, or not a lamp
                ///< this handles): sample it
  Exact = 1,  ///< the part of the lamp on this side's half-space is known with at most kMaxBlockers triangles
              ///< that can come between (none: it is seen whole)
  Dark = 2,   ///< nothing of the lamp reaches this side (it is behind the element's plane, the element is
             ///< behind a one-sided lamp's, or one blocker hides every lamp corner from every element corner)
};

/// The shaft test (Haines and Wallace 1994, "Shaft culling for efficient ray-cast
/// radiosity"), per element and lamp: the shaft is the convex hull of the element and
/// the lamp (a flat lamp's polygon, a point lamp's position, or the element moved out of
/// the scene toward a directional lamp), which is exactly the union of the segments from
/// the element to the lamp. Each triangle the BVH finds near it is clipped to the slab
/// between the element's and the lamp's planes and tested by separating axes (the
/// shaft's faces, the triangle's normal, and cross products of edges); the ones that
/// meet the shaft are the element's blockers. The test is conservative: a triangle is
/// left out only when it misses the shaft or touches its boundary within 1e-6 of the
/// shaft's size (at most 1e-3 of the element's width). It visits the hierarchy top down: a node's blockers
/// are its children's candidates, and a node with none passes that to every node below it.
///
/// With the blockers, the light of a flat lamp at a point x of the element is exact
/// (exactIrradiance): each blocker, clipped to the cone from x over the lamp, is
/// projected from x onto the lamp's plane and cut out of the lamp's polygon (convex
/// differences); Lambert's formula integrates what remains. No samples, no noise, and
/// penumbrae as sharp or soft as they are.
class LampVisibility {
 public:
  struct Stats {
    uint64_t pairs = 0;    ///< leaf element sides x lamps classified
    uint64_t whole = 0;    ///< Exact with no blockers: the whole lamp (its part on that side) is seen
    uint64_t blocked = 0;  ///< Exact with blockers (area lamps: exact by clipping)
    uint64_t dark = 0;
    uint64_t sampled = 0;
    uint64_t triangleTests = 0;  ///< blocker candidates tested against shafts
  };
  /// Lamps beyond this many area lamps (or point lamps) are not classified (Sampled): the
  /// hybrid's sets of lamps hold this many one by one (LampSet).
  static constexpr size_t kMaxLamps = LampSet::kSingles;
  /// More occluder candidates than this near a shaft: Sampled.
  static constexpr size_t kMaxCandidates = 512;
  /// More blockers than this in a leaf's shaft: Sampled (the clipping's cost grows with them).
  static constexpr size_t kMaxBlockers = 24;
  /// More than 64 convex pieces left of a lamp at a point, or one of more than 32
  /// corners: sampled there (PieceList in the .cpp).

  LampVisibility() = default;
  /// Runs in `context`'s arena.
  LampVisibility(const PreparedScene& scene, const RadiositySolution& solution,
                 const RenderContext& context = {});

  /// Area lamp `i` is a flat polygon of constant emission (AreaLight::planar, no
  /// emission map): exactIrradiance handles it.
  bool closedForm(size_t areaLamp) const { return areaLamp < mLamps.size() && mLamps[areaLamp].closedForm; }
  LampView areaLampView(int32_t node, size_t areaLamp, bool front) const;
  /// Point lamps: Exact only with no blockers (a shadow ray costs less than the clipping).
  LampView pointLampView(int32_t node, size_t pointLamp, bool front) const;
  /// The blockers of (node, area lamp, side) (0 unless Exact).
  size_t blockerCount(int32_t node, size_t areaLamp, bool front) const;

  /// E_perp integrated over what x (on side `front` of leaf `leaf`) sees of flat area lamp
  /// `areaLamp` past the leaf's blockers and above both its horizons (shading normal n,
  /// geometric ng, on x's side): the irradiance W/m^2 on a surface of unit normal n,
  /// (L_e / 2) sum over the visible polygons' edges of theta_i (n . gamma_i) (Lambert
  /// 1760; Baum, Rushmeier and Winget 1989), in double precision: what estimateDirect's
  /// samples of that lamp estimate. False (nothing set) when the view there is not Exact,
  /// x is on the lamp's plane, or the cut-out leaves too many pieces: then the caller
  /// samples the lamp.
  bool exactIrradiance(size_t areaLamp, int32_t leaf, bool front, const Vec3& x, const Vec3& n,
                       const Vec3& ng, Rgb& irradiance) const;
  const Stats& stats() const { return mStats; }
  bool empty() const { return mAreaCount + mPointCount == 0; }

 private:
  struct Entry {
    LampView view = LampView::Sampled;
    uint32_t count = 0;  ///< blockers
    uint32_t first = 0;  ///< into mBlockers
  };
  /// A flat lamp in its own frame: o + u U + v V, normal N (emitting side), offset N . o.
  struct FlatLamp {
    bool closedForm = false;
    bool twoSided = false;
    Rgb emission{0.0f};
    DVec3 o{0.0}, U{0.0}, V{0.0}, N{0.0};
    double offset = 0.0;
    std::vector<DVec3> vertices;                    ///< distinct
    std::vector<std::array<DVec3, 3>> tris;         ///< world
    std::vector<std::array<glm::dvec2, 3>> tris2d;  ///< counter-clockwise in (U, V)
    std::vector<DVec3> hull;  ///< the polygon's convex hull, counter-clockwise in (U, V), world
    bool convex =
        false;  ///< the hull is the lamp (its area is the triangles'): one piece, its boundary's edges only
    std::vector<glm::dvec2> hull2d;
  };
  const Entry& entry(int32_t node, size_t lamp, bool front) const;

  size_t mNodes = 0, mAreaCount = 0, mPointCount = 0;
  std::vector<FlatLamp> mLamps;
  std::vector<Entry> mEntries;  ///< (node * (areas + points) + lamp) * 2 + side
  std::vector<BlockerTriangle> mBlockers;
  Stats mStats;
};

/// Which area lamps are soft: so large from every surface they light that their shadows
/// have no edge a pixel could show, and the solution's gather at the vertices holds their
/// direct light as well as it holds interreflection (docs/hybrid.md, "Soft lamps"). A
/// lamp is soft when every leaf element side that reflects diffusely and sees it fill
/// more than kGrazingViewFactor of its cosine-weighted hemisphere (the unoccluded view
/// factor F from the side's centroid, Lambert's formula over the lamp's triangles that
/// face it, cut to the side's half-space) sees it fill at least kSoftViewFactor, and
/// sees it unoccluded (kSoftnessRays shadow rays to points on the lamp, none blocked): a
/// lamp that surrounds what it lights with nothing in between (a furnace, the inside of
/// an emitting sphere). Where something casts a shadow from it, even a soft one, that
/// shadow is finer than the solution's mesh, and the lamp stays per pixel. Only the
/// first LampVisibility::kMaxLamps area lamps, and lamps of fewer than
/// kMaxSoftnessPairs triangles x element sides, are judged; the rest are sharp. A lamp
/// that lights a side of Lambert exponent n_d != 1 is sharp too: the gather reads the
/// solution as Lambert's, and the exponent's direct light needs the pixel's samples.
constexpr double kSoftViewFactor = 0.5;
constexpr double kGrazingViewFactor = 1e-3;
constexpr uint64_t kMaxSoftnessPairs = uint64_t(1) << 24;
/// Shadow rays per lit side that must all reach the lamp for it to be soft.
constexpr uint32_t kSoftnessRays = 64;
struct LampSoftness {
  LampSet soft;  ///< the soft area lamps
  std::vector<double>
      leastViewFactor;  ///< per area lamp: the least F over the sides it lights (-1: none, or not judged)
  std::vector<bool> judged;           ///< per area lamp: judged (false: too many pairs, or beyond kMaxLamps)
  std::vector<uint64_t> litSides;     ///< per area lamp: element sides with F > kGrazingViewFactor
  std::vector<uint64_t> filledSides;  ///< of those, with F >= kSoftViewFactor
  std::vector<uint64_t>
      exponentSides;           ///< of those, of a material with a Lambert exponent n_d != 1 (any: sharp)
  std::vector<bool> occluded;  ///< per area lamp: some side it lights sees part of it blocked (sharp)
};
/// Runs in `context`'s arena.
LampSoftness judgeLampSoftness(const PreparedScene& scene, const RadiositySolution& solution,
                               const RenderContext& context = {});

}  // namespace radray
