"""The Python module (docs/python.md): known answers, bit-identity between a file and
the same scene built from numpy arrays, zero-copy images, progress, cancellation from a
second thread and KeyboardInterrupt. Run by ctest (test Python.pytest)."""
import _thread
import os
import threading
import time

import numpy as np
import pytest

import radray

SRC = os.environ.get("RADRAY_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
FURNACE = os.path.join(SRC, "scenes", "hard", "furnace_099.json")
CORNELL = os.path.join(SRC, "scenes", "cornell-mirror", "scene.json")
SMALL = dict(width=32, height=32, spp=2, elements=96, vertex_gather=16)

# radray's unit rectangle and box (core/shapes.cpp: Mitsuba's conventions), as arrays.
CORNERS = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float32)


def quad_indices(base):
    return [[base, base + 1, base + 2], [base, base + 2, base + 3]]


def rectangle_arrays():
    pos = np.zeros((4, 3), np.float32)
    pos[:, :2] = CORNERS
    nrm = np.tile(np.float32([0, 0, 1]), (4, 1))
    uv = 0.5 * CORNERS + 0.5
    return pos, np.array(quad_indices(0), np.uint32), nrm, uv


def box_arrays():
    faces = [([1, 0, 0], [0, 1, 0], [0, 0, 1]), ([-1, 0, 0], [0, 0, 1], [0, 1, 0]),
             ([0, 1, 0], [0, 0, 1], [1, 0, 0]), ([0, -1, 0], [1, 0, 0], [0, 0, 1]),
             ([0, 0, 1], [1, 0, 0], [0, 1, 0]), ([0, 0, -1], [0, 1, 0], [1, 0, 0])]
    pos, nrm, uv, idx = [], [], [], []
    for n, u, v in faces:
        n, u, v = (np.float32(a) for a in (n, u, v))
        idx += quad_indices(len(pos))
        for s, t in CORNERS:
            pos.append(n + s * u + t * v)
            nrm.append(n)
            uv.append([0.5 * s + 0.5, 0.5 * t + 0.5])
    return (np.array(pos, np.float32), np.array(idx, np.uint32), np.array(nrm, np.float32),
            np.array(uv, np.float32))


def add(builder, kind, id, **kw):
    pos, idx, nrm, uv = rectangle_arrays() if kind == "rectangle" else box_arrays()
    builder.add_mesh(id, pos, idx, normals=nrm, uvs=uv, **kw)


def furnace_builder():
    b = radray.SceneBuilder("furnace")
    b.add_material("wall", kd=0.99)
    add(b, "box", "furnace", material="wall", emission=1.0, flip_normals=True)
    b.set_camera(radray.Camera(eye=[0.1, -0.2, 0.05], target=[0.4, 0.3, 1.0], up=[0, 1, 0], fov=90))
    b.set_film(8, 8)
    b.set_render(spp=4, mirror_depth=65536)
    return b


def m4(*v):
    return np.array(v, dtype=np.float64).reshape(4, 4)


