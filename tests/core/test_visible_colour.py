"""The voxel occlusion's visible share per colour channel (march_groups.glsl): where the
light a surface gathers has two colours and an occluder stops one but not the other, a
single (luminance) share scaled both alike, so the stopped colour stayed and the seen one
dimmed. In textured_sun the cube stood between Suzanne's (red-tinted) light and the floor
behind it, which kept 55% too much of Suzanne's light there and lost the cube's own.

Here: the block between the spot-lit floor and the wall (test_indirect_light.blocked_wall),
the floor's middle strip behind the block red, the strips beside it green; the wall's
bounce per channel against a brute-force sum with exact segment-box visibility."""
import numpy as np
import pytest

from rsm_engine.render import Instance, Material, Scene
from tests.core.helpers import fast_settings, quad
from tests.core.test_indirect_light import ALBEDO, SIZE, blocked_wall, wall_against_exact

HALF = 0.6  # the red strip's half width


def strips_behind_block() -> Scene:
    """blocked_wall with its floor in three strips: |y| < HALF red (much of it behind the
    block from the wall's middle), the rest green."""
    base = blocked_wall()
    strips = [quad((-2, -1, 0), (4, 0, 0), (0, 1 - HALF, 0), "FloorLeft"),
              quad((-2, -HALF, 0), (4, 0, 0), (0, 2 * HALF, 0), "FloorMiddle"),
              quad((-2, HALF, 0), (4, 0, 0), (0, 1 - HALF, 0), "FloorRight")]
    meshes = strips + base.meshes[1:]
    materials = [Material("White", (ALBEDO,) * 3), Material("Red", (ALBEDO, 0.05, 0.05)),
                 Material("Green", (0.05, ALBEDO, 0.05))]
    instances = [Instance(0, np.eye(4), (2,)), Instance(1, np.eye(4), (1,)),
                 Instance(2, np.eye(4), (2,)), Instance(3, np.eye(4), (0,)),
                 Instance(4, base.instances[2].matrix, (0,))]
    return Scene(camera=base.camera, meshes=meshes, instances=instances,
                 materials=materials, lights=base.lights)


def wall_channels(renderer, scene, **settings):
    """(ours, exact): the wall's summed bounce per channel (rgb) over its middle, |y| < 0.5,
    at three rows."""
    return wall_against_exact(renderer, scene, (30, 45, 60), 2, half_width=0.5, **settings)


def test_the_share_stops_the_blocked_colour_and_keeps_the_seen_one(renderer):
    """Red (much of it behind the block) and green (mostly seen) each within 12% of exact
    visibility on the wall's middle, and the red share well below the green one. Measured:
    red 1.07, green 0.98 of exact, shares 0.19 / 0.56 of the unoccluded light (exact 0.18 /
    0.57); with one luminance share for all channels red 1.94, green 0.61, both 0.35."""
    scene = strips_behind_block()
    ours, exact = wall_channels(renderer, scene)
    open_, _ = wall_channels(renderer, scene, indirect_occlusion=False)
    assert exact[0] > 0 and exact[1] > 0
    for c in (0, 1):
        assert ours[c] == pytest.approx(exact[c], rel=0.12), (c, ours / exact)
    share = ours / open_
    assert share[0] < 0.5 * share[1], share


def test_nothing_blocks_the_share_is_one_colour(renderer):
    """With the block taken away nothing stops the floor's red or green light: the wall's
    visible share is the same in both channels at every pixel, so occlusion adds no colour.
    A share over the exactly gathered colour varied with the kept samples' colours (red and
    green blotches on the Cornell box's ceiling in the viewport): measured 0.13 apart at
    worst before the fix, 2.4e-7 now."""
    scene = strips_behind_block()
    scene = Scene(camera=scene.camera, meshes=scene.meshes, instances=scene.instances[:4],
                  materials=scene.materials, lights=scene.lights)
    settings = dict(resolution=SIZE, samples=512, shadow_map_size=256)
    seen = renderer.render(scene, fast_settings(**settings)).passes["Indirect"][..., :3]
    open_ = renderer.render(scene, fast_settings(indirect_occlusion=False, **settings)
                            ).passes["Indirect"][..., :3]
    lit = ((open_[..., 0] > 1e-3 * open_[..., 0].max())
           & (open_[..., 1] > 1e-3 * open_[..., 1].max()))
    share = seen[lit] / open_[lit]
    assert lit.sum() > 100
    gap = np.abs(share[:, 0] - share[:, 1]).max()
    assert gap < 0.01, gap
