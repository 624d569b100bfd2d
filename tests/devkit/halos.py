"""The halo room's floor bands (tests/devkit/scenes/halo_room.py) as pixel masks, through
Blender's ray casts: per box, the floor pixels whose point lies within halo_room.BAND of
the box's base and outside it, where light passing through the box shows (issue 14).
Imports bpy."""
from __future__ import annotations

import numpy as np

from . import reference as R
from .scenes import halo_room


def world_hits(sc=None):
    """World position (H, W, 3, NaN on a miss) and object name per pixel centre."""
    import bpy
    from mathutils import Vector
    sc = sc or bpy.context.scene
    depsgraph = bpy.context.evaluated_depsgraph_get()
    origin, d = R.pixel_rays(sc)
    pos = np.full(d.shape, np.nan)
    names = np.empty(d.shape[:2], object)
    o = Vector(origin)
    for j in range(d.shape[0]):
        for i in range(d.shape[1]):
            hit, loc, _, _, ob, _ = sc.ray_cast(depsgraph, o, Vector(d[j, i]))
            if hit:
                pos[j, i], names[j, i] = loc, ob.name
    return pos, names


def bands(resolution: int) -> dict:
    """Box name -> (H, W) mask of its floor band; builds the halo room."""
    halo_room.build(resolution)
    pos, names = world_hits()
    floor = names == halo_room.FLOOR
    out = {}
    for box in halo_room.BOXES:
        dist = halo_room.footprint_distance(box, pos[..., 0], pos[..., 1])
        out[box] = floor & (dist > 0.005) & (dist <= halo_room.BAND)
    return out