def cornell_builder(light=(17, 12, 4)):
    """scenes/cornell-mirror/scene.json, every mesh from numpy arrays."""
    b = radray.SceneBuilder("cornell (arrays)")
    b.add_material("left", kd=[0.63, 0.065, 0.05])
    b.add_material("right", kd=[0.14, 0.45, 0.091])
    b.add_material("white", kd=[0.725, 0.71, 0.68])
    b.add_material("mirror", kr=1.0)
    b.add_material("glossy", kd=[0.45, 0.44, 0.42], ks=0.35, ns=60, phong="energy")
    b.add_material("light")
    add(b, "rectangle", "Floor", material="white", to_world=m4(
        -4.37114e-008, 1, 4.37114e-008, 0, 0, -8.74228e-008, 2, 0, 1, 4.37114e-008, 1.91069e-015, 0, 0, 0, 0, 1))
    add(b, "rectangle", "Ceiling", material="white", to_world=m4(
        -1, 7.64274e-015, -1.74846e-007, 0, 8.74228e-008, 8.74228e-008, -2, 2, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1))
    add(b, "rectangle", "BackWall", material="white", to_world=m4(
        1.91069e-015, 1, 1.31134e-007, 0, 1, 3.82137e-015, -8.74228e-008, 1, -4.37114e-008, 1.31134e-007, -2, -1,
        0, 0, 0, 1))
    add(b, "rectangle", "RightWall", material="right", to_world=m4(
        4.37114e-008, -1.74846e-007, 2, 1, 1, 3.82137e-015, -8.74228e-008, 1, 3.82137e-015, 1, 2.18557e-007, 0,
        0, 0, 0, 1))
    add(b, "rectangle", "LeftWall", material="left", to_world=m4(
        -4.37114e-008, 8.74228e-008, -2, -1, 1, 3.82137e-015, -8.74228e-008, 1, 0, -1, -4.37114e-008, 0, 0, 0, 0, 1))
    add(b, "box", "ShortBox", material="glossy", to_world=m4(
        0.0851643, 0.289542, 1.31134e-008, 0.328631, 3.72265e-009, 1.26563e-008, -0.3, 0.3, -0.284951, 0.0865363,
        5.73206e-016, 0.374592, 0, 0, 0, 1))
    add(b, "box", "TallBox", material="mirror", to_world=m4(
        0.286776, 0.098229, -2.29282e-015, -0.335439, -4.36233e-009, 1.23382e-008, -0.6, 0.6, -0.0997984, 0.282266,
        2.62268e-008, -0.291415, 0, 0, 0, 1))
    add(b, "rectangle", "Light", material="light", emission=list(light), to_world=m4(
        0.235, -1.66103e-008, -7.80685e-009, -0.005, -2.05444e-008, 3.90343e-009, -0.0893, 1.98, 2.05444e-008, 0.19,
        8.30516e-009, -0.03, 0, 0, 0, 1))
    b.set_camera(radray.Camera(matrix=m4(-1, 0, 0, 0, 0, 1, 0, 1, 0, 0, -1, 6.8, 0, 0, 0, 1), fov=19.5,
                               fov_axis="x"))
    b.set_film(256, 256, filter="tent")
    b.set_render(spp=64, mirror_depth=8)
    return b


def test_render_returns_height_width_3_float32():
    a = radray.render(FURNACE, method="hybrid", width=12, height=8, spp=2, elements=96)
    assert a.shape == (8, 12, 3)
    assert a.dtype == np.float32
    assert abs(a.mean() - 100.0) <= 0.5


def test_furnace_from_numpy_arrays_is_one_hundred():
    img = furnace_builder().session(method="hybrid", elements=96).render()
    rgb = img.rgb
    # B = E / (1 - rho) = 1 / 0.01 = 100
    assert rgb.shape == (8, 8, 3)
    for c in range(3):
        assert abs(rgb[..., c].mean() - 100.0) <= 0.5, rgb[..., c].mean()
    np.testing.assert_array_equal(rgb, furnace_session_from_file())


def furnace_session_from_file():
    return radray.load(FURNACE, method="hybrid", elements=96).render().rgb


@pytest.mark.parametrize("method", ["hybrid", "path"])
def test_file_and_array_built_cornell_box_are_bit_identical(method):
    opts = dict(SMALL, method=method)
    from_file = np.asarray(radray.load(CORNELL, **opts).render())
    built = np.asarray(cornell_builder().session(**opts).render())
    assert from_file.shape[:2] == (32, 32) and from_file.shape == built.shape
    assert from_file[..., 0].mean() > 0.01
    assert from_file.tobytes() == built.tobytes()


def test_images_and_layers_are_views_without_copy():
    img = radray.load(CORNELL, **SMALL).render()
    whole = np.asarray(img)
    assert whole.shape == (img.height, img.width, len(img.channels))
    assert np.shares_memory(whole, np.asarray(img))
    direct = img.layer("direct")
    assert direct.shape == (32, 32, 3)
    assert np.shares_memory(direct, whole)
    k = img.channels.index("direct.R")
    np.testing.assert_array_equal(direct, whole[..., k:k + 3])
    assert img.layer("Z").shape == (32, 32)
    assert "indirect" in img.layers
    # The beauty is the sum of the terms (each light path in one term).
    terms = sum(img.layer(t) for t in ["emission", "direct", "specular", "indirect", "glossy", "reflection"])
    np.testing.assert_allclose(img.rgb, terms, rtol=1e-5, atol=1e-6)
    with pytest.raises(KeyError, match="no layer or channel 'nope'"):
        img.layer("nope")


