# Rebuilds a radray scene in Blender's Cycles and renders it with unbiased settings.
# Run headless (bench/cycles/run_cycles.sh does):
#
#   blender -b --factory-startup --python-exit-code 1 -P bench/cycles/build_scene.py -- \
#       EXPORT.json OUT_PREFIX --spp 16,64,256 [--threads 2] [--seed 0] [--point-scale K] [--sun-scale K]
#
# EXPORT.json is `radray export-cycles SCENE -o EXPORT.json --width W --height H`: the
# prepared scene's world-space triangles, materials, lamps and camera. Writes, per sample
# count N, OUT_PREFIX_spp<N>.exr (linear float RGB, box filter) and appends one JSON line
# per render to OUT_PREFIX.jsonl with the timings. Settings and unit conversions:
# bench/cycles/README.md. Anything Cycles cannot express exactly is printed as
# "cycles-export: approx: ..." and recorded in the JSONL; what it cannot express at all
# is an error (exit code 1).
import json
import math
import sys
import time

import bpy
from mathutils import Matrix, Vector

T_SCRIPT_START = time.time()

# Radiometric conversions, measured in bench/cycles/README.md ("Units"):
# a Cycles point/spot lamp of power P [W] (radius 0) has radiant intensity P / (4 pi) W/sr,
# so P = 4 pi I; a sun of strength S has irradiance S W/m^2; an emission shader of
# strength 1 and colour c has radiance c W/(m^2 sr); a world background c has radiance c.
POINT_WATTS_PER_W_SR = 4.0 * math.pi
SUN_STRENGTH_PER_W_M2 = 1.0


def fail(msg):
    print("cycles-export: error: " + msg, file=sys.stderr)
    sys.exit(1)


def parse_args(argv):
    if "--" not in argv:
        fail("usage: blender -b -P build_scene.py -- EXPORT.json OUT_PREFIX --spp N[,N...]")
    a = argv[argv.index("--") + 1:]
    opts = {"spp": [64], "threads": 2, "seed": 0, "point_scale": POINT_WATTS_PER_W_SR,
            "sun_scale": SUN_STRENGTH_PER_W_M2, "max_bounces": 64}
    pos = []
    i = 0
    while i < len(a):
        k = a[i]
        if k == "--spp":
            opts["spp"] = [int(x) for x in a[i + 1].split(",")]
            i += 2
        elif k in ("--threads", "--seed", "--max-bounces"):
            opts[k[2:].replace("-", "_")] = int(a[i + 1])
            i += 2
        elif k in ("--point-scale", "--sun-scale"):
            opts[k[2:].replace("-", "_")] = float(a[i + 1])
            i += 2
        else:
            pos.append(k)
            i += 1
    if len(pos) != 2:
        fail("need EXPORT.json and OUT_PREFIX, got %r" % pos)
    return pos[0], pos[1], opts


APPROX = []


def approx(msg):
    if msg not in APPROX:
        APPROX.append(msg)
        print("cycles-export: approx: " + msg)


def clear_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)
    for coll in (bpy.data.meshes, bpy.data.materials, bpy.data.lights, bpy.data.cameras):
        for b in list(coll):
            coll.remove(b)


def rgb_max(c):
    return max(c[0], c[1], c[2])


def normalized_colour(c):
    """(colour with max 1, scale) so that colour * scale = c."""
    m = rgb_max(c)
    if m <= 0.0:
        return (0.0, 0.0, 0.0), 0.0
    return (c[0] / m, c[1] / m, c[2] / m), m


# ---------------------------------------------------------------- camera and film
def setup_camera(scene, cam_j, film):
    data = bpy.data.cameras.new("camera")
    obj = bpy.data.objects.new("camera", data)
    scene.collection.objects.link(obj)
    right, up, fwd, eye = (Vector(cam_j[k]) for k in ("right", "up", "forward", "eye"))
    # Blender cameras look down their local -Z with +Y up and +X to the image's right.
    m = Matrix.Identity(4)
    for r in range(3):
        m[r][0], m[r][1], m[r][2], m[r][3] = right[r], up[r], -fwd[r], eye[r]
    obj.matrix_world = m
    w, h = film["width"], film["height"]
    data.sensor_fit = "HORIZONTAL"
    if cam_j["type"] == "perspective":
        data.type = "PERSP"
        data.lens_unit = "FOV"
        data.angle = 2.0 * math.atan(cam_j["tan_half_x"])
        aspect = (cam_j["tan_half_y"] / cam_j["tan_half_x"]) / (h / w)
    else:
        data.type = "ORTHO"
        data.ortho_scale = 2.0 * cam_j["half_width"]
        aspect = (cam_j["half_height"] / cam_j["half_width"]) / (h / w)
    if abs(aspect - 1.0) > 1e-4:
        fail("non-square pixels (aspect %.6f) are not supported" % aspect)
    data.clip_start = max(cam_j.get("near_clip", 0.0), 1e-5)
    data.clip_end = 1e7
    scene.camera = obj
    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = w, h, 100
    r.pixel_aspect_x = r.pixel_aspect_y = 1.0


