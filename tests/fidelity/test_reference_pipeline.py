"""The Cycles reference pipeline itself (tests/devkit/reference.py): EXR pixels come back
linear and unclipped, `direct` and `onebounce` count bounces as their names say, the sun
room's ceiling gets no direct sun, and a reference's noise is below 1%.
"""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import _common as C  # noqa: E402

RES = 128


def _flat_view(res=16, up=True):
    """Orthographic camera at z=0.5 looking straight up (or down) at a 2 m wide patch."""
    C.reset(res)
    cam = C.camera((0.0, 0.0, 0.5), (0.0, 0.0, 1.0 if up else 0.0))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 2.0


def test_exr_round_trip_is_linear_float():
    """A known emission value comes back exactly: no view transform or 8-bit step baked in."""
    _flat_view()
    bpy.context.scene.view_settings.view_transform = "AgX"  # must not leak into the EXR
    m = bpy.data.materials.new("Emit")
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0, 0, 0, 1)
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    bsdf.inputs["Emission Color"].default_value = (0.25, 0.5, 1.0, 1)
    bsdf.inputs["Emission Strength"].default_value = 3.0
    C.box("Emitter", (-5, -5, 1.0), (5, 5, 1.1), m)
    sc = bpy.context.scene
    R.configure_cycles(sc, "direct", samples=4)
    px, _ = R.render_to_array(sc)
    np.testing.assert_allclose(px.reshape(-1, 3).mean(0), (0.75, 1.5, 3.0), rtol=1e-4)
    assert px.max() > 1.0  # not clipped


RHO_F, RHO_C, SUN_E = 0.5, 0.8, 3.0
L_FLOOR = RHO_F * SUN_E / math.pi


@pytest.mark.parametrize("kind,up,expected", [
    ("direct", True, 0.0),                    # ceiling faces away from the sun
    ("onebounce", True, RHO_C * L_FLOOR),     # + sun -> floor -> ceiling
    ("direct", False, L_FLOOR),
    ("onebounce", False, L_FLOOR),            # 2 bounces would add rho_f rho_c L_FLOOR (+40%)
])
def test_bounce_counting_two_planes(kind, up, expected):
    """Ceiling over a sunlit floor (planes 200 m wide, 1 m apart, the ceiling casts no shadow).

    Looking up, `onebounce` must include the sun -> floor -> ceiling bounce; looking down, it
    must exclude floor -> ceiling -> floor, the first path with two bounces.
    """
    _flat_view(up=up)
    C.box("Floor", (-100, -100, -0.1), (100, 100, 0.0), C.material("F", (RHO_F,) * 3))
    ceil = C.box("Ceiling", (-100, -100, 1.0), (100, 100, 1.1), C.material("C", (RHO_C,) * 3))
    ceil.visible_shadow = False
    C.light("SUN", (0, 0, 5), SUN_E, target=(0, 0, 0), angle=0.0)
    sc = bpy.context.scene
    R.configure_cycles(sc, kind, samples=256)
    px, _ = R.render_to_array(sc)
    assert px.mean() == pytest.approx(expected, rel=0.01, abs=1e-6)


def test_sun_room_ceiling_gets_no_direct_sun():
    """The sun room's premise: Cycles `direct` leaves the ceiling black, `onebounce` lights it."""
    direct = R.reference("sun_room", RES, "direct")
    onebounce = R.reference("sun_room", RES, "onebounce")
    scenes.build("sun_room", RES)
    ceiling = R.object_mask([scenes.sun_room.CEILING], erode=1)
    assert ceiling.sum() > 0.2 * RES * RES  # the view really shows the ceiling
    assert direct[ceiling].max() == 0.0
    assert onebounce[ceiling].mean() > 0.01


