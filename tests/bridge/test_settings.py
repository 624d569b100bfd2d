"""Settings, preferences, version handler, panels and the OpenGL check, through bpy."""
from __future__ import annotations

import sys

import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON, reset_startup_scene  # noqa: E402

SETTINGS = ("samples", "sample_radius", "indirect_strength", "indirect_downscale",
            "shadow_map_size", "bounce_map_size", "blur_radius", "light_bleed_reduction",
            "min_variance", "film_samples", "voxel_resolution", "soft_shadow_samples")


def mod(name):
    return sys.modules[f"{ADDON}.rsm_engine.blender.{name}"]


@pytest.fixture
def prefs(addon):
    reset_startup_scene()
    p = bpy.context.preferences.addons[ADDON].preferences
    saved = {n: getattr(p, "default_" + n) for n in SETTINGS}
    yield p
    for n, v in saved.items():
        setattr(p, "default_" + n, v)


def test_preferences_belong_to_the_addon_module(addon):
    # bl_idname must be the add-on's module, not the bridge subpackage it lives in.
    assert mod("properties").ADDON_PACKAGE == ADDON
    assert bpy.context.preferences.addons[ADDON].preferences is not None


def test_settings_have_bounds_tooltips_and_core_defaults(addon):
    core = sys.modules[ADDON + ".rsm_engine.render.scene"].Settings()
    rna = bpy.types.Scene.bl_rna.properties["rsm_vsm"].fixed_type.properties
    for name in SETTINGS + ("debug_rsm", "debug_shadow_depth", "debug_interpolation",
                            "occlusion_method", "viewport_voxel_resolution",
                            "viewport_soft_shadow_samples"):
        assert len(rna[name].description) > 20, name
    # The occlusion method's items are the core's, its default the core's.
    methods = sys.modules[ADDON + ".rsm_engine.render.scene"].OCCLUSION_METHODS
    assert tuple(i.identifier for i in rna["occlusion_method"].enum_items) == methods
    assert rna["occlusion_method"].default == core.occlusion_method
    for name in SETTINGS:
        assert rna[name].default == pytest.approx(getattr(core, name)), name
        assert rna[name].hard_min >= 0, name
    s = bpy.context.scene.rsm_vsm
    s.samples = 0
    s.light_bleed_reduction = 5.0
    s.shadow_map_size = 10 ** 6
    assert (s.samples, s.light_bleed_reduction, s.shadow_map_size) == (1, pytest.approx(0.99), 16384)
    light = bpy.types.Light.bl_rna.properties["rsm_vsm"].fixed_type.properties
    assert {"shadow_map_size", "blur_radius", "use_shadow_map_size", "use_blur_radius"} <= set(light.keys())


def test_to_settings_maps_scene_and_caps_previews(addon):
    scene = bpy.context.scene
    s = scene.rsm_vsm
    s.samples, s.shadow_map_size, s.debug_rsm, s.indirect_downscale = 400, 2048, True, 2
    scene.render.film_transparent = True
    to_settings = mod("properties").to_settings
    st = to_settings(s, scene.render, 30, 20)
    assert (st.resolution, st.samples, st.shadow_map_size, st.debug_rsm, st.film_transparent) == \
        ((30, 20), 400, 2048, True, True)
    pv = to_settings(s, scene.render, 30, 20, preview=True)
    assert (pv.samples, pv.shadow_map_size, pv.debug_rsm, pv.indirect_downscale,
            pv.antialiasing, pv.film_samples) == (64, 512, False, 2, 1, 9)
    # The film's filter is Blender's own Film > Filter Size; its samples ours, per use.
    scene.render.filter_size = 2.25
    s.film_samples, s.viewport_film_samples = 5, 3
    st = to_settings(s, scene.render, 30, 20)
    vp = to_settings(s, scene.render, 30, 20, viewport=True)
    assert (st.filter_size, st.film_samples, vp.film_samples) == (2.25, 5, 3)
    # The shadow views: 16 in F12, the viewport's first frame one map from the centre.
    assert (st.soft_shadow_samples, vp.soft_shadow_samples) == (16, 1)
    s.viewport_soft_shadow_samples = 4
    assert to_settings(s, scene.render, 30, 20, viewport=True).soft_shadow_samples == 4