# ---------------------------------------------------------------- materials
def socket(node, name):
    return node.inputs[name]


def build_material(name, m, emission, emit_two_sided):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nt = mat.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputMaterial")
    out.target = "CYCLES"
    links = nt.links
    lobes = []

    kd = m["kd"]
    if rgb_max(kd) > 0.0:
        d = nt.nodes.new("ShaderNodeBsdfDiffuse")
        d.inputs["Color"].default_value = (kd[0], kd[1], kd[2], 1.0)
        d.inputs["Roughness"].default_value = 0.0  # Lambert (Oren-Nayar with sigma 0)
        lobes.append(d.outputs["BSDF"])
        if abs(m["nd"] - 1.0) > 1e-6:
            approx("%s: Lambert exponent n_d = %g has no Cycles equivalent; rendered as Lambert (n_d = 1)"
                   % (name, m["nd"]))

    def fresnel_colour(base):
        f = m["fresnel"]
        if f == "none":
            return base
        if f == "schlick":
            f0 = m["f0"]
        else:  # conductor: reflectance at normal incidence, ((eta-1)^2 + k^2) / ((eta+1)^2 + k^2)
            f0 = [((e - 1) ** 2 + k ** 2) / ((e + 1) ** 2 + k ** 2) for e, k in zip(m["eta"], m["k"])]
        approx("%s: Fresnel '%s' taken at normal incidence (F = %s), no angular dependence"
               % (name, f, ", ".join("%.3f" % x for x in f0)))
        return [b * x for b, x in zip(base, f0)]

    ks = m["specular_color"]
    if rgb_max(ks) > 0.0:
        g = nt.nodes.new("ShaderNodeBsdfGlossy")
        if m["model"] == "blinn-phong":
            # Blinn-Phong exponent n -> Beckmann alpha = sqrt(2 / (n + 2)) (Walter et al. 2007).
            alpha = math.sqrt(2.0 / (m["ns"] + 2.0))
            g.distribution = "BECKMANN"
            if m["phong"] == "raw":
                approx("%s: raw Blinn-Phong (the text's non-physical k_s (N.H)^n_s lobe) rendered as a "
                       "Beckmann microfacet lobe of albedo ~k_s, alpha %.3f" % (name, alpha))
            else:
                approx("%s: energy-normalised Blinn-Phong (n_s %g) rendered as Beckmann microfacet, "
                       "alpha = sqrt(2/(n_s+2)) = %.3f (same highlight width, Smith shadowing added)"
                       % (name, m["ns"], alpha))
            colour = ks
        else:
            alpha = m["alpha"]
            g.distribution = "BECKMANN" if m["distribution"] == "beckmann" else "GGX"
            if m["model"] == "cook-torrance":
                approx("%s: Cook-Torrance V-cavity masking rendered with Cycles' Smith masking" % name)
            colour = fresnel_colour(ks)
        g.inputs["Roughness"].default_value = math.sqrt(alpha)  # Cycles squares it: alpha = r^2
        g.inputs["Color"].default_value = (colour[0], colour[1], colour[2], 1.0)
        lobes.append(g.outputs["BSDF"])

    kr = m["kr"]
    if rgb_max(kr) > 0.0:
        g = nt.nodes.new("ShaderNodeBsdfGlossy")
        g.distribution = "SHARP"  # perfect mirror (roughness 0)
        c = fresnel_colour(kr)
        g.inputs["Color"].default_value = (c[0], c[1], c[2], 1.0)
        lobes.append(g.outputs["BSDF"])

    glass = m.get("glass", "none")
    if glass != "none":
        tr, rf = m["glass_transmittance"], m["glass_reflectance"]
        if glass == "dielectric":
            # Cycles' Glass BSDF, sharp: Fresnel reflection and refraction of index ior (its
            # colour tints both lobes; radray tints them apart).
            g = nt.nodes.new("ShaderNodeBsdfGlass")
            g.distribution = "SHARP"
            g.inputs["IOR"].default_value = m["ior"]
            g.inputs["Color"].default_value = (tr[0], tr[1], tr[2], 1.0)
            if any(abs(a - b) > 1e-6 for a, b in zip(tr, rf)):
                approx("%s: glass reflectance tint %s differs from its transmittance %s; Cycles' Glass BSDF "
                       "tints both by the transmittance" % (name, rf, tr))
            lobes.append(g.outputs["BSDF"])
        else:
            # A thin pane: straight-through Transparent BSDF and a sharp mirror, mixed by a
            # single face's Fresnel (Cycles has no two-face R' = 2R / (1 + R)).
            fr = nt.nodes.new("ShaderNodeFresnel")
            fr.inputs["IOR"].default_value = m["ior"]
            t = nt.nodes.new("ShaderNodeBsdfTransparent")
            t.inputs["Color"].default_value = (tr[0], tr[1], tr[2], 1.0)
            r = nt.nodes.new("ShaderNodeBsdfGlossy")
            r.distribution = "SHARP"
            r.inputs["Color"].default_value = (rf[0], rf[1], rf[2], 1.0)
            mix = nt.nodes.new("ShaderNodeMixShader")
            links.new(fr.outputs["Fac"], mix.inputs["Fac"])
            links.new(t.outputs["BSDF"], mix.inputs[1])
            links.new(r.outputs["BSDF"], mix.inputs[2])
            approx("%s: thin glass approximated by one face's Fresnel mix of transparent and mirror" % name)
            lobes.append(mix.outputs["Shader"])

    def add(a, b):
        n = nt.nodes.new("ShaderNodeAddShader")
        links.new(a, n.inputs[0])
        links.new(b, n.inputs[1])
        return n.outputs["Shader"]

    surf = None
    for l in lobes:
        surf = l if surf is None else add(surf, l)

    geom = None
    if surf is not None and not m["two_sided"]:
        # One-sided: the back side is black (nothing reflects there).
        geom = nt.nodes.new("ShaderNodeNewGeometry")
        mix = nt.nodes.new("ShaderNodeMixShader")
        links.new(geom.outputs["Backfacing"], mix.inputs["Fac"])
        links.new(surf, mix.inputs[1])  # input 2 unconnected: no closure
        surf = mix.outputs["Shader"]

    if rgb_max(emission) > 0.0:
        e = nt.nodes.new("ShaderNodeEmission")
        col, s = normalized_colour(emission)
        e.inputs["Color"].default_value = (col[0], col[1], col[2], 1.0)
        e.inputs["Strength"].default_value = s
        em = e.outputs["Emission"]
        if not emit_two_sided:
            if geom is None:
                geom = nt.nodes.new("ShaderNodeNewGeometry")
            mix = nt.nodes.new("ShaderNodeMixShader")
            links.new(geom.outputs["Backfacing"], mix.inputs["Fac"])
            links.new(em, mix.inputs[1])
            em = mix.outputs["Shader"]
        surf = em if surf is None else add(surf, em)

    if surf is None:  # black, non-emitting: a black diffuse (absorbs everything)
        d = nt.nodes.new("ShaderNodeBsdfDiffuse")
        d.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        surf = d.outputs["BSDF"]
    links.new(surf, out.inputs["Surface"])
    if hasattr(mat.cycles, "emission_sampling"):  # Blender 3.5+: sample the emitting side only
        mat.cycles.emission_sampling = "FRONT" if (rgb_max(emission) > 0 and not emit_two_sided) else "AUTO"
    return mat


