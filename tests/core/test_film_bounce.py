"""The bounce at the film's extra samples (composite.frag, SAMPLE_LIST): at a listed pixel a
sample off the centre's surface gathers its own (sample_gather.py); elsewhere each takes the
coarse grid's bounce interpolated at its own point where the grid serves it there, not a
neighbouring pixel centre's."""
import numpy as np
import pytest

from rsm_engine.render import Instance, Material, Settings
from rsm_engine.render import composite, sample_gather
from tests.core.helpers import fast_settings, plane_scene, quad, sun

N = 64  # the top camera spans 4 m over N px
PX = 4.0 / N
ROW = 40  # the strip's row: even, so the grid's samples (odd rows at scale 2) miss it
COLUMNS = slice(16, 48)


def strip_scene(strip: bool):
    """A white floor lit by a sun that also lights a wall 0.47 m beyond ROW (the floor's
    bounce there rises by 5% a pixel towards the wall) and, with `strip`, a black strip
    20 cm above the floor over ROW's centres and the 0.45 px below them (but 0.1 px
    above), casting no shadow: its pixels' extra samples land on the floor, mostly on the
    wall's side of their centre."""
    wall = quad((-3, 1.0, 0), (6, 0, 0), (0, 0, 1.5), "Wall")
    extra = [(wall, np.eye(4))]
    if strip:
        y = -2.0 + (ROW + 0.5) * PX
        extra.append((quad((-1.5, y - 0.45 * PX, 0.2), (3, 0, 0), (0, 0.55 * PX, 0), "Strip"),
                      np.eye(4)))
    scene = plane_scene(sun((0, 1, -1), strength=3.0), size=10.0, extra=extra,
                        materials=(Material("White", (0.8, 0.8, 0.8)),
                                   Material("Black", (0.0, 0.0, 0.0))))
    if strip:
        scene.instances[2] = Instance(2, np.eye(4), (1,), cast_shadow=False, name="Strip")
    return scene


def settings() -> Settings:
    return fast_settings(resolution=(N, N), film_samples=Settings().film_samples,
                         indirect_downscale=2, small_frame_boost=False, samples=256)


@pytest.mark.parametrize("rule, bound", [("gathered", 0.015), ("grid", 0.015),
                                         ("neighbour", None)])
def test_edge_samples_take_the_bounce_at_their_own_point(renderer, monkeypatch, rule, bound):
    """Over the strip's pixels the bounce is the floor's where their window sees it: the
    indirect light over the bare floor's, against the direct light's (the floor's share),
    is within 1.5% of 1: 1.4% measured with the samples on the floor gathering their own
    (the strip's pixels are listed), 0.8% with the grid's bounce at their points instead.
    With each sample's bounce taken from the neighbouring centre on the floor, a pixel
    nearer the wall, it is 2.9% too bright."""
    bare = renderer.render(strip_scene(False), settings()).passes
    if rule != "gathered":
        monkeypatch.setattr(sample_gather, "ENABLED", False)
    if rule == "neighbour":
        monkeypatch.setitem(composite.STUDY_DEFINES, "NEIGHBOUR_BOUNCE", 1)
    passes = renderer.render(strip_scene(True), settings()).passes
    share = passes["Direct"][ROW, COLUMNS, 0] / bare["Direct"][ROW, COLUMNS, 0]
    assert 0.4 < share.mean() < 0.7  # the strip covers about half of each pixel's window
    ratio = passes["Indirect"][ROW, COLUMNS, 0] / (bare["Indirect"][ROW, COLUMNS, 0] * share)
    if bound is not None:
        assert abs(ratio.mean() - 1.0) < bound
    else:  # the rule before: the bound above fails without the own point's bounce
        assert ratio.mean() - 1.0 > 0.02
