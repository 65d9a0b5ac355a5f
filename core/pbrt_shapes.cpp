// The pbrt-v4 loader's shapes: analytic and triangle meshes, PLY files (gzip too), object
// instances (Builder members, core/pbrt_builder.h).
#include <unistd.h>
#include <zlib.h>

#include "core/pbrt_builder.h"

namespace radray::pbrt {

void Builder::shape(const Directive& d0) {
  const Directive d = withAttributes(d0, "shape");
  const std::string& type = d.args[0].text;
  requireName(
      "shape", type, d.args[0].loc,
      {"bilinearmesh", "curve", "cylinder", "disk", "loopsubdiv", "plymesh", "sphere", "trianglemesh"});
  Params p(d, "Shape " + quote(type));
  if (type == "curve") {
    mDesc.warnings.push_back({d.loc,
                              "shape 'curve' is not supported (ignored); supported shapes: "
                              "bilinearmesh, cylinder, disk, loopsubdiv, plymesh, sphere, trianglemesh"});
    return;
  }
  if (!allFinite(mState.ctm)) throw SceneError(d.loc, p.what() + ": the current transform is not finite");
  ShapeDesc s;
  s.id = type + "@" + std::to_string(d.loc.line);
  s.loc = d.loc;
  s.toWorld = mState.ctm;
  if (type == "trianglemesh" || type == "bilinearmesh" || type == "loopsubdiv") {
    s.type = ShapeType::Mesh;
    s.mesh = meshFromParams(p, type);
  } else if (type == "plymesh") {
    s.type = ShapeType::Mesh;
    s.mesh = plyMesh(p);
  } else if (type == "sphere") {
    s.type = ShapeType::Sphere;
    const double r = p.getFloat("radius", 1.0);
    if (!(r > 0.0))
      p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
    const double zmin = p.getFloat("zmin", -r), zmax = p.getFloat("zmax", r),
                 phimax = p.getFloat("phimax", 360.0);
    if (zmin > -r || zmax < r || phimax < 360.0)
      mDesc.warnings.push_back(
          {d.loc,
           p.what() + ": a partial sphere (zmin, zmax, phimax) is not modelled; the whole sphere is used"});
    s.toWorld = s.toWorld * scaleMatrix(DVec3(r));
    if (!mSphere) {
      // pbrt's sphere uv: u = phi / 2 pi (as radray's), v = 1 - theta / pi (theta from +z).
      auto m = std::make_shared<TriMesh>(makeSphere());
      for (Vec2& uv : m->uvs) uv.y = 1.0f - uv.y;
      mSphere = m;
    }
    s.mesh = mSphere;
  } else if (type == "cylinder") {
    s.type = ShapeType::Mesh;
    const double r = p.getFloat("radius", 1.0), z0 = p.getFloat("zmin", -1.0), z1 = p.getFloat("zmax", 1.0);
    const double phiMax = std::clamp(p.getFloat("phimax", 360.0), 0.0, 360.0);
    if (!(r > 0.0))
      p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
    if (!(z1 > z0)) p.fail("zmax", "parameter 'zmax' of " + p.what() + " must be above 'zmin'");
    if (!(phiMax > 0.0)) p.fail("phimax", "parameter 'phimax' of " + p.what() + " must be positive");
    s.mesh = cylinderMesh(r, z0, z1, phiMax);
  } else {  // disk
    s.type = ShapeType::Disk;
    const double r = p.getFloat("radius", 1.0), h = p.getFloat("height", 0.0);
    if (!(r > 0.0))
      p.fail("radius", "parameter 'radius' of " + p.what() + " must be positive, got " + formatNumber(r));
    if (p.getFloat("innerradius", 0.0) > 0.0 || p.getFloat("phimax", 360.0) < 360.0)
      mDesc.warnings.push_back({d.loc, p.what() + ": an annulus or partial disk (innerradius, phimax) is "
                                                  "not modelled; the whole disk is used"});
    s.toWorld = s.toWorld * translateMatrix(DVec3(0.0, 0.0, h)) * scaleMatrix(DVec3(r));
    if (!mDisk) {
      // pbrt's disk uv: u = phi / 2 pi, v = 1 - r (radray's, Mitsuba's: u = r, v = phi / 2 pi).
      auto m = std::make_shared<TriMesh>(makeDisk());
      for (Vec2& uv : m->uvs) uv = Vec2(uv.y, 1.0f - uv.x);
      mDisk = m;
    }
    s.mesh = mDisk;
  }
  // pbrt: the front (the side an area light emits to) follows N where the mesh has
  // normals (meshFromParams orients each triangle by them), the winding otherwise;
  // ReverseOrientation flips it (and N).
  s.flipNormals = mState.reverse;
  if (p.has("alpha")) {
    p.find("alpha")->used = true;
    mDesc.warnings.push_back(
        {p.find("alpha")->loc, p.what() + ": 'alpha' (cut-outs) is not modelled; the shape is opaque"});
  }
  for (const char* k : {"emissionfilename", "displacement", "edgelength"}) {
    if (!p.has(k)) continue;
    p.find(k)->used = true;
    mDesc.warnings.push_back({p.find(k)->loc, p.what() + ": " + quote(k) + " is not modelled (ignored)"});
  }
  if (mState.area) {
    if (mInObject) {
      mDesc.warnings.push_back(
          {d.loc,
           "area lights inside ObjectBegin are not supported (as in pbrt-v4); the shape does not emit"});
    } else {
      const AreaLight& a = *mState.area;
      Rgb L = a.radiance;
      if (a.power > 0.0) {
        // pbrt-v4 gives each triangle the power: L = power / (sides pi area_triangle).
        // radray's emitter is the whole shape: the mean triangle's area is used.
        double total = 0.0, lo = 1e300, hi = 0.0;
        for (const UVec3& t : s.mesh->indices) {
          const double ta = triangleArea(s.toWorld, *s.mesh, t);
          total += ta, lo = std::min(lo, ta), hi = std::max(hi, ta);
        }
        const double n = static_cast<double>(s.mesh->indices.size());
        const bool analytic = s.type == ShapeType::Sphere || s.type == ShapeType::Disk;
        const double area = analytic ? total : total / n;  // pbrt's sphere and disk are one shape
        if (!analytic && hi > 1.01 * lo)
          mDesc.warnings.push_back(
              {a.loc,
               "'power' of an area light: pbrt-v4 gives each triangle the power; radray uses the mean "
               "triangle's area (triangles differ in area here)"});
        if (area > 0.0) L *= static_cast<float>(a.power / ((a.twoSided ? 2.0 : 1.0) * kPiD * area));
        if (!isFinite(L))
          throw SceneError(a.loc, "'power' of the area light gives a radiance that is not finite");
      }
      s.emission = L;
      s.emitTwoSided = a.twoSided;
    }
  }
  p.warnUnused(mDesc);
  PendingShape ps{0, mState.materialName, mState.materialDef, d.loc};
  if (mInObject) {
    ObjectDef& o = mObjects[mObjectName];
    ps.shape = o.shapes.size();
    o.shapes.push_back(std::move(s));
    o.pending.push_back(ps);
  } else {
    ps.shape = mDesc.shapes.size();
    mDesc.shapes.push_back(std::move(s));
    mPending.push_back(ps);
  }
}

std::shared_ptr<const TriMesh> Builder::cylinderMesh(double r, double z0, double z1, double phiMaxDeg) {
  auto m = std::make_shared<TriMesh>();
  const int n = std::max(3, static_cast<int>(std::ceil(64.0 * phiMaxDeg / 360.0)));
  for (int j = 0; j <= n; ++j) {
    const double t = static_cast<double>(j) / n, phi = t * phiMaxDeg * kPiD / 180.0;
    const Vec3 radial(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f);
    for (int k = 0; k < 2; ++k) {
      m->positions.push_back(Vec3(static_cast<float>(r) * radial.x, static_cast<float>(r) * radial.y,
                                  static_cast<float>(k == 0 ? z0 : z1)));
      m->normals.push_back(radial);
      m->uvs.emplace_back(static_cast<float>(t), static_cast<float>(k));
    }
  }
  for (int j = 0; j < n; ++j) {
    const auto a = static_cast<uint32_t>(2 * j), b = a + 2, c = a + 3, e = a + 1;
    m->indices.emplace_back(a, b, c);  // counter-clockwise seen from outside
    m->indices.emplace_back(a, c, e);
  }
  return m;
}

std::shared_ptr<const TriMesh> Builder::meshFromParams(const Params& p, const std::string& type) {
  auto mesh = std::make_shared<TriMesh>();
  const std::vector<double> P = p.getNumbers("P", {"point3", "point"}, 3);
  if (P.empty()) throw SceneError(p.loc(), p.what() + " needs \"point3 P\"");
  const size_t nv = P.size() / 3;
  if (nv > (size_t(1) << 31)) throw SceneError(p.loc(), p.what() + ": too many vertices");
  for (size_t i = 0; i < nv; ++i) mesh->positions.emplace_back(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
  const size_t corners = type == "bilinearmesh" ? 4 : 3;
  std::vector<double> idx = p.getNumbers("indices", {"integer"}, corners);
  if (idx.empty()) {
    if (nv != corners)
      throw SceneError(p.loc(), p.what() + " needs \"integer indices\" (it has " + std::to_string(nv) +
                                    " vertices, not " + std::to_string(corners) + ")");
    for (size_t i = 0; i < corners; ++i) idx.push_back(static_cast<double>(i));
  }
  for (double v : idx) {
    if (v < 0.0 || v >= static_cast<double>(nv) || v != std::floor(v))
      p.fail("indices", "parameter 'indices' of " + p.what() + ": index " + formatNumber(v) +
                            " is out of range (" + std::to_string(nv) + " vertices)");
  }
  const std::vector<double> N = p.getNumbers("N", {"normal", "normal3"}, 3);
  if (!N.empty()) {
    if (N.size() != P.size())
      p.fail("N", "parameter 'N' of " + p.what() + " needs one normal per vertex (" + std::to_string(nv) +
                      "), got " + std::to_string(N.size() / 3));
    for (size_t i = 0; i < nv; ++i) {
      const DVec3 n(N[3 * i], N[3 * i + 1], N[3 * i + 2]);
      const double len = glm::length(n);
      mesh->normals.push_back(len > 0.0 ? Vec3(n / len) : Vec3(0.0f, 0.0f, 1.0f));
    }
  }
  std::vector<double> uv = p.getNumbers("uv", {"point2", "float"}, 2);
  if (uv.empty()) uv = p.getNumbers("st", {"point2", "float"}, 2);
  if (!uv.empty()) {
    if (uv.size() / 2 != nv)
      p.fail("uv", "parameter 'uv' of " + p.what() + " needs one point2 per vertex (" + std::to_string(nv) +
                       "), got " + std::to_string(uv.size() / 2));
    for (size_t i = 0; i < nv; ++i) mesh->uvs.emplace_back(uv[2 * i], uv[2 * i + 1]);
  }
  if (uv.empty() && corners == 4 && idx.size() == 4 && nv == 4 &&
      std::set<double>(idx.begin(), idx.end()).size() == 4) {
    // One bilinear patch without uv: pbrt's patch parameterisation, p00 (0,0) ... p11 (1,1).
    mesh->uvs.resize(4);
    const Vec2 c[4] = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1), Vec2(1, 1)};
    for (int k = 0; k < 4; ++k) mesh->uvs[static_cast<size_t>(idx[static_cast<size_t>(k)])] = c[k];
  }
  if (p.has("S")) p.take("S", {"vector3", "vector"});
  if (p.has("faceIndices")) p.take("faceIndices", {"integer"});
  bool nonPlanar = false;
  const auto add = [&](uint32_t a, uint32_t b, uint32_t c) {
    UVec3 t(a, b, c);
    if (mesh->hasNormals()) {
      // pbrt orients the geometric normal by the shading normals (N is authoritative).
      const DVec3 ng = glm::cross(DVec3(mesh->positions[b] - mesh->positions[a]),
                                  DVec3(mesh->positions[c] - mesh->positions[a]));
      const DVec3 ns = DVec3(mesh->normals[a] + mesh->normals[b] + mesh->normals[c]);
      if (glm::dot(ng, ns) < 0.0) std::swap(t[1], t[2]);
    }
    mesh->indices.push_back(t);
  };
  if (corners == 4) {
    // pbrt's bilinear patch corners are p00, p10, p01, p11: two triangles per patch.
    for (size_t i = 0; i < idx.size(); i += 4) {
      const auto v00 = static_cast<uint32_t>(idx[i]), v10 = static_cast<uint32_t>(idx[i + 1]);
      const auto v01 = static_cast<uint32_t>(idx[i + 2]), v11 = static_cast<uint32_t>(idx[i + 3]);
      const DVec3 a(mesh->positions[v00]), b(mesh->positions[v10]), c(mesh->positions[v01]),
          e(mesh->positions[v11]);
      const DVec3 n = glm::cross(b - a, c - a);
      const double size = std::max(glm::length(b - a), glm::length(c - a));
      if (glm::length(n) > 0.0 && std::abs(glm::dot(glm::normalize(n), e - a)) > 1e-3 * size)
        nonPlanar = true;
      add(v00, v10, v11);
      add(v00, v11, v01);
    }
    if (nonPlanar)
      mDesc.warnings.push_back(
          {p.loc(), p.what() + ": non-planar bilinear patches are approximated by two triangles each"});
  } else {
    for (size_t i = 0; i < idx.size(); i += 3)
      add(static_cast<uint32_t>(idx[i]), static_cast<uint32_t>(idx[i + 1]),
          static_cast<uint32_t>(idx[i + 2]));
  }
  if (type == "loopsubdiv") {
    const int64_t levels = p.getInt("levels", 3);
    if (levels > 0)
      mDesc.warnings.push_back(
          {p.loc(), p.what() +
                        ": Loop subdivision is not applied; the control mesh is rendered as it is (levels " +
                        std::to_string(levels) + ")"});
  }
  return mesh;
}

