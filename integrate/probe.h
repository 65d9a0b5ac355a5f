// Probes: irradiance at given points and normals, split into the direct part (lamps and
// area emitters, sampled like the ray pass does) and the interreflected part (a
// cosine-weighted gather over the radiosity solution, plus the ambient light where the
// rays escape): how a lighting engineer checks a solution against a meter.
#pragma once

#include <string>
#include <vector>

#include "radiosity/solution.h"
#include "radray/radray.h"
#include "raytrace/integrator.h"
#include "raytrace/prepared_scene.h"

namespace radray {

struct ProbePoint {
  Vec3 p{0.0f};
  Vec3 n{0.0f, 0.0f, 1.0f};  ///< unit
};

/// Irradiance W/m^2 per channel on the side of the probe's normal.
struct ProbeValue {
  Rgb direct{0.0f};    ///< from point / spot / directional lamps and area emitters
  Rgb indirect{0.0f};  ///< interreflected: the solution's B - B_emitted seen by the gather, plus ambient
};

/// Reads a points file: header exactly `x,y,z,nx,ny,nz`, then one point a line (blank
/// lines skipped; normals normalised). Throws Error "FILE:LINE: what is wrong".
std::vector<ProbePoint> readProbePoints(const std::string& path);

struct ProbeSettings {
  int directSamples = 4096;
  int gatherRays = 4096;  ///< rounded up to a square (stratified grid)
  uint64_t seed = 0;
};

/// Direct: the mean of `directSamples` estimateDirect() calls (raytrace/direct.h) with
/// a white Lambertian material (k_d = 1), times pi: E = pi L_reflected. Interreflected:
/// E = pi / N sum_k L(w_k) over N stratified cosine-weighted directions, L = (B -
/// B_emitted) / pi of the side the ray hits, or the environment's radiance when it
/// escapes. `solution` may be null (interreflected is then the ambient part only).
/// Points are offset off any surface they lie on by 4e-6 of the scene's size.
std::vector<ProbeValue> probeIrradiance(const PreparedScene& scene, const RadiositySolution* solution,
                                        const std::vector<ProbePoint>& points, const ProbeSettings& settings,
                                        RayCounters& counters, const RenderContext& context = {});

/// The output CSV: header x,y,z,direct_r,direct_g,direct_b,indirect_r,indirect_g,indirect_b.
std::string probeCsv(const std::vector<ProbePoint>& points, const std::vector<ProbeValue>& values);

}  // namespace radray
