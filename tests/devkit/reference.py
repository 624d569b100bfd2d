"""Cycles reference renders for the fidelity suite, cached as 32-bit float OpenEXR.

Kinds:
- ``direct``: ``max_bounces = 0``: camera ray, surface hit, light sampling; no indirect.
- ``onebounce``: ``max_bounces = 1`` with diffuse 1 and every other bounce type 0: direct light
  plus exactly one diffuse bounce (light -> surface -> surface -> camera), what RSM estimates.
- ``direct_box``: ``direct`` through Cycles' 1 px box pixel filter, for the direct-only test
  against our 4x4 supersampling.
- ``direct_aa``, ``onebounce_aa``: ``direct`` and ``onebounce`` through Blender's default
  pixel filter (*Film > Pixel Filter*: Blackman-Harris, 1.5 px wide), the picture a user
  sees: the default F12 frame is judged against these (issue 13).
- ``indirect``, ``indirect_aa``: the indirect-only picture, ``onebounce`` (``_aa``) minus
  ``direct`` (``_aa``) in expectation, with far less noise: one render's light passes,
  Diffuse / Glossy / Transmission Indirect times their Color passes (Cycles divides each light
  pass by its colour pass, so the product is the pass's exact sum). The difference of two
  adaptive renders carries both renders' direct-light noise, and adaptive sampling stops on
  the combined image, so where the bounce is a small part of a pixel it stays speckled;
  these are sampled a fixed count instead (``INDIRECT_SAMPLES``) and cached as the
  uncompressed multi-layer EXR itself (``exr.py``).

Settings common to both: CPU, denoising off, fixed seed, no sample clamping, adaptive
sampling with a low noise threshold, and a 0.01 px pixel filter: every sample goes through
the pixel centre, as a rasteriser samples, so edges are aliased in the reference too and the
error measures shading, shadows and the bounce rather than the lack of antialiasing (with a
1 px box filter, silhouettes and hard shadow edges made nearly all of our direct-light error
on the Cornell box at 128x128: rRMSE 0.10, 0.0016 without edge pixels). Cached files are
``.cache/references/<scene>-<kind>-<hash>.exr`` where the hash covers the scene module
source, the shared helpers, the modules a scene names in ``SOURCES``, the render settings
and Blender version.
Pixels are returned as float32 (H, W, 3) linear RGB, row 0 at the bottom (Blender's order).
"""
from __future__ import annotations

import hashlib
import inspect
import os
import tempfile
import time
from pathlib import Path

import bpy
import numpy as np

from . import ROOT, exr, scenes
from .scenes import _common

CACHE = ROOT / ".cache" / "references"

