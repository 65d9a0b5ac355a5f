// radray::SceneBuilder (include/radray/scene_builder.h): the public value types to the
// loaders' SceneDesc, with the loaders' checks (validateScene) and their tessellations.
#include <filesystem>
#include <set>

#include "integrate/scene_builder_impl.h"

namespace radray {

namespace {

Rgb toRgb(const Rgb3& c) { return Rgb(c[0], c[1], c[2]); }
DVec3 toDVec3(const Vec3d& v) { return DVec3(v[0], v[1], v[2]); }

SourceLoc where(const SceneBuilder::Impl& b) { return SourceLoc{b.desc.path}; }

TextureDesc toTexture(const TextureSpec& t, const SourceLoc& loc, const std::string& who,
                      const std::string& key) {
  TextureDesc d;
  if (t.path.empty()) return d;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(t.path, ec))
    throw SceneError(loc, who + ": " + key + " texture file '" + t.path + "' does not exist", t.path);
  d.path = t.path;
  d.loc = loc;
  d.scale = toRgb(t.scale);
  d.encoding = static_cast<TextureEncoding>(static_cast<int>(t.encoding));
  d.wrap = t.wrap == TextureWrapMode::Clamp ? TextureWrap::Clamp : TextureWrap::Repeat;
  d.vDown = t.vDown;
  d.uvScale = Vec2(t.uvScale[0], t.uvScale[1]);
  d.uvOffset = Vec2(t.uvOffset[0], t.uvOffset[1]);
  d.uvRotation = t.uvRotation;
  if (!(d.uvScale.x > 0.0f && d.uvScale.y > 0.0f))
    throw SceneError(loc, who + ": " + key + " texture's uv scale must be positive");
  return d;
}

}  // namespace

SceneBuilder::SceneBuilder(std::string name) : mImpl(std::make_unique<Impl>()) {
  mImpl->desc.path = name;
  const SourceLoc loc{name};
  mImpl->desc.camera.loc = mImpl->desc.film.loc = mImpl->desc.render.loc = loc;
  mImpl->desc.environment.loc = loc;
}
SceneBuilder::SceneBuilder(const SceneBuilder& o) : mImpl(std::make_unique<Impl>(*o.mImpl)) {}
SceneBuilder::SceneBuilder(SceneBuilder&&) noexcept = default;
SceneBuilder& SceneBuilder::operator=(SceneBuilder&&) noexcept = default;
SceneBuilder::~SceneBuilder() = default;

SceneBuilder& SceneBuilder::addMaterial(const MaterialSpec& s) {
  SceneDesc& desc = mImpl->desc;
  const SourceLoc loc = where(*mImpl);
  if (s.name.empty()) throw SceneError(loc, "a material name must not be empty");
  const std::string who = "material '" + s.name + "'";
  if (desc.findMaterial(s.name) >= 0) throw SceneError(loc, who + ": defined twice", s.name);
  MaterialDesc m;
  m.name = s.name;
  m.loc = loc;
  m.kd = toRgb(s.kd);
  m.nd = s.nd;
  m.ks = toRgb(s.ks);
  m.ns = s.ns;
  m.phongNorm = s.phong == PhongNormalization::Energy ? PhongNorm::Energy : PhongNorm::Raw;
  m.kr = toRgb(s.kr);
  m.metalTint = s.metalTint;
  m.twoSided = s.twoSided;
  m.model = static_cast<SpecularModel>(static_cast<int>(s.model));
  m.distribution =
      s.distribution == Microfacet::Beckmann ? MicrofacetDistribution::Beckmann : MicrofacetDistribution::GGX;
  m.roughness = s.roughness;
  m.fresnel = static_cast<FresnelModel>(static_cast<int>(s.fresnel));
  m.eta = toRgb(s.eta);
  m.k = toRgb(s.k);
  if (!s.metal.empty()) {
    const MetalIor* ior = findMetal(s.metal);
    if (ior == nullptr) {
      std::string valid;
      for (const auto& n : metalNames()) valid += (valid.empty() ? "" : ", ") + n;
      throw SceneError(loc, who + ": unknown metal '" + s.metal + "'; valid values: " + valid, s.metal);
    }
    if (s.fresnel != Fresnel::Conductor)
      throw SceneError(loc, who + ": 'metal' needs fresnel Conductor", s.metal);
    m.eta = ior->eta;
    m.k = ior->k;
  }
  m.f0 = toRgb(s.f0);
  m.kdMap = toTexture(s.kdMap, loc, who, "kd");
  if (m.kdMap.present())
    m.kd = m.kdMap.scale;  // stands for the map until prepareScene reads it (as the loaders)
  m.ksMap = toTexture(s.ksMap, loc, who, "ks");
  if (m.ksMap.present()) m.ks = m.ksMap.scale;
  m.nsMap = toTexture(s.nsMap, loc, who, "ns");
  m.roughnessMap = toTexture(s.roughnessMap, loc, who, "roughness");
  m.bumpMap = toTexture(s.bumpMap, loc, who, "bump");
  m.bumpScale = s.bumpScale;
  m.glass = static_cast<GlassType>(static_cast<int>(s.glass));
  m.ior = s.ior;
  m.glassReflect = toRgb(s.glassReflect);
  m.glassTransmit = toRgb(s.glassTransmit);
  if (!s.reflectionMap.empty()) {
    m.reflectionMap.type = EnvironmentType::Map;
    m.reflectionMap.loc = loc;
    m.reflectionMap.image = loadEnvironmentImage(s.reflectionMap, loc);
  }
  desc.materials.push_back(std::move(m));
  return *this;
}

