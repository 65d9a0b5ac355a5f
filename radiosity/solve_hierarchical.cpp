// Hierarchical radiosity (Hanrahan, Salzman and Aupperle 1991): links between nodes of
// the element hierarchies, refined by a BF oracle, solved by gathering with push-pull.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <numeric>
#include <optional>
#include <string>
#include <unordered_set>

#include "core/memory.h"
#include "radiosity/form_factor.h"
#include "radiosity/solver_common.h"
#include "raytrace/lights.h"
#include "raytrace/sampler.h"
#include "raytrace/sampling.h"

namespace radray::detail {

namespace {

/// Link budget per element of RadiosityOptions::elementBudget.
constexpr int kLinksPerBudgetElement = 4000;
/// And per input patch: a patch finer than the budget's elements still needs its own
/// near links, which an element budget of a few hundred does not cover. The whole
/// bunny in a box (69,463 patches, budget 256, its bench's bound 0.2) needs 4.48 M
/// links that carry light and holds 7 M at its peak (the budget counts the links kept
/// occluded for the next round too), about 86 a patch beyond the elements' share;
/// without this share its refinement stopped at 2 M links and lost 27 % of the light
/// (docs/radiosity.md 4).
constexpr int kLinksPerPatch = 128;
/// A cluster below the finest element area is still split to its patches while it has
/// at most this many: their links then use the analytic element form factors, which
/// the clusters' point-to-point transfer matches only far away (as finest nodes in the
/// near field, clusters of a few patches cost the Cornell box 6 % and the bunny in a
/// box 10 % of its mean radiosity; at 64, the furnace of a 576-patch ball in a box at
/// budget 32 was 2.3 % off in its mean and 20 % in its worst element, instead of 0.7
/// and 3.4 %). So the floor is a guard for pathologically fine input (tens of
/// thousands of triangles inside one element of the budget), not the default path;
/// the link budget bounds everything else.
constexpr uint32_t kFinestClusterPatches = 16384;
constexpr uint32_t kContactRays = 16;
/// Rays per receiving patch or element side for the near pairs' sampled links
/// (sampleNear): at least kNearRays, doubled up to kNearRaysMax while the receivers of
/// one evaluation take at most kNearRayBudget in all, and the link budget is not spent
/// (a few hundred receivers, as in the Cornell box, get 1,024 each: at 64 its
/// ceiling's mean was 3.8 % off the dense solve's, at 1,024 1.2 %, as with the point
/// kernel before; the classroom, past its budget, 64). Powers of two, so the
/// 4 x (k / 4) strata tile the square.
constexpr uint32_t kNearRays = 64;
constexpr uint32_t kNearRaysMax = 1024;
constexpr uint64_t kNearRayBudget = uint64_t(1) << 22;
/// gatherClusters: links per chunk (at least), and the most chunks.
constexpr size_t kGatherChunkLinks = 16384;
constexpr size_t kGatherChunks = 8;
/// Memory a link holds at the solve's peak, for the memory limit's link budget: the
/// link (32 bytes) in its vector and in the pending one, vectors' doubling, and the
/// elements and sources that the splits behind it add. Measured on the classroom
/// (scenes/classroom): its default solve peaked 1,761 MB with a budget of 22.1 M links.
constexpr uint64_t kBytesPerLink =
    80;  ///< most rays from a receiver cluster's contact patches per cluster pair

struct Link {
  int32_t r = 0, s = 0;    ///< receiver, source node
  uint8_t rs = 0, ss = 0;  ///< their sides
  bool partial = false;    ///< partly visible
  uint8_t grid = 0;        ///< their stratification grid's side per receiver point
  uint16_t rays = 0;       ///< shadow rays cast for f (0: not tested)
  float f = 0.0f;          ///< form factor (receiver-averaged, with visibility)
  float unoccluded = 0.0f;
  float spread = 0.0f;  ///< variation of the unoccluded point values over the receiver
};

/// A node of the cluster tree over the root patches (a bounding-volume hierarchy by
/// median splits); a leaf holds one patch.
struct Cluster {
  Vec3 center{0.0f};
  float radius = 0.0f;
  double area = 0.0;  ///< m^2, of its patches
  int32_t child[2] = {-1, -1};
  int32_t patch = -1;       ///< leaf: the patch node
  float rhoMax = 0.0f;      ///< largest albedo channel of its patches' sides
  uint32_t lo = 0, hi = 0;  ///< its patches: mClusterPatches[lo, hi)
  bool leaf() const { return patch >= 0; }
};

/// A link with a cluster at one end or both. The transfer is the source's intensity
/// toward the receiver, I(w) = sum B A |n.w| / pi (W/sr) over each patch's side facing w,
/// and the irradiance it gives each receiving patch side, rho E |n.w|: with each patch's
/// own cosine to the link's direction w (gatherClusters). Where every patch of a cluster
/// faces the other end with the same side (its normal cone says so), both sums are
/// linear in the normals and come from the cluster's moment, without a walk over its
/// patches. (A 26-direction table stood in for w before: its quantised cosines sent a
/// closed sphere's light to the outside of its patches, 10 % of it at 1,224 triangles.)
enum class ClusterLinkKind : uint8_t { ClusterToElement, ElementToCluster, ClusterToCluster };
struct ClusterLink {
  ClusterLinkKind kind = ClusterLinkKind::ClusterToCluster;
  int32_t r = 0, s = 0;    ///< receiver / source: a cluster or a patch node by kind
  uint8_t rs = 0, ss = 0;  ///< element sides where an end is an element
  /// Facing::Front (Back): every patch of the source cluster turns its front (back) to
  /// the receiver, and its intensity is the cluster's moment dotted with `dir`; Mixed:
  /// summed patch by patch. Likewise `rcvFacing` for a receiver cluster toward the source.
  uint8_t srcFacing = 0, rcvFacing = 0;
  Vec3 dir{0.0f};  ///< unit direction from the source toward the receiver (centre to centre)
  float w = 0.0f;  ///< geometric weight (see gatherClusters)
  /// A cluster receiver: the weight for its patches whose back side faces the source
  /// (`w` is then the front sides'); they differ by the sides' visible fractions.
  float wBack = 0.0f;
};

/// Visible fractions of a cluster link: of the receiver's patch sides facing the source
/// with their front and with their back (equal when the receiver is an element).
struct ClusterVisibility {
  float front = 0.0f, back = 0.0f;
  bool partial = false;  ///< a side's fraction strictly between 0 and 1
};

/// A cluster link before its visibility: rc, sc the clusters sampled for it.
struct PendingCluster {
  ClusterLink link;
  int32_t rc, sc;
};

/// A near pair linked where it stands (bounding spheres that overlap, or a finest
/// cluster's exchange within itself): a receiver and a source, each a cluster (node -1)
/// or an element node under a patch, and the sides the link serves (-1: both). Its
/// transfer is sampled by rays (Hierarchy::sampleNear), not by the clusters' point
/// kernel, which holds only far away.
/// One node side as a solve left it, for the re-solves after a change of the sources'
/// power (resolveHierarchical): they solve for the change of B that the change of b0
/// makes, over the same links, and add it to `b`.
struct BaseSide {
  Rgb b{0.0f};           ///< total radiosity (W/m^2)
  Rgb b0{0.0f};          ///< source term, SideSource::b0()
  Rgb emit{0.0f};        ///< SideSource::emit
  Rgb reflectedH{0.0f};  ///< SideSource::reflectedH after the mirror passes (W/m^2)
  bool ambientTraced = false, seesSpecular = false;
};

struct NearPair {
  int32_t rNode = -1, rc = -1, sNode = -1, sc = -1;
  int8_t rSide = -1, sSide = -1;
};

class Hierarchy {
 public:
  using RgbVec = std::array<Vec3, 3>;  ///< a vector per colour channel
  static constexpr RgbVec kZeroRgbVec{Vec3(0.0f), Vec3(0.0f), Vec3(0.0f)};
  Hierarchy(const PreparedScene& scene, ElementMesh& mesh, const RadiosityOptions& options,
            Observer* observer)
      : mScene(&scene), mMesh(mesh), mOptions(options) {
    mSources.emplace(scene, mesh, options, options.sampleAreaLamps);
    FormFactorOptions fo;
    fo.rulePoints = options.rulePoints;
    fo.raysPerPoint = options.raysPerPoint;
    fo.seed = options.seed;
    mEstimator.emplace(scene, mesh, fo);
    grow();
    // Sources of every existing node (input triangles, aspect splits, patches).
    std::vector<int32_t> all(mMesh.nodeCount());
    std::iota(all.begin(), all.end(), 0);
    StageProgress progress(observer, "radiosity sources", all.size() * 2);
    evaluate(all, &progress);
    for (int32_t p : mMesh.patches()) markPatch(p, p);
    for (int32_t p : mMesh.patches())
      for (int side = 0; side < 2; ++side) pull(p, side);
  }

  uint64_t rays() const { return mRays.load(); }
  uint64_t clusterRays() const { return mClusterRays.load(); }
  uint64_t nearRays() const { return mNearRays.load(); }
  size_t nearPairs() const { return mNearPairs; }
  uint64_t refineRays() const { return mRefineRays.load(); }
  uint64_t sourceRays() const { return mSourceRays.load(); }
  const std::vector<Link>& links() const { return mLinks; }

  /// Subdivides where the lamps' direct light varies more than the error bound.
  void refineLamps(double eps) {
    for (int32_t p : mMesh.patches()) refineLampNode(p, eps);
  }

  /// eps: the link error bound (W/m^2); scale: the radiosity it is relative to (the mean
  /// source radiosity), a floor for the B of sources not lit yet when a link is made.
  void setEpsilon(double eps, double scale) { mEps = eps, mScale = scale; }

  /// Links every pair of patch sides that can exchange light, refining as it goes.
  void linkAll(StageProgress& progress) {
    const auto& patches = mMesh.patches();
    for (size_t a = 0; a < patches.size(); ++a) {
      for (int rs = 0; rs < 2; ++rs) {
        if (maxComponent(src(patches[a], rs).rho) <= 0.0f) continue;
        for (size_t b = 0; b < patches.size(); ++b)
          for (int ss = 0; ss < 2; ++ss)
            if (src(patches[b], ss).active()) refine(patches[a], rs, patches[b], ss);
      }
      if ((a & 15) == 0) progress.report(double(a) / patches.size());
    }
  }

  /// Builds the cluster tree and links from its root's self-link down: the initial
  /// linking costs about n log n pairs instead of the n^2 of linkAll().
  void linkClustered(StageProgress& progress) {
    buildClusters();
    updateClusterBounds();
    if (mClusters.empty()) return;
    // The walk's progress: each call's share of the whole, split evenly among the calls
    // it makes (a rough clock: subtrees differ in cost, but it moves and never goes back).
    mLinkProgress = &progress;
    refineClusters(0, 0, 0.0, 1.0);
    mLinkProgress = nullptr;
  }

  size_t clusterLinkCount() const { return mCLinks.size(); }

  /// Form factors of the finest links and visibility of the cluster links found by the
  /// last refinement, in parallel; links that carry nothing are dropped.
  void evaluatePending(StageProgress& progress) {
    evaluateNear(nullptr);
    std::vector<FormFactorSample> f(mPending.size());
    std::atomic<uint64_t> rays{0};
    // The element links, then the cluster links (whose partly visible pairs split into
    // more; the progress counts the first batch's).
    progress.range(0.0, mPendingC.empty() ? 1.0 : 0.8, mPending.size());
    parallelFor(
        mPending.size(), mOptions.threads,
        [&](size_t i) {
          const Link& l = mPending[i];
          f[i] = mEstimator->estimate(l.r, l.rs, l.s, l.ss, raysPerUnitF(l.r, l.rs, l.s, l.ss));
          rays += f[i].rays;
        },
        &progress);
    for (size_t i = 0; i < mPending.size(); ++i) {
      if (!(f[i].f > 0.0)) continue;
      Link l = mPending[i];
      l.f = static_cast<float>(f[i].f);
      l.unoccluded = static_cast<float>(f[i].unoccluded);
      l.spread = static_cast<float>(f[i].spread);
      l.partial = f[i].partial;
      l.rays = static_cast<uint16_t>(std::min<uint32_t>(f[i].rays, 65535u));
      l.grid = static_cast<uint8_t>(std::min(f[i].grid, 255));
      mLinks.push_back(l);
    }
    std::vector<Link>().swap(mPending);  // its capacity too: the next round's links need the room
    // Cluster links: one visible fraction per pair and receiving side (the receiver's
    // patches facing the source with their front, and those facing it with their back)
    // spreads the transfer over those patch sides, hidden ones included (the inside of
    // a closed box, and from there the floor under it). A pair partly visible on a side
    // splits its receiver cluster until the fractions are 0 or 1 or the receiver is a
    // patch, whose fraction is sampled on the side the link serves. Per side, and with
    // the pairs weighted by the source's B (clusterVisibility): the back sides of a
    // closed two-sided mesh (the bunny's inside) see only each other, in the dark, and
    // one plain fraction for both sides was partial at every level down to the patches
    // (3.2 times the cluster links of the first 16,000 bunny triangles, unbudgeted).
    // Each pass over the pending cluster links takes half the stage left (the splits of
    // partly visible pairs make the next pass).
    double at = mPending.empty() && f.empty() ? 0.0 : 0.8;
    while (!mPendingC.empty()) {
      std::vector<PendingCluster> work;
      work.swap(mPendingC);
      std::vector<ClusterVisibility> v(work.size());
      const double next = at + 0.5 * (1.0 - at);
      progress.range(at, next, work.size());
      at = next;
      parallelFor(
          work.size(), mOptions.threads, [&](size_t i) { v[i] = clusterVisibility(work[i]); }, &progress);
      for (size_t i = 0; i < work.size(); ++i) {
        if (!(v[i].front > 0.0f) && !(v[i].back > 0.0f)) continue;
        if (v[i].partial && !budgetSpent() && splitPartlyVisible(work[i].link)) continue;
        ClusterLink l = work[i].link;
        l.wBack = l.w * v[i].back;
        l.w *= v[i].front;
        mCLinks.push_back(l);
      }
    }
    std::vector<PendingCluster>().swap(mPendingC);
    mRays += rays.load();
    progress.finish();
  }