KINDS = {
    "direct": dict(max_bounces=0, diffuse_bounces=0),
    "onebounce": dict(max_bounces=1, diffuse_bounces=1),
    # direct light through a 1 px box filter: compared with our 4x4 supersampling, so hard
    # shadow edges are judged by where they fall inside a pixel, not by which side of the
    # edge one point sample lands on
    "direct_box": dict(max_bounces=0, diffuse_bounces=0, pixel_filter="BOX"),
    # Blender's default film: what a user compares with (Cycles filter-importance-samples
    # it, so a pixel's noise per sample is as for the point-sampled kinds)
    "direct_aa": dict(max_bounces=0, diffuse_bounces=0, pixel_filter="BLACKMAN_HARRIS",
                      filter_width=1.5),
    "onebounce_aa": dict(max_bounces=1, diffuse_bounces=1, pixel_filter="BLACKMAN_HARRIS",
                         filter_width=1.5),
    "indirect": dict(max_bounces=1, diffuse_bounces=1, passes=True),
    "indirect_aa": dict(max_bounces=1, diffuse_bounces=1, pixel_filter="BLACKMAN_HARRIS",
                        filter_width=1.5, passes=True),
}
INDIRECT_OF = {"onebounce": "indirect", "onebounce_aa": "indirect_aa"}
LIGHT_PASSES = ("Diffuse", "Glossy", "Transmission")
AA_FILTER_WIDTH = 1.5  # px, Blender's default filter_size / Cycles' filter_width
# Reference quality: adaptive sampling stops a pixel when its noise estimate is below
# `threshold`; `samples` caps it. Caps at 128x128 chosen so that two seeds differ by
# rRMSE < 0.01 in under ~60 s on 2 cores (measured: cornell 0.0063 / 52 s, sun_room
# 0.0066 / 45 s, shadow_shapes 0.0029 / 7 s at 4096; point_room 0.0026 / 88 s at 4096, so
# 1024 there). Larger frames keep the time by scaling the cap with 1/pixels, which doubles
# the noise at 256x256. disk_wall (a disk light 6 cm from a wall, sampled at grazing
# angles) at 2048: two seeds of onebounce_aa differ by 0.0107, so each has about 0.0076;
# 1024 left 0.0086 in direct_aa alone (~200 s for onebounce_aa on the loaded host).
BASE_SAMPLES = {"point_room": 1024, "halo_room": 1024, "disk_wall": 2048}
# One kind of one scene whose render at its scene's cap is noisier than what it judges:
# spheres_spot's metal 0.1 sphere holds a 1-2 px highlight of a 0.1 m spot in a near-mirror
# lobe, where Cycles' filtered pixels are heavy-tailed. direct_aa at 4096: ten seeds differ
# from the mean of the others by 0.006-0.036 frame rRMSE (seed 1: 0.032; that sphere's
# energy 59.3-65.1); at 131072 two seeds differ by 0.011. At 524288 (~80 s, most pixels stop
# early) seed 1 is 0.008 from the mean of two other seeds at 131072 (their own ~0.006).
KIND_SAMPLES = {("spheres_spot", "direct_aa"): 524288}
REFERENCE = dict(threshold=0.0015, min_samples=64, seed=1)


# Indirect references: samples at 128x128 in every pixel (no adaptive stop), chosen so that
# each holds about 0.015 rRMSE of noise in its indirect-only picture (two seeds at 512
# differ by 0.03-0.13, `docs/fidelity.md` "Cycles' indirect light passes"); ~1-5 min each.
INDIRECT_SAMPLES = {"point_room": 2048, "halo_room": 2048, "soft_light": 2048,
                    "cornell_spot": 4096, "pole_sun": 4096,
                    "sun_room": 16384, "disk_wall": 16384, "shadow_shapes": 16384}
INDIRECT_BASE = 8192


def reference_settings(name: str, resolution: int, kind: str = "onebounce") -> dict:
    if KINDS[kind].get("passes"):
        base = INDIRECT_SAMPLES.get(name, INDIRECT_BASE)
        samples = max(64, int(base * (128 / resolution) ** 2))
        return dict(threshold=None, min_samples=0, seed=REFERENCE["seed"], samples=samples)
    base = KIND_SAMPLES.get((name, kind), BASE_SAMPLES.get(name, 4096))
    return dict(REFERENCE, samples=max(64, int(base * (128 / resolution) ** 2)))


