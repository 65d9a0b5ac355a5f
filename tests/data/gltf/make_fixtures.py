#!/usr/bin/env python3
# Writes the hand-made glTF fixtures of tests/core/test_gltf_loader.cpp (standard library
# only): python3 tests/data/gltf/make_fixtures.py. Every file is small; buffers and images
# are data URIs (or the BIN chunk of the .glb), so each fixture is one file. The values
# the test asserts are stated next to each fixture. blender_lamps.gltf is not made here
# (scenes/cornell-gltf/make_gltf.py exports it from Blender); bad/ holds the malformed
# files of the error table, most of them written here too.
import base64
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ASSET = {"version": "2.0", "generator": "radray tests/data/gltf/make_fixtures.py"}


def data_uri(raw, mime="application/octet-stream"):
    return "data:%s;base64,%s" % (mime, base64.b64encode(raw).decode("ascii"))


class Buffer:
    """Accumulates bufferViews and accessors over one byte buffer."""

    def __init__(self, doc):
        self.doc, self.raw = doc, b""
        doc.setdefault("bufferViews", [])
        doc.setdefault("accessors", [])

    def view(self, raw, target=None):
        while len(self.raw) % 4:
            self.raw += b"\0"
        bv = {"buffer": 0, "byteOffset": len(self.raw), "byteLength": len(raw)}
        if target:
            bv["target"] = target
        self.raw += raw
        self.doc["bufferViews"].append(bv)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, comp=5126):
        n = {"SCALAR": 1, "VEC2": 2, "VEC3": 3}[kind]
        fmt = {5126: "f", 5123: "H", 5125: "I", 5121: "B"}[comp]
        flat = [x for v in values for x in (v if isinstance(v, (list, tuple)) else [v])]
        bv = self.view(struct.pack("<%d%s" % (len(flat), fmt), *flat), 34963 if kind == "SCALAR" else 34962)
        acc = {"bufferView": bv, "componentType": comp, "count": len(values), "type": kind}
        if kind == "VEC3" and comp == 5126:
            acc["min"] = [min(v[i] for v in values) for i in range(3)]
            acc["max"] = [max(v[i] for v in values) for i in range(3)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def finish(self, embed=True):
        self.doc["buffers"] = [{"byteLength": len(self.raw)}]
        if embed:
            self.doc["buffers"][0]["uri"] = data_uri(self.raw)


def png(width, height, rgb_rows):
    """A minimal 8-bit RGB PNG."""
    raw = b"".join(b"\0" + bytes(row) for row in rgb_rows)
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def triangle_mesh(buf, material=None, indexed=True, uv=False):
    prim = {"attributes": {"POSITION": buf.accessor([(0, 0, 0), (1, 0, 0), (0, 1, 0)], "VEC3"),
                           "NORMAL": buf.accessor([(0, 0, 1)] * 3, "VEC3")}}
    if uv:
        prim["attributes"]["TEXCOORD_0"] = buf.accessor([(0, 0), (1, 0), (0, 1)], "VEC2")
    if indexed:
        prim["indices"] = buf.accessor([0, 1, 2], "SCALAR", 5123)
    if material is not None:
        prim["material"] = material
    return {"primitives": [prim]}


def write(name, doc):
    with open(os.path.join(HERE, name), "w") as f:
        json.dump(doc, f, indent=1)
        f.write("\n")


def hierarchy():
    # Parent: T (1, 2, 3), R 90 degrees about +z, S 2; child: T (1, 0, 0), the triangle.
    # Vertex (1, 0, 0) -> child (2, 0, 0) -> scaled (4, 0, 0) -> rotated (0, 4, 0) -> (1, 6, 3).
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}]}
    buf = Buffer(doc)
    doc["meshes"] = [triangle_mesh(buf)]
    s = math.sin(math.pi / 4)
    doc["nodes"] = [{"name": "parent", "translation": [1, 2, 3], "rotation": [0, 0, s, s], "scale": [2, 2, 2],
                     "children": [1]},
                    {"name": "child", "translation": [1, 0, 0], "mesh": 0}]
    buf.finish()
    write("hierarchy.gltf", doc)


def matrix_non_indexed():
    # A matrix node (column-major: x scaled by 3, then translated by (0, 0, -5)) over a
    # non-indexed triangle: vertex (1, 0, 0) -> (3, 0, -5); (0, 1, 0) -> (0, 1, -5).
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}]}
    buf = Buffer(doc)
    doc["meshes"] = [triangle_mesh(buf, indexed=False)]
    doc["nodes"] = [{"name": "m", "matrix": [3, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, -5, 1], "mesh": 0}]
    buf.finish()
    write("matrix_non_indexed.gltf", doc)