  /// Re-examines every link with the current radiosities and splits those whose error
  /// now exceeds the bound.
  void rerefine(StageProgress& progress) {
    const size_t total = mCLinks.size() + mLinks.size();
    size_t done = 0;
    auto tick = [&] {
      if ((++done & 4095) == 0) progress.report(0.9 * double(done) / double(total));
    };
    if (!mClusters.empty()) {
      updateClusterBounds();
      std::vector<ClusterLink> oldC;
      oldC.swap(mCLinks);
      for (const ClusterLink& l : oldC) {
        tick();
        const int32_t rc = l.kind == ClusterLinkKind::ClusterToElement ? mLeafOf[mPatchOf[l.r]] : l.r;
        const int32_t sc = l.kind == ClusterLinkKind::ElementToCluster ? mLeafOf[mPatchOf[l.s]] : l.s;
        if (clusterBound(rc, sc) > mEps) {
          // Re-refine this pair; its other side combinations, if linked, come back too,
          // so drop the siblings of the same cluster pair first.
          const uint64_t key = (uint64_t(uint32_t(rc)) << 32) | uint32_t(sc);
          if (mRedone.insert(key).second) refineClusters(rc, sc);
        } else {
          mCLinks.push_back(l);
        }
      }
      mRedone.clear();
    }
    std::vector<Link> old;
    old.swap(mLinks);
    for (const Link& l : old) {
      tick();
      const Decision d = decide(l.r, l.s, errorTerms(l));
      if (d != Decision::Link) {
        splitAndRefine(l.r, l.rs, l.s, l.ss, d == Decision::SplitReceiver);
      } else if (l.grid > 0 && l.grid < raysGrid(l)) {
        // Its source is brighter now than when its rays were chosen: sample its
        // visibility again with as many as it now carries (evaluatePending).
        Link again;
        again.r = l.r, again.s = l.s, again.rs = l.rs, again.ss = l.ss;
        mPending.push_back(again);
      } else {
        mLinks.push_back(l);
      }
    }
  }

  /// Gathering with push-pull, one patch after another (Gauss-Seidel order over the
  /// patches). The change of an iteration is sum A |dB| / sum A (B - emitted) over the
  /// leaves; it stops when the geometric estimate of the remaining change is below tol
  /// (ConvergenceTest).
  bool solve(double tol, int maxIterations, std::vector<double>& history, StageProgress& progress) {
    // Group the links by the receiver's root patch.
    std::sort(mLinks.begin(), mLinks.end(),
              [&](const Link& a, const Link& b) { return mPatchOf[a.r] < mPatchOf[b.r]; });
    const auto& patches = mMesh.patches();
    std::vector<size_t> start(mMesh.nodeCount() + 1, 0);
    for (const Link& l : mLinks) ++start[mPatchOf[l.r] + 1];
    for (size_t i = 1; i < start.size(); ++i) start[i] += start[i - 1];
    ConvergenceTest test;
    for (int it = 0; it < maxIterations; ++it) {
      mMaxDelta = 0.0;
      mMaxB = 0.0;
      if (!mCLinks.empty()) gatherClusters(mB, mG);
      for (int32_t p : patches) {
        for (size_t k = start[p]; k < start[p + 1]; ++k) {
          const Link& l = mLinks[k];
          G(l.r, l.rs) += src(l.r, l.rs).rho * (l.f * B(l.s, l.ss));
        }
        for (int side = 0; side < 2; ++side) pushPull(p, side, Rgb(0.0f));
      }
      const double delta = mMaxB > 0.0 ? mMaxDelta / mMaxB : 0.0;
      history.push_back(delta);
      if (test.converged(delta, tol)) {
        progress.finish();
        return true;
      }
      // The change falls about geometrically: its logarithm from the first toward the
      // tolerance is the clock (or the iterations, if they run out sooner).
      const double first = history.front();
      const double byChange =
          first > tol && delta > 0.0 ? std::log(first / delta) / std::log(first / tol) : 0.0;
      progress.report(std::min(0.99, std::max(byChange, double(it + 1) / maxIterations)));
    }
    progress.finish();
    return false;
  }

  /// The mirror passes: gathers again, from `from` (this solve's result), the diffuse
  /// light that mirrors and glossy lobes pass to the leaves (SideSource::reflectedH,
  /// SourceEvaluator::regather), on the leaf sides whose cosine rays met a mirror or a
  /// lobe (all of them where the rays did not run yet). Returns the change of the
  /// leaves' source term relative to their reflected radiosity: sum A |rho dH| /
  /// sum A (B - emitted), largest channel.
  double regather(const RadiositySolution& from, StageProgress& progress) {
    std::vector<size_t> todo;
    double reflected = 0.0;
    for (int32_t i = 0; i < static_cast<int32_t>(mMesh.nodeCount()); ++i) {
      if (!mMesh.node(i).leaf()) continue;
      for (int side = 0; side < 2; ++side) {
        const SideSource& s = mSrc[idx(i, side)];
        if (!(maxComponent(s.rho) > 0.0f)) continue;
        reflected += mMesh.node(i).area * double(maxComponent(glm::max(B(i, side) - s.emit, Rgb(0.0f))));
        if (!s.ambientTraced || s.seesSpecular) todo.push_back(idx(i, side));
      }
    }
    std::vector<double> change(todo.size(), 0.0);
    progress.range(0.0, 1.0, todo.size());
    parallelFor(
        todo.size(), mOptions.threads,
        [&](size_t k) {
          const int32_t node = static_cast<int32_t>(todo[k] / 2);
          SideSource& s = mSrc[todo[k]];
          const Rgb before = s.reflectedH;
          uint64_t r = 0;
          mSources->regather(node, int(todo[k] % 2), from, s, r);
          mSourceRays += r;
          change[k] = mMesh.node(node).area * double(maxComponent(glm::abs(s.rho * (s.reflectedH - before))));
        },
        &progress);
    mRegathered += todo.size();
    double sum = 0.0;
    for (double c : change) sum += c;
    return reflected > 0.0 ? sum / reflected : 0.0;
  }
  size_t regathered() const { return mRegathered; }

  // ---- re-solving after a change of the sources' power (resolveHierarchical) -------

  /// Frees what only the refinement needs, once the solve is done and the hierarchy is
  /// kept for re-solves: the form-factor estimator and the work queues.
  void keepForResolve() {
    mEstimator.reset();
    std::vector<Link>().swap(mPending);
    std::vector<WorkPair>().swap(mWork);
    std::vector<PendingCluster>().swap(mPendingC);
    std::vector<NearPair>().swap(mNear);
    std::unordered_set<uint64_t>().swap(mRedone);
    std::vector<std::vector<Rgb>>().swap(mChunkG);
    std::vector<std::vector<RgbVec>>().swap(mChunkIncident);
    mLinks.shrink_to_fit();
    mCLinks.shrink_to_fit();
  }

  /// Bytes the kept hierarchy holds (its vectors' capacities; the mesh is counted apart).
  uint64_t bytes() const {
    auto v = [](const auto& x) { return uint64_t(x.capacity()) * sizeof(x[0]); };
    return v(mLinks) + v(mCLinks) + v(mSrc) + v(mB) + v(mG) + v(mPatchOf) + v(mClusters) + v(mLeafOf) +
           v(mClusterPos) + v(mMoment) + v(mIncident) + v(mNormalCones) + v(mBmax) + v(mCones) +
           v(mClusterPatches) + v(mContactPatches) + v(mContactPrefix);
  }

  /// The sides as they stand (after the solve and its mirror passes).
  std::vector<BaseSide> snapshot() const {
    std::vector<BaseSide> out(mSrc.size());
    for (size_t i = 0; i < mSrc.size(); ++i)
      out[i] = {
          mB[i], mSrc[i].b0(), mSrc[i].emit, mSrc[i].reflectedH, mSrc[i].ambientTraced, mSrc[i].seesSpecular};
    return out;
  }

  /// Points the hierarchy at `scene` (the geometry, materials, lamps and emitters of the
  /// one it was solved for; only their power differs) and evaluates the leaves' source
  /// terms there again: the same sample points and rays as the solve's, so the same bits
  /// where the power is the same. (The gathers read the leaves' sources and every
  /// node's reflectance, which the power does not change; the inner nodes' sources
  /// served the refinement only.) `reflected`: the sides take the base's reflected light
  /// (its mirror passes' last gather) as their start, which the re-solve's passes redo.
  void rebind(const PreparedScene& scene, const std::vector<BaseSide>& base, bool reflected,
              StageProgress& progress) {
    mScene = &scene;
    mSources.emplace(scene, mMesh, mOptions, mOptions.sampleAreaLamps);
    const std::vector<int32_t> leaves = mMesh.collectLeaves();
    progress.range(0.0, 1.0, leaves.size() * 2);
    evaluate(leaves, &progress);
    if (reflected)
      for (size_t i = 0; i < mSrc.size(); ++i) {
        mSrc[i].reflectedH = base[i].reflectedH;
        mSrc[i].ambientTraced = base[i].ambientTraced;
        mSrc[i].seesSpecular = base[i].seesSpecular;
      }
  }

  /// Gathers the correction dB = (I - T)^-1 (b0 - base b0) over the links as they stand
  /// (T: the links' transfer, linear in B), from `dB` as its start, to tolerance `tol`
  /// relative to the correction's own size; then B = base B + dB. With b0 unchanged the
  /// correction is 0 at once and B the base's bit for bit.
  bool solveCorrection(const std::vector<BaseSide>& base, std::vector<Rgb>& dB, double tol, int maxIterations,
                       std::vector<double>& history, StageProgress& progress) {
    mB.swap(dB);
    mBase = &base;
    struct Reset {  // also when the solve throws Cancelled
      const std::vector<BaseSide>*& base;
      ~Reset() { base = nullptr; }
    } reset{mBase};
    const bool ok = solve(tol, maxIterations, history, progress);
    mBase = nullptr;
    mB.swap(dB);
    for (size_t i = 0; i < mB.size(); ++i) mB[i] = base[i].b + dB[i];
    return ok;
  }

  /// The area-weighted mean source term (emission or rho * lamp and ambient
  /// irradiance, largest channel) over the active sides of the patches, W/m^2.
  double meanSourceRadiosity() const {
    double sum = 0.0, area = 0.0;
    for (int32_t p : mMesh.patches())
      for (int side = 0; side < 2; ++side) {
        const SideSource& s = mSrc[idx(p, side)];
        if (!s.active() && !(maxComponent(s.emitSampled) > 0.0f)) continue;
        // The sampled area lamps count by their emission, as the linked ones do, and not
        // by their first bounce (areaH): the bound is the same however the lamp is lit in.
        sum += mMesh.node(p).area * double(maxComponent(s.b0() - s.rho * s.areaH + s.emitSampled));
        area += mMesh.node(p).area;
      }
    if (!(area > 0.0)) return 0.0;
    // Point and spot lamps: their flux spread over the surfaces (the patch samples can
    // miss a narrow spot altogether).
    double flux = 0.0, rhoSum = 0.0;
    for (const PointLight& l : mScene->lights) {
      const double i = maxComponent(l.intensity);
      if (l.type == LightType::Point) flux += 4.0 * kPi * i;
      if (l.type == LightType::Spot) flux += 2.0 * kPi * (1.0 - l.cosCutoff) * i;
    }
    for (int32_t p : mMesh.patches())
      rhoSum += mMesh.node(p).area * double(maxComponent(mSrc[idx(p, 0)].rho));
    return std::max(sum / area, flux * (rhoSum / area) / area);
  }

  /// B, direct and emitted of every node and side (index node * 2 + side).
  std::vector<SideValues> store() {
    const size_t nn = mMesh.nodeCount();
    // Emission pulled up the trees, gathered once over the links, pushed down: the
    // first bounce of the area emitters.
    std::vector<Rgb> em(nn * 2, Rgb(0.0f)), g(nn * 2, Rgb(0.0f)), direct(nn * 2, Rgb(0.0f));
    for (int32_t p : mMesh.patches())
      for (int side = 0; side < 2; ++side) pullEmission(p, side, em);
    for (const Link& l : mLinks) g[idx(l.r, l.rs)] += src(l.r, l.rs).rho * (l.f * em[idx(l.s, l.ss)]);
    if (!mCLinks.empty()) gatherClusters(em, g);
    for (int32_t p : mMesh.patches())
      for (int side = 0; side < 2; ++side) pushDirect(p, side, Rgb(0.0f), g, direct);
    // The sampled area lamps' emission (not in the solve's B: its light came in as the
    // receivers' areaH) is added back to their total and emitted.
    std::vector<Rgb> sampled;
    if (mSources->samplesAreaLamps()) {
      sampled.assign(nn * 2, Rgb(0.0f));
      for (int32_t p : mMesh.patches())
        for (int side = 0; side < 2; ++side) pullEmission(p, side, sampled, true);
    }
    std::vector<SideValues> out(nn * 2);
    for (size_t i = 0; i < nn * 2; ++i) {
      const Rgb extra = sampled.empty() ? Rgb(0.0f) : sampled[i];
      out[i].total = mB[i] + extra;
      out[i].direct = direct[i];
      out[i].emitted = em[i] + extra;
    }
    return out;
  }

 private:
  static size_t idx(int32_t node, int side) { return static_cast<size_t>(node) * 2 + side; }

  // ---- clusters -------------------------------------------------------------------

