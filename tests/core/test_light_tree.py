"""The light tree of the bounce's global samples (light_tree.py, light_tree.glsl): on a
floor lit only by the bounce off a small object standing on it, its mean is the exhaustive
sum's over every texel, as the uniform set's is, and its noise is a fraction of theirs,
on a spot's 2D map and a point light's cube map. The tree is a study switch
(light_tree.ENABLED, off): these tests switch it on."""
import math

import numpy as np
import pytest

from rsm_engine.render import Camera, Instance, Material, Scene, light_tree, off_plane
from rsm_engine.render.demo_scene import quad
from rsm_engine.render.transforms import look_at, perspective

from tests.core.helpers import fast_settings, pixel_world, point, spot
from tests.core.test_indirect_light import brute_force_irradiance

ALBEDO = 0.8
SIZE = (96, 96)


def floor_and_panel(kind="SPOT") -> Scene:
    """A 4 x 4 m floor lit by a wide spot, and a 0.4 x 0.4 m panel standing on it at
    x = 0, facing +x: the floor's points at x > 0 get no bounce from the floor's own
    texels (coplanar), only from the panel's few."""
    floor = quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    panel = quad((0, -0.2, 0), (0, 0.4, 0), (0, 0, 0.4), "Panel")  # normal +x
    camera = Camera(look_at((1.0, 0.0, 2.5), (1.0, 0.0, 0.0), up=(1.0, 0.0, 0.0)),
                    perspective(math.tan(math.radians(30)), 0.1, 50.0), 0.1, 50.0)
    light = (spot((1.5, 0.0, 2.0), size_deg=110, blend=0.1, power=3000.0, name="Spot")
             if kind == "SPOT" else point((1.5, 0.0, 2.0), power=3000.0, name="Point"))
    return Scene(camera=camera, meshes=[floor, panel],
                 instances=[Instance(0, np.eye(4), (0,)), Instance(1, np.eye(4), (0,))],
                 materials=[Material("White", (ALBEDO,) * 3)], lights=[light])


def floor_patch(scene, depth):
    """Floor pixels 0.3 to 1.3 m in front of the panel, within 0.6 m of its axis."""
    pixels = []
    for py in range(2, SIZE[1], 3):
        for px in range(2, SIZE[0], 3):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[2]) < 1e-3 and 0.3 < x[0] < 1.3 and abs(x[1]) < 0.6:
                pixels.append((px, py, x))
    assert len(pixels) > 100
    return pixels


def floor_errors(renderer, enabled, monkeypatch, kind="SPOT"):
    """(ours / exhaustive sum - 1) at the patch's pixels, the tree on or off."""
    monkeypatch.setattr(light_tree, "ENABLED", enabled)
    scene = floor_and_panel(kind)
    settings = fast_settings(resolution=SIZE, samples=256, shadow_map_size=512,
                             indirect_occlusion=False)
    res = renderer.render(scene, settings)
    maps = renderer.capture_light_maps(scene, settings)
    irradiance = res.passes["Indirect"] * math.pi / ALBEDO
    ours, reference = [], []
    for px, py, x in floor_patch(scene, res.passes["Depth"][..., 0]):
        ours.append(irradiance[py, px, 0])
        reference.append(brute_force_irradiance(maps, x, np.array([0.0, 0.0, 1.0]))[0])
    reference = np.array(reference)
    assert reference.min() > 0
    return np.array(ours) / reference - 1.0


@pytest.fixture(scope="module", params=["SPOT", "POINT"])
def errors(renderer, request):
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(off_plane, "ENABLED", False)  # the uniform set is the tree's baseline
        return {on: floor_errors(renderer, on, mp, request.param) for on in (False, True)}


def test_tree_keeps_the_exhaustive_mean(errors):
    # measured (spot, point): mean error +0.003, +0.004 with the tree; -0.004, +0.013
    # uniform (-0.030, -0.082 before the bounce map's layers: its global samples read the
    # coarse level, whose near field was weaker)
    assert abs(errors[True].mean()) < 0.015
    assert abs(errors[False].mean()) < 0.05


def test_tree_cuts_the_floor_noise(errors):
    # measured (spot, point): rms error 0.0081, 0.0105 with the tree; 0.0287, 0.0521
    # uniform (3.5 and 5.0 times less)
    rms = {on: float(np.sqrt((e ** 2).mean())) for on, e in errors.items()}
    assert rms[True] < 0.02, rms
    assert rms[True] < 0.45 * rms[False], rms