def camera():
    # A perspective camera, yfov 0.5 rad, aspect 1.5, at (0, 1, 5), turned 90 degrees about
    # +y: it looks along glTF's -z turned to -x. Film: 768 x 512.
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0, 1]}]}
    buf = Buffer(doc)
    doc["meshes"] = [triangle_mesh(buf)]
    s = math.sin(math.pi / 4)
    doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.5, "aspectRatio": 1.5, "znear": 0.05}},
                      {"type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1}}]
    doc["nodes"] = [{"name": "cam", "camera": 0, "translation": [0, 1, 5], "rotation": [0, s, 0, s]},
                    {"name": "tri", "mesh": 0, "children": [2]},
                    {"name": "second camera", "camera": 1}]
    buf.finish()
    write("camera.gltf", doc)


def lights():
    # Point: 683 cd of colour (1, 0.5, 0.25) at (1, 2, 3) -> (1, 0.5, 0.25) W/sr.
    # Spot: 1366 cd white, inner 0.2, outer 0.4 rad, at (0, 4, 0) pointing down (node
    # rotated -90 degrees about +x) -> 2 W/sr, cutoff 22.918 deg, falloff 11.459 deg.
    # Directional: 6830 lx, (0.2, 0.4, 1) -> (2, 4, 10) W/m^2, direction (0, -1, 0).
    s = math.sin(math.pi / 4)
    down = [-s, 0, 0, s]
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
           "extensionsUsed": ["KHR_lights_punctual"],
           "extensions": {"KHR_lights_punctual": {"lights": [
               {"type": "point", "color": [1, 0.5, 0.25], "intensity": 683},
               {"type": "spot", "intensity": 1366, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.4}},
               {"type": "directional", "color": [0.2, 0.4, 1], "intensity": 6830, "range": 10}]}},
           "nodes": [{"translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
                     {"translation": [0, 4, 0], "rotation": down, "extensions": {"KHR_lights_punctual": {"light": 1}}},
                     {"rotation": down, "extensions": {"KHR_lights_punctual": {"light": 2}}}]}
    write("lights.gltf", doc)


