// Chi-square goodness-of-fit tests for every sampler the path tracer draws from: each
// histogram of 10^6 independent samples is compared with the integral of the sampler's
// own density over the cells (cells with expected count < 5 pooled), and the test fails
// when the p-value of the statistic (regularised incomplete gamma, the exact chi-square
// tail) is below 1e-3. A deliberately wrong density is shown to fail the same test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "raytrace/environment.h"
#include "raytrace/material.h"
#include "raytrace/microfacet.h"
#include "raytrace/prepared_scene.h"
#include "raytrace/sampler.h"
#include "raytrace/sampling.h"
#include "scene_builder.h"

namespace radray {
namespace {

constexpr double kSignificance = 1e-3;
constexpr int kSamples = 1000000;

// Regularised upper incomplete gamma Q(a, x) (Numerical Recipes 3rd ed., sec. 6.2):
// the series for x < a + 1, Lentz's continued fraction otherwise.
double gammaQ(double a, double x) {
  if (x <= 0.0) return 1.0;
  const double lnPre = -x + a * std::log(x) - std::lgamma(a);
  if (x < a + 1.0) {
    double ap = a, del = 1.0 / a, sum = del;
    for (int n = 0; n < 100000; ++n) {
      ap += 1.0;
      del *= x / ap;
      sum += del;
      if (std::abs(del) < std::abs(sum) * 1e-15) break;
    }
    return 1.0 - sum * std::exp(lnPre);
  }
  const double tiny = 1e-300;
  double b = x + 1.0 - a, c = 1.0 / tiny, d = 1.0 / b, h = d;
  for (int i = 1; i < 100000; ++i) {
    const double an = -i * (i - a);
    b += 2.0;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1.0 / d;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return std::exp(lnPre) * h;
}

struct ChiSquare {
  double statistic = 0.0;
  int dof = 0;
  double pValue = 0.0;
};

/// Pearson's statistic with the cells of expected count < 5 pooled into one.
ChiSquare chiSquareTest(const std::vector<double>& observed, const std::vector<double>& expected) {
  ChiSquare r;
  double pooledObs = 0.0, pooledExp = 0.0;
  int cells = 0;
  for (size_t i = 0; i < observed.size(); ++i) {
    if (expected[i] < 5.0) {
      pooledObs += observed[i];
      pooledExp += expected[i];
      continue;
    }
    r.statistic += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++cells;
  }
  if (pooledExp > 0.0) {
    if (pooledExp >= 5.0 || cells == 0) {
      r.statistic += (pooledObs - pooledExp) * (pooledObs - pooledExp) / pooledExp;
      ++cells;
    } else if (pooledObs > 5.0 * std::max(pooledExp, 1.0) + 10.0) {
      r.statistic = 1e30;  // many samples where the density says almost none
    }
  }
  r.dof = cells - 1;
  r.pValue = r.dof > 0 ? gammaQ(0.5 * r.dof, 0.5 * r.statistic) : 1.0;
  return r;
}

/// Histogram of directions over (cos theta, phi) cells, against the integral of `pdf`
/// (Simpson's rule on a sub-grid of each cell; d omega = d cos(theta) d phi).
/// `sample` returns false for a sample that was rejected (counted in its own cell,
/// expected N (1 - integral of pdf)).
ChiSquare directionTest(const std::function<bool(Vec2, Vec3&)>& sample,
                        const std::function<double(const Vec3&)>& pdf, double zMin, int nz = 40,
                        int nphi = 80, int sub = 12, uint64_t seed = 1) {
  std::vector<double> obs(static_cast<size_t>(nz * nphi + 1), 0.0), exp(obs.size(), 0.0);
  Pcg32 rng(seed, 7);
  for (int s = 0; s < kSamples; ++s) {
    Vec3 w;
    if (!sample(rng.next2D(), w)) {
      obs.back() += 1.0;
      continue;
    }
    const double z = glm::clamp(static_cast<double>(w.z), zMin, 1.0);
    double phi = std::atan2(w.y, w.x);
    if (phi < 0) phi += 2 * M_PI;
    const int iz = std::min(nz - 1, static_cast<int>((z - zMin) / (1.0 - zMin) * nz));
    const int ip = std::min(nphi - 1, static_cast<int>(phi / (2 * M_PI) * nphi));
    obs[static_cast<size_t>(iz * nphi + ip)] += 1.0;
  }
  const double dz = (1.0 - zMin) / nz, dp = 2 * M_PI / nphi;
  double total = 0.0;
  for (int iz = 0; iz < nz; ++iz)
    for (int ip = 0; ip < nphi; ++ip) {
      double acc = 0.0;
      for (int a = 0; a <= 2 * sub; ++a)
        for (int b = 0; b <= 2 * sub; ++b) {
          const double wa = (a == 0 || a == 2 * sub) ? 1 : (a % 2 ? 4 : 2);
          const double wb = (b == 0 || b == 2 * sub) ? 1 : (b % 2 ? 4 : 2);
          const double z = zMin + (iz + a / (2.0 * sub)) * dz, phi = (ip + b / (2.0 * sub)) * dp;
          const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
          acc += wa * wb * pdf(Vec3(float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)));
        }
      const double cell = acc * (dz / (6.0 * sub)) * (dp / (6.0 * sub));
      exp[static_cast<size_t>(iz * nphi + ip)] = cell * kSamples;
      total += cell;
    }
  exp.back() = std::max(0.0, (1.0 - total) * kSamples);
  return chiSquareTest(obs, exp);
}

#define EXPECT_FITS(r) \
  EXPECT_GT((r).pValue, kSignificance) << "chi2 = " << (r).statistic << " with " << (r).dof << " dof"

TEST(Sampling, ChiSquareHelperMatchesKnownQuantiles) {
  // Tabulated upper quantiles: chi2(0.999; 1) = 10.828, chi2(0.999; 10) = 29.588,
  // chi2(0.999; 100) = 149.449, chi2(0.5; 3199) ~ 3198.33.
  EXPECT_NEAR(gammaQ(0.5, 10.828 / 2), 1e-3, 1e-6);
  EXPECT_NEAR(gammaQ(5.0, 29.588 / 2), 1e-3, 1e-6);
  EXPECT_NEAR(gammaQ(50.0, 149.449 / 2), 1e-3, 1e-6);
  EXPECT_NEAR(gammaQ(3199 / 2.0, 3198.33 / 2), 0.5, 1e-3);
}

TEST(Sampling, CosineHemisphereFitsItsPdf) {
  const auto r = directionTest(
      [](Vec2 u, Vec3& w) {
        w = sampleCosineHemisphere(u);
        return true;
      },
      [](const Vec3& w) { return cosineHemispherePdf(w.z); }, 0.0);
  EXPECT_FITS(r);
}

TEST(Sampling, WrongDensityFailsTheTest) {
  // Uniform hemisphere samples tested against the cosine density must be rejected.
  const auto r = directionTest(
      [](Vec2 u, Vec3& w) {
        w = sampleUniformHemisphere(u);
        return true;
      },
      [](const Vec3& w) { return cosineHemispherePdf(w.z); }, 0.0);
  EXPECT_LT(r.pValue, 1e-10);
}

TEST(Sampling, UniformHemisphereAndSphereFitTheirPdfs) {
  EXPECT_FITS(directionTest(
      [](Vec2 u, Vec3& w) {
        w = sampleUniformHemisphere(u);
        return true;
      },
      [](const Vec3&) { return uniformHemispherePdf(); }, 0.0));
  EXPECT_FITS(directionTest(
      [](Vec2 u, Vec3& w) {
        w = sampleUniformSphere(u);
        return true;
      },
      [](const Vec3&) { return uniformSpherePdf(); }, -1.0));
}

TEST(Sampling, BlinnPhongHalfwayFitsItsPdf) {
  for (float ns : {1.0f, 20.0f, 200.0f}) {
    const auto r = directionTest(
        [ns](Vec2 u, Vec3& w) {
          w = sampleBlinnPhongHalfway(u, ns);
          return true;
        },
        [ns](const Vec3& w) { return blinnPhongHalfwayPdf(w.z, ns); }, 0.0);
    EXPECT_FITS(r) << " n_s = " << ns;
  }
}

TEST(Sampling, BlinnPhongReflectedDirectionFitsItsPdf) {
  // wi = reflect(-wo, h), wo at 60 degrees: the Jacobian 1/(4 wo.h). Histogram over the
  // upper hemisphere, the directions below counted in the extra cell (the density is
  // singular at wi = -wo, below the surface, where the quadrature would not be exact).
  const float t = glm::radians(60.0f);
  const Vec3 wo(std::sin(t), 0.0f, std::cos(t));
  for (float ns : {5.0f, 50.0f}) {
    const auto r = directionTest(
        [&](Vec2 u, Vec3& w) {
          w = glm::normalize(glm::reflect(-wo, sampleBlinnPhongHalfway(u, ns)));
          return w.z >= 0.0f;
        },
        [&](const Vec3& w) { return blinnPhongReflectedPdf(wo, w, ns); }, 0.0);
    EXPECT_FITS(r) << " n_s = " << ns;
  }
}

TEST(Sampling, MaterialSampleFitsMaterialPdf) {
  // Lobe choice + direction of a diffuse + glossy material, in a tilted frame; samples
  // below the surface are rejected and land in the extra cell.
  Material m;
  m.kd = Rgb(0.3f, 0.4f, 0.5f);
  m.ks = Rgb(0.5f);
  m.ns = 30.0f;
  m.kr = Rgb(0.0f);
  const Vec3 n = glm::normalize(Vec3(0.3f, -0.2f, 1.0f));
  const float t = glm::radians(70.0f);
  const Vec3 woLocal(std::sin(t), 0.0f, std::cos(t));
  const Vec3 wo = toWorld(woLocal, n);
  for (PhongNorm norm : {PhongNorm::Raw, PhongNorm::Energy}) {
    m.phongNorm = norm;
    Pcg32 lobeRng(11, 3);
    const auto r = directionTest(
        [&](Vec2 u, Vec3& w) {
          LobeSample s;
          if (!m.sample(n, wo, lobeRng.next1D(), u, s)) return false;
          EXPECT_FALSE(s.delta);
          EXPECT_NEAR(s.pdf, m.pdf(n, wo, s.wi), 1e-4f * s.pdf);
          w = toLocal(s.wi, n);
          return true;
        },
        [&](const Vec3& wl) { return m.pdf(n, wo, toWorld(wl, n)); }, 0.0);
    EXPECT_FITS(r);
  }
}

TEST(Sampling, MaterialWeightsAreFCosOverPdf) {
  Material m;
  m.kd = Rgb(0.6f, 0.2f, 0.1f);
  const Vec3 n(0, 0, 1), wo = glm::normalize(Vec3(0.2f, 0.1f, 1.0f));
  Pcg32 rng(5, 1);
  // Lambertian alone: every weight is k_d (a zero-variance estimate of the albedo).
  for (int i = 0; i < 1000; ++i) {
    LobeSample s;
    ASSERT_TRUE(m.sample(n, wo, rng.next1D(), rng.next2D(), s));
    EXPECT_NEAR(s.weight.x, 0.6f, 1e-4f);
    EXPECT_NEAR(s.weight.z, 0.1f, 1e-4f);
  }
  // A mirror + diffuse mix: the mirror is chosen with probability mean(k_r)/sum.
  m.kr = Rgb(0.3f);
  float pd, ps, pm;
  m.lobeProbabilities(pd, ps, pm);
  EXPECT_NEAR(pm, 0.3f / (0.3f + 0.3f), 1e-6f);
  EXPECT_EQ(ps, 0.0f);
  LobeSample s;
  ASSERT_TRUE(m.sample(n, wo, 0.99f, Vec2(0.5f), s));
  EXPECT_TRUE(s.delta);
  EXPECT_NEAR(s.weight.x, 0.3f / pm, 1e-6f);
  EXPECT_NEAR(glm::dot(s.wi, n), glm::dot(wo, n), 1e-6f);
}

TEST(Sampling, BlinnPhongAlbedoAtNormalIncidenceMatchesClosedForm) {
  // E[weight] of Material::sample is the directional albedo. At wo = n, H is halfway to
  // wi (theta_h = theta_i / 2); with u = cos(theta_i / 2), a = 1/sqrt(2):
  //   Raw:    int k_s (N.H)^n / pi dw        = 8 k_s (1 - a^(n+2)) / (n+2)
  //   Energy: int k_s (n+8)/(8 pi) (N.H)^n cos dw
  //         = k_s (n+8) [2 (1 - a^(n+4)) / (n+4) - (1 - a^(n+2)) / (n+2)]
  // Raw at n = 1 reflects 1.72 k_s: the text's lobe is not energy-conserving; the
  // normalised one is 1.048 k_s at n = 30 (Blinn-Phong's (n+8)/(8 pi) is approximate).
  const double a = 1.0 / std::sqrt(2.0);
  const Vec3 n(0, 0, 1);
  for (PhongNorm norm : {PhongNorm::Raw, PhongNorm::Energy})
    for (float ns : {1.0f, 30.0f}) {
      Material m;
      m.ks = Rgb(0.5f);
      m.ns = ns;
      m.phongNorm = norm;
      const double expected =
          norm == PhongNorm::Raw
              ? 8 * 0.5 * (1 - std::pow(a, ns + 2)) / (ns + 2)
              : 0.5 * (ns + 8) *
                    (2 * (1 - std::pow(a, ns + 4)) / (ns + 4) - (1 - std::pow(a, ns + 2)) / (ns + 2));
      Pcg32 rng(21, 4);
      const int count = 200000;
      double sum = 0, sum2 = 0;
      for (int i = 0; i < count; ++i) {
        LobeSample s;
        if (!m.sample(n, n, rng.next1D(), rng.next2D(), s)) continue;
        sum += s.weight.x;
        sum2 += double(s.weight.x) * s.weight.x;
      }
      const double mean = sum / count, sem = std::sqrt((sum2 / count - mean * mean) / count);
      EXPECT_NEAR(mean, expected, 5 * sem) << "n_s " << ns << (norm == PhongNorm::Raw ? " raw" : " energy");
      EXPECT_LT(sem, 0.01 * expected);
    }
}

TEST(Sampling, UniformTriangleFitsArea) {
  // On the triangle (0,0), (1,0), (0,1), point = (b1, b2). On a 20 x 20 grid every cell
  // is inside, outside, or halved exactly by the diagonal: expected counts are exact.
  const int g = 20;
  std::vector<double> obs(g * g, 0.0), exp(g * g, 0.0);
  Pcg32 rng(2, 9);
  for (int s = 0; s < kSamples; ++s) {
    const Vec3 b = sampleUniformTriangle(rng.next2D());
    const int i = std::min(g - 1, int(b.y * g)), j = std::min(g - 1, int(b.z * g));
    obs[j * g + i] += 1.0;
  }
  for (int j = 0; j < g; ++j)
    for (int i = 0; i < g; ++i) {
      const double cellArea = 1.0 / (g * g);
      const double inside = i + j <= g - 2 ? 1.0 : (i + j == g - 1 ? 0.5 : 0.0);
      exp[j * g + i] = kSamples * inside * cellArea / 0.5;
    }
  EXPECT_FITS(chiSquareTest(obs, exp));
}

TEST(Sampling, SphericalTriangleSolidAngleAndUniformity) {
  // The octant's triangle subtends an eighth of the sphere, whatever its corners' lengths.
  EXPECT_NEAR(sphericalTriangleSolidAngle(DVec3(1, 0, 0), DVec3(0, 2, 0), DVec3(0, 0, 3)), M_PI / 2, 1e-12);
  // A small triangle far away: omega -> area cos / d^2 (to its size over distance, 1 %).
  EXPECT_NEAR(sphericalTriangleSolidAngle(DVec3(0, 0, 100), DVec3(1, 0, 100), DVec3(0, 1, 100)), 0.5e-4,
              0.5e-6);
  // Arvo's warp: every direction inside the triangle, and as many in each of its four
  // midpoint sub-triangles as their solid angles say (chi-square, 3 dof).
  const DVec3 a(0.2, -0.3, 1.0), b(1.4, 0.1, 0.6), c(-0.5, 0.9, 0.4);
  const DVec3 A = glm::normalize(a), B = glm::normalize(b), C = glm::normalize(c);
  const DVec3 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
  const DVec3 parts[4][3] = {{a, ab, ca}, {ab, b, bc}, {ca, bc, c}, {ab, bc, ca}};
  const double omega = sphericalTriangleSolidAngle(a, b, c);
  std::vector<double> obs(4, 0.0), exp(4, 0.0);
  double check = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double w = sphericalTriangleSolidAngle(parts[k][0], parts[k][1], parts[k][2]);
    exp[static_cast<size_t>(k)] = kSamples * w / omega;
    check += w;
  }
  EXPECT_NEAR(check, omega, 1e-12);
  // Which part a direction falls in: the ray's hit on the plane of a, b, c, by barycentrics.
  const DVec3 nrm = glm::cross(b - a, c - a);
  auto inside = [&](const DVec3& d, const DVec3 t[3]) {
    const DVec3 p = d * (glm::dot(nrm, a) / glm::dot(nrm, d));
    for (int k = 0; k < 3; ++k)
      if (glm::dot(glm::cross(t[(k + 1) % 3] - t[k], p - t[k]), nrm) < -1e-12) return false;
    return true;
  };
  Pcg32 rng(4, 2);
  int outside = 0;
  for (int s = 0; s < kSamples; ++s) {
    DVec3 d;
    ASSERT_TRUE(sampleSphericalTriangle(A, B, C, rng.next2D(), d));
    ASSERT_NEAR(glm::length(d), 1.0, 1e-9);
    const DVec3 whole[3] = {a, b, c};
    if (!inside(d, whole)) {
      ++outside;
      continue;
    }
    for (int k = 0; k < 4; ++k)
      if (inside(d, parts[k])) {
        obs[static_cast<size_t>(k)] += 1.0;
        break;
      }
  }
  EXPECT_EQ(outside, 0);
  EXPECT_FITS(chiSquareTest(obs, exp));
  // Degenerate: a repeated corner.
  DVec3 d;
  EXPECT_FALSE(sampleSphericalTriangle(A, A, C, Vec2(0.5f), d));
}

TEST(Sampling, AreaLampSamplingIsUniformOverUnequalTriangles) {
  // A unit-square lamp fanned from an off-centre point into 4 triangles of unequal
  // area: PreparedScene::sampleAreaLight must still be uniform over the square.
  SceneDesc d;
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  TriMesh fan;
  fan.positions = {{0.3f, 0.65f, 0.0f}, {0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  fan.indices = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}, {0, 4, 1}};
  auto& lamp = test::addShape(d, "lamp", fan, DMat4(1.0), black);
  lamp.emission = Rgb(1.0f);
  auto scene = prepareScene(d);
  ASSERT_EQ(scene->areaLights.size(), 1u);
  const int g = 16;
  std::vector<double> obs(g * g, 0.0), exp(g * g, kSamples / double(g * g));
  Pcg32 rng(4, 2);
  for (int s = 0; s < kSamples; ++s) {
    Vec3 p, nrm;
    float pdfA;
    scene->sampleAreaLight(scene->areaLights[0], rng.next2D(), p, nrm, pdfA);
    ASSERT_NEAR(pdfA, 1.0f, 1e-5f);
    ASSERT_NEAR(nrm.z, 1.0f, 1e-6f);
    const int i = std::clamp(int(p.x * g), 0, g - 1), j = std::clamp(int(p.y * g), 0, g - 1);
    obs[j * g + i] += 1.0;
  }
  EXPECT_FITS(chiSquareTest(obs, exp));
}

TEST(Sampling, Distribution1DFitsWeights) {
  const std::vector<float> w = {1.0f, 0.0f, 3.0f, 0.5f, 5.5f};
  Distribution1D dist(w);
  std::vector<double> obs(w.size(), 0.0), exp(w.size(), 0.0);
  Pcg32 rng(8, 8);
  for (int s = 0; s < kSamples; ++s) {
    float pmf;
    const size_t i = dist.sample(rng.next1D(), pmf);
    ASSERT_GT(pmf, 0.0f);
    ASSERT_FLOAT_EQ(pmf, w[i] / 10.0f);
    obs[i] += 1.0;
  }
  for (size_t i = 0; i < w.size(); ++i) exp[i] = kSamples * w[i] / 10.0;
  EXPECT_EQ(obs[1], 0.0);
  EXPECT_FITS(chiSquareTest(obs, exp));
}

TEST(Sampling, PowerHeuristic) {
  EXPECT_FLOAT_EQ(powerHeuristic(1.0f, 1.0f), 0.5f);
  EXPECT_FLOAT_EQ(powerHeuristic(3.0f, 1.0f), 0.9f);
  EXPECT_FLOAT_EQ(powerHeuristic(3.0f, 1.0f) + powerHeuristic(1.0f, 3.0f), 1.0f);
  EXPECT_EQ(powerHeuristic(0.0f, 1.0f), 0.0f);
}

// --- microfacet and environment sampling ---------------------------------------------------

const char* distName(MicrofacetDistribution d) {
  return d == MicrofacetDistribution::GGX ? "ggx" : "beckmann";
}

TEST(Sampling, MicrofacetNormalsFitTheirPdf) {
  // GGX: visible normals for wo (Heitz 2018); Beckmann: D(h) cos(theta_h). At normal,
  // oblique and grazing wo, smooth to rough.
  for (MicrofacetDistribution dist : {MicrofacetDistribution::Beckmann, MicrofacetDistribution::GGX})
    for (float alpha : {0.15f, 0.5f, 1.0f})
      for (float deg : {0.0f, 50.0f, 80.0f}) {
        const float t = glm::radians(deg);
        const Vec3 wo(std::sin(t), 0.0f, std::cos(t));
        // GGX's visible normals for an oblique wo: the density has a kink where wo.h = 0
        // and, through the factor wo.h, a sqrt(1 - z) cusp at the pole of the (cos theta,
        // phi) grid that Simpson's rule integrates poorly. So: a finer quadrature, and the
        // histogram taken about h's y axis (w = (h.y, h.z, h.x), a rotation), where the
        // density is small, over the whole sphere.
        // Where the kink and the horizon's jump cross many cells (alpha 0.5 at 80 deg,
        // alpha 1 oblique) the quadrature itself is off by chi2 ~ 1.2-1.5 per dof; those
        // cases are covered by the reflected-direction test below, whose density is
        // smooth over the hemisphere.
        const bool tilted = dist == MicrofacetDistribution::GGX && deg > 0.0f;
        if (tilted && (alpha > 0.5f || (alpha == 0.5f && deg > 50.0f))) continue;
        const auto r = directionTest(
            [&](Vec2 u, Vec3& w) {
              const Vec3 h = sampleMicrofacetNormal(dist, alpha, wo, u);
              w = tilted ? Vec3(h.y, h.z, h.x) : h;
              return true;
            },
            [&](const Vec3& w) {
              const Vec3 h = tilted ? Vec3(w.z, w.x, w.y) : w;
              return microfacetNormalPdf(dist, alpha, wo, h);
            },
            tilted ? -1.0 : 0.0, 40, 80, tilted ? 32 : 12);
        EXPECT_FITS(r) << distName(dist) << " alpha " << alpha << " wo " << deg;
      }
}

TEST(Sampling, MicrofacetReflectedDirectionsFitTheirPdf) {
  // wi = reflect(-wo, h): the Jacobian 1 / (4 wo.h); directions below the surface are
  // rejected and land in the extra cell.
  for (MicrofacetDistribution dist : {MicrofacetDistribution::Beckmann, MicrofacetDistribution::GGX})
    for (float alpha : {0.2f, 0.7f, 1.0f})
      for (float deg : {20.0f, 70.0f, 85.0f}) {
        const float t = glm::radians(deg);
        const Vec3 wo(std::sin(t), 0.0f, std::cos(t));
        const auto r = directionTest(
            [&](Vec2 u, Vec3& w) {
              w = glm::normalize(glm::reflect(-wo, sampleMicrofacetNormal(dist, alpha, wo, u)));
              return w.z >= 0.0f;
            },
            [&](const Vec3& w) { return microfacetReflectedPdf(dist, alpha, wo, w); }, 0.0);
        EXPECT_FITS(r) << distName(dist) << " alpha " << alpha << " wo " << deg;
      }
}

TEST(Sampling, MicrofacetMaterialSampleFitsMaterialPdf) {
  // Diffuse + a Cook-Torrance / Torrance-Sparrow lobe with a conductor Fresnel, in a
  // tilted frame: lobe choice and direction together against Material::pdf.
  const Vec3 n = glm::normalize(Vec3(-0.2f, 0.3f, 1.0f));
  const float t = glm::radians(40.0f);
  const Vec3 wo = toWorld(Vec3(std::sin(t), 0.0f, std::cos(t)), n);
  for (SpecularModel model : {SpecularModel::CookTorrance, SpecularModel::TorranceSparrow})
    for (MicrofacetDistribution dist : {MicrofacetDistribution::Beckmann, MicrofacetDistribution::GGX}) {
      Material m;
      m.kd = Rgb(0.3f);
      m.ks = Rgb(0.6f);
      m.model = model;
      m.distribution = dist;
      m.alpha = 0.3f;
      m.fresnelModel = FresnelModel::Schlick;
      m.f0 = Rgb(0.5f);
      Pcg32 lobeRng(12, 5);
      const auto r = directionTest(
          [&](Vec2 u, Vec3& w) {
            LobeSample s;
            if (!m.sample(n, wo, lobeRng.next1D(), u, s)) return false;
            EXPECT_NEAR(s.pdf, m.pdf(n, wo, s.wi), 1e-4f * s.pdf);
            w = toLocal(s.wi, n);
            return true;
          },
          [&](const Vec3& wl) { return m.pdf(n, wo, toWorld(wl, n)); }, 0.0);
      EXPECT_FITS(r) << distName(dist);
    }
}

TEST(Sampling, SpecularLobeAloneFitsItsPdf) {
  // Material::sampleSpecular (for methods that treat the glossy lobe apart): Blinn-Phong
  // and a Torrance-Sparrow GGX lobe, in a tilted frame, with weights specularCos / pdf.
  const Vec3 n = glm::normalize(Vec3(0.3f, 0.1f, 1.0f));
  const float t = glm::radians(55.0f);
  const Vec3 wo = toWorld(Vec3(std::sin(t), 0.0f, std::cos(t)), n);
  for (SpecularModel model : {SpecularModel::BlinnPhong, SpecularModel::TorranceSparrow}) {
    Material m;
    m.kd = Rgb(0.5f);  // ignored by sampleSpecular
    m.ks = Rgb(0.7f);
    m.ns = 25.0f;
    m.model = model;
    m.alpha = 0.35f;
    const auto r = directionTest(
        [&](Vec2 u, Vec3& w) {
          LobeSample s;
          if (!m.sampleSpecular(n, wo, u, s)) return false;
          EXPECT_NEAR(s.weight.x, m.specularCos(n, wo, s.wi).x / s.pdf, 1e-5f * std::max(1.0f, s.weight.x));
          w = toLocal(s.wi, n);
          return true;
        },
        [&](const Vec3& wl) { return m.specularPdf(n, wo, toWorld(wl, n)); }, 0.0);
    EXPECT_FITS(r);
  }
}

TEST(Sampling, EnvironmentMapSamplingFitsItsPdf) {
  // A 16 x 8 map with one bright texel and a gradient: Environment::sample against the
  // pixel probabilities weight / total (exact per texel), and sample()'s pdf against
  // pdf() and against the per-texel probability divided by the texel's solid angle.
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 16;
  img->height = 8;
  img->rgb.resize(16 * 8 * 3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c)
        img->rgb[(y * 16 + x) * 3 + c] = 0.1f + 0.05f * x + (x == 5 && y == 2 ? 20.0f : 0.0f);
  EnvironmentDesc e;
  e.type = EnvironmentType::Map;
  e.image = img;
  e.toWorld = glm::rotate(DMat4(1.0), 0.7, DVec3(0.3, 1.0, 0.2));  // sampling in the world frame
  const Environment env(e, Rgb(0.0f));
  ASSERT_TRUE(env.canSample());
  std::vector<double> obs(16 * 8, 0.0), exp(16 * 8, 0.0), weight(16 * 8, 0.0);
  double total = 0.0;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x) {
      const double st = std::sin(M_PI * (y + 0.5) / 8);
      weight[y * 16 + x] = luminance(Rgb(img->rgb[(y * 16 + x) * 3])) * st;
      total += weight[y * 16 + x];
    }
  const glm::mat3 toLocal = glm::inverse(glm::mat3(e.toWorld));
  Pcg32 rng(31, 2);
  for (int s = 0; s < kSamples; ++s) {
    Vec3 d;
    float pdf;
    ASSERT_TRUE(env.sample(rng.next2D(), d, pdf));
    ASSERT_NEAR(pdf, env.pdf(d), 1e-3f * pdf);
    const Vec2 uv = Environment::directionToUv(glm::normalize(toLocal * d));
    const int x = std::min(15, int(uv.x * 16)), y = std::min(7, int(uv.y * 8));
    obs[y * 16 + x] += 1.0;
    // p(omega) = P(texel) / (texel's d(u,v) area 2 pi^2 sin(theta) / (w h)).
    if (uv.y > 0.01f && uv.y < 0.99f) {  // away from the poles, where sin(pi v) is accurate
      const double expectPdf =
          weight[y * 16 + x] / total * 16 * 8 / (2 * M_PI * M_PI * std::sin(M_PI * uv.y));
      ASSERT_NEAR(pdf, expectPdf, 2e-3 * expectPdf);
    }
  }
  for (size_t i = 0; i < exp.size(); ++i) exp[i] = kSamples * weight[i] / total;
  EXPECT_FITS(chiSquareTest(obs, exp));
}

