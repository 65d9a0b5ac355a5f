// The analytic shapes' tessellations: exact areas, unit outward normals, CCW front faces,
// no degenerate triangles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/tri_mesh.h"
#include "radray/error.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

glm::dvec3 corner(const TriMesh& m, uint32_t i) { return glm::dvec3(m.positions[i]); }

/// Twice the area vector (cross product) of triangle t: its direction is the CCW normal.
glm::dvec3 areaVector(const TriMesh& m, size_t t) {
  const UVec3 tri = m.indices[t];
  return glm::cross(corner(m, tri.y) - corner(m, tri.x), corner(m, tri.z) - corner(m, tri.x));
}

double totalArea(const TriMesh& m) {
  double a = 0.0;
  for (size_t t = 0; t < m.triangleCount(); ++t) a += 0.5 * glm::length(areaVector(m, t));
  return a;
}

/// Signed volume (divergence theorem); positive when every face is CCW seen from outside.
double signedVolume(const TriMesh& m) {
  double v = 0.0;
  for (const UVec3& tri : m.indices) {
    v += glm::dot(corner(m, tri.x), glm::cross(corner(m, tri.y), corner(m, tri.z))) / 6.0;
  }
  return v;
}

/// Invariants of every tessellation: indices in range, attributes per vertex, unit normals,
/// no triangle smaller than `minArea`, and the CCW geometric normal agreeing with the
/// vertex normals (cosine above `minCos`).
void expectWellFormed(const TriMesh& m, double minArea, double minCos = 0.5) {
  ASSERT_GT(m.triangleCount(), 0u);
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  for (const Vec3& n : m.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
  for (const Vec2& uv : m.uvs) {
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LE(uv.x, 1.0f);
    EXPECT_GE(uv.y, 0.0f);
    EXPECT_LE(uv.y, 1.0f);
  }
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const UVec3 tri = m.indices[t];
    ASSERT_LT(tri.x, m.positions.size());
    ASSERT_LT(tri.y, m.positions.size());
    ASSERT_LT(tri.z, m.positions.size());
    const glm::dvec3 a = areaVector(m, t);
    ASSERT_GT(0.5 * glm::length(a), minArea) << "triangle " << t;
    const glm::dvec3 g = glm::normalize(a);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(glm::dot(g, glm::dvec3(m.normals[tri[k]])), minCos) << "triangle " << t << " corner " << k;
    }
  }
}

TEST(Shapes, RectangleIsTheUnitSquareFacingZ) {
  const TriMesh m = makeRectangle();
  expectWellFormed(m, 1.0);
  EXPECT_EQ(m.positions.size(), 4u);
  EXPECT_EQ(m.triangleCount(), 2u);
  EXPECT_DOUBLE_EQ(totalArea(m), 4.0);
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3 p = m.positions[i];
    EXPECT_EQ(std::abs(p.x), 1.0f);
    EXPECT_EQ(std::abs(p.y), 1.0f);
    EXPECT_EQ(p.z, 0.0f);
    EXPECT_EQ(m.normals[i], Vec3(0, 0, 1));
    EXPECT_EQ(m.uvs[i], Vec2(0.5f * p.x + 0.5f, 0.5f * p.y + 0.5f));  // Mitsuba's (p + 1) / 2
  }
  for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_GT(areaVector(m, t).z, 0.0);  // CCW from +z
}

