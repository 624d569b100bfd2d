"""The Renderer: plain Scenes in, float32 passes out, on one GL context whose targets it
reuses from frame to frame; and one frame's fixed order of passes, timed per stage, with
progress and cancellation between stages.

Per frame (docs/architecture.md shows which data each pass hands to the next):
1. Geometry: upload what is new (geometry.py); Voxels: the casters' voxel grid for the
   bounce's occlusion, built again only when they moved (voxels.py).
2. G-buffer: what the camera sees (gbuffer.py).
3. Interpolation: the accumulators cleared; which pixels may take indirect light from the
   coarse grid, and the compact list of those that need a full gather (indirect.py).
4. Per light, reusing one set of targets: RSM + VSM moments from the light (2D or cube)
   and their blur (light_maps.py), direct light (direct.py), and the RSM gather on the
   grid and the listed pixels, or densely (indirect.py).
5. Denoise of the interleaved sample sets (indirect.py), composite into the passes, an
   optional supersampling resolve, and one float32 readback per pass (composite.py).
"""
from __future__ import annotations

import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import moderngl

from . import composite, direct, film_resolve, gl, indirect, sample_gather
from .edges import edge_list
from .emitter_views import PREFIX as EMITTER_PREFIX
from .emitter_views import render_emitter_views, uses_emitter_views
from .errors import RenderCancelled, RenderError
from .frame import (DEBUG_VIEWS, MAX_SAMPLES, PASS_NAMES, Device, Frame, Geometry,
                    clear_accumulators, plan_frame)
from .gbuffer import render_film_samples, render_gbuffer
from .geometry import GeometryCache
from .light_maps import (KEPT_PREFIX, blur_moments, kept_name, moments_bytes,
                         render_light_maps, shadow_map_edge)
from .light_views import uses_cube
from .map_readback import light_map_arrays
from .material_table import build_material_table
from .scene import Scene, Settings
from .targets import TargetPool
from .voxels import VoxelCache, VoxelError

__all__ = ["Renderer", "RenderResult", "MAX_SAMPLES", "MAX_SHADOW_MAP_SIZE", "PASS_NAMES"]

MAX_SHADOW_MAP_SIZE = 8192  # 8192^2 maps already take 3.6 GB; larger only wastes memory
MAX_KEPT_MOMENTS_BYTES = 1 << 30  # lights beyond: maps made again for the film's samples


@dataclass
class RenderResult:
    passes: dict = field(default_factory=dict)  # name -> float32 (H, W, C), rows bottom-up
    timings: dict = field(default_factory=dict)  # stage -> seconds
    warnings: list = field(default_factory=list)


class Renderer:
    """Renders Scenes. Holds one GL context and reuses its targets from frame to frame."""

    def __init__(self):
        self.ctx = None
        self.programs = None
        self.geometry = None
        self.targets = None
        self.voxels = VoxelCache()

    # -- context -------------------------------------------------------------------------
    def _context(self):
        """The context, made current on this thread: another Renderer may have made its
        own current since (it stays current afterwards, for hosts that use it directly)."""
        if self.ctx is None:
            self.ctx = gl.create_context()
            self.programs = gl.Programs(self.ctx)
            self.geometry = GeometryCache(self.ctx, self.programs)
            self.targets = TargetPool(self.ctx)
            self.ctx.enable_direct(0x884F)  # GL_TEXTURE_CUBE_MAP_SEAMLESS
        else:
            self.ctx.mglo.__enter__()
        return self.ctx

    @property
    def held_targets(self) -> dict:
        """Every target and cube map held, by name (tests and scripts/bench.py count them)."""
        return self.targets.resources if self.targets is not None else {}

    def gl_info(self) -> dict:
        info = self._context().info
        return {"renderer": info["GL_RENDERER"], "version": info["GL_VERSION"],
                "vendor": info["GL_VENDOR"], "max_texture_size": info["GL_MAX_TEXTURE_SIZE"]}

    def release(self):
        if self.ctx is None:
            return
        self._context()  # our objects live in our context
        self.voxels.release()
        self.geometry.release()
        self.targets.release()
        self.programs.release()
        self.ctx.release()
        self.ctx = None

    # -- the frame -----------------------------------------------------------------------
    def render(self, scene: Scene, settings: Settings, progress=None,
               should_stop=None) -> RenderResult:
        ctx = self._context()
        result = RenderResult()
        run = _FrameRun(self, scene, settings, result, progress, should_stop)
        try:
            run.run()
        except moderngl.Error as exc:
            raise RenderError(f"OpenGL error while rendering: {exc}") from exc
        finally:
            self.geometry.end_frame()
            ctx.disable(moderngl.BLEND | moderngl.DEPTH_TEST)
        return result

    def capture_light_maps(self, scene: Scene, settings: Settings, light_index: int = 0) -> dict:
        """One light's RSM and blurred VSM moments as numpy arrays, for tests and debugging:
        'position' (xyz + texel area), 'normal', 'flux' as the local samples read them
        (reduced to the bounce map size), the global samples' coarser 'far_position',
        'far_normal', 'far_flux', and 'moments' at the shadow map size; cube maps stack 6
        faces in GL order. Also 'view', the LightView."""
        self._context()
        run = _FrameRun(self, scene, settings, RenderResult(), None, None)
        try:
            frame, geometry = run.prepare()
            maps = render_light_maps(run.device, frame, geometry, scene.lights[light_index])
            maps = blur_moments(run.device, frame, maps)
            return dict(light_map_arrays(maps), view=maps.view)
        finally:
            self.geometry.end_frame()