namespace {

ShapeDesc makeShape(SceneBuilder::Impl& b, const std::string& id, const ShapeSpec& s, ShapeType type) {
  SceneDesc& desc = b.desc;
  const SourceLoc loc = where(b);
  const std::string who = id.empty() ? "shape " + std::to_string(desc.shapes.size()) : "shape '" + id + "'";
  for (const ShapeDesc& o : desc.shapes)
    if (!id.empty() && o.id == id) throw SceneError(loc, who + ": id used twice", id);
  ShapeDesc d;
  d.id = id;
  d.loc = loc;
  d.type = type;
  d.toWorld = toDMat4(s.toWorld);
  const DMat4& m = d.toWorld;
  if (m[0][3] != 0.0 || m[1][3] != 0.0 || m[2][3] != 0.0 || m[3][3] != 1.0)
    throw SceneError(loc, who + ": toWorld must be affine (last row 0 0 0 1)");
  if (!s.material.empty()) {
    d.material = desc.findMaterial(s.material);
    if (d.material < 0) {
      std::string valid;
      for (const auto& mat : desc.materials) valid += (valid.empty() ? "" : ", ") + mat.name;
      throw SceneError(loc,
                       who + ": unknown material '" + s.material +
                           "'; defined: " + (valid.empty() ? std::string("none") : valid),
                       s.material);
    }
  }
  if (s.emission) d.emission = toRgb(*s.emission);
  d.emitTwoSided = s.emitTwoSided;
  d.flipNormals = s.flipNormals;
  if (s.shading) d.shading = static_cast<ShadingModel>(1 + static_cast<int>(*s.shading));
  return d;
}

}  // namespace

