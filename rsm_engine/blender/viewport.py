# SPDX-License-Identifier: GPL-3.0-or-later
"""Rendered shading in the 3D viewport: the view, the settings of its frames, and what the
engine keeps for it.

Blender calls ``view_update`` (main thread) after each depsgraph change and ``view_draw``
(main thread) for every redraw, navigation included. The engine hands both to its
``RenderedViewport``, which keeps:

- a ``ViewportSession`` (viewport_session.py): the scene, the jobs and the accumulation,
  with no ``gpu`` calls;
- a ``FrameTexture``, which draws the session's frames through Blender's display transform
  (the only ``gpu`` calls, unavailable in background mode).

While the view is still the frames refine up to the render settings (F12's samples,
downscale and anti-aliasing). In camera view the accumulation renders the camera frame on
its own, at its pixel size with the camera's projection, so its last step is the frame F12
computes at that size: the indirect grid and the sample pattern start at the frame's
corner as in F12, not at the region's.
"""
from __future__ import annotations

import dataclasses
import traceback
import weakref
from dataclasses import dataclass

import numpy as np

from ..render.scene import Camera, Settings
from . import properties
from .errors import USER_ERRORS, ExtractError, describe_error
from .objects import crop_matrix
from .viewport_session import ViewportSession


@dataclass
class View:
    """The viewport's camera at its pixel size, and the part of it the accumulation
    renders (``target``: the camera frame in camera view, else the whole region)."""

    width: int
    height: int
    camera: Camera
    mode: str = 'PERSP'  # region_data.view_perspective: PERSP, ORTHO or CAMERA
    rect: tuple | None = None  # the camera frame (x0, y0, x1, y1) in region pixels, y up

    @property
    def key(self) -> bytes:
        camera = self.camera
        return (np.asarray(camera.view_matrix, np.float64).tobytes()
                + np.asarray(camera.projection_matrix, np.float64).tobytes()
                + f"{self.width}x{self.height} {self.rect}".encode())

    @property
    def target(self) -> tuple:
        return self.rect if self.rect is not None else (0, 0, self.width, self.height)

    def target_camera(self) -> Camera:
        """The camera of the target's pixels alone (a sub-frustum of the region's)."""
        if self.rect is None:
            return self.camera
        proj = crop_matrix(self.rect, self.width, self.height) @ self.camera.projection_matrix
        return dataclasses.replace(self.camera, projection_matrix=proj)


def view_from_region(region_data, space_data, width, height, scene=None) -> View:
    """The View of a 3D viewport region (``context.region_data`` / ``context.space_data``).

    Blender's own view and window matrices are used as they are, in all three modes: in
    camera view the window matrix already frames the camera's view (lens, sensor fit, shift)
    with the viewport's camera zoom and offset, at the region's size, so our image lines up
    with the passepartout and the overlays drawn over it."""
    width, height = int(width), int(height)
    if width < 1 or height < 1:
        raise ExtractError("The 3D viewport is too small to render")
    view = np.array(region_data.view_matrix, np.float64)
    proj = np.array(region_data.window_matrix, np.float64)
    mode = region_data.view_perspective
    clip = (float(space_data.clip_start), float(space_data.clip_end))
    cam = None
    if mode == 'CAMERA':
        cam = getattr(space_data, "camera", None) or (scene.camera if scene else None)
        if cam is not None and cam.type == 'CAMERA':
            clip = (float(cam.data.clip_start), float(cam.data.clip_end))
    if not (np.isfinite(view).all() and np.isfinite(proj).all()) \
            or abs(np.linalg.det(view[:3, :3])) < 1e-9:
        raise ExtractError("The 3D viewport's view is degenerate (NaN or zero "
                           "scale); reset it with View > Frame All")
    rect = None
    if cam is not None and cam.type == 'CAMERA' and scene is not None:
        rect = camera_frame_rect(cam, scene, proj @ view, width, height)
    return View(width, height, Camera(view_matrix=view, projection_matrix=proj,
                                      clip_start=clip[0], clip_end=clip[1]), mode, rect)


def camera_frame_rect(cam, scene, view_proj, width, height):
    """The camera frame (the passepartout's hole) in whole region pixels, cut to the region:
    (x0, y0, x1, y1), y up; None where it is the whole region or not in it."""
    corners = [np.array(cam.matrix_world) @ np.array((*c, 1.0))
               for c in cam.data.view_frame(scene=scene)]
    clip = np.array([view_proj @ c for c in corners])
    if np.any(clip[:, 3] <= 0.0):
        return None
    ndc = clip[:, :2] / clip[:, 3:4]
    xs, ys = (ndc[:, 0] + 1.0) * 0.5 * width, (ndc[:, 1] + 1.0) * 0.5 * height
    x0, x1 = (int(np.clip(np.round(v), 0, width)) for v in (xs.min(), xs.max()))
    y0, y1 = (int(np.clip(np.round(v), 0, height)) for v in (ys.min(), ys.max()))
    if x1 - x0 < 1 or y1 - y0 < 1 or (x0, y0, x1, y1) == (0, 0, width, height):
        return None
    return x0, y0, x1, y1