# ---------------------------------------------------------------- meshes
def build_mesh(scene, s, mat):
    pos, idx, nrm = s["positions"], s["indices"], s["normals"]
    nv, nt = len(pos) // 3, len(idx) // 3
    me = bpy.data.meshes.new(s["id"] or "shape")
    me.vertices.add(nv)
    me.vertices.foreach_set("co", pos)
    me.loops.add(3 * nt)
    me.loops.foreach_set("vertex_index", idx)
    me.polygons.add(nt)
    me.polygons.foreach_set("loop_start", list(range(0, 3 * nt, 3)))
    me.polygons.foreach_set("loop_total", [3] * nt)
    me.update(calc_edges=True)
    smooth = s["shading"] != "flat" and len(nrm) == len(pos)
    me.polygons.foreach_set("use_smooth", [smooth] * nt)
    if smooth:
        if s["shading"] == "gouraud":
            approx("%s: Gouraud shading (lighting at vertices) rendered with interpolated normals (Phong)"
                   % s["id"])
        me.use_auto_smooth = True
        me.normals_split_custom_set_from_vertices([tuple(nrm[3 * i:3 * i + 3]) for i in range(nv)])
    me.materials.append(mat)
    obj = bpy.data.objects.new(s["id"] or "shape", me)
    scene.collection.objects.link(obj)
    return obj


