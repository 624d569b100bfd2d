"""VSM shadows: occluded points dark, open points lit, blur widens the penumbra."""
import numpy as np
import pytest

from rsm_engine.render.renderer import Renderer
from rsm_engine.render.transforms import object_matrix

from core_helpers import box, fast_settings, plane_scene, point, spot, sun


@pytest.fixture(scope="module")
def renderer():
    r = Renderer()
    yield r
    r.release()


def blocker_scene(light):
    """A 1 m cube floating 1 m above the floor, centred over the origin."""
    return plane_scene(light, size=8.0, extra=[(box((1, 1, 1), "Blocker"),
                                                object_matrix((0, 0, 1.5)))])


def shadow_ratio(renderer, light, **kw):
    settings = fast_settings(indirect_strength=0.0, resolution=(128, 128), **kw)
    shadowed = renderer.render(blocker_scene(light), settings).passes
    light.cast_shadow = False
    open_ = renderer.render(blocker_scene(light), settings).passes
    light.cast_shadow = True
    return shadowed["Direct"][..., 0] / np.maximum(open_["Direct"][..., 0], 1e-12), shadowed


# Pixel (64, 64) is the floor under the blocker's centre (hidden from the top camera by
# the blocker itself, so use floor points beside it in the image instead): the ortho top
# camera spans 4 m over 128 px, so 32 px = 1 m.
@pytest.mark.parametrize("make", [
    lambda: sun(direction=(0.5, 0.0, -1.0)),
    lambda: spot((2.0, 0.0, 4.0), direction=(-0.5, 0, -1.0), size_deg=70),
    lambda: point((2.0, 0.0, 4.0)),
], ids=["sun", "spot", "point"])
def test_umbra_dark_and_open_floor_lit(renderer, make):
    light = make()
    ratio, passes = shadow_ratio(renderer, light, blur_radius=1.0)
    # The shadow falls towards -x (light at +x); the camera sees the floor around it.
    visible_floor = passes["Depth"][..., 0] > 4.9
    shadow_pixels = ratio[visible_floor] < 0.5
    assert shadow_pixels.mean() > 0.02, "a shadow must be cast on the visible floor"
    # A point well inside the shadow, beyond the blocker's silhouette: row 64, x = -1.5 m
    # for the sun (offset 0.5 * 1.5 m height of the blocker's middle).
    lit_far = ratio[64, 120]
    assert lit_far > 0.98
    umbra = ratio[visible_floor & (ratio < 0.5)]
    assert np.median(umbra) < 0.02
    assert passes["Shadow"][64, 120, 0] > 0.98


def penumbra_width(renderer, blur):
    light = sun(direction=(0.5, 0.0, -1.0))
    ratio, passes = shadow_ratio(renderer, light, blur_radius=blur, shadow_map_size=128)
    row = ratio[64]
    return int(np.sum((row > 0.05) & (row < 0.95)))


def test_blur_widens_the_penumbra_monotonically(renderer):
    widths = [penumbra_width(renderer, b) for b in (0.0, 2.0, 6.0, 12.0)]
    assert widths == sorted(widths) and widths[-1] > widths[0] + 2, widths


def test_shadow_pass_is_visibility(renderer):
    light = sun(direction=(0.5, 0.0, -1.0))
    ratio, passes = shadow_ratio(renderer, light)
    floor = passes["Depth"][..., 0] > 4.9
    assert passes["Shadow"][..., 0][floor] == pytest.approx(ratio[floor], abs=1e-4)
