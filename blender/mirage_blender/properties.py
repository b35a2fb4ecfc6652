"""`scene.mirage`: the field's model, Earth, parameters and shimmer, and the last solve's outcome."""

import bpy
from bpy.props import (
    BoolProperty,
    CollectionProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    StringProperty,
)

MODELS = [
    ("logistic", "Logistic", "The thesis's 8-parameter logistic index profile (Eq. 4.3)"),
    ("apm", "APM", "A temperature profile over the ground (the thesis's Eq. 4.2)"),
    ("standard", "Standard air", "Temperatures of real air: a surface layer and an inversion"),
    ("gradient", "Gradient", "A constant vertical index gradient"),
]

# Start values for the logistic model (effective Eq. 4.3 values, as examples/road-inferior.toml
# and examples/sea-superior.toml start): the solve moves from these, and least change keeps
# what the pairs do not ask for near them.
STARTS = [
    ("hot", "Hot surface", "A hot layer over the ground: inferior mirages over roads and sand"),
    ("cold", "Inversion", "Warm air over cold: superior mirages, looming, Fata Morgana over sea"),
    ("model", "Model's own", "mirage's start values for the model"),
]
LOGISTIC_STARTS = {
    "hot": {"n_bg": 0.2, "n_inv": 0.0, "n_hotspot": 1.0, "a_hotspot": 0.15, "k_s": 5e-5},
    "cold": {"n_inv": 1.0, "h_ciso": 8.0, "a_inv": 2.0},
    "model": {},
}

EARTHS = [
    ("flat", "Flat", "A flat ground at z = 0"),
    ("sphere", "Sphere", "The round Earth, its top at the origin"),
]


def model_defaults(model):
    """The start parameters mirage gives `model`, by name."""
    import mirage

    camera = {"position": [0.0, 1.5, 0.0], "look_at": [0.0, 1.5, 100.0], "fov_y_deg": 10.0,
              "width": 16, "height": 16}
    return mirage.Scene.from_dict({"camera": camera, "atmosphere": {"model": model}}).params


def reset_params(settings):
    """The parameter list of the settings' model at its start values: mirage's, with the
    chosen start's for the logistic model."""
    settings.params.clear()
    values = model_defaults(settings.model)
    if settings.model == "logistic":
        values.update(LOGISTIC_STARTS[settings.start])
    for name, value in values.items():
        item = settings.params.add()
        item.name = name
        item.value = value


def _model_changed(self, _context):
    reset_params(self)
    self.converged = False


class MirageParam(bpy.types.PropertyGroup):
    """One field parameter: its name in mirage and its effective value."""

    value: FloatProperty(name="Value", precision=8, step=0.01)


class MirageSettings(bpy.types.PropertyGroup):
    model: EnumProperty(name="Model", items=MODELS, default="logistic", update=_model_changed)
    start: EnumProperty(
        name="Start",
        description="Where the solve starts (logistic model)",
        items=STARTS,
        default="hot",
        update=_model_changed,
    )
    earth: EnumProperty(name="Earth", items=EARTHS, default="flat")
    params: CollectionProperty(type=MirageParam, name="Parameters")
    turbulence: FloatProperty(
        name="Turbulence",
        description="Heat shimmer: rms index deviation at the ground (0: none; up to 1e-4)",
        default=0.0,
        min=0.0,
        max=1e-4,
        precision=7,
        step=0.0001,
    )
    turbulence_scale_m: FloatProperty(
        name="Eddy size", description="The largest eddies, metres", default=0.5, min=1e-3, max=1e4
    )
    turbulence_wind: FloatVectorProperty(
        name="Wind",
        description="The wind carrying the eddies (m/s, Blender's axes): the shimmer moves with it",
        default=(2.0, 0.0, 0.0),
        size=3,
        subtype="VELOCITY",
    )
    converged: BoolProperty(name="Converged", description="Whether the last solve met every pair")
    max_residual_px: FloatProperty(
        name="Worst miss (px)", description="The last solve's largest miss, pixels", precision=4
    )
    stmap_dir: StringProperty(
        name="STMaps",
        description="Where the STMaps are written (// is the .blend file's folder)",
        default="//mirage/",
        subtype="DIR_PATH",
    )
    show_paths: BoolProperty(
        name="Light paths",
        description="Draw the pairs' light paths as the curve object 'Mirage Light Paths'",
        default=True,
    )


CLASSES = (MirageParam, MirageSettings)



def attach():
    bpy.types.Scene.mirage = bpy.props.PointerProperty(type=MirageSettings)


def detach():
    del bpy.types.Scene.mirage
