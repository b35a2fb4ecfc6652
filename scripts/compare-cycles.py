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

With `--sky-table` it makes its own scenes instead: a matte ground of albedo 0.3 and a
5 m block beside the view, seen from 2 m toward the sun and away from it, for each sun
elevation of `--suns`; it prints, for both renderers, the sky's luminance over the sunlit
ground's and its blue/red at 2°, 10°, 30° and 60° elevation, the sun disc's blue/red and
green/red, and the shadowed ground over the sunlit, as a Markdown table (`--csv PATH` also
writes the numbers, the reference the renderer's tests read).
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


def cycles_render(glb, out, width, height, samples, lambertian=False):
    """Renders the exported world `glb` in Cycles under Blender 5.0's multiple-scattering sky
    at the exported sun, at its default densities, to the EXR `out`. Returns Blender's scene,
    the direction toward the sun and its elevation (radians)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=glb)
    scene = bpy.context.scene
    sun, densities = None, {}
    for obj in list(scene.objects):
        if obj.type == "LIGHT":
            # A directional light shines down its local −z: the sun lies along +z.
            sun = (obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, 1.0))).normalized()
            # mirage's air densities, carried in the sun's glTF extras.
            densities = {k: float(obj[k]) for k in ("air_density", "aerosol_density",
                                                     "ozone_density") if k in obj}
            bpy.data.objects.remove(obj)
        elif obj.type == "CAMERA":
            scene.camera = obj
    if sun is None or scene.camera is None:
        sys.exit("the export has no sun or no camera")
    for material in bpy.data.materials if lambertian else []:
        for node in material.node_tree.nodes if material.node_tree else []:
            if node.type == "BSDF_PRINCIPLED":
                node.inputs["Specular IOR Level"].default_value = 0.0
    world = bpy.data.worlds.new("sky")
    scene.world = world
    world.use_nodes = True
    nodes = world.node_tree.nodes
    sky = nodes.new("ShaderNodeTexSky")
    sky.sky_type = "MULTIPLE_SCATTERING"
    sky.sun_disc = True
    sky.altitude = 2.0
    for name, value in densities.items():
        setattr(sky, name, value)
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
    scene.cycles.samples = samples
    # A narrow pixel filter: the sun disc's light stays in its own pixels.
    scene.cycles.filter_width = 0.01
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = out
    bpy.ops.render.render(write_still=True)
    return scene, sun, sky.sun_elevation


def pixel_rays(scene, width, height):
    """Each pixel's camera ray in Blender: its origin and (h, w) unit directions."""
    camera = scene.camera
    frame = [camera.matrix_world @ v for v in camera.data.view_frame(scene=scene)]
    top_right, _, bottom_left, top_left = frame
    origin = camera.matrix_world.translation
    rays = np.zeros((height, width, 3))
    for y in range(height):
        for x in range(width):
            u, v = (x + 0.5) / width, (y + 0.5) / height
            target = top_left + (top_right - top_left) * u + (bottom_left - top_left) * v
            rays[y, x] = (target - origin).normalized()
    return origin, rays


def regions(scene, origin, rays, name_of):
    """Each pixel's region: `name_of(point, normal, sees_sun)` for what its camera ray meets in
    Blender (the normal turned toward the ray; `sees_sun(toward)` casts a ray from the point),
    "sky" where it meets nothing."""
    graph = bpy.context.evaluated_depsgraph_get()
    h, w = rays.shape[:2]
    region = np.full((h, w), "", dtype=object)
    for y in range(h):
        for x in range(w):
            d = Vector(rays[y, x])
            hit, p, n, *_ = scene.ray_cast(graph, origin, d)
            if not hit:
                region[y, x] = "sky"
                continue
            if n.dot(d) > 0:
                n = -n
            sees_sun = lambda toward, p=p, n=n: not scene.ray_cast(graph, p + n * 1e-3, toward)[0]
            region[y, x] = name_of(p, n, sees_sun)
    return region


SKY_ELEVATIONS = (2, 10, 30, 60)
# The views of the sky table: from 2 m, 20° up, 110° tall.
VIEW_PITCH_DEG, VIEW_FOV_DEG = 20.0, 110.0
# A 6 × 5 × 3 m block ahead and to the side of the view toward the sun, whose shadow falls
# toward the camera (mirage's axes: y up, the sun toward +z).
BLOCK = ((4.0, 0.0, 10.0), (10.0, 5.0, 13.0))


def write_block(path):
    (x0, y0, z0), (x1, y1, z1) = BLOCK
    v = [(x, y, z) for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)]
    faces = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    with open(path, "w") as f:
        f.writelines(f"v {x} {y} {z}\n" for x, y, z in v)
        f.writelines("f " + " ".join(map(str, q)) + "\n" for q in faces)


