// `radray export-cycles`: the prepared scene (world-space triangles, materials, lamps,
// camera, light at infinity) as one JSON file, for bench/cycles/build_scene.py to rebuild
// in Blender's Cycles. Exported after prepareScene, so every generated shape (rectangle,
// box, sphere, height field) and every mesh file arrives as the same triangles radray
// traces, and the camera as the rays radray makes. Format: bench/cycles/README.md.
#include <cmath>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "raytrace/camera.h"
#include "raytrace/prepared_scene.h"

namespace radray::cli {

namespace {

using Json = nlohmann::ordered_json;

Json vec(const Vec3& v) { return Json::array({v.x, v.y, v.z}); }
Json vec(const DVec3& v) { return Json::array({v.x, v.y, v.z}); }

const char* shadingName(ShadingModel s) {
  switch (s) {
    case ShadingModel::Gouraud:
      return "gouraud";
    case ShadingModel::Phong:
      return "phong";
    default:
      return "flat";
  }
}

const char* specularModelName(SpecularModel m) {
  switch (m) {
    case SpecularModel::CookTorrance:
      return "cook-torrance";
    case SpecularModel::TorranceSparrow:
      return "torrance-sparrow";
    default:
      return "blinn-phong";
  }
}

const char* fresnelName(FresnelModel f) {
  switch (f) {
    case FresnelModel::Schlick:
      return "schlick";
    case FresnelModel::Conductor:
      return "conductor";
    default:
      return "none";
  }
}

Json materialJson(const Material& m) {
  Json j;
  j["kd"] = vec(m.kd);
  j["ks"] = vec(m.ks);
  j["specular_color"] = vec(m.specularColor());  // k_s blended toward k_d by metal_tint
  j["ns"] = m.ns;
  j["phong"] = m.phongNorm == PhongNorm::Energy ? "energy" : "raw";
  j["kr"] = vec(m.kr);
  j["metal_tint"] = m.metalTint;
  j["two_sided"] = m.twoSided;
  j["nd"] = m.nd;
  j["model"] = specularModelName(m.model);
  j["distribution"] = m.distribution == MicrofacetDistribution::Beckmann ? "beckmann" : "ggx";
  j["alpha"] = m.alpha;
  j["fresnel"] = fresnelName(m.fresnelModel);
  j["eta"] = vec(m.eta);
  j["k"] = vec(m.k);
  j["f0"] = vec(m.f0);
  j["glass"] = m.glass == GlassType::Dielectric ? "dielectric" : m.glass == GlassType::Thin ? "thin" : "none";
  j["ior"] = m.ior;
  j["glass_reflectance"] = vec(m.glassReflect);
  j["glass_transmittance"] = vec(m.glassTransmit);
  return j;
}

/// The camera as the rays Camera::generateRay makes: eye, unit forward (the image
/// centre), unit image-right and image-up directions, and the tangents of the half
/// field of view along them (any scale in the matrix folded in).
Json cameraJson(const PreparedScene& s) {
  const CameraDesc& d = s.cameraDesc;
  const Camera cam(d, s.film.width, s.film.height);
  const glm::dmat3 basis(d.toWorld);
  const DVec3 fwd = basis * DVec3(0, 0, 1), left = basis * DVec3(1, 0, 0), up = basis * DVec3(0, 1, 0);
  Json j;
  j["type"] = d.type == CameraType::Perspective ? "perspective" : "orthographic";
  j["eye"] = vec(DVec3(transformPoint(d.toWorld, DVec3(0.0))));
  j["forward"] = vec(glm::normalize(fwd));
  j["right"] = vec(glm::normalize(-left));  // camera +x is the image's left
  j["up"] = vec(glm::normalize(up));
  if (d.type == CameraType::Perspective) {
    j["tan_half_x"] = cam.tanHalfX() * glm::length(left) / glm::length(fwd);
    j["tan_half_y"] = cam.tanHalfY() * glm::length(up) / glm::length(fwd);
  } else {
    j["half_width"] = d.orthoHeight * 0.5 * s.film.width / s.film.height * glm::length(left);
    j["half_height"] = d.orthoHeight * 0.5 * glm::length(up);
  }
  j["near_clip"] = d.nearClip * glm::length(fwd);
  return j;
}

Json environmentJson(const SceneDesc& desc) {
  const EnvironmentDesc& e = desc.environment;
  Json j;
  j["ambient"] = vec(desc.render.ambient);
  j["type"] = e.type == EnvironmentType::Gradient ? "gradient"
              : e.type == EnvironmentType::Map    ? "map"
                                                  : "none";
  if (e.type == EnvironmentType::Gradient) {
    j["sky"] = vec(e.sky);
    j["ground"] = vec(e.ground);
    j["up"] = vec(glm::normalize(e.up));
  } else if (e.type == EnvironmentType::Map && e.image) {
    j["image"] = e.image->path;
    j["scale"] = e.scale;
    Json m = Json::array();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m.push_back(e.toWorld[c][r]);  // row-major
    j["to_world"] = m;
  }
  return j;
}

Json lightJson(const PointLight& l) {
  Json j;
  switch (l.type) {
    case LightType::Point:
      j["type"] = "point";
      j["position"] = vec(l.position);
      j["intensity"] = vec(l.intensity);  // W/sr
      break;
    case LightType::Spot:
      j["type"] = "spot";
      j["position"] = vec(l.position);
      j["direction"] = vec(l.direction);
      j["intensity"] = vec(l.intensity);  // W/sr on the axis
      j["cos_cutoff"] = l.cosCutoff;
      j["cos_falloff"] = l.cosFalloff;
      j["falloff"] = l.falloffCurve == SpotFalloff::Linear ? "linear" : "smooth";
      break;
    case LightType::Directional:
      j["type"] = "directional";
      j["direction"] = vec(l.direction);   // the way light travels
      j["irradiance"] = vec(l.intensity);  // W/m^2 on a surface facing the lamp
      break;
  }
  j["source"] = l.loc.str();
  return j;
}

Json exportScene(const SceneDesc& desc, const PreparedScene& s) {
  Json j;
  j["format"] = "radray-cycles-export";
  j["version"] = 1;
  j["scene"] = desc.path;
  j["film"] = {{"width", s.film.width},
               {"height", s.film.height},
               {"filter", s.film.filter == FilterType::Box    ? "box"
                          : s.film.filter == FilterType::Tent ? "tent"
                                                              : "gaussian"},
               {"filter_radius", s.film.filterRadius}};
  // path_depth: the path length in bounces, -1 unlimited (what Cycles' max_bounces bounds).
  j["render"] = {{"spp", s.render.spp},
                 {"max_depth", s.render.mirrorDepth},
                 {"path_depth", s.render.pathDepth.value_or(-1)},
                 {"rr_depth", s.render.rrDepth},
                 {"seed", s.render.seed}};
  j["camera"] = cameraJson(s);
  j["environment"] = environmentJson(desc);
  Json mats = Json::array();
  for (const auto& m : s.materials) mats.push_back(materialJson(m));
  j["materials"] = std::move(mats);
  Json shapes = Json::array();
  for (const auto& p : s.shapes) {
    Json sj;
    sj["id"] = p.id;
    sj["source"] = p.loc.str();
    sj["material"] = p.material;
    sj["emission"] = vec(p.emission);  // radiance W/(m^2 sr), front side
    sj["emit_two_sided"] = p.emitTwoSided;
    sj["shading"] = shadingName(p.shading);
    Json pos = Json::array(), nrm = Json::array(), idx = Json::array();
    for (const auto& v : p.positions) pos.insert(pos.end(), {v.x, v.y, v.z});
    for (const auto& n : p.normals) nrm.insert(nrm.end(), {n.x, n.y, n.z});
    for (const auto& t : p.indices) idx.insert(idx.end(), {t.x, t.y, t.z});  // CCW = front
    sj["positions"] = std::move(pos);
    sj["normals"] = std::move(nrm);
    sj["indices"] = std::move(idx);
    shapes.push_back(std::move(sj));
  }
  j["shapes"] = std::move(shapes);
  Json lights = Json::array();
  for (const auto& l : s.lights) lights.push_back(lightJson(l));
  j["lights"] = std::move(lights);
  return j;
}

}  // namespace

void addExportCyclesCommand(CLI::App& parent, std::vector<Command>& commands) {
  struct Args {
    std::string scene, output;
    int width = 0, height = 0;
    bool quiet = false;
  };
  auto args = std::make_shared<Args>();
  auto* cmd = parent.add_subcommand(
      "export-cycles",
      "Write the prepared scene (world-space triangles, materials, lamps, camera) as JSON for "
      "bench/cycles/build_scene.py (Blender Cycles peer benchmark)");
  cmd->add_option("scene", args->scene,
                  "Scene file (.json, Mitsuba 3 .xml, pbrt-v4 .pbrt or glTF 2.0 .gltf/.glb)")
      ->required();
  cmd->add_option("-o,--output", args->output, "JSON file to write")->required();
  cmd->add_option("--width", args->width, "Image width in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--height", args->height, "Image height in pixels (overrides the scene's film)")
      ->check(CLI::PositiveNumber);
  cmd->add_flag("-q,--quiet", args->quiet, "No summary");
  commands.push_back(
      {cmd, [args] {
         CliObserver observer(args->quiet);
         SceneDesc desc = loadScene(args->scene);
         for (const auto& w : desc.warnings)
           observer.diagnostic(Severity::Warning, w.loc.str() + ": warning: " + w.message);
         PrepareOptions po;
         po.width = args->width;
         po.height = args->height;
         const auto prepared = prepareScene(desc, po);
         for (const auto& w : prepared->warnings)
           observer.diagnostic(Severity::Warning,
                               (w.loc.str().empty() ? "" : w.loc.str() + ": ") + "warning: " + w.message);
         const Json j = exportScene(desc, *prepared);
         writeTextAtomically(args->output, j.dump() + "\n");
         if (!args->quiet)
           std::cout << "wrote " << args->output << " (" << prepared->shapes.size() << " shapes, "
                     << prepared->triangleCount() << " triangles, " << prepared->lights.size() << " lamps)\n";
         return 0;
       }});
}

}  // namespace radray::cli
