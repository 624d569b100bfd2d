# SPDX-License-Identifier: GPL-3.0-or-later
"""Scene and light settings (saved in the .blend) and the defaults new scenes take."""
from __future__ import annotations

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty

from ..render.scene import Settings

# Inside the installed extension this package is ``bl_ext.<repo>.rsm_vsm.rsm_engine.blender``;
# the add-on itself (what AddonPreferences.bl_idname must name) is the part before it.
ADDON_PACKAGE = __package__.rpartition(".rsm_engine.blender")[0]

# Bumped whenever a setting is renamed or changes meaning; see version_update.py.
SETTINGS_VERSION = 11  # 2: the Direct, Indirect and Shadow passes became optional;
# 3: soft shadows from the lights' sizes; 4: indirect_resolution renamed indirect_downscale;
# 5: the film's anti-aliasing samples (8) and a 1-texel default shadow blur;
# 6: the bounce's occlusion through a voxel grid (occlusion_method);
# 9: the viewport variants set the first frame after a change (the viewport refines to
# the render settings at rest); 10: shadows of area and spot lights from 16 views over the
# emitter (soft_shadow_samples); 11: 9 anti-aliasing samples by default (8 before)

_DEFAULTS = Settings()
# Viewport variants of render settings, for the Rendered viewport's first frame after a
# change (it then refines to the render settings): name -> Settings field.
VIEWPORT_SETTINGS = {"viewport_samples": "samples",
                     "viewport_indirect_downscale": "indirect_downscale",
                     "viewport_film_samples": "film_samples",
                     "viewport_voxel_resolution": "voxel_resolution",
                     "viewport_soft_shadow_samples": "soft_shadow_samples"}
VIEWPORT_DEFAULTS = {"viewport_samples": 25, "viewport_indirect_downscale": 8,
                     "viewport_film_samples": 1, "viewport_voxel_resolution": 128,
                     "viewport_soft_shadow_samples": 1}
OCCLUSION_METHODS = [  # Settings.occlusion_method, as EEVEE names its ray-tracing methods
    ('VOXELS', "Voxels", "Test each path of bounced light against a voxel grid of the "
                         "shadow-casting objects: objects off screen and behind others "
                         "block too. The grid is rebuilt only when objects move"),
    ('SCREEN', "Screen Space", "Test each path against the surfaces the camera sees: "
                               "objects off screen or hidden behind others do not block"),
]


def settings_annotations():
    """The render settings, shared by the scene PropertyGroup and the preference defaults,
    in the order the preferences list them."""
    return {**_indirect_properties(), **_viewport_properties(), **_frame_and_shadow_properties()}


def _indirect_properties():
    return {
        "samples": IntProperty(
            name="Samples", default=_DEFAULTS.samples, min=1, max=4096, soft_max=1024,
            description="Reflective shadow map texels gathered per pixel for the indirect "
                        "bounce. More samples give smoother indirect light and cost linearly"),
        "sample_radius": FloatProperty(
            name="Sample Radius", default=_DEFAULTS.sample_radius, min=0.01, max=1.0,
            subtype='FACTOR',
            description="How far from a pixel indirect light is gathered, as a fraction of "
                        "the reflective shadow map width"),
        "local_fraction": FloatProperty(
            name="Local Share", default=_DEFAULTS.local_fraction, min=0.0, max=1.0,
            subtype='FACTOR',
            description="Share of the samples taken near the pixel in the reflective shadow "
                        "map; the rest spread over the whole map and reach distant lit "
                        "surfaces"),
        "indirect_occlusion": BoolProperty(
            name="Occlusion", default=_DEFAULTS.indirect_occlusion,
            description="Stop bounced light whose path passes through an object. Off, "
                        "bounced light passes through everything"),
        "occlusion_method": EnumProperty(
            name="Method", items=OCCLUSION_METHODS, default=_DEFAULTS.occlusion_method,
            description="How the paths of bounced light are tested for occlusion"),
        "voxel_resolution": IntProperty(
            name="Voxel Resolution", default=_DEFAULTS.voxel_resolution, min=32, max=512,
            description="Voxels along the longest side of the box around the shadow-casting "
                        "objects. Finer grids keep thin gaps and contacts open and cost more "
                        "memory (8 MB at 256 for a cube) and a little more time"),
        "occlusion_thickness": FloatProperty(
            name="Thickness", default=_DEFAULTS.occlusion_thickness, min=0.0, soft_max=10.0,
            subtype='DISTANCE', unit='LENGTH',
            description="Screen Space: how deep behind a seen surface objects are assumed "
                        "to be solid when testing bounced light for occlusion"),
        "indirect_strength": FloatProperty(
            name="Indirect Strength", default=_DEFAULTS.indirect_strength, min=0.0, max=100.0,
            soft_max=4.0,
            description="Multiplier on the bounced light; 1.0 is one physically based "
                        "diffuse bounce"),
        "indirect_downscale": IntProperty(
            name="Indirect Downscale", default=_DEFAULTS.indirect_downscale, min=1, max=16,
            description="Gather indirect light on a grid this many times coarser than the "
                        "frame and upsample it; 1 gathers at every pixel"),
    }