TEST(Shapes, BoxHas24VerticesWithOutwardFaceNormals) {
  const TriMesh m = makeBox();
  expectWellFormed(m, 1.0);
  EXPECT_EQ(m.positions.size(), 24u);
  EXPECT_EQ(m.triangleCount(), 12u);
  EXPECT_DOUBLE_EQ(totalArea(m), 24.0);
  EXPECT_DOUBLE_EQ(signedVolume(m), 8.0);
  int facesPerAxis[3][2] = {};
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const UVec3 tri = m.indices[t];
    const glm::dvec3 g = glm::normalize(areaVector(m, t));
    const glm::dvec3 centroid = (corner(m, tri.x) + corner(m, tri.y) + corner(m, tri.z)) / 3.0;
    // Outward: the face normal points away from the centre, and the face lies on the plane n.p = 1.
    EXPECT_NEAR(glm::dot(g, centroid), 1.0, 1e-12);
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(glm::dvec3(m.normals[tri[k]]), g);  // face-constant, exactly axis-aligned
      EXPECT_NEAR(glm::dot(g, corner(m, tri[k])), 1.0, 1e-12);
    }
    for (int axis = 0; axis < 3; ++axis) {
      if (g[axis] != 0.0) ++facesPerAxis[axis][g[axis] > 0 ? 1 : 0];
    }
  }
  for (auto& axis : facesPerAxis) {
    EXPECT_EQ(axis[0], 2);
    EXPECT_EQ(axis[1], 2);
  }
}

TEST(Shapes, DiskAreaIsThatOfTheInscribedPolygon) {
  for (int segments : {3, 7, 64, 200}) {
    const TriMesh m = makeDisk(segments);
    expectWellFormed(m, 1e-4);
    EXPECT_EQ(m.triangleCount(), static_cast<size_t>(segments));
    // A regular n-gon of circumradius 1: (n / 2) sin(2 pi / n).
    const double polygon = 0.5 * segments * std::sin(2.0 * kPiD / segments);
    EXPECT_NEAR(totalArea(m), polygon, 1e-6 * polygon) << segments << " segments";
    for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_GT(areaVector(m, t).z, 0.0);
    for (size_t i = 0; i < m.positions.size(); ++i) {
      EXPECT_EQ(m.positions[i].z, 0.0f);
      EXPECT_EQ(m.normals[i], Vec3(0, 0, 1));
      const float r = glm::length(m.positions[i]);
      EXPECT_TRUE(std::abs(r) < 1e-7f || std::abs(r - 1.0f) < 1e-6f);
      EXPECT_NEAR(m.uvs[i].x, r, 1e-6f);  // Mitsuba's polar uv: u = r
    }
  }
  // The default tessellation is within its own polygon error of pi.
  const double area64 = totalArea(makeDisk());
  EXPECT_LT(area64, kPiD);
  EXPECT_NEAR(area64, 32.0 * std::sin(2.0 * kPiD / 64.0), 1e-5);
  EXPECT_THROW(makeDisk(2), Error);
}

TEST(Shapes, SphereAreaMatchesItsPolyhedronAndApproaches4Pi) {
  const int nu = 96, nv = 48;
  const TriMesh m = makeSphere(nu, nv);
  expectWellFormed(m, 1e-6);
  EXPECT_EQ(m.triangleCount(), static_cast<size_t>(2 * nu * (nv - 1)));
  // The exact area of this UV polyhedron: per band, nu planar isosceles trapezoids with
  // parallel sides 2 sin(theta) sin(dphi / 2) and slant height h (caps: one side is 0).
  const double dphi = 2.0 * kPiD / nu;
  double exact = 0.0;
  for (int i = 0; i < nv; ++i) {
    const double t0 = kPiD * i / nv, t1 = kPiD * (i + 1) / nv;
    const double a = 2.0 * std::sin(t0) * std::sin(dphi / 2), b = 2.0 * std::sin(t1) * std::sin(dphi / 2);
    const double h =
        std::hypot(std::cos(dphi / 2) * (std::sin(t1) - std::sin(t0)), std::cos(t1) - std::cos(t0));
    exact += nu * 0.5 * (a + b) * h;
  }
  const double area = totalArea(m);
  EXPECT_NEAR(area, exact, 1e-5 * exact);
  EXPECT_LT(area, 4.0 * kPiD);
  EXPECT_NEAR(area, 4.0 * kPiD, 0.002 * 4.0 * kPiD);
  EXPECT_GT(signedVolume(m), 0.99 * 4.0 / 3.0 * kPiD);  // closed, faces CCW from outside
  for (size_t i = 0; i < m.positions.size(); ++i) {
    const Vec3 p = m.positions[i];
    EXPECT_NEAR(glm::length(p), 1.0f, 1e-6f);
    EXPECT_NEAR(glm::distance(m.normals[i], p), 0.0f, 1e-6f);                       // smooth: n = p
    EXPECT_NEAR(m.uvs[i].y, std::acos(std::clamp(p.z, -1.0f, 1.0f)) / kPiD, 1e-5);  // v = theta / pi
  }
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    const UVec3 tri = m.indices[t];
    const glm::dvec3 centroid = (corner(m, tri.x) + corner(m, tri.y) + corner(m, tri.z)) / 3.0;
    EXPECT_GT(glm::dot(areaVector(m, t), centroid), 0.0) << "triangle " << t << " faces inwards";
  }
}

