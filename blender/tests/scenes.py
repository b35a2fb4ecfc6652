"""Scenes the add-on's tests and bench build in Blender: an empty one, a camera, the road."""

import math

import bpy


def fresh():
    """An empty scene with mirage's settings at their defaults."""
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.cameras,
                       bpy.data.lights, bpy.data.curves, bpy.data.images, bpy.data.node_groups):
        for item in list(collection):
            collection.remove(item)
    for coll in list(bpy.data.collections):
        bpy.data.collections.remove(coll)
    scene = bpy.context.scene
    for key in ("model", "start", "earth", "turbulence", "converged", "max_residual_px"):
        scene.mirage.property_unset(key)
    scene.mirage.params.clear()
    if hasattr(scene, "compositing_node_group"):
        scene.compositing_node_group = None
    return scene


def camera(scene, location, rotation_deg, lens, width, height, **data):
    cam = bpy.data.cameras.new("Camera")
    cam.lens = lens
    for k, v in data.items():
        setattr(cam, k, v)
    obj = bpy.data.objects.new("Camera", cam)
    obj.location = location
    obj.rotation_euler = [math.radians(a) for a in rotation_deg]
    scene.collection.objects.link(obj)
    scene.camera = obj
    scene.render.resolution_x, scene.render.resolution_y = width, height
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = scene.render.pixel_aspect_y = 1.0
    bpy.context.view_layer.update()
    return obj


def material(name, color):
    m = bpy.data.materials.new(name)
    m.diffuse_color = (*color, 1.0)
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    return m


def road_scene():
    """A grey ground, a 3 m red box 600 m out, a camera 1.5 m up with a 1160 mm lens (about
    1.8° across) looking along +y, under a blue sky and a sun."""
    scene = fresh()
    bpy.ops.mesh.primitive_plane_add(size=6000.0, location=(0.0, 1000.0, 0.0))
    bpy.context.active_object.data.materials.append(material("Road", (0.25, 0.25, 0.25)))
    bpy.ops.mesh.primitive_cube_add(size=3.0, location=(0.0, 600.0, 1.5))
    box = bpy.context.active_object
    box.name = "Box"
    box.data.materials.append(material("Red", (0.8, 0.02, 0.02)))
    camera(scene, (0.0, 0.0, 1.5), (90.0 - math.degrees(math.atan(0.5 / 600.0)), 0.0, 0.0),
           1160.0, 320, 180, sensor_fit="AUTO", sensor_width=36.0)
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy = 3.0
    sun_obj = bpy.data.objects.new("Sun", sun)
    sun_obj.rotation_euler = (math.radians(40.0), 0.0, math.radians(30.0))
    scene.collection.objects.link(sun_obj)
    if scene.world is None:
        scene.world = bpy.data.worlds.new("World")
    scene.world.use_nodes = True
    scene.world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.3, 0.5, 0.9, 1.0)
    scene.render.engine = "CYCLES"
    scene.cycles.samples = 8
    scene.cycles.use_denoising = False
    scene.cycles.device = "CPU"
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    bpy.context.view_layer.update()
    return scene


