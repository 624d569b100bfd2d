# SPDX-License-Identifier: GPL-3.0-or-later
"""Upgrade settings saved by older versions of the add-on, as Cycles' version_update.py.

``scene.rsm_vsm.settings_version`` is stored when a scene takes its defaults. When a setting
is renamed or changes meaning, bump ``properties.SETTINGS_VERSION`` and add a step below that
reads the old raw value (``settings.get("old_name")``) and writes the new property.
"""
from __future__ import annotations

import bpy
from bpy.app.handlers import persistent

from . import properties


def _upgrade(scene, version):
    # Steps read old raw values where a setting was renamed, e.g. (settings = scene.rsm_vsm)
    #   if version < N and "softness" in settings: settings.blur_radius = settings["softness"]
    if version < 2:  # the light passes were always written: keep them for these files
        for view_layer in scene.view_layers:
            passes = view_layer.rsm_vsm
            passes.use_pass_direct = passes.use_pass_indirect = passes.use_pass_shadow = True
    if version < 3:  # shadows were sharp whatever the lights' sizes: keep their look
        scene.rsm_vsm.soft_shadows = False
    if version < 4:  # a factor, not a resolution: renamed
        settings = scene.rsm_vsm
        for old, new in (("indirect_resolution", "indirect_downscale"),
                         ("viewport_indirect_resolution", "viewport_indirect_downscale")):
            if old in settings:
                setattr(settings, new, settings[old])
                del settings[old]
    if version < 5:  # one sample at each pixel centre, and shadows blurred over 2 texels
        _keep_unfiltered_film_and_blur(scene)
    if version < 6:  # the bounce's occlusion was screen space only: keep it for these files
        scene.rsm_vsm.occlusion_method = 'SCREEN'
    if version < 9:  # the viewport variants were the refined frame's; now the first frame's
        _first_frame_from_refined(scene.rsm_vsm)
    if version < 10:  # one shadow map from the light's centre (PCSS): keep their look
        scene.rsm_vsm.soft_shadow_samples = 1
    if version < 11 and not scene.rsm_vsm.is_property_set("film_samples"):
        scene.rsm_vsm.film_samples = 8  # the default was 8 anti-aliasing samples
    return properties.SETTINGS_VERSION


def _keep_unfiltered_film_and_blur(scene):
    settings = scene.rsm_vsm
    settings.film_samples = settings.viewport_film_samples = 1
    if not settings.is_property_set("blur_radius"):
        settings.blur_radius = 2.0
    for ob in scene.objects:
        light = ob.data if ob.type == 'LIGHT' else None
        if light is not None and light.library is None \
                and not light.rsm_vsm.is_property_set("blur_radius"):
            light.rsm_vsm.blur_radius = 2.0


def _first_frame_from_refined(settings):
    """The first frame these files showed: a quarter of the viewport samples (at most 32)
    and the viewport downscale (2 to 16) at half the viewport's size. Unset values were the
    old defaults, 100 and 8."""
    def old(name, default):
        return getattr(settings, name) if settings.is_property_set(name) else default
    settings.viewport_samples = max(1, min(32, old("viewport_samples", 100) // 4))
    settings.viewport_indirect_downscale = min(16, max(2, old("viewport_indirect_downscale",
                                                              8)))


@persistent
def do_versions(_):
    for scene in bpy.data.scenes:
        if scene.library is not None:
            continue
        settings = scene.rsm_vsm
        if settings.initialized and settings.settings_version < properties.SETTINGS_VERSION:
            settings.settings_version = _upgrade(scene, settings.settings_version)
        elif settings.initialized and settings.settings_version > properties.SETTINGS_VERSION:
            # Left as saved, so the newer add-on still reads it; handlers cannot report.
            print(f"RSM + VSM: scene '{scene.name}' was saved by a newer version of the "
                  f"add-on (settings version {settings.settings_version}, this one reads "
                  f"{properties.SETTINGS_VERSION}); settings it added are ignored")


@persistent
def load_post(_):
    """Scenes from files (and the startup file) that never had our settings take the
    preference defaults once; after that the .blend holds them."""
    properties.initialize_all_scenes()


@persistent
def depsgraph_update_post(scene, _depsgraph=None):
    """Catches scenes made with Scene > New, which fire no load handler."""
    if scene is not None and not scene.rsm_vsm.initialized:
        properties.initialize_scene(scene)


_handlers = (
    (bpy.app.handlers.version_update, do_versions),
    (bpy.app.handlers.load_post, load_post),
    (bpy.app.handlers.depsgraph_update_post, depsgraph_update_post),
)


def register():
    for handlers, fn in _handlers:
        if fn not in handlers:
            handlers.append(fn)


def unregister():
    for handlers, fn in _handlers:
        if fn in handlers:
            handlers.remove(fn)
