// Baking: the lit element mesh of a radiosity solution, exported through assimp with
// per-vertex radiance as vertex colours, so that other tools show the baked light.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

#include "radiosity/radiosity.h"
#include "radray/radray.h"
#include "raytrace/prepared_scene.h"

namespace radray {

struct BakeCounts {
  size_t meshes = 0;           ///< one per shape with elements
  size_t vertices = 0;         ///< distinct (shape, position, normal to ~1 degree) vertices
  size_t triangles = 0;        ///< element leaves
  size_t clampedVertices = 0;  ///< PLY: vertices with a colour channel above 1 before clamping
};

/// The colour written for radiosity B (W/m^2): B / pi * 2^exposure, then (colors
/// "srgb") clamped to [0, 1] and sRGB-encoded. Throws Error for an unknown encoding.
Rgb bakeColor(const Rgb& radiosity, const BakeOptions& options);

/// Writes the leaves of `solution` (world-space triangles) with Gouraud vertex colours
/// to `path`: ".ply" (assimp's "ply" exporter, ASCII, uchar red green blue alpha per
/// vertex: the colour clamped to [0, 1] and rounded to the nearest 1/255) or ".glb"
/// ("glb2", COLOR_0 as float RGBA, not clamped in "linear"). One mesh per shape, named by the shape's id.
/// Each shape is written with the side that carries more light (the front unless its
/// back side's area-weighted radiosity is larger; a back side is written with reversed
/// winding, so its normal faces the lit side). Written to a temporary file and renamed.
BakeCounts writeBakedMesh(const PreparedScene& scene, const RadiositySolution& solution,
                          const std::string& path, const BakeOptions& options);

}  // namespace radray
