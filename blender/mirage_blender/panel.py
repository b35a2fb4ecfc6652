"""The Mirage tab in the 3D view's sidebar."""

import bpy

from . import shot


class MIRAGE_PT_panel(bpy.types.Panel):
    bl_label = "Mirage"
    bl_idname = "MIRAGE_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Mirage"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.mirage
        col = layout.column(align=True)
        col.prop(settings, "model")
        if settings.model == "logistic":
            col.prop(settings, "start")
        col.prop(settings, "earth")
        box = layout.box()
        box.label(text="Parameters")
        for item in settings.params:
            box.prop(item, "value", text=item.name)
        col = layout.column(align=True)
        col.prop(settings, "turbulence")
        if settings.turbulence > 0.0:
            col.prop(settings, "turbulence_scale_m")
            col.prop(settings, "turbulence_wind")
        box = layout.box()
        box.label(text="Pairs")
        for number, source, destination in shot.pairs(context.scene):
            row = box.row(align=True)
            row.label(text=f"pair {number}: {source.name} → {destination.name}")
            row.prop(destination, '["mirage_anchor"]', text="anchor")
        box.operator("mirage.add_pair", icon="EMPTY_ARROWS")
        row = layout.row(align=True)
        row.operator("mirage.solve", icon="PLAY")
        row.prop(settings, "show_paths", text="", icon="CURVE_PATH")
        status = layout.row()
        status.label(
            text=f"{'met' if settings.converged else 'not met'}, worst miss {settings.max_residual_px:.3f} px",
            icon="CHECKMARK" if settings.converged else "ERROR",
        )
        layout.prop(settings, "stmap_dir")
        layout.operator("mirage.setup_compositor", icon="NODE_COMPOSITING")


CLASSES = (MIRAGE_PT_panel,)