def final_settings(scene, width, height) -> Settings:
    """What the accumulation ends on: F12's settings (without the viewport variants). Only
    Combined is drawn, so only Combined is read back and no debug view is made."""
    settings = properties.to_settings(scene.rsm_vsm, scene.render, width, height)
    return _combined_only(settings)


def first_settings(scene, width, height) -> Settings:
    """The first frame after a change (navigating, editing): the viewport variants of the
    samples, the indirect downscale and the film's anti-aliasing samples (1 by default: one
    unfiltered sample a pixel), no supersampling; the session renders it at half the
    region's size from 256x256 up."""
    settings = properties.to_settings(scene.rsm_vsm, scene.render, width, height,
                                      viewport=True)
    settings.antialiasing = 1
    return _combined_only(settings)


def _combined_only(settings):
    settings.passes = ("Combined",)
    settings.debug_rsm = settings.debug_shadow_depth = False
    return settings


class RenderedViewport:
    """What the engine of one viewport keeps for Blender's view_update and view_draw (main
    thread): its session, the texture of the frame on screen and the message shown."""

    def __init__(self, engine):
        ref = weakref.ref(engine)  # no cycle: the engine is freed when Blender drops it

        def redraw():  # on the GL thread when a job ends: only sets a flag in Blender
            engine = ref()
            if engine is not None:
                engine.tag_redraw()

        self.session = ViewportSession(redraw=redraw)
        self.texture = FrameTexture()
        self.error = None  # the message shown last

    def view_update(self, engine, depsgraph):
        try:
            self.session.sync(depsgraph)
        except Exception as e:
            self._failed(engine, e)

    def view_draw(self, engine, context, depsgraph):
        try:
            self._draw(engine, context, depsgraph)
        except Exception as e:
            self._failed(engine, e)

    def free(self):
        self.session.free()

    def _failed(self, engine, e):
        message = describe_error(e)
        if not isinstance(e, USER_ERRORS) and self.error != message:
            traceback.print_exc()  # once, not at every redraw
        self.error = message
        engine.update_stats("", message)  # shown in the viewport's corner

    def _draw(self, engine, context, depsgraph):
        session = self.session
        if session.scene is None:
            session.sync(depsgraph)
        scene = depsgraph.scene
        region = context.region
        view = view_from_region(context.region_data, context.space_data, region.width,
                                region.height, scene)
        layers = session.update(view, final_settings(scene, view.width, view.height),
                                first_settings(scene, view.width, view.height))
        text = status_text(session)
        if text is not None:
            engine.update_stats("", text)
        if layers:
            self.texture.draw(engine, scene, layers, region.width, region.height)


def status_text(session):
    """What the viewport's corner shows (engine.update_stats): Cycles' "Sample N/M", N the
    samples in the frame on top and M the render settings'; or the last error."""
    if session.error:
        return session.error
    top = session.latest
    return None if top is None else f"Sample {top.samples}/{top.total}"


class FrameTexture:
    """The session's frames drawn over the viewport region, bottom first: float result ->
    RGBA16F texture -> Blender's display transform, as for the final render. Each frame
    goes to its rectangle, scaled when the region's size changed since it was made (an older
    frame is stretched until the new one is in). Python's GPUTexture has no upload method,
    so a texture is made per new frame and reused for every redraw of it (overlays,
    gizmos)."""

    def __init__(self):
        self.textures = {}  # id(Frame) -> (Frame, GPUTexture) of the frames on screen

    def draw(self, engine, scene, frames, width, height):
        import gpu
        from gpu_extras.presets import draw_texture_2d

        textures = {}
        for frame in frames:
            kept = self.textures.get(id(frame))
            if kept is None or kept[0] is not frame:
                rows, columns = frame.pixels.shape[:2]
                data = gpu.types.Buffer('FLOAT', rows * columns * 4, frame.pixels.reshape(-1))
                kept = frame, gpu.types.GPUTexture((columns, rows), format='RGBA16F',
                                                   data=data)
            textures[id(frame)] = kept
        self.textures = textures
        gpu.state.blend_set('ALPHA_PREMULT')
        engine.bind_display_space_shader(scene)
        for frame in frames:
            x, y, w, h = placement(frame, width, height)
            draw_texture_2d(self.textures[id(frame)][1], (x, y), w, h)
        engine.unbind_display_space_shader()
        gpu.state.blend_set('NONE')


def placement(frame, width, height) -> tuple:
    """(x, y, width, height) of a frame in a region of width x height pixels."""
    sx, sy = width / frame.region[0], height / frame.region[1]
    x0, y0, x1, y1 = frame.rect
    return x0 * sx, y0 * sy, (x1 - x0) * sx, (y1 - y0) * sy
