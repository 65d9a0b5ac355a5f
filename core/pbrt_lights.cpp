// The pbrt-v4 loader's lights: area lights, point, spot, distant, goniometric and infinite
// lights, and pbrt's environment maps turned into radray's lat-long layout (Builder members,
// core/pbrt_builder.h).
#include "core/pbrt_builder.h"

namespace radray::pbrt {

Rgb Builder::lightScale(const Params& p) {
  const Param* q_ = p.find("scale");
  if (q_ && (q_->type == "rgb" || q_->type == "color" || q_->type == "spectrum" || q_->type == "blackbody")) {
    p.take("scale", {"rgb", "color", "spectrum", "blackbody"});
    mDesc.warnings.push_back({q_->loc, "pbrt-v3's spectral 'scale' of " + p.what() +
                                           " is read as a colour (pbrt-v4 takes a float)"});
    if (q_->type == "blackbody") return pbrt::blackbodyRgb(q_->numbers.empty() ? 0.0 : q_->numbers[0]);
    return q_->type == "spectrum" ? spectrumOf(p, *q_, false) : rgbOf(p, *q_);
  }
  return Rgb(static_cast<float>(p.getFloat("scale", 1.0)));
}

void Builder::areaLight(const Directive& d0) {
  const Directive d = withAttributes(d0, "light");
  const std::string& type = d.args[0].text;
  requireName("area light", type, d.args[0].loc, {"diffuse"});
  Params p(d, "AreaLightSource " + quote(type));
  AreaLight a;
  a.loc = d.loc;
  const Rgb L = readIlluminant(p, "L", Rgb(1.0f));
  a.radiance = L * lightScale(p);
  a.twoSided = p.getBool("twosided", false);
  a.power = p.getFloat("power", -1.0);
  if (p.has("filename")) {
    p.take("filename", {"string"});
    mDesc.warnings.push_back({d.loc, p.what() + ": an image 'filename' is not modelled; L is used"});
  }
  if (!isFinite(a.radiance) || a.radiance.x < 0.0f || a.radiance.y < 0.0f || a.radiance.z < 0.0f)
    throw SceneError(d.loc, p.what() + ": the radiance must be finite and not negative");
  p.warnUnused(mDesc);
  mState.area = a;
}

void Builder::light(const Directive& d0) {
  const Directive d = withAttributes(d0, "light");
  const std::string& type = d.args[0].text;
  requireName("light", type, d.args[0].loc,
              {"distant", "goniometric", "infinite", "point", "projection", "spot"});
  Params p(d, "LightSource " + quote(type));
  if (type == "goniometric" || type == "projection") {
    mDesc.warnings.push_back(
        {d.loc, "light " + quote(type) +
                    " is not supported (ignored); supported lights: distant, infinite, point, spot"});
    return;
  }
  const Rgb scale = lightScale(p);
  const double power = p.getFloat("power", -1.0);
  const DMat4& m = mState.ctm;
  if (!allFinite(m)) throw SceneError(d.loc, p.what() + ": the current transform is not finite");
  if (type == "infinite") {
    infinite(p, d, scale);
    return;
  }
  LightDesc l;
  l.loc = d.loc;
  if (type == "point" || type == "spot") {
    const Rgb I = readIlluminant(p, "I", Rgb(1.0f)) * scale;  // W/sr
    const std::vector<double> from = p.getNumbers("from", {"point3", "point"}, 3);
    const DVec3 f = from.empty() ? DVec3(0.0) : DVec3(from[0], from[1], from[2]);
    l.position = transformPoint(m, f);
    l.intensity = I;
    if (type == "point") {
      l.type = LightType::Point;
      if (power > 0.0) l.intensity *= static_cast<float>(power / (4.0 * kPiD));  // pbrt-v4: k_e = 4 pi
    } else {
      l.type = LightType::Spot;
      const std::vector<double> to = p.getNumbers("to", {"point3", "point"}, 3);
      const DVec3 t = to.empty() ? DVec3(0.0, 0.0, 1.0) : DVec3(to[0], to[1], to[2]);
      const DVec3 dir = transformDir(m, t - f);
      if (!(glm::length(dir) > 0.0)) p.fail("to", p.what() + ": 'from' and 'to' are the same point");
      l.direction = glm::normalize(dir);
      const double cone = p.getFloat("coneangle", 30.0), delta = p.getFloat("conedelta", 5.0);
      if (!(cone > 0.0 && cone <= 180.0))
        p.fail("coneangle", "parameter 'coneangle' of " + p.what() + " must be in (0, 180] degrees, got " +
                                formatNumber(cone));
      if (!(delta >= 0.0))
        p.fail("conedelta", "parameter 'conedelta' of " + p.what() + " must not be negative");
      l.cutoffDeg = cone;
      l.falloffDeg = std::max(0.0, cone - delta);
      l.falloffCurve = SpotFalloff::Smooth;  // pbrt's smoothstep in cos(theta)
      if (power > 0.0) {
        const double cs = std::cos(l.falloffDeg * kPiD / 180.0), ce = std::cos(cone * kPiD / 180.0);
        l.intensity *=
            static_cast<float>(power / (2.0 * kPiD * ((1.0 - cs) + (cs - ce) / 2.0)));  // pbrt-v4's k_e
      }
    }
  } else {  // distant
    l.type = LightType::Directional;
    const Rgb L = readIlluminant(p, "L", Rgb(1.0f)) * scale;
    const std::vector<double> from = p.getNumbers("from", {"point3", "point"}, 3);
    const std::vector<double> to = p.getNumbers("to", {"point3", "point"}, 3);
    const DVec3 f = from.empty() ? DVec3(0.0) : DVec3(from[0], from[1], from[2]);
    const DVec3 t = to.empty() ? DVec3(0.0, 0.0, 1.0) : DVec3(to[0], to[1], to[2]);
    const DVec3 dir = transformDir(m, t - f);  // the light travels from 'from' to 'to'
    if (!(glm::length(dir) > 0.0)) p.fail("to", p.what() + ": 'from' and 'to' are the same point");
    l.direction = glm::normalize(dir);
    l.irradiance = L;  // W/m^2 on a surface facing the light
    const double e = p.getFloat("illuminance", -1.0);
    if (e > 0.0) l.irradiance *= static_cast<float>(e);
    if (power > 0.0)
      mDesc.warnings.push_back(
          {d.loc,
           p.what() + ": 'power' is not read by pbrt-v4's distant light (it takes 'illuminance'); ignored"});
  }
  if (!isFinite(l.intensity) || !isFinite(l.irradiance))
    throw SceneError(d.loc, p.what() + ": the emission must be finite");
  p.warnUnused(mDesc);
  mDesc.lights.push_back(l);
}

void Builder::infinite(const Params& p, const Directive& d, const Rgb& scale) {
  const std::string file = p.getString("filename", "");
  const bool hasL = p.has("L");
  if (!file.empty() && hasL) throw SceneError(d.loc, p.what() + ": give either 'L' or 'filename', not both");
  if (p.has("portal")) {
    p.take("portal", {"point3", "point"});
    mDesc.warnings.push_back({d.loc, p.what() + ": 'portal' (a sampling aid) is ignored"});
  }
  const double e = p.getFloat("illuminance", -1.0);
  if (file.empty()) {
    Rgb L = readIlluminant(p, "L", Rgb(1.0f)) * scale;
    if (e > 0.0) L *= static_cast<float>(e / kPiD);  // pbrt-v4: a constant sky's k_e is pi
    mDesc.render.ambient += L;                       // uniform radiance from every direction
    p.warnUnused(mDesc);
    return;
  }
  if (e > 0.0) mInfinitePower = d.loc;
  if (mDesc.environment.type != EnvironmentType::None)
    throw SceneError(d.loc, "only one image infinite light is supported (the first is at " +
                                mDesc.environment.loc.str() + ")");
  const fs::path path = resolve(file, d.loc);
  if (path.empty()) p.fail("filename", "environment image " + quote(file) + " not found");
  const auto src = loadEnvironmentImage(path.string(), p.find("filename")->valueLoc);
  EnvironmentDesc& env = mDesc.environment;
  env.loc = d.loc;
  env.type = EnvironmentType::Map;
  env.scale = (scale.x + scale.y + scale.z) / 3.0f;
  if (scale.x != scale.y || scale.y != scale.z)
    mDesc.warnings.push_back(
        {d.loc, p.what() + ": a coloured 'scale' of an image light is read as its mean"});
  env.toWorld = withUnitAxes(mState.ctm);
  env.toWorld[3] = glm::dvec4(0.0, 0.0, 0.0, 1.0);
  if (src->width == src->height) {
    env.image = equalAreaToLatLong(*src);
  } else if (src->width == 2 * src->height) {
    env.image = pbrtLatLongToRadray(*src);
    mDesc.warnings.push_back(
        {d.loc,
         p.what() +
             ": a 2:1 image is read as pbrt-v3's lat-long map (pbrt-v4 expects an equal-area square)"});
  } else {
    p.fail("filename",
           p.what() +
               ": the image must be square (pbrt-v4's equal-area octahedral map) or 2:1 (lat-long), got " +
               std::to_string(src->width) + " x " + std::to_string(src->height));
  }
  p.warnUnused(mDesc);
}

Rgb Builder::bilinear(const EnvironmentImage& img, double x, double y) {
  x = std::clamp(x, 0.0, img.width - 1.0);
  y = std::clamp(y, 0.0, img.height - 1.0);
  const int x0 = static_cast<int>(x), y0 = static_cast<int>(y);
  const int x1 = std::min(x0 + 1, img.width - 1), y1 = std::min(y0 + 1, img.height - 1);
  const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
  const auto at = [&](int i, int j) {
    const size_t k = (static_cast<size_t>(j) * img.width + i) * 3;
    return Rgb(img.rgb[k], img.rgb[k + 1], img.rgb[k + 2]);
  };
  return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) +
         fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
}

