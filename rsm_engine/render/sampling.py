"""The interleaved sample sets of the RSM gather. shaders/indirect.frag computes each
sample itself (a golden-ratio lattice for the local polar offsets, Roberts' R2 sequence for
the global points, both stratified, so far fewer samples reach a given error than with
independent random numbers); each set only differs by its Cranley-Patterson shift: one
of the 16 below for a dense gather, a per-pixel one elsewhere (pixel_shift in the shader)."""
from __future__ import annotations

import numpy as np

BAYER4 = (0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5)


def set_shifts() -> np.ndarray:
    """(16, 2) Cranley-Patterson shifts for the 4x4 interleave of a dense gather, ordered by
    a Bayer matrix so that any 2x2 block of pixels has shifts spread over [0, 1)."""
    return np.array([((b + 0.5) / 16, (b * 0.6180339887) % 1.0) for b in BAYER4])