def test_new_scenes_take_preference_defaults(prefs):
    old = bpy.context.scene
    old.rsm_vsm.samples = 123
    prefs.default_samples = 77
    prefs.default_blur_radius = 3.5
    bpy.ops.scene.new(type='NEW')
    new = next(s for s in bpy.data.scenes if s != old)
    # Until the first update it renders with what it is about to take.
    assert not new.rsm_vsm.initialized
    assert mod("properties").to_settings(new.rsm_vsm, new.render, 8, 8).samples == 77
    new.frame_current = 2  # any edit; the update after it runs depsgraph_update_post
    new.view_layers[0].update()
    assert new.rsm_vsm.initialized
    assert (new.rsm_vsm.samples, new.rsm_vsm.blur_radius) == (77, 3.5)
    assert old.rsm_vsm.samples == 123  # an existing scene keeps its own settings
    # The startup file (load_post) takes them too.
    reset_startup_scene()
    assert bpy.context.scene.rsm_vsm.samples == 77


def test_saved_settings_win_over_preferences(prefs, tmp_path):
    scene = bpy.context.scene
    scene.rsm_vsm.samples = 42
    path = tmp_path / "s.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    prefs.default_samples = 7
    bpy.ops.wm.open_mainfile(filepath=str(path))
    assert bpy.context.scene.rsm_vsm.samples == 42


def test_version_update_upgrades_old_settings(addon):
    vu, props = mod("version_update"), mod("properties")
    s = bpy.context.scene.rsm_vsm
    assert s.initialized and s.settings_version == props.SETTINGS_VERSION
    passes = bpy.context.view_layer.rsm_vsm
    assert not (passes.use_pass_direct or passes.use_pass_indirect or passes.use_pass_shadow)
    assert s.soft_shadows
    s.settings_version = 0  # as a file from before versioning would have it
    vu.do_versions(None)
    assert s.settings_version == props.SETTINGS_VERSION
    assert vu.do_versions in bpy.app.handlers.version_update
    # Files from version 1 always had the light passes: they keep them.
    assert passes.use_pass_direct and passes.use_pass_indirect and passes.use_pass_shadow
    vu.do_versions(None)  # current files are left alone
    passes.use_pass_direct = False
    vu.do_versions(None)
    assert not passes.use_pass_direct
    # Shadows up to version 2 were sharp whatever the lights' sizes: such files keep that.
    s.soft_shadows = True
    s.settings_version = 2
    vu.do_versions(None)
    assert not s.soft_shadows and s.settings_version == props.SETTINGS_VERSION
    # Version 3 saved the downscale factors as indirect_resolution: their values carry over.
    s["indirect_resolution"], s["viewport_indirect_resolution"] = 2, 6
    s.settings_version = 3
    vu.do_versions(None)
    assert (s.indirect_downscale, s.viewport_indirect_downscale) == (2, 6)
    assert "indirect_resolution" not in s and s.settings_version == props.SETTINGS_VERSION
    # Up to version 5 the bounce's occlusion was screen space only: such files keep it.
    assert s.occlusion_method == 'SCREEN'  # (set by the steps above, from version 0)
    s.occlusion_method = 'VOXELS'
    vu.do_versions(None)  # a current file keeps its method
    assert s.occlusion_method == 'VOXELS'
    s.settings_version = 5
    vu.do_versions(None)
    assert s.occlusion_method == 'SCREEN' and s.settings_version == props.SETTINGS_VERSION
    # Up to version 8 the viewport variants were the refined frame's; the first frame had a
    # quarter of the samples (at most 32) at the viewport downscale (2 to 16): kept.
    for (samples, downscale), first in (((100, 8), (25, 8)), ((400, 1), (32, 2)),
                                        ((2, 16), (1, 16)), ((None, None), (25, 8))):
        if samples is None:  # never set: the old defaults, 100 and 8
            s.property_unset("viewport_samples")
            s.property_unset("viewport_indirect_downscale")
        else:
            s.viewport_samples, s.viewport_indirect_downscale = samples, downscale
        s.settings_version = 8
        vu.do_versions(None)
        assert (s.viewport_samples, s.viewport_indirect_downscale) == first, samples
        assert s.settings_version == props.SETTINGS_VERSION
    # Up to version 4 a frame had one sample a pixel and shadows blurred over 2 texels by
    # default: such files keep both (a blur they set stays theirs), and so do their lights.
    light = bpy.data.lights.new("Sun", 'SUN')
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Sun", light))
    light.rsm_vsm.property_unset("blur_radius")
    s.property_unset("blur_radius")
    s.film_samples = s.viewport_film_samples = 8
    s.settings_version = 4
    vu.do_versions(None)
    assert (s.film_samples, s.viewport_film_samples, s.blur_radius) == (1, 1, 2.0)
    assert light.rsm_vsm.blur_radius == 2.0
    s.blur_radius, s.settings_version = 3.5, 4
    vu.do_versions(None)
    assert s.blur_radius == 3.5 and s.settings_version == props.SETTINGS_VERSION
    assert s.bl_rna.properties["blur_radius"].default == 1.0  # new scenes: 1 texel
    # Up to version 9 the shadows of area and spot lights came from one map at the light's
    # centre (PCSS): such files keep it; new scenes take 16 views over the emitter.
    assert s.bl_rna.properties["soft_shadow_samples"].default == 16
    s.soft_shadow_samples, s.settings_version = 16, 9
    vu.do_versions(None)
    assert s.soft_shadow_samples == 1 and s.settings_version == props.SETTINGS_VERSION
    s.soft_shadow_samples = 9
    vu.do_versions(None)  # a current file keeps its count
    assert s.soft_shadow_samples == 9
    # Up to version 10 the film took 8 samples by default: such files keep 8 where they
    # never set the count (a count they set stays theirs); new scenes take 9.
    assert s.bl_rna.properties["film_samples"].default == 9
    for setting, kept in ((None, 8), (12, 12)):
        if setting is None:
            s.property_unset("film_samples")
        else:
            s.film_samples = setting
        s.settings_version = 10
        vu.do_versions(None)
        assert s.film_samples == kept and s.settings_version == props.SETTINGS_VERSION


