// loadPbrtScene: a pbrt-v4 scene (docs/pbrt.md) mapped onto SceneDesc with pbrt's
// semantics. core/pbrt_parser.cpp reads the directives (Include / Import expanded);
// this file runs them over pbrt's graphics state (transform, material, area light,
// reverse orientation, saved by AttributeBegin / AttributeEnd) and builds the scene.
//
// Camera space: pbrt's is left-handed (+x to the image's right, +y up, +z forward) and
// the transform before Camera maps world to camera; radray's (Mitsuba's) has +x to the
// image's left, so camera.toWorld = inverse(CTM at Camera) * diag(-1, 1, 1). A scene
// exported for both renderers therefore gives the same image from both files.
//
// Materials and named textures are resolved when the file has been read (pbrt-v4 lets
// NamedMaterial come before MakeNamedMaterial); every material of the file becomes a
// MaterialDesc in the order it was defined. What radray approximates is a warning that
// says how; what it cannot read at all is a SceneError listing what it can.
//
// The Builder's members are split by job: see core/pbrt_builder.h.
#include "core/pbrt_builder.h"

namespace radray {

namespace pbrt {

/// "unknown shape 'x'; valid shapes: ..." when `name` is not one of `valid`.
void requireName(const std::string& kind, const std::string& name, const SourceLoc& loc,
                 std::vector<std::string> valid) {
  if (std::find(valid.begin(), valid.end(), name) != valid.end()) return;
  throw SceneError(loc, unknownName(kind, name, kind + "s", std::move(valid)), name);
}

bool allFinite(const DMat4& m) {
  for (int c = 0; c < 4; ++c)
    for (int r = 0; r < 4; ++r)
      if (!std::isfinite(m[c][r])) return false;
  return true;
}

/// The rotation (or reflection) part of `m` with unit columns, its translation kept.
DMat4 withUnitAxes(const DMat4& m) {
  DMat4 out = m;
  for (int c = 0; c < 3; ++c) {
    const double len = glm::length(DVec3(m[c]));
    if (len > 0.0) out[c] = m[c] / len;
  }
  return out;
}

double triangleArea(const DMat4& m, const TriMesh& mesh, const UVec3& t) {
  const DVec3 a = transformPoint(m, DVec3(mesh.positions[t[0]]));
  const DVec3 b = transformPoint(m, DVec3(mesh.positions[t[1]]));
  const DVec3 c = transformPoint(m, DVec3(mesh.positions[t[2]]));
  return 0.5 * glm::length(glm::cross(b - a, c - a));
}

void Builder::run(const std::vector<Directive>& ds) {
  // pbrt-v4's defaults where they differ from radray's.
  mDesc.film.width = 1280;
  mDesc.film.height = 720;
  mDesc.film.filter = FilterType::Gaussian;
  mDesc.film.filterRadius = 4.0 * 0.5;  // sigma 0.5 (radray's gaussian: sigma = radius / 4)
  mDesc.render.spp = 16;
  mDesc.render.pathDepth = 5;
  mDesc.render.mirrorDepth = 5;
  // pbrt-v4's path integrators start Russian roulette once two bounces are sampled.
  mDesc.render.rrDepth = 2;
  mDesc.camera.fovDeg = 90.0;
  mDesc.camera.fovAxis = FovAxis::Smaller;
  mDesc.camera.nearClip = 0.0;
  mDesc.camera.toWorld = scaleMatrix(DVec3(-1.0, 1.0, 1.0));  // pbrt's camera at the origin
  for (const Directive& d : ds) directive(d);
  if (!mStack.empty())
    mDesc.warnings.push_back(
        {mStack.back().second, "AttributeBegin without AttributeEnd at the end of the file"});
  if (mInObject) throw SceneError(mObjectLoc, "ObjectBegin " + quote(mObjectName) + " has no ObjectEnd");
  if (!mSawCamera)
    mDesc.warnings.push_back(
        {SourceLoc{mDesc.path, 0, 0},
         "scene has no Camera; pbrt's default camera (at the origin, looking along +z, fov 90) is used"});
  if (mOrthographic) {
    // pbrt's screen window spans [-1, 1] on the shorter image axis.
    const double w = mDesc.film.width, h = mDesc.film.height;
    mDesc.camera.orthoHeight = w >= h ? 2.0 : 2.0 * h / w;
  }
  finishMaterials();
  if (mInfinitePower) {
    mDesc.warnings.push_back(
        {*mInfinitePower, "'illuminance' of an image infinite light is not modelled (ignored)"});
  }
}

void Builder::directive(const Directive& d) {
  const std::string& n = d.name;
  if (n == "Translate") {
    applyTransform(d, translateMatrix(DVec3(d.args[0].number, d.args[1].number, d.args[2].number)));
  } else if (n == "Scale") {
    applyTransform(d, scaleMatrix(DVec3(d.args[0].number, d.args[1].number, d.args[2].number)));
  } else if (n == "Rotate") {
    const DVec3 axis(d.args[1].number, d.args[2].number, d.args[3].number);
    if (!(glm::length(axis) > 0.0)) throw SceneError(d.args[1].loc, "Rotate: the axis is zero");
    applyTransform(d, rotateMatrix(axis, d.args[0].number));
  } else if (n == "LookAt") {
    const DVec3 eye(d.args[0].number, d.args[1].number, d.args[2].number);
    const DVec3 look(d.args[3].number, d.args[4].number, d.args[5].number);
    const DVec3 up(d.args[6].number, d.args[7].number, d.args[8].number);
    // pbrt's LookAt: CTM = CTM * cameraFromWorld, the camera frame's columns being
    // (normalize(cross(up, dir)), up', dir, eye) -- radray's lookAtMatrix exactly.
    const DMat4 worldFromCamera = lookAtMatrix(eye, look, up);
    if (!allFinite(worldFromCamera) || glm::length(look - eye) == 0.0)
      throw SceneError(
          d.loc, "LookAt is degenerate: the eye equals the point looked at, or up is parallel to the view");
    applyTransform(d, glm::inverse(worldFromCamera));
  } else if (n == "Transform" || n == "ConcatTransform") {
    // pbrt lists the matrix column by column (its Transform takes the transpose of
    // the numbers read row by row): glm's column-major order, as written.
    DMat4 m(1.0);
    for (int i = 0; i < 16; ++i) m[i / 4][i % 4] = d.args[static_cast<size_t>(i)].number;
    if (std::abs(glm::determinant(m)) < 1e-300) throw SceneError(d.loc, n + ": the matrix is singular");
    if (n == "Transform") {
      if (mActiveStart) mState.ctm = m;
      if (!mActiveStart) motionWarning(d);
    } else {
      applyTransform(d, m);
    }
  } else if (n == "Identity") {
    if (mActiveStart) mState.ctm = DMat4(1.0);
  } else if (n == "CoordinateSystem") {
    mNamedFrames[d.args[0].text] = mState.ctm;
  } else if (n == "CoordSysTransform") {
    const auto it = mNamedFrames.find(d.args[0].text);
    if (it == mNamedFrames.end()) {
      std::vector<std::string> names;
      for (const auto& [k, v] : mNamedFrames) names.push_back(k);
      throw SceneError(
          d.args[0].loc,
          "unknown coordinate system " + quote(d.args[0].text) + "; defined: " + joinSorted(names),
          d.args[0].text);
    }
    mState.ctm = it->second;
  } else if (n == "ActiveTransform") {
    const std::string& w = d.args[0].text;
    if (w == "StartTime") {
      mActiveStart = true;
    } else if (w == "EndTime") {
      mActiveStart = false;
    } else if (w == "All") {
      mActiveStart = true;
    } else {
      throw SceneError(d.args[0].loc,
                       "ActiveTransform: unknown " + quote(w) + "; valid values: All, EndTime, StartTime", w);
    }
  } else if (n == "TransformTimes") {
    // Motion blur is not modelled: only the start transforms are used (see ActiveTransform).
  } else if (n == "ReverseOrientation") {
    mState.reverse = !mState.reverse;
  } else if (n == "AttributeBegin" || n == "TransformBegin") {
    mStack.emplace_back(mState, d.loc);
    mStackKind.push_back(n == "AttributeBegin");
  } else if (n == "AttributeEnd" || n == "TransformEnd") {
    const bool attr = n == "AttributeEnd";
    if (mStack.empty())
      throw SceneError(d.loc, n + " without a matching " + (attr ? "AttributeBegin" : "TransformBegin"));
    if (mStackKind.back() != attr) {
      throw SceneError(d.loc, n + " closes the " + (mStackKind.back() ? "AttributeBegin" : "TransformBegin") +
                                  " at " + mStack.back().second.str());
    }
    if (attr) {
      mState = mStack.back().first;
    } else {
      mState.ctm = mStack.back().first.ctm;
    }
    mStack.pop_back();
    mStackKind.pop_back();
  } else if (n == "WorldBegin") {
    if (mInWorld) throw SceneError(d.loc, "WorldBegin given twice");
    mInWorld = true;
    mNamedFrames["world"] = DMat4(1.0);
    mState.ctm = DMat4(1.0);
  } else if (n == "WorldEnd") {
    // pbrt-v3's end of the scene: nothing to do.
  } else if (n == "Camera") {
    beforeWorld(d);
    camera(d);
  } else if (n == "Film") {
    beforeWorld(d);
    film(d);
  } else if (n == "Sampler") {
    beforeWorld(d);
    sampler(d);
  } else if (n == "PixelFilter") {
    beforeWorld(d);
    filter(d);
  } else if (n == "Integrator") {
    beforeWorld(d);
    integrator(d);
  } else if (n == "Accelerator") {
    beforeWorld(d);  // radray builds its own BVH (Embree): nothing to read
  } else if (n == "ColorSpace") {
    if (d.args[0].text != "srgb")
      mDesc.warnings.push_back({d.loc, "ColorSpace " + quote(d.args[0].text) +
                                           " is not modelled; colours are read as linear sRGB"});
  } else if (n == "Option") {
    for (const Param& p : d.params)
      mDesc.warnings.push_back({p.loc, "Option " + quote(p.name) + " is not modelled (ignored)"});
  } else if (n == "Attribute") {
    attribute(d);
  } else if (n == "MakeNamedMedium" || n == "MediumInterface") {
    if (!mWarnedMedia)
      mDesc.warnings.push_back(
          {d.loc, "participating media are not modelled; " + n + " and the media it names are ignored"});
    mWarnedMedia = true;
  } else if (n == "Material" || n == "MakeNamedMaterial") {
    inWorld(d);
    material(d);
  } else if (n == "NamedMaterial") {
    inWorld(d);
    mState.materialName = d.args[0].text;
    mState.materialDef = -1;
  } else if (n == "Texture") {
    inWorld(d);
    texture(d);
  } else if (n == "AreaLightSource") {
    inWorld(d);
    areaLight(d);
  } else if (n == "LightSource") {
    inWorld(d);
    light(d);
  } else if (n == "Shape") {
    inWorld(d);
    shape(d);
  } else if (n == "ObjectBegin") {
    inWorld(d);
    if (mInObject)
      throw SceneError(
          d.loc, "ObjectBegin inside ObjectBegin " + quote(mObjectName) + " (at " + mObjectLoc.str() + ")");
    const std::string& name = d.args[0].text;
    if (mObjects.count(name))
      throw SceneError(
          d.args[0].loc,
          "object " + quote(name) + " is defined twice (first at " + mObjects[name].loc.str() + ")", name);
    mStack.emplace_back(mState, d.loc);  // ObjectBegin implies AttributeBegin
    mStackKind.push_back(true);
    mInObject = true;
    mObjectName = name;
    mObjectLoc = d.loc;
    mObjects[name].loc = d.loc;
  } else if (n == "ObjectEnd") {
    if (!mInObject) throw SceneError(d.loc, "ObjectEnd without ObjectBegin");
    mInObject = false;
    if (mStack.empty() || !mStackKind.back()) throw SceneError(d.loc, "ObjectEnd closes a TransformBegin");
    mState = mStack.back().first;
    mStack.pop_back();
    mStackKind.pop_back();
  } else if (n == "ObjectInstance") {
    inWorld(d);
    instance(d);
  } else {
    throw SceneError(d.loc, "directive " + quote(n) + " is not handled", n);  // parser and builder disagree
  }
}

void Builder::applyTransform(const Directive& d, const DMat4& m) {
  if (!mActiveStart) {
    motionWarning(d);
    return;
  }
  mState.ctm = mState.ctm * m;
}

void Builder::motionWarning(const Directive& d) {
  if (!mWarnedMotion)
    mDesc.warnings.push_back(
        {d.loc, "motion blur is not modelled: transforms for ActiveTransform EndTime are ignored"});
  mWarnedMotion = true;
}

void Builder::beforeWorld(const Directive& d) {
  if (mInWorld) throw SceneError(d.loc, d.name + " must come before WorldBegin");
}

void Builder::inWorld(const Directive& d) {
  if (!mInWorld) throw SceneError(d.loc, d.name + " must come after WorldBegin");
}

Directive Builder::withAttributes(const Directive& d, const std::string& target) const {
  const auto it = mState.attributes.find(target);
  if (it == mState.attributes.end()) return d;
  Directive out = d;
  for (const Param& a : it->second) {
    const bool given =
        std::any_of(out.params.begin(), out.params.end(), [&](const Param& p) { return p.name == a.name; });
    if (!given) out.params.push_back(a);
  }
  return out;
}

void Builder::attribute(const Directive& d) {
  const std::string& target = d.args[0].text;
  requireName("attribute target", target, d.args[0].loc, {"light", "material", "medium", "shape", "texture"});
  auto& list = mState.attributes[target];
  for (const Param& p : d.params) {
    list.erase(std::remove_if(list.begin(), list.end(), [&](const Param& a) { return a.name == p.name; }),
               list.end());
    list.push_back(p);
  }
}

Rgb Builder::readIlluminant(const Params& p, const std::string& name, const Rgb& def) {
  const Param* q_ = p.take(name, {"rgb", "color", "blackbody", "spectrum"});
  if (!q_) return def;
  if (q_->type == "rgb" || q_->type == "color") return rgbOf(p, *q_);
  if (q_->type == "blackbody") {
    if (q_->numbers.empty() || q_->numbers.size() > 2) p.countError(*q_, 1);
    if (!(q_->numbers[0] > 0.0))
      p.fail(name, "blackbody temperature of parameter " + ::radray::quote(name) + " of " + p.what() +
                       " must be positive, got " + formatNumber(q_->numbers[0]));
    if (q_->numbers.size() == 2) {
      mDesc.warnings.push_back({q_->loc, "pbrt-v3's blackbody scale (the second number) of " +
                                             ::radray::quote(name) + " is not read by pbrt-v4 (ignored)"});
    }
    return pbrt::blackbodyRgb(q_->numbers[0]);
  }
  return spectrumOf(p, *q_, true);
}

Rgb Builder::rgbOf(const Params& p, const Param& q_) const {
  if (q_.numbers.size() == 1) return Rgb(static_cast<float>(q_.numbers[0]));
  if (q_.numbers.size() != 3) p.countError(q_, 3);
  return Rgb(static_cast<float>(q_.numbers[0]), static_cast<float>(q_.numbers[1]),
             static_cast<float>(q_.numbers[2]));
}

Rgb Builder::spectrumOf(const Params& p, const Param& q_, bool illuminant) {
  std::vector<double> lambda, value;
  if (!q_.strings.empty()) {
    if (q_.strings.size() != 1) p.countError(q_, 1);
    const std::string& s = q_.strings[0];
    if (const auto named = pbrt::namedSpectrum(s)) return *named;
    const fs::path file = resolve(s, q_.loc);
    if (file.empty()) {
      throw SceneError(
          q_.valueLoc,
          "unknown spectrum " + ::radray::quote(s) +
              " (not a file either); named spectra radray knows: " + joinSorted(pbrt::spectrumNames()),
          s);
    }
    std::ifstream in(file);
    std::string line;
    std::vector<double> all;
    while (std::getline(in, line)) {
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      for (char& c : line)
        if (c == ',') c = ' ';
      std::istringstream ls(line);
      double v;
      while (ls >> v) all.push_back(v);
    }
    if (all.size() < 2 || all.size() % 2 != 0)
      throw SceneError(q_.valueLoc,
                       "spectrum file " + ::radray::quote(s) + " must hold wavelength-value pairs", s);
    for (size_t i = 0; i < all.size(); i += 2) lambda.push_back(all[i]), value.push_back(all[i + 1]);
  } else {
    if (q_.numbers.size() < 2 || q_.numbers.size() % 2 != 0)
      throw SceneError(q_.valueLoc,
                       "parameter " + ::radray::quote(q_.name) + " of " + p.what() +
                           ": a spectrum needs wavelength-value pairs, got " +
                           std::to_string(q_.numbers.size()) + " numbers",
                       q_.name);
    for (size_t i = 0; i < q_.numbers.size(); i += 2)
      lambda.push_back(q_.numbers[i]), value.push_back(q_.numbers[i + 1]);
  }
  for (size_t i = 1; i < lambda.size(); ++i)
    if (!(lambda[i] > lambda[i - 1]))
      throw SceneError(q_.valueLoc,
                       "spectrum of parameter " + ::radray::quote(q_.name) + ": wavelengths must increase",
                       q_.name);
  return illuminant ? pbrt::illuminantRgb(lambda, value) : pbrt::reflectanceRgb(lambda, value);
}

fs::path Builder::resolve(const std::string& name, const SourceLoc& at) const {
  const fs::path p(name);
  if (p.is_absolute()) return fs::is_regular_file(p) ? p : fs::path();
  // pbrt's search directory (the main file's) first, then the file that names it.
  for (const fs::path& dir : {fs::path(mDesc.path).parent_path(), fs::path(at.file).parent_path()}) {
    const fs::path c = (dir / p).lexically_normal();
    if (fs::is_regular_file(c)) return c;
  }
  return {};
}

void Builder::camera(const Directive& d) {
  mSawCamera = true;
  const std::string& type = d.args[0].text;
  requireName("camera", type, d.args[0].loc, {"orthographic", "perspective", "realistic", "spherical"});
  if (type == "realistic" || type == "spherical")
    throw SceneError(
        d.args[0].loc,
        "camera " + quote(type) + " is not supported; supported cameras: orthographic, perspective", type);
  Params p(d, "Camera " + quote(type));
  CameraDesc& cam = mDesc.camera;
  cam.loc = d.loc;
  // pbrt-v4 keeps the camera's frame as the named coordinate system "camera".
  if (!allFinite(mState.ctm) || std::abs(glm::determinant(mState.ctm)) < 1e-300)
    throw SceneError(d.loc, "the camera transform is singular or not finite");
  const DMat4 worldFromCamera = glm::inverse(mState.ctm);
  mNamedFrames["camera"] = worldFromCamera;
  const DMat4 toWorld = worldFromCamera * scaleMatrix(DVec3(-1.0, 1.0, 1.0));
  cam.toWorld = withUnitAxes(toWorld);
  for (int c = 0; c < 3; ++c) {
    if (std::abs(glm::length(DVec3(toWorld[c])) - 1.0) > 1e-3) {
      mDesc.warnings.push_back(
          {d.loc, "the camera transform scales; radray keeps its rotation and position only"});
      break;
    }
  }
  cam.nearClip = 0.0;
  const double frame = p.getFloat("frameaspectratio", 0.0);
  if (frame > 0.0)
    mDesc.warnings.push_back(
        {d.loc, "'frameaspectratio' of " + p.what() + " is not modelled; the film's aspect ratio is used"});
  if (p.has("screenwindow")) {
    p.take("screenwindow", {"float"});
    mDesc.warnings.push_back({d.loc, "'screenwindow' of " + p.what() + " is not modelled (ignored)"});
  }
  const double lens = p.getFloat("lensradius", 0.0);
  p.getFloat("focaldistance", 1e6);
  if (lens > 0.0)
    mDesc.warnings.push_back({d.loc, "depth of field is not modelled: 'lensradius' " + formatNumber(lens) +
                                         " of " + p.what() + " is ignored (a pinhole camera)"});
  p.getFloat("shutteropen", 0.0);
  p.getFloat("shutterclose", 1.0);
  if (type == "perspective") {
    cam.type = CameraType::Perspective;
    cam.fovDeg = p.getFloat("fov", 90.0);
    if (!(cam.fovDeg > 0.0 && cam.fovDeg < 180.0))
      p.fail("fov", "parameter 'fov' of " + p.what() + " must be in (0, 180) degrees, got " +
                        formatNumber(cam.fovDeg));
    cam.fovAxis = FovAxis::Smaller;  // pbrt's fov spans the shorter image axis
  } else {
    cam.type = CameraType::Orthographic;
    mOrthographic = true;
  }
  p.warnUnused(mDesc);
}

void Builder::film(const Directive& d) {
  const std::string& type = d.args[0].text;
  requireName("film", type, d.args[0].loc, {"gbuffer", "rgb", "spectral"});
  Params p(d, "Film " + quote(type));
  if (type != "rgb")
    mDesc.warnings.push_back({d.loc, "film " + quote(type) + " is read as 'rgb' (radray writes RGB images)"});
  FilmDesc& f = mDesc.film;
  f.loc = d.loc;
  const int64_t w = p.getInt("xresolution", 1280), h = p.getInt("yresolution", 720);
  if (w <= 0 || w > (1 << 20))
    p.fail("xresolution",
           "parameter 'xresolution' of " + p.what() + " must be positive, got " + std::to_string(w));
  if (h <= 0 || h > (1 << 20))
    p.fail("yresolution",
           "parameter 'yresolution' of " + p.what() + " must be positive, got " + std::to_string(h));
  f.width = static_cast<int>(w);
  f.height = static_cast<int>(h);
  p.getString("filename", "");  // the CLI's -o names the output
  for (const char* k : {"cropwindow", "pixelbounds", "iso", "exposuretime", "whitebalance", "sensor",
                        "maxcomponentvalue", "diagonal", "savefp16"}) {
    if (!p.has(k)) continue;
    p.find(k)->used = true;
    mDesc.warnings.push_back(
        {p.find(k)->loc, "parameter " + quote(k) + " of " + p.what() + " is not modelled (ignored)"});
  }
  p.warnUnused(mDesc);
}

void Builder::sampler(const Directive& d) {
  const std::string& type = d.args[0].text;
  requireName("sampler", type, d.args[0].loc,
              {"halton", "independent", "paddedsobol", "pmj02bn", "sobol", "stratified", "zsobol"});
  Params p(d, "Sampler " + quote(type));
  int64_t spp = 16;
  if (type == "stratified") {
    const int64_t xs = p.getInt("xsamples", 4), ys = p.getInt("ysamples", 4);
    if (xs <= 0 || ys <= 0 || xs > (1 << 12) || ys > (1 << 12))
      throw SceneError(d.loc, p.what() + ": 'xsamples' and 'ysamples' must be in [1, 4096]");
    spp = xs * ys;
    p.getBool("jitter", true);
  } else {
    spp = p.getInt("pixelsamples", 16);
  }
  if (spp <= 0 || spp > (1 << 24))
    throw SceneError(
        d.loc, "the samples per pixel of " + p.what() + " must be positive, got " + std::to_string(spp));
  mDesc.render.spp = static_cast<int>(spp);
  const int64_t seed = p.getInt("seed", 0);
  if (seed < 0) p.fail("seed", "parameter 'seed' of " + p.what() + " must not be negative");
  mDesc.render.seed = static_cast<uint64_t>(seed);
  p.getString("randomization", "");  // every sampler converges to the same image
  p.warnUnused(mDesc);
}

void Builder::filter(const Directive& d) {
  const std::string& type = d.args[0].text;
  requireName("filter", type, d.args[0].loc, {"box", "gaussian", "lanczos", "mitchell", "sinc", "triangle"});
  Params p(d, "PixelFilter " + quote(type));
  FilmDesc& f = mDesc.film;
  const double def = type == "box"                              ? 0.5
                     : type == "gaussian"                       ? 1.5
                     : type == "triangle" || type == "mitchell" ? 2.0
                                                                : 4.0;
  const double xr = p.getFloat("xradius", def), yr = p.getFloat("yradius", def);
  if (!(xr > 0.0 && yr > 0.0)) throw SceneError(d.loc, "the radii of " + p.what() + " must be positive");
  double r = 0.5 * (xr + yr);
  if (xr != yr)
    mDesc.warnings.push_back(
        {d.loc,
         p.what() + ": different x and y radii are not modelled; using their mean " + formatNumber(r)});
  if (type == "box") {
    f.filter = FilterType::Box;
    if (r != 0.5)
      mDesc.warnings.push_back({d.loc, p.what() +
                                           ": radray's box filter is one pixel wide (radius 0.5); radius " +
                                           formatNumber(r) + " is ignored"});
    r = 0.5;
  } else if (type == "triangle") {
    f.filter = FilterType::Tent;
  } else if (type == "gaussian") {
    f.filter = FilterType::Gaussian;
    const double sigma = p.getFloat("sigma", 0.5);
    if (!(sigma > 0.0)) p.fail("sigma", "parameter 'sigma' of " + p.what() + " must be positive");
    // radray's gaussian has sigma = radius / 4; keep pbrt's sigma.
    if (std::abs(4.0 * sigma - r) > 1e-9)
      mDesc.warnings.push_back({d.loc, p.what() + ": radray's gaussian is cut at 4 sigma; sigma " +
                                           formatNumber(sigma) + " is kept, the support is radius " +
                                           formatNumber(4.0 * sigma) + " instead of " + formatNumber(r)});
    r = 4.0 * sigma;
  } else {
    f.filter = FilterType::Tent;
    p.getFloat("B", 1.0 / 3.0);
    p.getFloat("C", 1.0 / 3.0);
    p.getFloat("tau", 3.0);
    mDesc.warnings.push_back(
        {d.loc, "filter " + quote(type) + " is approximated by a tent (triangle) of the same radius"});
  }
  f.filterRadius = r;
  p.warnUnused(mDesc);
}

void Builder::integrator(const Directive& d) {
  const std::string& type = d.args[0].text;
  requireName("integrator", type, d.args[0].loc,
              {"ambientocclusion", "aov", "bdpt", "lightpath", "mlt", "path", "randomwalk", "simplepath",
               "simplevolpath", "sppm", "volpath"});
  Params p(d, "Integrator " + quote(type));
  mDesc.render.loc = d.loc;
  const int64_t depth = p.getInt("maxdepth", 5);
  if (depth < 0) p.fail("maxdepth", "parameter 'maxdepth' of " + p.what() + " must not be negative");
  // pbrt's maxdepth counts bounces (0: emitters only), as radray's path depth does.
  mDesc.render.pathDepth = static_cast<int>(std::min<int64_t>(depth, 1 << 20));
  mDesc.render.mirrorDepth = static_cast<int>(std::min<int64_t>(depth, 1 << 16));
  for (const char* k : {"lightsampler", "regularize", "samplelights", "samplebsdf"}) {
    if (p.has(k)) p.find(k)->used = true;  // sampling choices: the same converged image
  }
  mDesc.warnings.push_back(
      {d.loc,
       "integrator " + quote(type) + " is not modelled; radray renders with its own method (maxdepth read)"});
  p.warnUnused(mDesc);
}

}  // namespace pbrt

SceneDesc loadPbrtScene(const std::string& path) {
  SceneDesc desc;
  desc.path = path;
  desc.camera.loc = desc.film.loc = desc.render.loc = SourceLoc{path, 0, 0};
  const std::vector<pbrt::Directive> directives = pbrt::parseFile(path);
  pbrt::Builder(desc).run(directives);
  validateScene(desc, desc.warnings);
  return desc;
}

}  // namespace radray