def _viewport_properties():
    """Viewport variants of render settings (VIEWPORT_SETTINGS)."""
    return {
        "viewport_samples": IntProperty(
            name="Viewport Samples", default=VIEWPORT_DEFAULTS["viewport_samples"], min=1,
            max=4096, soft_max=1024,
            description="Samples for the indirect bounce in the first frame the 3D "
                        "viewport's Rendered shading shows after a change (navigating, "
                        "editing), at half its resolution. At rest the viewport refines up "
                        "to the render Samples"),
        "viewport_indirect_downscale": IntProperty(
            name="Viewport Indirect Downscale",
            default=VIEWPORT_DEFAULTS["viewport_indirect_downscale"], min=1, max=16,
            description="Indirect Downscale of the first frame the 3D viewport's Rendered "
                        "shading shows after a change, in that frame's pixels (half the "
                        "viewport's). At rest the viewport refines to the render Indirect "
                        "Downscale"),
        "viewport_film_samples": IntProperty(
            name="Viewport Anti-Aliasing Samples",
            default=VIEWPORT_DEFAULTS["viewport_film_samples"], min=1, max=16,
            description="Anti-Aliasing Samples of the first frame the 3D viewport's "
                        "Rendered shading shows after a change; 1: one sample a pixel, "
                        "unfiltered, the quickest. At rest the viewport refines to the "
                        "render Anti-Aliasing Samples"),
        "viewport_voxel_resolution": IntProperty(
            name="Viewport Voxel Resolution",
            default=VIEWPORT_DEFAULTS["viewport_voxel_resolution"], min=32, max=512,
            description="Voxel Resolution of the first frame the 3D viewport's Rendered "
                        "shading shows after a change. At rest the viewport refines to "
                        "the render Voxel Resolution (both grids are kept while no "
                        "object moves)"),
        "viewport_soft_shadow_samples": IntProperty(
            name="Viewport Soft Shadow Samples",
            default=VIEWPORT_DEFAULTS["viewport_soft_shadow_samples"], min=1, max=16,
            description="Soft Shadow Samples of the first frame the 3D viewport's Rendered "
                        "shading shows after a change; 1: one shadow map from each light's "
                        "centre, the quickest. At rest the viewport refines to the render "
                        "Soft Shadow Samples"),
    }