def materials():
    # 0 "gold": metallic 1, base (0.9, 0.6, 0.2), roughness 0.5 -> kd 0, f0 = base,
    #   GGX alpha 0.25, one-sided.
    # 1 "plastic": base (0.2, 0.4, 0.8), metallic 0, roughness 0.3, doubleSided ->
    #   kd = base, f0 0.04 (ior 1.5), alpha 0.09, two-sided.
    # 2 "mirror": metallic 1, roughness 0, base 1 -> kr 1, f0 1.
    # 3 "matte": KHR_materials_specular specularFactor 0 -> pure Lambert kd (0.5, 0.5, 0.5).
    # 4 "glow": emissive (1, 0.5, 0) strength 10 -> radiance (10, 5, 0), doubleSided.
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3, 4]}],
           "extensionsUsed": ["KHR_materials_emissive_strength", "KHR_materials_specular"]}
    buf = Buffer(doc)
    doc["materials"] = [
        {"name": "gold", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 0.6, 0.2, 1], "metallicFactor": 1,
                                                  "roughnessFactor": 0.5}},
        {"name": "plastic", "doubleSided": True,
         "pbrMetallicRoughness": {"baseColorFactor": [0.2, 0.4, 0.8, 1], "metallicFactor": 0, "roughnessFactor": 0.3}},
        {"name": "mirror", "pbrMetallicRoughness": {"metallicFactor": 1, "roughnessFactor": 0}},
        {"name": "matte", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0},
         "extensions": {"KHR_materials_specular": {"specularFactor": 0}}},
        {"name": "glow", "doubleSided": True, "emissiveFactor": [1, 0.5, 0],
         "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0},
         "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 10}}}]
    doc["meshes"] = [triangle_mesh(buf, material=i) for i in range(5)]
    doc["nodes"] = [{"name": m["name"], "mesh": i} for i, m in enumerate(doc["materials"])]
    buf.finish()
    write("materials.gltf", doc)


def glass():
    # 0 "bottle": KHR_materials_transmission 1 + KHR_materials_volume thickness + ior 1.33,
    #   base (0.9, 1, 0.9) -> smooth dielectric, ior 1.33, transmittance = base; no warning
    #   beyond the mapping's.
    # 1 "window": transmission 0.8, roughness 0.2, no volume -> a thin pane (thin-walled),
    #   ior 1.5; transmission 0.8 read as 1 and roughness read as 0, warned.
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0, 1]}],
           "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_volume", "KHR_materials_ior"]}
    buf = Buffer(doc)
    doc["materials"] = [
        {"name": "bottle", "pbrMetallicRoughness": {"baseColorFactor": [0.9, 1, 0.9, 1], "metallicFactor": 0,
                                                    "roughnessFactor": 0},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
                        "KHR_materials_volume": {"thicknessFactor": 0.1},
                        "KHR_materials_ior": {"ior": 1.33}}},
        {"name": "window", "pbrMetallicRoughness": {"metallicFactor": 0, "roughnessFactor": 0.2},
         "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.8}}}]
    doc["meshes"] = [triangle_mesh(buf, material=i) for i in range(2)]
    doc["nodes"] = [{"name": m["name"], "mesh": i} for i, m in enumerate(doc["materials"])]
    buf.finish()
    write("glass.gltf", doc)


def textured(glb):
    # Base colour: a 2 x 2 PNG (red, green / blue, white) with KHR_texture_transform scale
    # (2, 3), clamped; metallicRoughness: a 2 x 2 PNG with G = 255 (roughness 1) and
    # B = 0 (metallic 0) times roughnessFactor 0.5; a normal texture (ignored, warned).
    # .gltf: images as data URIs; .glb: images in bufferViews of the BIN chunk.
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}], "extensionsUsed": ["KHR_texture_transform"]}
    buf = Buffer(doc)
    base = png(2, 2, [[255, 0, 0, 0, 255, 0], [0, 0, 255, 255, 255, 255]])
    mr = png(2, 2, [[0, 255, 0, 0, 255, 0], [0, 255, 0, 0, 255, 0]])
    if glb:
        doc["images"] = [{"bufferView": buf.view(base), "mimeType": "image/png"},
                         {"bufferView": buf.view(mr), "mimeType": "image/png"}]
    else:
        doc["images"] = [{"uri": data_uri(base, "image/png")}, {"uri": data_uri(mr, "image/png")}]
    doc["samplers"] = [{"wrapS": 33071, "wrapT": 33071}]
    doc["textures"] = [{"source": 0, "sampler": 0}, {"source": 1}]
    doc["materials"] = [{"name": "checker",
                         "pbrMetallicRoughness": {
                             "baseColorTexture": {"index": 0, "extensions": {"KHR_texture_transform": {"scale": [2, 3]}}},
                             "metallicFactor": 1, "roughnessFactor": 0.5,
                             "metallicRoughnessTexture": {"index": 1}},
                         "normalTexture": {"index": 1}}]
    doc["meshes"] = [triangle_mesh(buf, material=0, uv=True)]
    doc["nodes"] = [{"name": "tri", "mesh": 0}]
    if not glb:
        buf.finish()
        write("textured.gltf", doc)
        return
    buf.finish(embed=False)
    js = json.dumps(doc).encode()
    js += b" " * (-len(js) % 4)
    bin_ = buf.raw + b"\0" * (-len(buf.raw) % 4)
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(bin_))
    out += struct.pack("<II", len(js), 0x4E4F534A) + js + struct.pack("<II", len(bin_), 0x004E4942) + bin_
    with open(os.path.join(HERE, "textured.glb"), "wb") as f:
        f.write(out)


