// SceneDesc: a parsed scene, before anything is built from it. Every entity keeps
// the file:line:column it came from, so later stages can report errors against it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/math.h"
#include "core/tri_mesh.h"
#include "radray/error.h"

namespace radray {

/// A non-fatal finding of a loader (an unused key, an unmapped feature).
struct Diagnostic {
  SourceLoc loc;
  std::string message;
};

enum class CameraType { Perspective, Orthographic };
/// Which image extent `fovDeg` spans (Mitsuba's fov_axis).
enum class FovAxis { X, Y, Diagonal, Smaller, Larger };

/// Camera space (Mitsuba's): +z looks forward, +y is up, +x points to the image's left.
struct CameraDesc {
  SourceLoc loc;
  CameraType type = CameraType::Perspective;
  DMat4 toWorld{1.0};
  double fovDeg = 39.3077;  ///< perspective: full field of view, degrees
  FovAxis fovAxis = FovAxis::X;
  double orthoHeight = 2.0;  ///< orthographic: visible height in world units
  double nearClip = 0.0;     ///< world units; 0 = start at the eye
};

/// The text's shading models: flat (one geometric normal per polygon), Gouraud
/// (lighting computed at the vertices from averaged vertex normals, interpolated) and
/// Phong (normals interpolated, lighting per pixel). Default: Phong where the mesh has
/// vertex normals, flat where it has none.
enum class ShadingModel { Default, Flat, Gouraud, Phong };

enum class FilterType { Box, Tent, Gaussian };

struct FilmDesc {
  SourceLoc loc;
  int width = 512;
  int height = 512;
  FilterType filter = FilterType::Tent;
  double filterRadius = 1.0;  ///< support radius in pixels (box 0.5, tent 1; gaussian: sigma = radius / 4)
};

struct RenderSettings {
  SourceLoc loc;
  int spp = 16;  ///< samples per pixel
  /// Whitted, the hybrid and the radiosity display: the longest chain of perfect-mirror
  /// reflections a camera ray follows (JSON `max_depth`).
  int mirrorDepth = 8;
  /// The path tracer's longest path in bounces (scattering events, mirror or not; 0 shows
  /// emitters and the background only). Unset: unlimited, Russian roulette alone ends
  /// paths (docs/path-tracer.md). JSON `path_depth`; Mitsuba's `max_depth` k is k - 1.
  std::optional<int> pathDepth;
  /// The path tracer's bounces before Russian roulette starts (>= 1; JSON `rr_depth`,
  /// Mitsuba's `rr_depth`, whose default is 5).
  int rrDepth = 3;
  Rgb ambient{0.0f};  ///< the text's constant ambient light, radiance W/(m^2 sr)
  uint64_t seed = 0;
  std::string method;                            ///< empty = the program's default
  ShadingModel shading = ShadingModel::Default;  ///< for every shape that names none
};

/// The light at infinity besides RenderSettings::ambient (they add): none, a sky/ground
/// gradient, or a lat-long (equirectangular) environment image. docs/materials.md.
enum class EnvironmentType { None, Gradient, Map };

/// A lat-long RGB image, linear, rows top (+up) to bottom; pixels radiance W/(m^2 sr)
/// before EnvironmentDesc::scale. Loaded by loadEnvironmentImage (OIIO, core only).
struct EnvironmentImage {
  std::string path;
  int width = 0;
  int height = 0;
  std::vector<float> rgb;  ///< width * height * 3, row-major
};

/// Reads an image (EXR, HDR, any format OIIO reads) as linear RGB (grey repeated, alpha
/// dropped). Throws SceneError at `loc` when it cannot.
std::shared_ptr<const EnvironmentImage> loadEnvironmentImage(const std::string& path, const SourceLoc& loc);

struct EnvironmentDesc {
  SourceLoc loc;
  EnvironmentType type = EnvironmentType::None;
  // Gradient: L(d) = ground + (sky - ground) (1 + d.up) / 2, radiance W/(m^2 sr) (sky
  // straight up, ground straight down, their mean at the horizon).
  Rgb sky{0.0f};
  Rgb ground{0.0f};
  DVec3 up{0.0, 1.0, 0.0};
  // Map: Mitsuba's envmap convention in the map's own frame (toWorld maps it to the
  // world): u = atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi, d pointing to the sky.
  std::shared_ptr<const EnvironmentImage> image;
  float scale = 1.0f;  ///< multiplies the image's pixels
  DMat4 toWorld{1.0};  ///< rotation of the map (its +y is the map's zenith)
};

/// How the Blinn-Phong lobe is scaled: the text's raw k_s (N.H)^n_s, or normalised by the
/// usual (n_s + 8) / (8 pi) factor, whose directional albedo is about k_s (measured up to
/// 7.5% above it at normal incidence; docs/materials.md).
enum class PhongNorm { Raw, Energy };

/// The lobe k_s drives: the text's Blinn-Phong (see PhongNorm), or a microfacet BRDF
/// f = k_s F D G / (4 cos_i cos_o): Cook-Torrance with the V-cavity masking term of
/// Torrance-Sparrow / Cook-Torrance (G = min(1, 2 NH NV / VH, 2 NH NL / VH)), or
/// Torrance-Sparrow in the modern (pbrt) sense with Smith's height-correlated G.
enum class SpecularModel { BlinnPhong, CookTorrance, TorranceSparrow };
/// The microfacet normal distribution D (roughness alpha: Beckmann's RMS slope, GGX's alpha).
enum class MicrofacetDistribution { Beckmann, GGX };
/// Fresnel factor of the microfacet lobe and of the mirror k_r: none (F = 1), Schlick's
/// approximation with f0, or the exact conductor Fresnel with complex IOR eta + i k.
enum class FresnelModel { None, Schlick, Conductor };

/// Glass (docs/materials.md "Glass"): none, a smooth dielectric interface (refraction
/// by Snell's law with the exact unpolarised Fresnel reflectance, total internal
/// reflection past the critical angle), or a thin dielectric: a window pane of
/// negligible thickness whose two faces' interreflections are summed (reflectance
/// R' = R + T^2 R / (1 - R^2), T = 1 - R) and whose transmitted light goes straight
/// through, undeviated. Both are delta lobes only: a glass material has no kd, ks, kr.
enum class GlassType { None, Dielectric, Thin };

/// How a texture's stored values become linear values: Auto decodes sRGB for colour maps
/// (kd, ks) stored as 8- or 16-bit integers (PNG, JPEG, ...) unless the file says it is
/// linear, and reads everything else (float images, ns / roughness / height maps) as is.
enum class TextureEncoding { Auto, Linear, Srgb };
/// What a lookup outside [0, 1]^2 reads: the image repeated (tiling) or its edge.
enum class TextureWrap { Repeat, Clamp };

/// A texture map (docs/materials.md): an image file (any format OIIO reads), looked up at
/// the surface's (u, v) -- u to the image's right, v up (v = 1 is the image's top row) --
/// filtered and mip-mapped by OIIO's TextureSystem, times `scale`.
struct TextureDesc {
  std::string path;  ///< the file (resolved against the scene file); empty = no map
  SourceLoc loc;
  Rgb scale{1.0f};  ///< multiplies the looked-up value (grey maps: its first channel)
  TextureEncoding encoding = TextureEncoding::Auto;
  TextureWrap wrap = TextureWrap::Repeat;
  bool vDown = false;  ///< v runs down the image (row 0 at v = 0): Mitsuba's bitmap
  Vec2 uvScale{1.0f};  ///< the map is read at uv * uvScale (> 1 tiles it with wrap Repeat)
  /// Then rotated and offset (glTF's KHR_texture_transform order): the map is read at
  /// uvOffset + R (uv * uvScale), R (u, v) = (c u + s v, -s u + c v), c, s = cos, sin of
  /// uvRotation (radians; counter-clockwise in a vDown image).
  Vec2 uvOffset{0.0f};
  float uvRotation = 0.0f;