def _frame_and_shadow_properties():
    return {
        "film_samples": IntProperty(
            name="Anti-Aliasing Samples", default=_DEFAULTS.film_samples, min=1, max=16,
            description="Samples per pixel where edges are (silhouettes, creases and shadow "
                        "edges), filtered as Cycles does with the Filter Size of the Film "
                        "panel; other pixels take one. 1: one sample at each pixel centre, "
                        "unfiltered, the quickest"),
        "antialiasing": IntProperty(
            name="Supersampling", default=_DEFAULTS.antialiasing, min=1, max=4,
            description="Render every pass, the indirect light included, at this many "
                        "pixels per pixel along each axis, for detail finer than a pixel "
                        "away from edges (textures, thin objects): 2 costs about 4 times as "
                        "much"),
        "shadow_map_size": IntProperty(
            name="Shadow Map Size", default=_DEFAULTS.shadow_map_size, min=64, max=16384,
            soft_max=8192, subtype='PIXEL',
            description="Resolution of each light's shadow and reflective shadow maps "
                        "(clamped to what the OpenGL driver allows)"),
        "bounce_map_size": IntProperty(
            name="Bounce Map Size", default=_DEFAULTS.bounce_map_size, min=16, max=8192,
            soft_max=2048, subtype='PIXEL',
            description="Resolution of the reflective shadow map the indirect light is "
                        "gathered from, reduced from the shadow map with its total light "
                        "kept: smaller is faster, larger resolves finer detail in the "
                        "bounced light near contacts"),
        "blur_radius": FloatProperty(
            name="Softness", default=_DEFAULTS.blur_radius, min=0.0, max=64.0, soft_max=16.0,
            description="Gaussian blur radius of the variance shadow map in texels: "
                        "larger values give softer shadow edges"),
        "soft_shadows": BoolProperty(
            name="Soft Shadows", default=_DEFAULTS.soft_shadows,
            description="Widen shadow edges by each light's size, as Cycles does: the "
                        "Radius of point and spot lights, the Size of area lights, the "
                        "Angle of the sun. Shadows stay sharp where objects touch. Off: "
                        "only the Softness blur"),
        "soft_shadow_samples": IntProperty(
            name="Soft Shadow Samples", default=_DEFAULTS.soft_shadow_samples, min=1, max=16,
            description="Shadow maps rendered from this many points spread over each area "
                        "light, and each spot light with a Radius, and averaged, as Cycles "
                        "samples the light: penumbrae and contact shadows follow the light's "
                        "real size (4, 9 or 16; other values round down). 1: one map from the "
                        "light's centre, its filter widened by an estimated penumbra (faster; "
                        "contacts under large lights come out too bright)"),
        "light_bleed_reduction": FloatProperty(
            name="Light Bleed Reduction", default=_DEFAULTS.light_bleed_reduction, min=0.0,
            max=0.99, subtype='FACTOR',
            description="Cuts off the low tail of the variance shadow test to remove light "
                        "leaking through overlapping occluders; high values harden shadows"),
        "min_variance": FloatProperty(
            name="Minimum Variance", default=_DEFAULTS.min_variance, min=0.0, max=0.01,
            precision=6, step=0.0001,
            description="Variance floor of the shadow test, against shadow acne on lit "
                        "surfaces"),
    }


def _settings_class():
    ann = settings_annotations()
    ann["debug_rsm"] = BoolProperty(
        name="RSM Debug Pass", default=False,
        description="Also output the first shadow-casting light's reflective shadow map "
                    "flux buffer as an \"RSM\" pass")
    ann["debug_shadow_depth"] = BoolProperty(
        name="Shadow Depth Debug Pass", default=False,
        description="Also output the first shadow-casting light's shadow map as a "
                    "\"ShadowDepth\" pass: distances from the light in metres")
    ann["debug_interpolation"] = BoolProperty(
        name="Interpolation Debug Pass", default=False,
        description="Also output an \"IndirectRecomputed\" pass: 1 where the indirect light "
                    "was gathered in full because interpolating it from the coarse grid "
                    "would cross an edge, 0 where it was interpolated")
    ann["initialized"] = BoolProperty(
        default=False, options={'HIDDEN'},
        description="Set once this scene took its defaults from the add-on preferences")
    ann["settings_version"] = IntProperty(
        default=SETTINGS_VERSION, options={'HIDDEN'},
        description="Version of these settings, for upgrading older files")
    return type("RSMVSM_SceneSettings", (bpy.types.PropertyGroup,), {"__annotations__": ann})


RSMVSM_SceneSettings = _settings_class()


class RSMVSM_LightSettings(bpy.types.PropertyGroup):
    __annotations__ = {
        "use_shadow_map_size": BoolProperty(
            name="Custom Shadow Map Size", default=False,
            description="Use a shadow map size for this light instead of the scene's"),
        "shadow_map_size": IntProperty(
            name="Shadow Map Size", default=_DEFAULTS.shadow_map_size, min=64, max=16384,
            soft_max=8192, subtype='PIXEL',
            description="Resolution of this light's shadow map"),
        "use_blur_radius": BoolProperty(
            name="Custom Softness", default=False,
            description="Use a shadow softness for this light instead of the scene's"),
        "blur_radius": FloatProperty(
            name="Softness", default=_DEFAULTS.blur_radius, min=0.0, max=64.0, soft_max=16.0,
            description="Gaussian blur radius of this light's variance shadow map in texels"),
    }


