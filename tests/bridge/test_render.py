"""Rendering through bpy as a user would: F12 on ordinary scenes, files, animation, passes."""
from __future__ import annotations

import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.helpers import inner  # noqa: E402
from tests.devkit.blender import (ADDON, disable_addon, enable_addon, read_exr,  # noqa: E402
                      render_exr, reset_startup_scene, setup_render)


@pytest.fixture
def startup(addon):
    reset_startup_scene()
    scene = bpy.context.scene
    setup_render(scene)
    return scene


def rgb(d, layer="ViewLayer", p="Combined"):
    return np.stack([d[f"{layer}.{p}.{c}"] for c in "RGB"], axis=-1)


def camera_rays(scene, w, h):
    """World-space origin and direction of the ray through each pixel centre (bottom-up)."""
    dg = bpy.context.evaluated_depsgraph_get()
    cam = scene.camera.evaluated_get(dg)
    proj = np.array(cam.calc_matrix_camera(dg, x=w, y=h))
    inv = np.linalg.inv(proj @ np.linalg.inv(np.array(cam.matrix_world)))
    ys, xs = np.mgrid[0:h, 0:w]
    ndc = np.stack([(xs + 0.5) / w * 2 - 1, (ys + 0.5) / h * 2 - 1], -1)

    def unproject(z):
        p = np.concatenate([ndc, np.full((h, w, 1), z), np.ones((h, w, 1))], -1) @ inv.T
        return p[..., :3] / p[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    d = far - near
    return near, d / np.linalg.norm(d, axis=-1, keepdims=True)


def ray_hits_box(origin, direction, lo, hi, t_max):
    """Slab test: does origin + t*direction, 0 < t < t_max, pass through the box?"""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - origin) / direction, (hi - origin) / direction
    t_near = np.nanmax(np.minimum(t1, t2), axis=-1)
    t_far = np.nanmin(np.maximum(t1, t2), axis=-1)
    return (t_near < t_far) & (t_far > 1e-4) & (t_near < t_max)


def test_engine_in_render_engine_enum(addon):
    scene = bpy.context.scene
    # The engine enum is dynamic; Blender's error on a bad name lists every engine.
    with pytest.raises(TypeError) as err:
        scene.render.engine = "NO_SUCH_ENGINE"
    assert "'RSM_VSM'" in str(err.value)
    scene.render.engine = 'RSM_VSM'
    assert scene.render.engine == 'RSM_VSM'
    engine = sys.modules[ADDON + ".rsm_engine.blender.engine"].RSMVSMRenderEngine
    assert (engine.bl_label, engine.bl_use_gpu_context, engine.bl_use_shading_nodes_custom,
            engine.bl_use_eevee_viewport, engine.bl_use_preview) == ("RSM + VSM", False, False,
                                                                     True, True)


def test_default_scene_cube_lit_and_shadowed(startup, tmp_path):
    """The startup scene plus a floor: lit faces, a cast shadow where geometry says."""
    scene = startup
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 0, -1))
    w, h = 96, 72
    setup_render(scene, w, h, shadow_map_size=512)
    scene.rsm_vsm.blur_radius = 1.0
    bpy.context.view_layer.use_pass_z = True
    bpy.context.view_layer.use_pass_normal = True
    d = render_exr(scene, tmp_path / "f.exr")
    color = rgb(d).mean(-1)
    shadow = d["ViewLayer.Shadow.X"]
    normal = np.stack([d[f"ViewLayer.Normal.{c}"] for c in "XYZ"], -1)
    depth = d["ViewLayer.Depth.Z"]

    origin, direction = camera_rays(scene, w, h)
    t_floor = (-1.0 - origin[..., 2]) / direction[..., 2]
    floor_pt = origin + t_floor[..., None] * direction
    light = np.array(bpy.data.objects["Light"].location)
    to_light = light - floor_pt
    dist = np.linalg.norm(to_light, axis=-1)
    occluded = ray_hits_box(floor_pt, to_light / dist[..., None], np.array([-1, -1, -1.0]),
                            np.array([1, 1, 1.0]), dist)
    cube_seen = ray_hits_box(origin, direction, np.array([-1, -1, -1.0]), np.array([1, 1, 1.0]), 1e9)
    floor = (normal[..., 2] > 0.99) & ~cube_seen & (t_floor > 0)
    assert floor.sum() > 0.3 * w * h

    # Depth is planar view depth: the floor's distance along the camera axis.
    cam_axis = -np.array(scene.camera.matrix_world)[:3, 2]
    planar = (floor_pt - np.array(scene.camera.location)) @ cam_axis
    np.testing.assert_allclose(depth[floor], planar[floor], rtol=2e-3)

    # The shadow pass matches the analytic shadow of the cube (away from soft edges).
    hard = floor & (np.abs(shadow - 0.5) > 0.4)
    agree = (shadow[hard] < 0.5) == occluded[hard]
    assert occluded[floor].sum() > 30 and agree.mean() > 0.97, agree.mean()

    in_shadow = floor & occluded & (shadow < 0.1)
    lit_floor = floor & ~occluded & (shadow > 0.9)
    top = cube_seen & (normal[..., 2] > 0.99)
    assert in_shadow.sum() > 20 and lit_floor.sum() > 100 and top.sum() > 20
    assert color[top].mean() > 3 * color[in_shadow].mean()
    assert color[lit_floor].mean() > 2 * color[in_shadow].mean()
    assert d["ViewLayer.Combined.A"].min() == 1.0