def configure_cycles(sc, kind="onebounce", samples=64, seed=1, denoise=False,
                     adaptive_threshold=None, adaptive_min_samples=0, threads=2):
    if kind not in KINDS:
        raise ValueError(f"unknown reference kind '{kind}', choose one of {sorted(KINDS)}")
    sc.render.engine = "CYCLES"
    sc.render.threads_mode = "FIXED"
    sc.render.threads = threads
    c = sc.cycles
    c.device = "CPU"
    c.samples = int(samples)
    c.seed = int(seed)
    c.use_animated_seed = False
    c.use_adaptive_sampling = adaptive_threshold is not None
    if adaptive_threshold is not None:
        c.adaptive_threshold = adaptive_threshold
        c.adaptive_min_samples = adaptive_min_samples
    c.use_denoising = bool(denoise)
    if denoise:
        c.denoiser = "OPENIMAGEDENOISE"
    c.time_limit = 0.0
    # point-sample the pixel centre (see the module docstring); Cycles' BOX filter is always
    # 1 px wide whatever filter_width says, so use a 0.01 px Blackman-Harris instead
    c.pixel_filter_type = "BLACKMAN_HARRIS"
    c.filter_width = 0.01
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.light_sampling_threshold = 0.0
    c.use_light_tree = True
    c.use_fast_gi = False
    c.caustics_reflective = c.caustics_refractive = False
    b = KINDS[kind]
    c.max_bounces = b["max_bounces"]
    c.diffuse_bounces = b["diffuse_bounces"]
    c.glossy_bounces = c.transmission_bounces = c.volume_bounces = 0
    c.transparent_max_bounces = 0
    c.min_light_bounces = c.min_transparent_bounces = 0


def render_to_array(sc=None, keep=None, light_passes=False) -> tuple[np.ndarray, float]:
    """Render the current scene with its engine; return (linear RGB float32 (H,W,3), seconds).

    The render result is written as a 32-bit float EXR (linear, no view transform) and read
    back as float pixels. With `keep`, the EXR is moved there instead of deleted. With
    `light_passes`, the light passes are written too (an uncompressed multi-layer EXR) and
    the indirect light is returned (`read_indirect`, the module docstring).
    """
    sc = sc or bpy.context.scene
    fd, path = tempfile.mkstemp(suffix=".exr", prefix="fidelity_", dir=keep and Path(keep).parent)
    os.close(fd)
    try:
        set_exr_output(sc, path)
        if light_passes:
            set_light_passes_output(sc)
        t0 = time.perf_counter()
        bpy.ops.render.render(write_still=True)
        seconds = time.perf_counter() - t0
        px = read_indirect(path) if light_passes else read_exr(path)
        if keep:
            os.replace(path, keep)
        return px, seconds
    finally:
        if os.path.exists(path):
            os.remove(path)


def set_exr_output(sc, path):
    s = sc.render.image_settings
    s.file_format = "OPEN_EXR"
    s.color_depth = "32"
    s.color_mode = "RGB"
    s.exr_codec = "ZIP"
    sc.render.use_file_extension = False
    sc.render.filepath = str(path)
    sc.view_settings.view_transform = "Standard"  # EXR is linear anyway; be explicit
    sc.view_settings.look = "None"


def read_exr(path) -> np.ndarray:
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        cs = img.colorspace_settings.name
        if not (img.is_float and ("Linear" in cs or cs == "Non-Color")):
            raise RuntimeError(f"'{path}' loaded as colour space '{cs}' (float={img.is_float}); "
                               "expected linear float pixels")
        w, h = img.size
        px = np.empty(w * h * img.channels, np.float32)
        img.pixels.foreach_get(px)
        return px.reshape(h, w, img.channels)[:, :, :3].copy()
    finally:
        bpy.data.images.remove(img)


def scene_hash(name: str, resolution: int, kind: str, settings: dict) -> str:
    module = scenes.module(name)
    src = inspect.getsource(module) + inspect.getsource(_common)
    for source in getattr(module, "SOURCES", ()):  # what else a builder reads (cornell)
        src += inspect.getsource(source)
    key = repr((src, resolution, kind, KINDS[kind], sorted(settings.items()),
                inspect.getsource(configure_cycles), bpy.app.version_string))
    return hashlib.sha256(key.encode()).hexdigest()[:12]


def _prefix(name, resolution, kind, settings):
    seed = settings.get("seed", REFERENCE["seed"])
    tag = "" if seed == REFERENCE["seed"] else f"-seed{seed}"
    return f"{name}-{resolution}-{kind}{tag}-"


