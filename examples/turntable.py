#!/usr/bin/env python3
"""A turntable of a scene built in memory from numpy arrays, notebook style: build, plan,
solve once, render 8 views on a circle, write a 4 x 2 contact sheet PNG.

    PYTHONPATH=build/python /usr/bin/python3 examples/turntable.py --out sheet.png
"""
import argparse
import math

import numpy as np

import radray

# %% The scene: a grey room (a box seen from inside), a red block from numpy arrays, a
# mirror sphere and a ceiling lamp; the same room as examples/turntable.cpp.
def placed(sx, sy, sz, tx, ty, tz):
    return np.array([[sx, 0, 0, tx], [0, sy, 0, ty], [0, 0, sz, tz], [0, 0, 0, 1]], dtype=np.float64)


def build_room():
    b = radray.SceneBuilder("turntable room")
    b.add_material("grey", kd=0.7)
    b.add_material("red", kd=[0.7, 0.15, 0.1])
    b.add_material("mirror", kr=0.9)
    b.add_shape("box", "room", material="grey", flip_normals=True, to_world=placed(3, 1.5, 3, 0, 1.5, 0))
    corners = np.array([[x, y, z] for y in (0, 1) for (x, z) in ((-.5, -.5), (.5, -.5), (.5, .5), (-.5, .5))],
                       dtype=np.float32)
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6], [0, 4, 5], [0, 5, 1], [1, 5, 6], [1, 6, 2],
                      [2, 6, 7], [2, 7, 3], [3, 7, 4], [3, 4, 0]], dtype=np.uint32)
    b.add_mesh("block", corners, faces, material="red")
    b.add_shape("sphere", "ball", material="mirror", to_world=placed(0.4, 0.4, 0.4, 1.2, 0.4, 0.6))
    lamp = np.array([[0.5, 0, 0, 0], [0, 0, -1, 2.99], [0, 0.5, 0, 0], [0, 0, 0, 1]], dtype=np.float64)
    b.add_shape("rectangle", "lamp", emission=20.0, to_world=lamp)
    b.set_camera(radray.Camera(eye=[0, 1.5, 2.8], target=[0, 0.5, 0]))
    return b


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="contact_sheet.png")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=16)
    args = ap.parse_args()

    # %% Plan and solve once.
    session = build_room().session(method="hybrid", width=args.size, height=args.size, spp=args.spp)
    for what, modelled, why in session.plan.decisions:
        print(f"plan: {what}: {'modelled' if modelled else 'skipped'} ({why})")
    session.solve()
    print(f"solved in {session.stats['stages'].get('radiosity', 0.0):.2f} s")

    # %% 8 views on a circle around the block; no view re-solves.
    views = []
    for i in range(8):
        a = 2 * math.pi * i / 8
        cam = radray.Camera(eye=[2.6 * math.sin(a), 1.6, 2.6 * math.cos(a)], target=[0, 0.5, 0], fov=60)
        img = session.render(camera=cam)
        assert "radiosity" not in img.stats["stages"]
        views.append(img.rgb)  # a numpy view of the image, no copy
        print(f"view {i}: {img.stats['stages']['render']:.2f} s")

    # %% The contact sheet: 2 rows of 4.
    rows = [np.concatenate(views[r * 4:(r + 1) * 4], axis=1) for r in range(2)]
    sheet = np.concatenate(rows, axis=0)
    radray.write_image(sheet, args.out)
    print(f"wrote {args.out} ({sheet.shape[1]} x {sheet.shape[0]})")


if __name__ == "__main__":
    main()
