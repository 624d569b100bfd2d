"""The region around the camera frame in camera view (viewport_session's SURROUND frame), on
the GUI tests' Cornell box (tests/gui/build_scene.py) at a quarter of the gallery's
viewport: the ceiling above the frame, lit only by the bounce, is as smooth as F12's.

Issue 14's grey blotches on the ceiling above the camera frame in the real Blender 4.3
viewport (docs/images/gui_viewport.png): the surround gathered the first pass's share of
the samples alone (1/8: 50 of 400) and was never refined, and so few samples leave the
bounce in streaks and blotches (the sample sets' low-frequency noise). The same frame with
all the samples is smooth (out/viewport/surround.py, 1322x784 as in the gallery: structure 0.069
with 1/8, 0.009 with all; this test reads 0.0184 before, 0.0033 now).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.viewport_helpers import camera_region, mod, new_session, settle  # noqa: E402
from tests.devkit import bounce as B  # noqa: E402

FRAME = (200, 150)  # the camera frame's pixels (the scene's resolution) ...
RECT, REGION = (65, 23, 265, 173), (330, 196)  # ... in a region of the gallery's shape / 4
TARGET = 0.01  # the structure tests' bound (tests/core/test_bounce_structure.py)


@pytest.fixture
def cornell(addon):
    from tests.devkit.blender import reset_startup_scene
    from tests.gui import build_scene
    reset_startup_scene(empty=True)
    scene = bpy.context.scene
    build_scene.build(scene)
    scene.render.resolution_x, scene.render.resolution_y = FRAME
    scene.rsm_vsm.shadow_map_size = 512  # (2048) light maps of a quarter-size view
    bpy.context.view_layer.update()
    yield SimpleNamespace(scene=scene, cam=scene.camera,
                          cache=mod("blender.scene_cache").SceneCache())


def ceiling_above_frame(view):
    """Region pixels (rows bottom-up) whose ray meets the ceiling (z = 2) inside the box,
    above the camera frame: no direct light reaches it (the spot points down)."""
    w, h = view.width, view.height
    px, py = np.meshgrid((np.arange(w) + 0.5) / w * 2 - 1, (np.arange(h) + 0.5) / h * 2 - 1)
    clip = np.stack([px, py, np.ones_like(px), np.ones_like(px)], -1)
    inv = np.linalg.inv(view.camera.projection_matrix @ view.camera.view_matrix)
    far = clip @ inv.T
    far = far[..., :3] / far[..., 3:]
    eye = np.linalg.inv(view.camera.view_matrix)[:3, 3]
    t = (2.0 - eye[2]) / (far[..., 2] - eye[2])
    hit = eye + t[..., None] * (far - eye)
    inside = (t > 0) & (np.abs(hit[..., 0]) < 0.97) & (hit[..., 1] > -0.97)
    return inside & (np.arange(h)[:, None] >= view.rect[3] + 2)


def test_the_ceiling_above_the_camera_frame_is_smooth(cornell):
    vp = mod("blender.viewport")
    region, space = camera_region(cornell.cam, 'CAMERA', *FRAME)
    crop = mod("blender.objects").crop_matrix(RECT, *REGION)
    region.window_matrix = np.linalg.inv(crop) @ region.window_matrix
    view = vp.view_from_region(region, space, *REGION, cornell.scene)
    assert view.rect == RECT
    s = new_session(cornell)
    shown = settle(s, view, cornell)
    assert [f.quality for f in shown][-1] == "surround" and s.converged
    surround = s.layers[0]
    assert surround.samples == cornell.scene.rsm_vsm.samples  # as F12's, not a pass's share
    mask = ceiling_above_frame(view)
    assert mask.sum() > 3000, mask.sum()
    assert B.luminance(surround.pixels[..., :3])[mask].min() > 0, "lit by the bounce"
    # The strip above the frame is 23 rows: a trend of 2 pixels, read 4 inside.
    structure = B.structure(surround.pixels[..., :3], mask, sigma=2.0, margin=4)
    assert structure <= TARGET, f"ceiling above the camera frame: structure {structure:.4f}"
    s.free()