def emissive_quad(name="emissive_quad.gltf", transform=None):
    # A 2 x 2 quad in z = 0 facing a camera at (0, 0, 3) (yfov 2 atan(1/3): the quad fills
    # the square film), emitting the 2 x 2 checker (red, green / blue, white) as an
    # emissiveTexture: glTF's uv (0, 0) is the image's top-left corner, so the image's top
    # row (red, green) must appear at the top of the render.
    doc = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0, 1]}]}
    buf = Buffer(doc)
    doc["images"] = [{"uri": data_uri(png(2, 2, [[255, 0, 0, 0, 255, 0], [0, 0, 255, 255, 255, 255]]), "image/png")}]
    doc["samplers"] = [{"magFilter": 9728, "wrapS": 33071, "wrapT": 33071}]
    doc["textures"] = [{"source": 0, "sampler": 0}]
    # emissive_quad_transform.gltf: the KHR_texture_transform spec's example (offset [0, 1],
    # rotation pi/2, scale 0.5: the lower-left quadrant turned clockwise): the blue texel at
    # the centre, red/blue half and half at the top-right corner.
    tex = {"index": 0}
    if transform:
        tex["extensions"] = {"KHR_texture_transform": transform}
        doc["extensionsUsed"] = ["KHR_texture_transform"]
    doc["materials"] = [{"name": "screen", "emissiveFactor": [1, 1, 1], "emissiveTexture": tex,
                         "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 0, 1], "metallicFactor": 0}}]
    prim = {"attributes": {
        "POSITION": buf.accessor([(-1, 1, 0), (1, 1, 0), (-1, -1, 0), (1, -1, 0)], "VEC3"),
        "TEXCOORD_0": buf.accessor([(0, 0), (1, 0), (0, 1), (1, 1)], "VEC2")},
        "indices": buf.accessor([2, 3, 1, 2, 1, 0], "SCALAR", 5123), "material": 0}
    doc["meshes"] = [{"primitives": [prim]}]
    doc["cameras"] = [{"type": "perspective",
                       "perspective": {"yfov": 2 * math.atan(1 / 3), "aspectRatio": 1, "znear": 0.1}}]
    doc["nodes"] = [{"name": "cam", "camera": 0, "translation": [0, 0, 3]}, {"name": "screen", "mesh": 0}]
    buf.finish()
    write(name, doc)


def bad():
    # The error table's files (the test asserts each message and location).
    os.makedirs(os.path.join(HERE, "bad"), exist_ok=True)
    def raw(name, text):
        with open(os.path.join(HERE, "bad", name), "w") as f:
            f.write(text)
    tri = {"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]}
    def with_mesh(mutate):
        doc = json.loads(json.dumps(tri))
        buf = Buffer(doc)
        doc["meshes"] = [triangle_mesh(buf)]
        buf.finish()
        mutate(doc)
        return json.dumps(doc, indent=1) + "\n"
    raw("syntax.gltf", '{\n "asset": {"version": "2.0"},\n "nodes": [\n  {"name": "a",}\n ]\n}\n')
    raw("no_version.gltf", '{\n "asset": {\n  "generator": "x"\n },\n "nodes": []\n}\n')
    raw("version1.gltf", '{\n "asset": {"version": "1.0"}\n}\n')
    raw("not_object.gltf", '[1, 2, 3]\n')
    def bad_index(d):
        # indices accessor reads vertex 7 of 3: rewrite the index buffer in the data URI.
        raw_ = base64.b64decode(d["buffers"][0]["uri"].split(",")[1])
        off = d["bufferViews"][d["accessors"][2]["bufferView"]]["byteOffset"]
        raw_ = raw_[:off] + struct.pack("<HHH", 0, 1, 7) + raw_[off + 6:]
        d["buffers"][0]["uri"] = data_uri(raw_)
    raw("index_range.gltf", with_mesh(bad_index))
    raw("missing_accessor.gltf", with_mesh(lambda d: d["meshes"][0]["primitives"][0]["attributes"].update({"NORMAL": 9})))
    raw("required_ext.gltf", json.dumps({"asset": ASSET, "extensionsUsed": ["KHR_draco_mesh_compression"],
                                         "extensionsRequired": ["KHR_draco_mesh_compression"]}, indent=1) + "\n")
    raw("light_type.gltf", json.dumps({"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}],
                                       "extensions": {"KHR_lights_punctual": {"lights": [{"type": "area"}]}},
                                       "nodes": [{"extensions": {"KHR_lights_punctual": {"light": 0}}}]}, indent=1) + "\n")
    raw("cycle.gltf", json.dumps({"asset": ASSET, "scene": 0, "scenes": [{"nodes": [0]}],
                                  "nodes": [{"children": [1]}, {"children": [0]}]}, indent=1) + "\n")
    raw("roughness.gltf", with_mesh(lambda d: d.update(
        {"materials": [{"pbrMetallicRoughness": {"roughnessFactor": 1.5}}]}) or
        d["meshes"][0]["primitives"][0].update({"material": 0})))
    raw("short_buffer.gltf", with_mesh(lambda d: d["bufferViews"][0].update({"byteLength": 24})))
    raw("no_componenttype.gltf", with_mesh(lambda d: d["accessors"][0].pop("componentType")))
    raw("overflow.gltf", '{\n "asset": {"version": "2.0"},\n "nodes": [{"translation": [1e999, 0, 0]}]\n}\n')
    raw("deep.gltf", '{"asset": {"version": "2.0"}, "extras": ' + "[" * 200 + "]" * 200 + "}\n")
    with open(os.path.join(HERE, "bad", "truncated.glb"), "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 4000) + struct.pack("<II", 100, 0x4E4F534A) + b"{}")
    # Not an error: a points primitive is skipped with a warning (asserted in the test).
    raw("../points.gltf", with_mesh(lambda d: d["meshes"][0]["primitives"][0].update({"mode": 0})))


hierarchy()
matrix_non_indexed()
camera()
lights()
materials()
glass()
textured(False)
textured(True)
emissive_quad()
emissive_quad("emissive_quad_transform.gltf", {"offset": [0, 1], "rotation": math.pi / 2, "scale": [0.5, 0.5]})
bad()
print("make_fixtures: wrote", HERE)