def test_saved_blend_reopened_renders_same_pixels(startup, tmp_path):
    scene = startup
    scene.rsm_vsm.indirect_strength = 2.0
    scene.rsm_vsm.samples = 48
    first = render_exr(scene, tmp_path / "a.exr", multilayer=False)
    blend = tmp_path / "scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    assert (scene.render.engine, scene.rsm_vsm.samples, scene.rsm_vsm.indirect_strength) == \
        ('RSM_VSM', 48, 2.0)
    second = render_exr(scene, tmp_path / "b.exr", multilayer=False)
    assert first.keys() == second.keys()
    for k in first:
        np.testing.assert_array_equal(first[k], second[k])
    assert first["R"].max() > 0.1


def test_animation_moving_light_gives_different_frames(startup, tmp_path):
    scene = startup
    light = bpy.data.objects["Light"]
    for frame, x in ((1, 4.0), (2, 0.0), (3, -4.0)):
        light.location.x = x
        light.keyframe_insert("location", frame=frame)
    scene.frame_start, scene.frame_end = 1, 3
    im = scene.render.image_settings
    im.file_format, im.exr_codec, im.color_depth = 'OPEN_EXR', 'NONE', '32'
    scene.render.filepath = str(tmp_path / "frame_####")
    assert bpy.ops.render.render(animation=True) == {'FINISHED'}
    frames = [read_exr(tmp_path / f"frame_{i:04d}.exr") for i in (1, 2, 3)]
    imgs = [np.stack([f[c] for c in "RGB"], -1) for f in frames]
    for i in range(3):
        for j in range(i + 1, 3):
            assert np.abs(imgs[i] - imgs[j]).mean() > 1e-3, (i + 1, j + 1)


def test_passes_in_multilayer_exr(startup, tmp_path):
    scene = startup
    vl = bpy.context.view_layer
    vl.use_pass_z = vl.use_pass_normal = True
    ours = vl.rsm_vsm
    ours.use_pass_direct = ours.use_pass_indirect = ours.use_pass_shadow = True
    s = scene.rsm_vsm
    s.debug_rsm = s.debug_shadow_depth = s.debug_interpolation = True
    d = render_exr(scene, tmp_path / "passes.exr")
    want = {"Combined": "RGBA", "Depth": "Z", "Normal": "XYZ", "Direct": "RGB",
            "Indirect": "RGB", "Shadow": "X", "RSM": "RGB", "ShadowDepth": "Z",
            "IndirectRecomputed": "X"}
    assert set(d) == {f"ViewLayer.{p}.{c}" for p, cs in want.items() for c in cs}
    assert all(a.shape == (48, 64) for a in d.values())
    # Nothing blank: the cube is directly lit, its normals are unit, the RSM sees flux.
    assert rgb(d, p="Direct").max() > 0.1 and rgb(d, p="RSM").max() > 0
    # The startup light is 5.79 m from the nearest point of the cube, its top corner (1, 1, 1).
    assert d["ViewLayer.ShadowDepth.Z"].min() == pytest.approx(5.79, rel=0.03)
    n = np.stack([d[f"ViewLayer.Normal.{c}"] for c in "XYZ"], -1)
    hit = d["ViewLayer.Depth.Z"] < 1e9
    assert 0.05 < hit.mean() < 0.9
    np.testing.assert_allclose(np.linalg.norm(n[hit], axis=-1), 1.0, atol=1e-3)
    assert np.all(d["ViewLayer.Depth.Z"][~hit] == 1e10)
    # Full gathers only on geometry, and only on a minority of it (edges, corners).
    recomputed = d["ViewLayer.IndirectRecomputed.X"]
    assert set(np.unique(recomputed)) <= {0.0, 1.0}
    assert recomputed[~hit].max() == 0.0 and 0.0 < recomputed[hit].mean() < 0.5

    # Toggles off, one at a time: each pass goes with its toggle; at the end only Combined.
    vl.use_pass_z = vl.use_pass_normal = False
    s.debug_rsm = s.debug_shadow_depth = s.debug_interpolation = False
    d = render_exr(scene, tmp_path / "fewer.exr")
    assert {k.split(".")[1] for k in d} == {"Combined", "Direct", "Indirect", "Shadow"}
    ours.use_pass_indirect = False
    d = render_exr(scene, tmp_path / "no_indirect.exr")
    assert {k.split(".")[1] for k in d} == {"Combined", "Direct", "Shadow"}
    ours.use_pass_direct = ours.use_pass_shadow = False
    d = render_exr(scene, tmp_path / "combined.exr")
    assert {k.split(".")[1] for k in d} == {"Combined"}


