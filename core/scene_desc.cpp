// The format-neutral scene description's own code (core/scene_desc.h): findMaterial and
// validateScene, the invariants every loader guarantees, checked entity by entity.
#include "core/scene_desc.h"

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

namespace radray {

namespace {

std::string fmtRgb(const Rgb& c) { return fmt::format("({}, {}, {})", c.x, c.y, c.z); }

bool finiteMatrix(const DMat4& m) {
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) {
      if (!std::isfinite(m[c][r])) return false;
    }
  }
  return true;
}

void checkTransform(const DMat4& m, const SourceLoc& loc, const std::string& who) {
  if (!finiteMatrix(m)) throw SceneError(loc, who + ": transform is not finite");
  const double det = glm::determinant(glm::dmat3(m));
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) throw SceneError(loc, who + ": transform is singular");
}

void checkColor(const Rgb& c, bool albedo, const SourceLoc& loc, const std::string& who, const char* what) {
  for (int i = 0; i < 3; ++i) {
    if (!std::isfinite(c[i]) || c[i] < 0.0f || (albedo && c[i] > 1.0f)) {
      throw SceneError(loc, who + ": " + what +
                                (albedo ? " must be in [0, 1], got " : " must be finite and >= 0, got ") +
                                fmtRgb(c));
    }
  }
}

void validateCamera(const CameraDesc& cam) {
  checkTransform(cam.toWorld, cam.loc, "camera");
  if (cam.type == CameraType::Perspective && !(cam.fovDeg > 0.0 && cam.fovDeg < 180.0)) {
    throw SceneError(cam.loc,
                     fmt::format("camera: field of view must be in (0, 180) degrees, got {}", cam.fovDeg));
  }
  if (cam.type == CameraType::Orthographic && !(cam.orthoHeight > 0.0 && std::isfinite(cam.orthoHeight))) {
    throw SceneError(cam.loc,
                     fmt::format("camera: orthographic height must be positive, got {}", cam.orthoHeight));
  }
  if (!(cam.nearClip >= 0.0 && std::isfinite(cam.nearClip))) {
    throw SceneError(cam.loc, fmt::format("camera: near clip must be finite and >= 0, got {}", cam.nearClip));
  }
}

void validateFilm(const FilmDesc& film) {
  if (film.width < 1 || film.height < 1) {
    throw SceneError(film.loc,
                     fmt::format("film: size must be at least 1 x 1, got {} x {}", film.width, film.height));
  }
  if (!(film.filterRadius > 0.0 && std::isfinite(film.filterRadius))) {
    throw SceneError(film.loc,
                     fmt::format("film: filter radius must be positive, got {}", film.filterRadius));
  }
}

void validateRender(const RenderSettings& render) {
  if (render.spp < 1)
    throw SceneError(render.loc, fmt::format("render: spp must be at least 1, got {}", render.spp));
  if (render.mirrorDepth < 0) {
    throw SceneError(render.loc, fmt::format("render: max depth must be >= 0, got {}", render.mirrorDepth));
  }
  if (render.pathDepth && *render.pathDepth < 0) {
    throw SceneError(render.loc,
                     fmt::format("render: path depth must be >= 0 or unlimited, got {}", *render.pathDepth));
  }
  if (render.rrDepth < 1) {
    throw SceneError(render.loc, fmt::format("render: rr depth must be >= 1, got {}", render.rrDepth));
  }
  checkColor(render.ambient, false, render.loc, "render", "ambient");
}

