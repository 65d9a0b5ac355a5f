// The solution file format (RadiositySolution::save, load, toBytes, fromBytes): a magic
// string, a format version, the scene hash, then the element mesh, the values and the
// diagnostics, written with BinaryWriter and read back with BinaryReader's bounds checks.
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/binary_io.h"
#include "radiosity/solution.h"

namespace radray {

namespace {

constexpr char kMagic[8] = {'R', 'R', 'A', 'Y', 'R', 'A', 'D', '\0'};
// 2: ElementNode::contactEdges (version 1 files still load); 3: the sun of an environment
// map is in SideValues::direct (older files of a scene with a sun are refused).
constexpr uint32_t kVersion = 3;

}  // namespace

void RadiositySolution::save(const std::string& path) const {
  namespace fs = std::filesystem;
  AtomicFile tmp{fs::path(path)};
  {
    std::ofstream out(tmp.path(), std::ios::binary | std::ios::trunc);
    if (!out) throw Error("cannot write solution file '" + path + "'");
    write(out);
    out.flush();
    if (!out) throw Error("cannot write solution file '" + path + "'");
  }
  std::error_code ec;
  if (!tmp.commit(ec)) throw Error("cannot write solution file '" + path + "': " + ec.message());
}

std::string RadiositySolution::toBytes() const {
  std::ostringstream out(std::ios::binary);
  write(out);
  return std::move(out).str();
}

std::unique_ptr<RadiositySolution> RadiositySolution::fromBytes(const std::string& bytes,
                                                                const std::string& name,
                                                                const PreparedScene& scene) {
  std::istringstream in(bytes, std::ios::binary);
  return read(in, name, scene);
}

void RadiositySolution::write(std::ostream& out) const {
  {
    BinaryWriter w(out);
    w.bytes(kMagic, sizeof(kMagic));
    w.pod(kVersion);
    w.pod(mSceneHash);
    const ElementMesh::Raw& r = mMesh.raw();
    w.vec(r.nodes);
    w.vec(r.patches);
    w.pod(static_cast<uint64_t>(r.top.size()));
    for (size_t s = 0; s < r.top.size(); ++s) {
      w.vec(r.top[s]);
      w.vec(r.neighbours[s]);
      w.vec(r.polyEdges[s]);
    }
    w.vec(mValues);
    w.vec(mCorners);
    w.pod(static_cast<uint64_t>(mVertexCount));
    w.pod(mLinkCount);
    w.vec(mResiduals);
    w.pod(static_cast<uint64_t>(mDiagnostics.size()));
    for (const Diagnostic& d : mDiagnostics) {
      w.str(d.loc.file);
      w.pod(d.loc.line);
      w.pod(d.loc.column);
      w.str(d.message);
    }
  }
}

std::unique_ptr<RadiositySolution> RadiositySolution::load(const std::string& path,
                                                           const PreparedScene& scene) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open solution file '" + path + "'");
  return read(in, path, scene);
}

std::unique_ptr<RadiositySolution> RadiositySolution::read(std::istream& in, const std::string& path,
                                                           const PreparedScene& scene) {
  BinaryReader r(in, "solution file '" + path + "' is truncated or corrupt");
  char magic[8];
  if (!r.tryBytes(magic, sizeof(magic)) || std::memcmp(magic, kMagic, sizeof(kMagic)) != 0)
    throw Error("'" + path + "' is not a radray radiosity solution file");
  uint32_t version = 0;
  r.pod(version);
  if (version < 1 || version > kVersion)
    throw Error("solution file '" + path + "' has version " + std::to_string(version) +
                "; this build reads versions 1 to " + std::to_string(kVersion));
  if (version < 3 && scene.environment.hasSun())
    throw Error(
        "solution file '" + path + "' has version " + std::to_string(version) +
        ", which kept the environment's sun in the indirect light; the hybrid now lights with it per pixel: "
        "solve again");
  auto sol = std::make_unique<RadiositySolution>();
  r.pod(sol->mSceneHash);
  if (sol->mSceneHash != hashSceneForRadiosity(scene))
    throw Error("solution file '" + path + "' was made for another scene");
  ElementMesh::Raw raw;
  r.vec(raw.nodes);
  if (version == 1)  // no contact-edge bits then (the byte was padding): none
    for (ElementNode& n : raw.nodes) n.contactEdges = 0;
  r.vec(raw.patches);
  uint64_t ns = 0;
  r.pod(ns);
  if (ns != scene.shapes.size()) r.corrupt();
  raw.top.resize(ns), raw.neighbours.resize(ns), raw.polyEdges.resize(ns);
  for (size_t s = 0; s < ns; ++s) {
    r.vec(raw.top[s]);
    r.vec(raw.neighbours[s]);
    r.vec(raw.polyEdges[s]);
  }
  // Indices must stay inside what they index (a corrupt file must not crash a lookup).
  const auto nn = static_cast<int64_t>(raw.nodes.size());
  for (int64_t i = 0; i < nn; ++i) {
    const ElementNode& n = raw.nodes[static_cast<size_t>(i)];
    if (n.shape >= ns || n.prim >= scene.shapes[n.shape].indices.size()) r.corrupt();
    if (n.childCount && (n.firstChild <= i || n.firstChild + n.childCount > nn)) r.corrupt();
    // A tree: children come after their parent (nodes are only appended) and name it, so
    // no walk over the hierarchy can loop or visit a node twice.
    for (int c = 0; c < n.childCount; ++c)
      if (raw.nodes[static_cast<size_t>(n.firstChild + c)].parent != i) r.corrupt();
  }
  for (const auto& t : raw.top)
    for (int32_t i : t)
      if (i < kNoNode || i >= nn) r.corrupt();
  for (int32_t p : raw.patches)
    if (p < 0 || p >= nn) r.corrupt();
  sol->mMesh.setRaw(std::move(raw));
  r.vec(sol->mValues);
  r.vec(sol->mCorners);
  if (sol->mValues.size() != static_cast<size_t>(nn) * 2 ||
      (!sol->mCorners.empty() && sol->mCorners.size() != static_cast<size_t>(nn) * 6))
    r.corrupt();
  uint64_t vc = 0;
  r.pod(vc);
  sol->mVertexCount = vc;
  r.pod(sol->mLinkCount);
  r.vec(sol->mResiduals);
  uint64_t nd = 0;
  r.pod(nd);
  if (nd > (1u << 24)) r.corrupt();
  for (uint64_t i = 0; i < nd; ++i) {
    Diagnostic d;
    r.str(d.loc.file);
    r.pod(d.loc.line);
    r.pod(d.loc.column);
    r.str(d.message);
    sol->mDiagnostics.push_back(std::move(d));
  }
  // The leaves and vertex fans (for the hybrid's vertex gather) from the mesh; the
  // corner values stay the file's.
  std::vector<SideValues> corners = std::move(sol->mCorners);
  const size_t vertices = sol->mVertexCount;
  sol->finalize();
  if (!corners.empty()) sol->mCorners = std::move(corners);
  sol->mVertexCount = vertices;
  return sol;
}

}  // namespace radray
