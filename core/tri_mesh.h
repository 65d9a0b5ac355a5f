// A triangle mesh in object space: what every shape becomes before it is placed.
#pragma once

#include <string>
#include <vector>

#include "core/math.h"

namespace radray {

struct TriMesh {
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;   ///< per vertex, unit; empty = faceted (use geometric normals)
  std::vector<Vec2> uvs;       ///< per vertex; empty = no texture coordinates
  std::vector<UVec3> indices;  ///< counter-clockwise seen from the front side

  size_t triangleCount() const { return indices.size(); }
  bool hasNormals() const { return !normals.empty(); }
  bool hasUvs() const { return !uvs.empty(); }
};

/// Object-space tessellations of the analytic shapes (Mitsuba's conventions).
/// Rectangle: [-1,1]^2 in z = 0, normal +z, uv in [0,1]^2.
TriMesh makeRectangle();
/// Box: [-1,1]^3, outward normals, 12 triangles with face-constant normals.
TriMesh makeBox();
/// Disk: radius 1 in z = 0, normal +z, `segments` triangles around the centre.
TriMesh makeDisk(int segments = 64);
/// Sphere: unit radius at the origin, outward smooth normals, lat-long uv.
TriMesh makeSphere(int segmentsU = 96, int segmentsV = 48);
/// Height field: z = heights[j * nx + i] over a regular grid spanning x in [x0,x1],
/// y in [y0,y1] (nx, ny >= 2), with normals from central differences, uv in [0,1]^2.
TriMesh makeHeightField(const std::vector<float>& heights, int nx, int ny, float x0, float x1, float y0,
                        float y1);

/// Vertex normals for a mesh that has none: face normals weighted by the angle at the
/// vertex (Thuermer and Wuethrich 1998, as Mitsuba's Mesh::recompute_vertex_normals);
/// a vertex of only degenerate faces gets +z.
void computeVertexNormals(TriMesh& mesh);

}  // namespace radray
