"""Bad scenes, bad geometry, extreme values and limits, through bpy as a user renders them:
every pass finite, one clear report in Blender's terms, never a crash or a blank "success".

Reports are read from the console, where Blender prints them in background mode
("Info: ...", "Warning: ...", "Error: ..."); the helpers are in tests/bridge/helpers.py.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.helpers import (add_camera, add_light, add_mesh, assert_physical,  # noqa: E402
                                  inner, module, render_passes, reports, set_world, small)
from tests.devkit.blender import reset_startup_scene  # noqa: E402


@pytest.fixture
def startup(addon):
    """Blender's startup scene (cube, point light, camera) on a 20 m floor, small settings."""
    reset_startup_scene()
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 0, -1.5))
    bpy.context.active_object.name = "Floor"
    small(scene)
    return scene


@pytest.fixture
def empty(addon):
    reset_startup_scene(empty=True)
    scene = bpy.context.scene
    small(scene)
    return scene


# --------------------------------------------------------------------------- scene content

@pytest.mark.parametrize("with_light", [False, True], ids=["nothing", "light_only"])
def test_empty_scene_is_the_world_colour_with_an_info_report(empty, tmp_path, capfd,
                                                              with_light):
    scene = empty
    add_camera(scene)
    set_world(scene, (0.2, 0.3, 0.4))
    if with_light:
        add_light(scene, 'SUN', energy=3.0)
    reports(capfd)
    p = render_passes(scene, tmp_path / "empty.exr")
    rep, _ = reports(capfd)
    assert p["Combined"].shape == (24, 32, 4)
    np.testing.assert_allclose(p["Combined"][..., :3], np.broadcast_to((0.2, 0.3, 0.4),
                                                                       (24, 32, 3)), atol=1e-6)
    assert np.all(p["Combined"][..., 3] == 1.0)
    assert np.all(p["Direct"] == 0) and np.all(p["Indirect"] == 0)
    assert_physical({k: v for k, v in p.items() if k != "Depth"})
    assert [k for k, _ in rep] == ["Info"], rep
    assert "no visible meshes" in rep[0][1] and "world colour" in rep[0][1]


def test_no_camera_is_blenders_own_error_and_nothing_is_saved(empty, tmp_path, capfd):
    scene = empty
    bpy.ops.mesh.primitive_cube_add()
    add_light(scene, 'POINT')
    assert not any(o.type == 'CAMERA' for o in scene.objects)
    final = module("blender.final")
    calls = []
    original = final.render
    try:
        final.render = lambda engine, dg: (calls.append(1), original(engine, dg))
        scene.render.image_settings.file_format = 'PNG'
        scene.render.filepath = str(tmp_path / "nocam.png")
        reports(capfd)
        with pytest.raises(RuntimeError, match="Cannot render, no camera"):
            bpy.ops.render.render(write_still=True)
    finally:
        final.render = original
    rep, _ = reports(capfd)
    assert calls == []  # Blender stops before asking the engine
    assert [k for k, _ in rep] == ["Error"]
    assert not (tmp_path / "nocam.png").exists()


def test_no_lights_is_ambient_and_emission_only(startup, tmp_path, capfd):
    """With no lights a surface shows albedo x world + emission, exactly, and no error."""
    scene = startup
    bpy.data.objects.remove(bpy.data.objects["Light"])
    set_world(scene, (0.1, 0.1, 0.1))
    mat = bpy.data.materials.new("Glow")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.5, 0.5, 0.5, 1.0)
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.5, 0.25, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 2.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0  # a plain diffuse: exact sums
    bpy.data.objects["Cube"].data.materials[0] = mat
    reports(capfd)
    p = render_passes(scene, tmp_path / "nolights.exr")
    rep, _ = reports(capfd)
    assert rep == []
    assert_physical(p)
    assert np.all(p["Direct"] == 0) and np.all(p["Indirect"] == 0)
    # Away from the cube's outline (the film's filter mixes the two surfaces there).
    hit = p["Depth"][..., 0] < 1e9
    glows = hit & (p["Combined"][..., 0] > 0.5)
    cube, floor = inner(glows), inner(hit & ~glows)
    assert cube.sum() > 15 and floor.sum() > 50
    np.testing.assert_allclose(p["Combined"][cube][:, :3], [[2.05, 1.05, 0.55]] * cube.sum(),
                               atol=2e-4)  # the crease's extra samples: 1.1e-4 measured
    # (they take the world's light from a neighbour pixel, as the film's composite does)
    np.testing.assert_allclose(p["Combined"][floor][:, :3], 0.08, atol=1e-5)  # 0.8 x 0.1


