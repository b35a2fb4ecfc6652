"""The operators: add a pair of empties, solve, set the compositor up to bend the render."""

import os
import time

import bpy
from bpy.props import FloatVectorProperty

from . import shot
from .camera import render_size, to_blender
from .properties import reset_params

PATHS_OBJECT = "Mirage Light Paths"
TREE_NAME = "Mirage Compositing"


def _collection(context):
    coll = bpy.data.collections.get(shot.PAIRS_COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(shot.PAIRS_COLLECTION)
    if coll.name not in context.scene.collection.children:
        context.scene.collection.children.link(coll)
    return coll


def _empty(name, display, location, number, role, coll):
    obj = bpy.data.objects.new(name, None)
    obj.empty_display_type = display
    obj.empty_display_size = 0.5
    obj.location = location
    obj["mirage_pair"] = number
    obj["mirage_role"] = role
    coll.objects.link(obj)
    return obj


class MIRAGE_OT_add_pair(bpy.types.Operator):
    """Add a source and a destination empty: the object at the source must appear at the
    destination (move them apart; together they are an anchor)"""

    bl_idname = "mirage.add_pair"
    bl_label = "Add Pair"
    bl_options = {"REGISTER", "UNDO"}

    source: FloatVectorProperty(name="Source", subtype="TRANSLATION", size=3)
    destination: FloatVectorProperty(name="Destination", subtype="TRANSLATION", size=3)

    def invoke(self, context, _event):
        self.source = context.scene.cursor.location
        self.destination = context.scene.cursor.location
        return self.execute(context)

    def execute(self, context):
        coll = _collection(context)
        taken = [int(o["mirage_pair"]) for o in context.scene.objects if "mirage_pair" in o]
        number = max(taken, default=-1) + 1
        _empty("Mirage Source", "CUBE", self.source, number, "source", coll)
        dst = _empty("Mirage Destination", "SPHERE", self.destination, number, "destination", coll)
        dst["mirage_anchor"] = False
        return {"FINISHED"}


def _settings_params(settings):
    if not settings.params:
        reset_params(settings)
    return {p.name: p.value for p in settings.params}


def draw_paths(context, scene, params):
    """The pairs' light paths as the curve object `Mirage Light Paths` (replaced on every
    solve), in Blender's axes."""
    curve = bpy.data.curves.get(PATHS_OBJECT) or bpy.data.curves.new(PATHS_OBJECT, "CURVE")
    curve.dimensions = "3D"
    curve.splines.clear()
    for path in scene.trace(params=params):
        if path.kind != "light":
            continue
        points = path.points
        spline = curve.splines.new("POLY")
        spline.points.add(len(points) - 1)
        for p, q in zip(spline.points, points):
            p.co = (*to_blender(q), 1.0)
    obj = bpy.data.objects.get(PATHS_OBJECT)
    if obj is None:
        obj = bpy.data.objects.new(PATHS_OBJECT, curve)
        _collection(context).objects.link(obj)
    return obj


class MIRAGE_OT_solve(bpy.types.Operator):
    """Solve the field so that every pair is met, seen from the active camera"""

    bl_idname = "mirage.solve"
    bl_label = "Solve"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        import mirage

        settings = context.scene.mirage
        start = _settings_params(settings)
        try:
            scene = shot.mirage_scene(context, params=start)
            if not scene.pairs:
                self.report({"ERROR"}, "no pairs: add one with Add Pair")
                return {"CANCELLED"}
            solution = scene.solve()
        except (ValueError, mirage.SceneError, mirage.RenderError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        for item in settings.params:
            item.value = solution.params.get(item.name, item.value)
        results = solution.pairs
        settings.converged = solution.converged
        settings.max_residual_px = max((r.residual_px for r in results), default=0.0)
        for r in results:
            self.report({"INFO"}, f"{r.name}: {'met' if r.met else 'MISSED'}, {r.residual_px:.3f} px")
        for m in solution.messages:
            self.report({"WARNING"}, m)
        if settings.show_paths:
            draw_paths(context, scene, solution.params)
        level = "INFO" if solution.converged else "WARNING"
        self.report(
            {level},
            f"{'met' if solution.converged else 'not met'}: worst miss "
            f"{settings.max_residual_px:.3f} px in {solution.solve_ms:.0f} ms",
        )
        return {"FINISHED"}


def stmap_folder(context):
    """The folder STMaps go to: the setting, `//` resolved against the .blend file (or the
    temporary folder for an unsaved file)."""
    folder = context.scene.mirage.stmap_dir
    if folder.startswith("//") and not bpy.data.filepath:
        folder = os.path.join(bpy.app.tempdir or shot._session_folder(), folder[2:])
    folder = bpy.path.abspath(folder)
    os.makedirs(folder, exist_ok=True)
    return folder


def write_stmaps(context, scene, params):
    """The STMap of the active camera at the render size: one file, or one per frame of the
    scene's range with turbulence (`stmap.####.exr`). Returns the first file's path and
    whether it is a sequence."""
    import mirage

    width, height = render_size(context.scene.render)
    folder = stmap_folder(context)
    sequence = context.scene.mirage.turbulence > 0.0
    frames = (
        range(context.scene.frame_start, context.scene.frame_end + 1) if sequence else [None]
    )
    first = None
    for frame in frames:
        name = "stmap.exr" if frame is None else f"stmap.{frame:04d}.exr"
        planes = scene.render(
            width=width, height=height, spp=1, aovs=("stmap",), params=params, frame=frame
        )
        path = os.path.join(folder, name)
        stmap = planes["stmap"].copy()
        # Blender's Map UV reads the third component as the pixel's coverage: where the map
        # is defined (A = 1) it must be 1, not the 0 an STMap keeps there.
        stmap[..., 2] = stmap[..., 3]
        mirage.write_exr(path, {"rgba": stmap})
        first = first or path
    return first, sequence


def _compositor_tree(context):
    """The scene's compositing node tree, emptied: Blender 5's node group, or the older
    scene tree."""
    scene = context.scene
    if hasattr(scene, "compositing_node_group"):
        tree = bpy.data.node_groups.get(TREE_NAME) or bpy.data.node_groups.new(
            TREE_NAME, "CompositorNodeTree"
        )
        tree.nodes.clear()
        tree.interface.clear()
        tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
        scene.compositing_node_group = tree
        return tree, tree.nodes.new("NodeGroupOutput")
    scene.use_nodes = True
    tree = scene.node_tree
    tree.nodes.clear()
    return tree, tree.nodes.new("CompositorNodeComposite")


def build_compositor(context, stmap_path, sequence):
    """Render Layers → Map UV (by the STMap) → the output."""
    image = bpy.data.images.load(stmap_path, check_existing=False)
    image.colorspace_settings.name = "Non-Color"
    tree, output = _compositor_tree(context)
    layers = tree.nodes.new("CompositorNodeRLayers")
    stmap = tree.nodes.new("CompositorNodeImage")
    stmap.image = image
    if sequence:
        image.source = "SEQUENCE"
        scene = context.scene
        stmap.frame_duration = scene.frame_end - scene.frame_start + 1
        stmap.frame_start = scene.frame_start
        stmap.frame_offset = scene.frame_start - 1
    stmap.label = "Mirage STMap"
    warp = tree.nodes.new("CompositorNodeMapUV")
    warp.label = "Mirage"
    tree.links.new(layers.outputs["Image"], warp.inputs["Image"])
    tree.links.new(stmap.outputs["Image"], warp.inputs["UV"])
    tree.links.new(warp.outputs["Image"], output.inputs[0])
    layers.location, stmap.location = (-400, 150), (-400, -150)
    warp.location, output.location = (0, 0), (300, 0)
    context.scene.render.use_compositing = True
    return tree


class MIRAGE_OT_setup_compositor(bpy.types.Operator):
    """Render the STMap of the solved mirage and bend every render (F12) by it"""

    bl_idname = "mirage.setup_compositor"
    bl_label = "Set Up Compositor"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        import mirage

        params = _settings_params(context.scene.mirage)
        t0 = time.perf_counter()
        try:
            scene = shot.mirage_scene(context, meshes=True, params=params)
            path, sequence = write_stmaps(context, scene, params)
        except (ValueError, OSError, mirage.SceneError, mirage.RenderError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        build_compositor(context, path, sequence)
        self.report(
            {"INFO"}, f"STMap{' sequence' if sequence else ''} {path} in {time.perf_counter() - t0:.1f} s"
        )
        return {"FINISHED"}


CLASSES = (MIRAGE_OT_add_pair, MIRAGE_OT_solve, MIRAGE_OT_setup_compositor)

