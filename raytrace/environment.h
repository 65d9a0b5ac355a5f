// The light at infinity, at run time: RenderSettings::ambient (uniform) plus the scene's
// EnvironmentDesc (a sky/ground gradient or a lat-long image). What escaping rays see.
#pragma once

#include <memory>
#include <vector>

#include "core/math.h"
#include "core/scene_desc.h"

namespace radray {

class Environment {
 public:
  Environment() = default;
  /// `ambient`: the uniform part, radiance W/(m^2 sr) from every direction.
  Environment(const EnvironmentDesc& desc, const Rgb& ambient);

  /// True when some direction sends light.
  bool emits() const { return mEmits; }
  /// True when the radiance depends on the direction (gradient or map).
  bool varies() const { return mType != EnvironmentType::None; }
  EnvironmentType type() const { return mType; }
  const Rgb& uniform() const { return mAmbient; }

  /// Radiance W/(m^2 sr) arriving along a ray that leaves the scene in world direction
  /// `dir` (unit or not): ambient + gradient(dir) or ambient + scale * map(dir), the map
  /// filtered bilinearly (wrapping in u, clamped in v).
  Rgb radiance(const Vec3& dir) const;

  /// The cosine-weighted mean radiance over the hemisphere around unit `n`, unshadowed:
  /// (1 / pi) integral L(w) max(0, n.w) dw, so that a Lambertian k_d receives
  /// k_d * ambientCos(n) (Whitted's ambient term). Uniform: the ambient exactly; gradient:
  /// exact, ground + (sky - ground) (1 + 2/3 n.up) / 2; map: its order-2 spherical-harmonic
  /// irradiance (Ramamoorthi and Hanrahan 2001, eq. 12-13), clamped at 0.
  Rgb ambientCos(const Vec3& n) const;

  /// Maps only: draws a direction with density proportional to the map's luminance
  /// times sin(theta) per pixel (piecewise constant), for next-event estimation.
  /// Returns false for other environments. `pdf` is per steradian.
  bool canSample() const { return mType == EnvironmentType::Map && mAll.total > 0.0; }
  bool sample(Vec2 u, Vec3& dir, float& pdf) const;
  /// Density per steradian with which sample() draws world direction `dir`.
  float pdf(const Vec3& dir) const;

  /// The sun of a map: its compact bright part, which the hybrid's ray pass lights
  /// diffuse surfaces with per pixel (sharp shadows through windows) while the solution
  /// keeps the rest of the sky. Texels of at least kSunThreshold of the brightest one's
  /// luminance are the sun when they cover at most kSunMaxSolidAngle sr and carry at
  /// least kSunMinShare of the map's light; otherwise the map has none.
  static constexpr float kSunThreshold = 0.05f;
  static constexpr double kSunMaxSolidAngle = 0.05;
  static constexpr double kSunMinShare = 0.25;
  bool hasSun() const { return mSun.total > 0.0; }
  /// The sun's part of radiance() (bilinear over the sun's texels; 0 without a sun).
  Rgb sunRadiance(const Vec3& dir) const;
  /// radiance() without the sun; with `sun`, also the sun's part there (one lookup for
  /// both: radiance() = the two summed).
  Rgb skyRadiance(const Vec3& dir, Rgb* sun = nullptr) const;
  /// Draws a direction toward the sun (over its texels and their neighbours, so that
  /// every direction sunRadiance() lights has a density); false without a sun.
  bool sampleSun(Vec2 u, Vec3& dir, float& pdf) const;
  float sunPdf(const Vec3& dir) const;
  /// The sun's unshadowed irradiance on a plane of unit normal `n`: n . M per channel,
  /// with M the sun's moment (the integral of sunRadiance(w) w over the sphere), clamped
  /// at 0. Exact while all of the sun is above the plane; 0 without a sun.
  Rgb sunIrradiance(const Vec3& n) const;
  /// The sun's share of the map's light (luminance times solid angle); 0 without one.
  double sunShare() const { return mSunShare; }

  /// Lat-long mapping in the map's frame (EnvironmentDesc): direction -> (u, v) in [0, 1)^2
  /// and back. Exposed for the tests.
  static Vec2 directionToUv(const Vec3& localDir);
  static Vec3 uvToDirection(Vec2 uv);

 private:
  Rgb texel(int x, int y) const;
  Vec3 toLocal(const Vec3& worldDir) const;

  EnvironmentType mType = EnvironmentType::None;
  Rgb mAmbient{0.0f};
  bool mEmits = false;
  Rgb mSky{0.0f}, mGround{0.0f};
  Vec3 mUp{0.0f, 1.0f, 0.0f};
  std::shared_ptr<const EnvironmentImage> mImage;
  float mScale = 1.0f;
  glm::mat3 mToWorld{1.0f}, mToLocal{1.0f};
  Rgb mSh[9];  ///< radiance SH coefficients of the map (world frame)
  /// Piecewise-constant sampling over pixels: weight = luminance * sin(theta) * (pixel's
  /// solid angle / sin(theta) = const), marginal over rows and conditional within rows.
  struct Table {
    std::vector<double> rowCdf;  ///< height + 1 entries, 0 .. 1
    std::vector<double> colCdf;  ///< height * (width + 1), each row 0 .. 1
    std::vector<float> weight;   ///< width * height
    double total = 0.0;          ///< sum of weight
    void build(int w, int h);    ///< the CDFs from `weight`
    bool sample(Vec2 u, int w, int h, Vec2& uv) const;
    float pdf(const Vec3& local, int w, int h) const;
  };
  bool sampleTable(const Table& t, Vec2 u, Vec3& dir, float& pdf) const;
  float pdfTable(const Table& t, const Vec3& dir) const;
  Table mAll;                     ///< the whole map: weight = luminance * sin(theta)
  Table mSun;                     ///< the sun's texels dilated by one (empty: no sun)
  std::vector<uint8_t> mSunMask;  ///< width * height: the sun's texels
  double mSunShare = 0.0;
  Vec3 mSunMoment[3];  ///< per channel, world frame (sunIrradiance)
  /// The map at `dir`, bilinear, times the scale; with `sun`, also its sun's texels alone.
  Rgb filtered(const Vec3& dir, Rgb* sun) const;
};

}  // namespace radray
