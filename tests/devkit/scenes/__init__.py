"""Procedural fidelity scenes, built with bpy from an empty file (no .blend files in git).

Each builder takes the square resolution in pixels and leaves the built scene as
`bpy.context.scene`. The reference cache hashes a builder's module source plus `_common`
and the modules it lists in ``SOURCES``.
"""
from . import (area_mesh, cornell, disk_wall, point_room, pole_sun, shadow_shapes, soft_light,
               spheres_area, spheres_spot, sun_room, textured_sun)

SCENES = {
    "cornell_spot": cornell,
    "sun_room": sun_room,
    "point_room": point_room,
    "shadow_shapes": shadow_shapes,
    "soft_light": soft_light,
    # issue 13: direct light against anti-aliased references
    "area_mesh": area_mesh,
    "pole_sun": pole_sun,
    "disk_wall": disk_wall,
    "textured_sun": textured_sun,
    # issue 15: Principled specular, dielectric and metal rows of roughness 0.1-0.9
    "spheres_spot": spheres_spot,
    "spheres_area": spheres_area,
}


def build(name: str, resolution: int = 128):
    if name not in SCENES:
        raise KeyError(f"unknown fidelity scene '{name}', choose one of {sorted(SCENES)}")
    SCENES[name].build(resolution)