def test_aa_reference_is_blackman_harris_one_and_a_half_pixels():
    """`direct_aa`'s film: across a straight emissive edge, Cycles' pixels follow the step
    filtered by a Blackman-Harris window 1.5 px to each side (M.filtered_step), the edge
    0.3 px into a pixel; the point-sampled `direct` kind is a hard step there."""
    res = 32
    C.reset(res)
    sc = bpy.context.scene
    sc.render.resolution_y = 8
    cam = C.camera((0.0, 0.0, 1.0), (0.0, 0.0, 0.0))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = float(res)  # 1 m per pixel
    m = bpy.data.materials.new("Emit")
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0, 0, 0, 1)
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    bsdf.inputs["Emission Color"].default_value = (1, 1, 1, 1)
    bsdf.inputs["Emission Strength"].default_value = 1.0
    edge = 0.3  # m (px) right of the pixel boundary at x = 0
    C.box("Emitter", (edge, -50, -1.0), (50, 50, -0.5), m)
    centres = np.arange(res) + 0.5 - res / 2
    profiles = {}
    for kind in ("direct_aa", "direct"):
        R.configure_cycles(sc, kind, samples=1024)
        if "filter_width" in R.KINDS[kind]:
            sc.cycles.filter_width = R.KINDS[kind]["filter_width"]
        px, _ = R.render_to_array(sc)
        profiles[kind] = px[..., 0].mean(axis=0)
    want = M.filtered_step(centres - edge)
    np.testing.assert_allclose(profiles["direct_aa"], want, atol=0.02)
    # really that wide: 2.6% still reaches the pixel 0.8 px on the dark side (a 1 px box
    # would give 0, a 0.3 px shift of the filter 0.13)
    assert 0.015 < profiles["direct_aa"][res // 2 - 1] < 0.04
    np.testing.assert_allclose(profiles["direct"], (centres > edge).astype(float), atol=1e-3)


def _evaluated(name):
    dg = bpy.context.evaluated_depsgraph_get()
    ob = bpy.data.objects[name].evaluated_get(dg)
    me = ob.to_mesh()
    z = [(ob.matrix_world @ v.co).z for v in me.vertices]
    me.calc_loop_triangles()
    triangles = len(me.loop_triangles)
    ob.to_mesh_clear()
    return min(z), triangles


def test_direct_light_scenes_are_what_they_claim():
    """The issue-13 scenes' premises: a dense mesh and a sphere resting on the floor under a
    large area light, a 6 cm pole under a sun of angle 0, a disc light by a wall, textures
    under a 2 degree sun."""
    scenes.build("area_mesh", 16)
    low, triangles = _evaluated("Suzanne")
    assert abs(low) < 1e-4 and triangles > 60000
    assert abs(_evaluated(scenes.area_mesh.SPHERE)[0]) < 1e-4
    light = next(o for o in bpy.context.scene.objects if o.type == "LIGHT").data
    assert light.type == "AREA" and 0.6 <= light.size <= 1.0
    scenes.build("pole_sun", 16)
    assert bpy.data.objects["Pole"].dimensions.x == pytest.approx(0.06)
    assert bpy.data.lights["Sun"].angle == 0.0
    scenes.build("disk_wall", 16)
    light = bpy.data.lights["Area"]
    rim = scenes.disk_wall.WALL_Y - (scenes.disk_wall.DISK_CENTRE[1] + light.size / 2)
    assert light.shape == "DISK" and rim == pytest.approx(0.06)
    scenes.build("textured_sun", 16)
    links = bpy.data.materials["Painted"].node_tree.links
    assert any(l.from_node.type == "TEX_IMAGE" and l.to_socket.name == "Base Color" for l in links)
    assert bpy.data.lights["Sun"].angle == pytest.approx(math.radians(2.0))


def test_reference_noise_below_one_percent():
    """Two seeds of the hardest reference (indirect-only ceiling) differ by rRMSE < 0.01."""
    s = R.reference_settings("sun_room", RES)
    other = R.reference("sun_room", RES, "onebounce", settings=dict(s, seed=s["seed"] + 1))
    assert M.rrmse(other, R.reference("sun_room", RES, "onebounce")) < 0.01


def test_indirect_passes_are_the_one_bounce_without_its_direct_light():
    """The `indirect` reference (the light passes' Indirect x Color, read by exr.py) is the
    one-bounce render minus its direct light: on the sun room's ceiling, which no sun
    reaches, it is the one-bounce render's pixels themselves (same seed and samples), row
    for row; over the frame its mean is (one-bounce - direct)'s within their noise."""
    res, fixed = 32, dict(threshold=None, min_samples=0, seed=3, samples=64)
    ind, _ = R.render_reference("sun_room", res, "indirect", fixed)
    one, _ = R.render_reference("sun_room", res, "onebounce", fixed)
    direct, _ = R.render_reference("sun_room", res, "direct", fixed)
    ceiling = R.object_mask([scenes.sun_room.CEILING], erode=1)
    assert ceiling.sum() > 20 and direct[ceiling].max() == 0.0
    np.testing.assert_allclose(ind[ceiling], one[ceiling], rtol=1e-5, atol=1e-7)
    assert ind.min() >= 0.0 and np.all(ind <= one + 1e-6)
    assert (one - direct).mean() == pytest.approx(ind.mean(), rel=0.03)
