#include "raytrace/environment.h"

#include <algorithm>
#include <cmath>

namespace radray {

namespace {

constexpr float kTwoPi = 2.0f * kPi;

/// Real spherical harmonics up to l = 2 (Ramamoorthi and Hanrahan 2001, eq. 3).
void shBasis(const Vec3& d, float y[9]) {
  y[0] = 0.282095f;
  y[1] = 0.488603f * d.y;
  y[2] = 0.488603f * d.z;
  y[3] = 0.488603f * d.x;
  y[4] = 1.092548f * d.x * d.y;
  y[5] = 1.092548f * d.y * d.z;
  y[6] = 0.315392f * (3.0f * d.z * d.z - 1.0f);
  y[7] = 1.092548f * d.x * d.z;
  y[8] = 0.546274f * (d.x * d.x - d.y * d.y);
}

/// Index of the bin of `cdf` (ascending, cdf[0] = 0, cdf.back() = 1) holding u, and
/// u's position inside it.
size_t findBin(const double* cdf, size_t n, double u, double& t) {
  const double* it = std::upper_bound(cdf, cdf + n + 1, u);
  size_t i = static_cast<size_t>(std::max<std::ptrdiff_t>(0, (it - cdf) - 1));
  i = std::min(i, n - 1);
  while (i > 0 && cdf[i + 1] <= cdf[i]) --i;  // never a zero-weight bin
  const double w = cdf[i + 1] - cdf[i];
  t = w > 0.0 ? std::clamp((u - cdf[i]) / w, 0.0, 1.0) : 0.5;
  return i;
}

}  // namespace

Vec2 Environment::directionToUv(const Vec3& d) {
  float u = std::atan2(d.x, -d.z) / kTwoPi;
  u -= std::floor(u);
  if (u >= 1.0f) u = 0.0f;
  const float v = std::acos(glm::clamp(d.y, -1.0f, 1.0f)) / kPi;
  return Vec2(u, v);
}

Vec3 Environment::uvToDirection(Vec2 uv) {
  const float phi = kTwoPi * uv.x, theta = kPi * uv.y;
  const float s = std::sin(theta);
  return Vec3(s * std::sin(phi), std::cos(theta), -s * std::cos(phi));
}

Environment::Environment(const EnvironmentDesc& desc, const Rgb& ambient)
    : mType(desc.type), mAmbient(ambient) {
  for (Rgb& c : mSh) c = Rgb(0.0f);
  mEmits = maxComponent(ambient) > 0.0f;
  if (mType == EnvironmentType::Gradient) {
    mSky = desc.sky;
    mGround = desc.ground;
    const double ul = glm::length(desc.up);
    mUp = ul > 0.0 ? Vec3(desc.up / ul) : Vec3(0.0f, 1.0f, 0.0f);
    mEmits = mEmits || maxComponent(mSky) > 0.0f || maxComponent(mGround) > 0.0f;
  } else if (mType == EnvironmentType::Map) {
    mImage = desc.image;
    mScale = desc.scale;
    if (!mImage || mImage->width < 1 || mImage->height < 1) {
      mType = EnvironmentType::None;
      return;
    }
    mToWorld = glm::mat3(desc.toWorld);
    mToLocal = glm::inverse(mToWorld);
    const int w = mImage->width, h = mImage->height;
    const size_t n = static_cast<size_t>(w) * h;
    mAll.weight.resize(n);
    std::vector<float> lum(n);
    float maxLum = 0.0f;
    for (int y = 0; y < h; ++y) {
      const double st = std::sin(M_PI * (y + 0.5) / h);
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        lum[i] = std::max(0.0f, luminance(texel(x, y) * mScale));
        mAll.weight[i] = static_cast<float>(lum[i] * st);
        maxLum = std::max(maxLum, lum[i]);
      }
    }
    mAll.build(w, h);
    // The sun: texels of at least kSunThreshold of the brightest, if compact and bright.
    if (mAll.total > 0.0 && maxLum > 0.0f) {
      std::vector<uint8_t> mask(n, 0);
      double omega = 0.0, power = 0.0;
      for (int y = 0; y < h; ++y) {
        const double st = std::sin(M_PI * (y + 0.5) / h);
        for (int x = 0; x < w; ++x) {
          const size_t i = static_cast<size_t>(y) * w + x;
          if (!(lum[i] >= kSunThreshold * maxLum)) continue;
          mask[i] = 1;
          omega += (2.0 * M_PI / w) * (M_PI / h) * st;
          power += mAll.weight[i];
        }
      }
      if (omega <= kSunMaxSolidAngle && power >= kSunMinShare * mAll.total) {
        mSunMask = std::move(mask);
        mSunShare = power / mAll.total;
        // Sampling weights over the sun's texels and their neighbours: the largest sun
        // luminance within one texel (what the bilinear filter of the sun can reach there).
        mSun.weight.assign(n, 0.0f);
        for (int y = 0; y < h; ++y) {
          const double st = std::sin(M_PI * (y + 0.5) / h);
          for (int x = 0; x < w; ++x) {
            float m = 0.0f;
            for (int dy = -1; dy <= 1; ++dy)
              for (int dx = -1; dx <= 1; ++dx) {
                const int yy = std::clamp(y + dy, 0, h - 1), xx = ((x + dx) % w + w) % w;
                const size_t j = static_cast<size_t>(yy) * w + xx;
                if (mSunMask[j]) m = std::max(m, lum[j]);
              }
            mSun.weight[static_cast<size_t>(y) * w + x] = static_cast<float>(m * st);
          }
        }
        mSun.build(w, h);
        // The sun's moment: sunRadiance (bilinear) times direction over the dilated
        // texels, 4 x 4 points each with their exact solid angle.
        glm::dvec3 moment[3] = {};
        constexpr int kSub = 4;
        for (int y = 0; y < h; ++y)
          for (int x = 0; x < w; ++x) {
            if (!(mSun.weight[static_cast<size_t>(y) * w + x] > 0.0f)) continue;
            for (int sy = 0; sy < kSub; ++sy) {
              const double v0 = (y + double(sy) / kSub) / h, v1 = (y + double(sy + 1) / kSub) / h;
              const double omega = (2.0 * M_PI / (w * kSub)) * (std::cos(M_PI * v0) - std::cos(M_PI * v1));
              for (int sx = 0; sx < kSub; ++sx) {
                const Vec2 uv(float((x + (sx + 0.5) / kSub) / w), float(0.5 * (v0 + v1)));
                const Vec3 d = glm::normalize(mToWorld * uvToDirection(uv));
                const Rgb l = sunRadiance(d);
                for (int c = 0; c < 3; ++c) moment[c] += glm::dvec3(d) * (double(l[c]) * omega);
              }
            }
          }
        for (int c = 0; c < 3; ++c) mSunMoment[c] = Vec3(moment[c]);
      }
    }
    // SH projection of the filtered map as radiance() returns it, in the world frame, on a
    // grid of 256 x 128 to 1024 x 512 with each row's exact solid angle (small maps are
    // supersampled; order-2 SH needs no more than that from large ones).
    const int gw = std::clamp(w, 256, 1024), gh = gw / 2;
    double sh[9][3] = {};
    for (int y = 0; y < gh; ++y) {
      const double omega = (2.0 * M_PI / gw) * (std::cos(M_PI * y / gh) - std::cos(M_PI * (y + 1) / gh));
      for (int x = 0; x < gw; ++x) {
        const Vec3 local = uvToDirection(Vec2((x + 0.5f) / gw, (y + 0.5f) / gh));
        const Vec3 d = glm::normalize(mToWorld * local);
        const Rgb c = radiance(d) - mAmbient;
        float basis[9];
        shBasis(d, basis);
        for (int i = 0; i < 9; ++i)
          for (int ch = 0; ch < 3; ++ch) sh[i][ch] += double(c[ch]) * basis[i] * omega;
      }
    }
    for (int i = 0; i < 9; ++i) mSh[i] = Rgb(float(sh[i][0]), float(sh[i][1]), float(sh[i][2]));
    mEmits = mEmits || mAll.total > 0.0;
  }
}