void validateMaterial(const MaterialDesc& m, std::vector<Diagnostic>& warnings) {
  static const char* const kChannel[3] = {"red", "green", "blue"};
  const std::string who = "material '" + m.name + "'";
  checkColor(m.kd, true, m.loc, who, "kd");
  checkColor(m.ks, true, m.loc, who, "ks");
  checkColor(m.kr, true, m.loc, who, "kr");
  if (!(m.ns >= 0.0f && std::isfinite(m.ns))) {
    throw SceneError(m.loc, fmt::format("{}: ns must be finite and >= 0, got {}", who, m.ns));
  }
  if (!(m.metalTint >= 0.0f && m.metalTint <= 1.0f)) {
    throw SceneError(m.loc, fmt::format("{}: metal tint must be in [0, 1], got {}", who, m.metalTint));
  }
  if (!(m.nd > 0.0f && std::isfinite(m.nd))) {
    throw SceneError(m.loc, fmt::format("{}: nd must be finite and > 0, got {}", who, m.nd));
  }
  if (m.nd != 1.0f && maxComponent(m.kd) > 0.0f) {
    warnings.push_back({m.loc, fmt::format("{}: nd = {} is the text's non-physical Lambert exponent; it "
                                           "applies to lamps' direct light only (not to indirect light, "
                                           "the radiosity solve or the path tracer)",
                                           who, m.nd)});
  }
  if (m.model != SpecularModel::BlinnPhong && !(m.roughness > 0.0f && m.roughness <= 1.0f)) {
    throw SceneError(m.loc, fmt::format("{}: roughness must be in (0, 1], got {}", who, m.roughness));
  }
  if (m.fresnel == FresnelModel::Conductor) {
    for (int i = 0; i < 3; ++i) {
      if (!(m.eta[i] > 0.0f && std::isfinite(m.eta[i])) || !(m.k[i] >= 0.0f && std::isfinite(m.k[i]))) {
        throw SceneError(m.loc, fmt::format("{}: conductor needs eta > 0 and k >= 0, got eta {} and k {}",
                                            who, fmtRgb(m.eta), fmtRgb(m.k)));
      }
    }
  }
  if (m.glass != GlassType::None) {
    if (!(m.ior > 0.0f && std::isfinite(m.ior)))
      throw SceneError(m.loc, fmt::format("{}: glass needs a finite ior > 0, got {}", who, m.ior));
    checkColor(m.glassReflect, true, m.loc, who, "glass reflectance");
    checkColor(m.glassTransmit, true, m.loc, who, "glass transmittance");
    // Glass is two delta lobes that share the light by Fresnel; another lobe on top
    // would need a layering model radray does not have.
    if (maxComponent(m.kd) > 0.0f || maxComponent(m.ks) > 0.0f || maxComponent(m.kr) > 0.0f)
      throw SceneError(m.loc, who +
                                  ": glass cannot have kd, ks or kr (its lobes are Fresnel reflection and "
                                  "transmission)");
  }
  if (m.fresnel == FresnelModel::Schlick) checkColor(m.f0, true, m.loc, who, "f0");
  if (m.fresnel != FresnelModel::None && m.model == SpecularModel::BlinnPhong &&
      !(maxComponent(m.kr) > 0.0f)) {
    warnings.push_back({m.loc, who + ": its Fresnel term has no effect (it weights microfacet lobes and the "
                                     "mirror kr only; this material has neither)"});
  }
  // Schlick-weighted lobes reflect about f0 of k_s and k_r away from grazing angles.
  const Rgb fresnelScale = m.fresnel == FresnelModel::Schlick ? m.f0 : Rgb(1.0f);
  const Rgb sum = m.kd + (m.ks + m.kr) * fresnelScale;
  for (int i = 0; i < 3; ++i) {
    if (sum[i] > 1.0f + 1e-6f) {
      warnings.push_back(
          {m.loc, fmt::format("{}: kd + ks + kr = {} in the {} channel exceeds 1 (reflects more light "
                              "than it receives)",
                              who, sum[i], kChannel[i])});
      break;
    }
  }
}