def write_sky_scene(path, sun_deg, azimuth_deg, pitch_deg, fov_deg, width, height, block):
    """A mirage scene of matte ground (albedo 0.3) seen from 2 m at `azimuth_deg` (from +z
    toward +x) and `pitch_deg` up, the sun at `sun_deg` toward +z."""
    a, p = math.radians(azimuth_deg), math.radians(pitch_deg)
    look = (1000 * math.sin(a) * math.cos(p), 2 + 1000 * math.sin(p), 1000 * math.cos(a) * math.cos(p))
    text = (f"[camera]\nposition = [0.0, 2.0, 0.0]\nlook_at = [{look[0]:.6f}, {look[1]:.6f}, {look[2]:.6f}]\n"
            f"fov_y_deg = {fov_deg}\nwidth = {width}\nheight = {height}\n\n"
            f"[atmosphere]\nmodel = \"logistic\"\n\n"
            f"[render]\nsun_elevation_deg = {sun_deg}\nsun_azimuth_deg = 0.0\n"
            f"ground_color = [0.3, 0.3, 0.3]\nspp = 16\n")
    if block:
        write_block(os.path.join(os.path.dirname(path), "block.obj"))
        text += "\n[[meshes]]\npath = \"block.obj\"\n"
    with open(path, "w") as f:
        f.write(text)


def both_renders(args, folder, name, *scene_args):
    """The scene `name` in `folder`, rendered straight by mirage and by Cycles: Blender's
    scene, the sun, the two linear RGB images and the pixels' rays."""
    toml = os.path.join(folder, name + ".toml")
    write_sky_scene(toml, *scene_args)
    glb, ours, theirs = (os.path.join(folder, name + e) for e in (".glb", ".mirage.exr", ".cycles.exr"))
    width, height = scene_args[4], scene_args[5]
    run = lambda *a: subprocess.run([args.mirage, *a], check=True, capture_output=True)
    run("export", toml, "--out", glb)
    run("render", toml, "--straight", "--out", ours)
    scene, sun, _ = cycles_render(glb, theirs, width, height, args.samples, lambertian=True)
    origin, rays = pixel_rays(scene, width, height)
    return scene, sun, load_exr(ours, width, height), load_exr(theirs, width, height), origin, rays


