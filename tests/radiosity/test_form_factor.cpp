// Form factors against the closed forms of KNOWN-ANSWERS.md, reciprocity and the row
// sums of a closed cube.
#include <gtest/gtest.h>

#include <cmath>

#include "radiosity/element_mesh.h"
#include "radiosity/form_factor.h"
#include "tests/raytrace/scene_builder.h"

namespace radray {
namespace {

constexpr double kPiD = 3.14159265358979323846;

// Parallel, directly opposed rectangles a x b at distance c (Howell).
double parallelRectangles(double a, double b, double c) {
  const double x = a / c, y = b / c;
  const double t = std::log(std::sqrt((1 + x * x) * (1 + y * y) / (1 + x * x + y * y))) +
                   x * std::sqrt(1 + y * y) * std::atan(x / std::sqrt(1 + y * y)) +
                   y * std::sqrt(1 + x * x) * std::atan(y / std::sqrt(1 + x * x)) - x * std::atan(x) -
                   y * std::atan(y);
  return 2.0 / (kPiD * x * y) * t;
}

// Perpendicular rectangles sharing an edge of length l, widths w (receiver) and h.
double perpendicularRectangles(double l, double w, double h) {
  const double W = w / l, H = h / l, W2 = W * W, H2 = H * H;
  const double s = std::sqrt(H2 + W2);
  const double logTerm = std::log((1 + W2) * (1 + H2) / (1 + W2 + H2)) +
                         W2 * std::log(W2 * (1 + W2 + H2) / ((1 + W2) * (W2 + H2))) +
                         H2 * std::log(H2 * (1 + W2 + H2) / ((1 + H2) * (W2 + H2)));
  return 1.0 / (kPiD * W) *
         (W * std::atan(1 / W) + H * std::atan(1 / H) - s * std::atan(1 / s) + 0.25 * logTerm);
}

// Receiver rectangle [0,a] x [0,b] at z = 0 as two triangles, normal +z; average F.
double rectangleToPolygon(double a, double b, const std::vector<DVec3>& src, int subdiv) {
  const DVec3 t0[3] = {{0, 0, 0}, {a, 0, 0}, {a, b, 0}};
  const DVec3 t1[3] = {{0, 0, 0}, {a, b, 0}, {0, b, 0}};
  const DVec3 n(0, 0, 1);
  return 0.5 * (triangleToPolygonFormFactor(t0, n, src.data(), int(src.size()), 7, subdiv) +
                triangleToPolygonFormFactor(t1, n, src.data(), int(src.size()), 7, subdiv));
}

std::vector<DVec3> regularPolygon(int segments, double r, double z) {
  std::vector<DVec3> v;
  for (int k = 0; k < segments; ++k) {
    const double phi = 2 * kPiD * k / segments;
    v.emplace_back(r * std::cos(phi), r * std::sin(phi), z);
  }
  return v;
}

TEST(FormFactor, ClosedFormsMatchTheirQuotedValues) {
  EXPECT_NEAR(parallelRectangles(1, 1, 1), 0.19982, 1e-5);
  EXPECT_NEAR(parallelRectangles(1, 1.5, 0.5), 0.47558, 1e-5);
  EXPECT_NEAR(perpendicularRectangles(1, 1, 1), 0.20004, 1e-5);
}

TEST(FormFactor, ParallelUnitSquaresOneApart) {
  const std::vector<DVec3> src = {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const double f = rectangleToPolygon(1, 1, src, 2);
  EXPECT_NEAR(f / parallelRectangles(1, 1, 1), 1.0, 1e-3) << f;
}

TEST(FormFactor, ParallelOneByOneAndAHalfAtHalf) {
  const std::vector<DVec3> src = {{0, 0, 0.5}, {1, 0, 0.5}, {1, 1.5, 0.5}, {0, 1.5, 0.5}};
  const double f = rectangleToPolygon(1, 1.5, src, 3);
  EXPECT_NEAR(f / parallelRectangles(1, 1.5, 0.5), 1.0, 1e-3) << f;
}

TEST(FormFactor, PerpendicularSquaresSharingAnEdgeDoNotBlowUp) {
  // Receiver: floor [0,1]^2 at z = 0. Source: the wall y = 0, x in [0,1], z in [0,1].
  const std::vector<DVec3> src = {{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}};
  const double exact = perpendicularRectangles(1, 1, 1);
  // Even one element with 7 points stays finite and close; subdivision converges.
  const double coarse = rectangleToPolygon(1, 1, src, 0);
  EXPECT_TRUE(std::isfinite(coarse));
  EXPECT_NEAR(coarse / exact, 1.0, 0.05) << coarse;
  const double f = rectangleToPolygon(1, 1, src, 4);
  EXPECT_NEAR(f / exact, 1.0, 1e-3) << f;
}

TEST(FormFactor, CoaxialUnitDisksOneApart) {
  // Both disks as 512-gons: the polygon's area is 2.5e-5 short of the disk's, far below 1e-3.
  const int n = 512;
  const std::vector<DVec3> src = regularPolygon(n, 1.0, 1.0);
  const std::vector<DVec3> rim = regularPolygon(n, 1.0, 0.0);
  double f = 0.0, area = 0.0;
  for (int k = 0; k < n; ++k) {
    const DVec3 t[3] = {DVec3(0.0), rim[k], rim[(k + 1) % n]};
    const double a = 0.5 * glm::length(glm::cross(t[1] - t[0], t[2] - t[0]));
    f += a * triangleToPolygonFormFactor(t, DVec3(0, 0, 1), src.data(), n, 7, 1);
    area += a;
  }
  f /= area;
  const double Ri = 1.0, Rj = 1.0, S = 1 + (1 + Rj * Rj) / (Ri * Ri);
  const double exact = 0.5 * (S - std::sqrt(S * S - 4.0));
  EXPECT_NEAR(exact, 0.38197, 1e-5);
  EXPECT_NEAR(f / exact, 1.0, 1e-3) << f;
}

TEST(FormFactor, PointToCoaxialDiskTilted) {
  const double R = 1.0, h = 2.0, w = 20.0 * kPiD / 180.0;
  const std::vector<DVec3> disk = regularPolygon(1024, R, h);
  const DVec3 n(std::sin(w), 0.0, std::cos(w));
  const double f = pointPolygonFormFactor(DVec3(0.0), n, disk.data(), int(disk.size()));
  const double exact = std::cos(w) * R * R / (R * R + h * h);
  EXPECT_NEAR(f / exact, 1.0, 1e-3) << f;
}

TEST(FormFactor, PolygonIsClippedToTheHemisphere) {
  // A wall straddling the receiver's tangent plane counts only above it.
  const std::vector<DVec3> full = {{-1, 1, -1}, {1, 1, -1}, {1, 1, 1}, {-1, 1, 1}};
  const std::vector<DVec3> upper = {{-1, 1, 0}, {1, 1, 0}, {1, 1, 1}, {-1, 1, 1}};
  const DVec3 x(0.0), n(0, 0, 1);
  const double a = pointPolygonFormFactor(x, n, full.data(), 4);
  const double b = pointPolygonFormFactor(x, n, upper.data(), 4);
  EXPECT_GT(b, 0.01);
  EXPECT_NEAR(a, b, 1e-12);
  // Winding does not matter; a polygon entirely below gives 0.
  const std::vector<DVec3> rev(upper.rbegin(), upper.rend());
  EXPECT_NEAR(pointPolygonFormFactor(x, n, rev.data(), 4), b, 1e-12);
  const std::vector<DVec3> below = {{-1, 1, -2}, {1, 1, -2}, {1, 1, -1}, {-1, 1, -1}};
  EXPECT_EQ(pointPolygonFormFactor(x, n, below.data(), 4), 0.0);
}

// A closed cube [-1,1]^3 seen from inside, every face 2 triangles subdivided `levels` times.
std::unique_ptr<PreparedScene> insideCube(SceneDesc& d) {
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  ShapeDesc& s = test::addShape(d, "cube", makeBox(), DMat4(1.0), mat);
  s.flipNormals = true;
  return prepareScene(d);
}

TEST(FormFactor, RowSumsOfAClosedCubeAreOne) {
  SceneDesc d;
  auto scene = insideCube(d);
  ElementMeshOptions mo;
  mo.maxElementArea = 2.0 / 16 + 1e-6;  // each face triangle (area 2) -> 16 elements
  ElementMesh mesh(*scene, mo);
  const std::vector<int32_t> leaves = mesh.collectLeaves();
  ASSERT_EQ(leaves.size(), 6u * 2 * 16);
  FormFactorOptions fo;
  FormFactorEstimator est(*scene, mesh, fo);
  double worst = 0.0;
  uint64_t rays = 0;
  for (size_t i = 0; i < leaves.size(); i += 7) {
    double sum = 0.0;
    for (int32_t j : leaves) {
      if (!est.mayInteract(leaves[i], 0, j, 0)) continue;
      const FormFactorSample f = est.estimate(leaves[i], 0, j, 0);
      sum += f.f;
      rays += f.rays;
    }
    worst = std::max(worst, std::abs(sum - 1.0));
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(rays, 0u);
  RecordProperty("worst_row_sum_error", std::to_string(worst));
}

TEST(FormFactor, ReciprocityBetweenUnequalElements) {
  // Floor 2 x 2 (two triangles) and a 1 x 0.5 wall standing on it at y = 1, facing -y.
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  test::addShape(d, "floor", makeRectangle(), DMat4(1.0), mat);
  // Rectangle [-1,1]^2 in z=0 -> rotate to the plane y = 1 with normal -y, scaled 0.5 x 0.25.
  DMat4 wall = test::translateMatrix(0.0, 1.0, 0.25) * glm::rotate(DMat4(1.0), kPiD / 2, DVec3(1, 0, 0)) *
               test::scaleMatrix(0.5, 0.25, 1.0);
  test::addShape(d, "wall", makeRectangle(), wall, mat);
  auto scene = prepareScene(d);
  ElementMeshOptions mo;
  mo.maxElementArea = 0.01;
  ElementMesh mesh(*scene, mo);
  FormFactorOptions fo;
  fo.rulePoints = 7;
  fo.raysPerPoint = 0;
  FormFactorEstimator est(*scene, mesh, fo);
  // Sum over the element pairs of the two shapes: A_floor F_fw vs A_wall F_wf.
  double afw = 0.0, awf = 0.0;
  const auto leaves = mesh.collectLeaves();
  for (int32_t i : leaves)
    for (int32_t j : leaves) {
      const ElementNode& a = mesh.node(i);
      const ElementNode& b = mesh.node(j);
      if (a.shape != 0 || b.shape != 1) continue;
      afw += a.area * est.estimate(i, 0, j, 0).f;
      awf += b.area * est.estimate(j, 0, i, 0).f;
    }
  ASSERT_GT(afw, 0.0);
  EXPECT_NEAR(afw / awf, 1.0, 1e-3) << afw << " vs " << awf;
}

TEST(FormFactor, OccluderBlocksItsShare) {
  // Two parallel unit squares one apart with a large opaque plate between them.
  SceneDesc d;
  const int mat = test::addMaterial(d, "white", Rgb(0.5f));
  const int black = test::addMaterial(d, "black", Rgb(0.0f));
  test::addShape(d, "floor", makeRectangle(), test::scaleMatrix(0.5, 0.5, 1), mat);
  test::addShape(d, "ceiling", makeRectangle(),
                 test::translateMatrix(0, 0, 1) * glm::rotate(DMat4(1.0), kPiD, DVec3(1, 0, 0)) *
                     test::scaleMatrix(0.5, 0.5, 1),
                 mat);
  test::addShape(d, "plate", makeRectangle(), test::translateMatrix(0, 0, 0.5) * test::scaleMatrix(5, 5, 1),
                 black);
  auto scene = prepareScene(d);
  ElementMesh mesh(*scene, {});
  FormFactorEstimator est(*scene, mesh, {});
  const auto leaves = mesh.collectLeaves();
  ASSERT_EQ(leaves.size(), 4u);  // the plate has no diffuse part
  const FormFactorSample f = est.estimate(leaves[0], 0, leaves[2], 0);
  EXPECT_GT(f.unoccluded, 0.01);
  EXPECT_EQ(f.f, 0.0);
  EXPECT_GT(f.rays, 0u);
}

}  // namespace
}  // namespace radray