void validateShape(const ShapeDesc& s, size_t si, size_t materialCount) {
  const std::string who = s.id.empty() ? "shape " + std::to_string(si) : "shape '" + s.id + "'";
  if (s.material < -1 || s.material >= static_cast<int>(materialCount)) {
    throw SceneError(s.loc, fmt::format("{}: material index {} out of range ({} materials)", who, s.material,
                                        materialCount));
  }
  checkTransform(s.toWorld, s.loc, who);
  if (s.emission) checkColor(*s.emission, false, s.loc, who, "emission");
  if (!s.mesh) throw SceneError(s.loc, who + ": has no mesh");
  const TriMesh& mesh = *s.mesh;
  if (mesh.indices.empty()) throw SceneError(s.loc, who + ": mesh has no triangles");
  for (size_t v = 0; v < mesh.positions.size(); ++v) {
    if (!isFinite(mesh.positions[v]))
      throw SceneError(s.loc, fmt::format("{}: vertex {} is not finite", who, v));
  }
  if (mesh.hasNormals()) {
    if (mesh.normals.size() != mesh.positions.size()) {
      throw SceneError(s.loc, fmt::format("{}: {} normals for {} vertices", who, mesh.normals.size(),
                                          mesh.positions.size()));
    }
    for (size_t v = 0; v < mesh.normals.size(); ++v) {
      const float len = glm::length(mesh.normals[v]);
      if (!(std::abs(len - 1.0f) < 1e-3f))
        throw SceneError(s.loc, fmt::format("{}: normal {} is not unit length", who, v));
    }
  }
  if (mesh.hasUvs()) {
    if (mesh.uvs.size() != mesh.positions.size()) {
      throw SceneError(
          s.loc, fmt::format("{}: {} uvs for {} vertices", who, mesh.uvs.size(), mesh.positions.size()));
    }
    for (size_t v = 0; v < mesh.uvs.size(); ++v) {
      if (!std::isfinite(mesh.uvs[v].x) || !std::isfinite(mesh.uvs[v].y)) {
        throw SceneError(s.loc, fmt::format("{}: uv {} is not finite", who, v));
      }
    }
  }
  for (size_t t = 0; t < mesh.indices.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.indices[t][k] >= mesh.positions.size()) {
        throw SceneError(s.loc, fmt::format("{}: triangle {} uses vertex {} of {}", who, t,
                                            mesh.indices[t][k], mesh.positions.size()));
      }
    }
  }
}

void validateEnvironment(const EnvironmentDesc& env) {
  if (env.type == EnvironmentType::Gradient) {
    checkColor(env.sky, false, env.loc, "environment", "sky");
    checkColor(env.ground, false, env.loc, "environment", "ground");
    if (!(std::abs(glm::length(env.up) - 1.0) < 1e-6))
      throw SceneError(env.loc, "environment: up must be a unit vector");
  } else if (env.type == EnvironmentType::Map) {
    if (!env.image) throw SceneError(env.loc, "environment: map has no image");
    if (!(env.scale >= 0.0f && std::isfinite(env.scale)))
      throw SceneError(env.loc, fmt::format("environment: scale must be finite and >= 0, got {}", env.scale));
    if (!finiteMatrix(env.toWorld)) throw SceneError(env.loc, "environment: transform is not finite");
  }
}

void validateLight(const LightDesc& l, size_t li) {
  const std::string who = "light " + std::to_string(li);
  if (l.type == LightType::Directional) {
    checkColor(l.irradiance, false, l.loc, who, "irradiance");
  } else {
    if (!std::isfinite(l.position.x) || !std::isfinite(l.position.y) || !std::isfinite(l.position.z)) {
      throw SceneError(l.loc, who + ": position is not finite");
    }
    checkColor(l.intensity, false, l.loc, who, "intensity");
  }
  if (l.type != LightType::Point) {
    const double len = glm::length(l.direction);
    if (!(std::abs(len - 1.0) < 1e-6)) throw SceneError(l.loc, who + ": direction must be a unit vector");
  }
  if (l.type == LightType::Spot &&
      !(l.cutoffDeg > 0.0 && l.cutoffDeg <= 180.0 && l.falloffDeg >= 0.0 && l.falloffDeg <= l.cutoffDeg)) {
    throw SceneError(l.loc,
                     fmt::format("{}: spot angles need 0 <= falloff <= cutoff <= 180 and cutoff > 0, got "
                                 "falloff {} and cutoff {}",
                                 who, l.falloffDeg, l.cutoffDeg));
  }
}

}  // namespace

int SceneDesc::findMaterial(const std::string& name) const {
  for (size_t i = 0; i < materials.size(); ++i) {
    if (materials[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

void validateScene(const SceneDesc& desc) {
  std::vector<Diagnostic> ignored;
  validateScene(desc, ignored);
}

void validateScene(const SceneDesc& desc, std::vector<Diagnostic>& warnings) {
  validateCamera(desc.camera);
  validateFilm(desc.film);
  validateRender(desc.render);
  for (const MaterialDesc& m : desc.materials) validateMaterial(m, warnings);
  for (size_t si = 0; si < desc.shapes.size(); ++si)
    validateShape(desc.shapes[si], si, desc.materials.size());
  validateEnvironment(desc.environment);
  for (size_t li = 0; li < desc.lights.size(); ++li) validateLight(desc.lights[li], li);
}

}  // namespace radray
