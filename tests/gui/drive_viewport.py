# SPDX-License-Identifier: GPL-3.0-or-later
"""GUI test driver: the 3D viewport in Rendered shading through the scene camera.

Fits the camera frame to 800x600 whole region pixels (the scene's render size), switches to
Rendered shading and screenshots every frame the engine draws until it has converged (the
first frame, each pass of the accumulation, the region around the camera frame); then the
converged frame without overlays, an F12 render of the same camera, a redraw after it and
after opening a new window (the viewport must stay as it was), the same after moving
Suzanne, and after undoing the move.
result.json gets the frame rectangle (screen pixels), the engine's draws (status text,
quality, samples, seconds per frame), what each view_update was given, and Suzanne's box
before and after the move.
"""
import os
import sys
import time
from types import SimpleNamespace

import bpy
from mathutils import Vector

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import harness as H  # noqa: E402
import probes as P  # noqa: E402

FRAME_W, FRAME_H = 800, 600
MOVE = (-0.25, 0.0, 0.0)  # Suzanne's move, in metres
TIMEOUT = 180.0  # for the viewport to converge; llvmpipe on 2 shared cores


def wait_converged(h, probe, t_from, name, shots=True):
    """Wait until the viewport has converged, taking a screenshot of each new frame drawn on
    the way."""
    taken = []

    def converged():
        frames = probe.frames_since(t_from)
        if shots and len(frames) > len(taken):
            taken.append(frames[-1])
            h.shot(f"{name}_{len(taken)}")
            frames[-1]["shot"] = f"{name}_{len(taken)}"
        last = probe.last
        if last.get("error"):
            raise RuntimeError(f"viewport error: {last['error']}")
        return last.get("converged") and probe.last["t"] >= t_from
    yield H.Wait(f"the converged viewport ({name})", converged, TIMEOUT)


def at(h, entry):
    """A probe entry with its time since the start, as result.json's draws and syncs."""
    return dict(entry, t=entry["t"] - h.t0)


def suzanne_box(frame, offset=(0.0, 0.0, 0.0)):
    ob = bpy.data.objects["Suzanne"]
    corners = [ob.matrix_world @ Vector(c) + Vector(offset) for c in ob.bound_box]
    pts = frame.project(corners)
    xs, ys = [p[0] for p in pts], [p[1] for p in pts]
    return [min(xs), min(ys), max(xs), max(ys)]


def to_screen(rect, reg):
    """Region rect (x0, y0, x1, y1; y up) -> screenshot rect (left, top, right, bottom)."""
    left, top, _w, height = H.screen_box(reg)
    return [left + rect[0], top + height - rect[3], left + rect[2], top + height - rect[1]]


def drive(h):
    yield 1.0
    scene = bpy.context.scene
    if scene.render.engine != H.ENGINE:
        raise RuntimeError(f"the scene's engine is {scene.render.engine}")
    view3d = H.area('VIEW_3D')
    v = SimpleNamespace(view3d=view3d, reg=H.region(view3d), space=view3d.spaces.active,
                        probe=P.ViewportProbe(), frame=P.CameraFrame(view3d))
    h.result["region"] = list(H.screen_box(v.reg))
    h.result["window"] = [H.window().width, H.window().height]
    yield from fit_and_converge(h, v)
    yield from f12_then_idle(h, v, scene)
    yield from new_window(h, v)
    yield from move_and_undo(h, v)
    h.result["draws"] = [{k: val for k, val in d.items() if k != "t"} | {"t": d["t"] - h.t0}
                         for d in v.probe.draws]
    h.result["syncs"] = [dict(d, t=d["t"] - h.t0) for d in v.probe.syncs]
    v.frame.remove()


