// TextureStore: texture maps through one OIIO TextureSystem (image I/O lives in core only).
#include "core/texture.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/texture.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <map>
#include <vector>

namespace radray {

namespace {

/// A fresh folder for converted textures: the system's temporary folder, unique per
/// process and store.
std::filesystem::path makeTempFolder() {
  static std::atomic<uint64_t> counter{0};
  const auto base = std::filesystem::temp_directory_path();
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const auto dir = base / ("radray-tex-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::error_code ec;
    if (std::filesystem::create_directory(dir, ec)) return dir;
  }
  throw Error("cannot create a temporary folder for textures under " + base.string());
}

bool isIntegerFormat(const OIIO::TypeDesc& t) {
  return t.basetype == OIIO::TypeDesc::UINT8 || t.basetype == OIIO::TypeDesc::INT8 ||
         t.basetype == OIIO::TypeDesc::UINT16 || t.basetype == OIIO::TypeDesc::INT16;
}

/// The file's own colour space says linear.
bool saysLinear(const OIIO::ImageSpec& spec) {
  const std::string cs = OIIO::Strutil::lower(spec.get_string_attribute("oiio:ColorSpace"));
  return cs == "linear" || cs == "scene_linear" || cs == "lin_srgb" || cs == "raw";
}

}  // namespace

struct TextureStore::Impl {
  struct Entry {
    OIIO::ustring file;  // what the TextureSystem reads (the original or the converted copy)
    OIIO::TextureSystem::TextureHandle* handle = nullptr;
    Rgb scale{1.0f};
    Rgb mean{0.0f};  // unscaled
    int channels = 0;
    TextureWrap wrap = TextureWrap::Repeat;
    bool vDown = false;
    glm::mat2 uvMatrix{1.0f};  // R(rotation) * diag(uvScale)
    Vec2 uvOffset{0.0f};
  };
  OIIO::TextureSystem* ts = nullptr;
  std::filesystem::path tempFolder;  // empty until a conversion needs it
  std::vector<Entry> entries;
  std::map<std::pair<std::string, bool>, size_t> byFile;  // (path, sRGB-decoded) -> first entry

  /// The texture system, made with the first map (a scene without maps never has one).
  OIIO::TextureSystem& system() {
    if (ts == nullptr) {
      ts = OIIO::TextureSystem::create(/*shared=*/false);
      ts->attribute("automip", 1);  // MIP levels for plain (untiled, single-level) images
      ts->attribute("autotile", 64);
      ts->attribute("gray_to_rgb", 1);  // a grey map reads the same in all three channels
      ts->attribute("max_memory_MB", 512.0f);
    }
    return *ts;
  }
  ~Impl() {
    if (ts != nullptr) OIIO::TextureSystem::destroy(ts);
    if (!tempFolder.empty()) {
      std::error_code ec;
      std::filesystem::remove_all(tempFolder, ec);
    }
  }
};

TextureStore::TextureStore() : mImpl(std::make_unique<Impl>()) {}
TextureStore::~TextureStore() = default;

size_t TextureStore::size() const { return mImpl->entries.size(); }

int TextureStore::add(const TextureDesc& desc, TextureUse use, const std::string& who) {
  Impl& im = *mImpl;
  const auto fail = [&](const std::string& why) {
    throw SceneError(desc.loc, who + ": cannot read texture '" + desc.path + "': " + why, desc.path);
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(desc.path, ec)) fail("no such file");

  OIIO::ImageBuf src(desc.path);
  if (!src.init_spec(desc.path, 0, 0)) fail(src.geterror().empty() ? "unknown error" : src.geterror());
  const OIIO::ImageSpec spec = src.spec();
  if (spec.width < 1 || spec.height < 1 || spec.nchannels < 1) fail("it has no pixels");
  const bool srgb = desc.encoding == TextureEncoding::Srgb ||
                    (desc.encoding == TextureEncoding::Auto && use == TextureUse::Color &&
                     isIntegerFormat(spec.format) && !saysLinear(spec));

  Impl::Entry e;
  e.scale = desc.scale;
  e.wrap = desc.wrap;
  e.vDown = desc.vDown;
  {
    const float c = std::cos(desc.uvRotation), sn = std::sin(desc.uvRotation);
    e.uvMatrix = glm::mat2(c, -sn, sn, c) * glm::mat2(desc.uvScale.x, 0.0f, 0.0f, desc.uvScale.y);
    e.uvOffset = desc.uvOffset;
  }
  e.channels = spec.nchannels;
  const auto key = std::make_pair(desc.path, srgb);
  if (const auto it = im.byFile.find(key); it != im.byFile.end()) {
    const Impl::Entry& prev = im.entries[it->second];
    e.file = prev.file;
    e.handle = prev.handle;
    e.mean = prev.mean;
  } else {
    if (!src.read(0, 0, /*force=*/true, OIIO::TypeDesc::FLOAT)) fail(src.geterror());
    OIIO::ImageBuf lin;
    const OIIO::ImageBuf* pixels = &src;
    if (srgb) {
      // Decode before any filtering, so MIP levels and the mean average linear values.
      // OIIO's colorconvert leaves an alpha channel as stored.
      if (!OIIO::ImageBufAlgo::colorconvert(lin, src, "sRGB", "linear", /*unpremult=*/false))
        fail("sRGB decoding failed: " + lin.geterror());
      if (im.tempFolder.empty()) im.tempFolder = makeTempFolder();
      const auto out = im.tempFolder / (std::to_string(im.entries.size()) + ".exr");
      OIIO::ImageSpec config(spec.width, spec.height, spec.nchannels, OIIO::TypeDesc::FLOAT);
      config.tile_width = config.tile_height = 64;
      if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, lin, out.string(), config))
        fail("cannot build its MIP map: " + OIIO::geterror());
      pixels = &lin;
      e.file = OIIO::ustring(out.string());
    } else {
      e.file = OIIO::ustring(desc.path);
    }
    const OIIO::ImageBufAlgo::PixelStats stats = OIIO::ImageBufAlgo::computePixelStats(*pixels);
    for (int c = 0; c < 3; ++c) {
      const int sc = spec.nchannels >= 3 ? c : 0;
      e.mean[c] = sc < static_cast<int>(stats.avg.size()) ? static_cast<float>(stats.avg[sc]) : 0.0f;
      if (!std::isfinite(e.mean[c])) fail("it has non-finite pixels");
    }
    e.handle = im.system().get_texture_handle(e.file);
    if (e.handle == nullptr) fail(im.ts->geterror());
    int res[2] = {0, 0};
    if (!im.ts->get_texture_info(e.handle, nullptr, 0, OIIO::ustring("resolution"),
                                 OIIO::TypeDesc(OIIO::TypeDesc::INT, 2), res))
      fail(im.ts->geterror());
    im.byFile.emplace(key, im.entries.size());
  }
  im.entries.push_back(e);
  return static_cast<int>(im.entries.size() - 1);
}

