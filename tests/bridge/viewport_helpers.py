"""Helpers of the Rendered viewport and scene cache tests (tests/bridge/test_viewport.py,
test_scene_cache.py; their fixtures are in tests/bridge/conftest.py).

Background mode has no 3D viewport, so the sync is fed the view layer's real depsgraph
(the one a viewport uses) from a depsgraph_update_post handler, with its real
``depsgraph.updates``, and the view comes from stand-ins for ``context.region_data`` /
``context.space_data`` with the attributes Blender's have.
"""
from __future__ import annotations

import sys
from types import SimpleNamespace

import bpy
import numpy as np

from tests.devkit.blender import ADDON

W, H = 64, 48


def mod(name):
    return sys.modules[f"{ADDON}.rsm_engine.{name}"]


def new_session(world, redraw=None):
    s = mod("blender.viewport").ViewportSession(cache=world.cache, redraw=redraw)
    s.sync(bpy.context.evaluated_depsgraph_get())
    return s


def edit(fn):
    fn()
    bpy.context.view_layer.update()  # runs depsgraph_update_post with the updates


def mesh_names(*objects):
    """Sorted names of the evaluated meshes of these objects (what mesh_from_blender gets;
    a generative modifier names its result "Mesh")."""
    dg = bpy.context.evaluated_depsgraph_get()
    return sorted(bpy.data.objects[o].evaluated_get(dg).data.name for o in objects)


def instance(session, name):
    (i,) = [i for i in session.scene.instances if i.name == name]
    return i


# -- stand-ins for context.region_data / context.space_data -------------------------------

def camera_region(cam, mode='PERSP', w=W, h=H):
    """What a viewport looking exactly like ``cam`` holds: its view matrix, and a window
    matrix built here from the lens (perspective) or ortho scale, the way Blender's
    viewport builds it (sensor fit AUTO: the sensor spans the wider side)."""
    m = np.array(cam.matrix_world, np.float64)
    m[:3, :3] /= np.linalg.norm(m[:3, :3], axis=0)
    d = cam.data
    n, f = d.clip_start, d.clip_end
    half_w = (d.sensor_width / 2 / d.lens * n) if d.type == 'PERSP' else d.ortho_scale / 2
    half_h = half_w * h / w
    if w < h:
        half_h = half_w
        half_w = half_h * w / h
    if d.type == 'PERSP':
        proj = np.array([[n / half_w, 0, 0, 0], [0, n / half_h, 0, 0],
                         [0, 0, -(f + n) / (f - n), -2 * f * n / (f - n)], [0, 0, -1, 0]])
    else:
        proj = np.array([[1 / half_w, 0, 0, 0], [0, 1 / half_h, 0, 0],
                         [0, 0, -2 / (f - n), -(f + n) / (f - n)], [0, 0, 0, 1]])
    region = SimpleNamespace(view_matrix=np.linalg.inv(m), window_matrix=proj,
                             view_perspective=mode, is_perspective=d.type == 'PERSP')
    # A free view has its own clip range; camera view must take the camera's.
    space = SimpleNamespace(clip_start=0.01, clip_end=1000.0, camera=None)
    return region, space


def combined(result):
    return result.passes["Combined"]


def final_render(world, settings):
    """The same frame as F12 computes it: extract with the scene camera, render."""
    ex, gl_thread = mod("blender.extract"), mod("blender.gl_thread")
    dg = bpy.context.evaluated_depsgraph_get()
    scene, _ = ex.extract_scene(dg, world.cam.evaluated_get(dg), W, H,
                                cache=world.cache.begin("final-test"))
    return gl_thread.run_on_gl_thread(
        lambda: gl_thread.get_renderer().render(scene, settings)).result()


def settle(session, view, world, limit=12):
    """update() until no job is left; the frames the session made, in order (a job may end
    and the next start between two updates, so this records them as they are taken)."""
    vp = mod("blender.viewport")
    final = vp.final_settings(world.scene, view.width, view.height)
    first = vp.first_settings(world.scene, view.width, view.height)
    made, collect = [], session._collect

    def recording(job):
        collect(job)
        frame = session._top if job.quality == "pass" else session._base
        if frame is not None and frame.want == job.want and all(f is not frame for f in made):
            made.append(frame)

    session._collect = recording
    try:
        for _ in range(limit):
            session.update(view, final, first)
            if not session.busy:
                return made
            session.wait(60)
    finally:
        del session._collect
    raise AssertionError(f"no rest after {limit} updates: {[f.quality for f in made]}")
