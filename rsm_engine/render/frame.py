"""What one frame is, before any pass runs: the settings checked against the device and
turned into sizes and counts (Frame), what every pass draws with (Device), the scene's
draw lists (Geometry), and the targets the passes add each light into (Accumulators)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from .errors import RenderError
from .film import Film, plan_film
from .passes import PASSES
from .scene import LIGHT_TYPES, OCCLUSION_METHODS, Scene, Settings

if TYPE_CHECKING:
    from .geometry import GeometryCache
    from .gl import Programs
    from .material_table import MaterialTable
    from .targets import Target, TargetPool
    from .voxels import VoxelCache

MAX_SAMPLES = 16384
MAX_FRAME_BYTES = 8 << 30  # refuse frames whose targets would not fit rather than crash
FRAME_BYTES_PER_PIXEL = 208  # G-buffer, light accumulators, interpolation, composite
FILM_BYTES_PER_SAMPLE = 20  # per pixel and extra film sample (gbuffer.film_sample_layout)
# With specular lobes: their half floats in the G-buffer and in each film sample (four
# targets at most, the film's albedo then in half floats).
LOBE_BYTES_PER_PIXEL, LOBE_BYTES_PER_SAMPLE = 32, 36
MAX_COORDINATE = 1e20  # beyond this float32 shading overflows
MAX_GRID_SCALE = 16  # the coarsest indirect grid, in output pixels per cell
# Small frames gather more per pixel (Settings.small_frame_boost): the indirect grid keeps
# at least MIN_GRID_ROWS rows (128x128: every 2nd pixel rather than every 4th), a frame
# takes at least MIN_FRAME_SAMPLES RSM samples on its grid (up to MAX_SAMPLE_BOOST times
# the Samples setting), and marches at least
# MIN_FRAME_MARCHES segments through the voxel grid (up to MAX_MARCH_GROUPS a pixel),
# otherwise MARCH_EVERY-th as many as samples. Where a frame has few pixels, each pixel's
# noise is a larger piece of the picture (the blotches on a bounce-lit ceiling at 320x240,
# docs/design.md), and the frame is cheap. 1920x1080 at 1/4 takes 52M samples and 1.7M
# marches with the defaults: only smaller frames are raised.
MIN_GRID_ROWS = 60
MIN_FRAME_SAMPLES = 8_000_000
MAX_SAMPLE_BOOST = 4
MIN_FRAME_MARCHES = 1_600_000
MARCH_EVERY = 32
MAX_MARCH_GROUPS = 32  # indirect.frag's MAX_GROUPS
# A frame smaller than 640x360's grid (14,400 cells) may march more than MAX_MARCH_GROUPS a
# pixel, up to SMALL_FRAME_GROUPS, as long as the whole frame marches no more than
# SMALL_FRAME_MARCHES (what 640x360 marches at 32): at 128^2 112 a pixel instead of 32. The
# marches' noise is a larger piece of a small picture (Suzanne's creases at 128^2,
# docs/fidelity.md "Suzanne's footprint"); indirect.frag's arrays then hold
# SMALL_FRAME_GROUPS (its MAX_GROUPS define), and larger frames compile the program as before.
SMALL_FRAME_MARCHES = 460_800
SMALL_FRAME_GROUPS = 128
# The composite's aux target: one channel per pass (composite.frag's out_aux).
AUX_PASSES = {"Depth": 0, "Shadow": 1, "IndirectRecomputed": 2}
# Debug views of the first shadow-casting light's maps, each asked for by its own setting
# rather than through Settings.passes.
DEBUG_VIEWS = {"RSM": "debug_rsm", "ShadowDepth": "debug_shadow_depth"}
# What Settings.passes may name.
PASS_NAMES = tuple(p.name for p in PASSES if p.name not in DEBUG_VIEWS)
# Cycles' light passes: the light divided by its closures' colour, and that colour.
LIGHT_PASSES = ("Diffuse Direct", "Diffuse Color", "Glossy Direct", "Glossy Color")
LIGHT_ATTACHMENTS = 3  # the composite's first light-pass output (composite.frag)


@dataclass(frozen=True)
class Device:
    """What every pass draws with: one context, its programs, its targets, the scene's
    meshes and images on the GPU."""

    ctx: object  # moderngl.Context
    programs: Programs
    targets: TargetPool
    geometry: GeometryCache
    voxels: VoxelCache  # the casters' voxel grid, kept while they stay where they are


@dataclass(frozen=True)
class Frame:
    """One render call's settings, checked and turned into what the passes need."""

    scene: Scene
    settings: Settings
    output_size: tuple  # (width, height) of the passes read back
    supersampling: int  # subpixels per axis: every target is this many times the size
    size: tuple  # (width, height) of the full-resolution targets
    samples: int  # RSM samples per gathered pixel (Samples, raised in small frames)
    local_samples: int  # how many of them sample near the pixel's projection in the map
    march_groups: int  # with voxel occlusion: segments marched per gathered pixel
    grid_scale: int  # G-buffer pixels per cell of the indirect grid; 1: a dense gather
    shadow_map_limit: int  # the largest shadow map edge this device allows
    wanted: frozenset  # pass names to read back
    all_outputs: bool  # the composite writes more than Combined (composite.frag)
    textured: bool  # some material has an image: the program variant that reads UVs
    emission: bool  # some material emits, or the world lights lobes: the G-buffer carries
    # emission (with the world's light on the lobes, which only Combined needs, folded in)
    emission_mapped: bool  # ... an image into Emission Color: the G-buffer reads it
    # (EMISSION_MAP)
    specular: bool  # some material has a GGX lobe: the G-buffer carries lobes (SPECULAR)
    metal_tint: bool  # ... a metal with Specular Tint (METAL_TINT)
    coat: bool  # ... a coat (COAT)
    cutout: bool  # some material is cut out by its alpha (ALPHA): the G-buffer and the
    # light maps leave those points out
    normal_mapped: bool  # some material has a normal map: the G-buffer's and the light maps'
    # normal follow it (NORMAL_MAP)
    bumped: bool  # some material has a Bump node on an image (BUMP)
    pixel_closures: bool  # ... an image into Roughness or Metallic: the G-buffer and the
    # light maps set the closures up per pixel (PIXEL_CLOSURES), not from the material table
    light_passes: bool  # Diffuse/Glossy Direct/Color wanted: the composite writes them
    lights: tuple  # the lights that add light: finite, with power
    indirect: bool  # the bounce is gathered
    occlusion: str  # how the bounce's paths are tested: "VOXELS", "SCREEN" or "" (not)
    voxel_resolution: int  # voxels along the longest side of the grid
    film: Film | None  # samples and filter where edges are (film.py); None: centres only
    sample_pass: tuple = (0, 1)  # (residue, modulus) of the samples gathered (Settings)
    warnings: list = field(default_factory=list, compare=False)

    @property
    def interpolate(self) -> bool:
        """The bounce is gathered on the coarse grid and interpolated."""
        return self.indirect and self.grid_scale > 1

    def warn(self, message):
        if message not in self.warnings:
            self.warnings.append(message)

    @property
    def unshadowed(self) -> bool:
        """The direct pass also adds up the light ignoring shadows: for the Shadow pass
        and the film's shadow-edge test."""
        return self.all_outputs or self.film is not None

    def without_lights(self) -> Frame:
        """The frame of a scene with nothing to draw: no light, no bounce."""
        return replace(self, lights=(), indirect=False, occlusion="")

    # Program variants (#define) that depend on the frame.
    def textures_define(self) -> dict:
        # Untextured scenes skip the UVs' cost (a quarter of the G-buffer pass).
        return {"TEXTURES": 1} if self.textured else {}

    def emission_define(self) -> dict:
        return {"EMISSION": 1} if self.emission else {}

    def emission_map_define(self) -> dict:
        """The G-buffer's variant that reads images into Emission Color."""
        return {"EMISSION_MAP": 1} if self.emission_mapped else {}

    def outputs_define(self) -> dict:
        return {"ALL_OUTPUTS": 1} if self.all_outputs else {}

    def gather_formats(self) -> list:
        """The gathers' outputs: irradiance, and with voxel occlusion the marched samples'
        light (all, visible per channel: march_groups.glsl), which the denoise turns into
        the visible share."""
        return [(4, "f4"), (4, "f4")] if self.occlusion == "VOXELS" else [(4, "f4")]

    def material_define(self) -> dict:
        """The specular lobes' variants; a scene without any (every Lambertian scene)
        compiles them out."""
        if not self.specular:
            return {}
        return {"SPECULAR": 1, **({"METAL_TINT": 1} if self.metal_tint else {}),
                **({"COAT": 1} if self.coat else {})}

    def surface_define(self) -> dict:
        """The G-buffer's and the light maps' variants with closures set up per pixel, with
        normal maps, bump maps and alpha cut-outs."""
        return {**({"PIXEL_CLOSURES": 1} if self.pixel_closures else {}),
                **({"NORMAL_MAP": 1} if self.normal_mapped else {}),
                **({"BUMP": 1} if self.bumped else {}),
                **({"ALPHA": 1} if self.cutout else {})}

    @property
    def glossy_output(self) -> bool:
        """The direct pass adds up the glossy part apart: for Cycles' light passes."""
        return self.specular and self.light_passes

    @property
    def sharp(self) -> bool:
        """Highlights sharper than a pixel are splatted at their centroids (glossy lobes
        under the film: direct.frag SHARP, sharp_splat.frag)."""
        return self.specular and self.film is not None

    def direct_define(self) -> dict:
        """direct.frag's outputs: Accumulators.direct's attachments."""
        if not self.unshadowed:
            return {}
        return {"UNSHADOWED": 1, **({"FILM": 1} if self.film is not None else {}),
                **({"GLOSSY": 1} if self.glossy_output else {}),
                **({"SHARP": 1} if self.sharp else {})}

    def sample_pass_define(self) -> dict:
        # A whole frame keeps the program without the pass's test in its sample loops.
        return {"SAMPLE_PASS": 1} if self.sample_pass[1] > 1 else {}