TEST(Sampling, AMapsSunIsItsCompactBrightPartAndSampledOverAllItLights) {
  // A 64 x 32 map: a sky gradient 0.1 .. 0.73 and one texel at 400 (at theta 61 degrees:
  // 0.0084 sr, 38 % of the map's light by luminance times solid angle). The texels at
  // >= 5 % of the brightest are the sun (Environment::kSunThreshold); here that one.
  auto img = std::make_shared<EnvironmentImage>();
  img->width = 64;
  img->height = 32;
  img->rgb.resize(64 * 32 * 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c)
        img->rgb[(y * 64 + x) * 3 + c] = 0.1f + 0.01f * x + (x == 20 && y == 10 ? 400.0f : 0.0f);
  EnvironmentDesc e;
  e.type = EnvironmentType::Map;
  e.image = img;
  e.toWorld = glm::rotate(DMat4(1.0), 0.7, DVec3(0.3, 1.0, 0.2));
  const Environment env(e, Rgb(0.0f));
  ASSERT_TRUE(env.hasSun());
  double total = 0.0, sun = 0.0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x) {
      const double w = luminance(Rgb(img->rgb[(y * 64 + x) * 3])) * std::sin(M_PI * (y + 0.5) / 32);
      total += w;
      if (x == 20 && y == 10) sun = w;
    }
  EXPECT_NEAR(env.sunShare(), sun / total, 1e-6);
  // The split is exact: sun + sky = radiance, neither negative; and every direction the
  // sun lights (its texel and the bilinear filter's reach around it) has a density.
  const glm::mat3 toWorld(e.toWorld);
  Pcg32 rng(5, 9);
  for (int i = 0; i < 20000; ++i) {
    // Directions near the sun texel (u 20.5 / 64, v 10.5 / 32) within two texels, and anywhere.
    const Vec2 r = rng.next2D();
    const Vec2 uv =
        i % 2 ? r : Vec2((20.5f + 4.0f * (r.x - 0.5f)) / 64.0f, (10.5f + 4.0f * (r.y - 0.5f)) / 32.0f);
    const Vec3 d = glm::normalize(toWorld * Environment::uvToDirection(uv));
    const Rgb all = env.radiance(d), s = env.sunRadiance(d), k = env.skyRadiance(d);
    ASSERT_NEAR(s.x + k.x, all.x, 1e-4f * all.x) << i;
    ASSERT_GE(k.x, 0.0f);
    if (s.x > 0.0f) ASSERT_GT(env.sunPdf(d), 0.0f) << i;
  }
  // Sampling the sun: sample()'s density is sunPdf(), and L_sun cos / pdf estimates the
  // sun's irradiance on a plane, against a quadrature of sunRadiance (2048 x 1024).
  const Vec3 n = glm::normalize(Vec3(0.2f, 0.9f, -0.4f));
  double quad = 0.0;
  for (int y = 0; y < 1024; ++y)
    for (int x = 0; x < 2048; ++x) {
      const Vec3 d =
          glm::normalize(toWorld * Environment::uvToDirection(Vec2((x + 0.5f) / 2048, (y + 0.5f) / 1024)));
      const double omega = (2 * M_PI / 2048) * (std::cos(M_PI * y / 1024) - std::cos(M_PI * (y + 1) / 1024));
      quad += env.sunRadiance(d).x * std::max(0.0f, glm::dot(n, d)) * omega;
    }
  double est = 0.0;
  const int kN = 200000;
  int refused = 0;  // a sample on a texel's far edge that rounds into a zero-weight neighbour
  for (int i = 0; i < kN; ++i) {
    Vec3 d;
    float pdf;
    if (!env.sampleSun(rng.next2D(), d, pdf)) {
      ++refused;
      continue;
    }
    ASSERT_NEAR(pdf, env.sunPdf(d), 1e-3f * pdf);
    est += env.sunRadiance(d).x * std::max(0.0f, glm::dot(n, d)) / pdf;
  }
  est /= kN;
  EXPECT_LT(refused, kN / 10000);
  std::printf("[measured] sun irradiance: sampled %.5f, quadrature %.5f\n", est, quad);
  ASSERT_GT(quad, 0.0);
  EXPECT_NEAR(est, quad, 0.01 * quad);
  // No sun: a gradient; the same map with its bright texel at 20 (8 % of the light);
  // a map where the bright part is broad (a 16 x 8 map: one texel is 0.13 sr).
  EnvironmentDesc g;
  g.type = EnvironmentType::Gradient;
  g.sky = Rgb(1.0f);
  EXPECT_FALSE(Environment(g, Rgb(0.0f)).hasSun());
  for (int c = 0; c < 3; ++c) img->rgb[(10 * 64 + 20) * 3 + c] = 20.0f;
  EXPECT_FALSE(Environment(e, Rgb(0.0f)).hasSun());
  auto small = std::make_shared<EnvironmentImage>();
  small->width = 16;
  small->height = 8;
  small->rgb.assign(16 * 8 * 3, 0.1f);
  for (int c = 0; c < 3; ++c) small->rgb[(2 * 16 + 5) * 3 + c] = 400.0f;
  e.image = small;
  EXPECT_FALSE(Environment(e, Rgb(0.0f)).hasSun());
}

}  // namespace
}  // namespace radray
