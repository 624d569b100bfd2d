"""Rendered viewport frames (viewport_session.ViewportSession), through bpy: the view from
the region, the first frame and the passes that end on F12's frame (in camera view at the
camera frame), re-rendering after edits and navigation, syncs that change nothing, and a job
that fails at once (helpers in tests/bridge/viewport_helpers.py).
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.viewport_helpers import (H, W, camera_region, combined, edit,  # noqa: E402
                                           final_render, mod, new_session, settle)


# -- rendering -------------------------------------------------------------------------------

@pytest.mark.parametrize("mode", ['PERSP', 'CAMERA', 'ORTHO'])
def test_region_view_gives_the_camera_image(world, mode):
    vp = mod("blender.viewport")
    if mode == 'ORTHO':
        world.cam.data.type, world.cam.data.ortho_scale = 'ORTHO', 9.0
        bpy.context.view_layer.update()
    region, space = camera_region(world.cam, 'CAMERA' if mode == 'CAMERA' else mode)
    dg = bpy.context.evaluated_depsgraph_get()
    cam_proj = np.array(world.cam.evaluated_get(dg).calc_matrix_camera(dg, x=W, y=H))
    np.testing.assert_allclose(region.window_matrix, cam_proj, atol=1e-5)  # a sound stand-in

    view = vp.view_from_region(region, space, W, H, world.scene)
    assert view.camera.is_ortho == (mode == 'ORTHO')
    assert view.rect is None  # the camera frame is the whole region
    expected_clip = (0.01, 1000.0) if mode != 'CAMERA' else (world.cam.data.clip_start,
                                                              world.cam.data.clip_end)
    assert (view.camera.clip_start, view.camera.clip_end) == pytest.approx(expected_clip)
    settings = vp.final_settings(world.scene, W, H)
    s = new_session(world)
    ours = combined(s.render(view.camera, settings))
    ref = combined(final_render(world, settings))
    assert ours.shape == ref.shape == (H, W, 4)
    assert ref[..., :3].mean() > 0.02  # a lit frame, not black
    np.testing.assert_allclose(ours, ref, atol=1e-4)
    s.free()


def test_at_rest_the_viewport_converges_to_the_f12_frame(world):
    """A first frame, then passes of 1/4, 1/4 and 1/2 of the render samples (100 here) at
    the render downscale and anti-aliasing, each shown as the mean so far ("Sample 25/100",
    50/100, 100/100), which ends on F12's frame."""
    vp = mod("blender.viewport")
    s = new_session(world)
    world.scene.rsm_vsm.antialiasing = 2
    view = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    redraws = []
    s._redraw = lambda: redraws.append(1)
    shown = settle(s, view, world)
    assert [(f.quality, f.samples, f.total) for f in shown] == [
        ("first", 32, 100), ("pass", 25, 100), ("pass", 50, 100), ("pass", 100, 100)]
    assert shown[0].pixels.shape == (H, W, 4)  # below 256x256: not halved
    assert len(redraws) == 4 and s.converged and s.error is None
    assert vp.status_text(s) == "Sample 100/100"
    assert s.update(view, vp.final_settings(world.scene, W, H),
                    vp.first_settings(world.scene, W, H)) == [shown[0], shown[-1]]
    assert not s.busy  # at rest: no new job
    f12 = combined(final_render(world, vp.final_settings(world.scene, W, H)))
    np.testing.assert_allclose(shown[-1].pixels, f12, rtol=1e-5, atol=1e-6)
    # On the way, each step is closer to it than the one before.
    errors = [np.abs(f.pixels - f12).mean() for f in shown]
    assert errors[0] > errors[1] > errors[2] > errors[3] < 1e-6, errors
    s.free()


def test_in_camera_view_the_camera_frame_converges_to_f12(world):
    """A region larger than the camera frame: the passes render the frame alone, at its
    pixels, so they end on F12 at that size; the region around it comes last, once."""
    vp = mod("blender.viewport")
    rect, rw, rh = (13, 7, 13 + W, 7 + H), W + 30, H + 20
    region, space = camera_region(world.cam, 'CAMERA')
    crop = mod("blender.objects").crop_matrix(rect, rw, rh)
    region.window_matrix = np.linalg.inv(crop) @ region.window_matrix
    view = vp.view_from_region(region, space, rw, rh, world.scene)
    assert view.rect == rect and view.target == rect
    s = new_session(world)
    shown = settle(s, view, world)
    assert [f.quality for f in shown] == ["first", "pass", "pass", "pass", "surround"]
    assert shown[0].rect == (0, 0, rw, rh) and shown[3].rect == rect
    layers = s.layers
    assert layers == [shown[4], shown[3]] and s.converged
    assert layers[0].pixels.shape == (rh, rw, 4)
    f12 = combined(final_render(world, vp.final_settings(world.scene, W, H)))
    np.testing.assert_allclose(shown[3].pixels, f12, rtol=1e-5, atol=1e-5)
    # The surround sees the same scene: where the frame is, it is the same picture.
    x0, y0, x1, y1 = rect
    inner = layers[0].pixels[y0:y1, x0:x1, :3]
    assert np.corrcoef(inner.ravel(), f12[..., :3].ravel())[0, 1] > 0.95
    assert vp.placement(layers[1], 2 * rw, 2 * rh) == (26, 14, 2 * W, 2 * H)
    s.free()


