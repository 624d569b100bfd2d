"""The fidelity scenes, our engine (RSM_VSM) against cached Cycles references: direct light,
soft penumbrae, direct-only and one-bounce regression guards, and the sun room's bounce-lit
ceiling.

References are cached Cycles renders (see tests/devkit/reference.py); the first run renders
them (about half a minute each on 2 cores), later runs read the EXR cache under
.cache/references/.
"""
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

RES = 128


# Regression guards: today's value at RES with default settings plus ~10%, against the
# anti-aliased references (Blender's default film), which the default frame is made for
# since issue 13. Measured on 2026-12-24 (day 3: issue 14's voxels' reach centred, the list's
# 3x3 on small frames, small frames' marches merged; indirect-only again on day 4, after the
# film samples' own gather, the 512 level's layer by chance and the contact test on the
# grid): one-bounce
# 0.0227 / 0.0141 / 0.0101 / 0.0086 / 0.0079 (cornell, sun room, point room, shadow shapes,
# soft light); direct-only 0.0144 / 0.0131 / 0.0045 / 0.0080 / 0.0079, area mesh 0.0102,
# pole sun 0.0088, disk wall 0.0073, textured sun 0.0146; indirect-only, (ours on - off)
# against (Cycles one-bounce - direct): 0.0482 / 0.0291 / 0.0294 / 0.0933 / 0.0539, area
# mesh 0.0733, pole sun 0.0637, disk wall 0.0505, textured sun 0.0826 (issue 14's own measure,
# against Cycles' light passes, is scripts/compare.py's: these references' difference holds
# 0.02-0.06 of noise of their own, docs/fidelity.md). Before the film (one sample a pixel)
# direct-only was 0.118 / 0.137 / 0.028 / 0.045 / 0.058 / 0.152 / 0.057 / 0.234 / 0.054, and
# before issue 14 indirect-only 0.103 / 0.070 / 0.128 / 0.218 / 0.116 (the screen-space test).
# The halo room's: tests/fidelity/test_halos.py.
# They are not goals; lowering them is the point of fidelity work.
ONEBOUNCE_MAX = {"cornell_spot": 0.028, "sun_room": 0.016, "point_room": 0.013,
                 "shadow_shapes": 0.0100, "soft_light": 0.0090}
INDIRECT_MAX = {"cornell_spot": 0.053, "sun_room": 0.032, "point_room": 0.033,
                "shadow_shapes": 0.103, "soft_light": 0.059, "area_mesh": 0.081,
                "pole_sun": 0.070, "disk_wall": 0.056, "textured_sun": 0.091}
DIRECT_MAX = {"cornell_spot": 0.016, "sun_room": 0.0135, "point_room": 0.0052,
              "shadow_shapes": 0.0090, "soft_light": 0.0090, "area_mesh": 0.0115,
              "pole_sun": 0.0100, "disk_wall": 0.0082, "textured_sun": 0.0162}


def render_ours(name, **settings):
    scenes.build(name, RES)
    sc = bpy.context.scene
    R.configure_ours(sc, **settings)
    px, _ = R.render_to_array(sc)
    return px


# Point-sampled, the Cornell box's direct light was 0.054: 79% of the squared error sat on
# hard shadow-edge pixels (0.0009 without them), single pixels flipping between lit and
# shadowed when the edge moved by a fraction of a pixel. Both sides anti-aliased with a
# 1 px box, the test measures where the edge falls instead: 0.018 (Cornell), 0.004 (room).
@pytest.mark.parametrize("name", ["cornell_spot", "point_room"])
def test_direct_only_matches_cycles_direct(addon, name):
    """Units, spot cone and hard shadow placement: rRMSE <= 0.03 with a small blur."""
    ours = render_ours(name, indirect_strength=0.0, blur_radius=0.5, antialiasing=4,
                       film_samples=1)
    err = M.rrmse(ours, R.reference(name, RES, "direct_box"))
    assert err <= 0.03, f"{name}: direct-only rRMSE {err:.4f} > 0.03"


def test_soft_light_penumbrae_match_cycles(addon):
    """A 0.4 m spot light: penumbrae from its size, sharp at contacts, as Cycles has them.
    Sharp shadows (the size ignored) are nearly twice as far off."""
    box = dict(indirect_strength=0.0, blur_radius=0.5, antialiasing=4, film_samples=1)
    soft = render_ours("soft_light", **box)
    sharp = render_ours("soft_light", **box, soft_shadows=False)
    ref = R.reference("soft_light", RES, "direct_box")
    err, err_sharp = M.rrmse(soft, ref), M.rrmse(sharp, ref)
    assert err <= 0.035, f"soft light direct-only rRMSE {err:.4f}"
    assert err_sharp >= 1.6 * err, f"sharp {err_sharp:.4f} against soft {err:.4f}"


@pytest.mark.parametrize("name", list(DIRECT_MAX))
def test_direct_regression_guard(addon, name):
    off = render_ours(name, indirect_strength=0.0)
    err = M.rrmse(off, R.reference(name, RES, "direct_aa"))
    assert err <= DIRECT_MAX[name], f"{name}: direct-only rRMSE {err:.4f}"


def test_rolled_sun_map_keeps_the_sun_room_dark(addon, monkeypatch):
    """The sun map rolled 0.1 rad (the study switch light_views.MAP_ROLL): a sliver of the
    +y wall's inner face, edge-on to this sun, covered a texel centre far outside itself
    (moment depth -35, its position extrapolated) and its variance lit the floor along the
    wall's foot (direct 0.0191); light_view.frag clamps the depth to the map's range
    (0.0144; 0.0131 unrolled)."""
    import importlib
    views = importlib.import_module(addon.__name__ + ".rsm_engine.render.light_views")
    monkeypatch.setattr(views, "MAP_ROLL", 0.1)
    off = render_ours("sun_room", indirect_strength=0.0)
    err = M.rrmse(off, R.reference("sun_room", RES, "direct_aa"))
    assert err <= 0.015, f"sun_room rolled: direct-only rRMSE {err:.4f}"


@pytest.mark.parametrize("name", list(INDIRECT_MAX))
def test_onebounce_regression_guard(addon, name):
    on = render_ours(name)
    off = render_ours(name, indirect_strength=0.0)
    ref_on = R.reference(name, RES, "onebounce_aa")
    ref_off = R.reference(name, RES, "direct_aa")
    ind = M.indirect_rrmse(on, off, ref_on, ref_off)
    assert ind <= INDIRECT_MAX[name], f"{name}: indirect-only rRMSE {ind:.4f}"
    if name in ONEBOUNCE_MAX:
        err = M.rrmse(on, ref_on)
        assert err <= ONEBOUNCE_MAX[name], f"{name}: one-bounce rRMSE {err:.4f}"


# 25% asked for; ours is 6% above Cycles today (1dbfce1), so the guard is 10%.
CEILING_TOLERANCE = 0.10


def test_sun_room_ceiling_radiance_matches_cycles(addon):
    """Only the bounce off the sunlit floor lights the ceiling: its mean radiance matches."""
    on = render_ours("sun_room")
    off = render_ours("sun_room", indirect_strength=0.0)
    ceiling = R.object_mask([scenes.sun_room.CEILING], erode=1)
    ref = R.reference("sun_room", RES, "onebounce")[ceiling].mean()
    assert off[ceiling].max() == 0.0  # no direct sun leaks onto the ceiling
    ratio = on[ceiling].mean() / ref
    assert abs(ratio - 1) <= CEILING_TOLERANCE, f"ceiling mean ours/Cycles = {ratio:.3f}"
