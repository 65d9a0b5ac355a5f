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
  size_t points = 0;     ///< fan sides gathered
  uint32_t raysPerPoint = 0;
  uint64_t rays = 0;     ///< gather rays
  uint64_t shadowRays = 0;
};

/// A 64-bit fingerprint of a finalized solution: its scene hash, mesh size, fans and
/// every node's values. A gather belongs to the solution with the same fingerprint.
uint64_t fingerprintSolution(const RadiositySolution& solution);

/// The gathered incident radiance W/(m^2 sr) (cosine-weighted mean; times k_d: what
/// leaves) per vertex fan and side of one solution, and its interpolation over the
/// solution's leaves (Gouraud over a leaf's corners, T-vertices as for the solution's own
/// vertex values). Immutable; share it with std::shared_ptr<const VertexGather>.
class VertexGather {
 public:
  /// `perFanSide`: index 2 fan + side, size 2 solution.fans().size(); throws Error
  /// otherwise. The solution is read, not kept (a gather may outlive it).
  VertexGather(const RadiositySolution& solution, std::vector<Rgb> perFanSide, VertexGatherStats stats = {});

  /// The gathered value at `at` (a place in the solution it was made for), Gouraud or
  /// flat (the corners' mean). False off the solution.
  bool at(const SolutionPoint& at, bool frontSide, Shading mode, Rgb& out) const;
  /// The largest corner luminance over the smallest at `at` (infinity when the smallest
  /// is 0 and the largest not; 1 off the solution).
  float spread(const SolutionPoint& at, bool frontSide) const;

  const std::vector<Rgb>& values() const { return mValues; }
  const VertexGatherStats& stats() const { return mStats; }
  /// fingerprintSolution of the solution it was gathered over.
  uint64_t solutionFingerprint() const { return mFingerprint; }

  /// Writes a versioned binary file atomically (core/atomic_file.h): the values, the
  /// solution's fingerprint and fan count, and the stats. Throws Error naming the file.
  void save(const std::string& path) const;
  /// Reads a file written by save() for `solution`. Throws Error naming the file when it
  /// cannot be opened, is not a gather file, has another version, is truncated, or was
  /// "gathered over another radiosity solution" (its fingerprint or fan count differ).
  static std::shared_ptr<const VertexGather> load(const std::string& path, const RadiositySolution& solution);

 private:
  std::vector<Rgb> mValues;
  VertexGatherStats mStats;
  uint64_t mFingerprint = 0;
  /// The values spread over the leaves' corners: a copy of the solution that holds them
  /// (RadiositySolution::setGatheredIndirect; radiosity/ keeps the corner and T-vertex
  /// bookkeeping private). The caller's solution is never written.
  std::shared_ptr<const RadiositySolution> mCorners;
};

}  // namespace radray
