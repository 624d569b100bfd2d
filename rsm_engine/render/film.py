"""The film: where a pixel's samples lie and what each weighs in the picture, as Blender's
film does it (no GL here; edges.py renders the samples, film_resolve.py filters them).

Cycles' pixel filter (Film > Pixel Filter, Blackman-Harris by default, Blender's
``render.filter_size``, 1.5 px) is separable: each axis a Blackman-Harris window over
+-filter_size px around the pixel centre (intern/cycles/scene/film.cpp). EEVEE fits a
Gaussian to the same window. Our frame takes one sample at every pixel centre (the
G-buffer) and, only at edges, ``film_samples - 1`` more inside the pixel (edges.py):
- the centre samples are filtered by a separable convolution whose weights are the window
  integrated over each pixel (film_resolve.frag), so a pixel's one sample stands for its
  whole area;
- each edge pixel adds, to the pixels its samples reach, the difference of its samples
  from its centre, weighted by the window at each sample's own position and scaled so
  that together they weigh what the pixel does (film_splat.frag).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

MAX_FILM_SAMPLES = 16
MAX_FILTER_SIZE = 6.0  # px; wider windows are clamped (Blender allows 500)
MAX_TAPS = 64  # render pixels per axis the window may reach (6 px at supersampling 4: 50)

# n rooks, one per row and column of an n x n grid over the pixel, with the one nearest
# the centre moved onto it (the G-buffer's sample): column i holds row ROOKS[n][i]. Each is
# the permutation, of all (up to 8) or of 3000 random ones, whose share of samples on one
# side of any straight edge through the pixel is closest to the pixel's share there
# (the largest difference over 90 directions: 0.18 for 8, 0.125 for 16).
ROOKS = {
    1: (0,), 2: (0, 1), 3: (0, 1, 2), 4: (2, 1, 0, 3), 5: (0, 3, 2, 1, 4),
    6: (4, 1, 2, 5, 0, 3), 7: (2, 5, 0, 3, 6, 1, 4), 8: (4, 1, 6, 3, 0, 7, 2, 5),
    9: (2, 5, 0, 7, 4, 1, 8, 3, 6), 10: (0, 6, 3, 7, 4, 9, 1, 5, 2, 8),
    11: (6, 0, 10, 3, 7, 5, 1, 9, 4, 2, 8), 12: (3, 8, 7, 0, 2, 10, 6, 9, 4, 1, 11, 5),
    13: (12, 5, 1, 8, 2, 9, 6, 11, 4, 0, 10, 7, 3),
    14: (3, 9, 1, 10, 5, 12, 6, 4, 0, 11, 8, 2, 13, 7),
    15: (8, 12, 4, 9, 0, 13, 3, 7, 11, 2, 6, 1, 14, 10, 5),
    16: (14, 5, 10, 4, 1, 9, 13, 7, 15, 3, 2, 11, 12, 6, 8, 0),
}


def sample_offsets(n: int) -> np.ndarray:
    """(n, 2) offsets from the pixel centre in pixels, the centre (0, 0) first."""
    if not 1 <= n <= MAX_FILM_SAMPLES:
        raise ValueError(f"film samples must be 1 to {MAX_FILM_SAMPLES}, not {n}")
    rows = ROOKS[n]
    strata = (np.arange(n) + 0.5) / n - 0.5
    points = np.stack([strata, strata[list(rows)]], axis=1)
    centre = int(np.argmin(np.abs(strata)))
    points[centre] = 0.0
    return np.concatenate([points[centre:centre + 1], np.delete(points, centre, axis=0)])


CELL_POINTS = 32  # glossy_footprint.glsl's points per sample, at most


@lru_cache(maxsize=None)
def _cells(samples: int) -> np.ndarray:
    """sample_cells of n samples (tens of ms: kept)."""
    return sample_cells(sample_offsets(samples))


def sample_cells(offsets: np.ndarray) -> np.ndarray:
    """(n, P, 2): each sample's share of a grid over the pixel, as offsets from the sample,
    for glossy_footprint.glsl. The shares are equal (P points each), so a sample's mean
    over its share is its share's light times n, and they tile the pixel: a highlight
    smaller than the pixel is counted once, at the sample nearest it (nearest first under
    the equal counts, improved by swaps)."""
    n = len(offsets)
    # the most points that share out evenly, on a grid of nearly square cells
    columns, rows = max(((c, r) for c in range(1, 25) for r in range(c, c + 5)
                         if c * r % n == 0 and c * r // n <= CELL_POINTS),
                        key=lambda g: (g[0] * g[1], -g[1]))
    points = np.stack(np.meshgrid((np.arange(columns) + 0.5) / columns - 0.5,
                                  (np.arange(rows) + 0.5) / rows - 0.5),
                      axis=-1).reshape(-1, 2)
    cost = ((points[:, None, :] - offsets[None, :, :]) ** 2).sum(axis=-1)
    owner = _balanced_owners(cost, len(points) // n)
    return np.stack([points[owner == k] - offsets[k] for k in range(n)])


def _balanced_owners(cost: np.ndarray, capacity: int) -> np.ndarray:
    """Each point's sample: ``capacity`` points each, nearly the least total cost."""
    points, n = cost.shape
    owner = np.full(points, -1)
    count = np.zeros(n, int)
    for flat in np.argsort(cost, axis=None, kind="stable"):
        p, k = divmod(int(flat), n)
        if owner[p] < 0 and count[k] < capacity:
            owner[p] = k
            count[k] += 1
    every = np.arange(points)
    for _ in range(50):  # pairwise swaps while one lowers the cost
        swapped = False
        for p in range(points):
            a = owner[p]
            gain = cost[p, a] + cost[every, owner] - cost[p, owner] - cost[every, a]
            q = int(np.argmax(gain))
            if gain[q] > 1e-12:
                owner[p], owner[q] = owner[q], a
                swapped = True
        if not swapped:
            break
    return owner


