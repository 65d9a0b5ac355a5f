#!/usr/bin/env python3
"""The stage API's costs (issue 19), through the Python module: load + prepare, one
solve, then views at no solve cost, and a lamp edit against a fresh session of the
edited scene. The edit re-solves by linearity over the kept links (the session keeps
the hierarchical solver's state; the decision "radiosity re-solve" says which path ran);
the fresh session meshes, refines and solves the edited scene from the start. Ratios
within one run; the machine is shared.

    PYTHONPATH=build/python /usr/bin/python3 bench/session_walkthrough.py [SCENE] [--runs N]
        [--edit-emission ID R G B | --edit-lamp I R G B] [--views 3] [--size 256] [--spp 16]
        [--stages]

Columns: the re-solve's "radiosity" stage over the fresh session's (radiosity_ratio),
the whole edit + render over the fresh session's load + solve + render (edit_over_fresh),
and the edited image against the fresh one: relMSE over R, G, B (mean of
(x - r)^2 / (r^2 + 0.01)) and whether they are bit-identical.
"""
import argparse
import time

import numpy as np

import radray


def rel_mse(x, r):
    x = x[..., :3].astype(np.float64)
    r = r[..., :3].astype(np.float64)
    return float(np.mean((x - r) ** 2 / (r * r + 0.01)))


def decision(stats, what):
    for w, text in stats["decisions"]:
        if w == what:
            return text
    return ""


def run(a):
    t = time.monotonic
    opts = dict(method="hybrid", width=a.size, height=a.size, spp=a.spp)

    def edit(session):
        if a.edit_lamp:
            session.set_lamp_power(int(a.edit_lamp[0]), [float(v) for v in a.edit_lamp[1:]])
        else:
            session.set_emission(a.edit_emission[0], [float(v) for v in a.edit_emission[1:]])

    t0 = t()
    s = radray.load(a.scene, **opts)
    load = t() - t0
    t0 = t()
    s.solve()
    solve = t() - t0
    views = []
    for x in (-0.6, 0.0, 0.6)[: a.views]:
        t0 = t()
        s.render(camera=radray.Camera(eye=[x, 1.0, 5.0], target=[0, 1, 0], fov=30))
        views.append(t() - t0)
    t0 = t()
    edit(s)
    edited = np.asarray(s.render())
    edit_s = t() - t0
    st = s.stats
    path = "linear" if decision(st, "radiosity re-solve").startswith("modelled") else "full"
    resolve = st["stages"].get("radiosity", 0.0)
    t0 = t()
    f = radray.load(a.scene, **opts)
    edit(f)
    fresh_img = np.asarray(f.render())
    fresh = t() - t0
    fresh_solve = f.stats["stages"].get("radiosity", 0.0)
    state_mb = s.stats["counters"].get("radiosity.state_mb", 0)
    if a.stages:  # where the edited session's and the fresh one's seconds went
        for name, stats in (("edited", st), ("fresh", f.stats)):
            parts = ", ".join(f"{k} {v:.3f}" for k, v in stats["stages"].items() if v > 0.0)
            print(f"# {name}: {parts}", flush=True)
    return dict(load=load, solve=solve, views=views, edit=edit_s, fresh=fresh, resolve=resolve,
                fresh_solve=fresh_solve, rel_mse=rel_mse(edited, fresh_img),
                same=edited.tobytes() == fresh_img.tobytes(), path=path, state_mb=state_mb)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scene", nargs="?", default="scenes/cornell-box/scene.xml")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--spp", type=int, default=16)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--views", type=int, default=3)
    ap.add_argument("--edit-emission", nargs=4, metavar=("ID", "R", "G", "B"))
    ap.add_argument("--edit-lamp", nargs=4, metavar=("I", "R", "G", "B"))
    ap.add_argument("--stages", action="store_true", help="print each session's stage seconds")
    a = ap.parse_args()
    if not a.edit_lamp and not a.edit_emission:
        a.edit_emission = ["Light", "8.5", "6.0", "2.0"]
    print("run,load_s,solve_s,view_mean_s,view_over_solve_plus_view,path,state_mb,resolve_s,fresh_solve_s,"
          "radiosity_ratio,edit_over_fresh,rel_mse_vs_fresh,bit_identical")
    for r in range(a.runs):
        m = run(a)
        v = sum(m["views"]) / len(m["views"]) if m["views"] else 0.0
        print(f"{r},{m['load']:.3f},{m['solve']:.3f},{v:.3f},{v / (m['solve'] + v):.3f},{m['path']},"
              f"{m['state_mb']},{m['resolve']:.3f},{m['fresh_solve']:.3f},"
              f"{m['resolve'] / m['fresh_solve']:.3f},{m['edit'] / m['fresh']:.3f},{m['rel_mse']:.3g},"
              f"{m['same']}", flush=True)


if __name__ == "__main__":
    main()
