// The pbrt-v4 loader's materials and named textures: pbrt-v4's materials mapped onto
// MaterialDesc, their slots and textures, resolved when the whole file has been read (Builder members,
// core/pbrt_builder.h).
#include "core/pbrt_builder.h"

namespace radray::pbrt {

void Builder::material(const Directive& d) {
  Definition def;
  def.d = withAttributes(d, "material");
  if (d.name == "Material") {
    def.type = d.args[0].text;
    mState.materialDef = static_cast<int>(mMaterialDefs.size());
    mState.materialName.clear();
  } else {
    def.name = d.args[0].text;
    const Param* t = nullptr;
    for (const Param& p : d.params)
      if (p.name == "type") t = &p;
    if (!t || t->type != "string" || t->strings.size() != 1)
      throw SceneError(d.loc, "MakeNamedMaterial " + quote(def.name) + " needs a parameter \"string type\"");
    t->used = true;
    def.type = t->strings[0];
    if (mNamedMaterials.count(def.name)) {
      throw SceneError(d.args[0].loc,
                       "named material " + quote(def.name) + " is defined twice (first at " +
                           mMaterialDefs[mNamedMaterials[def.name]].d.loc.str() + ")",
                       def.name);
    }
    mNamedMaterials[def.name] = mMaterialDefs.size();
  }
  if (!def.type.empty())
    requireName("material", def.type, d.name == "Material" ? d.args[0].loc : d.loc, materialTypes());
  mMaterialDefs.push_back(std::move(def));
}

std::vector<std::string> Builder::materialTypes() {
  return {"coateddiffuse", "coatedconductor", "conductor", "dielectric", "diffuse",    "diffusetransmission",
          "hair",          "interface",       "measured",  "mix",        "subsurface", "thindielectric",
          "none"};
}

void Builder::texture(const Directive& d) {
  Definition def;
  def.d = withAttributes(d, "texture");
  def.name = d.args[0].text;
  const std::string& kind = d.args[1].text;
  if (kind != "float" && kind != "spectrum" && kind != "color" && kind != "rgb")
    throw SceneError(d.args[1].loc,
                     "texture " + quote(def.name) + ": unknown texture type " + quote(kind) +
                         "; valid types: float, spectrum",
                     kind);
  def.spectrum = kind != "float";
  def.type = d.args[2].text;
  requireName("texture class", def.type, d.args[2].loc,
              {"bilerp", "checkerboard", "constant", "directionmix", "dots", "fbm", "imagemap", "marble",
               "mix", "ptex", "scale", "windy", "wrinkled"});
  auto& table = def.spectrum ? mSpectrumTextures : mFloatTextures;
  table[def.name] = mTextureDefs.size();  // pbrt-v4: a redefinition replaces (with a warning)
  mTextureDefs.push_back(std::move(def));
}

Slot Builder::readSlot(const Params& p, const std::string& name, const Rgb& def, bool spectrum, int depth) {
  Slot s;
  s.value = def;
  const Param* q_ = spectrum ? p.take(name, {"rgb", "color", "spectrum", "float", "texture", "blackbody"})
                             : p.take(name, {"float", "texture"});
  if (!q_) return s;
  if (q_->type == "texture") {
    if (q_->strings.size() != 1) p.countError(*q_, 1);
    return textureSlot(q_->strings[0], spectrum, q_->valueLoc, def, depth);
  }
  if (q_->type == "blackbody") {
    if (q_->numbers.empty()) p.countError(*q_, 1);
    s.value = pbrt::blackbodyRgb(q_->numbers[0]);
  } else if (q_->type == "spectrum") {
    s.value = spectrumOf(p, *q_, false);
  } else {
    s.value = rgbOf(p, *q_);
  }
  return s;
}

Slot Builder::textureSlot(const std::string& name, bool spectrum, const SourceLoc& at, const Rgb& def,
                          int depth) {
  if (depth > kMaxTextureDepth) throw SceneError(at, "texture " + quote(name) + " refers to itself");
  auto& table = spectrum ? mSpectrumTextures : mFloatTextures;
  const auto it = table.find(name);
  if (it == table.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : table) names.push_back(k);
    throw SceneError(at,
                     std::string("unknown ") + (spectrum ? "spectrum" : "float") + " texture " + quote(name) +
                         "; defined: " + joinSorted(names),
                     name);
  }
  const Definition& def_ = mTextureDefs[it->second];
  const Params p(def_.d, "Texture " + quote(name));
  Slot s;
  s.value = def;
  const std::string& cls = def_.type;
  if (cls == "constant") {
    s = readSlot(p, "value", Rgb(1.0f), spectrum, depth + 1);
  } else if (cls == "imagemap") {
    const std::string file = p.getString("filename", "");
    if (file.empty())
      throw SceneError(def_.d.loc, "texture " + quote(name) + ": imagemap needs \"string filename\"");
    const fs::path path = resolve(file, def_.d.loc);
    if (path.empty()) p.fail("filename", "texture image " + quote(file) + " not found");
    TextureDesc& t = s.map;
    t.path = path.string();
    t.loc = def_.d.loc;
    t.scale = Rgb(static_cast<float>(p.getFloat("scale", 1.0)));
    const std::string enc = p.getString("encoding", "");
    if (enc == "linear") {
      t.encoding = TextureEncoding::Linear;
    } else if (enc == "sRGB") {
      t.encoding = TextureEncoding::Srgb;
    } else if (!enc.empty()) {
      mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) + ": encoding " + quote(enc) +
                                                " is read as the file's default"});
    }
    if (!spectrum && enc.empty()) t.encoding = TextureEncoding::Linear;  // pbrt: float maps are data
    const std::string wrap = p.getString("wrap", "repeat");
    if (wrap == "clamp" || wrap == "black") {
      t.wrap = TextureWrap::Clamp;
      if (wrap == "black")
        mDesc.warnings.push_back(
            {def_.d.loc, "texture " + quote(name) + ": wrap 'black' is read as 'clamp'"});
    } else if (wrap != "repeat") {
      mDesc.warnings.push_back(
          {def_.d.loc, "texture " + quote(name) + ": wrap " + quote(wrap) + " is read as 'repeat'"});
    }
    if (p.getBool("invert", false))
      mDesc.warnings.push_back(
          {def_.d.loc, "texture " + quote(name) + ": 'invert' is not modelled (ignored)"});
    readMapping(p, t, name);
    p.getString("filter", "bilinear");  // OIIO filters (mip-mapped)
    p.getFloat("maxanisotropy", 8.0);
    s.value = Rgb(1.0f);
  } else if (cls == "scale") {
    const Slot a = readSlot(p, "tex", Rgb(1.0f), spectrum, depth + 1);
    const Slot b = readSlot(p, "scale", Rgb(1.0f), false, depth + 1);
    if (a.map.present() && b.map.present()) {
      mDesc.warnings.push_back(
          {def_.d.loc, "texture " + quote(name) +
                           ": a product of two image maps is not modelled; the second is dropped"});
    }
    s = a.map.present() ? a : b;
    const Rgb other = a.map.present() ? b.value : a.value;
    if (s.map.present()) {
      s.map.scale *= other;
    } else {
      s.value = a.value * b.value;
    }
  } else if (cls == "mix") {
    const Slot a = readSlot(p, "tex1", Rgb(0.0f), spectrum, depth + 1);
    const Slot b = readSlot(p, "tex2", Rgb(1.0f), spectrum, depth + 1);
    const Slot amount = readSlot(p, "amount", Rgb(0.5f), false, depth + 1);
    const float t = amount.value.x;
    if (!a.map.present() && !b.map.present() && !amount.map.present()) {
      s.value = (1.0f - t) * a.value + t * b.value;
    } else {
      s = t < 0.5f ? a : b;
      mDesc.warnings.push_back(
          {def_.d.loc, "texture " + quote(name) + ": 'mix' with image maps is approximated by its " +
                           (t < 0.5f ? "tex1" : "tex2") + " (amount " + formatNumber(t) + ")"});
    }
  } else if (cls == "checkerboard") {
    const Slot a = readSlot(p, "tex1", Rgb(1.0f), spectrum, depth + 1);
    const Slot b = readSlot(p, "tex2", Rgb(0.0f), spectrum, depth + 1);
    s.value = 0.5f * (a.value + b.value);
    mDesc.warnings.push_back(
        {def_.d.loc, "texture " + quote(name) + ": 'checkerboard' is not modelled; its mean colour is used"});
  } else {
    mDesc.warnings.push_back({def_.d.loc, "texture " + quote(name) + ": class " + quote(cls) +
                                              " is not modelled; the material's default is used"});
    return s;
  }
  if (!mWarnedTextures.count(it->second)) {
    mWarnedTextures.insert(it->second);
    p.warnUnused(
        mDesc, {"filename", "scale", "tex", "tex1", "tex2", "amount", "value", "mapping", "uscale", "vscale",
                "udelta", "vdelta", "encoding", "wrap", "invert", "filter", "maxanisotropy"});
  }
  return s;
}

