// SceneBuilder: a scene from the caller's arrays and values instead of a file, checked
// exactly as the loaders check theirs. Session::build(builder) renders it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "radray/session.h"

namespace radray {

using Rgb3 = std::array<float, 3>;
using Vec3d = std::array<double, 3>;
/// Row-major affine 4x4 (last row 0 0 0 1), as in the scene files.
using Matrix4 = std::array<double, 16>;
inline constexpr Matrix4 kIdentity4{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

enum class TextureWrapMode { Repeat, Clamp };
enum class TextureEncodingMode { Auto, Linear, Srgb };

/// A texture map (docs/materials.md): an image file looked up at the surface's (u, v).
struct TextureSpec {
  std::string path;  ///< empty: no map
  Rgb3 scale{1.0f, 1.0f, 1.0f};
  TextureEncodingMode encoding = TextureEncodingMode::Auto;
  TextureWrapMode wrap = TextureWrapMode::Repeat;
  bool vDown = false;
  std::array<float, 2> uvScale{1.0f, 1.0f};
  std::array<float, 2> uvOffset{0.0f, 0.0f};
  float uvRotation = 0.0f;  ///< radians
};

enum class SpecularLobe { BlinnPhong, CookTorrance, TorranceSparrow };
enum class PhongNormalization { Raw, Energy };
enum class Microfacet { Beckmann, GGX };
enum class Fresnel { None, Schlick, Conductor };
enum class GlassKind { None, Dielectric, Thin };

/// One material of the shared model (docs/materials.md); every field as in the JSON format.
struct MaterialSpec {
  std::string name;           ///< unique; shapes name it
  Rgb3 kd{0.0f, 0.0f, 0.0f};  ///< Lambertian albedo
  float nd = 1.0f;            ///< Lambert exponent (non-physical unless 1)
  Rgb3 ks{0.0f, 0.0f, 0.0f};  ///< specular reflectance
  float ns = 0.0f;            ///< Blinn-Phong exponent
  PhongNormalization phong = PhongNormalization::Raw;
  Rgb3 kr{0.0f, 0.0f, 0.0f};  ///< perfect mirror reflectance
  float metalTint = 0.0f;     ///< 0: highlights the lamp's colour; 1: kd's
  bool twoSided = true;
  SpecularLobe model = SpecularLobe::BlinnPhong;
  Microfacet distribution = Microfacet::GGX;
  float roughness = 0.1f;  ///< microfacet alpha in (0, 1]
  Fresnel fresnel = Fresnel::None;
  Rgb3 eta{1.0f, 1.0f, 1.0f};    ///< conductor IOR, real part
  Rgb3 k{0.0f, 0.0f, 0.0f};      ///< conductor IOR, imaginary part
  std::string metal;             ///< conductor by chemical symbol ("Au", "Cu"): sets eta, k
  Rgb3 f0{0.04f, 0.04f, 0.04f};  ///< Schlick reflectance at normal incidence
  TextureSpec kdMap, ksMap, nsMap, roughnessMap, bumpMap;
  float bumpScale = 0.0f;  ///< metres per unit of the height map
  GlassKind glass = GlassKind::None;
  float ior = 1.5f;
  Rgb3 glassReflect{1.0f, 1.0f, 1.0f};
  Rgb3 glassTransmit{1.0f, 1.0f, 1.0f};
  std::string reflectionMap;  ///< lat-long image mirrors read instead of tracing
};

/// How a shape is placed and what it is made of.
struct ShapeSpec {
  std::string material;  ///< a material's name; empty: the default grey
  Matrix4 toWorld = kIdentity4;
  std::optional<Rgb3> emission;  ///< area lamp: radiance W/(m^2 sr) of the front side
  bool emitTwoSided = false;
  bool flipNormals = false;
  std::optional<ShadingMode> shading;  ///< unset: the scene's
};

enum class LampKind { Point, Directional, Spot };
enum class SpotProfile { Smooth, Linear };

/// A lamp with no extent (extended lamps are emissive shapes).
struct LampSpec {
  LampKind kind = LampKind::Point;
  Vec3d position{0.0, 0.0, 0.0};      ///< point, spot
  Vec3d direction{0.0, -1.0, 0.0};    ///< directional, spot: the way light travels (normalised here)
  Rgb3 intensity{0.0f, 0.0f, 0.0f};   ///< point, spot: W/sr
  Rgb3 irradiance{0.0f, 0.0f, 0.0f};  ///< directional: W/m^2 facing the light
  double cutoffDeg = 30.0;            ///< spot: half-angle of the cone
  std::optional<double> falloffDeg;   ///< spot: full intensity inside; unset: 0.75 cutoff
  SpotProfile profile = SpotProfile::Smooth;
};

enum class EnvironmentKind { None, Gradient, Map };
/// The light at infinity (adds to the ambient).
struct EnvironmentSpec {
  EnvironmentKind kind = EnvironmentKind::None;
  Rgb3 sky{0.0f, 0.0f, 0.0f};     ///< gradient: radiance straight up
  Rgb3 ground{0.0f, 0.0f, 0.0f};  ///< gradient: radiance straight down
  Vec3d up{0.0, 1.0, 0.0};
  std::string path;              ///< map: lat-long image file
  float scale = 1.0f;            ///< map: multiplies its pixels
  Matrix4 toWorld = kIdentity4;  ///< map: rotation
};

enum class PixelFilter { Box, Tent, Gaussian };

/// A scene in memory. Each add checks what it can at once (an unknown material, arrays
/// of the wrong length) and throws SceneError naming the object; Session::build then
/// validates the whole scene as the loaders do. Errors' location is "builder".
class SceneBuilder {
 public:
  explicit SceneBuilder(std::string name = "builder");
  SceneBuilder(const SceneBuilder&);
  SceneBuilder(SceneBuilder&&) noexcept;
  SceneBuilder& operator=(SceneBuilder&&) noexcept;
  ~SceneBuilder();

  SceneBuilder& addMaterial(const MaterialSpec& material);
  /// A triangle mesh from arrays: `vertexCount` xyz positions, `triangleCount` index
  /// triples (counter-clockwise seen from the front), optional unit normals (xyz per
  /// vertex) and uvs (uv per vertex); null for none. The arrays are copied.
  SceneBuilder& addMesh(const std::string& id, const float* positions, size_t vertexCount,
                        const uint32_t* indices, size_t triangleCount, const ShapeSpec& shape,
                        const float* normals = nullptr, const float* uvs = nullptr);
  SceneBuilder& addMesh(const std::string& id, const std::vector<float>& positions,
                        const std::vector<uint32_t>& indices, const ShapeSpec& shape,
                        const std::vector<float>& normals = {}, const std::vector<float>& uvs = {});
  /// The analytic shapes, tessellated as the loaders do: rectangle [-1,1]^2 in z = 0
  /// (normal +z), box [-1,1]^3, disk of radius 1 in z = 0, unit sphere; then toWorld.
  SceneBuilder& addRectangle(const std::string& id, const ShapeSpec& shape);
  SceneBuilder& addBox(const std::string& id, const ShapeSpec& shape);
  SceneBuilder& addDisk(const std::string& id, const ShapeSpec& shape);
  SceneBuilder& addSphere(const std::string& id, const ShapeSpec& shape);
  SceneBuilder& addLamp(const LampSpec& lamp);
  SceneBuilder& setCamera(const CameraSpec& camera);
  SceneBuilder& setFilm(int width, int height, PixelFilter filter = PixelFilter::Tent,
                        std::optional<double> filterRadius = std::nullopt);
  /// render settings: samples per pixel, seed, mirror depth, ambient radiance, method.
  SceneBuilder& setSpp(int spp);
  SceneBuilder& setSeed(uint64_t seed);
  SceneBuilder& setMirrorDepth(int depth);
  /// The path tracer's most bounces (unset: unlimited, Russian roulette ends paths) and
  /// the bounces before Russian roulette starts (>= 1).
  SceneBuilder& setPathDepth(std::optional<int> bounces);
  SceneBuilder& setRouletteDepth(int bounces);
  SceneBuilder& setAmbient(const Rgb3& radiance);
  SceneBuilder& setMethod(RenderMethod method);
  SceneBuilder& setEnvironment(const EnvironmentSpec& environment);

  /// Checks the scene as the loaders do; throws SceneError naming the object.
  void validate() const;
  size_t shapeCount() const;

  struct Impl;
  const Impl& impl() const { return *mImpl; }

 private:
  std::unique_ptr<Impl> mImpl;
};

}  // namespace radray