class RSMVSM_ViewLayerSettings(bpy.types.PropertyGroup):
    """Our light passes, each written only when asked for, as Cycles' passes are."""
    __annotations__ = {
        "use_pass_direct": BoolProperty(
            name="Direct", default=False,
            description="Deliver the direct light (the lights with their soft shadows, "
                        "without the bounce) as a \"Direct\" pass"),
        "use_pass_indirect": BoolProperty(
            name="Indirect", default=False,
            description="Deliver the one-bounce indirect light as an \"Indirect\" pass"),
        "use_pass_shadow": BoolProperty(
            name="Shadow", default=False,
            description="Deliver how much of the lights' direct light reaches each pixel, "
                        "from 0 (in shadow) to 1 (lit), as a \"Shadow\" pass"),
    }


def addon_preferences(context=None):
    """The add-on's preferences, or None (not enabled as an add-on, or prefs not loaded)."""
    prefs = (context or bpy.context).preferences
    addon = prefs.addons.get(ADDON_PACKAGE) if ADDON_PACKAGE else None
    return addon.preferences if addon else None


def initialize_scene(scene, prefs=None) -> bool:
    """Give a scene that never had our settings the defaults from the preferences, once."""
    if scene.library is not None or scene.override_library is not None:
        return False  # linked data cannot be edited
    settings = scene.rsm_vsm
    if settings.initialized:
        return False
    prefs = prefs if prefs is not None else addon_preferences()
    if prefs is not None:
        for name in settings_annotations():
            if not settings.is_property_set(name):  # keep what a script set before any update
                setattr(settings, name, getattr(prefs, "default_" + name))
    settings.initialized = True
    settings.settings_version = SETTINGS_VERSION
    return True


def initialize_all_scenes(*_args):
    try:
        scenes = bpy.data.scenes
    except AttributeError:  # bpy.data is restricted while add-ons load at startup
        return
    for scene in scenes:
        initialize_scene(scene)


def to_settings(settings, render, width, height, preview=False, viewport=False) -> Settings:
    """scene.rsm_vsm + scene.render -> the core's Settings for a width x height frame;
    ``viewport`` takes the viewport variants of the settings that have one.

    A scene that has not taken its defaults yet (no update ran since it was made) renders
    with the preference defaults it is about to take."""
    prefs = None if settings.initialized else addon_preferences()

    def get(name):
        if prefs is None or settings.is_property_set(name):
            return getattr(settings, name)
        return getattr(prefs, "default_" + name)

    values = {name: get(name) for name in settings_annotations()}
    variants = {field: values.pop(name) for name, field in VIEWPORT_SETTINGS.items()}
    core = Settings(
        resolution=(int(width), int(height)),
        film_transparent=bool(render.film_transparent),
        filter_size=float(render.filter_size),
        debug_rsm=bool(settings.debug_rsm),
        debug_shadow_depth=bool(settings.debug_shadow_depth),
        **values,
    )
    if viewport:
        for field, value in variants.items():
            setattr(core, field, value)
        core.small_frame_boost = False  # the viewport's frames keep their own counts
    if preview:  # material/light thumbnails: small and fast, never the debug pass
        # Anti-aliased by the film (its extra samples only at edges, not supersampling
        # every pass), on a finer indirect grid.
        core.samples = min(core.samples, 64)
        core.shadow_map_size = min(core.shadow_map_size, 512)
        core.indirect_downscale = 2
        core.antialiasing = 1
        core.film_samples = max(core.film_samples, _DEFAULTS.film_samples)
        core.debug_rsm = core.debug_shadow_depth = False
        core.small_frame_boost = False
    return core


classes = (RSMVSM_SceneSettings, RSMVSM_LightSettings, RSMVSM_ViewLayerSettings)
_register_classes, _unregister_classes = bpy.utils.register_classes_factory(classes)


def register():
    _register_classes()
    bpy.types.Scene.rsm_vsm = PointerProperty(
        type=RSMVSM_SceneSettings, name="RSM + VSM", description="RSM + VSM render settings")
    bpy.types.Light.rsm_vsm = PointerProperty(
        type=RSMVSM_LightSettings, name="RSM + VSM", description="RSM + VSM light settings")
    bpy.types.ViewLayer.rsm_vsm = PointerProperty(
        type=RSMVSM_ViewLayerSettings, name="RSM + VSM", description="RSM + VSM passes")


def unregister():
    del bpy.types.ViewLayer.rsm_vsm
    del bpy.types.Light.rsm_vsm
    del bpy.types.Scene.rsm_vsm
    _unregister_classes()