void Builder::readMapping(const Params& p, TextureDesc& t, const std::string& name) {
  const std::string mapping = p.getString("mapping", "uv");
  if (mapping != "uv")
    mDesc.warnings.push_back(
        {p.loc(), "texture " + quote(name) + ": mapping " + quote(mapping) + " is not modelled; uv is used"});
  t.uvScale =
      Vec2(static_cast<float>(p.getFloat("uscale", 1.0)), static_cast<float>(p.getFloat("vscale", 1.0)));
  if (p.getFloat("udelta", 0.0) != 0.0 || p.getFloat("vdelta", 0.0) != 0.0)
    mDesc.warnings.push_back(
        {p.loc(), "texture " + quote(name) + ": 'udelta' / 'vdelta' are not modelled (ignored)"});
}

float Builder::readAlpha(const Params& p, MaterialDesc& m, const std::string& prefix) {
  const Slot r = readSlot(p, prefix + "roughness", Rgb(0.0f), false);
  Slot u = r, v = r;
  if (p.has(prefix + "uroughness") || p.has(prefix + "vroughness")) {
    u = readSlot(p, prefix + "uroughness", r.value, false);
    v = readSlot(p, prefix + "vroughness", r.value, false);
  }
  const bool remap = p.getBool("remaproughness", true);
  if (u.map.present() || v.map.present()) {
    m.roughnessMap = u.map.present() ? u.map : v.map;
    m.roughnessMap.encoding = TextureEncoding::Linear;
    if (remap)
      mDesc.warnings.push_back(
          {p.loc(),
           p.what() + ": a roughness map is read as alpha (remaproughness's sqrt is not applied to maps)"});
    return 0.5f;
  }
  double ru = u.value.x, rv = v.value.x;
  if (ru != rv) {
    mDesc.warnings.push_back({p.loc(), p.what() + ": anisotropic roughness (u " + formatNumber(ru) + ", v " +
                                           formatNumber(rv) + ") is not modelled; using their mean"});
  }
  double r_ = 0.5 * (ru + rv);
  if (r_ < 0.0) p.fail(prefix + "roughness", "roughness of " + p.what() + " must not be negative");
  return static_cast<float>(remap ? std::sqrt(r_) : r_);
}

