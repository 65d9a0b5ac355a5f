#!/usr/bin/env python3
"""The stage API's costs (issue 19), through the Python module: load + prepare, one
solve, then views at no solve cost, and a lamp edit (re-prepare + re-solve) against a
fresh session of the edited scene. Ratios within one run; the machine is shared.

    PYTHONPATH=build/python /usr/bin/python3 bench/session_walkthrough.py [SCENE] [--runs N]
"""
import argparse
import time

import numpy as np

import radray


def run(scene, size, spp):
    t = time.monotonic
    t0 = t()
    s = radray.load(scene, method="hybrid", width=size, height=size, spp=spp)
    load = t() - t0
    t0 = t()
    s.solve()
    solve = t() - t0
    views = []
    for x in (-0.6, 0.0, 0.6):
        t0 = t()
        s.render(camera=radray.Camera(eye=[x, 1.0, 5.0], target=[0, 1, 0], fov=30))
        views.append(t() - t0)
    t0 = t()
    s.set_emission("Light", [8.5, 6.0, 2.0])
    edited = np.asarray(s.render())
    edit = t() - t0
    t0 = t()
    f = radray.load(scene, method="hybrid", width=size, height=size, spp=spp)
    f.set_emission("Light", [8.5, 6.0, 2.0])
    fresh_img = np.asarray(f.render())
    fresh = t() - t0
    return load, solve, views, edit, fresh, edited.tobytes() == fresh_img.tobytes()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default="scenes/cornell-box/scene.xml")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--runs", type=int, default=3)
    a = ap.parse_args()
    print("run,load_s,solve_s,view_mean_s,view_over_solve_plus_view,edit_over_fresh,edit_equals_fresh")
    for r in range(a.runs):
        load, solve, views, edit, fresh, same = run(a.scene, a.size, a.spp)
        v = sum(views) / len(views)
        print(f"{r},{load:.3f},{solve:.3f},{v:.3f},{v / (solve + v):.3f},{edit / fresh:.3f},{same}")


if __name__ == "__main__":
    main()
