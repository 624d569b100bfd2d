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


def sample_pattern(samples: int, local: int) -> np.ndarray:
    """(samples, 4) float32: xy the local Hammersley set of ``local`` points (padded), zw
    the global R2 set."""
    pattern = np.zeros((samples, 4), np.float32)
    if local:
        pattern[:local, :2] = hammersley(local)
    pattern[:, 2:] = r2(samples)
    return pattern