# ---------------------------------------------------------------- lamps and world
def build_light(scene, l, i, opts):
    t = l["type"]
    if t in ("point", "spot"):
        data = bpy.data.lights.new("lamp%d" % i, "POINT" if t == "point" else "SPOT")
        col, s = normalized_colour(l["intensity"])
        data.energy = s * opts["point_scale"]  # W/sr -> Blender watts
        data.shadow_soft_size = 0.0  # a true point lamp
        if t == "spot":
            data.spot_size = 2.0 * math.acos(max(-1.0, min(1.0, l["cos_cutoff"])))
            # Cycles: smoothstep(cos_half, cos_half + (1 - cos_half) blend, cos theta), the same
            # cubic Hermite in cos theta as radray's smooth profile between cutoff and falloff.
            cc, cf = l["cos_cutoff"], l["cos_falloff"]
            data.spot_blend = max(0.0, min(1.0, (cf - cc) / (1.0 - cc))) if cc < 1.0 else 0.0
            data.show_cone = False
            if l["falloff"] == "linear":
                approx("spot %s: linear-in-angle falloff rendered with Cycles' smoothstep in cos" % l["source"])
    elif t == "directional":
        data = bpy.data.lights.new("lamp%d" % i, "SUN")
        col, s = normalized_colour(l["irradiance"])
        data.energy = s * opts["sun_scale"]  # W/m^2
        data.angle = 0.0  # a delta direction
    else:
        fail("lamp type %r" % t)
    data.color = col
    data.cycles.cast_shadow = True
    data.cycles.use_multiple_importance_sampling = True
    obj = bpy.data.objects.new("lamp%d" % i, data)
    if t in ("point", "spot"):
        obj.location = Vector(l["position"])
    if t in ("spot", "directional"):
        # Blender lamps shine along their local -Z.
        d = Vector(l["direction"]).normalized()
        obj.rotation_mode = "QUATERNION"
        obj.rotation_quaternion = d.to_track_quat("-Z", "Y")
    scene.collection.objects.link(obj)


