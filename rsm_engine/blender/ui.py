# SPDX-License-Identifier: GPL-3.0-or-later
"""Render, light and pass panels, and Blender's own panels enabled for our engine."""
from __future__ import annotations

import bpy
from bpy.types import Panel

ENGINE = "RSM_VSM"

# Blender panels tagged for BLENDER_RENDER that we do not want (Cycles' recipe, ui.py
# get_panels): DATA_PT_light is replaced by the fuller DATA_PT_EEVEE_light below. Node
# editor copies (space_node.node_panel) share their COMPAT_ENGINES set with the original.
_EXCLUDE = {
    'DATA_PT_light',
    'NODE_DATA_PT_light',
    'VIEWLAYER_PT_filter',
    'VIEWLAYER_PT_layer_passes',
}

# EEVEE-only panels that show plain Blender data we honour (materials, world, light),
# looked up by name since they differ between Blender versions.
_EXTRA = (
    'EEVEE_MATERIAL_PT_context_material',
    'EEVEE_MATERIAL_PT_surface',
    'MATERIAL_PT_preview',
    'EEVEE_WORLD_PT_surface',
    'DATA_PT_EEVEE_light',
    'DATA_PT_preview',
    'WORLD_PT_viewport_display',
    'MATERIAL_PT_viewport',
)


def get_panels():
    panels = []
    for panel in bpy.types.Panel.__subclasses__():
        engines = getattr(panel, 'COMPAT_ENGINES', None)
        if engines is not None and 'BLENDER_RENDER' in engines \
                and panel.__name__ not in _EXCLUDE:
            panels.append(panel)
    for name in _EXTRA:
        panel = getattr(bpy.types, name, None)
        if panel is not None and hasattr(panel, 'COMPAT_ENGINES') and panel not in panels:
            panels.append(panel)
    return panels


class RSMVSMButtonsPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "render"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


class RSMVSM_RENDER_PT_indirect(RSMVSMButtonsPanel, Panel):
    bl_label = "Indirect Light"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.rsm_vsm
        col = layout.column()
        col.prop(settings, "indirect_strength", text="Strength")
        # Render and Viewport variants in pairs, as Cycles lists its samples.
        sub = col.column(align=True)
        sub.prop(settings, "samples", text="Samples Render")
        sub.prop(settings, "viewport_samples", text="Viewport")
        col.prop(settings, "sample_radius", text="Radius")
        col.prop(settings, "local_fraction")
        col.prop(settings, "bounce_map_size", text="Map Size")
        sub = col.column(align=True)
        sub.prop(settings, "indirect_downscale", text="Downscale Render")
        sub.prop(settings, "viewport_indirect_downscale", text="Viewport")
        col = layout.column(heading="Occlusion")
        col.prop(settings, "indirect_occlusion", text="")
        sub = col.column()
        sub.active = settings.indirect_occlusion
        sub.prop(settings, "occlusion_method")
        if settings.occlusion_method == 'VOXELS':
            res = sub.column(align=True)
            res.prop(settings, "voxel_resolution", text="Resolution Render")
            res.prop(settings, "viewport_voxel_resolution", text="Viewport")
        else:
            sub.prop(settings, "occlusion_thickness")


class RSMVSM_RENDER_PT_shadows(RSMVSMButtonsPanel, Panel):
    bl_label = "Shadows"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings = context.scene.rsm_vsm
        col = layout.column()
        col.prop(settings, "shadow_map_size", text="Map Size")
        col.prop(settings, "blur_radius")
        col.prop(settings, "soft_shadows")
        sub = col.column()
        sub.active = settings.soft_shadows
        samples = sub.column(align=True)
        samples.prop(settings, "soft_shadow_samples", text="Samples Render")
        samples.prop(settings, "viewport_soft_shadow_samples", text="Viewport")
        col = layout.column(align=True)
        col.prop(settings, "light_bleed_reduction", text="Light Bleed Reduction")
        col.prop(settings, "min_variance")


