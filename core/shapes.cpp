// Object-space tessellations of the analytic shapes (Mitsuba's conventions; see tri_mesh.h).
#include <algorithm>
#include <cmath>
#include <string>

#include "core/tri_mesh.h"
#include "radray/error.h"

namespace radray {

namespace {

constexpr double kPiD = 3.14159265358979323846;

void addQuad(TriMesh& m, uint32_t a, uint32_t b, uint32_t c, uint32_t d) {
  // a, b, c, d counter-clockwise seen from the front.
  m.indices.emplace_back(a, b, c);
  m.indices.emplace_back(a, c, d);
}

}  // namespace

TriMesh makeRectangle() {
  TriMesh m;
  const Vec2 corners[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const Vec2& c : corners) {
    m.positions.emplace_back(c.x, c.y, 0.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
    m.uvs.emplace_back(0.5f * c.x + 0.5f, 0.5f * c.y + 0.5f);  // Mitsuba: uv = (p + 1) / 2
  }
  addQuad(m, 0, 1, 2, 3);
  return m;
}

TriMesh makeBox() {
  TriMesh m;
  // Per face: outward normal n and tangents (u, v) with cross(u, v) = n, so the corners
  // n + s u + t v taken (s, t) = (-1,-1), (1,-1), (1,1), (-1,1) run counter-clockwise outside.
  struct Face {
    Vec3 n, u, v;
  };
  const Face faces[6] = {
      {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
      {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
      {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}}, {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}},
  };
  const Vec2 st[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (const Face& f : faces) {
    const auto base = static_cast<uint32_t>(m.positions.size());
    for (const Vec2& c : st) {
      m.positions.push_back(f.n + c.x * f.u + c.y * f.v);
      m.normals.push_back(f.n);
      m.uvs.emplace_back(0.5f * c.x + 0.5f, 0.5f * c.y + 0.5f);
    }
    addQuad(m, base, base + 1, base + 2, base + 3);
  }
  return m;
}

TriMesh makeDisk(int segments) {
  if (segments < 3) throw Error("makeDisk: segments must be >= 3, got " + std::to_string(segments));
  TriMesh m;
  // Mitsuba's polar uv = (r, phi / 2 pi). The rim repeats its first vertex at phi = 2 pi
  // (the uv seam) and each triangle has its own centre vertex, so v stays exact per wedge.
  for (int k = 0; k <= segments; ++k) {
    const double phi = 2.0 * kPiD * (k == segments ? 0 : k) / segments;
    m.positions.emplace_back(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)), 0.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
    m.uvs.emplace_back(1.0f, static_cast<float>(k) / segments);
  }
  const auto centre0 = static_cast<uint32_t>(m.positions.size());
  for (int k = 0; k < segments; ++k) {
    m.positions.emplace_back(0.0f, 0.0f, 0.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
    m.uvs.emplace_back(0.0f, (k + 0.5f) / segments);
    const auto rim = static_cast<uint32_t>(k);
    m.indices.emplace_back(centre0 + rim, rim, rim + 1);
  }
  return m;
}

TriMesh makeSphere(int segmentsU, int segmentsV) {
  if (segmentsU < 3 || segmentsV < 2) {
    throw Error("makeSphere: needs segmentsU >= 3 and segmentsV >= 2, got " + std::to_string(segmentsU) +
                " x " + std::to_string(segmentsV));
  }
  TriMesh m;
  // Mitsuba's uv = (phi / 2 pi, theta / pi), theta measured from +z. Rings 1..V-1 carry
  // U + 1 vertices (the last repeats the first at the seam); each pole triangle has its
  // own apex vertex, so no triangle is degenerate.
  const auto ringVertex = [&](int ring, int j) {
    return static_cast<uint32_t>((ring - 1) * (segmentsU + 1) + j);
  };
  for (int i = 1; i < segmentsV; ++i) {
    const double theta = kPiD * i / segmentsV;
    for (int j = 0; j <= segmentsU; ++j) {
      const double phi = 2.0 * kPiD * (j == segmentsU ? 0 : j) / segmentsU;
      const Vec3 p(static_cast<float>(std::sin(theta) * std::cos(phi)),
                   static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta)));
      m.positions.push_back(p);
      m.normals.push_back(p);
      m.uvs.emplace_back(static_cast<float>(j) / segmentsU, static_cast<float>(i) / segmentsV);
    }
  }
  const auto north0 = static_cast<uint32_t>(m.positions.size());
  for (int j = 0; j < segmentsU; ++j) {
    m.positions.emplace_back(0.0f, 0.0f, 1.0f);
    m.normals.emplace_back(0.0f, 0.0f, 1.0f);
    m.uvs.emplace_back((j + 0.5f) / segmentsU, 0.0f);
  }
  const auto south0 = static_cast<uint32_t>(m.positions.size());
  for (int j = 0; j < segmentsU; ++j) {
    m.positions.emplace_back(0.0f, 0.0f, -1.0f);
    m.normals.emplace_back(0.0f, 0.0f, -1.0f);
    m.uvs.emplace_back((j + 0.5f) / segmentsU, 1.0f);
  }
  for (int j = 0; j < segmentsU; ++j) {
    // Seen from outside, phi grows to the right and theta downwards.
    m.indices.emplace_back(north0 + j, ringVertex(1, j), ringVertex(1, j + 1));
    for (int i = 1; i + 1 < segmentsV; ++i) {
      addQuad(m, ringVertex(i, j), ringVertex(i + 1, j), ringVertex(i + 1, j + 1), ringVertex(i, j + 1));
    }
    m.indices.emplace_back(ringVertex(segmentsV - 1, j), south0 + j, ringVertex(segmentsV - 1, j + 1));
  }
  return m;
}

TriMesh makeHeightField(const std::vector<float>& heights, int nx, int ny, float x0, float x1, float y0,
                        float y1) {
  if (nx < 2 || ny < 2) {
    throw Error("makeHeightField: needs at least 2 x 2 samples, got " + std::to_string(nx) + " x " +
                std::to_string(ny));
  }
  if (heights.size() != static_cast<size_t>(nx) * static_cast<size_t>(ny)) {
    throw Error("makeHeightField: " + std::to_string(heights.size()) + " heights for a " +
                std::to_string(nx) + " x " + std::to_string(ny) + " grid");
  }
  if (!(x1 > x0) || !(y1 > y0) || !std::isfinite(x1 - x0) || !std::isfinite(y1 - y0)) {
    throw Error("makeHeightField: the extent must satisfy x0 < x1 and y0 < y1");
  }
  for (float h : heights) {
    if (!std::isfinite(h)) throw Error("makeHeightField: a height is not finite");
  }
  const auto at = [&](int i, int j) { return heights[static_cast<size_t>(j) * nx + i]; };
  const auto xOf = [&](int i) { return x0 + (x1 - x0) * (static_cast<float>(i) / (nx - 1)); };
  const auto yOf = [&](int j) { return y0 + (y1 - y0) * (static_cast<float>(j) / (ny - 1)); };

  TriMesh m;
  m.positions.reserve(heights.size());
  m.normals.reserve(heights.size());
  m.uvs.reserve(heights.size());
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      // Central differences inside, one-sided on the border: n = normalize(-dz/dx, -dz/dy, 1).
      const int il = i > 0 ? i - 1 : i, ir = i + 1 < nx ? i + 1 : i;
      const int jl = j > 0 ? j - 1 : j, jr = j + 1 < ny ? j + 1 : j;
      const double dzdx = (double(at(ir, j)) - at(il, j)) / (double(xOf(ir)) - xOf(il));
      const double dzdy = (double(at(i, jr)) - at(i, jl)) / (double(yOf(jr)) - yOf(jl));
      const glm::dvec3 n = glm::normalize(glm::dvec3(-dzdx, -dzdy, 1.0));
      m.positions.emplace_back(xOf(i), yOf(j), at(i, j));
      m.normals.emplace_back(Vec3(n));
      m.uvs.emplace_back(static_cast<float>(i) / (nx - 1), static_cast<float>(j) / (ny - 1));
    }
  }
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const auto v = [&](int di, int dj) { return static_cast<uint32_t>((j + dj) * nx + i + di); };
      addQuad(m, v(0, 0), v(1, 0), v(1, 1), v(0, 1));
    }
  }
  return m;
}

void computeVertexNormals(TriMesh& m) {
  std::vector<DVec3> acc(m.positions.size(), DVec3(0.0));
  for (const UVec3& t : m.indices) {
    const DVec3 p[3] = {DVec3(m.positions[t[0]]), DVec3(m.positions[t[1]]), DVec3(m.positions[t[2]])};
    DVec3 n = glm::cross(p[1] - p[0], p[2] - p[0]);
    const double len = glm::length(n);
    if (!(len > 0.0)) continue;
    n /= len;
    for (int k = 0; k < 3; ++k) {
      const DVec3 d0 = glm::normalize(p[(k + 1) % 3] - p[k]);
      const DVec3 d1 = glm::normalize(p[(k + 2) % 3] - p[k]);
      const double angle = std::acos(std::clamp(glm::dot(d0, d1), -1.0, 1.0));
      if (std::isfinite(angle)) acc[t[k]] += n * angle;
    }
  }
  m.normals.resize(m.positions.size());
  for (size_t i = 0; i < acc.size(); ++i) {
    const double len = glm::length(acc[i]);
    m.normals[i] = len > 0.0 ? Vec3(acc[i] / len) : Vec3(0.0f, 0.0f, 1.0f);
  }
}

}  // namespace radray
