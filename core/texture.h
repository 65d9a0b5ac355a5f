// Texture maps at run time: one OpenImageIO TextureSystem (hidden here, so no OIIO type
// leaks out of core), filtered and mip-mapped lookups by (u, v) over a footprint.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/math.h"
#include "core/scene_desc.h"

namespace radray {

/// What a map holds: colour (sRGB-decoded when TextureEncoding::Auto finds an 8- or 16-bit
/// file) or data (heights, exponents, roughness: read as stored, normalised to [0, 1]).
enum class TextureUse { Color, Data };

/// One result of TextureStore::lookup.
struct TextureSample {
  Rgb value{0.0f};    ///< scale * filtered texture (grey maps: the grey in all three)
  Vec2 dFirst{0.0f};  ///< derivative of scale.x * the first channel w.r.t. (u, v)
};

/// Owns one OIIO::TextureSystem (not the process-wide shared one) and the textures a
/// prepared scene uses. Lookups are thread-safe: each thread uses its own OIIO per-thread
/// record and resolved texture handles. Immutable after the last add().
class TextureStore {
 public:
  TextureStore();
  ~TextureStore();
  TextureStore(const TextureStore&) = delete;
  TextureStore& operator=(const TextureStore&) = delete;

  /// Registers the map `desc` for `use` and returns its id. 8-/16-bit colour maps are
  /// converted sRGB -> linear by OIIO (ImageBufAlgo::colorconvert) into a tiled,
  /// MIP-mapped float copy (ImageBufAlgo::make_texture) in a private temporary folder
  /// removed with the store, so MIP levels average linear values; other files are read
  /// in place (the TextureSystem builds their MIP levels: automip). The same file with
  /// the same use is registered once. Throws SceneError at desc.loc naming `who` when
  /// the file cannot be read.
  int add(const TextureDesc& desc, TextureUse use, const std::string& who);

  /// Filtered lookup of map `id` at (u, v). `duvdx`, `duvdy`: the change of (u, v) across
  /// one pixel along two directions (the footprint ellipse's axes); OIIO's anisotropic
  /// MIP-map filter averages over it, bilinear within a level. With `wantDerivative`,
  /// dFirst holds the derivative of the filtered first channel, and the lookup is
  /// bicubic (OIIO's smart bicubic) so that derivative is continuous.
  TextureSample lookup(int id, Vec2 uv, Vec2 duvdx, Vec2 duvdy, bool wantDerivative = false) const;
  /// scale * the mean of the image's (linear) pixels.
  Rgb mean(int id) const;
  /// Channels of the file (1 grey, 3 RGB, 4 RGBA...).
  int channels(int id) const;
  size_t size() const;
  /// The image files of every registered map, as given (not the converted copies),
  /// each once, sorted: what a cached result built from them depends on.
  std::vector<std::string> files() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> mImpl;
};

}  // namespace radray
