"""The interleaved sample sets of the RSM gather. shaders/indirect.frag computes each
sample itself (a golden-ratio lattice for the local polar offsets, Roberts' R2 sequence for
the global points, both stratified, so far fewer samples reach a given error than with
independent random numbers); each set only differs by the Cranley-Patterson shift below."""
from __future__ import annotations

import numpy as np

BAYER4 = (0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5)
BAYER2 = (0, 2, 3, 1)


def set_shifts() -> np.ndarray:
    """(20, 2) Cranley-Patterson shifts: 16 for the 4x4 interleave, then 4 for the 2x2.
    Ordered by a Bayer matrix, so any 2x2 block of pixels has shifts spread over [0, 1)."""
    shifts = []
    for table in (BAYER4, BAYER2):
        sets = len(table)
        shifts += [((b + 0.5) / sets, (b * 0.6180339887) % 1.0) for b in table]
    return np.array(shifts)
