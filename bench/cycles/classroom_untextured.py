#!/usr/bin/env python3
"""Writes the classroom (scenes/classroom/scene_v3.xml) as a copy Cycles can take through
`radray export-cycles`, which carries no textures: each of its three bitmaps becomes its
mean linear colour, and the tent filter becomes a box (Cycles has no tent). radray and
Cycles then render the same scene; only the comparison with the textured original is off.

Usage: bench/cycles/classroom_untextured.py OUT.xml

The means are the linear (sRGB-decoded) averages of the JPEG pixels, measured with
OpenImageIO on 2026-12-24; they change only if the textures do."""
import os
import re
import sys

MEANS = {  # texture -> mean linear RGB
    "wood1": "0.481200, 0.162761, 0.014688",
    "wood2": "0.909503, 0.644103, 0.340662",
    "blackboard": "0.696095, 0.357524, 0.190438",
}

def main():
    if len(sys.argv) != 2:
        sys.exit("usage: classroom_untextured.py OUT.xml")
    src_dir = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scenes", "classroom")
    src_dir = os.path.normpath(src_dir)
    with open(os.path.join(src_dir, "scene_v3.xml")) as f:
        s = f.read()
    pattern = (r'<texture name="(\w+)" type="bitmap">\s*<string name="filename" value="textures/(\w+)\.jpg" />'
               r'\s*<string name="filter_type" value="bilinear" />\s*</texture>')
    s, n = re.subn(pattern, lambda m: '<rgb name="%s" value="%s" />' % (m.group(1), MEANS[m.group(2)]), s)
    if n != len(MEANS):
        sys.exit("expected %d bitmaps, replaced %d" % (len(MEANS), n))
    s = s.replace('<rfilter type="tent" />', '<rfilter type="box" />')
    # File names relative to the original's folder.
    s = s.replace('value="models/', 'value="%s/models/' % src_dir).replace('value="textures/', 'value="%s/textures/' % src_dir)
    with open(sys.argv[1], "w") as f:
        f.write(s)

if __name__ == "__main__":
    main()
