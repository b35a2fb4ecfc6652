"""A Blender scene as a mirage scene: its active camera, pairs of empties, settings and meshes."""

import os
import tempfile

from .camera import camera_keys, to_mirage

PAIRS_COLLECTION = "Mirage Pairs"


def pairs(scene):
    """The scene's pairs as `(number, source, destination)` empties, by pair number; a pair
    missing one of its empties is left out."""
    by_number = {}
    for obj in scene.objects:
        number = obj.get("mirage_pair")
        role = obj.get("mirage_role")
        if number is None or role not in ("source", "destination"):
            continue
        by_number.setdefault(int(number), {})[role] = obj
    return [
        (n, roles["source"], roles["destination"])
        for n, roles in sorted(by_number.items())
        if "source" in roles and "destination" in roles
    ]


def is_anchor(source, destination):
    """Whether a pair is an anchor: its `anchor` toggle, or its empties at one place."""
    if destination.get("mirage_anchor", False):
        return True
    a, b = source.matrix_world.translation, destination.matrix_world.translation
    return (a - b).length < 1e-6


def pair_points(source, destination):
    """A pair's source and destination in mirage's axes (an anchor's destination is its
    source)."""
    src = to_mirage(source.matrix_world.translation)
    dst = src if is_anchor(source, destination) else to_mirage(destination.matrix_world.translation)
    return src, dst


def export_meshes(context, folder):
    """The visible meshes as one binary glTF in `folder` (Blender's own exporter, Y up), or
    None where there are none."""
    import bpy

    visible = [o for o in context.scene.objects if o.type == "MESH" and o.visible_get()]
    if not visible:
        return None
    path = os.path.join(folder, "mirage-meshes.glb")
    # The exporter takes the selection: the visible meshes only (not the light paths' curve),
    # the artist's selection put back after.
    selected = [o for o in context.scene.objects if o.select_get()]
    for o in selected:
        o.select_set(False)
    for o in visible:
        o.select_set(True)
    try:
        _export(path)
    finally:
        for o in visible:
            o.select_set(False)
        for o in selected:
            o.select_set(True)
    return path


def _export(path):
    import bpy

    bpy.ops.export_scene.gltf(
        filepath=path,
        export_format="GLB",
        use_selection=True,
        export_cameras=False,
        export_lights=False,
        export_apply=True,
        export_yup=True,
        export_animations=False,
        export_materials="EXPORT",
    )


def scene_data(context, mesh_path=None, params=None):
    """The mirage scene of the Blender scene as the scene file's tables (a dict):
    camera, atmosphere, pairs and meshes."""
    scene = context.scene
    settings = scene.mirage
    if scene.camera is None:
        raise ValueError("the scene has no active camera")
    atmosphere = {"model": settings.model}
    values = dict(params if params is not None else {p.name: p.value for p in settings.params})
    if values:
        atmosphere["params"] = values
    if settings.turbulence > 0.0:
        atmosphere["turbulence"] = {
            "strength": settings.turbulence,
            "scale_m": settings.turbulence_scale_m,
            "wind_m_s": list(to_mirage(settings.turbulence_wind)),
        }
    data = {
        "camera": camera_keys(scene.camera, scene.render),
        "world": {"earth": settings.earth},
        "atmosphere": atmosphere,
        "render": {"fps": scene.render.fps / scene.render.fps_base},
        "pairs": [],
    }
    for number, source, destination in pairs(scene):
        src, dst = pair_points(source, destination)
        data["pairs"].append({"name": f"pair {number}", "source": list(src),
                              "destination": list(dst)})
    if not data["pairs"]:
        del data["pairs"]
    if mesh_path is not None:
        data["meshes"] = [{"path": mesh_path}]
    return data


def mirage_scene(context, meshes=True, params=None):
    """The `mirage.Scene` of the Blender scene, in the glTF exporter's axes (a Blender point
    `(x, y, z)` is `(x, z, -y)`), with the visible meshes when `meshes` (exported to a
    temporary folder that lives as long as the Blender session)."""
    import mirage

    folder = _session_folder()
    mesh_path = export_meshes(context, folder) if meshes else None
    return mirage.Scene.from_dict(scene_data(context, mesh_path, params), base_dir=folder)


_FOLDER = []


def _session_folder():
    if not _FOLDER:
        _FOLDER.append(tempfile.mkdtemp(prefix="mirage-blender-"))
    return _FOLDER[0]