  void buildClusters() {
    std::vector<int32_t> ps(mMesh.patches().begin(), mMesh.patches().end());
    // Only patches that take part (reflect or emit on some side).
    ps.erase(std::remove_if(ps.begin(), ps.end(),
                            [&](int32_t p) { return !src(p, 0).active() && !src(p, 1).active(); }),
             ps.end());
    if (ps.empty()) return;
    mLeafOf.assign(mMesh.nodeCount(), -1);
    mClusters.reserve(ps.size() * 2);
    buildCluster(ps, 0, ps.size());
    mClusterPatches = std::move(ps);  // each cluster's patches are one range of it
    mClusterPos.assign(mMesh.nodeCount(), -1);
    for (size_t i = 0; i < mClusterPatches.size(); ++i)
      mClusterPos[static_cast<size_t>(mClusterPatches[i])] = static_cast<int32_t>(i);
    // The contact patches in cluster order (clusterVisibility's extra rays).
    mContactPrefix.assign(mClusterPatches.size() + 1, 0);
    mContactPatches.clear();
    for (size_t i = 0; i < mClusterPatches.size(); ++i) {
      const bool contact = mMesh.node(mClusterPatches[i]).contactEdges != 0;
      if (contact) mContactPatches.push_back(mClusterPatches[i]);
      mContactPrefix[i + 1] = mContactPrefix[i] + (contact ? 1u : 0u);
    }
    mMoment.assign(mClusters.size() * 2, kZeroRgbVec);
    mIncident.assign(mClusters.size() * 2, kZeroRgbVec);
    mBmax.assign(mClusters.size() * 2, 0.0f);
    buildCones();
  }

  int32_t buildCluster(std::vector<int32_t>& ps, size_t lo, size_t hi) {
    const int32_t id = static_cast<int32_t>(mClusters.size());
    mClusters.emplace_back();
    Vec3 bmin(std::numeric_limits<float>::infinity()), bmax(-std::numeric_limits<float>::infinity());
    double area = 0.0;
    float rho = 0.0f;
    for (size_t i = lo; i < hi; ++i) {
      const ElementNode& n = mMesh.node(ps[i]);
      for (int k = 0; k < 3; ++k) bmin = glm::min(bmin, n.p[k]), bmax = glm::max(bmax, n.p[k]);
      area += n.area;
      rho = std::max({rho, maxComponent(src(ps[i], 0).rho), maxComponent(src(ps[i], 1).rho)});
    }
    Cluster c;
    c.center = 0.5f * (bmin + bmax);
    c.radius = 0.5f * glm::length(bmax - bmin);
    c.area = area;
    c.rhoMax = rho;
    c.lo = static_cast<uint32_t>(lo);
    c.hi = static_cast<uint32_t>(hi);
    if (hi - lo == 1) {
      c.patch = ps[lo];
      mLeafOf[ps[lo]] = id;
      mClusters[id] = c;
      return id;
    }
    // Median split of the centroids along the longest axis of the box.
    const Vec3 ext = bmax - bmin;
    const int axis = ext.x >= ext.y && ext.x >= ext.z ? 0 : ext.y >= ext.z ? 1 : 2;
    const size_t mid = lo + (hi - lo) / 2;
    std::nth_element(ps.begin() + lo, ps.begin() + mid, ps.begin() + hi, [&](int32_t a, int32_t b) {
      return mMesh.node(a).centroid()[axis] < mMesh.node(b).centroid()[axis];
    });
    mClusters[id] = c;
    const int32_t c0 = buildCluster(ps, lo, mid);
    const int32_t c1 = buildCluster(ps, mid, hi);
    mClusters[id].child[0] = c0;
    mClusters[id].child[1] = c1;
    return id;
  }

  /// Largest radiosity (max channel, both sides) under each cluster; children follow
  /// their parents in the array, so one backward pass suffices.
  void updateClusterBounds() {
    for (size_t i = mClusters.size(); i-- > 0;) {
      const Cluster& c = mClusters[i];
      for (int side = 0; side < 2; ++side) {
        // B of a patch is an average: its brightest element may be brighter.
        mBmax[i * 2 + side] =
            c.leaf() ? subtreeMaxB(c.patch, side)
                     : std::max(mBmax[size_t(c.child[0]) * 2 + side], mBmax[size_t(c.child[1]) * 2 + side]);
      }
    }
  }

  float subtreeMaxB(int32_t node, int side) {
    const ElementNode& n = mMesh.node(node);
    float m = maxComponent(B(node, side));
    for (int c = 0; c < n.childCount; ++c) m = std::max(m, subtreeMaxB(n.firstChild + c, side));
    return m;
  }

  /// Per cluster and side (front: along each patch's normal, back: against it), the
  /// cone of the normals of the patches whose side is active: axis and half angle
  /// (pi: no bound, or no active side).
  struct Cone {
    Vec3 axis{0.0f, 0.0f, 1.0f};
    float halfAngle = kPi;
    bool any = false;
  };
  /// The cone of cluster c's patch normals: of the sides `side` that are active, or of
  /// every patch's front normal for side -1 (facing()). No bound (pi) where they cancel.
  Cone coneOf(const Cluster& c, int side) {
    auto normal = [&](int32_t p, Vec3& n) {
      if (side >= 0 && !src(p, side).active()) return false;
      n = side == 1 ? -mMesh.node(p).n : mMesh.node(p).n;
      return true;
    };
    Cone cone;
    Vec3 sum(0.0f), n;
    for (uint32_t k = c.lo; k < c.hi; ++k)
      if (normal(mClusterPatches[k], n)) cone.any = true, sum += mMesh.node(mClusterPatches[k]).area * n;
    const float len = glm::length(sum);
    if (!cone.any || !(len > 1e-12f * float(c.area))) return cone;
    cone.axis = sum / len;
    float worst = 0.0f;
    for (uint32_t k = c.lo; k < c.hi; ++k)
      if (normal(mClusterPatches[k], n))
        worst = std::max(worst, std::acos(glm::clamp(glm::dot(n, cone.axis), -1.0f, 1.0f)));
    cone.halfAngle = worst;
    return cone;
  }
  void buildCones() {
    mCones.assign(mClusters.size() * 2, Cone{});
    mNormalCones.assign(mClusters.size(), Cone{});
    for (size_t i = 0; i < mClusters.size(); ++i) {
      mNormalCones[i] = coneOf(mClusters[i], -1);
      for (int side = 0; side < 2; ++side) mCones[i * 2 + side] = coneOf(mClusters[i], side);
    }
  }

  /// Which side of every patch of cluster c faces the unit direction w (Facing::Front or
  /// Back), or Facing::Mixed when the normal cone does not decide it. A margin of 1e-3
  /// rad keeps patches at grazing incidence out of the linear sums.
  enum Facing : uint8_t { kMixed = 0, kFront = 1, kBack = 2 };
  uint8_t facing(int32_t c, const Vec3& w) const {
    const Cone& cone = mNormalCones[size_t(c)];
    if (!(cone.halfAngle < 0.5f * kPi)) return kMixed;
    const float angle = std::acos(glm::clamp(glm::dot(cone.axis, w), -1.0f, 1.0f));
    if (angle + cone.halfAngle < 0.5f * kPi - 1e-3f) return kFront;
    if ((kPi - angle) + cone.halfAngle < 0.5f * kPi - 1e-3f) return kBack;
    return kMixed;
  }

  /// Largest radiosity of cluster sc's sides that can face a receiver in the sphere
  /// (centre, radius): a side whose normal cone points away from every direction toward
  /// it sends nothing there (the far side of a convex object: without this test every
  /// patch pair on a tessellated sphere was refined down to the patches).
  double facingBmax(int32_t sc, const Vec3& centre, float radius) const {
    const Cluster& s = mClusters[sc];
    const Vec3 d = centre - s.center;
    const float dist = glm::length(d);
    double b = 0.0;
    for (int side = 0; side < 2; ++side) {
      const Cone& cone = mCones[size_t(sc) * 2 + side];
      if (!cone.any) continue;
      bool facing = true;
      if (cone.halfAngle < kPi && dist > radius + s.radius) {
        const float beta = std::asin(std::min(1.0f, (radius + s.radius) / dist));
        const float angle = std::acos(glm::clamp(glm::dot(cone.axis, d / dist), -1.0f, 1.0f));
        facing = angle - cone.halfAngle - beta < 0.5f * kPi;
      }
      if (facing) b = std::max(b, double(mBmax[size_t(sc) * 2 + side]));
    }
    return b;
  }

  /// The BF estimate of a link between clusters rc and sc: rho_max B_max A_s / (pi d^2)
  /// (all of the source facing the receiver), d the distance of their centres; clusters
  /// whose bounding spheres overlap are always split.
  double clusterBound(int32_t rc, int32_t sc) const {
    const Cluster& r = mClusters[rc];
    const Cluster& s = mClusters[sc];
    if (rc == sc) return std::numeric_limits<double>::infinity();
    const double d = glm::length(r.center - s.center);
    if (d <= r.radius + s.radius) return std::numeric_limits<double>::infinity();
    return double(r.rhoMax) * facingBmax(sc, r.center, r.radius) * s.area / (kPi * d * d);
  }

  /// A cluster is split while its halves are at least the finest element area (the
  /// element budget) or it holds at most kFinestClusterPatches patches; otherwise it is
  /// a finest node like a finest element, and links to it are made whatever their
  /// error: input triangles far smaller than the budget's elements are not linked
  /// pairwise (n^2 pairs within each finest element's area).
  bool canSplitCluster(int32_t c) const {
    const Cluster& k = mClusters[c];
    return !k.leaf() && (k.area >= 2.0 * mOptions.minElementArea || k.hi - k.lo <= kFinestClusterPatches);
  }

  /// Refines the pair rc <- sc; [at, at + width) is its share of the linking stage's
  /// clock (width 0: not on the clock).
  void refineClusters(int32_t rc, int32_t sc, double at = 0.0, double width = 0.0) {
    refineClusterPair(rc, sc, at, width);
    if (mLinkProgress && width >= 1.0 / StageProgress::kSteps) mLinkProgress->report(0.95 * (at + width));
  }
  void refineClusterPair(int32_t rc, int32_t sc, double at, double width) {
    chargeBudget(1);
    const Cluster& r = mClusters[rc];
    const Cluster& s = mClusters[sc];
    if (r.rhoMax <= 0.0f) return;  // nothing there reflects
    if (r.leaf() && s.leaf()) {
      const int32_t pr = r.patch, ps = s.patch;
      for (int rs = 0; rs < 2; ++rs) {
        if (maxComponent(src(pr, rs).rho) <= 0.0f) continue;
        for (int ss = 0; ss < 2; ++ss)
          // Side pairs whose planes do not face each other are not queued (processWork
          // would drop them unexamined) and do not count against the budget: a closed
          // two-sided mesh has four side pairs per near patch pair, mostly facing away.
          if (src(ps, ss).active() && mEstimator->mayInteract(pr, rs, ps, ss))
            refine(pr, rs, ps, ss), chargeBudget(1);  // queued pairs count
      }
      return;
    }
    if (budgetSpent()) {
      // Past the budget: link where it stands. A cluster's exchange within itself is its
      // children's with each other, linked where they stand, and each child's within
      // itself, recursively: two links a cluster (linear), not dropped (which lost the
      // bunny's and its box's interreflection, 60% of the light, once the budget ran out
      // near the root). A finest cluster's within itself is below the resolution, as
      // within the budget.
      if (rc != sc) {
        addClusterLinks(rc, sc);
      } else if (!r.leaf() && canSplitCluster(rc)) {
        const int32_t a = r.child[0], b = r.child[1];
        addClusterLinks(a, b);
        addClusterLinks(b, a);
        refineClusters(a, a, at, 0.5 * width);
        refineClusters(b, b, at + 0.5 * width, 0.5 * width);
      } else if (!r.leaf()) {
        addNear({-1, rc, -1, rc});  // a finest cluster: its patches' exchange, sampled
      }
      return;
    }
    const bool splitableR = canSplitCluster(rc), splitableS = canSplitCluster(sc);
    if (rc == sc) {
      // A finest cluster's exchange within itself (its patches', which a finest element,
      // flat, does not have) is sampled by rays: dropping it lost a furnace's light.
      if (!splitableR) {
        addNear({-1, rc, -1, rc});
        return;
      }
      for (int a = 0; a < 2; ++a)
        for (int b = 0; b < 2; ++b)
          refineClusters(r.child[a], r.child[b], at + (2 * a + b) * 0.25 * width, 0.25 * width);
      return;
    }
    if (clusterBound(rc, sc) <= mEps || budgetSpent()) {
      addClusterLinks(rc, sc);
      return;
    }
    if (r.leaf() && !splitableS) {
      // A patch receiving from a finest cluster: refine the patch's elements instead.
      refineElementFromCluster(r.patch, sc);
      return;
    }
    if (s.leaf() && !splitableR) {
      // A finest cluster receiving from a patch: refine the patch's elements instead.
      refineClusterFromElement(rc, s.patch);
      return;
    }
    if (!splitableR && !splitableS) {
      addClusterLinks(rc, sc);  // finest at both ends
      return;
    }
    const bool splitR = splitableR && (!splitableS || r.radius >= s.radius);
    if (splitR) {
      const int32_t c0 = r.child[0], c1 = r.child[1];
      refineClusters(c0, sc, at, 0.5 * width);
      refineClusters(c1, sc, at + 0.5 * width, 0.5 * width);
    } else {
      const int32_t c0 = s.child[0], c1 = s.child[1];
      refineClusters(rc, c0, at, 0.5 * width);
      refineClusters(rc, c1, at + 0.5 * width, 0.5 * width);
    }
  }