def test_moved_light_rerenders(world, synced, counted):
    vp = mod("blender.viewport")
    s = new_session(world)
    synced.append(s)
    view = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    first = settle(s, view, world)[-1]
    counted.clear()
    edit(lambda: setattr(world.light, "location", (3.0, 0.0, 2.0)))
    assert s.last_sync == 'incremental' and counted == []
    final = vp.final_settings(world.scene, W, H)
    assert s.update(view, final, vp.first_settings(world.scene, W, H))[-1] is first
    assert s.busy  # the old frame until the new one is in
    shown = settle(s, view, world)
    assert [f.quality for f in shown] == ["first", "pass", "pass", "pass"]
    moved = shown[-1]
    # Lit from the side now: the floor left of the cube (x < -1) goes dark, the right
    # part of the frame brighter.
    a, b = first.pixels[..., :3].mean(axis=2), moved.pixels[..., :3].mean(axis=2)
    assert b[:, W * 3 // 4:].mean() > 1.5 * a[:, W * 3 // 4:].mean()
    assert b[:, :W // 6].mean() < 0.7 * a[:, :W // 6].mean()


def test_first_frame_settings(world):
    vp = mod("blender.viewport")
    s = world.scene.rsm_vsm
    s.samples, s.indirect_downscale, s.antialiasing = 400, 4, 2
    s.viewport_samples, s.viewport_indirect_downscale = 25, 8
    first = vp.first_settings(world.scene, 96, 54)
    assert (first.samples, first.indirect_downscale, first.antialiasing) == (25, 8, 1)
    final = vp.final_settings(world.scene, 96, 54)
    assert (final.samples, final.indirect_downscale, final.antialiasing) == (400, 4, 2)
    assert final.passes == first.passes == ("Combined",)
    f12 = mod("blender.properties").to_settings(s, world.scene.render, 96, 54)
    assert dataclasses.replace(final, passes=()) == f12  # F12's own settings
    session = mod("blender.viewport_session")
    assert session.sample_passes(final) == [(0, 8), (4, 8), (2, 4), (1, 2)]
    assert session.sample_passes(dataclasses.replace(final, samples=100)) == [
        (0, 4), (2, 4), (1, 2)]
    assert session.sample_passes(dataclasses.replace(final, indirect_strength=0.0)) == [
        (0, 1)]


def test_navigation_starts_a_new_first_frame(world):
    vp = mod("blender.viewport")
    s = new_session(world)
    a = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    settle(s, a, world)
    assert s.converged
    world.cam.location.x += 0.5  # orbit a little
    bpy.context.view_layer.update()
    b = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    final, first = vp.final_settings(world.scene, W, H), vp.first_settings(world.scene, W, H)
    assert s.update(b, final, first)[-1].want[1] == a.key  # the old view until the new one
    s.wait(60)
    layers = s.update(b, final, first)  # the old accumulation went with its view
    assert layers[0].quality == "first" and all(f.want[1] == b.key for f in layers)
    s.free()


def test_sync_without_updates_keeps_the_frames(world, synced):
    """F12 and a new window make Blender call view_update with no updates: the scene walked
    again is the same, so the frames stay. A change that came with no update (an undo may)
    is still found by that walk."""
    vp = mod("blender.viewport")
    s = new_session(world)
    view = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    settle(s, view, world)
    version, top = s.version, s.latest
    dg = bpy.context.evaluated_depsgraph_get()
    assert list(dg.updates) == []  # outside an update handler: none, as Blender sends then
    assert s.sync(dg) == 'unchanged' and s.version == version
    assert settle(s, view, world) == [] and s.latest is top  # no job started
    synced.append(s)
    edit(lambda: world.cam.select_set(True))  # an update that changes nothing drawn
    assert s.last_sync == 'unchanged' and s.version == version
    synced.remove(s)
    edit(lambda: setattr(bpy.data.objects["Cube"], "location", (-1.0, 1.0, 0.5)))
    assert s.version == version  # the session did not hear of it ...
    assert s.sync(bpy.context.evaluated_depsgraph_get()) == 'full'
    assert s.version == version + 1  # ... until a sync with no updates walked the scene
    shown = settle(s, view, world)
    assert shown[0].quality == "first" and s.converged
    assert np.abs(shown[-1].pixels - top.pixels).max() > 0.05
    s.free()


def test_a_job_that_ends_at_once_fails_cleanly(world):
    """A job that is over before its done-callback is added (here: submitted and run on
    the calling thread, failing) is collected there, its error kept for that input, and no
    job is started again for it."""
    import threading
    from concurrent.futures import Future
    vs, vp = mod("blender.viewport_session"), mod("blender.viewport")
    error = mod("render.errors").RenderError

    class Failing:
        calls = 0

        def render(self, scene, settings, should_stop=None):
            Failing.calls += 1
            raise error("Resolution 64x48 exceeds this OpenGL device's maximum texture size")

    def submit(fn):
        future = Future()
        try:
            future.set_result(fn(Failing()))
        except Exception as e:  # noqa: BLE001  (the future holds it, as an executor's)
            future.set_exception(e)
        return future

    s = vs.ViewportSession(cache=world.cache, submit=submit)
    s.sync(bpy.context.evaluated_depsgraph_get())
    view = vp.view_from_region(*camera_region(world.cam), W, H, world.scene)
    final, first = vp.final_settings(world.scene, W, H), vp.first_settings(world.scene, W, H)
    done = []
    worker = threading.Thread(target=lambda: done.append(s.update(view, final, first)))
    worker.start()
    worker.join(30)
    assert done == [[]], "update() did not return: the session deadlocked"
    assert "maximum texture size" in s.error and not s.busy and Failing.calls == 1
    assert s.update(view, final, first) == [] and Failing.calls == 1  # not again
    s.free()
