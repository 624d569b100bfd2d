# SPDX-License-Identifier: GPL-3.0-or-later
"""What the GUI test drivers watch in the running Blender: the engine's viewport draws
(ViewportProbe), the camera frame in region pixels (CameraFrame, fit_camera_frame) and the
texts of the panels Blender draws (PanelRecorder, through ``UILayout.introspect()``).

They wrap Python methods of the registered classes (harness.wrap), which Blender looks up
at every call, so nothing in the add-on is changed for the tests.
"""
from __future__ import annotations

import importlib
import math
import time

import bpy
from bpy_extras.view3d_utils import location_3d_to_region_2d
from mathutils import Vector

from harness import Wait, engine_class, wrap


# -- the viewport ----------------------------------------------------------------------------

class ViewportProbe:
    """What our engine drew at each view_draw: the frame on top (its quality, size, samples
    and render time), whether the viewport had converged, and the status text the engine
    shows for it (viewport.status_text: Cycles' "Sample N/M"); and what each view_update
    was given (how many depsgraph updates, and how the session synced)."""

    def __init__(self):
        self.draws = []
        self.syncs = []
        cls = engine_class()
        self._viewport = importlib.import_module(cls.__module__.rpartition(".")[0]
                                                 + ".viewport")
        wrap(cls, "view_draw", self._record)
        wrap(cls, "view_update", self._record_sync)

    def _record(self, engine, _out, context, depsgraph):
        session = getattr(engine.__dict__.get("_rendered_viewport"), "session", None)
        frame = getattr(session, "latest", None)
        entry = {"t": time.monotonic(), "frame": None, "engine": engine.as_pointer(),
                 "error": getattr(session, "error", None)}
        if frame is not None:
            h, w = frame.pixels.shape[:2]
            entry.update(frame=id(frame), quality=frame.quality, seconds=frame.seconds,
                         size=[w, h], samples=frame.samples, total=frame.total,
                         rect=list(frame.rect), layers=len(session.layers),
                         converged=session.converged,
                         status=self._viewport.status_text(session))
        self.draws.append(entry)

    def _record_sync(self, engine, _out, context, depsgraph):
        session = getattr(engine.__dict__.get("_rendered_viewport"), "session", None)
        self.syncs.append({"t": time.monotonic(), "engine": engine.as_pointer(),
                           "updates": len(depsgraph.updates),
                           "sync": getattr(session, "last_sync", None),
                           "version": getattr(session, "version", None)})

    @property
    def last(self):
        return self.draws[-1] if self.draws else {}

    def since(self, t):
        return [d for d in self.draws if d["t"] >= t]

    def frames_since(self, t):
        """The distinct frames drawn since t, in order (one entry each)."""
        seen, out = set(), []
        for d in self.since(t):
            if d["frame"] is not None and d["frame"] not in seen:
                seen.add(d["frame"])
                out.append(d)
        return out


class CameraFrame:
    """The camera's frame in a 3D viewport's region pixels (x0, y0, x1, y1; y up), measured
    in a POST_PIXEL draw handler, where the region's matrices are current. Python draw
    handlers are not called while the viewport's overlays are hidden."""

    def __init__(self, view3d):
        self.area = view3d
        self.draws = 0
        self.rect = None
        self.matrix = None  # the region's perspective matrix at the last draw
        self.size = None
        self._handle = bpy.types.SpaceView3D.draw_handler_add(self._draw, (), 'WINDOW',
                                                              'POST_PIXEL')

    def _draw(self):
        ctx = bpy.context
        if ctx.area != self.area:
            return
        scene, reg, rv3d = ctx.scene, ctx.region, ctx.region_data
        cam = scene.camera
        pts = [location_3d_to_region_2d(reg, rv3d, cam.matrix_world @ v)
               for v in cam.data.view_frame(scene=scene)]
        xs, ys = [p.x for p in pts], [p.y for p in pts]
        self.rect = (min(xs), min(ys), max(xs), max(ys))
        self.matrix = rv3d.perspective_matrix.copy()
        self.size = (reg.width, reg.height)
        self.draws += 1

    def project(self, points):
        """Region pixels of world points with the matrices of the last draw."""
        w, h = self.size
        out = []
        for p in points:
            v = self.matrix @ Vector((*p, 1.0))
            out.append(((v.x / v.w + 1.0) * 0.5 * w, (v.y / v.w + 1.0) * 0.5 * h))
        return out

    def redrawn(self, after):
        """A Wait predicate: a draw happened after draw count ``after``."""
        return lambda: self.draws > after

    def remove(self):
        bpy.types.SpaceView3D.draw_handler_remove(self._handle, 'WINDOW')