def test_border_render_is_the_same_pixels_as_full_frame(startup, tmp_path):
    scene = startup
    setup_render(scene, 80, 60)
    full = render_exr(scene, tmp_path / "full.exr")
    r = scene.render
    r.use_border, r.use_crop_to_border = True, True
    r.border_min_x, r.border_max_x, r.border_min_y, r.border_max_y = 0.25, 0.75, 0.3, 0.9
    part = render_exr(scene, tmp_path / "part.exr")
    x0, x1, y0, y1 = int(0.25 * 80), int(0.75 * 80), int(0.3 * 60), int(0.9 * 60)
    direct = rgb(part, p="Direct")
    assert direct.shape[:2] == (y1 - y0, x1 - x0)
    np.testing.assert_allclose(direct, rgb(full, p="Direct")[y0:y1, x0:x1], atol=2e-3)


def test_resolution_percentage(startup, tmp_path):
    scene = startup
    setup_render(scene, 128, 96)
    scene.render.resolution_percentage = 25
    d = render_exr(scene, tmp_path / "small.exr")
    assert d["ViewLayer.Combined.R"].shape == (24, 32)


def test_film_transparent_alpha(startup, tmp_path):
    scene = startup
    scene.render.film_transparent = True
    bpy.context.view_layer.use_pass_z = True
    d = render_exr(scene, tmp_path / "alpha.exr")
    alpha, hit = d["ViewLayer.Combined.A"], d["ViewLayer.Depth.Z"] < 1e9
    assert np.all(alpha[inner(~hit)] == 0) and np.all(alpha[inner(hit)] > 0.99)
    # At the outline the film filters alpha as Cycles does: in between, never beyond.
    edge = ~inner(hit, 1) & ~inner(~hit, 1)
    assert 0.0 <= alpha.min() and alpha.max() <= 1.0
    between = np.mean((alpha[edge] > 0.01) & (alpha[edge] < 0.99))
    print(f"outline: {edge.sum()} px, {between:.2f} in between")
    assert between > 0.3


def test_no_camera_is_an_error_and_saves_nothing(startup, tmp_path):
    scene = startup
    scene.camera = None
    scene.render.filepath = str(tmp_path / "nocam.png")
    with pytest.raises(RuntimeError, match="Cannot render, no camera"):
        bpy.ops.render.render(write_still=True)
    assert not (tmp_path / "nocam.png").exists()


@pytest.mark.parametrize("exc", ["RenderError", "ValueError"])
def test_failures_are_reported_not_saved_blank(startup, tmp_path, monkeypatch, exc):
    gl_thread = sys.modules[ADDON + ".rsm_engine.blender.gl_thread"]
    errors = sys.modules[ADDON + ".rsm_engine.render.errors"]
    cls = getattr(errors, exc, None) or ValueError

    class Broken:
        def render(self, *a, **k):
            raise cls("shader exploded")

    monkeypatch.setattr(gl_thread, "get_renderer", lambda: Broken())
    scene = startup
    scene.render.image_settings.file_format = 'PNG'
    scene.render.filepath = str(tmp_path / "broken.png")
    with pytest.raises(RuntimeError, match="shader exploded"):
        bpy.ops.render.render(write_still=True)
    assert not (tmp_path / "broken.png").exists()