Vec3 Environment::toLocal(const Vec3& worldDir) const { return glm::normalize(mToLocal * worldDir); }

Rgb Environment::texel(int x, int y) const {
  const int w = mImage->width, h = mImage->height;
  x = ((x % w) + w) % w;
  y = std::clamp(y, 0, h - 1);
  const float* p = &mImage->rgb[(static_cast<size_t>(y) * w + x) * 3];
  return Rgb(p[0], p[1], p[2]);
}

Rgb Environment::radiance(const Vec3& dir) const {
  switch (mType) {
    case EnvironmentType::None:
      return mAmbient;
    case EnvironmentType::Gradient: {
      const float t = 0.5f * (1.0f + glm::clamp(glm::dot(glm::normalize(dir), mUp), -1.0f, 1.0f));
      return mAmbient + mGround + (mSky - mGround) * t;
    }
    case EnvironmentType::Map:
      return mAmbient + filtered(dir, nullptr);
  }
  return mAmbient;
}

Rgb Environment::filtered(const Vec3& dir, Rgb* sun) const {
  const int w = mImage->width, h = mImage->height;
  const Vec2 uv = directionToUv(toLocal(dir));
  const float fx = uv.x * w - 0.5f, fy = uv.y * h - 0.5f;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  const float tx = fx - x0, ty = fy - y0;
  auto bilinear = [&](auto&& at) {
    return (at(x0, y0) * (1 - tx) + at(x0 + 1, y0) * tx) * (1 - ty) +
           (at(x0, y0 + 1) * (1 - tx) + at(x0 + 1, y0 + 1) * tx) * ty;
  };
  if (sun) {
    *sun = bilinear([&](int x, int y) {
             const int xx = ((x % w) + w) % w, yy = std::clamp(y, 0, h - 1);
             return mSunMask[static_cast<size_t>(yy) * w + xx] ? texel(x, y) : Rgb(0.0f);
           }) *
           mScale;
  }
  return bilinear([&](int x, int y) { return texel(x, y); }) * mScale;
}