def _zoom_factor(zoom):
    """Blender's camera-view zoom as a scale of the frame (BKE_screen_view3d_zoom_to_fac)."""
    return (math.sqrt(2.0) + zoom / 50.0) ** 2 / 4.0


def _zoom_for(factor):
    return 50.0 * (2.0 * math.sqrt(factor) - math.sqrt(2.0))


def fit_camera_frame(harness, view3d, frame, width, left, bottom, tol=0.002):
    """Set the viewport's camera zoom and offset so that the camera frame spans region
    pixels [left, left + width) horizontally with its bottom at ``bottom``: whole pixels,
    so the viewport's pixels line up with an F12 render at the frame's size. The frame's
    size is proportional to the zoom factor and its position linear in the offset, so a
    few redraws do (each is slow on llvmpipe)."""
    rv3d = view3d.spaces.active.region_3d

    def measure():
        n = frame.draws
        view3d.tag_redraw()
        yield Wait("a redraw of the camera frame", frame.redrawn(n), 30)
        x0, y0, x1, _y1 = frame.rect
        return x1 - x0, x0, y0

    w, x, y = yield from measure()
    for _ in range(4):
        if abs(w - width) < tol:
            break
        rv3d.view_camera_zoom = _zoom_for(_zoom_factor(rv3d.view_camera_zoom) * width / w)
        w, x, y = yield from measure()
    off, step = list(rv3d.view_camera_offset), 0.01
    rv3d.view_camera_offset = (off[0] + step, off[1] + step)
    _, x2, y2 = yield from measure()
    sx, sy = (x2 - x) / step, (y2 - y) / step  # pixels per unit of offset
    if abs(sx) < 1e-3 or abs(sy) < 1e-3:
        raise RuntimeError("the camera frame does not follow the view offset")
    for _ in range(3):
        if abs(x2 - left) < tol and abs(y2 - bottom) < tol:
            break
        cur = list(rv3d.view_camera_offset)
        rv3d.view_camera_offset = (cur[0] + (left - x2) / sx, cur[1] + (bottom - y2) / sy)
        _, x2, y2 = yield from measure()
    x0, y0, x1, y1 = frame.rect
    if max(abs(x1 - x0 - width), abs(x0 - left), abs(y0 - bottom)) > 0.01:
        raise RuntimeError(f"could not fit the camera frame: {frame.rect}")
    harness.log(f"camera frame at {tuple(round(v, 3) for v in frame.rect)} "
                f"(zoom {rv3d.view_camera_zoom:.4f})")


# -- the UI's own layouts --------------------------------------------------------------------

def layout_strings(layout):
    """Every text a drawn layout shows (labels, button texts), from UILayout.introspect."""
    out = []

    def walk(items):
        for item in items:
            if isinstance(item, dict):
                if item.get("draw_string"):
                    out.append(item["draw_string"])
                walk(item.get("items", ()))
    walk(layout.introspect())
    return out


class PanelRecorder:
    """Records, for the given Panel classes, every draw() Blender makes (the layout's
    strings) and every poll() that returned True."""

    def __init__(self, panels):
        self.drawn, self.polled = {}, set()
        for cls in panels:
            name = cls.__name__
            if "draw" in cls.__dict__:
                wrap(cls, "draw", lambda p, _o, _c, n=name: self.drawn.__setitem__(
                    n, layout_strings(p.layout)))
            if hasattr(getattr(cls, "poll", None), "__func__"):  # often from a mixin
                self._wrap_poll(cls)

    def _wrap_poll(self, cls):
        inner = cls.poll.__func__
        polled = self.polled

        def poll(klass, context):
            ok = inner(klass, context)
            if ok:
                polled.add(klass.__name__)
            return ok
        cls.poll = classmethod(poll)

    def clear(self):
        self.drawn.clear()
        self.polled.clear()


def properties_panels():
    return [c for c in bpy.types.Panel.__subclasses__()
            if getattr(c, "bl_space_type", None) == 'PROPERTIES']