TEST(Shapes, CoarsestSphereHasNoDegenerateTriangles) {
  const TriMesh m = makeSphere(3, 2);
  expectWellFormed(m, 0.1, 0.4);  // a triangular bipyramid: face and vertex normals differ much
  EXPECT_EQ(m.triangleCount(), 6u);
  EXPECT_GT(signedVolume(m), 0.0);
  EXPECT_THROW(makeSphere(2, 2), Error);
  EXPECT_THROW(makeSphere(3, 1), Error);
}

TEST(Shapes, HeightFieldGridPositionsAndCentralDifferenceNormals) {
  // z = 0.5 x - 0.25 y + 1 sampled on a 4 x 3 grid over [0, 3] x [-1, 1]: central (and
  // one-sided) differences are exact for a plane.
  const int nx = 4, ny = 3;
  std::vector<float> h;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) h.push_back(0.5f * i - 0.25f * (-1.0f + j) + 1.0f);
  }
  const TriMesh m = makeHeightField(h, nx, ny, 0.0f, 3.0f, -1.0f, 1.0f);
  expectWellFormed(m, 0.1);
  EXPECT_EQ(m.positions.size(), 12u);
  EXPECT_EQ(m.triangleCount(), static_cast<size_t>(2 * (nx - 1) * (ny - 1)));
  const Vec3 expectedN = glm::normalize(Vec3(-0.5f, 0.25f, 1.0f));
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      const size_t v = static_cast<size_t>(j) * nx + i;
      EXPECT_EQ(m.positions[v], Vec3(float(i), -1.0f + j, h[v]));
      EXPECT_NEAR(glm::distance(m.normals[v], expectedN), 0.0f, 1e-6f);
      EXPECT_EQ(m.uvs[v], Vec2(i / 3.0f, j / 2.0f));
    }
  }
  // The area of the tilted plane over a 3 x 2 footprint: 6 * |(-a, -b, 1)|.
  EXPECT_NEAR(totalArea(m), 6.0 * std::sqrt(1.0 + 0.25 + 0.0625), 1e-5);
}

TEST(Shapes, HeightFieldCurvedNormalsUseCentralDifferences) {
  // z = x^2 on x = 0, 1, 2 (y flat): at the centre the central difference is (4 - 0) / 2 = 2.
  const std::vector<float> h = {0, 1, 4, 0, 1, 4};
  const TriMesh m = makeHeightField(h, 3, 2, 0.0f, 2.0f, 0.0f, 1.0f);
  EXPECT_NEAR(glm::distance(m.normals[1], glm::normalize(Vec3(-2, 0, 1))), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::distance(m.normals[0], glm::normalize(Vec3(-1, 0, 1))), 0.0f, 1e-6f);  // one-sided
  EXPECT_NEAR(glm::distance(m.normals[2], glm::normalize(Vec3(-3, 0, 1))), 0.0f, 1e-6f);
}

TEST(Shapes, HeightFieldRejectsBadInput) {
  EXPECT_THROW(makeHeightField({0, 0, 0}, 3, 1, 0, 1, 0, 1), Error);
  EXPECT_THROW(makeHeightField({0, 0, 0, 0}, 2, 3, 0, 1, 0, 1), Error);
  EXPECT_THROW(makeHeightField({0, 0, 0, 0}, 2, 2, 1, 0, 0, 1), Error);
  EXPECT_THROW(makeHeightField({0, 0, 0, NAN}, 2, 2, 0, 1, 0, 1), Error);
}

}  // namespace
}  // namespace radray
