"""The add-on in Blender's Python module (`pip install bpy`), headless: pairs as empties, a solve
that meets them, the compositor bending a Cycles render, and Blender's camera agreeing with
mirage's to a fraction of a pixel.

Run with `blender/`'s parent on the path: `python -m pytest blender/tests` (scripts/test-blender.sh).
"""

import math
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")
from bpy_extras.object_utils import world_to_camera_view  # noqa: E402
from mathutils import Vector  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(__file__))
import mirage  # noqa: E402
import mirage_blender  # noqa: E402
from mirage_blender.camera import to_mirage  # noqa: E402
from scenes import camera, fresh, road_scene  # noqa: E402

mirage_blender.register()


def blender_pixels(scene, points):
    """Pixel coordinates (x right, y down) of Blender points by Blender's own projection."""
    w = scene.render.resolution_x * scene.render.resolution_percentage // 100
    h = scene.render.resolution_y * scene.render.resolution_percentage // 100
    out = []
    for p in points:
        v = world_to_camera_view(scene, scene.camera, Vector(p))
        out.append((v.x * w, (1.0 - v.y) * h))
    return np.array(out)


CASES = [
    # (resolution, sensor fit, sensor mm (width, height), shift, pixel aspect x:y, percentage)
    ((640, 360), "AUTO", (36.0, 24.0), (0.0, 0.0), (1.0, 1.0), 100),
    ((360, 640), "AUTO", (36.0, 24.0), (0.0, 0.0), (1.0, 1.0), 100),
    ((640, 360), "HORIZONTAL", (23.76, 13.365), (0.1, -0.05), (1.0, 1.0), 50),
    ((640, 360), "VERTICAL", (36.0, 20.0), (-0.08, 0.12), (1.0, 1.0), 100),
    ((360, 640), "VERTICAL", (36.0, 30.0), (0.2, 0.0), (1.0, 1.0), 100),
    ((720, 576), "AUTO", (36.0, 24.0), (0.05, 0.1), (16.0, 15.0), 100),
    ((960, 540), "HORIZONTAL", (36.0, 24.0), (0.0, 0.3), (2.0, 1.0), 100),
]


@pytest.mark.parametrize("resolution,fit,sensor,shift,aspect,percent", CASES)
def test_points_project_where_blender_sees_them(resolution, fit, sensor, shift, aspect, percent):
    scene = fresh()
    camera(scene, (3.0, -2.0, 1.7), (82.0, 4.0, 25.0), 35.0, *resolution, sensor_fit=fit,
           sensor_width=sensor[0], sensor_height=sensor[1], shift_x=shift[0], shift_y=shift[1])
    scene.render.resolution_percentage = percent
    scene.render.pixel_aspect_x, scene.render.pixel_aspect_y = aspect
    bpy.context.view_layer.update()
    rng = np.random.default_rng(7)
    cam = scene.camera.matrix_world
    # Points spread over Blender's own view frame (shift included), 5–400 m out, and a
    # little beyond its edges.
    frame = scene.camera.data.view_frame(scene=scene)
    xs, ys, z = [c.x for c in frame], [c.y for c in frame], frame[0].z
    points = []
    for _ in range(40):
        local = Vector((rng.uniform(min(xs), max(xs)) * 1.1, rng.uniform(min(ys), max(ys)) * 1.1, z))
        points.append(tuple(cam @ (local * rng.uniform(5, 400) / -z)))
    want = blender_pixels(scene, points)
    got = mirage_blender.mirage_scene(bpy.context, meshes=False).project(
        np.array([to_mirage(p) for p in points])
    )
    # Only points Blender frames count (its frame edges are the image's).
    w, h = mirage_blender.camera.render_size(scene.render)
    inside = (want[:, 0] > 0) & (want[:, 0] < w) & (want[:, 1] > 0) & (want[:, 1] < h)
    assert inside.sum() >= 20
    miss = np.abs(got[inside] - want[inside]).max()
    assert miss < 0.25, f"{miss:.4f} px"


def render_pixels(scene, path):
    """An F12 render written to `path`, read back as float RGB rows from the top."""
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path, check_existing=False)
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    bpy.data.images.remove(image)
    return px.reshape(h, w, 4)[::-1, :, :3]