  bool present() const { return !path.empty(); }
};

/// One material: the shared model every method reads (DESIGN.md section 3).
struct MaterialDesc {
  std::string name;
  SourceLoc loc;
  Rgb kd{0.0f};     ///< Lambertian albedo (BRDF kd / pi)
  Rgb ks{0.0f};     ///< Blinn-Phong specular reflectance
  float ns = 0.0f;  ///< Blinn-Phong exponent
  PhongNorm phongNorm = PhongNorm::Raw;
  Rgb kr{0.0f};            ///< perfect mirror reflectance
  float metalTint = 0.0f;  ///< 0: highlight takes the lamp's colour; 1: the object's (kd)
  bool twoSided = true;    ///< false: the back side is black (Mitsuba's default)
  float nd = 1.0f;         ///< the text's Lambert exponent k_d cos^n_d; != 1 is non-physical
                           ///< and applies to lamps' direct light only
  SpecularModel model = SpecularModel::BlinnPhong;
  MicrofacetDistribution distribution = MicrofacetDistribution::GGX;
  float roughness = 0.1f;  ///< microfacet alpha, in (0, 1]
  FresnelModel fresnel = FresnelModel::None;
  Rgb eta{1.0f};  ///< conductor: real part of the IOR per channel
  Rgb k{0.0f};    ///< conductor: imaginary part (extinction) per channel
  Rgb f0{0.04f};  ///< Schlick: reflectance at normal incidence
  // Maps (docs/materials.md "Texture, bump and reflection maps"). A map replaces the
  // constant it names by scale * texture(u, v); the shape needs texture coordinates.
  TextureDesc kdMap;         ///< Lambertian albedo (colour; sRGB-decoded when 8-bit)
  TextureDesc ksMap;         ///< specular colour (colour)
  TextureDesc nsMap;         ///< Blinn-Phong exponent: scale * first channel (data)
  TextureDesc roughnessMap;  ///< microfacet alpha: scale * first channel, clamped to [1e-3, 1]
  TextureDesc bumpMap;       ///< height: the surface moves bumpScale * h(u, v) m along its normal
  float bumpScale = 0.0f;    ///< metres of displacement per unit of the height map
  // Glass (GlassType). The outside is the side the shape's normals point to (a closed
  // mesh's outward normals): a ray arriving there enters the glass.
  GlassType glass = GlassType::None;
  float ior = 1.5f;         ///< glass: index of refraction inside over outside (> 0, != 1 to refract)
  Rgb glassReflect{1.0f};   ///< glass: tint of the Fresnel reflection (Mitsuba's specular_reflectance)
  Rgb glassTransmit{1.0f};  ///< glass: tint of the transmission (Mitsuba's specular_transmittance)
  /// Reflection map: mirror reflections (k_r) read this lat-long image by the reflected
  /// direction instead of tracing the reflected ray (the classic environment mapping);
  /// type None = trace. It does not light anything (the scene's environment does).
  EnvironmentDesc reflectionMap;

