"""Procedural fidelity scenes, built with bpy from an empty file (no .blend files in git).

Each builder takes the square resolution in pixels and leaves the built scene as
`bpy.context.scene`. The reference cache hashes a builder's module source plus `_common`
and the modules it lists in ``SOURCES``.
"""
from . import (area_mesh, cornell, disk_wall, halo_room, point_room, pole_sun, shadow_shapes,
               soft_light, spheres_area, spheres_spot, sun_room, textured_sun)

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
    # issue 14: light through objects shows as halos around the boxes' bases
    "halo_room": halo_room,
    # issue 15: Principled specular, dielectric and metal rows of roughness 0.1-0.9
    "spheres_spot": spheres_spot,
    "spheres_area": spheres_area,
}
# Scenes for single studies, with references like the suite's but outside its loops.
STUDY_SCENES: dict = {}


def module(name: str):
    """The builder module of a suite or study scene."""
    if name in SCENES:
        return SCENES[name]
    if name in STUDY_SCENES:
        return STUDY_SCENES[name]
    raise KeyError(f"unknown fidelity scene '{name}', choose one of "
                   f"{sorted(SCENES) + sorted(STUDY_SCENES)}")


def build(name: str, resolution: int = 128):
    module(name).build(resolution)