void Builder::setLobe(MaterialDesc& m, float alpha, const Rgb& weight) {
  if (alpha <= 1e-4f && !m.roughnessMap.present()) {
    m.kr = weight;
  } else {
    m.model = SpecularModel::TorranceSparrow;
    m.distribution = MicrofacetDistribution::GGX;  // pbrt's Trowbridge-Reitz
    m.roughness = std::clamp(alpha, 1e-3f, 1.0f);
    m.ks = weight;
  }
}

void Builder::setSlot(const Slot& s, Rgb& value, TextureDesc& map) {
  if (s.map.present()) {
    value = Rgb(1.0f);
    map = s.map;
  } else {
    value = s.value;
  }
}

double Builder::readEta(const Params& p, const std::string& name, double def) {
  const Param* q_ = p.find(name);
  if (!q_) return def;
  if (q_->type == "float" || q_->type == "integer") return p.getFloat(name, def);
  if (q_->type == "texture") {
    p.take(name, {"texture"});
    mDesc.warnings.push_back(
        {q_->loc, p.what() + ": a textured " + ::radray::quote(name) + " is read as " + formatNumber(def)});
    return def;
  }
  const Param* s = p.take(name, {"spectrum", "rgb"});
  const Rgb c = s->type == "rgb" ? rgbOf(p, *s) : spectrumOf(p, *s, false);
  return (c.x + c.y + c.z) / 3.0;
}