class _FrameRun:
    """One render call: the passes in their fixed order, each inside a stage that checks
    for cancellation, reports progress and adds its time to the result's timings."""

    def __init__(self, renderer, scene, settings, result, progress, should_stop):
        self.device = Device(renderer.ctx, renderer.programs, renderer.targets,
                             renderer.geometry, renderer.voxels)
        self.scene = scene
        self.settings = settings
        self.result = result
        self.progress = progress
        self.should_stop = should_stop
        self._fraction = 0.0

    @contextmanager
    def stage(self, name, fraction):
        """A stage named ``name`` ("Direct: Spot (1/2)" adds to the timing "Direct"),
        after which the frame is ``fraction`` done."""
        if self.should_stop is not None and self.should_stop():
            raise RenderCancelled(name)
        if self.progress is not None:
            self.progress(name, self._fraction)
        start = time.perf_counter()
        yield
        self.device.ctx.finish()  # so the time is this stage's, not queued work
        key = name.split(":")[0]
        timings = self.result.timings
        timings[key] = timings.get(key, 0.0) + time.perf_counter() - start
        self._fraction = fraction

    def prepare(self) -> tuple:
        """The settings checked against this device, the geometry uploaded."""
        limit = int(self.device.ctx.info["GL_MAX_TEXTURE_SIZE"])
        frame = plan_frame(self.scene, self.settings, limit, MAX_SHADOW_MAP_SIZE,
                           self.result.warnings)
        with self.stage("Geometry", 0.05):
            geometry = Geometry.upload(self.device, self.scene)
            if frame.specular and geometry.batches:
                geometry = replace(geometry, materials=build_material_table(
                    self.device, frame, geometry))
        if geometry.bounds is None:
            frame = frame.without_lights()
        return frame, geometry

    def run(self):
        device = self.device
        frame, geometry = self.prepare()
        frame, voxels = self.voxels(frame, geometry)
        with self.stage("G-buffer", 0.1):
            gbuffer = render_gbuffer(device, frame, geometry)
        samples = None
        if frame.film is not None:
            with self.stage("Film samples", 0.12):
                samples = render_film_samples(device, frame, geometry, gbuffer)
        with self.stage("Interpolation", 0.13):
            accumulators = clear_accumulators(device, frame)
            interpolation = (indirect.interpolation_mask(device, frame, gbuffer,
                                                         accumulators.grid)
                             if frame.interpolate else None)
            sample_gather.prepare(device, frame, gbuffer, interpolation, samples)
        debug_light = (next((light for light in frame.lights if light.cast_shadow), None)
                       if self.debug_views() else None)
        kept = _KeptShadows(device, frame.film is not None)
        for index, light in enumerate(frame.lights):
            self.light_passes(frame, geometry, gbuffer, accumulators, interpolation, voxels,
                              index, light is debug_light, kept)
        for name in self.debug_views():
            if name not in self.result.passes:
                self.result.passes[name] = composite.empty_view(frame, name)
        if frame.indirect:
            with self.stage("Denoise", 0.9):
                accumulators = indirect.denoise_indirect(device, frame, gbuffer, accumulators,
                                                         interpolation)
        edges = None
        if samples is not None:
            with self.stage("Edges", 0.92):
                edges = edge_list(device, frame, gbuffer, samples, accumulators)
            if edges is not None:
                self.film_direct(frame, geometry, gbuffer, samples, edges, kept)
        kept.release_unused()
        with self.stage("Composite", 0.96):
            composited = composite.composite(device, frame, gbuffer, accumulators,
                                             interpolation)
            sample_passes = (composite.composite_samples(device, frame, gbuffer, accumulators,
                                                         interpolation, samples, edges)
                             if edges is not None else None)
            sample_gather.release()
        with self.stage("Readback", 1.0):
            resolved = resolved_light = None
            if frame.film is not None:
                resolved = film_resolve.resolve(device, frame, composited, edges,
                                                sample_passes)
                if frame.light_passes:
                    resolved_light = film_resolve.resolve_light_passes(
                        device, frame, composited, edges, sample_passes)
            elif frame.supersampling > 1:
                resolved = composite.resolve(device, frame, composited)
                if frame.light_passes:
                    resolved_light = composite.resolve_light_passes(device, frame, composited)
            self.result.passes.update(composite.read_back(frame, composited, resolved,
                                                          resolved_light))

    def voxels(self, frame: Frame, geometry) -> tuple:
        """The frame and its voxel grid (None without voxel occlusion); where the driver
        cannot build one, the frame falls back to screen-space occlusion, with a warning."""
        if frame.occlusion != "VOXELS":
            return frame, None
        with self.stage("Voxels", 0.08):
            try:
                return frame, self.device.voxels.get(self.device, frame, geometry)
            except VoxelError as exc:
                frame.warn(f"Indirect occlusion uses Screen Space instead of Voxels: {exc}")
                return replace(frame, occlusion="SCREEN"), None

    def debug_views(self) -> list:
        """The debug passes of the first shadow-casting light that the settings ask for."""
        return [name for name, setting in DEBUG_VIEWS.items()
                if getattr(self.settings, setting)]

    def light_passes(self, frame: Frame, geometry, gbuffer, accumulators, interpolation,
                     voxels, index, debug, kept):
        """One light's maps, direct light and bounce, added into the accumulators; its
        moments kept for the film's second direct pass where the budget allows."""
        device, light, count = self.device, frame.lights[index], len(frame.lights)
        span = 0.76 / count
        base = 0.13 + index * span
        label = f"{light.name} ({index + 1}/{count})"
        with self.stage(f"Light maps: {label}", base + 0.25 * span):
            keep = kept.name_for(index, light, frame)
            maps = render_light_maps(device, frame, geometry, light, keep)
        with self.stage(f"Blur: {label}", base + 0.3 * span):
            maps = blur_moments(device, frame, maps, keep)
        shadow = maps.shadow
        if uses_emitter_views(maps.view, frame.settings):
            with self.stage(f"Emitter views: {label}", base + 0.35 * span):
                shadow = replace(shadow, views=render_emitter_views(
                    device, frame, geometry, maps.view, keep))
        kept.add(index, maps, shadow, keep)
        for name in self.debug_views() if debug else ():
            view = composite.flux_view if name == "RSM" else composite.shadow_depth_view
            self.result.passes[name] = view(frame, maps)
        with self.stage(f"Direct: {label}", base + 0.45 * span):
            direct.render_direct(device, frame, gbuffer, shadow, accumulators.direct, index == 0)
        if frame.indirect:
            with self.stage(f"Indirect: {label}", base + span):
                indirect.gather(device, frame, gbuffer, maps, accumulators, interpolation,
                                voxels)

    def film_direct(self, frame, geometry, gbuffer, samples, edges, kept):
        """Every light's direct light at the edge pixels' extra samples: from its kept
        moments, or with its maps made again where they were not kept."""
        device, count = self.device, len(frame.lights)
        for index, light in enumerate(frame.lights):
            with self.stage(f"Film direct: {light.name} ({index + 1}/{count})", 0.92):
                shadow = kept.shadows.get(index)
                if shadow is None:
                    maps = render_light_maps(device, frame, geometry, light)
                    shadow = blur_moments(device, frame, maps).shadow
                    if uses_emitter_views(shadow.view, frame.settings):
                        shadow = replace(shadow, views=render_emitter_views(
                            device, frame, geometry, shadow.view))
                direct.render_direct_samples(device, frame, gbuffer, samples, edges, shadow)


class _KeptShadows:
    """The lights' moments kept from the first direct pass for the film's second one, up
    to MAX_KEPT_MOMENTS_BYTES; what the pool holds of earlier frames' is released."""

    def __init__(self, device, film):
        self.device = device
        self.film = film
        self.shadows = {}  # light index -> ShadowMap
        self.names = set()
        self.bytes = 0

    def name_for(self, index, light, frame) -> str:
        """The name under which the light's moments are kept, '' when they are not."""
        if not self.film:
            return ""
        size = moments_bytes(shadow_map_edge(frame, light), uses_cube(light))
        if self.bytes + size > MAX_KEPT_MOMENTS_BYTES:
            return ""
        self.bytes += size
        return str(index)

    def add(self, index, maps, shadow, keep):
        if keep:
            self.shadows[index] = shadow
            self.names.add(kept_name(maps.view, keep))
            if shadow.views is not None:
                self.names.add(EMITTER_PREFIX + keep)

    def release_unused(self):
        self.device.targets.release_where(
            lambda name: (name.startswith(KEPT_PREFIX) or name.startswith(EMITTER_PREFIX))
            and name not in self.names and name != EMITTER_PREFIX + "frame")