  /// Finest cluster rc receiving from element node `sn` (under a patch): the source
  /// element splits while the transfer's bound exceeds the error bound and it may.
  void refineClusterFromElement(int32_t rc, int32_t sn) {
    chargeBudget(1);
    const ElementNode& n = mMesh.node(sn);
    const Cluster& r = mClusters[rc];
    const Vec3 c = n.centroid();
    const float rad = boundingRadius(n);
    const double d = glm::length(c - r.center);
    const double b = std::max(maxComponent(B(sn, 0)), maxComponent(B(sn, 1)));
    const double bound = d <= rad + r.radius ? std::numeric_limits<double>::infinity()
                                             : double(r.rhoMax) * b * n.area / (kPi * d * d);
    if (bound <= mEps || budgetSpent() || !canSplit(sn)) {
      addClusterElementLinks(rc, sn);
      return;
    }
    const int32_t first = split(sn);
    for (int k = 0; k < 4; ++k) refineClusterFromElement(rc, first + k);
  }

  /// Finest cluster rc receiving from element node sn: its exact intensity
  /// B A max(0, n.w) / pi toward the cluster.
  void addClusterElementLinks(int32_t rc, int32_t sn, int side = -1) {
    const Cluster& r = mClusters[rc];
    const ElementNode& n = mMesh.node(sn);
    const Vec3 d = r.center - n.centroid();
    const float dist = glm::length(d), rad = boundingRadius(n);
    if (dist <= rad + r.radius) {
      addNear({-1, rc, sn, -1, -1, static_cast<int8_t>(side)});
      return;
    }
    if (!(dist > 0.0f)) return;
    const Vec3 w = d / dist;
    ClusterLink l;
    l.rcvFacing = facing(rc, -w);
    l.dir = w;
    for (int ss = 0; ss < 2; ++ss) {
      if (!src(sn, ss).active() || (side >= 0 && ss != side)) continue;
      const float cs = glm::dot(ss ? -n.n : n.n, w);
      if (cs <= 0.0f) continue;
      l.kind = ClusterLinkKind::ElementToCluster;
      l.r = rc, l.s = sn, l.ss = static_cast<uint8_t>(ss);
      l.w = n.area * cs * kInvPi * kernel(dist, rad);
      mPendingC.push_back({l, rc, mLeafOf[mPatchOf[sn]]});
    }
  }

  /// Element node `rn` (under a patch) receiving from cluster sc: the same bound as
  /// between clusters with the element's bounding sphere; the element splits (4-way)
  /// while it exceeds the bound and may, the source cluster while it is larger and may.
  void refineElementFromCluster(int32_t rn, int32_t sc) {
    chargeBudget(1);
    const ElementNode& n = mMesh.node(rn);
    const Cluster& s = mClusters[sc];
    const Vec3 c = n.centroid();
    const float rad = boundingRadius(n);
    const double d = glm::length(c - s.center);
    const double rho = std::max(maxComponent(src(rn, 0).rho), maxComponent(src(rn, 1).rho));
    const double bound = d <= rad + s.radius ? std::numeric_limits<double>::infinity()
                                             : rho * facingBmax(sc, c, rad) * s.area / (kPi * d * d);
    const bool splitableS = canSplitCluster(sc);
    if (bound <= mEps || budgetSpent() || (!canSplit(rn) && !splitableS)) {
      addElementClusterLinks(rn, sc);
      return;
    }
    if (splitableS && (s.radius >= rad || !canSplit(rn))) {
      refineElementFromCluster(rn, s.child[0]);
      refineElementFromCluster(rn, s.child[1]);
      return;
    }
    const int32_t first = split(rn);
    for (int k = 0; k < 4; ++k) refineElementFromCluster(first + k, sc);
    for (int side = 0; side < 2; ++side) pull(rn, side);
  }

  /// A uniformly distributed point (by area) of cluster c, as a surface point.
  SurfacePoint randomPoint(int32_t c, Pcg32& rng, int32_t& patch) const {
    while (!mClusters[c].leaf()) {
      const Cluster& k = mClusters[c];
      const double a0 = mClusters[k.child[0]].area;
      c = rng.next1D() * (a0 + mClusters[k.child[1]].area) < a0 ? k.child[0] : k.child[1];
    }
    patch = mClusters[c].patch;
    const Vec2 u = rng.next2D();
    const double su = std::sqrt(double(u.x));
    return nodeSurfacePoint(*mScene, mMesh.node(patch), glm::dvec3(1.0 - su, u.y * su, su * (1.0 - u.y)));
  }

  /// Visible fraction of the transfer between the two clusters: shadow rays between
  /// random points, each weighted by the point-to-point kernel |cos_x| |cos_y| / r^2 of
  /// the sides that take part (a reflecting side at x, an active side at y facing each
  /// other). Pairs that do not face each other carry nothing in the transfer, whose
  /// cosines already drop them; counting their (blocked) rays as well darkened curved
  /// clusters twice. rSide / sSide >= 0: only pairs whose receiver / source side is that.
  ClusterVisibility clusterVisibility(int32_t rc, int32_t sc, int rSide = -1, int sSide = -1) {
    // Rays as the transfer needs them (as raysPerUnitF does for element links): the
    // link's bound T = rho_r B_s A_s / (pi d^2), B_s floored by the mean source radiosity,
    // and (T / eps)^2 rays, at least 3, at most 3 raysPerPoint: the visible fraction's
    // error, about 1 / (2 sqrt(n)), then moves the transfer by less than half the bound.
    const int nMax = std::max(1, 3 * std::max(1, mOptions.raysPerPoint));
    int n = nMax;
    if (mEps > 0.0) {
      const Cluster& r = mClusters[rc];
      const Cluster& s = mClusters[sc];
      const double d = glm::length(r.center - s.center);
      if (d > r.radius + s.radius) {
        const double t =
            double(r.rhoMax) * std::max(facingBmax(sc, r.center, r.radius), mScale) * s.area / (kPi * d * d);
        n = static_cast<int>(
            glm::clamp(std::ceil((t / mEps) * (t / mEps)), double(std::min(3, nMax)), double(nMax)));
      }
    }
    Pcg32 rng(hashCombine(mOptions.seed ^ 0xc1u, (uint64_t(uint32_t(rc)) << 32) | uint32_t(sc)));
    double wPass[2] = {0.0, 0.0}, wAll[2] = {0.0, 0.0};  // by the receiving side
    double bPass[2] = {0.0, 0.0}, bAll[2] = {0.0, 0.0};  // the same weighted by the source side's B
    int cast = 0;
    // Draws rejected by the side filter or with kernel 0 cast no ray; as many draws as
    // the full count had, so that fewer rays do not drop links whose valid pairs are rare.
    for (int i = 0; i < 4 * nMax && cast < n; ++i) {
      int32_t pr = 0, ps = 0;
      const SurfacePoint x = randomPoint(rc, rng, pr), y = randomPoint(sc, rng, ps);
      const Vec3 dxy = y.p - x.p;
      const float cx = glm::dot(mMesh.node(pr).n, dxy), cy = -glm::dot(mMesh.node(ps).n, dxy);
      const int sx = cx >= 0.0f ? 0 : 1, sy = cy >= 0.0f ? 0 : 1;
      if ((rSide >= 0 && sx != rSide) || (sSide >= 0 && sy != sSide)) continue;  // another link's side
      if (maxComponent(src(pr, sx).rho) <= 0.0f || !src(ps, sy).active()) continue;
      const float r2 = glm::dot(dxy, dxy);
      const double k = r2 > 0.0f ? double(std::abs(cx)) * std::abs(cy) / (double(r2) * r2) : 0.0;
      if (!(k > 0.0)) continue;
      ++cast;
      const double kb = k * double(maxComponent(B(ps, sy)));
      wAll[sx] += k;
      bAll[sx] += kb;
      const Vec3 target = offsetRayOrigin(y.p, y.pError, y.ng, x.p - y.p);
      Ray shadow = spawnRayTo(x, target);
      shadow.tMax =
          1.0f;  // target already off the source (as in FormFactorEstimator): 1e-4 short passes under a wall
      if (const double t = paneVisibility(*mScene, shadow); t > 0.0) wPass[sx] += k * t, bPass[sx] += kb * t;
    }
    // Contact patches (an edge on a contact line: the floor at a box's foot, inside and
    // outside it) are where a receiver cluster's visibility changes over a patch's
    // width, and random pairs that miss them left the floor under a box lit through a
    // cluster link at coarse bounds (box_on_floor: 0.0018 from a bound of 7e-3). A ray
    // from each of them (at most kContactRays, spread over the cluster's list) decides
    // only whether the pair is partly visible, so the link splits toward them; the
    // fractions stay the random pairs'.
    bool contactPassed = false, contactBlocked = false;
    {
      const Cluster& r = mClusters[rc];
      const uint32_t first = mContactPrefix[r.lo], count = mContactPrefix[r.hi] - first;
      const uint32_t step = std::max<uint32_t>(1, (count + kContactRays - 1) / kContactRays);
      for (uint32_t j = 0; j < count; j += step) {
        const int32_t pr = mContactPatches[first + j];
        const Vec2 u = rng.next2D();
        const double su = std::sqrt(double(u.x));
        const SurfacePoint x =
            nodeSurfacePoint(*mScene, mMesh.node(pr), glm::dvec3(1.0 - su, u.y * su, su * (1.0 - u.y)));
        int32_t ps = 0;
        const SurfacePoint y = randomPoint(sc, rng, ps);
        const Vec3 dxy = y.p - x.p;
        const float cx = glm::dot(mMesh.node(pr).n, dxy), cy = -glm::dot(mMesh.node(ps).n, dxy);
        const int sx = cx >= 0.0f ? 0 : 1, sy = cy >= 0.0f ? 0 : 1;
        if ((rSide >= 0 && sx != rSide) || (sSide >= 0 && sy != sSide)) continue;
        if (maxComponent(src(pr, sx).rho) <= 0.0f || !src(ps, sy).active()) continue;
        if (!(std::abs(cx) > 0.0f) || !(std::abs(cy) > 0.0f)) continue;
        ++cast;
        Ray shadow = spawnRayTo(x, offsetRayOrigin(y.p, y.pError, y.ng, x.p - y.p));
        shadow.tMax = 1.0f;
        (paneVisibility(*mScene, shadow) > 0.0f ? contactPassed : contactBlocked) = true;
      }
    }
    mRays += static_cast<uint64_t>(cast);
    mClusterRays += static_cast<uint64_t>(cast);
    ClusterVisibility v;
    const double all = wAll[0] + wAll[1];
    if (!(all > 0.0)) return v;
    // The fractions weight each pair by the source side's radiosity as well, as the
    // transfer does (the table's intensity is sum B A cos / pi): pairs whose source side
    // is dark (the inside of a closed two-sided mesh, which sees only itself) carry
    // nothing and, partly visible as they are, would split the link to its patches for
    // no light. A side with no lit pairs takes its plain kernel-weighted fraction and
    // does not count as partial: it carries nothing with these radiosities (a later
    // round re-refines the link by its bound once the source is lit). A side no sample
    // landed on takes the fraction of both (it may still have patches facing the source).
    const bool lit = bAll[0] + bAll[1] > 0.0;
    const float mean =
        static_cast<float>(lit ? (bPass[0] + bPass[1]) / (bAll[0] + bAll[1]) : (wPass[0] + wPass[1]) / all);
    float f[2];
    for (int side = 0; side < 2; ++side) {
      if (bAll[side] > 0.0) {
        f[side] = static_cast<float>(bPass[side] / bAll[side]);
        v.partial |= f[side] > 0.0f && f[side] < 1.0f;
      } else {
        f[side] = wAll[side] > 0.0 ? static_cast<float>(wPass[side] / wAll[side]) : mean;
        // No sample landed on this side: its fraction is a guess, so the receiver splits
        // until the side is sampled (a one-patch end is sampled on its side alone). The
        // guess let the inside of a box on the floor take the outside's fraction once
        // cluster links stopped quantising directions (box_on_floor at link bound 2e-2).
        if (!(wAll[side] > 0.0) && mean > 0.0f && !mClusters[rc].leaf()) v.partial = true;
      }
    }
    v.front = f[0], v.back = f[1];
    // A contact patch that disagrees with the random pairs (or with another) makes the
    // pair partly visible.
    const bool anyVisible = v.front > 0.0f || v.back > 0.0f, allVisible = v.front >= 1.0f && v.back >= 1.0f;
    if ((contactBlocked && anyVisible) || (contactPassed && !allVisible)) v.partial = true;
    return v;
  }

  /// The visible fraction of a pending cluster link. An end that is one patch is
  /// sampled on the side the link serves only (the element side of the link, or the
  /// side of a one-patch cluster facing the other end): the inside of a closed
  /// two-sided box shares its patches with the lit outside.
  ClusterVisibility clusterVisibility(const PendingCluster& p) {
    const ClusterLink& l = p.link;
    int rSide = -1, sSide = -1;
    if (l.kind == ClusterLinkKind::ClusterToElement)
      rSide = l.rs;
    else if (mClusters[p.rc].leaf())
      rSide = glm::dot(mMesh.node(mClusters[p.rc].patch).n, -l.dir) >= 0.0f ? 0 : 1;
    if (l.kind == ClusterLinkKind::ElementToCluster)
      sSide = l.ss;
    else if (mClusters[p.sc].leaf())
      sSide = glm::dot(mMesh.node(mClusters[p.sc].patch).n, l.dir) >= 0.0f ? 0 : 1;
    ClusterVisibility v = clusterVisibility(p.rc, p.sc, rSide, sSide);
    if (l.kind == ClusterLinkKind::ClusterToElement) v.front = v.back = rSide == 0 ? v.front : v.back;
    return v;
  }

  /// Replaces a partly visible link into a receiver cluster by links into its two
  /// children; false when the receiver may not split (an element, or a finest cluster:
  /// below the budget's resolution its visibility is averaged like a finest element's).
  /// Only the receiver: a receiving patch side that sees none of the source then gets
  /// exactly 0, while the source's average over visible and hidden parts stays the
  /// clustering error the oracle bounds (splitting the larger end instead cost the
  /// Cornell box 11 times the cluster links and 8 % of its solve, not 3.3 times and 1 %).
  bool splitPartlyVisible(const ClusterLink& l) {
    if (l.kind == ClusterLinkKind::ClusterToElement || !canSplitCluster(l.r)) return false;
    chargeBudget(1);
    for (int32_t c : mClusters[l.r].child) {
      if (l.kind == ClusterLinkKind::ElementToCluster)
        addClusterElementLinks(c, l.s, l.ss);
      else
        addClusterLinks(c, l.s);
    }
    return true;
  }

