// The glTF 2.0 loader's materials: the metallic-roughness model and the KHR material extensions
// mapped onto MaterialDesc, textures, embedded images and their cache files (GltfReader members,
// core/gltf_reader.h).
#include "core/gltf_reader.h"
#include "core/hash.h"

namespace radray::gltf {

int GltfReader::plainCopy(int mat) {
  auto it = mPlain.find(mat);
  if (it != mPlain.end()) return it->second;
  MaterialDesc m = mDesc.materials[mat];
  m.name += " (without textures)";
  m.kdMap = m.ksMap = m.nsMap = m.roughnessMap = m.bumpMap = TextureDesc{};
  const int i = static_cast<int>(mDesc.materials.size());
  mDesc.materials.push_back(std::move(m));
  mEmission.push_back(mEmission[mat]);
  mPlain[mat] = i;
  return i;
}

int GltfReader::material(int index, const std::string& refPtr) {
  if (index >= 0 && static_cast<size_t>(index) >= mModel.materials.size())
    fail(refPtr, fmt::format("material {} does not exist (the file has {})", index, mModel.materials.size()));
  if (index < 0) {
    if (mDefaultMaterial < 0) {
      tg::Material def;  // glTF's default: base colour 1, metallic 1, roughness 1
      def.name = "<glTF default>";
      mDefaultMaterial = mapMaterial(def, "");
    }
    return mDefaultMaterial;
  }
  if (mMaterials[index] < 0)
    mMaterials[index] = mapMaterial(mModel.materials[index], "/materials/" + std::to_string(index));
  return mMaterials[index];
}

int GltfReader::mapMaterial(const tg::Material& g, const std::string& ptr) {
  MaterialDesc m;
  m.name = g.name.empty() ? (ptr.empty() ? "<glTF default>" : ptr.substr(1)) : g.name;
  m.loc = at(ptr);
  const auto& pbr = g.pbrMetallicRoughness;
  const std::string pbrPtr = ptr + "/pbrMetallicRoughness";
  if (pbr.baseColorFactor.size() != 4)
    fail(pbrPtr + "/baseColorFactor", "baseColorFactor must have 4 numbers");
  const Rgb base(float(pbr.baseColorFactor[0]), float(pbr.baseColorFactor[1]), float(pbr.baseColorFactor[2]));
  const double metallicFactor = pbr.metallicFactor, roughnessFactor = pbr.roughnessFactor;
  auto unit = [&](double x, const std::string& p, const char* name) {
    if (!(x >= 0.0 && x <= 1.0)) fail(p, fmt::format("{} must be in [0, 1], got {}", name, x));
  };
  for (int c = 0; c < 3; ++c) unit(base[c], pbrPtr + "/baseColorFactor", "baseColorFactor");
  unit(metallicFactor, pbrPtr + "/metallicFactor", "metallicFactor");
  unit(roughnessFactor, pbrPtr + "/roughnessFactor", "roughnessFactor");
  float metallic = float(metallicFactor);
  float roughness = float(roughnessFactor);

  // KHR_materials_ior and KHR_materials_specular: the dielectric's f0.
  const std::string ext = ptr + "/extensions";
  const double ior = number(ext + "/KHR_materials_ior/ior", 1.5);
  if (!(ior == 0.0 || ior >= 1.0))
    fail(ext + "/KHR_materials_ior/ior", fmt::format("ior must be 0 or >= 1, got {}", ior));
  const double f0Ior = ior == 0.0 ? 1.0 : ((ior - 1.0) / (ior + 1.0)) * ((ior - 1.0) / (ior + 1.0));
  const double specular = number(ext + "/KHR_materials_specular/specularFactor", 1.0);
  const std::vector<double> specColor =
      numbers(ext + "/KHR_materials_specular/specularColorFactor", 3, {1, 1, 1});
  unit(specular, ext + "/KHR_materials_specular/specularFactor", "specularFactor");
  if (json(ext + "/KHR_materials_specular/specularTexture") ||
      json(ext + "/KHR_materials_specular/specularColorTexture"))
    warn(ext + "/KHR_materials_specular",
         "KHR_materials_specular textures are not read; the factors are used");
  Rgb f0Dielectric;
  for (int c = 0; c < 3; ++c)
    f0Dielectric[c] = float(std::min(f0Ior * std::max(specColor[c], 0.0), 1.0) * specular);

  TextureDesc baseMap;
  if (pbr.baseColorTexture.index >= 0)
    baseMap = texture(pbr.baseColorTexture.index, pbr.baseColorTexture.texCoord, pbrPtr + "/baseColorTexture",
                      true);
  if (pbr.metallicRoughnessTexture.index >= 0) {
    // roughness in G, metallic in B (linear): a baked alpha = (G roughnessFactor)^2 map,
    // and the B channel's mean for the metallic blend.
    const std::string tp = pbrPtr + "/metallicRoughnessTexture";
    const TextureDesc mr =
        texture(pbr.metallicRoughnessTexture.index, pbr.metallicRoughnessTexture.texCoord, tp, false);
    MetalRough baked = bakeMetallicRoughness(mr, tp);
    if (!baked.roughness.path.empty()) {
      m.roughnessMap = baked.roughness;
      m.roughnessMap.scale = Rgb(roughness * roughness);
      roughness = float(std::sqrt(baked.meanAlpha) * roughness);  // the constant stands for the map's mean
    }
    metallic = float(metallic * baked.meanMetallic);
    warnOnce(
        "metallicMap", tp,
        fmt::format("metallicRoughnessTexture: roughness is mapped per texel; metallic is approximated by "
                    "the texture's mean ({:.3g}) times metallicFactor",
                    baked.meanMetallic));
  }

  // The dielectric's diffuse is dimmed by (1 - F) in glTF's BRDF; radray's Lambert
  // base is not, so it takes (1 - f0), the dimming at normal incidence.
  m.kd = base * (1.0f - metallic) * (Rgb(1.0f) - f0Dielectric);
  m.f0 = glm::mix(f0Dielectric, base, metallic);
  m.fresnel = FresnelModel::Schlick;
  m.twoSided = g.doubleSided;
  if (baseMap.present()) {
    m.kdMap = baseMap;
    m.kdMap.scale = m.kd;
    if (metallic > 0.0f)
      warnOnce(
          "metalBaseMap", pbrPtr + "/baseColorTexture",
          "baseColorTexture on a metallic material: the texture tints the diffuse part only; the metal's "
          "Fresnel colour f0 takes baseColorFactor");
  }
  if (maxComponent(m.f0) > 0.0f) {
    const float alpha = roughness * roughness;
    if (alpha < 1e-3f && !m.roughnessMap.present()) {
      m.kr = Rgb(1.0f);  // a mirror, weighted by the Schlick Fresnel
    } else {
      m.ks = Rgb(1.0f);
      m.model = SpecularModel::TorranceSparrow;
      m.distribution = MicrofacetDistribution::GGX;
      m.roughness = std::clamp(alpha, 1e-3f, 1.0f);
    }
    warnOnce(
        "approx", ptr,
        "metallic-roughness materials are approximated: a Lambertian base (1 - metallic) base colour plus "
        "a "
        "GGX Torrance-Sparrow lobe with Schlick Fresnel; the base is dimmed by (1 - f0), not by (1 - F) "
        "at each angle (docs/gltf.md)");
  } else {
    m.fresnel = FresnelModel::None;
  }

  // KHR_materials_transmission: radray's glass of index ior, its transmission tinted by
  // the base colour. Thin-walled (a pane: straight through) unless KHR_materials_volume
  // gives it a thickness, then a smooth refracting dielectric (the spec's two cases).
  const std::string tx = ext + "/KHR_materials_transmission";
  const double transmission = number(tx + "/transmissionFactor", 0.0);
  unit(transmission, tx + "/transmissionFactor", "transmissionFactor");
  if (transmission > 0.0) {
    const bool volume = number(ext + "/KHR_materials_volume/thicknessFactor", 0.0) > 0.0;
    m.glass = volume ? GlassType::Dielectric : GlassType::Thin;
    m.ior = ior == 0.0 ? 1.5f : float(ior);
    m.glassTransmit = base;
    m.kd = m.ks = m.kr = Rgb(0.0f);
    m.kdMap = m.roughnessMap = TextureDesc{};
    m.model = SpecularModel::BlinnPhong;
    m.fresnel = FresnelModel::None;
    m.twoSided = true;
    std::string approx;
    if (transmission < 1.0) approx += fmt::format("; transmissionFactor {} is read as 1", transmission);
    if (roughness * roughness >= 1e-3f)
      approx += fmt::format("; roughness {} is read as 0 (smooth)", roughness);
    if (metallic > 0.0f) approx += fmt::format("; metallic {} is ignored", metallic);
    if (json(tx + "/transmissionTexture")) approx += "; transmissionTexture is not read";
    if (json(ext + "/KHR_materials_volume/attenuationDistance"))
      approx += "; the volume's attenuation is not modelled";
    warn(tx, fmt::format(
                 "transmission is read as {} of ior {}{}",
                 volume ? "a smooth dielectric (KHR_materials_volume)" : "a thin glass pane (thin-walled)",
                 m.ior, approx));
  }

  if (g.normalTexture.index >= 0)
    warnOnce("normalMap", ptr + "/normalTexture",
             "normalTexture is not modelled (radray's bump maps take heights, not normals): ignored");
  if (g.occlusionTexture.index >= 0)
    warnOnce("occlusion", ptr + "/occlusionTexture",
             "occlusionTexture is ignored: radray computes the occlusion it shows");
  if (g.alphaMode != "OPAQUE")
    warnOnce("alpha", ptr + "/alphaMode",
             "alphaMode '" + g.alphaMode + "' is not modelled: surfaces are opaque");

  // Emission: radiance = emissiveFactor * emissiveStrength (Blender's convention: its
  // emission strength is this radiance, W/(m^2 sr)), on both sides when doubleSided.
  Emission e;
  std::vector<double> ef = g.emissiveFactor;
  if (ef.empty()) ef = {0.0, 0.0, 0.0};  // the default (tinygltf leaves it empty on a default Material)
  if (ef.size() != 3) fail(ptr + "/emissiveFactor", "emissiveFactor must have 3 numbers");
  const double strength = number(ext + "/KHR_materials_emissive_strength/emissiveStrength", 1.0);
  if (!(strength >= 0.0))
    fail(ext + "/KHR_materials_emissive_strength/emissiveStrength", "emissiveStrength must be >= 0");
  Rgb emissive(float(ef[0] * strength), float(ef[1] * strength), float(ef[2] * strength));
  for (int c = 0; c < 3; ++c)
    if (!(ef[c] >= 0.0 && ef[c] <= 1.0))
      fail(ptr + "/emissiveFactor", fmt::format("emissiveFactor must be in [0, 1], got {}", ef[c]));
  if (g.emissiveTexture.index >= 0 && maxComponent(emissive) > 0.0f) {
    e.map = texture(g.emissiveTexture.index, g.emissiveTexture.texCoord, ptr + "/emissiveTexture", true);
    e.map.scale = emissive;
  }
  if (maxComponent(emissive) > 0.0f) e.radiance = emissive;
  e.twoSided = g.doubleSided;

  const int i = static_cast<int>(mDesc.materials.size());
  mDesc.materials.push_back(std::move(m));
  mEmission.push_back(e);
  return i;
}

TextureDesc GltfReader::texture(int index, int texCoord, const std::string& ptr, bool color) {
  if (index < 0 || static_cast<size_t>(index) >= mModel.textures.size())
    fail(ptr + "/index",
         fmt::format("texture {} does not exist (the file has {})", index, mModel.textures.size()));
  const tg::Texture& t = mModel.textures[index];
  const std::string tptr = "/textures/" + std::to_string(index);
  if (t.source < 0 || static_cast<size_t>(t.source) >= mModel.images.size())
    fail(tptr, fmt::format("texture {} has no image radray can read (webp and basisu sources are not read)",
                           index));
  TextureDesc d;
  d.loc = at(ptr);
  d.path = imagePath(t.source);
  d.encoding = color ? TextureEncoding::Srgb : TextureEncoding::Linear;
  d.vDown = true;  // glTF's (0, 0) is the image's top-left corner
  int coord = texCoord;
  if (t.sampler >= 0 && static_cast<size_t>(t.sampler) < mModel.samplers.size()) {
    const tg::Sampler& s = mModel.samplers[t.sampler];
    if (s.wrapS == TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE) d.wrap = TextureWrap::Clamp;
    if (s.wrapS != s.wrapT)
      warnOnce("wrapST", "/samplers/" + std::to_string(t.sampler),
               "different wrapS and wrapT: wrapS is used in both directions");
    if (s.wrapS == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT || s.wrapT == TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT)
      warnOnce("mirrored", "/samplers/" + std::to_string(t.sampler),
               "MIRRORED_REPEAT is approximated by REPEAT");
  }
  const std::string xf = ptr + "/extensions/KHR_texture_transform";
  if (json(xf)) {
    const std::vector<double> offset = numbers(xf + "/offset", 2, {0, 0});
    const std::vector<double> scale = numbers(xf + "/scale", 2, {1, 1});
    const double rotation = number(xf + "/rotation", 0.0);
    d.uvScale = Vec2(float(scale[0]), float(scale[1]));
    d.uvOffset = Vec2(float(offset[0]), float(offset[1]));
    d.uvRotation = float(rotation);
    if (const Json* tc = json(xf + "/texCoord"); tc && tc->is_number_integer()) coord = tc->get<int>();
  }
  if (coord != 0)
    warnOnce("texCoord", ptr, "only TEXCOORD_0 is read: texCoord " + std::to_string(coord) + " uses set 0");
  return d;
}

std::string GltfReader::imagePath(int index) {
  const tg::Image& img = mModel.images[index];
  const std::string ptr = "/images/" + std::to_string(index);
  auto it = mImageBytes.find(index);
  if (it == mImageBytes.end()) {
    if (img.uri.empty()) fail(ptr, "image has neither a uri nor embedded data");
    return (fs::path(mPath).parent_path() / percentDecode(img.uri)).string();
  }
  auto cached = mImagePaths.find(index);
  if (cached != mImagePaths.end()) return cached->second;
  const std::vector<unsigned char>& bytes = it->second;
  const std::string ext = imageExtension(img.mimeType, bytes);
  if (ext.empty()) fail(ptr, "embedded image is neither PNG nor JPEG (glTF's two image types)");
  const fs::path dir = fs::temp_directory_path() / "radray-gltf-images";
  const fs::path file = dir / fmt::format("{:016x}{}", fnv1a(bytes.data(), bytes.size()), ext);
  std::error_code ec;
  if (!fs::exists(file, ec) || fs::file_size(file, ec) != bytes.size()) {
    fs::create_directories(dir, ec);
    // Written under a temporary name and renamed: a reader never sees half a file.
    AtomicFile tmp(file);
    {
      std::ofstream out(tmp.path(), std::ios::binary);
      out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
      if (!out)
        throw SceneError(at(ptr), "cannot write the embedded image to its cache file " + file.string());
    }
    if (!tmp.commit(ec))
      throw SceneError(at(ptr), "cannot write the embedded image to its cache file " + file.string());
  }
  mImagePaths[index] = file.string();
  return file.string();
}

GltfReader::MetalRough GltfReader::bakeMetallicRoughness(const TextureDesc& src, const std::string& ptr) {
  MetalRough out;
  const std::string key = src.path;
  auto it = mBaked.find(key);
  if (it != mBaked.end()) return it->second;
  int w = 0, h = 0;
  std::vector<float> g, b;
  if (!readChannels(src.path, w, h, g, b)) {
    warn(ptr, "cannot read metallicRoughnessTexture '" + src.path + "': the factors are used");
    out.meanMetallic = 1.0;
    mBaked[key] = out;
    return out;
  }
  std::vector<float> alpha(g.size());
  double sa = 0.0, sm = 0.0;
  for (size_t i = 0; i < g.size(); ++i) {
    alpha[i] = g[i] * g[i];
    sa += alpha[i];
    sm += b[i];
  }
  out.meanAlpha = g.empty() ? 1.0 : sa / double(g.size());
  out.meanMetallic = g.empty() ? 1.0 : sm / double(g.size());
  const fs::path dir = fs::temp_directory_path() / "radray-gltf-images";
  const fs::path file =
      dir / fmt::format("{:016x}-{}x{}-alpha.exr", fnv1a(alpha.data(), alpha.size() * sizeof(float)), w, h);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::exists(file, ec) && !writeFloatExr(file.string(), w, h, alpha)) {
    warn(ptr, "cannot write the roughness map's cache file: the factors are used");
    mBaked[key] = out;
    return out;
  }
  out.roughness = src;
  out.roughness.path = file.string();
  out.roughness.encoding = TextureEncoding::Linear;
  mBaked[key] = out;
  return out;
}

}  // namespace radray::gltf