def test_all_shadows_off_is_the_unshadowed_render(startup, tmp_path):
    """Lights with shadows off light the floor under the cube exactly as if the cube cast
    no shadow at all; with shadows on the same floor is darker."""
    scene = startup
    add_light(scene, 'SUN', "Sun", energy=2.0, rotation=(0.3, 0.2, 0.0))
    lights = [o for o in scene.objects if o.type == 'LIGHT']
    shadowed = render_passes(scene, tmp_path / "on.exr")
    for light in lights:
        light.data.use_shadow = False
    off = render_passes(scene, tmp_path / "off.exr")
    for light in lights:
        light.data.use_shadow = True
    bpy.data.objects["Cube"].visible_shadow = False
    no_caster = render_passes(scene, tmp_path / "nocaster.exr")
    for p in (shadowed, off, no_caster):
        assert_physical(p)
    np.testing.assert_allclose(off["Direct"], no_caster["Direct"], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(off["Shadow"], 1.0, atol=1e-6)  # the film's weights sum to 1
    floor = (off["Normal"][..., 2] > 0.99) & (off["Depth"][..., 0] < 1e9)
    dark = floor & (shadowed["Direct"].sum(-1) < 0.5 * off["Direct"].sum(-1))
    assert dark.sum() > 10  # the cube's shadows, gone with shadows off


# --------------------------------------------------------------------------- bad geometry

BAD_GEOMETRY = {
    # name: (vertices, faces, edges, smooth)
    "ZeroArea": ([(0, 0, 0), (1, 0, 0), (2, 0, 0), (0, 1, 0)], [(0, 1, 2), (0, 1, 3)], (), False),
    "Duplicates": ([(0, 0, 0), (0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 0)],
                   [(0, 1, 2), (0, 2, 3), (2, 3, 4)], (), True),
    "NaNVerts": ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (math.nan, 0, 0), (1, 1, 0)],
                 [(0, 1, 2), (1, 3, 4)], (), True),
    "InfVerts": ([(0, 0, 0), (1, 0, 0), (0, 1, 0), (math.inf, 1, 0), (1, -math.inf, 0)],
                 [(0, 1, 2), (1, 3, 4), (0, 2, 3)], (), False),
    # Two triangles on the same three vertices, facing opposite ways: Blender's smooth
    # vertex normals cancel to zero length.
    "ZeroNormals": ([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [(0, 1, 2), (0, 2, 1)], (), True),
    "NoFaces": ([(0, 0, 0), (1, 0, 0), (1, 1, 0)], [], [(0, 1), (1, 2)], False),
    "NoVerts": ([], [], (), False),
}