def test_exr_round_trip_keeps_every_layer(tmp_path):
    img = radray.load(CORNELL, **SMALL).render()
    path = str(tmp_path / "frame.exr")
    img.write(path)
    back = radray.read_image(path)
    assert back.channels == img.channels
    assert np.asarray(back).tobytes() == np.asarray(img).tobytes()


def test_saved_solution_and_vertex_gather_render_the_same_image(tmp_path):
    s = radray.load(CORNELL, **SMALL)
    s.solve()
    sol, gather = str(tmp_path / "s.sol"), str(tmp_path / "g.vg")
    s.save_solution(sol)
    s.save_vertex_gather(gather)
    t = radray.load(CORNELL, solution=sol, vertex_gather_file=gather, **SMALL)
    assert np.asarray(t.render()).tobytes() == np.asarray(s.render()).tobytes()
    assert "vertex gather" not in t.stats["stages"] and "load vertex gather" in t.stats["stages"]


def test_walkthrough_solves_once_and_plan_says_why():
    s = radray.load(CORNELL, **SMALL)
    assert s.plan.method == "hybrid"
    assert s.plan.radiosity_pass and s.plan.mirror_rays and s.plan.solve
    assert ("mirror rays", True, "1 mirror shape(s)") in [(w, m, r[:17]) for w, m, r in s.plan.decisions]
    s.solve()
    stages = list(s.stats["stages"])
    frames = [s.render(camera=radray.Camera(eye=[x, 1.0, 5.0], target=[0, 1, 0], fov=30)) for x in (-0.5, 0.5)]
    assert list(s.stats["stages"]) == stages  # nothing re-solved
    assert all("radiosity" not in f.stats["stages"] for f in frames)
    assert not np.array_equal(frames[0].rgb, frames[1].rgb)


def test_lamp_edit_equals_a_fresh_run():
    # The full path (no solver state kept): a new solve, bit-identical to a fresh session.
    s = radray.load(CORNELL, keep_solver_state=False, **SMALL)
    before = np.asarray(s.render()).copy()
    s.set_emission("Light", [8.5, 6.0, 2.0])
    assert not s.solved  # the cost: the next render solves again
    after = np.asarray(s.render())
    fresh = np.asarray(cornell_builder(light=(8.5, 6.0, 2.0)).session(**SMALL).render())
    assert after.tobytes() == fresh.tobytes()
    assert not np.array_equal(after, before)
    # The default keeps the state: the edit re-solves by linearity over the kept links,
    # close to the fresh session but not its bits (docs/api.md, "Edits after the solve").
    k = radray.load(CORNELL, **SMALL)
    k.solve()
    k.set_emission("Light", [8.5, 6.0, 2.0])
    assert dict(k.stats["decisions"])["radiosity re-solve"].startswith("modelled: by linearity")
    linear = np.asarray(k.render())[..., :3].astype(np.float64)
    assert k.stats["counters"]["radiosity.resolves"] == 1
    r = fresh[..., :3].astype(np.float64)
    assert np.mean((linear - r) ** 2 / (r * r + 0.01)) < 1e-5  # measured 7.7e-7
    with pytest.raises(radray.Error, match="setEmission: the scene has no shape 'Lamp'"):
        s.set_emission("Lamp", 1.0)


def test_progress_is_a_python_callable():
    seen = []
    s = radray.load(CORNELL, progress=seen.append, **SMALL)
    s.render()
    stages = {p.stage for p in seen}
    assert "render" in stages
    assert any(p.stage == "render" and p.fraction == 1.0 for p in seen)
    assert all(0.0 <= p.fraction <= 1.0 for p in seen)


def test_an_exception_in_progress_stops_and_is_raised():
    def boom(p):
        if p.stage == "render":
            raise ValueError("stop here")
    s = radray.load(CORNELL, **SMALL)
    s.set_progress(boom)
    with pytest.raises(ValueError, match="stop here"):
        s.render()
    s.set_progress(None)
    assert not s.render().partial  # the session is usable again