def blackman_harris(x, width):
    """Cycles' window along one axis: Blackman-Harris over [-width, width], peak 1."""
    x = np.asarray(x, np.float64)
    t = 2 * np.pi * (np.clip(x / (2 * width), -0.5, 0.5) + 0.5)
    w = 0.35875 - 0.48829 * np.cos(t) + 0.14128 * np.cos(2 * t) - 0.01168 * np.cos(3 * t)
    return np.where(np.abs(x) < width, w, 0.0)


def pixel_weights(width: float, scale: int) -> tuple[int, np.ndarray]:
    """The window integrated over each render pixel, along one axis, for an output pixel
    whose render pixels (``scale`` per output pixel with supersampling) are s p + j:
    (first j, weights from it on), summing to 1."""
    reach = width + 0.5 / scale  # output px from the centre to the farthest pixel touched
    first = math.floor((0.5 - reach) * scale - 0.5) + 1
    last = math.ceil((0.5 + reach) * scale - 0.5) - 1
    js = np.arange(first, last + 1)
    quad = (np.arange(64) + 0.5) / 64 - 0.5  # midpoints over one render pixel
    centres = (js + 0.5) / scale - 0.5  # render pixel centres, in output px
    w = blackman_harris(centres[:, None] + quad[None, :] / scale, width).sum(axis=1)
    keep = np.nonzero(w > 1e-9 * w.max())[0]
    w = w[keep[0]:keep[-1] + 1]
    return int(js[keep[0]]), w / w.sum()


@dataclass(frozen=True)
class Film:
    """A frame's film: its samples and its filter."""

    samples: int  # per edge pixel, the centre included
    offsets: np.ndarray  # (samples, 2) in render pixels, the centre first
    filter_size: float  # the window's half-width, in output pixels
    scale: int  # render pixels per output pixel (supersampling)
    first_tap: int  # pixel_weights' first j
    weights: np.ndarray  # pixel_weights' weights
    cells: np.ndarray  # sample_cells' shares of the pixel

    @property
    def taps(self) -> int:
        return len(self.weights)

    @property
    def splat_size(self) -> int:
        """The side, in output pixels, of the square an edge pixel's samples reach."""
        reach = self.filter_size + 0.5 / self.scale
        return 2 * math.ceil(reach) - 1 if self.scale == 1 else 2 * math.ceil(reach) + 1


MAX_SHARE_TABLE = 4096  # floats of film_splat.frag's table; larger films compute the shares


def splat_shares(film: Film) -> np.ndarray:
    """film_splat.frag's table: for a render pixel at sub-position (sx, sy) of its output
    pixel q and an output pixel p = q + (ox, oy) its splat reaches, each sample's share of
    the pixel's weight in p, the window at the sample's position over the sum at all of
    them (equal shares where the window is 0 at every one), laid out as
    [sy][sx][oy + h][ox + h][k] with h = splat_size // 2."""
    n, scale, size = film.samples, film.scale, film.splat_size
    half = size // 2
    sub = (np.arange(scale) + 0.5) / scale - 0.5  # the pixel's centre from q's, output px
    rel = sub[:, None] - np.arange(-half, half + 1)[None, :]  # (sub, o): centre from p's
    dx = rel[:, :, None] + film.offsets[None, None, :, 0] / scale  # (sx, ox, k)
    dy = rel[:, :, None] + film.offsets[None, None, :, 1] / scale  # (sy, oy, k)
    w = (blackman_harris(dy, film.filter_size)[:, None, :, None, :]
         * blackman_harris(dx, film.filter_size)[None, :, None, :, :])  # (sy, sx, oy, ox, k)
    total = w.sum(axis=-1, keepdims=True)
    shares = np.where(total > 0.0, w / np.where(total > 0.0, total, 1.0), 1.0 / n)
    return shares.astype(np.float32).reshape(-1)


def plan_film(samples, filter_size, scale, warn) -> Film | None:
    """The film of these settings, or None: one sample at each pixel centre, unfiltered
    (``samples`` 1, or a filter of width 0)."""
    samples = int(min(max(samples, 1), MAX_FILM_SAMPLES))
    size = float(filter_size)
    if samples <= 1 or not size > 0.0:
        return None
    if size > MAX_FILTER_SIZE:
        warn(f"Filter Size {size:g} px is wider than this engine filters; "
             f"{MAX_FILTER_SIZE:g} px is used")
        size = MAX_FILTER_SIZE
    first, weights = pixel_weights(size, scale)
    if len(weights) > MAX_TAPS:
        raise AssertionError("MAX_FILTER_SIZE and the supersampling cap keep the taps")
    offsets = sample_offsets(samples)
    return Film(samples, offsets, size, scale, first, weights, _cells(samples))