SceneBuilder& SceneBuilder::addMesh(const std::string& id, const float* positions, size_t vertexCount,
                                    const uint32_t* indices, size_t triangleCount, const ShapeSpec& shape,
                                    const float* normals, const float* uvs) {
  ShapeDesc d = makeShape(*mImpl, id, shape, ShapeType::Mesh);
  const std::string who =
      id.empty() ? "shape " + std::to_string(mImpl->desc.shapes.size()) : "shape '" + id + "'";
  if (vertexCount == 0 || positions == nullptr) throw SceneError(d.loc, who + ": mesh has no vertices");
  if (triangleCount == 0 || indices == nullptr) throw SceneError(d.loc, who + ": mesh has no triangles");
  auto mesh = std::make_shared<TriMesh>();
  mesh->positions.resize(vertexCount);
  for (size_t v = 0; v < vertexCount; ++v)
    mesh->positions[v] = Vec3(positions[3 * v], positions[3 * v + 1], positions[3 * v + 2]);
  if (normals) {
    mesh->normals.resize(vertexCount);
    for (size_t v = 0; v < vertexCount; ++v)
      mesh->normals[v] = Vec3(normals[3 * v], normals[3 * v + 1], normals[3 * v + 2]);
  }
  if (uvs) {
    mesh->uvs.resize(vertexCount);
    for (size_t v = 0; v < vertexCount; ++v) mesh->uvs[v] = Vec2(uvs[2 * v], uvs[2 * v + 1]);
  }
  mesh->indices.resize(triangleCount);
  for (size_t t = 0; t < triangleCount; ++t)
    mesh->indices[t] = UVec3(indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]);
  d.mesh = std::move(mesh);
  mImpl->desc.shapes.push_back(std::move(d));
  return *this;
}

SceneBuilder& SceneBuilder::addMesh(const std::string& id, const std::vector<float>& positions,
                                    const std::vector<uint32_t>& indices, const ShapeSpec& shape,
                                    const std::vector<float>& normals, const std::vector<float>& uvs) {
  const std::string who =
      id.empty() ? "shape " + std::to_string(mImpl->desc.shapes.size()) : "shape '" + id + "'";
  const SourceLoc loc = where(*mImpl);
  if (positions.size() % 3 != 0)
    throw SceneError(loc,
                     who + ": " + std::to_string(positions.size()) + " position values, not a multiple of 3");
  if (indices.size() % 3 != 0)
    throw SceneError(loc, who + ": " + std::to_string(indices.size()) + " indices, not a multiple of 3");
  const size_t n = positions.size() / 3;
  if (!normals.empty() && normals.size() != 3 * n)
    throw SceneError(loc, who + ": " + std::to_string(normals.size() / 3) + " normals for " +
                              std::to_string(n) + " vertices");
  if (!uvs.empty() && uvs.size() != 2 * n)
    throw SceneError(
        loc, who + ": " + std::to_string(uvs.size() / 2) + " uvs for " + std::to_string(n) + " vertices");
  return addMesh(id, positions.data(), n, indices.data(), indices.size() / 3, shape,
                 normals.empty() ? nullptr : normals.data(), uvs.empty() ? nullptr : uvs.data());
}

namespace {

SceneBuilder& addAnalytic(SceneBuilder& self, SceneBuilder::Impl& b, const std::string& id,
                          const ShapeSpec& s, ShapeType type) {
  ShapeDesc d = makeShape(b, id, s, type);
  // One tessellation per kind, shared as the loaders share theirs.
  static const auto rectangle = std::make_shared<const TriMesh>(makeRectangle());
  static const auto box = std::make_shared<const TriMesh>(makeBox());
  static const auto disk = std::make_shared<const TriMesh>(makeDisk());
  static const auto sphere = std::make_shared<const TriMesh>(makeSphere());
  d.mesh = type == ShapeType::Rectangle ? rectangle
           : type == ShapeType::Box     ? box
           : type == ShapeType::Disk    ? disk
                                        : sphere;
  b.desc.shapes.push_back(std::move(d));
  return self;
}

}  // namespace

SceneBuilder& SceneBuilder::addRectangle(const std::string& id, const ShapeSpec& s) {
  return addAnalytic(*this, *mImpl, id, s, ShapeType::Rectangle);
}
SceneBuilder& SceneBuilder::addBox(const std::string& id, const ShapeSpec& s) {
  return addAnalytic(*this, *mImpl, id, s, ShapeType::Box);
}
SceneBuilder& SceneBuilder::addDisk(const std::string& id, const ShapeSpec& s) {
  return addAnalytic(*this, *mImpl, id, s, ShapeType::Disk);
}
SceneBuilder& SceneBuilder::addSphere(const std::string& id, const ShapeSpec& s) {
  return addAnalytic(*this, *mImpl, id, s, ShapeType::Sphere);
}