  /// The point-to-point kernel 1 / d^2 softened to 1 / (d^2 + r_s^2), r_s the source's
  /// bounding radius: the on-axis form factor of a disk of that radius (A / (pi d^2 + A)),
  /// so finest clusters that touch (overlapping spheres) exchange a bounded amount;
  /// for the far pairs the bound accepts (d > r_r + r_s) it is within r_s^2 / d^2 of 1 / d^2.
  static float kernel(float dist, float sourceRadius) {
    return 1.0f / (dist * dist + sourceRadius * sourceRadius);
  }

  void addClusterLinks(int32_t rc, int32_t sc) {
    const Cluster& r = mClusters[rc];
    const Cluster& s = mClusters[sc];
    if (glm::length(r.center - s.center) <= r.radius + s.radius) {  // near, or the cluster itself
      addNear({-1, rc, -1, sc});
      return;
    }
    if (r.leaf()) {
      addElementClusterLinks(r.patch, sc);
      return;
    }
    const Vec3 d = r.center - s.center;
    const float dist = glm::length(d);
    if (!(dist > 0.0f)) return;  // coincident centres: no direction (finest clusters only; dropped)
    const Vec3 w = d / dist;     // from the source toward the receiver
    // Visibility: evaluatePending() multiplies it into w.
    ClusterLink l;
    l.rcvFacing = facing(rc, -w);
    if (!s.leaf()) l.srcFacing = facing(sc, w);
    l.dir = w;
    if (s.leaf()) {
      // Element source: its exact intensity B A max(0, n.w) / pi toward the receiver.
      const ElementNode& n = mMesh.node(s.patch);
      for (int ss = 0; ss < 2; ++ss) {
        if (!src(s.patch, ss).active()) continue;
        const float c = glm::dot(ss ? -n.n : n.n, w);
        if (c <= 0.0f) continue;
        l.kind = ClusterLinkKind::ElementToCluster;
        l.r = rc, l.s = s.patch, l.ss = static_cast<uint8_t>(ss);
        l.w = n.area * c * kInvPi * kernel(dist, s.radius);
        mPendingC.push_back({l, rc, sc});
      }
    } else {
      l.kind = ClusterLinkKind::ClusterToCluster;
      l.r = rc, l.s = sc;
      l.w = kernel(dist, s.radius);
      mPendingC.push_back({l, rc, sc});
    }
  }

  static float boundingRadius(const ElementNode& n) {
    const Vec3 c = n.centroid();
    return std::max({glm::length(n.p[0] - c), glm::length(n.p[1] - c), glm::length(n.p[2] - c)});
  }

  void addNear(const NearPair& p) {
    chargeBudget(1);
    mNear.push_back(p);
  }

  /// The source end of near pair np that a ray hit (its leaf `leaf`, side ss) lands in:
  /// the patch (cluster source) or the element (element source), or -1.
  int32_t nearSourceHit(const NearPair& np, int32_t leaf, int ss) const {
    if (np.sSide >= 0 && ss != np.sSide) return -1;
    if (np.sNode >= 0) {
      for (int32_t a = leaf; a != kNoNode; a = mMesh.node(a).parent)
        if (a == np.sNode) return a;
      return -1;
    }
    const int32_t pq = mPatchOf[static_cast<size_t>(leaf)];
    const int32_t at = mClusterPos[static_cast<size_t>(pq)];
    return at >= 0 && uint32_t(at) >= mClusters[np.sc].lo && uint32_t(at) < mClusters[np.sc].hi ? pq : -1;
  }

  /// The element links of the near pairs that receiver `r` (a patch, or an element
  /// node for element receivers) takes part in (`pairs`, their sources disjoint, as
  /// a hierarchy's links from one receiver are): k cosine-weighted rays from points
  /// spread over it, per side that reflects, shared by all of them. A ray whose first
  /// hit lies in a pair's source adds 1 / k to the link from the patch
  /// (or source element) it hit to r's side: an unbiased estimate of each form factor
  /// with visibility (Monte Carlo form factors, Cohen and Wallace 1993, 4.9), however
  /// near. Shared rays keep r's sum over the pairs at most its hemisphere's (the share
  /// of its rays that hit them): with rays of its own per pair, the sums of a closed
  /// furnace sphere's facets scattered about 1, and 1 / (1 - rho F) turned that noise
  /// into a bias, 13.1 for 10. The clusters' point kernel between centres, which this
  /// replaces for near pairs, carried a few percent of the exchange between neighbours
  /// on a curved surface: the same sphere, its refinement stopped at 2,000 links,
  /// rendered 1.43.
  std::vector<Link> sampleNear(int32_t r, const std::vector<const NearPair*>& pairs, uint32_t k,
                               uint64_t& rays) const {
    const ElementNode& rn = mMesh.node(r);
    Pcg32 rng(hashCombine(mOptions.seed ^ 0x4e454152u, uint64_t(uint32_t(r))));
    std::vector<Link> raw;
    const float w = 1.0f / float(k);
    for (int rs = 0; rs < 2; ++rs) {
      if (maxComponent(mSrc[idx(r, rs)].rho) <= 0.0f) continue;
      bool wanted = false;
      for (const NearPair* np : pairs) wanted |= np->rSide < 0 || np->rSide == rs;
      if (!wanted) continue;
      const Vec3 n = rs ? -rn.n : rn.n;
      Vec3 t, b;
      makeBasis(n, t, b);
      for (uint32_t i = 0; i < k; ++i) {
        // A random point on the triangle, a direction per cell of a 4 x (k / 4) grid.
        const Vec2 u = rng.next2D(), v = rng.next2D();
        const double su = std::sqrt(double(u.x));
        const SurfacePoint x =
            nodeSurfacePoint(*mScene, rn, glm::dvec3(1.0 - su, u.y * su, su * (1.0 - u.y)));
        const Vec2 cell((float(i % 4) + v.x) / 4.0f, (float(i / 4) + v.y) / float(k / 4));
        const Vec3 l = sampleCosineHemisphere(cell);
        const Vec3 dir = glm::normalize(l.x * t + l.y * b + l.z * n);
        Hit h;
        ++rays;
        Rgb panes(1.0f);  // a window's panes pass the ray on, and keep their share of it
        if (!intersectThroughPanes(*mScene, spawnRay(x, dir), h, panes)) continue;
        const float pass = meanComponent(panes);
        const int32_t leaf = mMesh.locate(h.shape, h.prim, Vec2(h.b1, h.b2));
        if (leaf == kNoNode) continue;
        const int ss = glm::dot(mMesh.node(leaf).n, dir) < 0.0f ? 0 : 1;
        for (const NearPair* np : pairs) {
          if (np->rSide >= 0 && np->rSide != rs) continue;
          const int32_t q = nearSourceHit(*np, leaf, ss);
          if (q < 0) continue;
          if (q != r && mSrc[idx(q, ss)].active()) {
            Link e;
            e.r = r, e.rs = static_cast<uint8_t>(rs), e.s = q, e.ss = static_cast<uint8_t>(ss);
            e.f = w * pass;
            raw.push_back(e);
          }
          break;  // the pairs' sources are disjoint
        }
      }
    }
    auto order = [](const Link& a, const Link& b) {
      return std::tie(a.r, a.rs, a.s, a.ss) < std::tie(b.r, b.rs, b.s, b.ss);
    };
    std::sort(raw.begin(), raw.end(), order);
    std::vector<Link> out;
    for (const Link& e : raw) {
      if (!out.empty() && !order(out.back(), e))
        out.back().f += e.f;
      else
        out.push_back(e);
    }
    for (Link& e : out) e.unoccluded = e.f;  // sampled with visibility: nothing more is known
    return out;
  }

  /// Turns the near pairs found so far into their sampled links: each receiving patch
  /// (of a cluster receiver) or element takes the pairs it receives through, and
  /// samples them all with one set of rays (in parallel; each receiver its own random
  /// stream, so the same links on any number of threads).
  void evaluateNear(StageProgress* progress) {
    if (mNear.empty()) return;
    std::vector<std::vector<const NearPair*>> byNode(mMesh.nodeCount());
    std::vector<int32_t> receivers;
    for (const NearPair& np : mNear) {
      if (np.rNode >= 0) {
        if (byNode[static_cast<size_t>(np.rNode)].empty()) receivers.push_back(np.rNode);
        byNode[static_cast<size_t>(np.rNode)].push_back(&np);
        continue;
      }
      const Cluster& c = mClusters[np.rc];
      for (uint32_t i = c.lo; i < c.hi; ++i) {
        const int32_t p = mClusterPatches[i];
        if (byNode[static_cast<size_t>(p)].empty()) receivers.push_back(p);
        byNode[static_cast<size_t>(p)].push_back(&np);
      }
    }
    std::sort(receivers.begin(), receivers.end());
    uint32_t k = kNearRays;
    // Past the link budget (or the memory limit's) the fewest: a receiver's sampled
    // links are at most its rays.
    while (!budgetSpent() && k < kNearRaysMax && uint64_t(receivers.size()) * 2 * k * 2 <= kNearRayBudget)
      k *= 2;
    std::vector<std::vector<Link>> out(receivers.size());
    std::atomic<uint64_t> rays{0};
    parallelFor(
        receivers.size(), mOptions.threads,
        [&](size_t i) {
          uint64_t n = 0;
          out[i] = sampleNear(receivers[i], byNode[static_cast<size_t>(receivers[i])], k, n);
          rays += n;
        },
        progress);
    for (auto& links : out) mLinks.insert(mLinks.end(), links.begin(), links.end());
    mNearPairs += mNear.size();
    std::vector<NearPair>().swap(mNear);
    mRays += rays.load();
    mNearRays += rays.load();
  }

  /// Element node `rn` receiving from cluster sc: E = I_s(w) cos_r V k(d).
  void addElementClusterLinks(int32_t rn, int32_t sc, int side = -1) {
    const ElementNode& n = mMesh.node(rn);
    const Cluster& s = mClusters[sc];
    const Vec3 d = n.centroid() - s.center;
    const float dist = glm::length(d);
    if (dist <= boundingRadius(n) + s.radius) {
      addNear({rn, -1, -1, sc, static_cast<int8_t>(side), -1});
      return;
    }
    if (!(dist > 0.0f)) return;
    const Vec3 w = d / dist;
    ClusterLink l;
    l.srcFacing = facing(sc, w);
    l.dir = w;
    for (int rs = 0; rs < 2; ++rs) {
      if (maxComponent(src(rn, rs).rho) <= 0.0f || (side >= 0 && rs != side)) continue;
      const float c = glm::dot(rs ? -n.n : n.n, -w);
      if (c <= 0.0f) continue;
      l.kind = ClusterLinkKind::ClusterToElement;
      l.r = rn, l.rs = static_cast<uint8_t>(rs), l.s = sc;
      l.w = c * kernel(dist, s.radius);
      mPendingC.push_back({l, mLeafOf[mPatchOf[rn]], sc});
    }
  }

  /// Intensity (W/sr) of cluster c's patches toward unit direction w, each with its own
  /// cosine: sum B A max(0, n.w) / pi over the side facing w.
  Rgb exactIntensity(int32_t c, const Vec3& w, const std::vector<Rgb>& b) const {
    const Cluster& k = mClusters[c];
    Rgb sum(0.0f);
    for (uint32_t i = k.lo; i < k.hi; ++i) {
      const int32_t p = mClusterPatches[i];
      const ElementNode& n = mMesh.node(p);
      const float cf = glm::dot(n.n, w);
      sum += b[idx(p, cf >= 0.0f ? 0 : 1)] * (n.area * std::abs(cf));
    }
    return sum * kInvPi;
  }

  /// Irradiance e (W/m^2, on a surface facing the source) arriving at cluster c from
  /// direction toSource: each patch side facing it gathers rho e cos.
  void exactReceive(int32_t c, const Vec3& toSource, const Rgb& eFront, const Rgb& eBack,
                    std::vector<Rgb>& g) const {
    const Cluster& k = mClusters[c];
    for (uint32_t i = k.lo; i < k.hi; ++i) {
      const int32_t p = mClusterPatches[i];
      const float cf = glm::dot(mMesh.node(p).n, toSource);
      const int side = cf >= 0.0f ? 0 : 1;
      g[idx(p, side)] += mSrc[idx(p, side)].rho * (std::abs(cf) * (side ? eBack : eFront));
    }
  }
  static void addIncident(int32_t c, uint8_t f, const Vec3& toSource, const Rgb& eFront, const Rgb& eBack,
                          std::vector<RgbVec>& incident) {
    const Rgb& e = f == kBack ? eBack : eFront;
    RgbVec& v = incident[size_t(c) * 2 + (f == kBack ? 1 : 0)];
    for (int ch = 0; ch < 3; ++ch) v[ch] += e[ch] * toSource;
  }

  /// Intensity (W/sr) of cluster c toward w from its moment (facing() == f, not Mixed).
  Rgb linearIntensity(int32_t c, uint8_t f, const Vec3& w) const {
    const RgbVec& m = mMoment[size_t(c) * 2 + (f == kBack ? 1 : 0)];
    return Rgb(glm::dot(m[0], w), glm::dot(m[1], w), glm::dot(m[2], w)) * kInvPi;
  }
  Rgb intensity(int32_t c, uint8_t f, const Vec3& w, const std::vector<Rgb>& b) const {
    return f == kMixed ? exactIntensity(c, w, b) : linearIntensity(c, f, w);
  }
  /// Irradiance eFront / eBack (W/m^2 on a surface facing the source) arriving at
  /// receiver cluster c from direction toSource: patch by patch, or into the cluster's
  /// incident vector (facing() == f) for the leaves to take with their own normals.
  void receive(int32_t c, uint8_t f, const Vec3& toSource, const Rgb& eFront, const Rgb& eBack,
               std::vector<Rgb>& g, std::vector<RgbVec>& incident) const {
    if (f == kMixed)
      exactReceive(c, toSource, eFront, eBack, g);
    else
      addIncident(c, f, toSource, eFront, eBack, incident);
  }

