"""The light tree's clusters for the bounce's global samples (issue 14): the global
samples' map cut into blocks, each block one cluster with its flux, mean position and
radius, mean normal and its spread (light_tree.frag); indirect.frag bounds each cluster's
light at the receiver and draws its global samples over the clusters in proportion to the
bounds (light_tree.glsl), so that on a floor lit only by the objects standing on it the
samples land on the objects rather than on the floor's own texels, which send it nothing."""
from __future__ import annotations

from typing import TYPE_CHECKING

from .targets import set_uniforms

if TYPE_CHECKING:
    from .frame import Device
    from .light_maps import LightMaps

# A study switch, off: the global samples are drawn uniformly over the map. On, it takes
# the waffle off the floors of area_mesh and spheres_area and lowers the bounce's error
# on 7 of the 12 scenes, but the bounce then costs 1.38x (sun room) / 1.29x (Cornell) its
# time before issue 14 at 1080p, against 1.21x / 1.09x without it (docs/design.md "The
# global samples' light tree"), over the bounce's budget of 1.25x.
ENABLED = False
EDGE_2D, EDGE_CUBE = 8, 4  # clusters per map edge: 64 on a 2D map, 96 on a cube map
# The tree's samples read the bounce map, as the local ones do (False: the global level,
# whose weaker near field the balance heuristic then weighs more where the tree sends the
# samples near x: shadow_shapes' bounce mean fell from 0.93 to 0.83 of Cycles').
FINE = True
MIX = 0.25  # the uniform part of the clusters' shares (light_tree.glsl)
FORMATS = ((4, "f4"), (4, "f4"), (4, "f4"))


def cluster_edge(edge: int, cube: bool) -> int:
    """Clusters per edge of a global level ``edge`` texels wide: the largest of EDGE_2D
    (EDGE_CUBE) or its halvings that divides it, so that every cluster is a whole block
    (a power of two: the shaders index the clusters with shifts)."""
    clusters = EDGE_CUBE if cube else EDGE_2D
    while clusters > 1 and edge % clusters:
        clusters //= 2
    return clusters


def clusters(device: Device, maps: LightMaps) -> tuple:
    """(defines, uniforms, textures) the gather adds for the light tree; empty where off."""
    if not ENABLED:
        return {}, {}, {}
    cube, edge = maps.view.cube, maps.global_rsm.edge
    count = cluster_edge(edge, cube)
    faces = 6 if cube else 1
    target = device.targets.target("light_tree", (faces * count, count), FORMATS)
    program = device.programs.get("fullscreen.vert", "light_tree.frag",
                                  **({"CUBE": 1} if cube else {}))
    set_uniforms(program, u_clusters=count, u_edge=edge)
    rsm = maps.global_rsm
    device.targets.draw_fullscreen(program, target, u_position=rsm.position,
                                   u_normal=rsm.normal, u_flux=rsm.flux)
    uniforms = dict(u_tree_edge=count, u_tree_log2=count.bit_length() - 1,
                    u_tree_count=faces * count * count,
                    u_tree_mix=MIX, u_tree_span=float(edge // count))
    textures = dict(zip(("u_tree_position", "u_tree_normal", "u_tree_flux"),
                        target.textures[:3]))
    return {"LIGHT_TREE": 1, **({"TREE_FINE": 1} if FINE else {})}, uniforms, textures