SceneBuilder& SceneBuilder::addLamp(const LampSpec& s) {
  const SourceLoc loc = where(*mImpl);
  const std::string who = "light " + std::to_string(mImpl->desc.lights.size());
  LightDesc l;
  l.loc = loc;
  l.type = static_cast<LightType>(static_cast<int>(s.kind));
  l.position = toDVec3(s.position);
  if (s.kind != LampKind::Point) {
    const DVec3 d = toDVec3(s.direction);
    if (!(glm::length(d) > 0.0)) throw SceneError(loc, who + ": direction must not be zero");
    l.direction = glm::normalize(d);
  }
  l.intensity = toRgb(s.intensity);
  l.irradiance = toRgb(s.irradiance);
  l.cutoffDeg = s.cutoffDeg;
  l.falloffDeg = s.falloffDeg.value_or(0.75 * s.cutoffDeg);  // Mitsuba's beam_width default, as the loaders
  l.falloffCurve = s.profile == SpotProfile::Linear ? SpotFalloff::Linear : SpotFalloff::Smooth;
  mImpl->desc.lights.push_back(l);
  return *this;
}

SceneBuilder& SceneBuilder::setCamera(const CameraSpec& camera) {
  mImpl->desc.camera = toCameraDesc(camera, where(*mImpl));
  return *this;
}

SceneBuilder& SceneBuilder::setFilm(int width, int height, PixelFilter filter, std::optional<double> radius) {
  FilmDesc& f = mImpl->desc.film;
  f.width = width;
  f.height = height;
  f.filter = static_cast<FilterType>(static_cast<int>(filter));
  // The loaders' default radii: box 0.5, tent 1, gaussian 2 (4 sigma, sigma 0.5).
  f.filterRadius = radius.value_or(filter == PixelFilter::Box    ? 0.5
                                   : filter == PixelFilter::Tent ? 1.0
                                                                 : 2.0);
  return *this;
}

SceneBuilder& SceneBuilder::setSpp(int spp) {
  mImpl->desc.render.spp = spp;
  return *this;
}
SceneBuilder& SceneBuilder::setSeed(uint64_t seed) {
  mImpl->desc.render.seed = seed;
  return *this;
}
SceneBuilder& SceneBuilder::setMirrorDepth(int depth) {
  mImpl->desc.render.mirrorDepth = depth;
  return *this;
}
SceneBuilder& SceneBuilder::setPathDepth(std::optional<int> bounces) {
  mImpl->desc.render.pathDepth = bounces;
  return *this;
}
SceneBuilder& SceneBuilder::setRouletteDepth(int bounces) {
  mImpl->desc.render.rrDepth = bounces;
  return *this;
}
SceneBuilder& SceneBuilder::setAmbient(const Rgb3& radiance) {
  mImpl->desc.render.ambient = toRgb(radiance);
  return *this;
}
SceneBuilder& SceneBuilder::setMethod(RenderMethod method) {
  mImpl->desc.render.method = nameOf(method);
  return *this;
}

SceneBuilder& SceneBuilder::setEnvironment(const EnvironmentSpec& s) {
  EnvironmentDesc& e = mImpl->desc.environment;
  e = EnvironmentDesc{};
  e.loc = where(*mImpl);
  e.type = static_cast<EnvironmentType>(static_cast<int>(s.kind));
  e.sky = toRgb(s.sky);
  e.ground = toRgb(s.ground);
  const DVec3 up = toDVec3(s.up);
  if (!(glm::length(up) > 0.0)) throw SceneError(e.loc, "environment: up must not be zero");
  e.up = glm::normalize(up);
  if (s.kind == EnvironmentKind::Map) {
    if (s.path.empty()) throw SceneError(e.loc, "environment: a map needs an image path");
    e.image = loadEnvironmentImage(s.path, e.loc);
    e.scale = s.scale;
    e.toWorld = toDMat4(s.toWorld);
  }
  return *this;
}

void SceneBuilder::validate() const { validateScene(mImpl->desc); }
size_t SceneBuilder::shapeCount() const { return mImpl->desc.shapes.size(); }

}  // namespace radray
