"""Blender's camera and axes as mirage's: pure functions of the camera data and render settings.

Blender is Z-up; mirage (like glTF, and Blender's glTF exporter) is Y-up, so a Blender point
`(x, y, z)` is `(x, z, -y)` in mirage. The lens follows Blender's own view plane
(`BKE_camera_params_compute_viewplane`): the sensor fit picks which side the sensor width (or,
for a vertical fit, height) spans, the lens shift is in units of that side, and a pixel's
aspect is `pixel_aspect_x / pixel_aspect_y`.
"""

import math


def to_mirage(v):
    """A Blender point or direction in mirage's axes."""
    x, y, z = v
    return (float(x), float(z), float(-y))


def to_blender(v):
    """A mirage point or direction in Blender's axes."""
    x, y, z = v
    return (float(x), float(-z), float(y))


def render_size(render):
    """The rendered image's size in pixels: the resolution times its percentage, as Blender
    rounds it (down)."""
    return (
        render.resolution_x * render.resolution_percentage // 100,
        render.resolution_y * render.resolution_percentage // 100,
    )


def camera_keys(camera_object, render):
    """The mirage `[camera]` keys of a Blender camera object under `render`'s settings.

    Raises ValueError for a camera mirage cannot model (orthographic, panoramic)."""
    data = camera_object.data
    if data.type != "PERSP":
        raise ValueError(
            f"camera {camera_object.name!r} is {data.type.lower()}; mirage needs a perspective camera"
        )
    width, height = render_size(render)
    aspect_x, aspect_y = render.pixel_aspect_x, render.pixel_aspect_y
    pixel_aspect = aspect_x / aspect_y
    ycor = aspect_y / aspect_x  # a pixel's height in pixel widths
    fit = data.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if aspect_x * width >= aspect_y * height else "VERTICAL"
    sensor = data.sensor_height if data.sensor_fit == "VERTICAL" else data.sensor_width
    if fit == "HORIZONTAL":
        # The sensor spans the width: the focal length in pixel widths, then in heights.
        focal_rows = data.lens * width / sensor * pixel_aspect
        side = width  # the shift's unit, in pixel widths
    else:
        focal_rows = data.lens * height / sensor
        side = ycor * height
    larger = max(width, ycor * height)  # mirage's unit for the shift, in pixel widths
    rotation = camera_object.matrix_world.to_3x3().normalized()
    position = camera_object.matrix_world.translation
    forward = rotation @ _vector((0.0, 0.0, -1.0))
    up = rotation @ _vector((0.0, 1.0, 0.0))
    return {
        "position": to_mirage(position),
        "look_at": to_mirage(position + forward),
        "up": to_mirage(up),
        "fov_y_deg": math.degrees(2.0 * math.atan(0.5 * height / focal_rows)),
        "width": width,
        "height": height,
        "shift_x": data.shift_x * side / larger,
        "shift_y": data.shift_y * side / larger,
        "pixel_aspect": pixel_aspect,
    }


def _vector(v):
    from mathutils import Vector

    return Vector(v)