def test_bad_geometry_renders_finite_and_names_the_nan_objects(empty, tmp_path, capfd):
    scene = empty
    small(scene, 48, 32)
    add_camera(scene, (0, 0, 10), ortho_scale=12)
    add_light(scene, 'SUN', energy=3.0, rotation=(0.2, 0.1, 0))
    add_light(scene, 'POINT', "Bulb", location=(1, 1, 3))
    add_mesh(scene, "Floor", [(-8, -8, -1), (8, -8, -1), (8, 8, -1), (-8, 8, -1)], [(0, 1, 2, 3)])
    for i, (name, (verts, faces, edges, smooth)) in enumerate(BAD_GEOMETRY.items()):
        add_mesh(scene, name, verts, faces, edges, smooth, location=(-5 + 2.5 * (i % 4),
                                                                     -2 + 3 * (i // 4), 0))
    reports(capfd)
    p = render_passes(scene, tmp_path / "bad.exr")
    rep, _ = reports(capfd)
    assert_physical(p)
    assert len(rep) == 1 and rep[0][0] == "Warning", rep
    assert rep[0][1] == ("RSM + VSM does not render faces with NaN or infinite vertex "
                         "coordinates: InfVerts, NaNVerts")
    # Only the bad faces go: the finite triangle of NaNVerts (at x in [0, 1] from its
    # origin (-5 + 5, 1)) is still drawn, in front of the floor.
    depth = p["Depth"][..., 0]
    assert np.isclose(depth, 10.0, atol=1e-3).sum() > 4
    normal_len = np.linalg.norm(p["Normal"], axis=-1)
    drawn = depth < 1e9
    np.testing.assert_allclose(normal_len[drawn], 1.0, atol=1e-3)


def test_nan_transforms_are_left_out_with_a_warning(startup, tmp_path, capfd):
    """An object or light whose location is NaN is left out and named; everything else
    still renders lit (a NaN object would otherwise spoil the bounds every light fits)."""
    scene = startup
    bpy.ops.mesh.primitive_uv_sphere_add(location=(3, 3, 0))
    bpy.context.active_object.name = "Lost"
    bpy.context.active_object.location.x = math.nan
    add_light(scene, 'POINT', "LostLamp").location.y = math.nan  # Blender clamps inf
    reports(capfd)
    p = render_passes(scene, tmp_path / "nan.exr")
    rep, _ = reports(capfd)
    assert_physical(p)
    assert sorted(rep) == [
        ("Warning", "RSM + VSM does not render lights with a NaN or infinite transform, "
                    "colour or power: LostLamp"),
        ("Warning", "RSM + VSM does not render objects with a NaN or infinite transform: Lost"),
    ]
    bpy.data.objects.remove(bpy.data.objects["Lost"])
    bpy.data.objects.remove(bpy.data.objects["LostLamp"])
    clean = render_passes(scene, tmp_path / "clean.exr")
    np.testing.assert_allclose(p["Combined"], clean["Combined"], atol=1e-6)
    assert clean["Direct"].max() > 0.1


@pytest.mark.parametrize("fault", ["zero_scale", "nan_location"])
def test_broken_camera_is_one_clear_error(startup, tmp_path, capfd, fault):
    scene = startup
    if fault == "zero_scale":
        scene.camera.scale = (0, 0, 0)
    else:
        scene.camera.location.z = math.nan
    scene.render.image_settings.file_format = 'PNG'
    scene.render.filepath = str(tmp_path / "cam.png")
    reports(capfd)
    with pytest.raises(RuntimeError, match="Camera 'Camera' has a zero, NaN or infinite"):
        bpy.ops.render.render(write_still=True)
    rep, out = reports(capfd)
    assert [k for k, _ in rep] == ["Error"] and "Traceback" not in out
    assert not (tmp_path / "cam.png").exists()


# --------------------------------------------------------------------------- extreme values

def _light(scene):
    return bpy.data.objects["Light"]


def _power_zero(scene):
    _light(scene).data.energy = 0.0


def _power_huge(scene):
    _light(scene).data.energy = 1e9


def _sun_horizon(scene):
    light = _light(scene)
    light.data.type = 'SUN'
    light.data.angle = 0.0  # a direction (with an angle, the half of its disc above the
    # horizon lights the floor, as in Cycles: tests/core/test_area_lights.py)
    light.rotation_euler = (math.pi / 2, 0, 0.3)  # -Z points along the horizon


def _spot_180(scene):
    light = _light(scene)
    light.data.type = 'SPOT'
    light.data.spot_size = math.pi
    light.data.spot_blend = 1.0


def _light_inside_mesh(scene):
    _light(scene).location = (0.2, -0.1, 0.3)  # inside the closed cube


def _camera_inside_wall(scene):
    scene.camera.location = (0.9, 0.0, 0.0)  # inside the cube, looking at its far wall
    scene.camera.rotation_euler = (math.pi / 2, 0, math.pi / 2)


def _light_at_float_max(scene):
    _light(scene).location.y = math.inf  # Blender stores the largest float instead


def _clip_range(scene):
    scene.camera.data.clip_start, scene.camera.data.clip_end = 1e-5, 1e6


EXTREMES = [_power_zero, _power_huge, _sun_horizon, _spot_180, _light_inside_mesh,
            _camera_inside_wall, _clip_range, _light_at_float_max]


@pytest.mark.parametrize("change", EXTREMES, ids=[f.__name__[1:] for f in EXTREMES])
def test_extreme_values_stay_finite(startup, tmp_path, capfd, change):
    scene = startup
    reference = render_passes(scene, tmp_path / "ref.exr")
    change(scene)
    reports(capfd)
    p = render_passes(scene, tmp_path / "x.exr")
    rep, _ = reports(capfd)
    name = change.__name__
    if name == "_light_at_float_max":  # left out, and the user is told which light
        assert len(rep) == 1 and rep[0][0] == "Warning" and "'Light'" in rep[0][1], rep
    else:
        assert rep == []
    assert_physical(p)
    direct = p["Direct"].sum(-1)
    floor = (p["Normal"][..., 2] > 0.99) & (p["Depth"][..., 0] < 1e9)
    if name in ("_power_zero", "_light_at_float_max"):  # 1000 W from 3e38 m away is 0
        assert np.all(p["Direct"] == 0) and np.all(p["Indirect"] == 0)
    elif name == "_power_huge":  # light is linear in power: 1e9 W is 1e6 x the 1000 W frame
        lit = reference["Direct"] > 1e-3
        np.testing.assert_allclose(p["Direct"][lit], reference["Direct"][lit] * 1e6, rtol=1e-3)
    elif name == "_sun_horizon":  # grazing light: nothing on the floor, the cube side lit
        # (away from the cube's outline, where the film's filter mixes in the lit side)
        assert direct[inner(floor)].max() < 1e-3 and direct.max() > 0.1
    elif name == "_light_inside_mesh":  # the closed cube holds all the light in
        assert direct[floor].max() < 0.02 * reference["Direct"].sum(-1)[floor].max()
    elif name == "_camera_inside_wall":  # ... and out: from inside no light bleeds through
        assert direct.max() < 1e-3 * reference["Direct"].sum(-1).max()
        assert p["Combined"][..., :3].max() > 0.0  # the world's light, bounced
    elif name == "_clip_range":  # the same picture, depth for depth
        # (but at edges: a 24-bit depth buffer from 1e-5 m resolves ~0.6 m at 10 m)
        hit = reference["Depth"] < 1e9
        same = np.isclose(p["Depth"][hit], reference["Depth"][hit], rtol=1e-4)
        assert hit.sum() > 100 and same.mean() > 0.97, same.mean()
    else:
        assert direct.max() > 0.01


# --------------------------------------------------------------------------- limits

def test_one_by_one_pixel(startup, tmp_path):
    scene = startup
    small(scene, 4, 4)  # Blender's smallest resolution, at 25 %
    scene.render.resolution_percentage = 25
    p = render_passes(scene, tmp_path / "one.exr")
    assert p["Combined"].shape == (1, 1, 4)
    assert_physical(p)
    assert p["Combined"][0, 0, :3].max() > 0  # the cube is in the middle of the frame


def test_resolution_above_the_gl_limit_is_a_clear_error(startup, tmp_path, capfd):
    scene = startup
    limit = module("blender.gl_thread").gl_info()["max_texture_size"]
    small(scene, limit + 1, 4)
    scene.render.image_settings.file_format = 'PNG'
    scene.render.filepath = str(tmp_path / "huge.png")
    reports(capfd)
    with pytest.raises(RuntimeError, match=f"exceeds this OpenGL device's maximum texture "
                                           f"size of {limit} pixels"):
        bpy.ops.render.render(write_still=True)
    rep, out = reports(capfd)
    assert [k for k, _ in rep] == ["Error"] and "Traceback" not in out
    assert not (tmp_path / "huge.png").exists()
    small(scene, 8, 6)  # and the next render works
    assert_physical(render_passes(scene, tmp_path / "next.exr"))


def test_shadow_map_above_the_limit_is_clamped_with_a_warning(startup, tmp_path, capfd,
                                                              monkeypatch):
    """The core caps maps at min(GL_MAX_TEXTURE_SIZE, MAX_SHADOW_MAP_SIZE); a lower cap stands
    in for a device with a small texture limit, so the test stays small."""
    scene = startup
    monkeypatch.setattr(module("render.renderer"), "MAX_SHADOW_MAP_SIZE", 128)
    light = _light(scene)
    light.data.type = 'SUN'
    reference = render_passes(scene, tmp_path / "ref.exr")  # 128, the fixture's size
    light.data.rsm_vsm.use_shadow_map_size = True
    light.data.rsm_vsm.shadow_map_size = 4096
    reports(capfd)
    p = render_passes(scene, tmp_path / "clamped.exr")
    rep, _ = reports(capfd)
    assert rep == [("Warning", "Shadow map size 4096 of light 'Light' clamped to 128, the "
                               "largest this OpenGL device allows")]
    assert_physical(p)
    np.testing.assert_array_equal(p["Direct"], reference["Direct"])


def test_one_sample_and_the_most_samples(startup, tmp_path):
    scene = startup
    small(scene, 32, 24)
    most = bpy.types.Scene.bl_rna.properties["rsm_vsm"].fixed_type.properties["samples"].hard_max
    results = []
    for n in (1, most):
        scene.rsm_vsm.samples = n
        p = render_passes(scene, tmp_path / f"s{n}.exr")
        assert_physical(p)
        assert p["Indirect"].max() > 0
        results.append(p["Indirect"].mean())
    assert most >= 1024
    # Both estimate the same bounce: one sample is noisy, not biased by orders of magnitude.
    assert 0.2 < results[0] / results[1] < 5


def test_procedural_texture_renders_the_viewport_colour_and_says_so(startup, tmp_path, capfd):
    """A procedural texture on Base Color is not evaluated: the cube takes the material's
    Viewport Display colour, and one warning names the material and the node."""
    scene = startup
    cube = bpy.data.objects["Cube"]
    mat = bpy.data.materials.new("Brick")
    mat.diffuse_color = (0.8, 0.2, 0.1, 1.0)
    tex = mat.node_tree.nodes.new("ShaderNodeTexBrick")
    mat.node_tree.links.new(tex.outputs["Color"],
                            mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
    cube.data.materials.clear()
    cube.data.materials.append(mat)
    reports(capfd)
    p = render_passes(scene, tmp_path / "textured.exr")
    rep, _ = reports(capfd)
    assert_physical(p)
    assert rep == [("Warning", "RSM + VSM does not render material nodes beyond plain "
                               "colours and values (the Viewport Display colour or the "
                               "socket's own value stands in): Brick (Brick Texture into "
                               "Base Color)")]
    direct = p["Direct"][..., :3].reshape(-1, 3)
    brick = (direct[:, 0] > 3 * direct[:, 1]) & (direct[:, 1] > 1.5 * direct[:, 2])
    assert brick.mean() > 0.05  # the cube's lit faces (the floor is grey)
