# SPDX-License-Identifier: GPL-3.0-or-later
"""One Rendered viewport's scene and frames, with no ``gpu`` calls (so all of it runs and is
tested in background mode): the scene sync, the jobs on the GL thread, and the accumulation
that ends on the F12 frame.

- ``sync(depsgraph)`` keeps a core Scene. When the depsgraph's updates are all transforms,
  visibility, light, material and world parameters of plain objects, it patches only what
  changed (extract.update_scene); anything else walks the depsgraph again, and the shared
  scene_cache hands back every mesh whose evaluated data did not change. A sync whose scene
  equals the one shown (F12 and a new window call view_update with no updates; selecting
  an object changes nothing we draw) keeps the frames.
- ``update(view, final, first)`` returns the newest frames and starts at most one job, in
  this order for a view and scene it has not drawn yet:
  1. the *first* frame, cheap (``first`` settings, drawn stretched over the region);
  2. the passes of ``final`` (the render settings): each gathers a share of the samples
     (Settings.sample_pass, shares 1/8, 1/8, 1/4, 1/2), and their weighted mean is shown;
     after the last it is the frame F12 computes, at the view's target (the camera frame
     in camera view, the whole region otherwise);
  3. in camera view, the region around the camera frame once, with all the samples (F12's
     settings at the region's size; a share of them left the bounce there blotchy).
  A job made stale by navigation or an edit stops at its next stage boundary (first frames
  finish, or continuous navigation would never show one). When a job ends, its frame is
  taken and the next job of the same request starts on the GL thread, and ``redraw()``
  (the engine's tag_redraw) asks Blender for a draw.
"""
from __future__ import annotations

import dataclasses
import itertools
import threading
import time
from dataclasses import dataclass

import numpy as np

from ..render.errors import RenderCancelled
from ..render.scene import Settings
from . import extract, gl_thread, scene_cache
from .errors import describe_error

FIRST, PASS, SURROUND = "first", "pass", "surround"  # Frame.quality
MIN_PASS_SAMPLES = 25  # the first pass's share of the samples is at least this many ...
MAX_PASS_LEVELS = 3  # ... and at most halved this many times (1/8)
_users = itertools.count()