def sky_rows(args, folder, sun_deg, toward):
    """The sky table's rows for one sun and one view: (quantity, mirage, Cycles)."""
    w, h = args.width, args.height
    name = f"sun{sun_deg}-{'toward' if toward else 'away'}"
    scene, sun, a, b, origin, rays = both_renders(
        args, folder, name, sun_deg, 0.0 if toward else 180.0, VIEW_PITCH_DEG, VIEW_FOV_DEG,
        w, h, toward)
    def ground(p, n, sees_sun):
        if n.z > 0.999 and abs(p.z) < 0.05:
            return "lit" if sees_sun(sun) else "shadow"
        return ""
    region = regions(scene, origin, rays, ground)
    elevation = np.degrees(np.arcsin(np.clip(rays[..., 2], -1, 1)))
    forward = rays[h // 2, w // 2]
    across = np.degrees(np.arccos(np.clip(
        (rays[..., :2] @ forward[:2]) / np.linalg.norm(rays[..., :2], axis=2)
        / np.linalg.norm(forward[:2]), -1, 1)))
    lit = region == "lit"
    near_sun = np.degrees(np.arccos(np.clip(rays @ np.array(sun), -1, 1))) < 3.0
    rows = []
    if lit.sum() == 0:
        sys.exit(f"{name}: no sunlit ground in view")
    base = [(img[lit] @ LUMA).mean() for img in (a, b)]
    for e in SKY_ELEVATIONS:
        window = (region == "sky") & (abs(elevation - e) < 1.5) & (across < 10) & ~near_sun
        if window.sum() == 0:
            continue
        m = [img[window].mean(axis=0) for img in (a, b)]
        rows.append((f"sky {e}°", *[(c @ LUMA) / g for c, g in zip(m, base)]))
        rows.append((f"sky {e}° blue/red", *[c[2] / c[0] for c in m]))
    # The shadow's inside: its pixels whose eight neighbours are shadow too.
    inside = region == "shadow"
    shadow = inside.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shadow &= np.roll(np.roll(inside, dy, 0), dx, 1)
    if shadow.sum() > 0:
        rows.append(("shadow / lit ground", *[(img[shadow] @ LUMA).mean() / g for img, g in zip((a, b), base)]))
    return rows


def disc_rows(args, folder, sun_deg):
    """The sun disc's linear blue/red and green/red in both renderers: a 1.5° view of it."""
    size = 32
    _, _, a, b, _, _ = both_renders(args, folder, f"disc{sun_deg}", sun_deg, 0.0, sun_deg, 1.5,
                                    size, size, False)
    rows = []
    out = []
    for img in (a, b):
        lum = img @ LUMA
        disc = lum > 20 * np.median(lum)
        c = img[disc].mean(axis=0)
        out.append((c[2] / c[0], c[1] / c[0]))
    rows.append(("disc blue/red", out[0][0], out[1][0]))
    rows.append(("disc green/red", out[0][1], out[1][1]))
    return rows


def sky_table(args):
    folder = args.out or tempfile.mkdtemp(prefix="mirage-sky-")
    os.makedirs(folder, exist_ok=True)
    table = []
    for sun_deg in args.suns:
        for toward in (True, False):
            view = "toward the sun" if toward else "away from the sun"
            table += [(sun_deg, view, *r) for r in sky_rows(args, folder, sun_deg, toward)]
    for sun_deg in args.discs:
        table += [(sun_deg, "the disc", *r) for r in disc_rows(args, folder, sun_deg)]
    print(f"{args.width}×{args.height} views, Cycles {args.samples} spp, Blender's default densities")
    print("| sun | view | quantity | mirage | Cycles | mirage / Cycles |")
    print("|---|---|---|---|---|---|")
    for sun_deg, view, q, m, c in table:
        print(f"| {sun_deg}° | {view} | {q} | {m:.3f} | {c:.3f} | {m / c:.2f} |")
    if args.csv:
        with open(args.csv, "w") as f:
            f.write("sun_deg,view,quantity,mirage,cycles\n")
            f.writelines(f"{s},{v},{q},{m:.5g},{c:.5g}\n" for s, v, q, m, c in table)
    print(f"files in {folder}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mirage", default="mirage", help="the mirage binary")
    parser.add_argument("--scene", default="builtin:road")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--height", type=int, default=180)
    parser.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel")
    parser.add_argument("--out", default=None, help="folder for the files (default: a temp one)")
    parser.add_argument("--sky-table", action="store_true", help="the sky, shadow and sun table")
    parser.add_argument("--suns", type=lambda v: [float(x) for x in v.split(",")],
                        default=[5.0, 30.0, 60.0], help="sun elevations of the sky table")
    parser.add_argument("--discs", type=lambda v: [float(x) for x in v.split(",")],
                        default=[1.0, 5.0, 30.0], help="sun elevations of the disc rows")
    parser.add_argument("--csv", default=None, help="the sky table's numbers as CSV")
    args = parser.parse_args()
    if args.sky_table:
        return sky_table(args)
    out = args.out or tempfile.mkdtemp(prefix="mirage-cycles-")
    os.makedirs(out, exist_ok=True)
    glb = os.path.join(out, "world.glb")
    ours = os.path.join(out, "mirage.exr")
    theirs = os.path.join(out, "cycles.exr")
    run = lambda *a: subprocess.run([args.mirage, *a], check=True, capture_output=True)
    run("export", args.scene, "--out", glb)
    run("render", args.scene, "--straight", "--out", ours, "--width", str(args.width),
        "--height", str(args.height), "--spp", "16")

    scene, sun, elevation = cycles_render(glb, theirs, args.width, args.height, args.samples)
    # Each pixel's camera ray, cast in Blender: what it meets and whether the sun sees it.
    w, h = args.width, args.height
    origin, rays = pixel_rays(scene, w, h)

    def kind(p, n, sees_sun):
        lit = n.dot(sun) > 0.05 and sees_sun(sun)
        if n.z > 0.999 and abs(p.z) < 0.05 and abs(p.x) > 4.0:
            return "sunlit ground" if lit else "shadowed ground"
        if abs(n.z) < 0.2:
            if lit:
                return "sunlit faces"
            if n.dot(sun) < -0.05:
                return "shaded faces"
        return ""
    region = regions(scene, origin, rays, kind)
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
          f"{math.degrees(elevation):.1f}° elevation")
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