std::shared_ptr<const TriMesh> Builder::plyMesh(const Params& p) {
  const std::string file = p.getString("filename", "");
  if (file.empty()) throw SceneError(p.loc(), p.what() + " needs \"string filename\"");
  const Param* fp = p.find("filename");
  const fs::path path = resolve(file, p.loc());
  if (path.empty()) throw SceneError(fp->valueLoc, "mesh file " + quote(file) + " not found", file);
  std::string name = path.string();
  TempFile tmp;
  const std::string lower = [&] {
    std::string s = name;
    for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  }();
  if (lower.size() > 3 && lower.compare(lower.size() - 3, 3, ".gz") == 0) {
    tmp.path = (fs::temp_directory_path() /
                ("radray-pbrt-" + std::to_string(::getpid()) + "-" + std::to_string(mTempCounter++) + ".ply"))
                   .string();
    gunzip(name, tmp.path, fp->valueLoc);
    name = tmp.path;
  }
  std::vector<ShapeDesc> parts;
  try {
    parts = loadMeshFile(name, fp->valueLoc, mDesc, false, MeshFileParts::Whole);
  } catch (const SceneError& e) {
    if (tmp.path.empty()) throw;
    std::string msg = e.message();
    const size_t at = msg.find(tmp.path);
    if (at != std::string::npos) msg.replace(at, tmp.path.size(), path.string());
    throw SceneError(e.loc(), msg, e.text());
  }
  auto mesh = std::make_shared<TriMesh>();
  bool normals = true, uvs = true;
  for (const ShapeDesc& s : parts) normals = normals && s.mesh->hasNormals(), uvs = uvs && s.mesh->hasUvs();
  for (const ShapeDesc& s : parts) {
    const auto base = static_cast<uint32_t>(mesh->positions.size());
    for (size_t i = 0; i < s.mesh->positions.size(); ++i) {
      mesh->positions.push_back(Vec3(transformPoint(s.toWorld, DVec3(s.mesh->positions[i]))));
      if (normals)
        mesh->normals.push_back(Vec3(glm::normalize(transformNormal(s.toWorld, DVec3(s.mesh->normals[i])))));
      if (uvs) mesh->uvs.push_back(s.mesh->uvs[i]);
    }
    for (const UVec3& t : s.mesh->indices) {
      UVec3 tt = t + UVec3(base);
      if (normals) {
        const DVec3 ng = glm::cross(DVec3(mesh->positions[tt[1]] - mesh->positions[tt[0]]),
                                    DVec3(mesh->positions[tt[2]] - mesh->positions[tt[0]]));
        const DVec3 ns = DVec3(mesh->normals[tt[0]] + mesh->normals[tt[1]] + mesh->normals[tt[2]]);
        if (glm::dot(ng, ns) < 0.0) std::swap(tt[1], tt[2]);
      }
      mesh->indices.push_back(tt);
    }
  }
  return mesh;
}