def _leftovers():
    """Everything of ours Blender still knows about."""
    left = [c.__name__ for base in (bpy.types.Panel, bpy.types.Operator, bpy.types.RenderEngine,
                                    bpy.types.PropertyGroup, bpy.types.AddonPreferences)
            for c in base.__subclasses__() if c.__name__.startswith("RSMVSM")
            and getattr(c, "is_registered", False)]
    left += [p.__name__ for p in bpy.types.Panel.__subclasses__()
             if 'RSM_VSM' in getattr(p, "COMPAT_ENGINES", ()) and not p.__name__.startswith("RSMVSM")]
    left += [a for a in ("rsm_vsm",) if hasattr(bpy.types.Scene, a) or hasattr(bpy.types.Light, a)]
    left += [h.__name__ for hs in (bpy.app.handlers.load_post, bpy.app.handlers.version_update,
                                   bpy.app.handlers.depsgraph_update_post)
             for h in hs if h.__module__.startswith(ADDON)]
    return left


def test_disable_enable_rerender_leaks_nothing(startup, tmp_path):
    scene = startup
    assert _leftovers()  # sanity: the check sees our classes while enabled
    assert "RENDER_PT_format" in _leftovers() and "EEVEE_MATERIAL_PT_surface" in _leftovers()
    disable_addon()
    assert _leftovers() == []
    with pytest.raises(TypeError):
        scene.render.engine = 'RSM_VSM'
    enable_addon()
    scene = bpy.context.scene
    setup_render(scene)
    d = render_exr(scene, tmp_path / "again.exr")
    assert rgb(d).max() > 0.1
    engines = [c for c in bpy.types.RenderEngine.__subclasses__()
               if getattr(c, "bl_idname", None) == 'RSM_VSM' and c.is_registered]
    assert len(engines) == 1


def test_each_view_layer_renders_its_own_objects(startup, tmp_path):
    scene = startup
    cube_col = bpy.data.collections.new("CubeCol")
    scene.collection.children.link(cube_col)
    cube = bpy.data.objects["Cube"]
    for col in cube.users_collection:
        col.objects.unlink(cube)
    cube_col.objects.link(cube)
    second = scene.view_layers.new("NoCube")
    second.layer_collection.children["CubeCol"].exclude = True
    for vl in scene.view_layers:
        vl.use_pass_z = True
    d = render_exr(scene, tmp_path / "layers.exr")
    assert {k.split(".")[0] for k in d} == {"ViewLayer", "NoCube"}
    assert (d["ViewLayer.Depth.Z"] < 1e9).sum() > 100
    assert (d["NoCube.Depth.Z"] < 1e9).sum() == 0


def test_escape_stops_the_core_and_writes_no_frame(startup, monkeypatch):
    """Esc (test_break) reaches the core as should_stop, and a cancelled frame is not
    written (no result is begun), so Blender cannot mistake it for a finished one."""
    import time
    final = sys.modules[ADDON + ".rsm_engine.blender.final"]
    gl_thread = sys.modules[ADDON + ".rsm_engine.blender.gl_thread"]
    errors = sys.modules[ADDON + ".rsm_engine.render.errors"]
    seen = {"breaks": 0, "begun": 0, "stopped": False}

    def should_stop(engine):
        seen["breaks"] += 1
        return seen["breaks"] > 2  # Esc pressed while the core runs

    class Core:
        def render(self, scene, settings, progress=None, should_stop=None):
            for _ in range(500):  # the core polls between its stages
                if should_stop():
                    seen["stopped"] = True
                    raise errors.RenderCancelled()
                time.sleep(0.01)
            raise AssertionError("should_stop never became true")

    def write_passes(*args):
        seen["begun"] += 1

    # test_break is Blender's own (not patchable); should_stop is the one place it is read.
    monkeypatch.setattr(final, "should_stop", should_stop)
    monkeypatch.setattr(final, "write_passes", write_passes)
    monkeypatch.setattr(gl_thread, "get_renderer", lambda: Core())
    with pytest.raises(RuntimeError, match="Render cancelled"):
        bpy.ops.render.render()
    assert seen["stopped"] and seen["begun"] == 0