def red(rgb):
    return (rgb[..., 0] > 0.25) & (rgb[..., 0] > 3.0 * rgb[..., 1]) & (rgb[..., 0] > 3.0 * rgb[..., 2])


def test_pairs_solve_and_the_compositor_bends_the_render_into_an_inferior_mirage(tmp_path):
    scene = road_scene()
    # Two pairs added at one point, then their empties moved as an artist drags them.
    # Pair 0: the box 1.1 m up must appear on the road 300 m out, 0.15 m up (a line of sight
    # that would meet the ground short of the box); pair 1: the box at 2.5 m stays (anchor).
    bpy.ops.mirage.add_pair()
    bpy.ops.mirage.add_pair()
    moves = {
        "Mirage Source": (0.0, 600.0, 1.1),
        "Mirage Destination": (0.0, 300.0, 0.15),
        "Mirage Source.001": (0.0, 600.0, 2.5),
        "Mirage Destination.001": (0.0, 600.0, 2.5),
    }
    for name, at in moves.items():
        bpy.data.objects[name].location = at
    bpy.context.view_layer.update()
    assert hasattr(bpy.types, "MIRAGE_PT_panel")
    empties = sorted(o.name for o in bpy.data.collections["Mirage Pairs"].objects)
    assert empties == ["Mirage Destination", "Mirage Destination.001", "Mirage Source",
                       "Mirage Source.001"]
    src = bpy.data.objects["Mirage Source.001"]
    assert (src["mirage_pair"], src["mirage_role"]) == (1, "source")
    # The anchor toggle makes a pair an anchor wherever its destination is.
    dst = bpy.data.objects["Mirage Destination"]
    dst["mirage_anchor"] = True
    pairs = mirage_blender.mirage_scene(bpy.context, meshes=False).pairs
    assert pairs[0].anchor and tuple(pairs[0].destination) == tuple(pairs[0].source)
    dst["mirage_anchor"] = False
    assert not mirage_blender.mirage_scene(bpy.context, meshes=False).pairs[0].anchor
    assert bpy.ops.mirage.solve() == {"FINISHED"}
    settings = scene.mirage
    assert settings.start == "hot" and len(settings.params) == 8
    assert settings.converged
    assert settings.max_residual_px < 0.1
    paths = bpy.data.objects["Mirage Light Paths"]
    assert len(paths.data.splines) == 2
    # The solved parameters are the scene's: a fresh solve from them is already met.
    solved = {p.name: p.value for p in settings.params}
    again = mirage_blender.mirage_scene(bpy.context, meshes=False).solve(params=solved)
    assert max(r.residual_px for r in again.pairs) < 0.1

    before = render_pixels(scene, str(tmp_path / "before.png"))
    settings.stmap_dir = str(tmp_path / "stmaps") + os.sep
    assert bpy.ops.mirage.setup_compositor() == {"FINISHED"}
    tree = scene.compositing_node_group
    assert {n.bl_idname for n in tree.nodes} >= {"CompositorNodeRLayers", "CompositorNodeMapUV",
                                                  "CompositorNodeImage", "NodeGroupOutput"}
    after = render_pixels(scene, str(tmp_path / "after.png"))

    # Where the box's base meets the road in the straight view, from Blender's projection.
    base_row = blender_pixels(scene, [(0.0, 598.5, 0.0)])[0][1]
    below = slice(int(math.ceil(base_row)) + 2, 180)
    assert red(before[below]).sum() == 0, "the straight render has red under the box"
    mirage_px = red(after[below]).sum()
    assert mirage_px >= 20, f"{mirage_px} red pixels under the box after the compositor"
    # Above the horizon nothing bends: the sky stays as it was.
    assert np.abs(after[:20] - before[:20]).mean() < 0.02
    # The image is inverted: down its rows the STMap reads ever higher rows of the straight
    # view (v grows) where the mirage shows the box.
    stmap = mirage.read_exr(str(tmp_path / "stmaps" / "stmap.exr"))["G"]
    rows = [j for j in range(below.start, 180) if red(after[j, 160])]
    assert len(rows) >= 3
    v = stmap[rows, 160]
    assert np.all(np.diff(v) > 0), v


