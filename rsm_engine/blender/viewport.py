# SPDX-License-Identifier: GPL-3.0-or-later
"""Rendered shading in the 3D viewport: sync, view, progressive jobs and the drawing.

Blender calls ``view_update`` (main thread) after each depsgraph change and ``view_draw``
(main thread) for every redraw, navigation included. The engine hands both to its
``RenderedViewport``, which keeps:

- a ``ViewportSession``: the scene and the jobs, with no ``gpu`` calls, so all of it runs
  and is tested in background mode.
  - ``sync(depsgraph)`` keeps a core Scene. When the depsgraph's updates are all
    transforms, visibility, light, material and world parameters of plain objects, it
    patches only what changed (extract.update_scene); anything else (geometry, objects
    added or removed, instancers, settings) walks the depsgraph again, and the shared
    scene_cache hands back every mesh whose evaluated data did not change, so only the
    changed mesh is extracted and uploaded.
  - ``update(view, settings)`` returns the newest finished image and starts at most one
    job on the GL thread (gl_thread.py): a low-cost frame (fewer samples, a coarser
    indirect grid) for a view or scene it has not drawn yet, then the full viewport
    settings once that is shown and nothing changed. A job made stale by navigation stops
    at its next stage boundary. When a job ends, ``redraw()`` (the engine's tag_redraw)
    asks Blender for another draw.
- a ``FrameTexture``, which draws the newest frame through Blender's display transform
  (the only ``gpu`` calls, unavailable in background mode).
"""
from __future__ import annotations

import dataclasses
import itertools
import threading
import time
import traceback
import weakref
from dataclasses import dataclass

import numpy as np

from ..render.errors import RenderCancelled
from ..render.scene import Camera, Settings
from . import extract, gl_thread, properties, scene_cache
from .errors import USER_ERRORS, ExtractError, describe_error

LOW, FULL = "interactive", "refined"
_users = itertools.count()


@dataclass
class View:
    """The viewport's camera at its pixel size."""

    width: int
    height: int
    camera: Camera
    mode: str = 'PERSP'  # region_data.view_perspective: PERSP, ORTHO or CAMERA

    @property
    def key(self) -> bytes:
        camera = self.camera
        return (np.asarray(camera.view_matrix, np.float64).tobytes()
                + np.asarray(camera.projection_matrix, np.float64).tobytes()
                + f"{self.width}x{self.height}".encode())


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
    if mode == 'CAMERA':
        cam = getattr(space_data, "camera", None) or (scene.camera if scene else None)
        if cam is not None and cam.type == 'CAMERA':
            clip = (float(cam.data.clip_start), float(cam.data.clip_end))
    if not (np.isfinite(view).all() and np.isfinite(proj).all()) \
            or abs(np.linalg.det(view[:3, :3])) < 1e-9:
        raise ExtractError("The 3D viewport's view is degenerate (NaN or zero "
                           "scale); reset it with View > Frame All")
    return View(width, height, Camera(view_matrix=view, projection_matrix=proj,
                                      clip_start=clip[0], clip_end=clip[1]), mode)


def viewport_settings(scene, width, height) -> Settings:
    """The refined viewport frame: the scene's settings with its viewport variants. Only
    Combined is drawn, so only Combined is read back and no debug view is made."""
    settings = properties.to_settings(scene.rsm_vsm, scene.render, width, height, viewport=True)
    settings.passes = ("Combined",)
    settings.debug_rsm = settings.debug_shadow_depth = False
    return settings