def build_world(scene, env):
    world = bpy.data.worlds.new("world")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    for n in list(nt.nodes):
        nt.nodes.remove(n)
    out = nt.nodes.new("ShaderNodeOutputWorld")
    bg = nt.nodes.new("ShaderNodeBackground")
    a = env["ambient"]
    bg.inputs["Strength"].default_value = 1.0
    if env["type"] == "none":
        bg.inputs["Color"].default_value = (a[0], a[1], a[2], 1.0)
    elif env["type"] == "gradient":
        # L(d) = ambient + ground + (sky - ground) (1 + d.up) / 2
        tc = nt.nodes.new("ShaderNodeTexCoord")  # 'Generated' in a world = the ray direction
        dot = nt.nodes.new("ShaderNodeVectorMath")
        dot.operation = "DOT_PRODUCT"
        dot.inputs[1].default_value = env["up"]
        nt.links.new(tc.outputs["Generated"], dot.inputs[0])
        f = nt.nodes.new("ShaderNodeMath")
        f.operation = "MULTIPLY_ADD"
        f.inputs[1].default_value = 0.5
        f.inputs[2].default_value = 0.5
        nt.links.new(dot.outputs["Value"], f.inputs[0])
        mix = nt.nodes.new("ShaderNodeMix")
        mix.data_type = "RGBA"
        g, s = env["ground"], env["sky"]
        mix.inputs[6].default_value = (g[0] + a[0], g[1] + a[1], g[2] + a[2], 1.0)
        mix.inputs[7].default_value = (s[0] + a[0], s[1] + a[1], s[2] + a[2], 1.0)
        nt.links.new(f.outputs["Value"], mix.inputs["Factor"])
        nt.links.new(mix.outputs[2], bg.inputs["Color"])
    elif env["type"] == "map":
        # radray's (Mitsuba's) lat-long map in its own frame: d = to_world^-1 w (w the
        # world direction), u = atan2(d.x, -d.z) / (2 pi), v = acos(d.y) / pi with v = 0
        # the image's top row; Blender's flat image lookup has v = 0 at the bottom.
        m = env["to_world"]  # row-major 4 x 4; its 3 x 3 is a rotation
        rot = Matrix(((m[0], m[1], m[2]), (m[4], m[5], m[6]), (m[8], m[9], m[10])))
        inv = rot.inverted()
        tc = nt.nodes.new("ShaderNodeTexCoord")  # 'Generated' in a world = the ray direction
        comps = []
        for r in range(3):
            dot = nt.nodes.new("ShaderNodeVectorMath")
            dot.operation = "DOT_PRODUCT"
            dot.inputs[1].default_value = (inv[r][0], inv[r][1], inv[r][2])
            nt.links.new(tc.outputs["Generated"], dot.inputs[0])
            comps.append(dot.outputs["Value"])

        def mnode(op, a, b=None, c=None):
            n = nt.nodes.new("ShaderNodeMath")
            n.operation = op
            for i, x in enumerate((a, b, c)):
                if x is None:
                    continue
                if isinstance(x, (int, float)):
                    n.inputs[i].default_value = x
                else:
                    nt.links.new(x, n.inputs[i])
            return n.outputs["Value"]

        neg_z = mnode("MULTIPLY", comps[2], -1.0)
        u = mnode("DIVIDE", mnode("ARCTAN2", comps[0], neg_z), 6.283185307179586)
        v = mnode("DIVIDE", mnode("ARCCOSINE", mnode("MINIMUM", mnode("MAXIMUM", comps[1], -1.0), 1.0)), 3.141592653589793)
        v_up = mnode("SUBTRACT", 1.0, v)
        uv = nt.nodes.new("ShaderNodeCombineXYZ")
        nt.links.new(u, uv.inputs["X"])
        nt.links.new(v_up, uv.inputs["Y"])
        tex = nt.nodes.new("ShaderNodeTexImage")
        tex.image = bpy.data.images.load(env["image"])
        tex.image.colorspace_settings.name = "Linear"
        tex.interpolation = "Linear"
        tex.extension = "REPEAT"
        tex.projection = "FLAT"
        nt.links.new(uv.outputs["Vector"], tex.inputs["Vector"])
        scaled = nt.nodes.new("ShaderNodeVectorMath")
        scaled.operation = "MULTIPLY_ADD"
        scaled.inputs[1].default_value = (env["scale"],) * 3
        scaled.inputs[2].default_value = (a[0], a[1], a[2])
        nt.links.new(tex.outputs["Color"], scaled.inputs[0])
        nt.links.new(scaled.outputs["Vector"], bg.inputs["Color"])
    else:
        fail("unknown environment type %r" % env["type"])
    nt.links.new(bg.outputs["Background"], out.inputs["Surface"])
    world.cycles.sampling_method = "AUTOMATIC"  # world importance sampling (MIS)
    world.cycles.max_bounces = 1024


# ---------------------------------------------------------------- render settings
def setup_render(scene, opts):
    r = scene.render
    r.engine = "CYCLES"
    r.threads_mode = "FIXED"
    r.threads = opts["threads"]
    r.use_persistent_data = False  # every render syncs the scene and builds the BVH again
    r.film_transparent = False
    r.use_compositing = False
    r.use_sequencer = False
    r.image_settings.file_format = "OPEN_EXR"
    r.image_settings.color_depth = "32"
    r.image_settings.exr_codec = "ZIP"
    r.image_settings.color_mode = "RGB"
    vs = scene.view_settings
    vs.view_transform = "Standard"  # EXR output is scene-linear anyway; no Filmic
    vs.exposure = 0.0
    vs.gamma = 1.0
    try:
        vs.look = "None"
    except TypeError:
        pass
    c = scene.cycles
    c.device = "CPU"
    c.feature_set = "SUPPORTED"
    c.shading_system = False  # SVM, not OSL
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.use_preview_denoising = False
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.blur_glossy = 0.0  # "filter glossy" off (it blurs sharp lobes: biased)
    c.caustics_reflective = True
    c.caustics_refractive = True
    c.use_fast_gi = False
    c.light_sampling_threshold = 0.0  # never skip a lamp
    c.direct_light_sampling_type = "MULTIPLE_IMPORTANCE_SAMPLING"
    c.use_guiding = False
    c.max_bounces = opts["max_bounces"]
    c.diffuse_bounces = opts["max_bounces"]
    c.glossy_bounces = opts["max_bounces"]
    c.transmission_bounces = opts["max_bounces"]
    c.transparent_max_bounces = opts["max_bounces"]
    c.volume_bounces = 0
    c.min_light_bounces = 0
    c.min_transparent_bounces = 0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0  # a one-pixel box: each sample counts only in its own pixel
    c.seed = opts["seed"]
    c.use_animated_seed = False
    c.sample_offset = 0
    c.auto_scrambling_distance = False
    c.scrambling_distance = 1.0  # no correlated sampling
    c.use_layer_samples = "IGNORE"
    c.time_limit = 0.0
    c.film_exposure = 1.0
    if hasattr(c, "use_light_tree"):  # Blender 3.5+
        c.use_light_tree = True
    vl = scene.view_layers[0]
    vl.cycles.use_denoising = False
    vl.samples = 0