  bool hasMaps() const {
    return kdMap.present() || ksMap.present() || nsMap.present() || roughnessMap.present() ||
           bumpMap.present();
  }
};

/// A conductor's complex IOR (eta, k) at linear-sRGB primaries, by chemical symbol.
struct MetalIor {
  const char* name;
  Rgb eta;
  Rgb k;
};
/// The table (docs/materials.md gives the source); null when `name` is not in it.
const MetalIor* findMetal(const std::string& name);
/// Every name findMetal knows, sorted.
std::vector<std::string> metalNames();

enum class ShapeType { Mesh, Rectangle, Box, Disk, Sphere, HeightField };

struct ShapeDesc {
  std::string id;
  SourceLoc loc;
  ShapeType type = ShapeType::Mesh;
  DMat4 toWorld{1.0};
  int material = -1;            ///< index into SceneDesc::materials (-1: default grey)
  std::optional<Rgb> emission;  ///< area emitter radiance W/(m^2 sr), front side
  /// Emission map (docs/materials.md): the radiance at a point is emissionMap.scale *
  /// texture(u, v) (colour, sRGB-decoded when 8-bit); `emission` then holds the scale
  /// until prepareScene replaces it by the map's mean. The shape needs uvs.
  TextureDesc emissionMap;
  bool emitTwoSided = false;
  bool flipNormals = false;
  ShadingModel shading = ShadingModel::Default;  ///< overrides RenderSettings::shading
  std::shared_ptr<const TriMesh> mesh;           ///< object-space triangles (every type has one)
};

enum class LightType { Point, Directional, Spot };
/// A spot's profile between falloffDeg and cutoffDeg: Smooth = cubic Hermite in cos(theta)
/// (radray's default), Linear = linear in the angle (Mitsuba's spot; its beam_width).
enum class SpotFalloff { Smooth, Linear };

struct LightDesc {
  SourceLoc loc;
  LightType type = LightType::Point;
  DVec3 position{0.0};        ///< point, spot: world position
  DVec3 direction{0, -1, 0};  ///< directional, spot: direction light travels (unit)
  Rgb intensity{0.0f};        ///< point, spot: W/sr
  Rgb irradiance{0.0f};       ///< directional: W/m^2 on a surface facing the light
  double cutoffDeg = 30.0;    ///< spot: half-angle of the cone
  double falloffDeg = 25.0;   ///< spot: full intensity inside this half-angle
  SpotFalloff falloffCurve = SpotFalloff::Smooth;
};

struct SceneDesc {
  std::string path;  ///< the file the scene came from
  CameraDesc camera;
  FilmDesc film;
  RenderSettings render;
  std::vector<MaterialDesc> materials;
  std::vector<ShapeDesc> shapes;
  std::vector<LightDesc> lights;
  EnvironmentDesc environment;  ///< adds to render.ambient
  std::vector<Diagnostic> warnings;