def slow_session():
    # 256 tiles of 32 x 32 pixels at 64 spp: about a minute on 2 cores if not cancelled.
    return radray.load(CORNELL, method="path", width=512, height=512, spp=64, threads=2)


CANCEL_BOUND_S = 5.0  # stated bound: the tiles in flight finish (measured 0.1-0.3 s)


def test_cancel_from_a_second_thread_stops_within_bound():
    s = slow_session()
    started = threading.Event()
    s.set_progress(lambda p: p.stage == "render" and started.set())
    when = {}

    def cancel():
        started.wait()
        when["t"] = time.monotonic()
        s.cancel()
    t = threading.Thread(target=cancel)
    t.start()
    img = s.render()
    latency = time.monotonic() - when["t"]
    t.join()
    print(f"cancel latency {latency:.3f} s")
    assert img.partial
    assert img.metadata["radray:partial"] == "true"
    assert latency < CANCEL_BOUND_S, latency
    rgb = img.rgb
    assert np.isfinite(rgb).all()
    assert (rgb == 0).all(axis=2).any()  # unrendered tiles are black
    s.reset_cancel()
    assert not s.render(width=8, height=8, spp=1).partial


def test_keyboard_interrupt_stops_the_render():
    s = slow_session()
    fired = []

    def interrupt(p):  # Ctrl-C, once, while the render runs
        if p.stage == "render" and not fired:
            fired.append(p)
            _thread.interrupt_main()
    s.set_progress(interrupt)
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        s.render()
    assert time.monotonic() - t0 < 30.0
    s.set_progress(None)
    assert not s.cancelled
    assert not s.render(width=8, height=8, spp=1).partial


def test_keyboard_interrupt_stops_the_solve_and_the_session_solves_again():
    s = radray.load(CORNELL, **SMALL)
    fired = []

    def interrupt(p):
        if p.stage.startswith("radiosity") and not fired:
            fired.append(p.stage)
            _thread.interrupt_main()
    s.set_progress(interrupt)
    with pytest.raises(KeyboardInterrupt):
        s.solve()
    assert fired and not s.solved
    s.set_progress(None)
    s.solve()
    fresh = radray.load(CORNELL, **SMALL).render()
    assert np.asarray(s.render()).tobytes() == np.asarray(fresh).tobytes()


def test_two_sessions_in_two_threads_do_not_share_cancel():
    a = radray.load(CORNELL, method="path", width=128, height=128, spp=512, threads=1)
    b = radray.load(CORNELL, method="path", width=32, height=32, spp=2, threads=1)
    a.set_progress(lambda p: p.stage == "render" and a.cancel())
    out = {}
    ta = threading.Thread(target=lambda: out.__setitem__("a", a.render()))
    tb = threading.Thread(target=lambda: out.__setitem__("b", b.render()))
    ta.start(), tb.start()
    ta.join(), tb.join()
    assert out["a"].partial
    assert not out["b"].partial
    alone = radray.load(CORNELL, method="path", width=32, height=32, spp=2, threads=1).render()
    assert np.asarray(out["b"]).tobytes() == np.asarray(alone).tobytes()


def test_bad_input_names_the_object():
    b = radray.SceneBuilder("py scene")
    with pytest.raises(radray.SceneError, match=r"^py scene: error: shape 'tri': unknown material 'steel'; defined: none$"):
        b.add_mesh("tri", np.zeros((3, 3)), np.array([[0, 1, 2]]), material="steel")
    with pytest.raises(ValueError, match=r"shape 'tri': positions must have shape \(n, 3\)"):
        b.add_mesh("tri", np.zeros((3, 2)), np.array([[0, 1, 2]]))
    b.add_mesh("tri", np.eye(3), np.array([[0, 1, 7]]))
    with pytest.raises(radray.SceneError, match=r"^py scene: error: shape 'tri': triangle 0 uses vertex 7 of 3$"):
        b.session()
    with pytest.raises(TypeError, match="unknown option 'colour'"):
        radray.load(FURNACE, colour=1)
    with pytest.raises(radray.Error, match="unknown method 'raytrace'; valid values: whitted, path, radiosity, hybrid"):
        radray.load(FURNACE, method="raytrace")
