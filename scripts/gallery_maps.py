"""The RSM paper's Figures 1 and 2 for scripts/gallery.py, from the renderer core alone (no
Blender): the demo Cornell box's spot light maps (Renderer.capture_light_maps) and the
gather's two sample sets for one pixel, laid over the flux map.

The sample positions repeat shaders/indirect.frag's sequences in numpy (the local set's
golden-ratio lattice in polar form around the pixel's projection, the global set's R2
points over the whole map, both shifted by the pixel's Cranley-Patterson offset); keep the
two in step when the shader's pattern changes.
"""
from __future__ import annotations

import math

import numpy as np

import gallery_draw as D
from rsm_engine.render import Settings
from rsm_engine.render.demo_scene import cornell_box
from rsm_engine.render.renderer import Renderer
from tests.devkit import metrics as M

GOLDEN = 0.6180339887
R2 = np.array([0.7548776662, 0.5698402910])
TILE = 256
LOCAL, GLOBAL = (1.0, 0.55, 0.1), (0.2, 0.8, 1.0)
FLOOR_POINT = (0.45, -0.45, 0.0)  # the pixel whose samples Figure 2 shows: on the floor


def figures(numbers) -> tuple:
    """(Figure 1 image, Figure 2 image), rows top first, floats in [0, 1]."""
    settings = Settings(resolution=(TILE, TILE))
    scene = cornell_box((TILE, TILE))
    renderer = Renderer()
    try:
        maps = renderer.capture_light_maps(scene, settings, 0)
    finally:
        renderer.release()
    flux = _fit(_flux_tile(maps["flux"]))
    fig1 = D.row([D.captioned(image, [label]) for image, label in (
        (_fit(_depth(maps)), "depth"), (_fit(_positions(maps)), "world position"),
        (_fit(maps["normal"][..., :3] * 0.5 + 0.5), "normal"), (flux, "reflected flux"))])
    fig1 = D.titled(fig1, "The spot light's reflective shadow map (the RSM paper, Fig. 1)",
                    13)
    point = _projection(maps["view"], FLOOR_POINT)
    shift = (0.37, 0.71)  # one pixel's Cranley-Patterson offset (each pixel has its own)
    fig2, counts = _pattern(flux, settings, point, shift)
    numbers["sampling"] = dict(point=point, shift=shift, **counts)
    return fig1, fig2


def _projection(view, world) -> tuple:
    """Where a world point falls in a 2D light map, in [0, 1]^2 from the bottom left."""
    clip = view.view_proj() @ np.array([*world, 1.0])
    return tuple(clip[:2] / clip[3] * 0.5 + 0.5)


def _fit(image) -> np.ndarray:
    """A map (rows bottom-up, as GL reads it) as a TILE x TILE picture, rows top first."""
    image = np.asarray(image, np.float64)[::-1]
    rows = np.arange(TILE) * image.shape[0] // TILE
    cols = np.arange(TILE) * image.shape[1] // TILE
    return np.clip(image[rows][:, cols, :3], 0.0, 1.0)


def _depth(maps) -> np.ndarray:
    view = maps["view"]
    p = maps["position"]
    seen = maps["normal"][..., 3] > 0
    d = np.linalg.norm(p[..., :3] - np.asarray(view.origin, np.float64), axis=-1)
    near, far = d[seen].min(), d[seen].max()
    g = np.where(seen, 1.0 - (d - near) / max(far - near, 1e-9) * 0.85, 0.0)
    return np.repeat(g[..., None], 3, axis=2)


def _positions(maps) -> np.ndarray:
    p, seen = maps["position"][..., :3], maps["normal"][..., 3] > 0
    lo, hi = p[seen].min(axis=0), p[seen].max(axis=0)
    return np.where(seen[..., None], (p - lo) / np.maximum(hi - lo, 1e-9), 0.0)


def _flux_tile(flux) -> np.ndarray:
    rgb = np.asarray(flux[..., :3], np.float64)
    exposure = M.display_exposure(np.maximum(rgb, 0.0))
    return M.to_srgb(rgb, exposure - 0.5)


def _pattern(flux_tile, settings, point, shift):  # flux_tile: TILE x TILE, rows top first
    """Figure 2: the local polar set (orange, dots grow with the sample's weight, which
    grows with its distance as the density falls) around ``point`` (the pixel's projection
    into the map, in [0, 1]^2 from the bottom left) and the global set (blue) over the
    whole map, for the default settings' counts."""
    n = settings.samples
    n_local = int(round(n * settings.local_fraction))
    r_max = settings.sample_radius
    i = np.arange(n_local)
    radius = np.maximum(np.mod((i + 0.5) / n_local + shift[0], 1.0), 1e-6)
    turn = np.mod(shift[1] + i * GOLDEN, 1.0)
    local = np.asarray(point) + (r_max * radius)[:, None] * np.stack(
        [np.sin(2 * math.pi * turn), np.cos(2 * math.pi * turn)], axis=1)
    k = np.arange(n - n_local)
    glob = np.mod(np.asarray(shift) + 0.5 + (n_local + 1 + k)[:, None] * R2, 1.0)
    scale = 2
    img = np.kron(flux_tile, np.ones((scale, scale, 1))) * 0.55
    size = img.shape[0]

    def px(uv):
        return uv[0] * size, (1.0 - uv[1]) * size

    for uv in glob:
        D.disc(img, *px(uv), 1.6, GLOBAL)
    inside = np.all((local >= 0) & (local < 1), axis=1)
    for uv, r in zip(local[inside], radius[inside]):
        D.disc(img, *px(uv), 1.0 + 2.2 * math.sqrt(r), LOCAL)
    cx, cy = px(point)
    D.line(img, (cx - 7, cy), (cx + 7, cy), (1, 1, 1), 2)
    D.line(img, (cx, cy - 7), (cx, cy + 7), (1, 1, 1), 2)
    caption = [f"{n_local} local samples (orange) on polar lines around the pixel's "
               f"projection (+),",
               f"out to {r_max:g} of the map; a dot's size grows with its weight.",
               f"{n - n_local} global samples (blue) over the whole map. Each pixel shifts "
               f"both sets."]
    out = D.captioned(img, caption, size)
    out = D.titled(out, "The gather's samples for one pixel (the RSM paper, Fig. 2)", 13)
    return out, dict(local=n_local, global_=n - n_local, r_max=r_max)