def test_the_model_and_start_set_the_parameters_the_solve_starts_from():
    scene = fresh()
    settings = scene.mirage
    settings.model = "apm"
    names = {p.name for p in settings.params}
    assert names == set(mirage_blender.properties.model_defaults("apm"))
    settings.model = "logistic"
    settings.start = "cold"
    values = {p.name: p.value for p in settings.params}
    assert (values["n_inv"], values["h_ciso"], values["a_inv"]) == (1.0, 8.0, 2.0)



def test_turbulence_gives_an_stmap_per_frame_as_an_image_sequence(tmp_path):
    scene = road_scene()
    bpy.ops.mirage.add_pair(source=(0.0, 600.0, 1.1), destination=(0.0, 300.0, 0.15))
    bpy.ops.mirage.add_pair(source=(0.0, 600.0, 2.5), destination=(0.0, 600.0, 2.5))
    assert bpy.ops.mirage.solve() == {"FINISHED"}
    scene.mirage.turbulence = 2e-5
    scene.frame_start, scene.frame_end = 1, 3
    scene.render.resolution_x, scene.render.resolution_y = 96, 54
    scene.mirage.stmap_dir = str(tmp_path) + os.sep
    assert bpy.ops.mirage.setup_compositor() == {"FINISHED"}
    maps = [mirage.read_exr(str(tmp_path / f"stmap.{f:04d}.exr"))["G"] for f in (1, 2, 3)]
    assert all(m.shape == (54, 96) for m in maps)
    # The shimmer moves from frame to frame.
    assert np.abs(maps[1] - maps[0]).max() > 1e-4 and np.abs(maps[2] - maps[1]).max() > 1e-4
    node = next(n for n in scene.compositing_node_group.nodes if n.bl_idname == "CompositorNodeImage")
    assert node.image.source == "SEQUENCE" and node.frame_duration == 3


def test_a_camera_animated_in_blender_reads_back_from_its_gltf_frame_by_frame(tmp_path):
    """Blender's own glTF exporter writes the animated camera; mirage's `[camera] from_gltf`
    reads it and projects as Blender does at each frame."""
    scene = fresh()
    cam = camera(scene, (0.0, 0.0, 1.5), (88.0, 0.0, 0.0), 50.0, 320, 180)
    scene.render.fps = 24
    scene.frame_start, scene.frame_end = 1, 25
    for frame, x, pan in ((1, 0.0, 0.0), (25, 4.0, 12.0)):
        scene.frame_set(frame)
        cam.location.x = x
        cam.rotation_euler.z = math.radians(pan)
        cam.keyframe_insert("location", frame=frame)
        cam.keyframe_insert("rotation_euler", frame=frame)
    path = str(tmp_path / "shot.glb")
    bpy.ops.export_scene.gltf(filepath=path, export_format="GLB", export_cameras=True,
                              export_animations=True, export_yup=True)
    text = (f'[camera]\nfrom_gltf = "shot.glb"\ngltf_camera = "Camera"\nwidth = 320\n'
            f'height = 180\n[atmosphere]\nmodel = "logistic"\n')
    shot = mirage.Scene.from_toml(text, base_dir=str(tmp_path))
    rng = np.random.default_rng(3)
    for frame in (1, 13, 25):
        scene.frame_set(frame)
        frame_box = cam.data.view_frame(scene=scene)
        points = [tuple(cam.matrix_world @ (Vector((rng.uniform(-0.9, 0.9) * frame_box[0].x,
                                                     rng.uniform(-0.9, 0.9) * frame_box[0].y,
                                                     frame_box[0].z)) * rng.uniform(5, 200)))
                  for _ in range(20)]
        want = blender_pixels(scene, points)
        # glTF keeps seconds: the exporter writes Blender's frame f at f/fps s, which is
        # mirage's frame f at the scene's fps.
        got = shot.project(np.array([to_mirage(p) for p in points]), frame=frame)
        assert np.abs(got - want).max() < 0.25, (frame, np.abs(got - want).max())