def fit_and_converge(h, v):
    """Through the camera, in Solid shading (cheap redraws) while the frame is fitted; then
    Rendered shading, every frame until it converged, as the user sees it."""
    reg, frame, probe, space = v.reg, v.frame, v.probe, v.space
    space.region_3d.view_perspective = 'CAMERA'
    left = (reg.width - FRAME_W) // 2
    bottom = (reg.height - FRAME_H) // 2
    yield from P.fit_camera_frame(h, v.view3d, frame, FRAME_W, left, bottom)
    h.result["frame_region"] = list(frame.rect)
    h.result["frame_screen"] = to_screen(frame.rect, reg)
    h.result["suzanne_before"] = to_screen(suzanne_box(frame), reg)
    h.result["suzanne_after"] = to_screen(suzanne_box(frame, MOVE), reg)

    t = time.monotonic()
    space.shading.type = 'RENDERED'
    yield from wait_converged(h, probe, t, "first")
    h.result["converged_wall_s"] = probe.last["t"] - t
    h.log(f"converged after {probe.last['t'] - t:.2f}s: {probe.last['status']}")
    # The converged window as the user sees it: the surround (the region around the camera
    # frame) comes in after the frame's last pass, under it, so no first_N shot has it.
    yield 0.3
    h.shot("converged")

    # The same frame without overlays, header, toolbar and gizmos (no new render: the view
    # and scene are unchanged, only the drawing over the image).
    space.overlay.show_overlays = False
    space.show_gizmo = False
    space.show_region_header = space.show_region_tool_header = False
    space.show_region_toolbar = False
    n = len(probe.draws)
    yield H.Wait("a redraw without overlays", lambda: len(probe.draws) > n, 30)
    yield 0.3
    h.shot("converged_clean")
    h.result["converged_draw"] = at(h, probe.last)


def f12_then_idle(h, v, scene):
    """F12 of the same camera at the frame's size, saved as the 8-bit sRGB PNG Blender
    writes. Nothing changed, so the next redraw shows the same converged frame, and no job
    runs."""
    probe, view3d = v.probe, v.view3d
    t = time.monotonic()
    bpy.ops.render.render()
    h.result["f12_s"] = time.monotonic() - t
    bpy.data.images["Render Result"].save_render(os.path.join(h.out, "f12.png"))
    h.convert(os.path.join(h.out, "f12.png"), ".ppm")  # for the test to read
    h.log(f"F12 {scene.render.resolution_x}x{scene.render.resolution_y} "
          f"in {h.result['f12_s']:.2f}s")
    t = time.monotonic()
    view3d.tag_redraw()
    yield H.Wait("a redraw after F12", lambda: probe.last.get("t", 0) >= t, 30)
    yield 2.0  # a job started by that redraw would be running now
    view3d.tag_redraw()
    yield H.Wait("another redraw after F12", lambda: probe.last.get("t", 0) >= t + 2.0, 30)
    h.result["after_f12_draw"] = at(h, probe.last)
    yield from wait_converged(h, probe, t, "after_f12", shots=False)


def new_window(h, v):
    """A new window (Window > New Window: a copy of this screen, its own Rendered viewport)
    also calls view_update with no updates; this viewport keeps its frame. Then closed."""
    probe, view3d = v.probe, v.view3d
    ours = probe.last["engine"]
    t = time.monotonic()
    windows = list(bpy.context.window_manager.windows)
    with bpy.context.temp_override(window=H.window(), area=view3d, region=v.reg):
        bpy.ops.wm.window_new()
    new = [w for w in bpy.context.window_manager.windows if w not in windows]
    h.result["new_window"] = bool(new)
    yield 3.0
    view3d.tag_redraw()
    yield H.Wait("a redraw after the new window",
                 lambda: any(d["t"] >= t + 3.0 and d["engine"] == ours for d in probe.draws),
                 30)
    h.result["after_new_window_draw"] = at(h, [d for d in probe.draws
                                               if d["engine"] == ours][-1])
    for window in new:
        with bpy.context.temp_override(window=window):
            bpy.ops.wm.window_close()
    yield 1.0


def move_and_undo(h, v):
    """Move Suzanne (an undo step): the viewport renders again and the image changes around
    her. Undo: Suzanne is back, and so is the converged frame of before."""
    probe = v.probe
    with bpy.context.temp_override(window=H.window()):
        bpy.ops.ed.undo_push(message="before the move")
    t = time.monotonic()
    ob = bpy.data.objects["Suzanne"]
    ob.location = ob.location + Vector(MOVE)
    with bpy.context.temp_override(window=H.window()):
        bpy.ops.ed.undo_push(message="Move Suzanne")
    yield from wait_converged(h, probe, t, "moved")
    yield 0.3
    h.shot("moved_clean")
    h.result["moved_wall_s"] = probe.last["t"] - t

    t = time.monotonic()
    with bpy.context.temp_override(window=H.window(), area=v.view3d, region=v.reg):
        bpy.ops.ed.undo()
    yield from wait_converged(h, probe, t, "undone")
    yield 0.3
    h.shot("undone_clean")
    h.result["undone_wall_s"] = probe.last["t"] - t

H.main(drive)