def reference_path(name, resolution, kind, settings=None) -> Path:
    settings = reference_settings(name, resolution, kind) if settings is None else settings
    h = scene_hash(name, resolution, kind, settings)
    return CACHE / f"{_prefix(name, resolution, kind, settings)}{h}.exr"


def render_reference(name: str, resolution: int, kind: str, settings=None, keep=None):
    """Build the scene and render it with Cycles (uncached); returns (pixels, seconds)."""
    s = reference_settings(name, resolution, kind) if settings is None else settings
    scenes.build(name, resolution)
    sc = bpy.context.scene
    configure_cycles(sc, kind, samples=s["samples"], seed=s["seed"],
                     adaptive_threshold=s["threshold"], adaptive_min_samples=s["min_samples"])
    if "pixel_filter" in KINDS[kind]:
        sc.cycles.pixel_filter_type = KINDS[kind]["pixel_filter"]  # BOX is always 1 px
    if "filter_width" in KINDS[kind]:
        sc.cycles.filter_width = KINDS[kind]["filter_width"]
    return render_to_array(sc, keep=keep, light_passes=KINDS[kind].get("passes", False))


def set_light_passes_output(sc):
    layer = sc.view_layers[0]
    for light in LIGHT_PASSES:
        for part in ("direct", "indirect", "color"):
            setattr(layer, f"use_pass_{light.lower()}_{part}", True)
    s = sc.render.image_settings
    if hasattr(s, "media_type"):  # Blender 5.0
        s.media_type = "MULTI_LAYER_IMAGE"
    s.file_format = "OPEN_EXR_MULTILAYER"
    s.exr_codec = "NONE"  # what exr.py reads


def read_indirect(path) -> np.ndarray:
    """The indirect light of a multi-layer reference: each Indirect pass times its Color."""
    p = exr.read_passes(path)
    return sum(exr.rgb(p, f"{light} Indirect") * exr.rgb(p, f"{light} Color")
               for light in LIGHT_PASSES).astype(np.float32)


def _read(path, kind):
    return read_indirect(path) if KINDS[kind].get("passes") else read_exr(path)


def reference(name: str, resolution: int = 128, kind: str = "onebounce", settings=None,
              verbose=False) -> np.ndarray:
    """Cached Cycles reference pixels; renders (and caches) them when the hash changed."""
    path = reference_path(name, resolution, kind, settings)
    if path.exists():
        return _read(path, kind)
    CACHE.mkdir(parents=True, exist_ok=True)
    settings = reference_settings(name, resolution, kind) if settings is None else settings
    for old in CACHE.glob(_prefix(name, resolution, kind, settings) + "?" * 12 + ".*"):
        old.unlink()  # stale: builder or settings changed (12 '?' = exactly one hash)
    px, seconds = render_reference(name, resolution, kind, settings, keep=path)
    path.with_suffix(".seconds").write_text(f"{seconds:.3f}\n")  # for scripts/gallery.py
    if verbose:
        print(f"reference {path.name}: {seconds:.1f} s", flush=True)
    return px


def timed_reference(name: str, resolution: int = 128, kind: str = "onebounce",
                    verbose=False) -> tuple[np.ndarray, float]:
    """(pixels, seconds its render took): the cached reference, rendered again (and
    cached) where its time was not recorded, as for references cached before it was."""
    path = reference_path(name, resolution, kind)
    record = path.with_suffix(".seconds")
    if path.exists() and record.exists():
        return _read(path, kind), float(record.read_text())
    CACHE.mkdir(parents=True, exist_ok=True)
    settings = reference_settings(name, resolution, kind)
    for old in CACHE.glob(_prefix(name, resolution, kind, settings) + "?" * 12 + ".*"):
        old.unlink()  # stale, or without its time
    px, seconds = render_reference(name, resolution, kind, keep=path)
    record.write_text(f"{seconds:.3f}\n")
    if verbose:
        print(f"reference {path.name}: {seconds:.1f} s", flush=True)
    return px, seconds


