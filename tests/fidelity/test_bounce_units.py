"""Physical units of the bounce: with nothing in the way (so the missing indirect occlusion
plays no part), the light a floor lit by a spot, or by a square light near it, throws onto
a wall that gets no direct light matches Cycles' one diffuse bounce."""
import math

import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import reference as R  # noqa: E402
from tests.devkit.scenes import _common as C  # noqa: E402

RES = 64


def floor_and_wall(area=False):
    C.reset(RES)
    white = C.material("White")
    C.box("Floor", (0, -1, -0.1), (2, 1, 0), white)
    C.box("Wall", (-0.1, -1, 0), (0, 1, 2), white)
    C.camera((3.0, 0.0, 1.0), (0.0, 0.0, 1.0), lens=30)
    if area:  # a 1 m square 0.6 m up: its centre as a point would light the floor 1.3x
        C.light("AREA", (1.2, 0.0, 0.6), 300.0, target=(1.2, 0, 0), shape="SQUARE", size=1.0)
    else:
        C.light("SPOT", (1.2, 0.0, 1.5), 2000.0, target=(1.2, 0, 0),
                spot_size=math.radians(60), spot_blend=0.1)
    return bpy.context.scene


@pytest.mark.parametrize("area", [False, True], ids=["spot", "near_square_light"])
def test_bounce_onto_an_open_wall_matches_cycles(addon, area):
    """The near square light: the bounce map's flux from the whole emitter, as the direct
    light's (light_view.frag); from its centre as a point the wall was 1.069x Cycles', now
    0.986x."""
    sc = floor_and_wall(area)
    R.configure_cycles(sc, "direct", samples=64)
    direct, _ = R.render_to_array(sc)
    R.configure_cycles(sc, "onebounce", samples=1024)
    onebounce, _ = R.render_to_array(sc)
    R.configure_ours(sc, samples=1024, indirect_downscale=1, shadow_map_size=512)
    on, _ = R.render_to_array(sc)
    R.configure_ours(sc, indirect_strength=0.0)
    off, _ = R.render_to_array(sc)
    cycles, ours = onebounce - direct, on - off
    wall = (direct.sum(-1) < 1e-6) & (cycles.sum(-1) > 0)
    assert wall.sum() > 500, "the wall must fill much of the frame and get no direct light"
    assert off.sum() == pytest.approx(direct.sum(), rel=0.01)
    print("wall ours/Cycles", ours[wall].mean() / cycles[wall].mean())
    assert ours[wall].mean() / cycles[wall].mean() == pytest.approx(1.0, abs=0.03)
    # Row by row up the wall (the bounce falls off with height), away from the crease.
    for row in range(16, RES - 8, 8):
        m = wall[row]
        if m.sum() < 8:  # the near light hides rows of the wall
            continue
        assert ours[row][m].mean() / cycles[row][m].mean() == pytest.approx(1.0, abs=0.06), row