void Builder::gunzip(const std::string& from, const std::string& to, const SourceLoc& loc) {
  gzFile in = gzopen(from.c_str(), "rb");
  if (!in) throw SceneError(loc, "cannot open compressed mesh " + quote(from), from);
  std::ofstream out(to, std::ios::binary);
  if (!out) {
    gzclose(in);
    throw SceneError(loc, "cannot write a temporary file for " + quote(from), from);
  }
  std::vector<char> buf(1 << 16);
  for (;;) {
    const int n = gzread(in, buf.data(), static_cast<unsigned>(buf.size()));
    if (n < 0) {
      gzclose(in);
      throw SceneError(loc, "compressed mesh " + quote(from) + " is corrupt", from);
    }
    if (n == 0) break;
    out.write(buf.data(), n);
  }
  gzclose(in);
}

void Builder::instance(const Directive& d) {
  const std::string& name = d.args[0].text;
  if (mInObject) throw SceneError(d.loc, "ObjectInstance inside ObjectBegin " + quote(mObjectName));
  const auto it = mObjects.find(name);
  if (it == mObjects.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : mObjects) names.push_back(k);
    throw SceneError(d.args[0].loc,
                     "unknown object " + quote(name) + "; defined objects: " + joinSorted(names), name);
  }
  // Instances are flattened: a copy of each shape, its mesh shared, placed by
  // CTM(instance) * CTM(definition).
  const int k = mInstanceCount[name]++;
  for (size_t i = 0; i < it->second.shapes.size(); ++i) {
    ShapeDesc s = it->second.shapes[i];
    s.toWorld = mState.ctm * s.toWorld;
    s.id = name + "[" + std::to_string(k) + "]/" + s.id;
    PendingShape ps = it->second.pending[i];
    ps.shape = mDesc.shapes.size();
    mDesc.shapes.push_back(std::move(s));
    mPending.push_back(ps);
  }
}

}  // namespace radray::pbrt