TextureSample TextureStore::lookup(int id, Vec2 uv, Vec2 duvdx, Vec2 duvdy, bool wantDerivative) const {
  const Impl::Entry& e = mImpl->entries[static_cast<size_t>(id)];
  uv = e.uvMatrix * uv + e.uvOffset;
  duvdx = e.uvMatrix * duvdx;
  duvdy = e.uvMatrix * duvdy;
  OIIO::TextureOpt opt;
  const auto wrap =
      e.wrap == TextureWrap::Clamp ? OIIO::TextureOpt::WrapClamp : OIIO::TextureOpt::WrapPeriodic;
  opt.swrap = opt.twrap = wrap;
  // Bilinear within a MIP level (texel centres read exactly); bicubic where derivatives
  // are wanted (bump maps), so the perturbed normal is continuous across texels.
  opt.interpmode = wantDerivative ? OIIO::TextureOpt::InterpSmartBicubic : OIIO::TextureOpt::InterpBilinear;
  // (u, v) -> OIIO's (s, t): t runs down the image, v up (unless vDown).
  const float t = e.vDown ? uv.y : 1.0f - uv.y, tSign = e.vDown ? 1.0f : -1.0f;
  float result[3] = {0.0f, 0.0f, 0.0f}, ds[3] = {0.0f, 0.0f, 0.0f}, dt[3] = {0.0f, 0.0f, 0.0f};
  const bool ok = mImpl->ts->texture(e.handle, mImpl->ts->get_perthread_info(), opt, uv.x, t, duvdx.x,
                                     tSign * duvdx.y, duvdy.x, tSign * duvdy.y, 3, result,
                                     wantDerivative ? ds : nullptr, wantDerivative ? dt : nullptr);
  TextureSample out;
  if (!ok) return out;  // registered files were checked by add(); a lost file reads black
  for (int c = 0; c < 3; ++c) out.value[c] = std::isfinite(result[c]) ? e.scale[c] * result[c] : 0.0f;
  if (wantDerivative) {
    out.dFirst = e.scale.x * (glm::transpose(e.uvMatrix) * Vec2(ds[0], tSign * dt[0]));  // chain rule
    if (!isFinite(Vec3(out.dFirst, 0.0f))) out.dFirst = Vec2(0.0f);
  }
  return out;
}

Rgb TextureStore::mean(int id) const {
  const Impl::Entry& e = mImpl->entries[static_cast<size_t>(id)];
  return e.scale * e.mean;
}

std::vector<std::string> TextureStore::files() const {
  std::vector<std::string> out;
  for (const auto& [key, index] : mImpl->byFile) {
    (void)index;
    if (std::find(out.begin(), out.end(), key.first) == out.end()) out.push_back(key.first);
  }
  return out;
}

int TextureStore::channels(int id) const { return mImpl->entries[static_cast<size_t>(id)].channels; }

}  // namespace radray