  /// Cluster links first, first + step, ... with the radiosities `b`: rho E into `g`,
  /// and the incident vectors of receivers facing their sources into `incident`.
  void gatherClusterLinks(size_t first, size_t step, const std::vector<Rgb>& b, std::vector<Rgb>& g,
                          std::vector<RgbVec>& incident) const {
    for (size_t k = first; k < mCLinks.size(); k += step) {
      const ClusterLink& l = mCLinks[k];
      switch (l.kind) {
        case ClusterLinkKind::ClusterToElement:
          g[idx(l.r, l.rs)] += mSrc[idx(l.r, l.rs)].rho * (l.w * intensity(l.s, l.srcFacing, l.dir, b));
          break;
        case ClusterLinkKind::ElementToCluster:
          receive(l.r, l.rcvFacing, -l.dir, l.w * b[idx(l.s, l.ss)], l.wBack * b[idx(l.s, l.ss)], g,
                  incident);
          break;
        case ClusterLinkKind::ClusterToCluster: {
          const Rgb i = intensity(l.s, l.srcFacing, l.dir, b);
          receive(l.r, l.rcvFacing, -l.dir, l.w * i, l.wBack * i, g, incident);
          break;
        }
      }
    }
  }

  /// Transfers over the cluster links with the radiosities `b` (per node side), adding
  /// the gathered radiosity rho E into `g` of the receiving element sides.
  void gatherClusters(const std::vector<Rgb>& b, std::vector<Rgb>& g) {
    // Source moments, leaves up: per side, sum over patches of B A n_side.
    for (size_t i = mClusters.size(); i-- > 0;) {
      const Cluster& c = mClusters[i];
      RgbVec* m = &mMoment[i * 2];
      if (c.leaf()) {
        const ElementNode& n = mMesh.node(c.patch);
        for (int side = 0; side < 2; ++side) {
          const Rgb bs = b[idx(c.patch, side)] * static_cast<float>(n.area);
          const Vec3 ns = side ? -n.n : n.n;
          for (int ch = 0; ch < 3; ++ch) m[side][ch] = bs[ch] * ns;
        }
      } else {
        for (int side = 0; side < 2; ++side)
          for (int ch = 0; ch < 3; ++ch)
            m[side][ch] =
                mMoment[size_t(c.child[0]) * 2 + side][ch] + mMoment[size_t(c.child[1]) * 2 + side][ch];
      }
    }
    std::fill(mIncident.begin(), mIncident.end(), kZeroRgbVec);
    // The links in a fixed number of chunks (by their count, not the threads'; link k in
    // chunk k mod chunks, so the costly coarse links made last spread over all of them:
    // in consecutive ranges one chunk held nearly all the work), each chunk into its
    // own gathered values and incident vectors, added up in chunk order:
    // parallel, and the same bits on any number of threads. One chunk (fewer than
    // kGatherChunkLinks links) writes straight into g. The per-patch sums of mixed
    // clusters make this the solve's one serial loop otherwise (99 % of the time of four
    // classrooms side by side).
    const size_t chunks = std::clamp<size_t>(mCLinks.size() / kGatherChunkLinks, 1, kGatherChunks);
    if (chunks == 1) {
      gatherClusterLinks(0, 1, b, g, mIncident);
    } else {
      mChunkG.resize(chunks);
      mChunkIncident.resize(chunks);
      parallelFor(chunks, mOptions.threads, [&](size_t c) {
        mChunkG[c].assign(g.size(), Rgb(0.0f));
        mChunkIncident[c].assign(mIncident.size(), kZeroRgbVec);
        gatherClusterLinks(c, chunks, b, mChunkG[c], mChunkIncident[c]);
      });
      for (size_t c = 0; c < chunks; ++c) {
        const std::vector<Rgb>& cg = mChunkG[c];
        for (size_t i = 0; i < g.size(); ++i) g[i] += cg[i];
        const std::vector<RgbVec>& ci = mChunkIncident[c];
        for (size_t i = 0; i < ci.size(); ++i)
          for (int k = 0; k < 3; ++k) mIncident[i][k] += ci[i][k];
      }
    }
    // Incident vectors down the tree; each patch side takes rho n_side . V.
    for (size_t i = 0; i < mClusters.size(); ++i) {
      const Cluster& c = mClusters[i];
      const RgbVec* in = &mIncident[i * 2];
      if (!c.leaf()) {
        for (int ch = 0; ch < 2; ++ch)
          for (int side = 0; side < 2; ++side)
            for (int k = 0; k < 3; ++k) mIncident[size_t(c.child[ch]) * 2 + side][k] += in[side][k];
        continue;
      }
      const ElementNode& n = mMesh.node(c.patch);
      for (int side = 0; side < 2; ++side) {
        const Vec3 ns = side ? -n.n : n.n;
        const Rgb e(glm::dot(ns, in[side][0]), glm::dot(ns, in[side][1]), glm::dot(ns, in[side][2]));
        // (The clamp guards a sum of positive terms against rounding; a correction's
        // terms are signed, and it would cut its negative part.)
        g[idx(c.patch, side)] += src(c.patch, side).rho * (mBase ? e : glm::max(e, Rgb(0.0f)));
      }
    }
  }
  SideSource& src(int32_t n, int side) { return mSrc[idx(n, side)]; }
  Rgb& B(int32_t n, int side) { return mB[idx(n, side)]; }
  Rgb& G(int32_t n, int side) { return mG[idx(n, side)]; }

  void grow() {
    const size_t n = mMesh.nodeCount();
    mSrc.resize(n * 2);
    mB.resize(n * 2, Rgb(0.0f));
    mG.resize(n * 2, Rgb(0.0f));
    mPatchOf.resize(n, 0);
  }

  void evaluate(const std::vector<int32_t>& nodes, StageProgress* progress = nullptr) {
    parallelFor(
        nodes.size() * 2, mOptions.threads,
        [&](size_t k) {
          uint64_t r = 0;
          mSrc[idx(nodes[k / 2], int(k % 2))] = mSources->evaluate(nodes[k / 2], int(k % 2), r);
          mSourceRays += r;
        },
        progress);
  }

  void markPatch(int32_t i, int32_t patch) {
    mPatchOf[i] = patch;
    const ElementNode& n = mMesh.node(i);
    for (int c = 0; c < n.childCount; ++c) markPatch(n.firstChild + c, patch);
  }

  bool canSplit(int32_t i) const { return mMesh.node(i).area * 0.25 >= mOptions.minElementArea; }

  int32_t split(int32_t i) {
    if (!mMesh.node(i).leaf()) return mMesh.node(i).firstChild;
    const int32_t c = mMesh.subdivide(i);
    grow();
    evaluate({c, c + 1, c + 2, c + 3});
    for (int k = 0; k < 4; ++k) {
      mPatchOf[c + k] = mPatchOf[i];
      for (int side = 0; side < 2; ++side)
        mB[idx(c + k, side)] = mSrc[idx(c + k, side)].b0() + (mB[idx(i, side)] - mSrc[idx(i, side)].b0());
    }
    return c;
  }

  void refineLampNode(int32_t i, double eps) {
    const float spread = std::max({mSrc[idx(i, 0)].lampSpread, mSrc[idx(i, 1)].lampSpread,
                                   mSrc[idx(i, 0)].lampBound, mSrc[idx(i, 1)].lampBound});
    if (spread > eps && canSplit(i)) {
      const int32_t c = split(i);
      for (int k = 0; k < 4; ++k) refineLampNode(c + k, eps);
      for (int side = 0; side < 2; ++side) pull(i, side);
    } else if (!mMesh.node(i).leaf()) {
      for (int k = 0; k < mMesh.node(i).childCount; ++k) refineLampNode(mMesh.node(i).firstChild + k, eps);
    }
  }

  /// BF oracle: the radiosity error of a link, rho_r (B_s * variation of F over the
  /// receiver + F * variation of B over the source); partial or full occlusion counts
  /// as a variation of the whole unoccluded F. Split into the part that refining the
  /// receiver reduces (`recv`), the part that refining the source reduces (`source`)
  /// and the visibility uncertainty that refining either reduces.
  struct ErrorTerms {
    double recv = 0.0, source = 0.0, visibility = 0.0;
    double total() const { return std::max(recv, visibility) + source; }
  };
  ErrorTerms errorTerms(const Link& l) {
    ErrorTerms e;
    const double rho = maxComponent(src(l.r, l.rs).rho);
    const double bs = maxComponent(B(l.s, l.ss));
    // Partial visibility: a shadow boundary crosses the pair, the transfer may vary by
    // the whole unoccluded F over it. All of n rays blocked: the visible fraction is
    // uncertain by about 1 / (n + 2) (Laplace's rule of succession), not by all of F
    // (that refined every occluded pair down to the finest elements: n^2 pairs hidden
    // behind the Cornell box's blocks). All rays passing is trusted.
    const bool occluded = l.f <= 0.0f && l.unoccluded > 0.0f;
    const double uncertainty = l.partial ? 1.0 : occluded ? 1.0 / (double(l.rays) + 2.0) : 0.0;
    double db = 0.0;
    const ElementNode& s = mMesh.node(l.s);
    if (!s.leaf()) {
      double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
      for (int c = 0; c < s.childCount; ++c) {
        const double b = maxComponent(B(s.firstChild + c, l.ss));
        lo = std::min(lo, b), hi = std::max(hi, b);
      }
      db = hi - lo;
    }
    e.recv = rho * bs * l.spread;
    e.source = rho * l.unoccluded * db;
    e.visibility = rho * bs * l.unoccluded * uncertainty;
    return e;
  }
  double error(const Link& l) { return errorTerms(l).total(); }

  /// What to do with a pair whose error exceeds the bound: split the end whose
  /// refinement lowers the error (the receiver for its variation of F, the source for
  /// its variation of B, the larger for uncertain visibility). When the term that
  /// exceeds the bound belongs to an end at the finest size, splitting the other end
  /// would only multiply links (four children of the source carry the same receiver
  /// variation between them): the pair is linked at the floor the budget sets.
  enum class Decision : uint8_t { Link, SplitReceiver, SplitSource };
  Decision decide(int32_t r, int32_t s, const ErrorTerms& e) {
    if (e.total() <= mEps || budgetSpent()) return Decision::Link;
    const bool cr = canSplit(r), cs = canSplit(s);
    const bool rLarger = mMesh.node(r).area >= mMesh.node(s).area;
    const double vr = cr && (rLarger || !cs) ? e.visibility : 0.0;
    const double vs = cs && !(cr && (rLarger || !cs)) ? e.visibility : 0.0;
    const double gainR = cr ? std::max(e.recv, vr) : 0.0;
    const double gainS = cs ? e.source + vs : 0.0;
    // What would remain if every splittable term went to zero is at the floor.
    if (std::max(gainR, gainS) <= 0.5 * mEps) return Decision::Link;
    return gainR >= gainS ? Decision::SplitReceiver : Decision::SplitSource;
  }

  /// The refinement's budget: links (and pairs examined) may not exceed a multiple of
  /// the element budget; past it every pair is linked where it stands, with a warning.
  bool budgetSpent() const { return mBudgetSpent; }
  void chargeBudget(size_t pairs) {
    mPairsExamined += pairs;
    if (!mBudgetSpent && (mLinks.size() + mPending.size() + mCLinks.size() + mPendingC.size() > mLinkBudget ||
                          mPairsExamined > 8 * mLinkBudget))
      mBudgetSpent = true;
  }

 public:
  void setLinkBudget(size_t links) { mLinkBudget = links; }
  bool linkBudgetHit() const { return mBudgetSpent; }
  size_t pairsExamined() const { return mPairsExamined; }

 private:
  /// Queues the pair r <- s for refinement; processWork() decides it.
  void refine(int32_t r, int rs, int32_t s, int ss) {
    mWork.push_back({r, s, static_cast<uint8_t>(rs), static_cast<uint8_t>(ss)});
    // The cluster walk queues the leaf pairs of the whole tree before any is decided:
    // tens of millions for the whole bunny (24 M pairs examined). Deciding them a batch
    // at a time as they come keeps the queue to one batch (processWork() itself refines
    // into the queue it is draining, so it does not recurse).
    if (mWork.size() >= kWorkChunk && !mProcessing) processWork();
  }

