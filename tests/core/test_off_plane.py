"""The global samples off the dominant plane (off_plane.py, off_plane.glsl): on a floor lit
only by the bounce off a small panel standing on it, the floor's own texels send its points
nothing, so drawing the global samples from the lit cells off the floor's plane only keeps
the exhaustive sum's mean over every texel and cuts the noise, on a spot's 2D map and a
point light's cube map. These tests switch the draw (off_plane.ENABLED, on by default) off
for the uniform baseline; the panel's own points (another normal) keep the uniform draw, bit
for bit, and so does a room whose dominant plane holds too little of the lit cells."""
import numpy as np
import pytest

from rsm_engine.render import off_plane
from rsm_engine.render.demo_scene import cornell_box

from tests.core.helpers import fast_settings
from tests.core.test_light_tree import SIZE, floor_and_panel, floor_errors


@pytest.fixture(scope="module", params=["SPOT", "POINT"])
def errors(renderer, request):
    with pytest.MonkeyPatch.context() as mp:
        out = {}
        for on in (False, True):
            mp.setattr(off_plane, "ENABLED", on)
            out[on] = floor_errors(renderer, False, mp, request.param)
        return out


def test_off_plane_keeps_the_exhaustive_mean(errors):
    # measured (spot, point): mean error +0.005, +0.005 off the plane; -0.004, +0.013
    # uniform
    assert abs(errors[True].mean()) < 0.015, errors[True].mean()
    assert abs(errors[False].mean()) < 0.05


def test_off_plane_cuts_the_floor_noise(errors):
    # measured (spot, point): rms error 0.0054, 0.0057 off the plane; 0.0287, 0.0521
    # uniform (5.3 and 9.2 times less; the light tree's 0.0081, 0.0105)
    rms = {on: float(np.sqrt((e ** 2).mean())) for on, e in errors.items()}
    assert rms[True] < 0.012, rms
    assert rms[True] < 0.35 * rms[False], rms


@pytest.mark.parametrize("kind", ["SPOT", "POINT"])
def test_receivers_off_the_plane_keep_the_uniform_draw(renderer, monkeypatch, kind):
    """The panel's points (normal +x) gather exactly as without the switch; the floor's
    do not."""
    scene = floor_and_panel(kind)
    settings = fast_settings(resolution=SIZE, samples=256, shadow_map_size=512,
                             indirect_occlusion=False)
    frames = {}
    for on in (False, True):
        monkeypatch.setattr(off_plane, "ENABLED", on)
        res = renderer.render(scene, settings)
        frames[on] = (res.passes["Indirect"], res.passes["Normal"])
    normal = frames[False][1]
    off = (np.abs(normal[..., 2]) < 0.5) & (np.abs(normal).sum(axis=-1) > 0.5)
    assert off.sum() > 20
    assert np.array_equal(frames[True][0][off], frames[False][0][off])
    floor = normal[..., 2] > 0.99
    assert not np.array_equal(frames[True][0][floor], frames[False][0][floor])


def test_a_room_keeps_the_uniform_draw(renderer, monkeypatch):
    """In the demo Cornell box the dominant plane (a side wall) holds 0.26 of the lit cells,
    under off_plane.MIN_SHARE: its frame is the uniform draw's, bit for bit; with the bar
    lowered under that share the wall's pixels draw off the plane and change."""
    scene = cornell_box((96, 72))
    settings = fast_settings(resolution=(96, 72), samples=256)
    frames, bar = {}, off_plane.MIN_SHARE
    for on, share in ((False, bar), (True, bar), (True, 0.2)):
        monkeypatch.setattr(off_plane, "ENABLED", on)
        monkeypatch.setattr(off_plane, "MIN_SHARE", share)
        frames[on, share] = renderer.render(scene, settings).passes["Indirect"]
    assert np.array_equal(frames[True, bar], frames[False, bar])
    assert not np.array_equal(frames[True, 0.2], frames[False, bar])