def test_blender_panels_shown_for_our_engine(addon):
    names = {p.__name__ for p in bpy.types.Panel.__subclasses__()
             if 'RSM_VSM' in getattr(p, "COMPAT_ENGINES", ())}
    for want in ("RENDER_PT_format", "RENDER_PT_output", "RENDER_PT_color_management",
                 "RENDER_PT_frame_range", "VIEWLAYER_PT_layer", "DATA_PT_EEVEE_light",
                 "DATA_PT_spot", "DATA_PT_camera", "EEVEE_MATERIAL_PT_surface",
                 "EEVEE_MATERIAL_PT_context_material", "MATERIAL_PT_preview",
                 "EEVEE_WORLD_PT_surface", "WORLD_PT_context_world",
                 "RSMVSM_RENDER_PT_indirect", "RSMVSM_RENDER_PT_shadows",
                 "RSMVSM_RENDER_PT_passes", "RSMVSM_LIGHT_PT_shadow"):
        assert want in names, want
    # Replaced by the fuller EEVEE light panel; EEVEE's own settings stay EEVEE's.
    for unwanted in ("DATA_PT_light", "VIEWLAYER_PT_layer_passes", "RENDER_PT_eevee_sampling"):
        assert unwanted not in names, unwanted


def test_check_opengl_reports_renderer_and_version(addon):
    prefs_mod = mod("preferences")
    assert bpy.ops.rsm_vsm.check_opengl() == {'FINISHED'}
    is_error, text = prefs_mod._gl_check["result"]
    assert not is_error and text.startswith("OpenGL ") and " on " in text
    info = mod("gl_thread").gl_info()
    assert info["renderer"] in text and info["version"] in text


def test_check_opengl_explains_missing_egl(addon, monkeypatch):
    gl_thread = mod("gl_thread")
    errors = sys.modules[ADDON + ".rsm_engine.render.errors"]

    def no_egl():
        raise errors.GLUnavailableError("Could not create an EGL context: libEGL.so.1 not found")

    monkeypatch.setattr(gl_thread, "gl_info", no_egl)
    with pytest.raises(RuntimeError, match="EGL context: libEGL"):
        bpy.ops.rsm_vsm.check_opengl()
    assert mod("preferences")._gl_check["result"][0] is True


def test_gl_work_from_any_thread(addon):
    """Blender renders from a new job thread each time; an EGL context is current on one
    thread only, so the engine keeps all GL work on its own thread."""
    import threading
    gl_thread = mod("gl_thread")
    here = gl_thread.gl_info()
    there = {}
    t = threading.Thread(target=lambda: there.update(gl_thread.gl_info()))
    t.start()
    t.join()
    assert there == here and here["renderer"]