def plan_frame(scene: Scene, settings: Settings, texture_limit: int, shadow_map_limit: int,
               warnings: list) -> Frame:
    """The Frame of these settings on a device whose textures are at most texture_limit
    texels wide; a RenderError where the device cannot render it."""
    specular = any(m.has_specular for m in scene.materials)
    width, height = _check_resolution(settings, texture_limit, specular)
    # Supersampling: everything renders at a x the size, then the film's resolve (a box
    # average without the film).
    aa = max(1, min(int(settings.antialiasing), 4, texture_limit // width,
                    texture_limit // height))
    film = plan_film(settings.film_samples, settings.filter_size, aa,
                     lambda message: message in warnings or warnings.append(message))
    # Only Combined wanted (the default passes, the viewport): the passes write nothing
    # else. Indirect, Shadow, Depth and the debug pass need the composite's other
    # outputs and the unshadowed light; so does the box resolve of supersampling.
    wanted = frozenset(settings.passes) or frozenset(PASS_NAMES)
    indirect = settings.indirect_strength != 0.0
    # The indirect grid is relative to output pixels, so supersampling keeps its cost.
    downscale = int(min(max(settings.indirect_downscale, 1), MAX_GRID_SCALE))
    if settings.small_frame_boost:
        downscale = min(downscale, max(1, height // MIN_GRID_ROWS))
    grid_scale = downscale * aa
    cells = math.ceil(width * aa / grid_scale) * math.ceil(height * aa / grid_scale)
    samples, groups = _sample_counts(settings.samples,
                                     cells if settings.small_frame_boost else math.inf)
    light_passes = bool(wanted & set(LIGHT_PASSES))
    frame = Frame(
        scene=scene, settings=settings, output_size=(width, height), supersampling=aa,
        size=(width * aa, height * aa), samples=samples,
        local_samples=local_count(samples, settings),
        march_groups=groups, grid_scale=grid_scale,
        shadow_map_limit=min(texture_limit, shadow_map_limit), wanted=wanted,
        all_outputs=(bool(wanted & _all_outputs_passes(film)) or light_passes
                     or (aa > 1 and film is None)),
        textured=any(m.base_color_texture is not None for m in scene.materials),
        emission=any(m.emits for m in scene.materials)
        or (specular and any(c > 0.0 for c in scene.world.color[:3])),
        emission_mapped=any(m.emits and m.emission_texture is not None
                            for m in scene.materials),
        specular=specular,
        metal_tint=specular and any(m.has_metal_tint for m in scene.materials),
        coat=specular and any(m.has_coat for m in scene.materials),
        pixel_closures=specular and any(m.varies for m in scene.materials),
        normal_mapped=any(m.normal_texture is not None for m in scene.materials),
        bumped=any(m.bump_texture is not None for m in scene.materials),
        cutout=any(m.has_cutout for m in scene.materials),
        light_passes=light_passes,
        lights=(), indirect=indirect, film=film,
        occlusion=_occlusion(settings) if indirect else "",
        voxel_resolution=int(min(max(settings.voxel_resolution, 32), 512)),
        sample_pass=_check_sample_pass(settings), warnings=warnings)
    return replace(frame, lights=tuple(_lights_that_add_light(frame)))


def local_count(samples: int, settings) -> int:
    """How many of ``samples`` use the local set (Settings.local_fraction, clamped)."""
    return int(round(samples * min(max(settings.local_fraction, 0.0), 1.0)))


def _sample_counts(setting, cells) -> tuple:
    """(samples, march groups) per gathered pixel of a frame whose grid has ``cells``."""
    samples = int(min(max(setting, 1), MAX_SAMPLES))
    samples = min(max(samples, min(MAX_SAMPLE_BOOST * samples,
                                   math.ceil(MIN_FRAME_SAMPLES / cells))), MAX_SAMPLES)
    groups = max(math.ceil(samples / MARCH_EVERY), math.ceil(MIN_FRAME_MARCHES / cells))
    cap = max(MAX_MARCH_GROUPS, min(SMALL_FRAME_GROUPS, SMALL_FRAME_MARCHES // cells)
              if cells != math.inf else 0)
    return samples, min(groups, cap, samples)


def _occlusion(settings) -> str:
    if not settings.indirect_occlusion:
        return ""
    method = str(settings.occlusion_method).upper()
    if method not in OCCLUSION_METHODS:
        raise RenderError(f"Indirect occlusion method {settings.occlusion_method!r} is unknown; "
                          f"use one of {', '.join(OCCLUSION_METHODS)}")
    return method


def _all_outputs_passes(film) -> set:
    """The passes that need the composite's other outputs (composite.frag): with the
    film, the resolve filters Direct together with them."""
    return {"Indirect"} | set(AUX_PASSES) | ({"Direct"} if film is not None else set())


def _check_sample_pass(settings) -> tuple:
    residue, modulus = (int(v) for v in settings.sample_pass)
    if not (1 <= modulus <= MAX_SAMPLES and 0 <= residue < modulus):
        raise RenderError(f"Sample pass {residue} of {modulus} does not exist: the residue "
                          f"must be at least 0 and below the modulus (1 to {MAX_SAMPLES})")
    return residue, modulus


def _check_resolution(settings, texture_limit, specular) -> tuple:
    width, height = (int(v) for v in settings.resolution)
    if width < 1 or height < 1:
        raise RenderError(f"Resolution {width}x{height} is empty")
    if width > texture_limit or height > texture_limit:
        raise RenderError(
            f"Resolution {width}x{height} exceeds this OpenGL device's maximum texture "
            f"size of {texture_limit} pixels; lower the resolution or its percentage")
    per_sample = FILM_BYTES_PER_SAMPLE + specular * LOBE_BYTES_PER_SAMPLE
    extra = max(0, min(int(settings.film_samples), 16) - 1) * per_sample
    need = (width * height * max(1, int(settings.antialiasing)) ** 2
            * (FRAME_BYTES_PER_PIXEL + specular * LOBE_BYTES_PER_PIXEL + extra))
    if need > MAX_FRAME_BYTES:
        raise RenderError(
            f"Resolution {width}x{height} with Supersampling {settings.antialiasing} and "
            f"{settings.film_samples} Anti-Aliasing Samples needs "
            f"about {need / 2**30:.0f} GB of render targets (at most "
            f"{MAX_FRAME_BYTES >> 30} GB); lower the resolution, its percentage, the "
            f"Supersampling or the Anti-Aliasing Samples")
    return width, height


def _lights_that_add_light(frame):
    for light in frame.scene.lights:
        if light.type not in LIGHT_TYPES:
            raise RenderError(f"Light '{light.name}' has unsupported type {light.type!r}")
        m = np.asarray(light.matrix, np.float64)
        if not np.isfinite(m).all() or np.abs(m[:3, 3]).max() > MAX_COORDINATE:
            frame.warn(f"Light '{light.name}' is left out: its position is not finite or "
                       f"beyond {MAX_COORDINATE:.0e} m")
        elif light.power > 0.0 and np.isfinite(light.power):
            yield light


@dataclass(frozen=True)
class Geometry:
    """The frame's draw lists (geometry.Batch) and the world bounds of all of them (None:
    nothing to draw)."""

    batches: list
    bounds: tuple | None
    casters: list  # drawn into the light maps
    visible: list  # drawn into the G-buffer
    materials: MaterialTable | None = None  # with specular lobes: their closures by view

    @classmethod
    def upload(cls, device: Device, scene: Scene) -> Geometry:
        batches, bounds = device.geometry.prepare(scene)
        return cls(batches, bounds, [b for b in batches if b.cast_shadow],
                   [b for b in batches if b.visible_camera])


SHARP_FORMATS = [(4, "f4"), (4, "f4")]  # direct.frag's out_sharp, out_sharp_centroid


def glossy_attachment(frame) -> int:
    """Where Accumulators.direct keeps the glossy part (with Frame.glossy_output)."""
    return 3 if frame.film is not None else 2


@dataclass(frozen=True)
class Accumulators:
    """The targets the passes add each light into, cleared once a frame."""

    direct: Target  # direct light; with Frame.unshadowed the unshadowed light too (1; with
    # the film for Combined alone a byte, unread), with the film the luminances of both
    # (2); with Frame.glossy_output the shadowed light's glossy part (GLOSSY_ATTACHMENT);
    # with Frame.sharp, last, the sharp highlights and their centroids (SHARP_FORMATS).
    # The gathers' irradiance; with voxel occlusion attachment 1 holds the marched
    # samples' light (all, visible), which the denoise turns into the visible share.
    full: Target  # at full resolution: the dense gather, or the listed pixels
    grid: Target | None  # on the coarse grid, when interpolating


def clear_accumulators(device: Device, frame: Frame) -> Accumulators:
    pool, size = device.targets, frame.size
    glossy = [(4, "f4")] if frame.glossy_output else []
    if frame.film is not None:  # and the luminances of both, for the film's edge test
        sharp = SHARP_FORMATS if frame.sharp else []
        # The unshadowed light itself is read for the Shadow pass only (ALL_OUTPUTS): for
        # Combined alone a byte a pixel stands in for it, which direct.frag writes unread.
        unshadowed = (4, "f4") if frame.all_outputs else (1, "f1")
        direct = pool.target("direct_film" + "_glossy" * bool(glossy) + "_sharp" * bool(sharp)
                             + "_lean" * (not frame.all_outputs),
                             size, [(4, "f4"), unshadowed, (2, "f4")] + glossy + sharp)
    elif frame.unshadowed:
        direct = pool.target("direct_all" + "_glossy" * bool(glossy), size,
                             [(4, "f4"), (4, "f4")] + glossy)
    else:
        direct = pool.target("direct", size, [(4, "f4")])
    if not frame.lights:  # else the first light's direct pass writes every pixel
        direct.fbo.clear()
    formats = frame.gather_formats()
    full = pool.target("indirect_full", size, formats)
    full.fbo.clear()
    grid = None
    if frame.interpolate:
        w, h = size
        grid_size = (math.ceil(w / frame.grid_scale), math.ceil(h / frame.grid_scale))
        grid = pool.target("indirect_grid", grid_size, formats)
        grid.fbo.clear()
    return Accumulators(direct, full, grid)
