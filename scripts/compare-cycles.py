#!/usr/bin/env python3
"""Compare mirage's straight view of a scene with Cycles' under Blender's physical sky.

Needs Blender's Python module (`pip install bpy==5.0.1`, CPython 3.11) and a built `mirage`.
It exports the scene (`mirage export`), renders mirage's straight view as EXR, imports the
glTF into Blender, replaces the exported sun lamp by the sky's own disc (Blender 5.0's
"Multiple Scattering" sky at the same sun), renders the same camera in Cycles on the CPU,
classifies every pixel by casting its camera ray in Blender (sky; level sand, lit by the sun
or in shadow; vertical faces turned toward the sun or away), and prints each region's mean
luminance over the sunlit ground's, for mirage and for Cycles, and their ratio: exposure-free.

    python scripts/compare-cycles.py --mirage target/release/mirage --scene builtin:road
"""

import argparse
import math
import os
import subprocess
import sys
import tempfile

import bpy
import numpy as np
from mathutils import Vector

LUMA = np.array([0.2126, 0.7152, 0.0722])


def load_exr(path, width, height):
    """Linear RGB of an EXR, rows from the top."""
    image = bpy.data.images.load(path)
    image.colorspace_settings.name = "Non-Color"
    pixels = np.array(image.pixels[:], dtype=np.float64).reshape(height, width, 4)
    return pixels[::-1, :, :3]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mirage", default="mirage", help="the mirage binary")
    parser.add_argument("--scene", default="builtin:road")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=180)
    parser.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel")
    parser.add_argument("--out", default=None, help="folder for the files (default: a temp one)")
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="mirage-cycles-")
    os.makedirs(out, exist_ok=True)
    glb = os.path.join(out, "world.glb")
    ours = os.path.join(out, "mirage.exr")
    theirs = os.path.join(out, "cycles.exr")
    run = lambda *a: subprocess.run([args.mirage, *a], check=True, capture_output=True)
    run("export", args.scene, "--out", glb)
    run("render", args.scene, "--straight", "--out", ours, "--width", str(args.width),
        "--height", str(args.height), "--spp", "16")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=glb)
    scene = bpy.context.scene
    sun = None
    for obj in list(scene.objects):
        if obj.type == "LIGHT":
            # A directional light shines down its local −z: the sun lies along +z.
            sun = (obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))).normalized()
            bpy.data.objects.remove(obj)
        elif obj.type == "CAMERA":
            scene.camera = obj
    if sun is None or scene.camera is None:
        sys.exit("the export has no sun or no camera")
    world = bpy.data.worlds.new("sky")
    scene.world = world
    world.use_nodes = True
    nodes = world.node_tree.nodes
    sky = nodes.new("ShaderNodeTexSky")
    sky.sky_type = "MULTIPLE_SCATTERING"
    sky.sun_disc = True
    sky.altitude = 2.0
    # Blender 5.0's sky puts its sun at (cos e·sin r, cos e·cos r, sin e): rotation 0 is
    # toward +y, 90° toward +x (read off the shadow of a pole in a Cycles render).
    sky.sun_elevation = math.asin(max(-1.0, min(1.0, sun.z)))
    sky.sun_rotation = math.atan2(sun.x, sun.y)
    background = nodes.get("Background") or nodes.new("ShaderNodeBackground")
    output = nodes.get("World Output") or nodes.new("ShaderNodeOutputWorld")
    world.node_tree.links.new(sky.outputs["Color"], background.inputs["Color"])
    world.node_tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = args.samples
    scene.render.resolution_x, scene.render.resolution_y = args.width, args.height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = theirs
    bpy.ops.render.render(write_still=True)

    # Each pixel's camera ray, cast in Blender: what it meets and whether the sun sees it.
    camera = scene.camera
    frame = [camera.matrix_world @ v for v in camera.data.view_frame(scene=scene)]
    top_right, bottom_right, bottom_left, top_left = frame
    origin = camera.matrix_world.translation
    graph = bpy.context.evaluated_depsgraph_get()
    w, h = args.width, args.height
    region = np.full((h, w), "", dtype=object)
    for y in range(h):
        for x in range(w):
            u, v = (x + 0.5) / w, (y + 0.5) / h
            target = top_left + (top_right - top_left) * u + (bottom_left - top_left) * v
            d = (target - origin).normalized()
            hit, p, n, *_ = scene.ray_cast(graph, origin, d)
            if not hit:
                region[y, x] = "sky"
                continue
            if n.dot(d) > 0:
                n = -n
            lit = n.dot(sun) > 0.05 and not scene.ray_cast(graph, p + n * 1e-3, sun)[0]
            if n.z > 0.999 and abs(p.z) < 0.05 and abs(p.x) > 4.0:
                region[y, x] = "sunlit ground" if lit else "shadowed ground"
            elif abs(n.z) < 0.2:
                if lit:
                    region[y, x] = "sunlit faces"
                elif n.dot(sun) < -0.05:
                    region[y, x] = "shaded faces"
    a = load_exr(ours, w, h) @ LUMA
    b = load_exr(theirs, w, h) @ LUMA
    names = ["sunlit ground", "shadowed ground", "sunlit faces", "shaded faces", "sky"]
    means = {}
    for name in names:
        mask = region == name
        if mask.sum() > 0:
            means[name] = (a[mask].mean(), b[mask].mean(), int(mask.sum()))
    if "sunlit ground" not in means:
        sys.exit("no sunlit ground in view")
    base_a, base_b, _ = means["sunlit ground"]
    print(f"{args.scene}, {w}×{h}, Cycles {args.samples} spp, sun at "
          f"{math.degrees(sky.sun_elevation):.1f}° elevation")
    print("| region | pixels | mirage / sunlit ground | Cycles / sunlit ground | mirage / Cycles |")
    print("|---|---|---|---|---|")
    for name in names:
        if name not in means:
            print(f"| {name} | 0 | – | – | – |")
            continue
        ma, mb, count = means[name]
        ra, rb = ma / base_a, mb / base_b
        print(f"| {name} | {count} | {ra:.3f} | {rb:.3f} | {ra / rb:.2f} |")
    print(f"files in {out}")


if __name__ == "__main__":
    main()