def pixel_rays(sc=None):
    """World-space origin and unit direction through each pixel centre, (H, W, 3) bottom-up."""
    sc = sc or bpy.context.scene
    cam = sc.camera
    w, h = sc.render.resolution_x, sc.render.resolution_y
    frame = [cam.matrix_world @ v for v in cam.data.view_frame(scene=sc)]
    # view_frame order: top-right, bottom-right, bottom-left, top-left
    tr, br, bl, tl = (np.array(v) for v in frame)
    u = (np.arange(w) + 0.5) / w
    v = (np.arange(h) + 0.5) / h
    uu, vv = np.meshgrid(u, v)
    pts = (bl[None, None] + uu[..., None] * (br - bl)[None, None]
           + vv[..., None] * (tl - bl)[None, None])
    origin = np.array(cam.matrix_world.translation)
    d = pts - origin
    d /= np.linalg.norm(d, axis=-1, keepdims=True)
    return origin, d


def object_ids(sc=None) -> tuple[np.ndarray, list]:
    """Name index of the object seen through each pixel centre (-1 for none), and the names."""
    sc = sc or bpy.context.scene
    dg = bpy.context.evaluated_depsgraph_get()
    origin, d = pixel_rays(sc)
    from mathutils import Vector
    names, ids = [], np.full(d.shape[:2], -1, np.int32)
    o = Vector(origin)
    for j in range(d.shape[0]):
        for i in range(d.shape[1]):
            hit, _, _, _, ob, _ = sc.ray_cast(dg, o, Vector(d[j, i]))
            if hit:
                n = ob.name
                if n not in names:
                    names.append(n)
                ids[j, i] = names.index(n)
    return ids, names


def object_mask(names, erode=1, sc=None) -> np.ndarray:
    """Pixels whose centre and all neighbours within `erode` px see one of `names`."""
    ids, seen = object_ids(sc)
    want = [seen.index(n) for n in names if n in seen]
    m = np.isin(ids, want)
    for _ in range(erode):
        p = np.pad(m, 1, constant_values=False)
        m = m & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return m


# ---------------------------------------------------------------- other engines (bpy only)
OURS = "RSM_VSM"


def configure_ours(sc, **settings):
    """Select our engine and set `scene.rsm_vsm` values; raises if it is not registered."""
    try:
        sc.render.engine = OURS
    except TypeError as e:
        raise RuntimeError(f"render engine '{OURS}' is not registered: enable the add-on") from e
    s = sc.rsm_vsm
    s.initialized = True  # our values are the settings (no preference defaults later)
    for k, v in settings.items():
        setattr(s, k, v)


def ours_indirect(name: str, resolution: int = 128):
    """(our indirect-only picture, the scene): the default frame with Indirect Strength 1
    minus the same frame with 0, as issue 14 measures the bounce."""
    import bpy
    scenes.build(name, resolution)
    sc = bpy.context.scene
    configure_ours(sc, indirect_strength=1.0)
    lit, _ = render_to_array(sc)
    configure_ours(sc, indirect_strength=0.0)
    dark, _ = render_to_array(sc)
    return lit - dark, sc


def configure_eevee(sc, samples=16):
    """EEVEE's most comparable settings in 5.0: ray tracing on (screen traces, and the
    horizon-scan fast GI that diffuse surfaces use), shadows on, no clamping; one
    diffuse bounce for light probes."""
    sc.render.engine = "BLENDER_EEVEE"
    e = sc.eevee
    e.taa_render_samples = int(samples)
    e.use_raytracing = True
    e.ray_tracing_method = "SCREEN"
    e.use_fast_gi = True
    e.fast_gi_method = "GLOBAL_ILLUMINATION"
    e.use_shadows = True
    e.clamp_surface_direct = e.clamp_surface_indirect = 0.0
    e.gi_diffuse_bounces = 1