 public:
  /// Refines the queued pairs in batches (breadth first while they fit one): the form
  /// factors (the shadow rays) of a batch in parallel, then the decisions, and any
  /// splits, in order on one thread (only they change the hierarchy).
  void processWork() {
    enum : uint8_t { kNone, kFinest, kSplitR, kSplitS, kEstimated };
    constexpr size_t kChunk = kWorkChunk;
    mProcessing = true;
    while (!mWork.empty()) {
      chargeBudget(0);
      std::vector<WorkPair> work;
      if (mWork.size() <= kChunk) {
        work.swap(mWork);
      } else {
        work.assign(mWork.end() - kChunk, mWork.end());
        mWork.resize(mWork.size() - kChunk);
      }
      chargeBudget(work.size());
      std::vector<uint8_t> kind(work.size(), kNone);
      std::vector<FormFactorSample> est(work.size());
      std::atomic<uint64_t> rays{0};
      parallelFor(work.size(), mOptions.threads, [&](size_t i) {
        const WorkPair& w = work[i];
        if (!mEstimator->mayInteract(w.r, w.rs, w.s, w.ss)) return;
        if ((!canSplit(w.r) && !canSplit(w.s)) || budgetSpent()) {
          // Finest on both ends: a link whatever its error; evaluatePending() does it.
          kind[i] = kFinest;
          return;
        }
        // The unoccluded part of the oracle first (no rays): when it alone asks for a
        // split, the shadow rays would not change the decision.
        const FormFactorSample u = mEstimator->estimateUnoccluded(w.r, w.rs, w.s, w.ss);
        if (u.unoccluded > 0.0) {
          const Decision d = decide(w.r, w.s, errorTerms(makeLink(w, u, false)));
          if (d != Decision::Link) {
            kind[i] = d == Decision::SplitReceiver ? kSplitR : kSplitS;
            return;
          }
        }
        est[i] = mEstimator->estimate(w.r, w.rs, w.s, w.ss, raysPerUnitF(w.r, w.rs, w.s, w.ss));
        rays += est[i].rays;
        kind[i] = kEstimated;
      });
      mRays += rays.load();
      mRefineRays += rays.load();
      for (size_t i = 0; i < work.size(); ++i) {
        const WorkPair& w = work[i];
        if ((i & 1023) == 0) chargeBudget(0);  // stop splitting as soon as the budget is spent
        if (budgetSpent() && (kind[i] == kSplitR || kind[i] == kSplitS)) kind[i] = kFinest;
        switch (kind[i]) {
          case kNone:
            break;
          case kFinest: {
            Link l;
            l.r = w.r, l.s = w.s, l.rs = w.rs, l.ss = w.ss;
            mPending.push_back(l);
            break;
          }
          case kSplitR:
          case kSplitS:
            splitAndRefine(w.r, w.rs, w.s, w.ss, kind[i] == kSplitR);
            break;
          case kEstimated: {
            const FormFactorSample& f = est[i];
            if (f.unoccluded <= 0.0) {
              // The planes say they may see each other, but no receiver point sees the
              // source: the exchange lives between the points; refine, do not drop it.
              splitAndRefine(w.r, w.rs, w.s, w.ss);  // canSplit holds for one of them here
              break;
            }
            const Link l = makeLink(w, f, true);
            const Decision d = decide(w.r, w.s, errorTerms(l));
            if (d != Decision::Link) splitAndRefine(w.r, w.rs, w.s, w.ss, d == Decision::SplitReceiver);
            // Kept even when occluded at these points: a later round, with the solved B,
            // may find it worth refining (a pair dropped here would be lost for good).
            else
              mLinks.push_back(l);
            break;
          }
        }
      }
    }
    mProcessing = false;
  }

 private:
  struct WorkPair {
    int32_t r, s;
    uint8_t rs, ss;
  };
  static constexpr size_t kWorkChunk = size_t(1) << 18;  ///< pairs decided per batch: bounds its memory
  bool mProcessing = false;                              ///< inside processWork()

  /// Shadow rays where they matter (FormFactorEstimator::estimate): a link's visibility
  /// changes its transfer by at most rho_r B_s F, so a link that carries less than the
  /// error bound gets one ray per receiver point, and one carrying k times the bound k^2
  /// (up to raysPerPoint). B_s has the mean source radiosity as a floor: in the first
  /// round a surface lit only by interreflection is still dark, and its links keep their
  /// rays. Most of the whole bunny's 3.8 M element links carry a small fraction of the
  /// bound; at 12 rays each they were a third of its solve.
  double raysPerUnitF(int32_t r, int rs, int32_t s, int ss) {
    if (!(mEps > 0.0)) return 0.0;
    const double b = std::max(double(maxComponent(B(s, ss))), mScale);
    return double(maxComponent(src(r, rs).rho)) * b / mEps;
  }

  /// The grid side raysPerUnitF asks for a link's unoccluded F with the current B.
  int raysGrid(const Link& l) {
    return mEstimator->gridFor(double(l.unoccluded), raysPerUnitF(l.r, l.rs, l.s, l.ss));
  }

  static Link makeLink(const WorkPair& w, const FormFactorSample& f, bool withVisibility) {
    Link l;
    l.r = w.r, l.s = w.s, l.rs = w.rs, l.ss = w.ss;
    l.f = static_cast<float>(withVisibility ? f.f : f.unoccluded);  // "all visible": no uncertainty term
    l.unoccluded = static_cast<float>(f.unoccluded);
    l.spread = static_cast<float>(f.spread);
    l.partial = withVisibility && f.partial;
    l.rays = static_cast<uint16_t>(withVisibility ? std::min<uint32_t>(f.rays, 65535u) : 0u);
    l.grid = static_cast<uint8_t>(withVisibility ? std::min(f.grid, 255) : 0);
    return l;
  }

  void splitAndRefine(int32_t r, int rs, int32_t s, int ss) {
    splitAndRefine(r, rs, s, ss, canSplit(r) && (!canSplit(s) || mMesh.node(r).area >= mMesh.node(s).area));
  }
  void splitAndRefine(int32_t r, int rs, int32_t s, int ss, bool splitR) {
    if (splitR) {
      const int32_t c = split(r);
      for (int k = 0; k < 4; ++k) refine(c + k, rs, s, ss);
    } else {
      const int32_t c = split(s);
      for (int k = 0; k < 4; ++k) refine(r, rs, c + k, ss);
    }
  }

  /// B of the subtree from the leaves' sources (no gathering): area-weighted averages.
  Rgb pull(int32_t i, int side) {
    const ElementNode& n = mMesh.node(i);
    if (n.leaf()) return B(i, side) = src(i, side).b0();
    Rgb sum(0.0f);
    for (int c = 0; c < n.childCount; ++c)
      sum += mMesh.node(n.firstChild + c).area * pull(n.firstChild + c, side);
    return B(i, side) = sum / n.area;
  }

  /// Push the gathered radiosity down, pull the area-weighted radiosity up.
  Rgb pushPull(int32_t i, int side, Rgb down) {
    down += G(i, side);
    G(i, side) = Rgb(0.0f);
    const ElementNode& n = mMesh.node(i);
    Rgb nb;
    if (n.leaf()) {
      // A correction solve (mBase set): the leaf's source is the change of its b0.
      nb = (mBase ? src(i, side).b0() - (*mBase)[idx(i, side)].b0 : src(i, side).b0()) + down;
    } else {
      Rgb sum(0.0f);
      for (int c = 0; c < n.childCount; ++c)
        sum += mMesh.node(n.firstChild + c).area * pushPull(n.firstChild + c, side, down);
      nb = sum / n.area;
    }
    Rgb& b = B(i, side);
    if (n.leaf()) {  // area-weighted change against the reflected (non-emitted) radiosity
      mMaxDelta += n.area * double(maxComponent(glm::abs(nb - b)));
      if (mBase)  // a signed correction: its size against the change of the reflected radiosity
        mMaxB +=
            n.area * double(maxComponent(glm::abs(nb - (src(i, side).emit - (*mBase)[idx(i, side)].emit))));
      else
        mMaxB += n.area * double(maxComponent(nb - src(i, side).emit));
    }
    b = nb;
    return nb;
  }

  /// The emission (of the sampled area lamps with `sampled`) pulled up the trees.
  Rgb pullEmission(int32_t i, int side, std::vector<Rgb>& em, bool sampled = false) {
    const ElementNode& n = mMesh.node(i);
    if (n.leaf()) return em[idx(i, side)] = sampled ? src(i, side).emitSampled : src(i, side).emit;
    Rgb sum(0.0f);
    for (int c = 0; c < n.childCount; ++c)
      sum += mMesh.node(n.firstChild + c).area * pullEmission(n.firstChild + c, side, em, sampled);
    return em[idx(i, side)] = sum / n.area;
  }

  Rgb pushDirect(int32_t i, int side, Rgb down, const std::vector<Rgb>& g, std::vector<Rgb>& direct) {
    down += g[idx(i, side)];
    const ElementNode& n = mMesh.node(i);
    if (n.leaf()) {
      const SideSource& s = src(i, side);
      return direct[idx(i, side)] = down + s.rho * s.directH();  // the sky stays indirect, the sun not
    }
    Rgb sum(0.0f);
    for (int c = 0; c < n.childCount; ++c)
      sum += mMesh.node(n.firstChild + c).area * pushDirect(n.firstChild + c, side, down, g, direct);
    return direct[idx(i, side)] = sum / n.area;
  }

  const PreparedScene* mScene;  ///< rebind() points it at an edited scene of the same geometry
  ElementMesh& mMesh;
  const RadiosityOptions& mOptions;
  StageProgress* mLinkProgress = nullptr;  ///< the cluster walk's, while it runs
  std::optional<SourceEvaluator> mSources;
  std::optional<FormFactorEstimator> mEstimator;  ///< the refinement's; dropped by keepForResolve()
  std::vector<SideSource> mSrc;
  std::vector<Rgb> mB, mG;
  std::vector<int32_t> mPatchOf;
  std::vector<Link> mLinks;
  std::vector<Cluster> mClusters;
  std::vector<int32_t> mLeafOf;  ///< patch node -> its leaf cluster
  std::vector<ClusterLink> mCLinks;
  std::vector<Link> mPending;
  std::vector<WorkPair> mWork;
  std::vector<PendingCluster> mPendingC;
  std::vector<NearPair> mNear;       ///< near pairs waiting for their sampled links (evaluateNear)
  std::vector<int32_t> mClusterPos;  ///< patch node -> its index in mClusterPatches (-1: not clustered)
  size_t mNearPairs = 0;
  size_t mRegathered = 0;  ///< leaf sides the mirror passes gathered again
  std::atomic<uint64_t> mNearRays{0};
  std::vector<RgbVec> mMoment;    ///< per cluster and side: sum of B A n_side (gatherClusters)
  std::vector<RgbVec> mIncident;  ///< per cluster and side: sum of E toward the source, of links whose
                                  ///< patches all face it with that side
  std::vector<std::vector<Rgb>> mChunkG;            ///< gatherClusters' per-chunk gathered values
  std::vector<std::vector<RgbVec>> mChunkIncident;  ///< and incident vectors
  std::vector<Cone> mNormalCones;                   ///< per cluster: the cone of its patches' front normals
  std::vector<float> mBmax;                         ///< per cluster and side
  std::vector<Cone> mCones;                         ///< per cluster and side
  std::unordered_set<uint64_t> mRedone;
  std::atomic<uint64_t> mRays{0}, mSourceRays{0};
  std::atomic<uint64_t> mClusterRays{0},
      mRefineRays{0};  ///< of mRays: cluster links' visibility; the refinement's estimates
  double mEps = 0.0, mScale = 0.0;
  double mMaxDelta = 0.0, mMaxB = 0.0;
  std::vector<int32_t> mClusterPatches;  ///< the clustered patches, each cluster's a range
  std::vector<int32_t>
      mContactPatches;  ///< the contact patches (an edge on a contact line), in mClusterPatches order
  std::vector<uint32_t> mContactPrefix;  ///< contact patches among mClusterPatches[0, i)
  size_t mLinkBudget = std::numeric_limits<size_t>::max();
  size_t mPairsExamined = 0;
  bool mBudgetSpent = false;
  /// Set during a correction solve (solveCorrection): the leaves' sources are b0 - base b0.
  const std::vector<BaseSide>* mBase = nullptr;
};

/// Every node's values (index node * 2 + side, Hierarchy::store) into `sol`.
void setAll(RadiositySolution& sol, const std::vector<SideValues>& values) {
  for (size_t i = 0; i < values.size(); ++i)
    sol.setValues(static_cast<int32_t>(i / 2), int(i % 2), values[i]);
}

/// What the mirror passes did (runMirrorPasses).
struct MirrorPasses {
  int passes = 0;
  bool converged = true;
  std::vector<double> changes;
};

/// The mirror passes (D S+ D, D S_g D): the diffuse light that mirrors and glossy lobes
/// pass on, gathered from the solve's own result (`values`) at its own resolution, then
/// the links solved again from where they stand (`solveAgain`); each pass one more
/// specular hop. They stop when the geometric extrapolation of what the rest would add
/// is under 10 times the tolerance (the first rounds' tolerance): ConvergenceTest's rule
/// over a window of two passes, not four, so that a scene whose first pass changes
/// little stops after it. (A closed box of albedo 0.99 with a mirror lid takes about
/// 50: each pass returns 0.93 of the last one's light through the lid.)
MirrorPasses runMirrorPasses(const PreparedScene& scene, const ElementMesh& mesh, Hierarchy& h,
                             const RadiosityOptions& options, Observer* observer,
                             std::vector<SideValues>& values,
                             const std::function<bool(StageProgress&)>& solveAgain) {
  MirrorPasses out;
  const double tol = options.tolerance * 10.0;
  double last = 0.0, change = 0.0, lastRatio = 0.0;
  out.converged = false;
  while (out.passes < options.mirrorPasses) {
    const std::string suffix = out.passes == 0 ? "" : " " + std::to_string(out.passes + 1);
    RadiositySolution from(scene, mesh);  // over a copy of the mesh, which the hierarchy still holds
    setAll(from, values);
    from.finalize();
    {
      StageProgress progress(observer, "radiosity mirror pass" + suffix);
      change = h.regather(from, progress);
      progress.finish();
    }
    ++out.passes;
    StageProgress progress(observer, "radiosity gather, mirror pass" + suffix);
    if (!solveAgain(progress)) out.converged = false;
    values = h.store();
    out.changes.push_back(change);
    // What the passes left would add, about change q / (1 - q) for their ratio q (the
    // larger of the last two); after the first pass, whose ratio is unknown, only a
    // tenth of the bound stops them.
    const double ratio = last > 0.0 ? change / last : 1.0;
    const double q = std::max(ratio, lastRatio);
    lastRatio = ratio;
    if (out.passes == 1 ? change <= 0.1 * tol : q < 1.0 && change * q / (1.0 - q) <= tol) {
      out.converged = true;
      break;
    }
    last = change;
  }
  return out;
}

/// The mirror passes' statistics and warning (a solve's and a re-solve's).
void reportMirrorPasses(const MirrorPasses& m, Observer* observer, RunStats& stats, RadiositySolution& sol) {
  if (m.passes <= 0) return;
  stats.add("radiosity.mirror_passes", static_cast<uint64_t>(m.passes));
  stats.series.emplace_back("radiosity.mirror_pass_change", m.changes);
  if (!m.converged) {
    char change[32];
    std::snprintf(change, sizeof change, "%.2g", m.changes.back());
    warn(observer, stats, &sol,
         "hierarchical radiosity: the diffuse light mirrors and glossy lobes pass on (D S+ D) still "
         "changed by " +
             std::string(change) + " of the reflected light in the last of its " + std::to_string(m.passes) +
             " mirror passes (RadiosityOptions::mirrorPasses): light that keeps returning through mirrors "
             "is cut there");
  }
}

/// What resolveHierarchical may change: the power (and colour) of lamps and emitters.
/// Everything else a solve's links and refinement rest on goes into this hash: the
/// geometry, the materials, which shapes emit and with which sides, the lamps' kinds,
/// places, directions and cones, which of them emit at all, and the light at infinity.
uint64_t hashFixedPart(const PreparedScene& scene) {
  SceneHasher h;
  h.h = 0x11ea7e5u;
  hashShapes(h, scene, ShapeEmission::Presence);
  h.add(static_cast<uint64_t>(scene.lights.size()));
  for (const PointLight& l : scene.lights) {
    h.add(static_cast<uint64_t>(l.type));
    h.add(l.position), h.add(l.direction), h.add(l.cosCutoff), h.add(l.cosFalloff);
    h.add(static_cast<uint64_t>(maxComponent(l.intensity) > 0.0f));
  }
  h.add(static_cast<uint64_t>(scene.areaLights.size()));
  h.add(scene.render.ambient);
  h.add(static_cast<uint64_t>(scene.environment.emits()));
  return h.h;
}

}  // namespace

}  // namespace radray::detail

