# Builds the Bitterli Cornell box (scenes/cornell-box/scene.xml, CC0) in Blender from the
# Mitsuba file itself and exports it with Blender's own glTF 2.0 exporter (issue 18):
#
#   blender -b --factory-startup --python scenes/cornell-gltf/make_gltf.py
#
# writes scenes/cornell-gltf/cornell-box.gltf (buffers embedded as data URIs) and
# cornell-box.glb, plus tests/data/gltf/blender_lamps.gltf (a 100 W point lamp, a 50 W spot
# and a 3 W/m^2 sun, for the photometric conversion test) and
# tests/data/gltf/blender_materials.glb (a checker-textured floor with its image in the BIN
# chunk, a gold sphere, a sun and a camera). Tested with Debian 12's Blender 3.4.1 (its
# exporter needs python3-numpy).
#
# Mapping from the Mitsuba file: each rectangle ([-1,1]^2 in z = 0, normal +z) and cube
# ([-1,1]^3) becomes a mesh object whose object matrix is the shape's to_world (so the
# exporter writes a TRS node); coordinates go from Mitsuba's y-up to Blender's z-up by
# (x, y, z) -> (x, -z, y), which the exporter's +Y-up conversion undoes. The diffuse
# reflectances become Principled BSDFs with Specular 0, Roughness 1 (exported as
# KHR_materials_specular with specularFactor 0: no specular lobe) and no backface culling
# (doubleSided, like Mitsuba's twosided). The area emitter becomes an emission of colour
# radiance / max(radiance) and strength max(radiance) (KHR_materials_emissive_strength)
# on a one-sided (backface-culled) black material: Mitsuba's area lights emit from their
# front only.
import math
import os
import sys
import xml.etree.ElementTree as ET

import bpy
from mathutils import Matrix

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
SRC = os.path.join(ROOT, "scenes", "cornell-box", "scene.xml")

# Mitsuba (y up) -> Blender (z up): (x, y, z) -> (x, -z, y).
Y_UP_TO_Z_UP = Matrix(((1, 0, 0, 0), (0, 0, -1, 0), (0, 1, 0, 0), (0, 0, 0, 1)))


def mitsuba_matrix(shape):
    v = [float(t) for t in shape.find("transform/matrix").get("value").split()]
    return Matrix([v[0:4], v[4:8], v[8:12], v[12:16]])


def rgb(text):
    return [float(t) for t in text.replace(",", " ").split()]


def rectangle_mesh(name):
    me = bpy.data.meshes.new(name)
    me.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)])
    return me


def cube_mesh(name):
    v = [(x, y, z) for z in (-1, 1) for y in (-1, 1) for x in (-1, 1)]
    # Outward, counter-clockwise seen from outside.
    f = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(v, [], f)
    return me


def principled(name, base, emission=None, one_sided=False):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    mat.use_backface_culling = one_sided
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (base[0], base[1], base[2], 1.0)
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Specular"].default_value = 0.0
    bsdf.inputs["Roughness"].default_value = 1.0
    if emission is not None:
        peak = max(emission)
        bsdf.inputs["Emission"].default_value = (emission[0] / peak, emission[1] / peak,
                                                 emission[2] / peak, 1.0)
        bsdf.inputs["Emission Strength"].default_value = peak
    return mat


def build_cornell():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    root = ET.parse(SRC).getroot()
    bsdfs = {}
    for b in root.findall("bsdf"):
        inner = b.find("bsdf") if b.get("type") == "twosided" else b
        bsdfs[b.get("id")] = rgb(inner.find("rgb[@name='reflectance']").get("value"))
    for s in root.findall("shape"):
        name = s.get("id")
        bsdf = s.find("ref").get("id")
        emitter = s.find("emitter")
        if emitter is not None:
            mat = principled(bsdf, bsdfs[bsdf], rgb(emitter.find("rgb").get("value")), one_sided=True)
        else:
            mat = principled(bsdf, bsdfs[bsdf]) if bsdf not in bpy.data.materials else bpy.data.materials[bsdf]
        me = rectangle_mesh(name) if s.get("type") == "rectangle" else cube_mesh(name)
        me.materials.append(mat)
        ob = bpy.data.objects.new(name, me)
        ob.matrix_world = Y_UP_TO_Z_UP @ mitsuba_matrix(s)
        scene.collection.objects.link(ob)
    sensor = root.find("sensor")
    cam = bpy.data.cameras.new("Camera")
    cam.sensor_fit = "AUTO"
    cam.angle = math.radians(float(sensor.find("float[@name='fov']").get("value")))
    cam_ob = bpy.data.objects.new("Camera", cam)
    # Mitsuba's camera looks along its +z with +x to the image's left; Blender's along -z
    # with +x to the right: to_world * diag(-1, 1, -1) is the Blender camera's frame.
    cam_ob.matrix_world = Y_UP_TO_Z_UP @ mitsuba_matrix(sensor) @ Matrix.Diagonal((-1, 1, -1, 1))
    scene.collection.objects.link(cam_ob)
    scene.camera = cam_ob
    scene.render.resolution_x = scene.render.resolution_y = 256