def settings_record(scene):
    c = scene.cycles
    keys = ["samples", "use_adaptive_sampling", "use_denoising", "sample_clamp_direct", "sample_clamp_indirect",
            "blur_glossy", "caustics_reflective", "caustics_refractive", "light_sampling_threshold",
            "direct_light_sampling_type", "use_guiding", "max_bounces", "diffuse_bounces", "glossy_bounces",
            "min_light_bounces", "pixel_filter_type", "filter_width", "seed", "sampling_pattern",
            "scrambling_distance", "film_exposure"]
    d = {k: getattr(c, k) for k in keys if hasattr(c, k)}
    d["use_light_tree"] = getattr(c, "use_light_tree", "n/a (Blender < 3.5)")
    d["threads"] = scene.render.threads
    d["view_transform"] = scene.view_settings.view_transform
    return d


def main():
    export_path, prefix, opts = parse_args(sys.argv)
    t0 = time.time()
    try:
        with open(export_path) as f:
            ex = json.load(f)
    except (OSError, ValueError) as e:
        fail("cannot read '%s': %s (write it with `radray export-cycles SCENE -o FILE`)" % (export_path, e))
    if not isinstance(ex, dict) or ex.get("format") != "radray-cycles-export":
        fail("'%s' is not a radray export-cycles file (no \"format\": \"radray-cycles-export\")" % export_path)
    if ex.get("version") != 1:
        fail("'%s': export version %r, this script reads version 1" % (export_path, ex.get("version")))
    missing = [k for k in ("film", "camera", "environment", "materials", "shapes", "lights") if k not in ex]
    if missing:
        fail("'%s' lacks %s" % (export_path, ", ".join(missing)))
    scene = bpy.context.scene
    clear_scene()
    setup_render(scene, opts)
    setup_camera(scene, ex["camera"], ex["film"])
    build_world(scene, ex["environment"])
    for i, s in enumerate(ex["shapes"]):
        mat = build_material("%s_%d" % (s["id"], i), ex["materials"][s["material"]], s["emission"],
                             s["emit_two_sided"])
        build_mesh(scene, s, mat)
    for i, l in enumerate(ex["lights"]):
        build_light(scene, l, i, opts)
    t_build = time.time() - t0

    with open(prefix + ".jsonl", "a") as log:
        for n in opts["spp"]:
            scene.cycles.samples = n
            t = time.time()
            bpy.ops.render.render(write_still=False)
            t_render = time.time() - t
            img = bpy.data.images["Render Result"]
            path = "%s_spp%d.exr" % (prefix, n)
            t = time.time()
            img.save_render(filepath=path, scene=scene)
            t_save = time.time() - t
            # A PNG to look at (sRGB through the 'Standard' view transform), not measured.
            fmt = scene.render.image_settings
            fmt.file_format, fmt.color_depth = "PNG", "8"
            img.save_render(filepath=path[:-4] + ".png", scene=scene)
            fmt.file_format, fmt.color_depth, fmt.exr_codec = "OPEN_EXR", "32", "ZIP"
            rec = {"spp": n, "exr": path, "seconds_render": t_render, "seconds_build": t_build,
                   "seconds_save": t_save, "seconds_since_python_start": time.time() - T_SCRIPT_START,
                   "blender": bpy.app.version_string,
                   "export": export_path, "approximations": APPROX, "settings": settings_record(scene),
                   "point_scale": opts["point_scale"], "sun_scale": opts["sun_scale"]}
            log.write(json.dumps(rec) + "\n")
            log.flush()
            print("cycles-export: spp %d: render %.3f s (build %.3f s) -> %s" % (n, t_render, t_build, path))


main()