namespace radray {

/// A kept hierarchical solve (RadiosityState): its options, its mesh and hierarchy with
/// their links, and its sides as it left them.
struct RadiosityState::Impl {
  RadiosityOptions options;
  ElementMesh mesh;
  std::unique_ptr<detail::Hierarchy> h;
  std::vector<detail::BaseSide> base;
  uint64_t fixedHash = 0;     ///< hashFixedPart of the scene solved
  bool mirrorPasses = false;  ///< the solve ran mirror passes (its sides' reflectedH is theirs)
  uint64_t links = 0;         ///< links that carry light (the solution's count)
};

RadiosityState::RadiosityState() : impl(std::make_unique<Impl>()) {}
RadiosityState::~RadiosityState() = default;
RadiosityState::RadiosityState(RadiosityState&&) noexcept = default;
RadiosityState& RadiosityState::operator=(RadiosityState&&) noexcept = default;

uint64_t RadiosityState::bytes() const {
  if (!impl || !impl->h) return 0;
  const ElementMesh& m = impl->mesh;
  return impl->h->bytes() + uint64_t(impl->base.capacity()) * sizeof(detail::BaseSide) +
         uint64_t(m.nodeCount()) * sizeof(ElementNode) + uint64_t(m.patches().size()) * sizeof(int32_t);
}

size_t RadiosityState::links() const { return impl && impl->h ? impl->h->links().size() : 0; }
size_t RadiosityState::clusterLinks() const { return impl && impl->h ? impl->h->clusterLinkCount() : 0; }
size_t RadiosityState::elements() const { return impl ? impl->mesh.nodeCount() : 0; }

bool RadiosityState::fits(const PreparedScene& scene) const {
  return impl && impl->h && detail::hashFixedPart(scene) == impl->fixedHash;
}

}  // namespace radray

namespace radray::detail {

std::unique_ptr<RadiositySolution> solveHierarchical(const PreparedScene& scene, ElementMesh meshIn,
                                                     const RadiosityOptions& optionsIn, Observer* observer,
                                                     RunStats& stats, std::unique_ptr<RadiosityState>* keep) {
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  // Kept for re-solves, the hierarchy lives in the state, over the state's own options and mesh.
  std::unique_ptr<RadiosityState> state;
  const bool keeping = keep != nullptr && optionsIn.gatherFrom == nullptr;
  if (keeping) {
    state = std::make_unique<RadiosityState>();
    state->impl->options = optionsIn;
    state->impl->mesh = std::move(meshIn);
  }
  ElementMesh local = keeping ? ElementMesh() : std::move(meshIn);
  ElementMesh& mesh = keeping ? state->impl->mesh : local;
  const RadiosityOptions& options = keeping ? state->impl->options : optionsIn;
  std::vector<SideValues> values;
  std::vector<double> history;
  bool converged = true;
  uint64_t links = 0;
  std::string budgetMessage;
  MirrorPasses mirror;
  {
    auto t = Clock::now();
    auto hierarchy = std::make_unique<Hierarchy>(scene, mesh, options, observer);
    Hierarchy& h = *hierarchy;
    stats.addStage("radiosity.sources", since(t));
    // The error bound is relative to the mean source radiosity (emission or the lamps'
    // first bounce) over the scene's surfaces: the order of the radiosity of the walls.
    const double scale = std::max(h.meanSourceRadiosity(), 1e-30);
    const double eps = options.bfEpsilon * scale;
    h.setEpsilon(eps, scale);
    // Links (and pairs examined, 8 times as many) are bounded by a multiple of the
    // element budget; a well-posed scene stays far below it (the Cornell box needs
    // about 640 links per budget element at budget 1024 and the default bound).
    size_t linkBudget =
        options.linkBudget > 0
            ? static_cast<size_t>(options.linkBudget)
            : static_cast<size_t>(kLinksPerBudgetElement) * std::max(1, options.elementBudget) +
                  static_cast<size_t>(kLinksPerPatch) * mesh.patches().size();
    // The memory limit: what the process holds now is taken off, the rest caps the links.
    const uint64_t memoryLimit = options.memoryLimit > 0 ? options.memoryLimit : physicalMemoryBytes() / 2;
    const uint64_t held = residentBytes();
    std::string budgetSource = std::to_string(kLinksPerBudgetElement) + " per budget element and " +
                               std::to_string(kLinksPerPatch) + " per input patch, or --link-budget";
    if (memoryLimit > 0) {
      const size_t byMemory =
          memoryLimit > held ? static_cast<size_t>((memoryLimit - held) / kBytesPerLink) : 0;
      if (byMemory < linkBudget) {
        linkBudget = std::max<size_t>(byMemory, 1);
        budgetSource = "set by the memory limit of " + std::to_string(memoryLimit >> 20) + " MB, less the " +
                       std::to_string(held >> 20) + " MB the process held when linking began, at " +
                       std::to_string(kBytesPerLink) + " bytes a link; --memory-limit";
      }
      stats.add("radiosity.memory_limit_mb", memoryLimit >> 20);
    }
    stats.add("radiosity.link_budget", linkBudget);
    h.setLinkBudget(linkBudget);
    const int rounds = std::max(1, options.refineRounds);
    for (int round = 0; round < rounds; ++round) {
      // Stage names: "radiosity links", then "radiosity links, round 2" and so on.
      const std::string suffix = round == 0 ? "" : ", round " + std::to_string(round + 1);
      t = Clock::now();
      {
        StageProgress progress(observer, "radiosity links" + suffix);
        if (round == 0) {
          h.refineLamps(eps);  // the lamps' light does not depend on links: refine for it first
          if (options.clustering)
            h.linkClustered(progress);
          else
            h.linkAll(progress);
        } else {
          h.rerefine(progress);  // with the solved radiosities
        }
        h.processWork();
        progress.finish();
      }
      stats.addStage("radiosity.refine", since(t));
      t = Clock::now();
      {
        StageProgress progress(observer, "radiosity form factors" + suffix);
        h.evaluatePending(progress);
      }
      stats.addStage("radiosity.form_factors", since(t));
      t = Clock::now();
      const bool last = round + 1 == rounds;
      StageProgress progress(observer, "radiosity gather" + suffix);
      const bool ok = h.solve(last ? options.tolerance : options.tolerance * 10.0, options.maxIterations,
                              history, progress);
      if (last) converged = ok;
      stats.addStage("radiosity.gather", since(t));
    }
    values = h.store();
    if (options.mirrorPasses > 0 && options.gatherFrom == nullptr && options.mirrorBounces > 0) {
      t = Clock::now();
      mirror = runMirrorPasses(scene, mesh, h, options, observer, values, [&](StageProgress& progress) {
        return h.solve(options.tolerance, options.maxIterations, history, progress);
      });
      stats.add("radiosity.regathered_sides", h.regathered());
      stats.addStage("radiosity.mirror_passes", since(t));
    }
    if (h.linkBudgetHit())
      budgetMessage = "hierarchical radiosity: refinement stopped at its link budget (" +
                      std::to_string(linkBudget) + " links: " + budgetSource + "; " +
                      std::to_string(h.pairsExamined()) +
                      " pairs examined): the remaining pairs were linked unrefined, so the error bound " +
                      std::to_string(eps) + " W/m^2 per link is not met everywhere";
    stats.add("radiosity.pairs_examined", h.pairsExamined());
    for (const Link& l : h.links()) links += l.f > 0.0f;
    links += h.clusterLinkCount();
    stats.add("radiosity.cluster_links", h.clusterLinkCount());
    stats.add("rays.radiosity_form_factors", h.rays());
    // Of those, the cluster links' visibility and the refinement's oracle estimates (the
    // rest are the finest and budget-spent links' form factors).
    stats.add("radiosity.rays_cluster_visibility", h.clusterRays());
    stats.add("radiosity.near_pairs", h.nearPairs());
    stats.add("radiosity.rays_near", h.nearRays());
    stats.add("radiosity.rays_refinement", h.refineRays());
    stats.add("rays.radiosity_sources", h.sourceRays());
    if (keeping) {
      h.keepForResolve();
      RadiosityState::Impl& k = *state->impl;
      k.base = h.snapshot();
      k.fixedHash = hashFixedPart(scene);
      k.mirrorPasses = mirror.passes > 0;
      k.links = links;
      k.h = std::move(hierarchy);
    }
  }
  // The solution takes the mesh; a kept state keeps its own and the solution a copy.
  auto sol = std::make_unique<RadiositySolution>(scene, keeping ? ElementMesh(mesh) : std::move(mesh));
  setAll(*sol, values);
  sol->setLinkCount(links);
  if (!budgetMessage.empty()) warn(observer, stats, sol.get(), budgetMessage);
  if (!converged)
    warn(observer, stats, sol.get(),
         "hierarchical radiosity stopped at its iteration budget (" + std::to_string(options.maxIterations) +
             " gathers) before reaching tolerance " + std::to_string(options.tolerance) +
             "; last relative change " + std::to_string(history.empty() ? 0.0 : history.back()));
  reportMirrorPasses(mirror, observer, stats, *sol);
  sol->setResiduals(std::move(history));
  sol->finalize();
  if (keeping) {
    stats.add("radiosity.state_mb", (state->bytes() + (1u << 19)) >> 20);
    *keep = std::move(state);
  }
  return sol;
}

std::unique_ptr<RadiositySolution> resolveHierarchical(const PreparedScene& scene, RadiosityState& state,
                                                       Observer* observer, RunStats& stats) {
  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); };
  if (!state.fits(scene))
    throw Error(
        "resolveRadiosity: the scene differs from the one solved in more than its lamps' and emitters' "
        "power (geometry, materials, the lamp set or which of them emit): solve it afresh");
  RadiosityState::Impl& k = *state.impl;
  Hierarchy& h = *k.h;
  const RadiosityOptions& options = k.options;
  auto t = Clock::now();
  {
    StageProgress progress(observer, "radiosity sources");
    const uint64_t before = h.sourceRays();
    h.rebind(scene, k.base, k.mirrorPasses, progress);
    stats.add("rays.radiosity_sources", h.sourceRays() - before);
  }
  stats.addStage("radiosity.sources", since(t));
  t = Clock::now();
  std::vector<double> history;
  std::vector<Rgb> dB(k.base.size(), Rgb(0.0f));
  bool converged = true;
  {
    StageProgress progress(observer, "radiosity gather");
    converged = h.solveCorrection(k.base, dB, options.tolerance, options.maxIterations, history, progress);
  }
  stats.addStage("radiosity.gather", since(t));
  // Sources unchanged (an edit undone): the correction is exactly 0 and the base's mirror
  // passes stand as they are, so the solution is the solve's bit for bit.
  const bool unchanged = std::all_of(dB.begin(), dB.end(),
                                     [](const Rgb& d) { return d.x == 0.0f && d.y == 0.0f && d.z == 0.0f; });
  std::vector<SideValues> values = h.store();
  MirrorPasses mirror;
  if (k.mirrorPasses && !unchanged) {
    t = Clock::now();
    const uint64_t before = h.sourceRays();
    mirror = runMirrorPasses(scene, k.mesh, h, options, observer, values, [&](StageProgress& progress) {
      return h.solveCorrection(k.base, dB, options.tolerance, options.maxIterations, history, progress);
    });
    stats.add("rays.radiosity_mirror_passes", h.sourceRays() - before);
    stats.addStage("radiosity.mirror_passes", since(t));
  }
  auto sol = std::make_unique<RadiositySolution>(scene, ElementMesh(k.mesh));
  setAll(*sol, values);
  sol->setLinkCount(k.links);
  if (!converged)
    warn(observer, stats, sol.get(),
         "hierarchical radiosity (re-solve) stopped at its iteration budget (" +
             std::to_string(options.maxIterations) + " gathers) before reaching tolerance " +
             std::to_string(options.tolerance));
  reportMirrorPasses(mirror, observer, stats, *sol);
  stats.add("radiosity.cluster_links", h.clusterLinkCount());
  sol->setResiduals(std::move(history));
  sol->finalize();
  return sol;
}

}  // namespace radray::detail