DVec3 Builder::latLongDirection(int i, int j, int w, int h) {
  const double phi = 2.0 * kPiD * (i + 0.5) / w, theta = kPiD * (j + 0.5) / h;
  return DVec3(std::sin(theta) * std::sin(phi), std::cos(theta), -std::sin(theta) * std::cos(phi));
}

template <class Lookup>
std::shared_ptr<const EnvironmentImage> Builder::resample(const EnvironmentImage& src, int w, int h,
                                                          Lookup&& lookup) {
  auto out = std::make_shared<EnvironmentImage>();
  out->path = src.path;
  out->width = w;
  out->height = h;
  out->rgb.resize(static_cast<size_t>(w) * h * 3);
  for (int j = 0; j < h; ++j) {
    for (int i = 0; i < w; ++i) {
      const Rgb c = lookup(latLongDirection(i, j, w, h));
      const size_t k = (static_cast<size_t>(j) * w + i) * 3;
      out->rgb[k] = c.x, out->rgb[k + 1] = c.y, out->rgb[k + 2] = c.z;
    }
  }
  return out;
}

std::shared_ptr<const EnvironmentImage> Builder::equalAreaToLatLong(const EnvironmentImage& src) {
  const int n = src.width;
  return resample(src, 2 * n, n, [&](const DVec3& d) {
    // The inverse of the octahedral equal-area map, per quadrant of |d|.
    const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    const double r = std::sqrt(std::max(0.0, 1.0 - az));
    const double phi = std::atan2(ay, ax) * 2.0 / kPiD;  // in [0, 1]
    double v = phi * r, u = r - v;
    if (d.z < 0.0) {
      const double uu = 1.0 - v, vv = 1.0 - u;
      u = uu, v = vv;
    }
    u = std::copysign(u, d.x);
    v = std::copysign(v, d.y);
    return bilinear(src, (u + 1.0) * 0.5 * n - 0.5, (v + 1.0) * 0.5 * n - 0.5);
  });
}

std::shared_ptr<const EnvironmentImage> Builder::pbrtLatLongToRadray(const EnvironmentImage& src) {
  return resample(src, src.width, src.height, [&](const DVec3& d) {
    double phi = std::atan2(d.y, d.x);
    if (phi < 0.0) phi += 2.0 * kPiD;
    const double theta = std::acos(std::clamp(d.z, -1.0, 1.0));
    return bilinear(src, phi / (2.0 * kPiD) * src.width - 0.5, theta / kPiD * src.height - 0.5);
  });
}

}  // namespace radray::pbrt