  /// Index of the material named `name`, or -1.
  int findMaterial(const std::string& name) const;
};

/// Loads a scene by its extension: .json (radray's format), .xml (Mitsuba 3 subset) or
/// .pbrt (pbrt-v4, docs/pbrt.md).
/// Throws SceneError with the location of the first problem.
SceneDesc loadScene(const std::string& path);
SceneDesc loadJsonScene(const std::string& path);
/// Reads a views file for walkthroughs: {"views": [camera, ...]} (each in the scene
/// format's camera schema, starting from `base`) and/or {"path": {"eyes": [[x,y,z], ...],
/// "target": [x,y,z], "up": [0,1,0], "count": N}} (N cameras along the eyes' polyline,
/// all looking at the target).
std::vector<CameraDesc> loadJsonViews(const std::string& path, const CameraDesc& base);
SceneDesc loadMitsubaScene(const std::string& path);
/// A pbrt-v4 scene (docs/pbrt.md): what radray approximates becomes a warning.
SceneDesc loadPbrtScene(const std::string& path);

/// How loadMeshFile cuts an OBJ file into shapes.
enum class MeshFileParts {
  ByMesh,  ///< a shape per group and material (other formats: per mesh of the file)
  Whole,   ///< OBJ: one shape for the whole file, vertices shared across its groups
           ///< (Mitsuba's obj plugin); other formats: as ByMesh
};

/// One shape per mesh of the file (OBJ/MTL read by radray, materials through assimp;
/// PLY, STL, OFF, glTF via assimp), with its materials appended to `desc.materials` when
/// the file has them. Vertices are shared where the file shares them: an OBJ vertex is
/// one v/vt/vn index triple, PLY, OFF and glTF keep their vertex lists, and formats
/// without indices (STL) have equal corners (position and normal) welded. `loc` is where
/// the file was named, for errors.
std::vector<ShapeDesc> loadMeshFile(const std::string& path, const SourceLoc& loc, SceneDesc& desc,
                                    bool useFileMaterials, MeshFileParts parts = MeshFileParts::ByMesh);

/// Checks the invariants every loader must guarantee (finite values, albedo in range,
/// indices valid); throws SceneError naming the entity.
void validateScene(const SceneDesc& desc);
/// As above, and appends what is suspicious but not wrong (a material whose kd + ks + kr
/// exceeds 1 in a channel) to `warnings`.
void validateScene(const SceneDesc& desc, std::vector<Diagnostic>& warnings);

}  // namespace radray
