#!/usr/bin/env bash
# Checks build_scene.py's environment-map world against radray's convention: a 128 x 64
# test map (u in red, v in green, a checker in blue, a marker at the top-left) rotated
# 30 degrees about y, seen directly through a 100-degree camera in two directions, by
# radray's path tracer and by Cycles; prints relMSE between the two (bench_image_metrics).
# Usage: bench/cycles/check_envmap.sh [OUT_DIR]   (default out/cycles/envmap)
set -euo pipefail
cd "$(dirname "$0")/../.."
BUILD="${RADRAY_BUILD_DIR:-build}"
OUT="${1:-out/cycles/envmap}"
mkdir -p "$OUT"
# The test map, written by Blender's own Python (no other EXR writer is needed). Its
# values are what Blender's save makes of them (a view transform compresses them; the
# marker does not stay at 5): both renderers read the same file, and what is checked
# is the direction-to-pixel convention, which the gradients and the checker pin down.
blender -b --factory-startup --python-exit-code 1 --python-expr "
import bpy
w, h = 128, 64
img = bpy.data.images.new('env', w, h, float_buffer=True)
img.colorspace_settings.name = 'Linear'
px = [0.0] * (w * h * 4)
for y in range(h):          # Blender rows go bottom-up: row y is image row h - 1 - y
    for x in range(w):
        r = h - 1 - y
        u, v = (x + 0.5) / w, (r + 0.5) / h
        c = (u, v, 1.0 if (x // 16 + r // 16) % 2 else 0.1)
        if x < 8 and r < 8:
            c = (5.0, 0.0, 0.0)
        px[(y * w + x) * 4:(y * w + x) * 4 + 4] = [c[0], c[1], c[2], 1.0]
img.pixels = px
img.filepath_raw = '$OUT/env.exr'
img.file_format = 'OPEN_EXR'
img.save()
" > "$OUT/make_map.log" 2>&1
for view in a b; do
  if [ $view = a ]; then target="0.3, 0.5, -1"; else target="1, -0.4, 0.5"; fi
  cat > "$OUT/scene_$view.json" <<JSON
{
 "camera": {"fov": 100, "look_at": {"eye": [0, 0, 0], "target": [$target], "up": [0, 1, 0]}},
 "film": {"width": 64, "height": 48, "filter": "box"},
 "render": {"spp": 64},
 "environment": {"type": "map", "file": "env.exr", "scale": 2, "transform": {"rotate": {"axis": [0, 1, 0], "angle": 30}}},
 "materials": {"m": {"kd": 0.5}},
 "shapes": [{"type": "rectangle", "id": "far", "material": "m", "transform": {"translate": [0, -100, 0]}}]
}
JSON
  "$BUILD/bin/radray" render "$OUT/scene_$view.json" --method path -o "$OUT/radray_$view.exr" -q
  "$BUILD/bin/radray" export-cycles "$OUT/scene_$view.json" -o "$OUT/cycles_$view.json" > /dev/null
  blender -b --factory-startup --python-exit-code 1 -P bench/cycles/build_scene.py -- \
    "$OUT/cycles_$view.json" "$OUT/cycles_$view" --spp 64 --threads 2 --seed 0 > "$OUT/cycles_$view.log" 2>&1
  "${RADRAY_METRICS:-$BUILD/bin/bench_image_metrics}" "$OUT/radray_$view.exr" "$OUT/cycles_${view}_spp64.exr" | tail -1
done
