"""The global samples off the dominant plane (issue 14, the floors' waffle): a receiver
whose normal is the scene's dominant one (the map's largest set of lit global-level cells
sharing a flat normal, e.g. the floor) gets nothing from any of those cells, in both
cosines, wherever they lie; so for such a receiver the gather draws its global samples
uniformly over the other lit cells only, from a compacted list of them (built once per
light map), and both sets' balance heuristic reads that density (`GLOBAL_DENSITY`:
off_plane.glsl). Receivers with another normal keep the uniform draw, bit for bit."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import light_maps
from .targets import set_uniforms

if TYPE_CHECKING:
    from .frame import Device
    from .light_maps import LightMaps

# On by default; off only where a test or script measures the uniform draw (docs/design.md
# "The global samples off the dominant plane").
ENABLED = True
# The draw is used only where the plane holds at least MIN_SHARE of the lit cells: there
# the uniform draw wastes that share of an on-plane receiver's global samples (an open
# ground under the light: 0.91-0.99 on the fidelity scenes, the waffle's floors), and the
# list pays. In rooms (the bench's sun room 0.60, Cornell box 0.26, halo room 0.43) the
# gain is small and the per-sample cost is not: they keep the uniform draw, bit for bit.
MIN_SHARE = 0.8
# A cell (or receiver) is on the plane where its unit normal's cosine to the plane's is
# above NORMAL_COS (0.8 degrees) and, for a cell, all its lit bounce-map texels' normals
# are within UNIFORM_COS of each other and without a spread (wrap below FLAT_WRAP; a flat
# cluster's is ~1e-6 from the reduce's bisection): a texel at an angle delta to the
# receiver's normal sends it at most ~delta^2 / 4 of a frontal texel's light (< 2e-4).
NORMAL_COS = 0.9999
UNIFORM_COS = 0.99995  # a cell's lit members' normals within 0.6 degrees of each other
FLAT_WRAP = 1e-4
BIN = 16.0  # the normals' histogram: components rounded to 1 / BIN
# The off-plane samples' march groups this many times as long as the gather's (1: as
# long; a study knob: the samples now carry light, so more of their groups are marched).
MARCH_STRIDE = 1  # a power of two
# The off-plane samples read the bounce map with the local samples' near field (False:
# the global level with the global samples' on-axis form, as the uniform draw reads it).
FINE = True
LIST_WIDTH = 256  # list entries per row
LIST_ROWS_STEP = 8  # the list's height in steps of this many rows (targets reused)


def dominant_normal(normal: np.ndarray, flux: np.ndarray):
    """(plane normal or None, on-plane mask, lit mask) of the cells as plane_cells.frag
    writes them: ``normal`` (..., 4), ``flux`` (..., 4)."""
    lit = flux[..., 0] > 0.0
    # flat: all lit members share one normal (within UNIFORM_COS) without a spread
    flat = lit & (normal[..., 3] > UNIFORM_COS) & (flux[..., 1] < FLAT_WRAP)
    if not flat.any():
        return None, np.zeros_like(lit), lit
    unit = normal[..., :3]
    # one integer key per rounded normal (np.unique over rows took 16 ms at 128^2)
    side = int(2 * BIN + 1)
    q = (np.rint(unit[flat] * BIN) + BIN).astype(np.int64)
    key = (q[:, 0] * side + q[:, 1]) * side + q[:, 2]
    members = unit[flat][key == np.argmax(np.bincount(key))]
    plane = members.mean(axis=0)
    plane /= np.linalg.norm(plane)
    on = flat & (unit @ plane.astype(np.float32) > NORMAL_COS)
    return plane, on, lit


def cells(device: Device, maps: LightMaps) -> tuple:
    """(defines, uniforms, textures) the gather adds; empty where off, where the plane holds
    less than MIN_SHARE of the lit cells, and where the bounce map's edge is not a whole
    multiple of the global level's (a cell's place then spans parts of texels)."""
    cube, edge, fine = maps.view.cube, maps.global_rsm.edge, maps.local_rsm.edge
    if not ENABLED or fine % edge:
        return {}, {}, {}
    faces = 6 if cube else 1
    target = device.targets.target("plane_cells", (faces * edge, edge),
                                   [(4, "f4"), (4, "f4"), (4, "f4")])
    rsm = maps.local_rsm
    # each layer with its own flux: both are members (else the first holds the whole flux)
    others = (dict(u_other_normal=rsm.other_layer[1], u_other_flux=rsm.other_layer[2])
              if rsm.other_layer and light_maps.OTHER_EACH_SAMPLE else {})
    program = device.programs.get("fullscreen.vert", "plane_cells.frag", RATIO=fine // edge,
                                  **({"CUBE": 1} if cube else {}),
                                  **({"OTHER_LAYER": 1} if others else {}))
    set_uniforms(program, u_edge=edge)
    device.targets.draw_fullscreen(program, target, u_normal=rsm.normal, u_flux=rsm.flux,
                                   **others)
    plane, on, lit = dominant_normal(target.read(0, 4), target.read(1, 4))
    if plane is None or on.sum() < MIN_SHARE * lit.sum():
        return {}, {}, {}
    where = target.read(2, 4)  # only where the list is built (a third of the read-back)
    off = lit & ~on
    count = int(off.sum())
    mask = device.targets.target("plane_mask", (faces * edge, edge), [(1, "f4")])
    mask.textures[0].write(off.astype(np.float32).tobytes())
    rows = max(-(-count // (LIST_WIDTH * LIST_ROWS_STEP)), 1) * LIST_ROWS_STEP
    entries = np.zeros((rows * LIST_WIDTH, 4), np.float32)
    entries[:count] = where[off]
    listed = device.targets.target("plane_list", (LIST_WIDTH, rows), [(4, "f4")])
    listed.textures[0].write(entries.tobytes())
    uniforms = dict(u_plane_normal=tuple(float(c) for c in plane), u_plane_cos=NORMAL_COS,
                    u_off_count=count,
                    u_off_scale=faces * edge * edge / count if count else 0.0)
    textures = dict(u_off_mask=mask.textures[0], u_off_list=listed.textures[0])
    defines = {"OFF_PLANE": 1}
    if not FINE:
        defines["OFF_PLANE_COARSE"] = 1
    if MARCH_STRIDE > 1:
        defines["OFF_PLANE_MARCH_STRIDE"] = int(MARCH_STRIDE)
    return defines, uniforms, textures
