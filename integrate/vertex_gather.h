// VertexGather: the final gather at a radiosity solution's vertices (gatherAtVertices,
// integrate/hybrid.h) as an immutable value of its own, beside the const solution it was
// gathered over: the hybrid reads it, the solution is never written after the solve.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "radiosity/solution.h"

namespace radray {

/// What gatherAtVertices counted.
struct VertexGatherStats {
  size_t points = 0;      ///< fan sides gathered
  size_t leafSides = 0;   ///< leaf sides whose means were gathered
  uint64_t leafRays = 0;  ///< their rays (with their area: VertexGatherOptions::leafMeans)
  uint32_t raysPerPoint = 0;
  uint64_t rays = 0;  ///< gather rays
  uint64_t shadowRays = 0;
  /// The estimates' measured noise over what their rays' variance / n states, fans and
  /// leaves (a repeat gather at every 16th point; 1: not measured). Not saved in the file.
  float noiseScaleFans = 1.0f, noiseScaleLeaves = 1.0f;
  uint64_t repeatRays = 0;  ///< the repeat gather's rays (in `rays` too). Not saved in the file.
};

/// A 64-bit fingerprint of a finalized solution: its scene hash, mesh size, fans and
/// every node's values. A gather belongs to the solution with the same fingerprint.
uint64_t fingerprintSolution(const RadiositySolution& solution);

/// The gathered incident radiance W/(m^2 sr) (cosine-weighted mean; times k_d: what
/// leaves) per vertex fan and side of one solution, and its mean over each leaf side, and
/// their interpolation over the solution's leaves: Gouraud over a leaf's corners
/// (T-vertices as for the solution's own vertex values) plus a bubble sqrt(27 w0 w1 w2) A,
/// zero on the leaf's edges (the interpolant stays continuous), with A set so that the
/// interpolant's mean over the leaf is the gathered mean M: A = (M - mean of the corners)
/// / 0.62187 (the bubble's mean). Corners alone read the lower irradiance at corners and edges (beside walls
/// and frames, under furniture) into the elements' middles (docs/hybrid.md, "The vertex gather"). Immutable;
/// share it with std::shared_ptr<const VertexGather>.
class VertexGather {
 public:
  /// `perFanSide`: index 2 fan + side, size 2 solution.fans().size(); `leafMeans`: the
  /// gathered mean over the i-th of solution.leaves() at index 2 i + side, size 2
  /// leaves().size(), or empty for no bubble (corners only). `meanVariances` (empty, or
  /// one per leaf mean): each mean's own noise sigma^2 (luminance); a mean departing from
  /// its corners' mean by d keeps d^2 / (d^2 + sigma^2) of d (a Wiener filter's
  /// shrinkage), so that a difference that is only the mean's noise does not show as a
  /// blot per element. leafMeans() are the shrunk means. Throws Error for other sizes.
  /// The solution is read, not kept (a gather may outlive it).
  ///
  /// `fanVariances` (empty, or one per fan side) with `meanVariances`: the fans' values
  /// are fitted to both gathers before the bubbles are set, weighted least squares on
  /// (x_f - P_f)^2 / var_f and (c_l - M_l)^2 / var_l, c_l the mean of leaf l's corners: a
  /// corner then also follows the means of the leaves around it, which have more rays
  /// than its own point, so its noise no longer shows as each leaf's bubble (facets on
  /// long leaves) and the bubbles keep only what the linear field cannot. A negative
  /// variance marks a side that was not gathered. values() are the fitted values.
  VertexGather(const RadiositySolution& solution, std::vector<Rgb> perFanSide,
               std::vector<Rgb> leafMeans = {}, VertexGatherStats stats = {},
               const std::vector<float>& meanVariances = {}, const std::vector<float>& fanVariances = {});

  /// The gathered value at `at` (a place in the solution it was made for): Gouraud with
  /// the bubble, or flat (the leaf's mean). False off the solution.
  bool at(const SolutionPoint& at, bool frontSide, Shading mode, Rgb& out) const;
  /// The largest corner luminance over the smallest at `at` (infinity when the smallest
  /// is 0 and the largest not; 1 off the solution).
  float spread(const SolutionPoint& at, bool frontSide) const;

  const std::vector<Rgb>& values() const { return mValues; }
  /// The gathered means per leaf and side (solution.leaves() order), empty without them.
  const std::vector<Rgb>& leafMeans() const { return mLeafMeans; }
  const VertexGatherStats& stats() const { return mStats; }
  /// fingerprintSolution of the solution it was gathered over.
  uint64_t solutionFingerprint() const { return mFingerprint; }

  /// The bytes of the versioned gather file: the values, the solution's fingerprint, fan
  /// and leaf counts, and the stats (what save() writes; e.g. to broadcast to MPI ranks).
  std::string toBytes() const;
  /// A gather from toBytes()'s bytes, for `solution`; `name` stands for the file in the
  /// errors, which are load()'s: not a gather file, another version, truncated or corrupt,
  /// or "gathered over another radiosity solution" (its fingerprint or fan count differ).
  static std::shared_ptr<const VertexGather> fromBytes(const std::string& bytes, const std::string& name,
                                                       const RadiositySolution& solution);
  /// Writes toBytes() to a file atomically (core/atomic_file.h). Throws Error naming the file.
  void save(const std::string& path) const;
  /// Reads a file written by save() for `solution` (fromBytes of its bytes). Throws Error
  /// naming the file when it cannot be opened, and fromBytes's errors.
  static std::shared_ptr<const VertexGather> load(const std::string& path, const RadiositySolution& solution);

 private:
  std::vector<Rgb> mValues;
  std::vector<Rgb> mLeafMeans;
  VertexGatherStats mStats;
  uint64_t mFingerprint = 0;
  /// mValues spread over the leaves' corners (RadiositySolution::spreadToCorners): per
  /// node, 2 sides, 3 corners.
  std::vector<Rgb> mCorners;
  /// Per node and side: the bubble's amplitude A (empty without leaf means).
  std::vector<Rgb> mBubble;
};

}  // namespace radray