MaterialDesc Builder::buildMaterial(size_t index, int depth) {
  if (depth > 16) throw SceneError(mMaterialDefs[index].d.loc, "material 'mix' refers to itself");
  const Definition& def = mMaterialDefs[index];
  const std::string what = def.name.empty() ? "Material " + quote(def.type)
                                            : "material " + quote(def.name) + " (" + def.type + ")";
  const Params p(def.d, what);
  MaterialDesc m;
  m.name = def.name.empty() ? "<anonymous>@" + std::to_string(def.d.loc.line) : def.name;
  m.loc = def.d.loc;
  m.twoSided = true;  // pbrt's BSDFs reflect on both sides
  const std::string& t = def.type;
  if (t == "diffuse") {
    setSlot(readSlot(p, "reflectance", Rgb(0.5f), true), m.kd, m.kdMap);
  } else if (t == "conductor" || t == "coatedconductor") {
    const std::string pre = t == "conductor" ? "" : "conductor.";
    if (t == "coatedconductor") {
      readSlot(p, "interface.roughness", Rgb(0.0f), false);
      readSlot(p, "interface.uroughness", Rgb(0.0f), false);
      readSlot(p, "interface.vroughness", Rgb(0.0f), false);
      readEta(p, "interface.eta", 1.5);
      for (const char* k : {"thickness", "g", "albedo", "maxdepth", "nsamples"})
        if (p.has(k)) p.find(k)->used = true;
      mDesc.warnings.push_back(
          {def.d.loc, what + " is approximated by its conductor alone (the coating is not modelled)"});
    }
    m.fresnel = FresnelModel::Conductor;
    if (p.has("reflectance")) {
      // pbrt-v4: eta = 1 and k = 2 sqrt(r) / sqrt(1 - r), whose normal-incidence Fresnel is r.
      const Slot r = readSlot(p, "reflectance", Rgb(0.5f), true);
      if (r.map.present())
        mDesc.warnings.push_back(
            {def.d.loc, what + ": a 'reflectance' map of a conductor is not modelled; its scale is used"});
      const Rgb rc = r.map.present() ? r.map.scale : r.value;
      m.eta = Rgb(1.0f);
      for (int c = 0; c < 3; ++c) {
        const float rr = std::clamp(rc[c], 0.0f, 0.9999f);
        m.k[c] = 2.0f * std::sqrt(rr) / std::sqrt(1.0f - rr);
      }
    } else {
      m.eta = readSlot(p, pre + "eta", *pbrt::namedSpectrum("metal-Cu-eta"), true).value;
      m.k = readSlot(p, pre + "k", *pbrt::namedSpectrum("metal-Cu-k"), true).value;
    }
    setLobe(m, readAlpha(p, m, pre), Rgb(1.0f));
  } else if (t == "coateddiffuse") {
    setSlot(readSlot(p, "reflectance", Rgb(0.5f), true), m.kd, m.kdMap);
    const double eta = readEta(p, "eta", 1.5);
    const double f0 = ((eta - 1.0) / (eta + 1.0)) * ((eta - 1.0) / (eta + 1.0));
    m.fresnel = FresnelModel::Schlick;
    m.f0 = Rgb(static_cast<float>(f0));
    setLobe(m, readAlpha(p, m), Rgb(1.0f));
    for (const char* k : {"thickness", "g", "albedo", "maxdepth", "nsamples"})
      if (p.has(k)) p.find(k)->used = true;
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.4g", f0);
    mDesc.warnings.push_back(
        {def.d.loc, what + " is approximated as diffuse + Schlick-Fresnel specular (f0 " + buf +
                        "); the coating's transmission, thickness and albedo are not modelled"});
  } else if (t == "dielectric" || t == "thindielectric") {
    // radray's glass (GlassType): eta is the inside's index over the outside's; a
    // spectral eta is read at its mean (no dispersion).
    m.glass = t == "thindielectric" ? GlassType::Thin : GlassType::Dielectric;
    m.ior = static_cast<float>(readEta(p, "eta", 1.5));
    if (!(m.ior > 0.0f && std::isfinite(m.ior)))
      p.fail("eta", "'eta' of " + what + " must be positive, got " + formatNumber(m.ior));
    if (t == "dielectric") {
      MaterialDesc rough;  // pbrt's rough dielectric: read, approximated as smooth
      const float alpha = readAlpha(p, rough);
      // pbrt-v4's TrowbridgeReitz is "effectively smooth" below alpha 1e-3.
      if (alpha >= 1e-3f || rough.roughnessMap.present())
        mDesc.warnings.push_back(
            {def.d.loc, what + " is approximated as a smooth dielectric (its roughness, alpha " +
                            (rough.roughnessMap.present() ? std::string("map") : formatNumber(alpha)) +
                            ", is not modelled)"});
    }
  } else if (t == "diffusetransmission") {
    setSlot(readSlot(p, "reflectance", Rgb(0.25f), true), m.kd, m.kdMap);
    readSlot(p, "transmittance", Rgb(0.25f), true);
    p.getFloat("scale", 1.0);
    mDesc.warnings.push_back(
        {def.d.loc, what + " is approximated as diffuse reflection; its transmittance is not modelled"});
  } else if (t == "mix") {
    const Param* mats = p.take("materials", {"string"});
    if (!mats || mats->strings.size() != 2)
      throw SceneError(def.d.loc, what + " needs \"string materials\" with two material names");
    const Slot amount = readSlot(p, "amount", Rgb(0.5f), false);
    const float a = amount.map.present() ? 0.5f : amount.value.x;
    const std::string& pick = mats->strings[a <= 0.5f ? 0 : 1];
    const auto it = mNamedMaterials.find(pick);
    if (it == mNamedMaterials.end())
      throw SceneError(mats->valueLoc,
                       "unknown named material " + quote(pick) + " in " + what + "; defined: " + namedList(),
                       pick);
    const std::string name = m.name;
    const SourceLoc loc = m.loc;
    m = buildMaterial(it->second, depth + 1);
    m.name = name;
    m.loc = loc;
    mDesc.warnings.push_back({def.d.loc, what + " is approximated by the material it weights more, " +
                                             quote(pick) + " (amount " + formatNumber(a) + ")"});
  } else if (t == "interface" || t == "none" || t.empty()) {
    m.kd = Rgb(0.0f);  // its shapes are not added (see finishMaterials)
  } else {             // hair, measured, subsurface
    const Slot r = p.has("reflectance") ? readSlot(p, "reflectance", Rgb(0.5f), true) : Slot{Rgb(0.5f), {}};
    setSlot(r, m.kd, m.kdMap);
    mDesc.warnings.push_back(
        {def.d.loc, what + ": material '" + t + "' is not modelled; approximated as diffuse (reflectance " +
                        (r.map.present() ? std::string("map") : formatNumber(m.kd.x)) + ")"});
  }
  if (p.has("displacement")) {
    p.find("displacement")->used = true;
    mDesc.warnings.push_back(
        {p.find("displacement")->loc, what + ": 'displacement' is not modelled (ignored)"});
  }
  if (p.has("normalmap")) {
    p.find("normalmap")->used = true;
    mDesc.warnings.push_back({p.find("normalmap")->loc, what + ": 'normalmap' is not modelled (ignored)"});
  }
  if (depth == 0) p.warnUnused(mDesc, {"type"});
  return m;
}

