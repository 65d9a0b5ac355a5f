#include "integrate/vertex_gather.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "radray/error.h"

namespace radray {

namespace {

constexpr char kMagic[8] = {'R', 'R', 'V', 'G', 'A', 'T', 'H', '\n'};
constexpr uint32_t kVersion = 1;

/// FNV-1a over raw bytes, continued from `h`.
uint64_t hashBytes(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}
template <class T>
uint64_t hashPod(uint64_t h, const T& v) {
  return hashBytes(h, &v, sizeof(T));
}

template <class T>
void put(std::ostream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof(T));
}

}  // namespace

uint64_t fingerprintSolution(const RadiositySolution& solution) {
  uint64_t h = 14695981039346656037ull;
  h = hashPod(h, solution.sceneHash());
  const size_t nodes = solution.mesh().nodeCount();
  h = hashPod(h, static_cast<uint64_t>(nodes));
  h = hashPod(h, static_cast<uint64_t>(solution.elementCount()));
  for (const RadiositySolution::Fan& f : solution.fans()) {
    h = hashPod(h, f.p), h = hashPod(h, f.n), h = hashPod(h, f.element);
    h = hashPod(h, f.shape), h = hashPod(h, f.insideBary);
  }
  for (size_t n = 0; n < nodes; ++n)
    for (int side = 0; side < 2; ++side) {
      const SideValues& v = solution.values(static_cast<int32_t>(n), side);
      h = hashPod(h, v.total), h = hashPod(h, v.direct), h = hashPod(h, v.emitted);
    }
  return h;
}

VertexGather::VertexGather(const RadiositySolution& solution, std::vector<Rgb> perFanSide, VertexGatherStats stats)
    : mValues(std::move(perFanSide)), mStats(stats), mFingerprint(fingerprintSolution(solution)) {
  auto corners = std::make_shared<RadiositySolution>(solution);
  corners->setGatheredIndirect(mValues);  // throws Error for a wrong count
  mCorners = std::move(corners);
}

bool VertexGather::at(const SolutionPoint& at, bool frontSide, Shading mode, Rgb& out) const {
  return mCorners->gatheredIndirect(at, frontSide, mode, out);
}

float VertexGather::spread(const SolutionPoint& at, bool frontSide) const {
  return mCorners->gatheredSpread(at, frontSide);
}

void VertexGather::save(const std::string& path) const {
  std::ostringstream out(std::ios::binary);
  out.write(kMagic, sizeof(kMagic));
  put(out, kVersion);
  put(out, mFingerprint);
  put(out, static_cast<uint64_t>(mValues.size() / 2));  // fans
  put(out, static_cast<uint64_t>(mStats.points));
  put(out, mStats.raysPerPoint);
  put(out, mStats.rays);
  put(out, mStats.shadowRays);
  for (const Rgb& v : mValues) put(out, v.x), put(out, v.y), put(out, v.z);
  try {
    writeFileAtomically(path, out.str());
  } catch (const Error& e) {
    throw Error(std::string("vertex gather file: ") + e.what());
  }
}

std::shared_ptr<const VertexGather> VertexGather::load(const std::string& path, const RadiositySolution& solution) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open vertex gather file '" + path + "'");
  auto corrupt = [&] { return Error("vertex gather file '" + path + "' is truncated or corrupt"); };
  auto get = [&](auto& v) {
    in.read(reinterpret_cast<char*>(&v), sizeof(v));
    if (!in) throw corrupt();
  };
  char magic[8];
  in.read(magic, sizeof(magic));
  if (!in || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw Error("'" + path + "' is not a radray vertex gather file");
  uint32_t version = 0;
  get(version);
  if (version != kVersion)
    throw Error("vertex gather file '" + path + "' has version " + std::to_string(version) +
                "; this build reads version " + std::to_string(kVersion));
  uint64_t fingerprint = 0, fans = 0, points = 0;
  VertexGatherStats st;
  get(fingerprint);
  get(fans);
  get(points);
  get(st.raysPerPoint);
  get(st.rays);
  get(st.shadowRays);
  st.points = static_cast<size_t>(points);
  if (fans != solution.fans().size() || fingerprint != fingerprintSolution(solution))
    throw Error("vertex gather file '" + path + "' was gathered over another radiosity solution (" +
                std::to_string(fans) + " vertex fans; this solution has " + std::to_string(solution.fans().size()) +
                (fans == solution.fans().size() ? ", with other values" : "") + "): gather again");
  std::vector<Rgb> values(static_cast<size_t>(fans) * 2);
  for (Rgb& v : values) {
    get(v.x), get(v.y), get(v.z);
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) throw corrupt();
  }
  if (in.peek() != std::char_traits<char>::eof()) throw corrupt();
  return std::make_shared<const VertexGather>(solution, std::move(values), st);
}

}  // namespace radray