def sample_passes(settings: Settings) -> list:
    """The accumulation's passes, (residue, modulus) each: for 400 samples (0, 8), (4, 8),
    (2, 4), (1, 2), whose samples add up to 1/8, 1/4, 1/2 and all of them, each sum a
    sub-lattice of the whole sample set. No bounce: one pass."""
    levels = 0
    if settings.indirect_strength != 0.0:
        while levels < MAX_PASS_LEVELS and settings.samples >> (levels + 1) >= MIN_PASS_SAMPLES:
            levels += 1
    modulus = 1 << levels
    passes = [(0, modulus)]
    while modulus > 1:
        passes.append((modulus // 2, modulus))
        modulus //= 2
    return passes


@dataclass
class Frame:
    """A finished viewport image and where it goes in the region."""

    want: tuple  # (scene version, view key, settings) it was rendered for
    quality: str  # FIRST, PASS (the accumulation's mean so far) or SURROUND
    pixels: np.ndarray  # (H, W, 4) float32 scene-linear RGBA, rows bottom-up
    seconds: float  # wall time on the GL thread (of the last pass, for PASS)
    timings: dict
    warnings: list
    rect: tuple  # (x0, y0, x1, y1) in the pixels of a region of ``region`` size
    region: tuple  # (width, height) of the region it was made for
    samples: int = 0  # samples per gathered pixel in it (Cycles' "Sample N/M": N) ...
    total: int = 0  # ... of the render settings' (M)


@dataclass
class _Job:
    want: tuple
    quality: str
    future: object
    stop: threading.Event
    settings: Settings
    placement: dict  # Frame's rect, region and total
    passes: list  # the accumulation's, once the FIRST frame is in
    ended: threading.Event = dataclasses.field(default_factory=threading.Event)


@dataclass
class _Accumulation:
    """The passes done for one want: their weighted sum, shown as its mean."""

    want: tuple
    passes: list
    done: int = 0
    total: np.ndarray | None = None
    weight: float = 0.0


def _default_submit(fn):
    return gl_thread.run_on_gl_thread(lambda: fn(gl_thread.get_renderer()))


class ViewportSession:
    """Scene sync and progressive rendering for one viewport (no ``gpu`` calls)."""

    def __init__(self, cache=None, submit=None, redraw=None):
        self.cache = cache if cache is not None else scene_cache.shared()
        self.user = f"viewport-{next(_users)}"
        self.scene = None  # core Scene without a camera; replaced, never edited
        self.stats = None
        self.version = 0  # bumped whenever self.scene changes what is drawn
        self.last_sync = None  # 'full', 'incremental' or 'unchanged', for tests and stats
        self.last_pass = None  # the scene_cache pass of the last full sync (its index too)
        self._submit = submit or _default_submit  # fn(fn(renderer)) -> Future, GL thread
        self._redraw = redraw
        # Reentrant: a job that has ended by the time its done-callback is added runs the
        # callback at once, on the thread that holds the lock.
        self._lock = threading.RLock()
        self._job = None
        self._base = None  # Frame under everything: FIRST or SURROUND, the whole region
        self._top = None  # Frame of the accumulation (PASS), at the view's target
        self._accumulation = None
        self._surrounded = None  # the want whose SURROUND frame is in
        self._failed = None  # (want, message) of a job that raised
        self._request = None  # update()'s last (want, view, final, first)
        self._closed = False

    # -- scene sync (main thread) -----------------------------------------------------------
    def sync(self, depsgraph) -> str:
        """Bring the scene up to date with ``depsgraph``; returns how ('full',
        'incremental', or 'unchanged' when the result draws as the scene before)."""
        patched = None
        if self.scene is not None:
            updates = list(depsgraph.updates)
            if updates:
                patched = extract.update_scene(self.scene, self.last_pass.index, updates,
                                               depsgraph, self.last_pass)
        if patched is not None:
            scene, mode = patched, 'incremental'
        else:
            # No updates at all (F12, a new window, perhaps an undo) walk again too: an
            # empty list does not prove that nothing changed.
            cache_pass = self.cache.begin(self.user)
            scene, self.stats = extract.extract_scene(depsgraph, None, 1, 1, cache=cache_pass)
            self.last_pass, mode = cache_pass, 'full'
        if self.scene is not None and same_scene(scene, self.scene):
            mode = 'unchanged'  # the frames of self.version still show it
        else:
            self.version += 1
        self.scene = scene
        self.last_sync = mode
        return mode

    # -- rendering --------------------------------------------------------------------------
    def render(self, camera, settings: Settings, should_stop=None):
        """Render self.scene from ``camera`` on the GL thread and wait: the core's
        RenderResult. For tests and benchmarks; the viewport itself uses update()."""
        scene = self._scene_for(camera)
        return self._submit(lambda renderer: renderer.render(scene, settings,
                                                             should_stop=should_stop)
                            ).result()

    def _scene_for(self, camera):
        if self.scene is None:
            raise RuntimeError("ViewportSession.sync() has not run")
        return dataclasses.replace(self.scene, camera=camera)

    def update(self, view, final: Settings, first: Settings):
        """The frames to draw, bottom first (``layers``), after starting the next job when
        none runs. ``final`` are the render settings (F12's), ``first`` those of the first
        frame after a change; both at any resolution (each job sets its own)."""
        want = (self.version, view.key, dataclasses.astuple(final), dataclasses.astuple(first))
        with self._lock:
            self._request = (want, view, final, first)
            job = self._job
            if job is not None and job.future.done():
                self._collect(job)
                job = self._job = None
            if job is not None:
                if job.want != want and job.quality != FIRST:
                    job.stop.set()  # stale: it stops at its next stage
            else:
                self._advance()
            return self.layers

    def _advance(self):
        """Start the next job for the last request, unless it failed for that very input
        (then wait for a change). Under the lock, with no job running."""
        want = self._request[0]
        if not self._closed and (self._failed is None or self._failed[0] != want):
            self._start_next(*self._request)

    @property
    def layers(self) -> list:
        """The frames on screen, bottom first: the whole region's, then the accumulation's
        (dropped when a first frame of another view or scene comes in)."""
        return [f for f in (self._base, self._top) if f is not None]

    @property
    def latest(self):
        """The frame on top, whose progress the status shows; None before the first."""
        layers = self.layers
        return layers[-1] if layers else None

    @property
    def converged(self) -> bool:
        """Every pass and the surround are in for the newest frames, and no job runs."""
        acc = self._accumulation
        return (self._job is None and acc is not None and acc.done == len(acc.passes)
                and self._top is not None and self._top.want == acc.want
                and (self._top.rect == (0, 0, *self._top.region)
                     or self._surrounded == acc.want))

    @property
    def error(self):
        """The message of the last failed job, or None."""
        return self._failed[1] if self._failed else None

    @property
    def busy(self) -> bool:
        """A job was started and its frame not yet taken (a redraw is coming)."""
        return self._job is not None

    def _start_next(self, want, view, final, first):
        region = (0, 0, view.width, view.height)
        acc = self._accumulation
        if self._base is None or self._base.want != want:
            settings = dataclasses.replace(first, resolution=_half(view.width, view.height))
            self._start(want, FIRST, view.camera, settings, region, view, final)
        elif acc.done < len(acc.passes):
            rect = view.target
            settings = dataclasses.replace(final, resolution=(rect[2] - rect[0],
                                                              rect[3] - rect[1]),
                                           sample_pass=acc.passes[acc.done])
            self._start(want, PASS, view.target_camera(), settings, rect, view, final)
        elif view.target != region and self._surrounded != want:
            # All the samples, as F12 at the region's size: the first pass's share alone
            # (1/8) left the surround's bounce in streaks and blotches (the sample sets'
            # low-frequency noise: ceiling structure 0.069 -> 0.009, out/viewport/surround.py).
            settings = dataclasses.replace(final, resolution=(view.width, view.height),
                                           sample_pass=(0, 1))
            self._start(want, SURROUND, view.camera, settings, region, view, final)

    def _start(self, want, quality, camera, settings, rect, view, final):
        scene = self._scene_for(camera)
        stop = threading.Event()

        def run(renderer):
            start = time.perf_counter()
            result = renderer.render(scene, settings, should_stop=stop.is_set)
            return result, time.perf_counter() - start

        placement = dict(rect=rect, region=(view.width, view.height), total=final.samples)
        job = _Job(want, quality, self._submit(run), stop, settings, placement,
                   sample_passes(final))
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
        gathered = job.settings.samples // job.settings.sample_pass[1]  # this job's share
        frame = Frame(job.want, job.quality, res.passes["Combined"], seconds, res.timings,
                      res.warnings, samples=gathered, **job.placement)
        if job.quality == FIRST:
            self._base, self._top = frame, None
            self._accumulation = _Accumulation(job.want, job.passes)
        elif job.quality == SURROUND:
            self._base, self._surrounded = frame, job.want
        elif job.want == self._accumulation.want:
            self._top = self._accumulate(frame, job.settings.sample_pass)

    def _accumulate(self, frame, sample_pass):
        """The accumulation with this pass added: a Frame of the weighted mean so far."""
        acc = self._accumulation
        share = 1.0 / sample_pass[1]
        pixels = frame.pixels.astype(np.float64) * share
        acc.total = pixels if acc.total is None else acc.total + pixels
        acc.weight += share
        acc.done += 1
        mean = (acc.total / acc.weight).astype(np.float32)
        return dataclasses.replace(frame, pixels=mean,
                                   samples=round(frame.total * acc.weight))

    def _job_done(self, job):  # on the GL thread
        """Take the frame and start the next job of the same request at once (a redraw on
        a loaded machine comes a good part of a second later), then ask for the redraw."""
        redraw = self._redraw
        try:
            with self._lock:
                if self._job is job:  # else update() took it already
                    self._collect(job)
                    self._job = None
                    if self._request[0] == job.want:
                        self._advance()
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


def _half(width, height) -> tuple:
    """The first frame's size: half the region from 256x256 up (as Cycles' viewport starts
    coarse), drawn stretched: every full-screen pass costs per pixel."""
    scale = 2 if width * height >= 256 * 256 else 1
    return -(-width // scale), -(-height // scale)


def same_scene(a, b) -> bool:
    """Whether two core scenes draw alike: the same values, meshes and images compared by
    identity first (the scene cache hands back the very objects it kept)."""
    if a is b:
        return True
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b)
    if dataclasses.is_dataclass(a):
        return all(same_scene(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a))
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same_scene(x, y) for x, y in zip(a, b))
    return bool(a == b)