std::string Builder::namedList() const {
  std::vector<std::string> names;
  for (const auto& [k, v] : mNamedMaterials) names.push_back(k);
  return joinSorted(names);
}

void Builder::finishMaterials() {
  std::vector<int> indexOf(mMaterialDefs.size(), -1);
  for (size_t i = 0; i < mMaterialDefs.size(); ++i) {
    if (invisibleType(mMaterialDefs[i].type)) continue;
    indexOf[i] = static_cast<int>(mDesc.materials.size());
    mDesc.materials.push_back(buildMaterial(i, 0));
  }
  std::vector<bool> drop(mDesc.shapes.size(), false);
  for (const PendingShape& ps : mPending) {
    int def = ps.materialDef;
    if (!ps.materialName.empty()) {
      const auto it = mNamedMaterials.find(ps.materialName);
      if (it == mNamedMaterials.end())
        throw SceneError(ps.loc,
                         "unknown named material " + quote(ps.materialName) + "; defined: " + namedList(),
                         ps.materialName);
      def = static_cast<int>(it->second);
    }
    ShapeDesc& s = mDesc.shapes[ps.shape];
    if (def < 0) {
      s.material = defaultMaterial();
    } else if (invisibleType(mMaterialDefs[static_cast<size_t>(def)].type)) {
      drop[ps.shape] = true;
      if (!s.emission) {
        mDesc.warnings.push_back(
            {s.loc, "shape with material 'interface' (a boundary of media, invisible in pbrt) is not added"});
      } else {
        s.material = defaultMaterial();
        drop[ps.shape] = false;
      }
    } else {
      s.material = indexOf[static_cast<size_t>(def)];
    }
  }
  for (size_t i = mDesc.shapes.size(); i-- > 0;)
    if (drop[i]) mDesc.shapes.erase(mDesc.shapes.begin() + static_cast<ptrdiff_t>(i));
}

int Builder::defaultMaterial() {
  if (mDefaultMaterial < 0) {
    MaterialDesc m;  // pbrt's default: diffuse, reflectance 0.5
    m.name = "<default>";
    m.loc = SourceLoc{mDesc.path, 0, 0};
    m.kd = Rgb(0.5f);
    m.twoSided = true;
    mDefaultMaterial = static_cast<int>(mDesc.materials.size());
    mDesc.materials.push_back(std::move(m));
  }
  return mDefaultMaterial;
}

}  // namespace radray::pbrt
