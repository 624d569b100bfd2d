"""8-bit sRGB images as Cycles reads them, in numpy: the model the renderer's reads are held
to (surface.glsl image_rgb, image_levels.frag).

Cycles keeps a byte image in the sRGB colour space as its bytes and decodes after the
lookup's interpolation (`svm_image_texture`: `kernel_image_interp`, then
`color_srgb_to_linear_v4` under `NODE_IMAGE_COMPRESS_AS_SRGB`); it has no mip levels, so a
pixel averages those point values. A texel's mean of them is taken here by the midpoint
rule on its four quarters, in each of which the blend is one bilinear patch.
"""
from __future__ import annotations

import numpy as np

BAND_ROWS = 256  # rows of texels whose quarter points are held at once


def srgb_decode(c: np.ndarray) -> np.ndarray:
    """Cycles' color_srgb_to_linear (negative values to 0)."""
    c = np.asarray(c, np.float32)
    return np.where(c < 0.04045, np.maximum(c, 0.0) / 12.92,
                    ((np.maximum(c, 0.04045) + 0.055) / 1.055) ** 2.4).astype(np.float32)


def srgb_encode(x: np.ndarray) -> np.ndarray:
    x = np.clip(np.asarray(x, np.float32), 0.0, 1.0)
    return np.where(x < 0.0031308, x * 12.92,
                    1.055 * np.maximum(x, 0.0031308) ** (1.0 / 2.4) - 0.055).astype(np.float32)


def _neighbours(x: np.ndarray, axis: int, repeat: bool):
    """x's texels shifted by -1 and +1 along axis (wrapped, or the edge texel repeated)."""
    if repeat:
        return np.roll(x, 1, axis), np.roll(x, -1, axis)
    n = x.shape[axis]
    before = np.take(x, np.r_[0, np.arange(n - 1)], axis)
    after = np.take(x, np.r_[np.arange(1, n), n - 1], axis)
    return before, after


# Cycles' point value at a quarter's midpoint is the decode of (9a + 3b + 3c + d) / 16 of
# four bytes: an integer over 4080, so a table of 4081 decodes serves every one of them.
_QUARTER_DECODE = None


def _quarter_table() -> np.ndarray:
    global _QUARTER_DECODE
    if _QUARTER_DECODE is None:
        _QUARTER_DECODE = srgb_decode(np.arange(4081) / 4080.0)
    return _QUARTER_DECODE


def cell_means(pixels: np.ndarray, repeat: bool = True, closest: bool = False) -> np.ndarray:
    """uint8 (H, W, 3) -> float32 (H, W, 3) linear light: each texel's mean of Cycles' point
    value over its square, by the midpoint rule on its four quarters (1% low at worst on
    blocks from 0.15 to 0.9: the convex decode's excess between the midpoints is missed)."""
    px = np.asarray(pixels)
    if closest:
        return srgb_decode(px / 255.0)
    table = _quarter_table()
    enc = px.astype(np.uint16)
    before, after = _neighbours(enc, 1, repeat)
    left, right = 3 * enc + before, 3 * enc + after  # (3a + b) / 4, in quarters of a byte
    out = np.empty(enc.shape, np.float32)
    h = enc.shape[0]
    for y0 in range(0, h, BAND_ROWS):
        rows = np.arange(y0 - 1, min(h, y0 + BAND_ROWS) + 1)
        rows = rows % h if repeat else np.clip(rows, 0, h - 1)
        acc = np.zeros((len(rows) - 2,) + enc.shape[1:], np.float32)
        for cols in (left, right):
            band = cols[rows]
            mid = 3 * band[1:-1]
            acc += table[mid + band[:-2]]
            acc += table[mid + band[2:]]
        out[y0:y0 + BAND_ROWS] = acc * 0.25
    return out
