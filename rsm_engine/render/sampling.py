"""The RSM sample pattern: (xi1, xi2) pairs for the polar offsets r_max * xi1 *
(sin 2 pi xi2, cos 2 pi xi2). A Hammersley set is stratified in both dimensions, so far
fewer samples reach a given error than with independent random numbers; each pixel then
shifts it by its own offset (Cranley-Patterson rotation, in the shader)."""
from __future__ import annotations

import numpy as np


def radical_inverse_base2(i: np.ndarray) -> np.ndarray:
    i = i.astype(np.uint32)
    i = ((i << 16) | (i >> 16)) & 0xFFFFFFFF
    i = ((i & 0x55555555) << 1) | ((i & 0xAAAAAAAA) >> 1)
    i = ((i & 0x33333333) << 2) | ((i & 0xCCCCCCCC) >> 2)
    i = ((i & 0x0F0F0F0F) << 4) | ((i & 0xF0F0F0F0) >> 4)
    i = ((i & 0x00FF00FF) << 8) | ((i & 0xFF00FF00) >> 8)
    return (i.astype(np.float64) + 0.5) / 2.0**32


def hammersley(n: int) -> np.ndarray:
    """(n, 2) float32: xi1 = (i + 0.5) / n, xi2 = the base-2 radical inverse of i."""
    i = np.arange(n)
    return np.stack([(i + 0.5) / n, radical_inverse_base2(i)], axis=1).astype(np.float32)


def r2(n: int) -> np.ndarray:
    """(n, 2) float32 of Roberts' R2 sequence: every contiguous run of it is evenly spread,
    so any number of trailing samples forms a good set."""
    g = 1.32471795724474602596  # plastic number
    i = np.arange(1, n + 1)[:, None]
    return np.mod(0.5 + i * np.array([1 / g, 1 / g**2]), 1.0).astype(np.float32)


BAYER4 = (0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5)
BAYER2 = (0, 2, 3, 1)


def set_shifts() -> np.ndarray:
    """(20, 2) Cranley-Patterson shifts: 16 for the 4x4 interleave, then 4 for the 2x2."""
    shifts = []
    for table in (BAYER4, BAYER2):
        sets = len(table)
        shifts += [((b + 0.5) / sets, (b * 0.6180339887) % 1.0) for b in table]
    return np.array(shifts)


def sample_pattern(samples: int, local: int) -> np.ndarray:
    """(20, samples, 4) float32, one row per interleaved set (see shaders/indirect.frag):
    xy the local polar offset for unit radius from the Hammersley set of ``local`` points,
    zw the global R2 point, both after the set's shift, so the shader needs no trigonometry."""
    base_local = hammersley(max(local, 1)).astype(np.float64)
    base_global = r2(samples).astype(np.float64)
    rows = np.zeros((20, samples, 4))
    for row, shift in enumerate(set_shifts()):
        xi = np.mod(base_local + shift, 1.0)
        polar = xi[:, :1] * np.stack([np.sin(2 * np.pi * xi[:, 1]),
                                      np.cos(2 * np.pi * xi[:, 1])], axis=1)
        rows[row, :local, :2] = polar[:local]
        rows[row, :, 2:] = np.mod(base_global + shift, 1.0)
    return rows.astype(np.float32)
