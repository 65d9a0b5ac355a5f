#include "integrate/vertex_gather.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/binary_io.h"
#include "core/hash.h"
#include "radray/error.h"

namespace radray {

namespace {

constexpr char kMagic[8] = {'R', 'R', 'V', 'G', 'A', 'T', 'H', '\n'};
constexpr uint32_t kVersion = 2;  // 2: the leaves' means (the bubble)

/// The bubble's shape, zero on a leaf's edges and 1 at its centroid: sqrt(27 w0 w1 w2), a
/// plateau rather than the cubic 27 w0 w1 w2's peak (darker corners and edges beside a flat
/// middle are the common case: classroom relMSE 0.0131 against the cubic's 0.0156).
inline float bubbleAt(const Vec3& w) { return std::sqrt(std::max(27.0f * w.x * w.y * w.z, 0.0f)); }
/// Its mean over a triangle: sqrt(27) 2 Gamma(3/2)^3 / Gamma(9/2) = 4 pi sqrt(3) / 35.
constexpr float kBubbleMean = 0.62187f;
/// Conjugate-gradient iterations of the fit (fitFanValues); it stops earlier once converged.
constexpr int kFitIterations = 200;

/// The fans' values fitted to both gathers (VertexGather's constructor): x minimises
///   sum over fan sides  (x_f - P_f)^2 / varP_f  +  sum over leaf sides  (c_l(x) - M_l)^2 / varM_l,
/// c_l(x) the mean of the leaf's corners' fan values, by conjugate gradients on the
/// normal equations (Jacobi-preconditioned; the three channels as three systems at once).
/// A negative variance marks a side that was not gathered (weight 0). Variances are
/// floored at (1e-3 of the mean gathered luminance)^2, so an exact, noiseless estimate
/// (all rays alike) weighs much but finitely.
std::vector<Rgb> fitFanValues(const RadiositySolution& solution, const std::vector<Rgb>& points,
                              const std::vector<float>& pointVariances, const std::vector<Rgb>& means,
                              const std::vector<float>& meanVariances, int iterations) {
  const auto& leaves = solution.leaves();
  const size_t nf = points.size(), nl = means.size();
  double sumLum = 0.0;
  size_t counted = 0;
  for (size_t i = 0; i < nf; ++i)
    if (pointVariances[i] >= 0.0f) sumLum += luminance(points[i]), ++counted;
  for (size_t i = 0; i < nl; ++i)
    if (meanVariances[i] >= 0.0f) sumLum += luminance(means[i]), ++counted;
  if (counted == 0) return points;
  const double floorVar = std::max(1e-30, std::pow(1e-3 * sumLum / double(counted), 2.0));
  auto weight = [&](float v) { return v < 0.0f ? 0.0 : 1.0 / std::max(double(v), floorVar); };
  std::vector<double> wf(nf), wl(nl);
  for (size_t i = 0; i < nf; ++i) wf[i] = weight(pointVariances[i]);
  for (size_t i = 0; i < nl; ++i) wl[i] = weight(meanVariances[i]);
  // Each leaf side's corners (fan sides), -1 for none.
  std::vector<std::array<int64_t, 3>> corner(nl, {-1, -1, -1});
  std::vector<int> cornerCount(nl, 0);
  for (size_t i = 0; i < leaves.size(); ++i)
    for (size_t side = 0; side < 2; ++side) {
      const size_t l = i * 2 + side;
      if (wl[l] == 0.0) continue;
      for (int k = 0; k < 3; ++k)
        if (const int32_t f = solution.cornerFan(leaves[i], k); f >= 0)
          corner[l][k] = int64_t(f) * 2 + int64_t(side), ++cornerCount[l];
      if (cornerCount[l] == 0) wl[l] = 0.0;
    }
  using D3 = glm::dvec3;
  // K x = W_f x + A^T W_l A x; b = W_f P + A^T W_l M; diag(K) for the preconditioner.
  std::vector<double> diag(wf);
  std::vector<D3> b(nf, D3(0.0));
  for (size_t f = 0; f < nf; ++f) b[f] = wf[f] * D3(points[f]);
  for (size_t l = 0; l < nl; ++l) {
    if (wl[l] == 0.0) continue;
    const double a = 1.0 / cornerCount[l];
    for (int64_t f : corner[l])
      if (f >= 0) b[size_t(f)] += wl[l] * a * D3(means[l]), diag[size_t(f)] += wl[l] * a * a;
  }
  std::vector<D3> am(nl);
  auto apply = [&](const std::vector<D3>& x, std::vector<D3>& y) {
    for (size_t f = 0; f < nf; ++f) y[f] = wf[f] * x[f];
    for (size_t l = 0; l < nl; ++l) {
      if (wl[l] == 0.0) continue;
      D3 c(0.0);
      for (int64_t f : corner[l])
        if (f >= 0) c += x[size_t(f)];
      am[l] = c * (wl[l] / (double(cornerCount[l]) * cornerCount[l]));
    }
    for (size_t l = 0; l < nl; ++l) {
      if (wl[l] == 0.0) continue;
      for (int64_t f : corner[l])
        if (f >= 0) y[size_t(f)] += am[l];
    }
  };
  std::vector<D3> x(nf), r(nf), z(nf), p(nf), q(nf);
  for (size_t f = 0; f < nf; ++f) x[f] = D3(points[f]);
  apply(x, q);
  D3 rz(0.0), bb(0.0);
  for (size_t f = 0; f < nf; ++f) {
    r[f] = b[f] - q[f];
    z[f] = diag[f] > 0.0 ? r[f] / diag[f] : D3(0.0);
    p[f] = z[f];
    rz += r[f] * z[f];
    bb += b[f] * (diag[f] > 0.0 ? b[f] / diag[f] : D3(0.0));
  }
  for (int it = 0; it < iterations; ++it) {
    if (rz.x <= 1e-16 * bb.x && rz.y <= 1e-16 * bb.y && rz.z <= 1e-16 * bb.z) break;
    apply(p, q);
    D3 pq(0.0);
    for (size_t f = 0; f < nf; ++f) pq += p[f] * q[f];
    const D3 alpha = glm::mix(D3(0.0), rz / pq, glm::greaterThan(pq, D3(0.0)));
    D3 rzNew(0.0);
    for (size_t f = 0; f < nf; ++f) {
      x[f] += alpha * p[f];
      r[f] -= alpha * q[f];
      z[f] = diag[f] > 0.0 ? r[f] / diag[f] : D3(0.0);
      rzNew += r[f] * z[f];
    }
    const D3 beta = glm::mix(D3(0.0), rzNew / rz, glm::greaterThan(rz, D3(0.0)));
    rz = rzNew;
    for (size_t f = 0; f < nf; ++f) p[f] = z[f] + beta * p[f];
  }
  std::vector<Rgb> out(nf);
  for (size_t f = 0; f < nf; ++f) out[f] = diag[f] > 0.0 ? Rgb(glm::max(x[f], D3(0.0))) : points[f];
  return out;
}

}  // namespace

uint64_t fingerprintSolution(const RadiositySolution& solution) {
  uint64_t h = kFnv1aOffsetBasis;
  h = fnv1aOf(solution.sceneHash(), h);
  const size_t nodes = solution.mesh().nodeCount();
  h = fnv1aOf(static_cast<uint64_t>(nodes), h);
  h = fnv1aOf(static_cast<uint64_t>(solution.elementCount()), h);
  for (const RadiositySolution::Fan& f : solution.fans()) {
    h = fnv1aOf(f.p, h), h = fnv1aOf(f.n, h), h = fnv1aOf(f.element, h);
    h = fnv1aOf(f.shape, h), h = fnv1aOf(f.insideBary, h);
  }
  for (size_t n = 0; n < nodes; ++n)
    for (int side = 0; side < 2; ++side) {
      const SideValues& v = solution.values(static_cast<int32_t>(n), side);
      h = fnv1aOf(v.total, h), h = fnv1aOf(v.direct, h), h = fnv1aOf(v.emitted, h);
    }
  return h;
}

VertexGather::VertexGather(const RadiositySolution& solution, std::vector<Rgb> perFanSide,
                           std::vector<Rgb> leafMeans, VertexGatherStats stats,
                           const std::vector<float>& meanVariances, const std::vector<float>& fanVariances)
    : mValues(std::move(perFanSide)),
      mLeafMeans(std::move(leafMeans)),
      mStats(stats),
      mFingerprint(fingerprintSolution(solution)) {
  const auto& leaves = solution.leaves();
  if (!mLeafMeans.empty() && mLeafMeans.size() != leaves.size() * 2)
    throw Error("VertexGather: " + std::to_string(mLeafMeans.size()) + " leaf means for " +
                std::to_string(leaves.size()) + " leaves (two sides each)");
  if (!meanVariances.empty() && meanVariances.size() != mLeafMeans.size())
    throw Error("VertexGather: " + std::to_string(meanVariances.size()) + " variances for " +
                std::to_string(mLeafMeans.size()) + " leaf means");
  if (!fanVariances.empty() && fanVariances.size() != mValues.size())
    throw Error("VertexGather: " + std::to_string(fanVariances.size()) + " variances for " +
                std::to_string(mValues.size()) + " fan sides");
  if (!fanVariances.empty() && !meanVariances.empty() && mValues.size() == solution.fans().size() * 2)
    mValues = fitFanValues(solution, mValues, fanVariances, mLeafMeans, meanVariances, kFitIterations);
  mCorners = solution.spreadToCorners(mValues);  // throws Error for a wrong count
  if (mLeafMeans.empty()) return;
  mBubble.assign(solution.mesh().nodeCount() * 2, Rgb(0.0f));
  for (size_t i = 0; i < leaves.size(); ++i)
    for (size_t side = 0; side < 2; ++side) {
      const size_t ns = static_cast<size_t>(leaves[i]) * 2 + side;
      const Rgb* c = &mCorners[ns * 3];
      const Rgb m = (c[0] + c[1] + c[2]) * (1.0f / 3.0f);
      Rgb& mean = mLeafMeans[i * 2 + side];
      if (!meanVariances.empty()) {
        const float d = luminance(mean - m), s2 = meanVariances[i * 2 + side];
        const float keep = s2 < 0.0f ? 0.0f : d * d + s2 > 0.0f ? d * d / (d * d + s2) : 0.0f;
        mean = m + keep * (mean - m);
      }
      mBubble[ns] = (mean - m) * (1.0f / kBubbleMean);
    }
}

bool VertexGather::at(const SolutionPoint& at, bool frontSide, Shading mode, Rgb& out) const {
  if (at.leaf == kNoNode || static_cast<size_t>(at.leaf) * 6 + 5 >= mCorners.size()) return false;
  const size_t ns = static_cast<size_t>(at.leaf) * 2 + (frontSide ? 0 : 1);
  const Rgb* c = &mCorners[ns * 3];
  const Rgb bubble = mBubble.empty() ? Rgb(0.0f) : mBubble[ns];
  if (mode == Shading::Flat) {  // the leaf's mean (the corners' without leaf means)
    out = glm::max((c[0] + c[1] + c[2]) * (1.0f / 3.0f) + kBubbleMean * bubble, Rgb(0.0f));
    return true;
  }
  const Vec3& w = at.w;
  out = glm::max(w.x * c[0] + w.y * c[1] + w.z * c[2] + bubbleAt(w) * bubble, Rgb(0.0f));
  return true;
}

float VertexGather::spread(const SolutionPoint& at, bool frontSide) const {
  if (at.leaf == kNoNode || static_cast<size_t>(at.leaf) * 6 + 5 >= mCorners.size()) return 1.0f;
  const Rgb* c = &mCorners[(static_cast<size_t>(at.leaf) * 2 + (frontSide ? 0 : 1)) * 3];
  const float a = luminance(c[0]), b = luminance(c[1]), d = luminance(c[2]);
  const float lo = std::min(a, std::min(b, d)), hi = std::max(a, std::max(b, d));
  if (!(hi > 0.0f)) return 1.0f;
  return lo > 0.0f ? hi / lo : INFINITY;
}

std::string VertexGather::toBytes() const {
  std::string bytes;
  BinaryWriter out(bytes);
  out.bytes(kMagic, sizeof(kMagic));
  out.pod(kVersion);
  out.pod(mFingerprint);
  out.pod(static_cast<uint64_t>(mValues.size() / 2));     // fans
  out.pod(static_cast<uint64_t>(mLeafMeans.size() / 2));  // leaves with means (0: none)
  out.pod(static_cast<uint64_t>(mStats.points));
  out.pod(static_cast<uint64_t>(mStats.leafSides));
  out.pod(mStats.leafRays);
  out.pod(mStats.raysPerPoint);
  out.pod(mStats.rays);
  out.pod(mStats.shadowRays);
  for (const Rgb& v : mValues) out.pod(v);
  for (const Rgb& v : mLeafMeans) out.pod(v);
  return bytes;
}

void VertexGather::save(const std::string& path) const {
  const std::string bytes = toBytes();
  try {
    writeFileAtomically(path, bytes);
  } catch (const Error& e) {
    throw Error(std::string("vertex gather file: ") + e.what());
  }
}

std::shared_ptr<const VertexGather> VertexGather::fromBytes(const std::string& bytes, const std::string& name,
                                                            const RadiositySolution& solution) {
  BinaryReader in(bytes, "vertex gather file '" + name + "' is truncated or corrupt");
  char magic[8];
  if (!in.tryBytes(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw Error("'" + name + "' is not a radray vertex gather file");
  const auto version = in.pod<uint32_t>();
  if (version != kVersion)
    throw Error("vertex gather file '" + name + "' has version " + std::to_string(version) +
                "; this build reads version " + std::to_string(kVersion));
  const auto fingerprint = in.pod<uint64_t>(), fans = in.pod<uint64_t>(), leaves = in.pod<uint64_t>();
  VertexGatherStats st;
  st.points = static_cast<size_t>(in.pod<uint64_t>());
  st.leafSides = static_cast<size_t>(in.pod<uint64_t>());
  in.pod(st.leafRays);
  in.pod(st.raysPerPoint);
  in.pod(st.rays);
  in.pod(st.shadowRays);
  if (fans != solution.fans().size() || fingerprint != fingerprintSolution(solution))
    throw Error("vertex gather file '" + name + "' was gathered over another radiosity solution (" +
                std::to_string(fans) + " vertex fans; this solution has " +
                std::to_string(solution.fans().size()) +
                (fans == solution.fans().size() ? ", with other values" : "") + "): gather again");
  if (leaves != 0 && leaves != solution.leaves().size()) in.corrupt();
  auto read = [&](uint64_t count) {
    if (count * 2 > in.remaining() / sizeof(Rgb)) in.corrupt();
    std::vector<Rgb> values(static_cast<size_t>(count) * 2);
    for (Rgb& v : values) {
      in.pod(v);
      if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) in.corrupt();
    }
    return values;
  };
  std::vector<Rgb> values = read(fans);
  std::vector<Rgb> means = read(leaves);
  if (in.remaining() != 0) in.corrupt();
  return std::make_shared<const VertexGather>(solution, std::move(values), std::move(means), st);
}

std::shared_ptr<const VertexGather> VertexGather::load(const std::string& path,
                                                       const RadiositySolution& solution) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw Error("cannot open vertex gather file '" + path + "'");
  std::ostringstream bytes;
  bytes << file.rdbuf();
  if (file.bad()) throw Error("vertex gather file '" + path + "' is truncated or corrupt");
  return fromBytes(std::move(bytes).str(), path, solution);
}

}  // namespace radray