class RSMVSM_RENDER_PT_film(RSMVSMButtonsPanel, Panel):
    bl_label = "Film"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        settings, rd = context.scene.rsm_vsm, context.scene.render
        # Anti-aliasing samples in pairs, as EEVEE lists its samples; Filter Size is
        # Blender's own, as EEVEE's and Cycles' Film panels show it.
        col = layout.column(align=True)
        col.prop(settings, "film_samples", text="Anti-Aliasing Render")
        col.prop(settings, "viewport_film_samples", text="Viewport")
        sub = layout.column()
        sub.active = settings.film_samples > 1 or settings.viewport_film_samples > 1
        sub.prop(rd, "filter_size")
        layout.prop(rd, "film_transparent", text="Transparent")
        layout.prop(settings, "antialiasing")


class RSMVSM_RENDER_PT_passes(RSMVSMButtonsPanel, Panel):
    bl_label = "Passes"
    bl_options = {'DEFAULT_CLOSED'}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        view_layer = context.view_layer
        col = layout.column(heading="Data", align=True)
        col.prop(view_layer, "use_pass_z")
        col.prop(view_layer, "use_pass_normal")
        col = layout.column(heading="Light", align=True)
        col.prop(view_layer.rsm_vsm, "use_pass_direct")
        col.prop(view_layer.rsm_vsm, "use_pass_indirect")
        col.prop(view_layer.rsm_vsm, "use_pass_shadow")
        col = layout.column(heading="Diffuse", align=True)  # Blender's own, as Cycles has them
        col.prop(view_layer, "use_pass_diffuse_direct", text="Direct")
        col.prop(view_layer, "use_pass_diffuse_color", text="Color")
        col = layout.column(heading="Glossy", align=True)
        col.prop(view_layer, "use_pass_glossy_direct", text="Direct")
        col.prop(view_layer, "use_pass_glossy_color", text="Color")
        col = layout.column(heading="Debug")
        col.prop(context.scene.rsm_vsm, "debug_rsm", text="Reflective Shadow Map")
        col.prop(context.scene.rsm_vsm, "debug_shadow_depth", text="Shadow Map Depth")
        col.prop(context.scene.rsm_vsm, "debug_interpolation", text="Indirect Recomputed")


class RSMVSM_LIGHT_PT_shadow(Panel):
    bl_label = "RSM + VSM Shadow"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "data"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.light is not None and context.engine in cls.COMPAT_ENGINES

    def draw_header(self, context):
        self.layout.prop(context.light, "use_shadow", text="")

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        light = context.light
        overrides = light.rsm_vsm
        layout.active = light.use_shadow

        col = layout.column(heading="Map Size")
        row = col.row(align=True)
        row.prop(overrides, "use_shadow_map_size", text="")
        sub = row.row(align=True)
        sub.active = overrides.use_shadow_map_size
        sub.prop(overrides, "shadow_map_size", text="")

        col = layout.column(heading="Softness")
        row = col.row(align=True)
        row.prop(overrides, "use_blur_radius", text="")
        sub = row.row(align=True)
        sub.active = overrides.use_blur_radius
        sub.prop(overrides, "blur_radius", text="")


classes = (
    RSMVSM_RENDER_PT_indirect,
    RSMVSM_RENDER_PT_shadows,
    RSMVSM_RENDER_PT_film,
    RSMVSM_RENDER_PT_passes,
    RSMVSM_LIGHT_PT_shadow,
)

_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)
_added = []  # panels we added our engine to, so unregister removes exactly those


def register():
    for panel in get_panels():
        if ENGINE not in panel.COMPAT_ENGINES:
            panel.COMPAT_ENGINES.add(ENGINE)
            _added.append(panel)
    _register_classes()


def unregister():
    _unregister_classes()
    for panel in _added:
        panel.COMPAT_ENGINES.discard(ENGINE)
    _added.clear()