def build_lamps():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    for kind, name, energy, loc in (("POINT", "Point100W", 100.0, (1, 2, 3)),
                                    ("SPOT", "Spot50W", 50.0, (0, 0, 4)),
                                    ("SUN", "Sun3", 3.0, (0, 0, 10))):
        lamp = bpy.data.lights.new(name, kind)
        lamp.energy = energy
        lamp.color = (1.0, 0.5, 0.25)
        if kind == "SPOT":
            lamp.spot_size = math.radians(60.0)   # full cone angle: outer half-angle 30 degrees
            lamp.spot_blend = 0.5
        if kind != "SUN":
            lamp.shadow_soft_size = 0.0
        ob = bpy.data.objects.new(name, lamp)
        ob.location = loc  # every lamp points down Blender's -z (glTF's -y)
        scene.collection.objects.link(ob)


def build_materials():
    """A textured floor, a gold sphere and a sun, for the Blender -> radray material test."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    img = bpy.data.images.new("checker", 4, 4)
    px = []
    for y in range(4):
        for x in range(4):
            c = (0.8, 0.1, 0.1, 1.0) if (x + y) % 2 == 0 else (0.9, 0.9, 0.9, 1.0)
            px.extend(c)
    img.pixels = px
    img.pack()
    floor_mat = bpy.data.materials.new("CheckerFloor")
    floor_mat.use_nodes = True
    nodes = floor_mat.node_tree.nodes
    bsdf = nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = 0.8
    tex = nodes.new("ShaderNodeTexImage")
    tex.image = img
    tex.interpolation = "Closest"
    floor_mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    bpy.ops.mesh.primitive_plane_add(size=4)
    bpy.context.object.name = "Floor"
    bpy.context.object.data.materials.append(floor_mat)
    gold = bpy.data.materials.new("Gold")
    gold.use_nodes = True
    g = gold.node_tree.nodes["Principled BSDF"]
    g.inputs["Base Color"].default_value = (1.0, 0.766, 0.336, 1.0)
    g.inputs["Metallic"].default_value = 1.0
    g.inputs["Roughness"].default_value = 0.3
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.5, location=(0, 0, 0.5), segments=24, ring_count=12)
    bpy.ops.object.shade_smooth()
    bpy.context.object.name = "Sphere"
    bpy.context.object.data.materials.append(gold)
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy = 3.0
    sun_ob = bpy.data.objects.new("Sun", sun)
    sun_ob.rotation_euler = (math.radians(30), 0, math.radians(20))
    scene.collection.objects.link(sun_ob)
    cam = bpy.data.cameras.new("Camera")
    cam.angle = math.radians(40)
    cam_ob = bpy.data.objects.new("Camera", cam)
    cam_ob.location = (0, -5, 2.5)
    cam_ob.rotation_euler = (math.radians(65), 0, 0)
    scene.collection.objects.link(cam_ob)
    scene.camera = cam_ob
    scene.render.resolution_x, scene.render.resolution_y = 320, 240


def export(path, fmt):
    bpy.ops.export_scene.gltf(filepath=path, export_format=fmt, export_lights=True, export_cameras=True,
                              export_yup=True, export_apply=True, export_extras=False,
                              export_texcoords=True, export_normals=True)


build_cornell()
export(os.path.join(HERE, "cornell-box.gltf"), "GLTF_EMBEDDED")
export(os.path.join(HERE, "cornell-box.glb"), "GLB")
build_lamps()
export(os.path.join(ROOT, "tests", "data", "gltf", "blender_lamps.gltf"), "GLTF_EMBEDDED")
build_materials()
export(os.path.join(ROOT, "tests", "data", "gltf", "blender_materials.glb"), "GLB")
print("make_gltf: wrote", HERE)
sys.exit(0)
