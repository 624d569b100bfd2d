"""Structure in the bounce light (issue 14): on surfaces lit only by the bounce, the
luminance minus its smooth trend, as a share of the mean (tests/devkit/bounce.py). Cycles'
converged image is smooth there; ours keeps the residual under 1% at 320x240 and, on a
stand-in with 1920x1080's grid (960x540 at 1/2: the same cells, samples and marches per
cell), at 1080p's grid. scripts/study_structure.py measures 1920x1080 itself.

Before issue 14 (scripts/study_structure.py, 320x240): 0.0055 spot-lit wall, 0.0118
point-lit wall (vertical stripes: the shifts' one linear form), 0.0331 the sun room's
ceiling (blotches: the global samples' noise in a small frame)."""
import numpy as np
import pytest

from rsm_engine.render import Settings
from tests.devkit import bounce as B
from tests.devkit import bounce_scenes as BS

TARGET = 0.01


def test_structure_metric_known_values():
    h, w = 240, 320
    yy, xx = np.mgrid[0:h, 0:w]
    smooth = 1.0 + 0.3 * np.sin(xx / 90.0) + 0.2 * (yy / h) ** 2
    mask = np.ones((h, w), bool)
    assert B.structure(smooth, mask) < 0.002  # a smooth gradient is trend, not structure
    stripes = smooth * (1 + 0.02 * np.sin(2 * np.pi * xx / 8.0))  # 2% stripes, 8 px period
    assert B.structure(stripes, mask) == pytest.approx(0.02 / np.sqrt(2), rel=0.15)
    blotches = smooth * (1 + 0.02 * np.sin(2 * np.pi * xx / 24.0) * np.sin(yy / 4.0))
    assert B.structure(blotches, mask) > 0.005


def structure(renderer, name, size, **settings):
    scene, mask_fn = BS.SCENES[name](size)
    res = renderer.render(scene, Settings(resolution=size, passes=("Indirect", "Depth",
                                                                    "Normal"), **settings))
    p = BS.world_positions(scene, res.passes["Depth"][..., 0], size)
    mask = mask_fn(p, res.passes["Normal"])
    assert mask.mean() > 0.1, "the surface must fill a good part of the frame"
    assert B.luminance(res.passes["Indirect"])[mask].min() > 0, "lit by the bounce"
    return B.structure(res.passes["Indirect"], mask)


@pytest.mark.parametrize("name", list(BS.SCENES))
def test_structure_at_320x240(renderer, name):
    s = structure(renderer, name, (320, 240))
    assert s <= TARGET, f"{name}: structure {s:.4f}"


@pytest.mark.parametrize("name", list(BS.SCENES))
def test_structure_on_1080p_grid(renderer, name):
    s = structure(renderer, name, (960, 540), indirect_downscale=2)
    assert s <= TARGET, f"{name}: structure {s:.4f}"


def test_surfaces_get_no_direct_light(renderer):
    """The premise: the surfaces the metric reads are lit only by the bounce."""
    for name, make in BS.SCENES.items():
        scene, mask_fn = make((160, 120))
        res = renderer.render(scene, Settings(resolution=(160, 120), passes=(
            "Direct", "Depth", "Normal"), indirect_strength=0.0))
        p = BS.world_positions(scene, res.passes["Depth"][..., 0], (160, 120))
        # Two pixels in from the surface's outline: the film's filter reaches 1.5 px across it.
        mask = B.erode(mask_fn(p, res.passes["Normal"]), 2)
        assert res.passes["Direct"][mask].max() == 0.0, name