def low_cost(settings: Settings) -> Settings:
    """The first frame shown while navigating: a quarter of the samples (at most 32), an
    indirect grid twice as coarse on screen, no supersampling and one sample a pixel
    (film_samples 1, unfiltered), and from 256x256 up half the resolution (as Cycles'
    viewport starts coarse), drawn stretched over the region: every full-screen pass
    costs per pixel. Shadows keep their maps, so only sharpness and the
    noise of the bounce change when the frame refines."""
    width, height = settings.resolution
    scale = 2 if width * height >= 256 * 256 else 1
    return dataclasses.replace(
        settings, resolution=(-(-width // scale), -(-height // scale)),
        samples=max(1, min(32, settings.samples // 4)),
        indirect_downscale=min(16, max(2, settings.indirect_downscale * 2 // scale)),
        antialiasing=1, film_samples=1)


@dataclass
class Frame:
    """A finished viewport image."""

    want: tuple  # (scene version, view key, settings) it was rendered for
    quality: str  # LOW or FULL
    pixels: np.ndarray  # (H, W, 4) float32 scene-linear RGBA, rows bottom-up
    seconds: float  # wall time on the GL thread
    timings: dict
    warnings: list


@dataclass
class _Job:
    want: tuple
    quality: str
    future: object
    stop: threading.Event
    ended: threading.Event = dataclasses.field(default_factory=threading.Event)


def _default_submit(fn):
    return gl_thread.run_on_gl_thread(lambda: fn(gl_thread.get_renderer()))


class ViewportSession:
    """Scene sync and progressive rendering for one viewport (no ``gpu`` calls)."""

    def __init__(self, cache=None, submit=None, redraw=None):
        self.cache = cache if cache is not None else scene_cache.shared()
        self.user = f"viewport-{next(_users)}"
        self.scene = None  # core Scene without a camera; replaced, never edited
        self.stats = None
        self.version = 0  # bumped whenever self.scene changes
        self.last_sync = None  # 'full' or 'incremental', for tests and stats
        self.last_pass = None  # the scene_cache pass of the last full sync (its index too)
        self._submit = submit or _default_submit  # fn(fn(renderer)) -> Future, GL thread
        self._redraw = redraw
        self._lock = threading.Lock()
        self._job = None
        self._latest = None  # newest Frame
        self._failed = None  # (want, message) of a job that raised
        self._closed = False

    # -- scene sync (main thread) -----------------------------------------------------------
    def sync(self, depsgraph) -> str:
        """Bring the scene up to date with ``depsgraph``; returns how ('full' or
        'incremental')."""
        patched = None
        if self.scene is not None:
            updates = list(depsgraph.updates)
            if updates:
                patched = extract.update_scene(self.scene, self.last_pass.index, updates,
                                               depsgraph, self.last_pass)
        if patched is not None:
            self.scene, mode = patched, 'incremental'
        else:
            cache_pass = self.cache.begin(self.user)
            self.scene, self.stats = extract.extract_scene(depsgraph, None, 1, 1,
                                                           cache=cache_pass)
            self.last_pass, mode = cache_pass, 'full'
        self.version += 1
        self.last_sync = mode
        return mode

    # -- rendering --------------------------------------------------------------------------
    def render(self, view: View, settings: Settings, should_stop=None):
        """Render self.scene from ``view`` on the GL thread and wait: the core's
        RenderResult. For tests and benchmarks; the viewport itself uses update()."""
        scene = self._scene_for(view)
        return self._submit(lambda renderer: renderer.render(scene, settings,
                                                             should_stop=should_stop)
                            ).result()

    def _scene_for(self, view):
        if self.scene is None:
            raise RuntimeError("ViewportSession.sync() has not run")
        return dataclasses.replace(self.scene, camera=view.camera)

    def update(self, view: View, settings: Settings):
        """The newest finished Frame (None before the first), starting the next job when
        none runs: low-cost for something new, refined once the low-cost one is in."""
        settings = dataclasses.replace(settings, resolution=(view.width, view.height))
        want = (self.version, view.key, dataclasses.astuple(settings))
        with self._lock:
            job = self._job
            if job is not None and job.future.done():
                self._collect(job)
                job = self._job = None
            if job is not None:
                if job.want != want and job.quality == FULL:
                    # Stale: it stops at its next stage. Low-cost frames are left to finish,
                    # or continuous navigation would never show one.
                    job.stop.set()
                return self._latest
            latest = self._latest
            if self._failed is not None and self._failed[0] == want:
                return latest  # it failed for this very input: wait for a change
            if latest is None or latest.want != want:
                quality = LOW
            elif latest.quality == LOW:
                quality = FULL
            else:
                return latest  # up to date
            self._start(want, view, settings, quality)
            return latest

    @property
    def error(self):
        """The message of the last failed job, or None."""
        return self._failed[1] if self._failed else None

    @property
    def busy(self) -> bool:
        """A job was started and its frame not yet taken (a redraw is coming)."""
        return self._job is not None

    def _start(self, want, view, settings, quality):
        scene = self._scene_for(view)
        frame_settings = settings if quality == FULL else low_cost(settings)
        stop = threading.Event()

        def run(renderer):
            start = time.perf_counter()
            result = renderer.render(scene, frame_settings, should_stop=stop.is_set)
            return result, time.perf_counter() - start

        job = _Job(want, quality, self._submit(run), stop)
        self._job = job
        job.future.add_done_callback(lambda _f: self._job_done(job))

    def _collect(self, job):
        try:
            res, seconds = job.future.result()
        except RenderCancelled:
            return
        except Exception as e:  # shown in the viewport; retried when the input changes
            self._failed = (job.want, describe_error(e))
            return
        self._failed = None
        self._latest = Frame(job.want, job.quality, res.passes["Combined"], seconds,
                             res.timings, res.warnings)

    def _job_done(self, job):  # on the GL thread
        redraw = self._redraw
        try:
            if redraw is not None and not self._closed:
                redraw()
        except ReferenceError:  # the engine went away
            pass
        finally:
            job.ended.set()

    def wait(self, timeout=None):
        """Block until the running job (if any) ended and asked for its redraw; for tests
        and benchmarks."""
        job = self._job
        if job is not None:
            job.ended.wait(timeout)

    def free(self):
        """The viewport closed: stop the job and let go of this viewport's meshes."""
        self._closed = True
        job = self._job
        if job is not None:
            job.stop.set()
        self.cache.forget(self.user)
        self.scene = None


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
        frame = session.update(view, viewport_settings(scene, view.width, view.height))
        if session.error:
            engine.update_stats("", session.error)
        elif frame is not None:
            state = "" if frame.quality == FULL and not session.busy else " ..."
            engine.update_stats("", f"RSM + VSM | {frame.pixels.shape[1]}x"
                                    f"{frame.pixels.shape[0]} in {frame.seconds:.2f}s{state}")
        if frame is not None:
            self.texture.draw(engine, scene, frame, region.width, region.height)


class FrameTexture:
    """A Frame drawn over the viewport region: float result -> RGBA16F texture -> Blender's
    display transform, as for the final render. Python's GPUTexture has no upload method, so
    a texture is made per new frame and reused for every redraw of it (overlays, gizmos); a
    frame of an older size is stretched over the region until the new one is in."""

    def __init__(self):
        self.frame = None  # the Frame in self.texture
        self.texture = None

    def draw(self, engine, scene, frame, width, height):
        import gpu
        from gpu_extras.presets import draw_texture_2d

        if self.frame is not frame:
            rows, columns = frame.pixels.shape[:2]
            data = gpu.types.Buffer('FLOAT', rows * columns * 4, frame.pixels.reshape(-1))
            self.texture = gpu.types.GPUTexture((columns, rows), format='RGBA16F', data=data)
            self.frame = frame
        gpu.state.blend_set('ALPHA_PREMULT')
        engine.bind_display_space_shader(scene)
        draw_texture_2d(self.texture, (0, 0), width, height)
        engine.unbind_display_space_shader()
        gpu.state.blend_set('NONE')