Rgb Environment::skyRadiance(const Vec3& dir, Rgb* sunOut) const {
  if (!hasSun()) {
    if (sunOut) *sunOut = Rgb(0.0f);
    return radiance(dir);
  }
  Rgb sun;
  const Rgb all = mAmbient + filtered(dir, &sun);
  if (sunOut) *sunOut = sun;
  return glm::max(all - sun, Rgb(0.0f));
}

Rgb Environment::sunRadiance(const Vec3& dir) const {
  Rgb sun(0.0f);
  if (hasSun()) filtered(dir, &sun);
  return sun;
}

Rgb Environment::ambientCos(const Vec3& n) const {
  switch (mType) {
    case EnvironmentType::None:
      return mAmbient;
    case EnvironmentType::Gradient: {
      const float t = 0.5f * (1.0f + (2.0f / 3.0f) * glm::clamp(glm::dot(n, mUp), -1.0f, 1.0f));
      return mAmbient + mGround + (mSky - mGround) * t;
    }
    case EnvironmentType::Map: {
      // E(n) = sum_l A_l sum_m L_lm Y_lm(n), A = (pi, 2 pi / 3, pi / 4); divided by pi.
      float y[9];
      shBasis(n, y);
      const float a[9] = {1.0f, 2.0f / 3.0f, 2.0f / 3.0f, 2.0f / 3.0f, 0.25f, 0.25f, 0.25f, 0.25f, 0.25f};
      Rgb e(0.0f);
      for (int i = 0; i < 9; ++i) e += mSh[i] * (a[i] * y[i]);
      return mAmbient + glm::max(e, Rgb(0.0f));
    }
  }
  return mAmbient;
}

void Environment::Table::build(int w, int h) {
  rowCdf.assign(static_cast<size_t>(h) + 1, 0.0);
  colCdf.assign(static_cast<size_t>(h) * (w + 1), 0.0);
  total = 0.0;
  for (int y = 0; y < h; ++y) {
    double row = 0.0;
    for (int x = 0; x < w; ++x) {
      row += weight[static_cast<size_t>(y) * w + x];
      colCdf[static_cast<size_t>(y) * (w + 1) + x + 1] = row;
    }
    if (row > 0.0) {
      for (int x = 1; x <= w; ++x) colCdf[static_cast<size_t>(y) * (w + 1) + x] /= row;
    } else {
      for (int x = 1; x <= w; ++x) colCdf[static_cast<size_t>(y) * (w + 1) + x] = double(x) / w;
    }
    rowCdf[static_cast<size_t>(y) + 1] = rowCdf[static_cast<size_t>(y)] + row;
    total += row;
  }
  if (total > 0.0) {
    for (double& c : rowCdf) c /= total;
    rowCdf.back() = 1.0;
  }
}

bool Environment::Table::sample(Vec2 u, int w, int h, Vec2& uv) const {
  if (!(total > 0.0)) return false;
  double ty, tx;
  const size_t y = findBin(rowCdf.data(), static_cast<size_t>(h), u.y, ty);
  const size_t x = findBin(&colCdf[y * (w + 1)], static_cast<size_t>(w), u.x, tx);
  uv = Vec2(static_cast<float>((x + tx) / w), static_cast<float>((y + ty) / h));
  return true;
}

float Environment::Table::pdf(const Vec3& local, int w, int h) const {
  if (!(total > 0.0)) return 0.0f;
  const Vec2 uv = directionToUv(local);
  const int x = std::min(w - 1, static_cast<int>(uv.x * w));
  const int y = std::min(h - 1, static_cast<int>(uv.y * h));
  // sin(theta) from the direction itself: exact near the poles, where acos is not.
  const double st = std::sqrt(double(local.x) * local.x + double(local.z) * local.z);
  if (!(st > 0.0)) return 0.0f;
  // p(uv) = weight / total * w * h; p(omega) = p(uv) / (2 pi^2 sin(theta)).
  const double puv = weight[static_cast<size_t>(y) * w + x] / total * w * h;
  return static_cast<float>(puv / (2.0 * M_PI * M_PI * st));
}

bool Environment::sampleTable(const Table& t, Vec2 u, Vec3& dir, float& pdfOut) const {
  if (mType != EnvironmentType::Map) return false;
  Vec2 uv;
  if (!t.sample(u, mImage->width, mImage->height, uv)) return false;
  dir = glm::normalize(mToWorld * uvToDirection(uv));
  pdfOut = pdfTable(t, dir);
  return pdfOut > 0.0f;
}

float Environment::pdfTable(const Table& t, const Vec3& dir) const {
  if (mType != EnvironmentType::Map) return 0.0f;
  return t.pdf(toLocal(dir), mImage->width, mImage->height);
}

bool Environment::sample(Vec2 u, Vec3& dir, float& pdfOut) const {
  return canSample() && sampleTable(mAll, u, dir, pdfOut);
}

float Environment::pdf(const Vec3& dir) const { return canSample() ? pdfTable(mAll, dir) : 0.0f; }

bool Environment::sampleSun(Vec2 u, Vec3& dir, float& pdfOut) const {
  return hasSun() && sampleTable(mSun, u, dir, pdfOut);
}

float Environment::sunPdf(const Vec3& dir) const { return hasSun() ? pdfTable(mSun, dir) : 0.0f; }

Rgb Environment::sunIrradiance(const Vec3& n) const {
  if (!hasSun()) return Rgb(0.0f);
  Rgb e;
  for (int c = 0; c < 3; ++c) e[c] = std::max(0.0f, glm::dot(n, mSunMoment[c]));
  return e;
}

}  // namespace radray
