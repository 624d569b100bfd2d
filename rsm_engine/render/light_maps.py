"""A light's maps: the reflective shadow map (position, normal, flux) and the variance
shadow map's moments, rendered from the light (light_view.frag) into a 2D map or a cube
map's 6 faces; the RSM reduced to the two levels the gather reads (rsm_reduce.frag); the
moments blurred (blur.frag, blur_cube.frag) and mipmapped for soft shadows."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .brdf_tables import brdf_textures
from .light_views import (LightView, emitter, emitter_define, emitter_uniforms, light_size,
                          light_view, uses_cube)
from .targets import set_uniforms
from .uniforms import LIGHT_TYPE_IDS, light_uniforms, set_material

if TYPE_CHECKING:
    from .emitter_views import EmitterViews
    from .frame import Device, Frame, Geometry
    from .targets import Cube, Target

# Light-map attachments: position + texel area, normal, reflected flux, moments.
LIGHT_MAP_FORMATS = ((4, "f4"), (4, "f4"), (4, "f4"), (2, "f4"))
RSM_ATTACHMENTS = ("position", "normal", "flux")
MIN_MAP_EDGE = 16
# An area light's flux on each patch from its whole emitter (light_view.frag's
# POLYGON_EMITTER); False, a study switch: from its centre as a point, as before 2026-12-24.
EMITTER_FLUX = True
KEPT_PREFIX = "kept_moments/"  # the pool's names of moments kept for a second direct pass
GLOBAL_MAP_DIVISOR = 4  # the global samples' map is this many times coarser than the local's
# The local samples beyond the near field read a map half as fine as the bounce map, but
# none coarser than this (a Bounce Map Size of 512 or less has no mid level).
MID_MAP_MIN = 512
# The share of the local samples' radius (and so of the samples) that reads the bounce map
# itself, the rest the mid level (rsm_edges); a study switch, off (docs/design.md).
NEAR_SHARE = 1.0
# the levels whose clusters emit their normals' spread (rsm_reduce.frag); a study switch
NORMAL_SPREAD = ("rsm_local", "rsm_mid", "rsm_global")
# rsm_reduce.frag: a cluster whose mean floats in front of a member (several layers: a
# pole's edge and the floor far behind it) takes the shape of the layer with most of its
# flux, a layer being the members within LAYER_PLANE sizes of its brightest member's plane
# ({}: the mean of all, as before 2026-12-24; docs/design.md "Clusters of several layers");
# a study may add SPLIT_FLOAT, the float that splits in member sizes (1; "The pole's foot")
LAYERS = {"LAYERS": 1, "LAYER_PLANE": 2.0}
LAYER_LEVELS = ("rsm_local", "rsm_mid", "rsm_global")  # the levels LAYERS applies to
# The levels whose several-layer clusters take a layer with the chance of its share of the
# flux (a fixed hash), not the majority, where the other layer lies more than CHANCE_APART
# of the brightest member's sizes off its plane, keeping its own colour scaled to the whole
# flux's sum (docs/design.md "The 512 level's layer by chance, where its layers lie apart";
# the global level stays on the majority: "Where a rolled pole's light goes"); with
# BOTH_LAYERS the layer so taken is the first, and the other is kept too.
LAYER_CHANCE = ("rsm_local",)
# The levels whose several-layer clusters keep both layers (2D maps; 3 more attachments):
# one layer with the whole flux put a lit wall's light on the floor at its foot, or the
# floor's on the wall, cluster by cluster: teeth (docs/design.md "The teeth along a block's
# base"). The first keeps the whole flux (alpha 1, 2 if kept by chance: there is another),
# read by the samples as before; near_texels.glsl reads each layer with its own.
BOTH_LAYERS = ("rsm_local",)
OTHER_EACH_SAMPLE = False  # study: each its own flux in every sample (+20-37% instructions)
CHANCE_APART = 3.0
STUDY_DEFINES = {}  # study: {level name: {define: value}} for its reduce
# study defines for the chance levels' reduce (CHANCE_SEED: other coins; CHANCE_WHOLE: the
# layer taken by chance gets the whole rgb flux, as at first)
CHANCE_DEFINES = {}
SPREAD_AREAS = 1.0  # study switch: how far a cluster's mean may float, in member texel sizes
# ... and the share of that where the mean also lies behind a member's surface (two surfaces
# apart: a pole's lowest edge and the floor behind it; 1: as before 2026-12-24; rsm_reduce.frag,
# docs/design.md "Two surfaces apart in one cluster")
SPREAD_BEHIND = 0.25
# Study switch (1, off): a sun or spot map's bounce texels drawn at this many times the
# shadow map's edge, then reduced (docs/design.md "The pole's edge texels: which facet a
# texel centre lands on").
RSM_SUPERSAMPLE = 1
# A sun or spot map's texels with their coverage (rsm_coverage.frag): the normals also drawn
# with this many samples a texel (0: off; a device with fewer draws none), a texel's flux and
# mean normal from its centre's surface's points inside it, other surfaces' points given to
# the neighbours on them (docs/design.md "The pole's edge texels with their coverage");
# COVER_COS: normals this alike are one surface (87 degrees: a crease's faces are not).
RSM_COVERAGE = 4
COVERAGE_MAX_EDGE = 1024  # larger maps draw none (their multisample target: 64 MiB at 1024)
COVER_COS = 0.05
COVER_DEFINES = {}  # study defines of rsm_coverage.frag


@dataclass(frozen=True)
class Rsm:
    """One level of a reflective shadow map: 2D textures, or cube maps of 6 faces."""

    position: object  # xyz + the texel's area
    normal: object  # w 0: no surface
    flux: object
    edge: int  # texels per edge (per face for cubes)
    other_layer: tuple = ()  # BOTH_LAYERS: the other layer's position, normal, flux


@dataclass(frozen=True)
class ShadowMap:
    """What the direct pass reads of one light: where its map looks from, and its
    blurred (and, for soft shadows, mipmapped) VSM moments."""

    view: LightView
    moments: object  # 2D texture or cube map
    views: EmitterViews | None = None  # the depth maps over the emitter (emitter_views.py)


@dataclass(frozen=True)
class LightMaps:
    """What the direct and indirect passes read of one light."""

    view: LightView
    local_rsm: Rsm  # the bounce map, which the local samples near x's projection read
    mid_rsm: Rsm  # the map the farther local samples read (local_rsm where as coarse)
    global_rsm: Rsm  # the coarser map the global samples read (local_rsm where as coarse)
    moments: object  # the VSM moments texture (2D or cube), blurred after blur_moments
    moments_cube: Cube | None  # the cube map holding them, for cube lights

    @property
    def shadow(self) -> ShadowMap:
        return ShadowMap(self.view, self.moments)


def shadow_map_edge(frame: Frame, light) -> int:
    """The light's map edge (a cube face's for cubes), clamped to what the device allows."""
    size = int(light.shadow_map_size or frame.settings.shadow_map_size)
    if size > frame.shadow_map_limit:
        frame.warn(f"Shadow map size {size} of light '{light.name}' clamped to "
                   f"{frame.shadow_map_limit}, the largest this OpenGL device allows")
        size = frame.shadow_map_limit
    size = max(size, MIN_MAP_EDGE)
    return max(size // 2, MIN_MAP_EDGE) if uses_cube(light) else size


def rsm_edges(view: LightView, settings) -> tuple:
    """(local, mid, global): the edges of the three reflective shadow maps the gather reads
    (a cube face's for cubes): the local samples' near x's projection (the bounce map size,
    at most the shadow map's), the farther local samples' (with NEAR_SHARE < 1 half of it,
    no coarser than MID_MAP_MIN; else the bounce map) and the global samples'
    (GLOBAL_MAP_DIVISOR times coarser than local)."""
    size = max(int(settings.bounce_map_size), MIN_MAP_EDGE)
    mid_size = max(size // 2, min(size, MID_MAP_MIN)) if NEAR_SHARE < 1.0 else size

    def edge(s):
        return min(max(s // 2, MIN_MAP_EDGE) if view.cube else s, view.size)

    local, mid = edge(size), min(edge(mid_size), edge(size))
    return local, mid, max(local // GLOBAL_MAP_DIVISOR, min(local, MIN_MAP_EDGE))


def render_light_maps(device: Device, frame: Frame, geometry: Geometry, light,
                      keep: str = "") -> LightMaps:
    """The light's maps, through the targets every light reuses (so they are valid until
    the next light's); with ``keep``, a cube light's moments go to a cube map of their own
    named after it, which the film's second direct pass reads (renderer.py)."""
    view = light_view(light, geometry.bounds, shadow_map_edge(frame, light))
    # an area light's flux from the whole emitter (light_view.frag), as its direct light
    polygon = EMITTER_FLUX and emitter(light) == "POLYGON"
    defines = dict(**frame.textures_define(), **frame.material_define(),
                   **frame.surface_define(), **(emitter_define(light) if polygon else {}),
                   LIGHT_TYPE=LIGHT_TYPE_IDS[light.type],
                   **({"SPOT_DISC": 1} if light.type == "SPOT"
                      and emitter(light) != "POINT" else {}))
    programs = [device.programs.get("scene.vert", "light_view.frag", **defines)]
    if (RSM_COVERAGE and not view.cube and view.size <= COVERAGE_MAX_EDGE
            and device.ctx.max_samples >= RSM_COVERAGE):
        programs.append(device.programs.get("scene.vert", "light_view.frag", **defines,
                                            COVERAGE_SAMPLES=1))
    # closures set up per pixel need Cycles' tables
    tables = brdf_textures(device) if frame.pixel_closures else None
    for program in programs:
        if polygon:
            emitted = emitter_uniforms(light)
            set_uniforms(program, **{k: emitted[k] for k in
                                     ("u_emitter_radiance", "u_emitter_u", "u_emitter_v")})
        set_uniforms(program, **light_uniforms(view, frame.settings),
                     u_texel_size=view.texel_size, u_texel_height=view.texel_height)
    edge = view.size
    target = device.targets.target("light_map", (edge, edge), LIGHT_MAP_FORMATS, depth=True)
    device.ctx.depth_func = "<"

    def draw_face(face, target=target, program=programs[0]):
        """The casters seen through one face (or the one 2D map) into ``target``."""
        target.fbo.use()
        target.fbo.clear(depth=1.0)
        device.ctx.enable(moderngl.DEPTH_TEST)
        set_uniforms(program, u_view_proj=view.view_proj(face), u_light_view=view.views[face])

        def set_surface(material):
            set_material(program, material, device.geometry, tables)
            if frame.specular:
                set_uniforms(program, **geometry.materials.rsm_uniforms(material))

        device.geometry.draw(program, geometry.casters, set_surface)
        device.ctx.disable(moderngl.DEPTH_TEST)

    edges = rsm_edges(view, frame.settings)
    if not view.cube:
        draw_face(0)
        fine = target
        if len(programs) > 1:
            fine = _with_coverage(device, target, lambda ms: draw_face(0, ms, programs[1]))
        if RSM_SUPERSAMPLE > 1:
            k = RSM_SUPERSAMPLE
            fine = device.targets.target("light_map_fine", (edge * k, edge * k),
                                         LIGHT_MAP_FORMATS, depth=True)
            set_uniforms(programs[0], u_texel_size=view.texel_size / k,
                         u_texel_height=view.texel_height / k)
            draw_face(0, fine)
        levels = reduce_rsm(device, fine, edges, BOTH_LAYERS)
        return LightMaps(view, *(_rsm_of(m, e) for m, e in zip(levels, edges)),
                         target.textures[3], None)
    return _cube_maps(device, view, target, draw_face, edges, keep)


@dataclass(frozen=True)
class MapTextures:  # a light map's position, normal, flux as reduce_rsm reads a target's
    textures: tuple
    size: tuple


def _with_coverage(device, target, draw) -> MapTextures:
    """The light map ``target`` with each texel's coverage (rsm_coverage.frag): the
    normals drawn again (``draw``) into a multisample target, then resolved into new
    normals and flux (the positions are the target's)."""
    edge = target.size[0]
    ms = device.targets.target("light_map_samples", (edge, edge), LIGHT_MAP_FORMATS[1:2],
                               depth=True, samples=RSM_COVERAGE)
    draw(ms)
    out = device.targets.target("light_map_coverage", (edge, edge), LIGHT_MAP_FORMATS[1:3])
    program = device.programs.get("fullscreen.vert", "rsm_coverage.frag",
                                  SAMPLES=RSM_COVERAGE, COVER_COS=float(COVER_COS),
                                  **COVER_DEFINES)
    device.targets.draw_fullscreen(program, out, u_normal=target.textures[1],
                                   u_flux=target.textures[2],
                                   u_ms_normal=ms.textures[0])
    return MapTextures((target.textures[0], *out.textures), target.size)


def _rsm_of(target: Target, edge) -> Rsm:
    both = len(target.textures) == 6  # a level with both layers (a light map's 4th: moments)
    return Rsm(*target.textures[:3], edge, tuple(target.textures[3:6]) if both else ())


def _cube_maps(device, view, target, draw_face, edges, keep) -> LightMaps:
    """The 6 faces drawn one after the other into the 2D ``target``, each reduced there
    and copied into its face of the cube maps (a level as fine as the one before it is
    that one)."""
    pool = device.targets
    moments = pool.cube(kept_name(view, keep) if keep else "cube_moments", view.size, 2, True)
    names = ("cube_", "cube_mid_", "cube_global_")
    cubes = [[pool.cube(f"{prefix}{name}", edge, 4, False) for name in RSM_ATTACHMENTS]
             if i == 0 or edge < edges[i - 1] else None
             for i, (prefix, edge) in enumerate(zip(names, edges))]
    for face in range(6):
        draw_face(face)
        moments.copy_face(face, target, 3, 2)
        for level, level_cubes in zip(reduce_rsm(device, target, edges), cubes):
            for attachment in range(len(RSM_ATTACHMENTS)) if level_cubes else ():
                level_cubes[attachment].copy_face(face, level, attachment, 4)
    rsms = []
    for level_cubes, edge in zip(cubes, edges):
        rsms.append(Rsm(*(cube.texture for cube in level_cubes), edge) if level_cubes
                    else rsms[-1])
    return LightMaps(view, *rsms, moments.texture, moments)


def reduce_rsm(device: Device, light_map: Target, edges, both_layers=()) -> tuple:
    """The light map's position, normal and flux reduced to each of ``edges`` (local, mid,
    global) in turn, each from the one before (rsm_reduce.frag); an edge equal to its
    source's reuses the source. The levels named in ``both_layers`` (with LAYERS) have
    three more attachments, the other layer's."""
    levels, source = [], light_map
    for name, edge in zip(("rsm_local", "rsm_mid", "rsm_global"), edges):
        if edge < source.size[0]:
            other = len(source.textures) == 6 and OTHER_EACH_SAMPLE  # two members a texel
            if other and source.size[0] % edge:  # they need RATIO: from the light's map
                source, other = light_map, False
            both = bool(name in both_layers and name in LAYER_LEVELS and LAYERS)
            reduced = device.targets.target(name, (edge, edge),
                                            LIGHT_MAP_FORMATS[:3] * (1 + both))
            program = device.programs.get("fullscreen.vert", "rsm_reduce.frag",
                                          **_reduce_defines(name, both, other),
                                          **_ratio_define(source.size[0], edge))
            set_uniforms(program, u_coarse_size=edge)
            names = ("u_position", "u_normal", "u_flux") + (
                ("u_other_position", "u_other_normal", "u_other_flux") if other else ())
            device.targets.draw_fullscreen(program, reduced, **dict(zip(names, source.textures)))
            source = reduced
        levels.append(source)
    return tuple(levels)


def _reduce_defines(name, both, other) -> dict:
    """rsm_reduce.frag's defines for the level ``name`` (both: it keeps both layers; other:
    its source does)."""
    defines = dict(LAYERS) if name in LAYER_LEVELS else {}
    if name in NORMAL_SPREAD:
        defines.update(NORMAL_SPREAD=1, SPREAD_AREAS=float(SPREAD_AREAS),
                       SPREAD_BEHIND=float(SPREAD_BEHIND))
    if both:
        defines["BOTH_LAYERS"] = 1
    if both and not OTHER_EACH_SAMPLE:
        defines["FIRST_WHOLE"] = 1
    if name in LAYER_CHANCE and not (both and OTHER_EACH_SAMPLE):
        defines.update(LAYER_CHANCE=1, CHANCE_APART=float(CHANCE_APART), **CHANCE_DEFINES)
    if other:
        defines["OTHER_MEMBERS"] = 1
    return dict(defines, **STUDY_DEFINES.get(name, {}))


def _ratio_define(fine: int, coarse: int) -> dict:
    """RATIO where each coarse texel holds exactly ratio x ratio fine ones (the loops over
    them unroll; the same members in the same order, so the same sums), else none."""
    return {"RATIO": fine // coarse} if fine % coarse == 0 else {}


# -- the moments' blur ---------------------------------------------------------------------
def blur_radius(light, settings) -> float:
    """The light's VSM blur radius in shadow-map texels."""
    return light.blur_radius if light.blur_radius >= 0 else settings.blur_radius


def penumbra_size(view: LightView, settings) -> float:
    """The light size direct.frag widens penumbrae by: 0 for a hard light, one that
    casts no shadow, or with soft shadows off."""
    light = view.light
    if not (settings.soft_shadows and light.cast_shadow):
        return 0.0
    return light_size(light)


def blur_kernel(radius):
    return int(math.ceil(radius)), max(radius * 0.5, 0.25)  # taps, sigma: radius = 2 sigma


def blur_moments(device: Device, frame: Frame, maps: LightMaps, keep: str = "") -> LightMaps:
    """Separable Gaussian over the moments: the maps with the blurred ones, mipmapped when
    the light's size softens its shadows (direct.frag); with ``keep``, a 2D light's go to
    a target of their own named after it, as render_light_maps does for cubes."""
    view, settings = maps.view, frame.settings
    radius = blur_radius(view.light, settings)
    moments = maps.moments
    # Level 0 only while blurring: the last frame's mip levels are stale.
    moments.filter = (moderngl.LINEAR, moderngl.LINEAR)
    if view.cube:
        if radius >= 0.5:
            _blur_cube(device, maps.moments_cube, view.size, radius)
    else:
        moments = _blur_2d(device, moments, view.size, radius, keep)
    if penumbra_size(view, settings) > 0.0:
        moments.build_mipmaps()
        moments.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    return replace(maps, moments=moments)


def _blur_2d(device, moments, edge, radius, keep):
    if radius < 0.5 and not keep:
        moments.filter = (moderngl.LINEAR, moderngl.LINEAR)
        return moments
    moments.filter = (moderngl.NEAREST, moderngl.NEAREST)
    # No blur but kept: copied by a blur of one tap.
    taps, sigma = blur_kernel(radius) if radius >= 0.5 else (0, 1.0)
    program = device.programs.get("fullscreen.vert", "blur.frag", TAPS=taps)
    temp = device.targets.target("blur_temp", (edge, edge), [(2, "f4")])
    out = device.targets.target(KEPT_PREFIX + "2d/" + keep if keep else "blur_out",
                                (edge, edge), [(2, "f4")])
    set_uniforms(program, u_sigma=sigma)
    for source, dest, step in ((moments, temp, (1.0 / edge, 0.0)),
                               (temp.textures[0], out, (0.0, 1.0 / edge))):
        set_uniforms(program, u_step=np.array(step))
        device.targets.draw_fullscreen(program, dest, u_source=source)
    out.textures[0].filter = (moderngl.LINEAR, moderngl.LINEAR)
    return out.textures[0]


def _blur_cube(device, moments: Cube, edge, radius):
    """Both axes over every face, through a second cube map: each face reads across its
    edges into its neighbours (blur_cube.frag)."""
    taps, sigma = blur_kernel(radius)
    program = device.programs.get("fullscreen.vert", "blur_cube.frag", TAPS=taps)
    temp = device.targets.cube("cube_blur_temp", edge, 2, True)
    face_target = device.targets.target("cube_blur_face", (edge, edge), [(2, "f4")])
    set_uniforms(program, u_sigma=sigma, u_face_size=float(edge))
    for axis, source, dest in ((0, moments, temp), (1, temp, moments)):
        for face in range(6):
            set_uniforms(program, u_face=face, u_axis=axis)
            device.targets.draw_fullscreen(program, face_target, u_source=source.texture)
            dest.copy_face(face, face_target, 0, 2)


def kept_name(view: LightView, keep: str) -> str:
    """The pool's name of a light's kept moments (render_light_maps, blur_moments)."""
    return KEPT_PREFIX + ("cube/" if view.cube else "2d/") + keep


def moments_bytes(edge, cube) -> int:
    """GPU memory of one light's moments (shadow_map_edge), with their mip levels."""
    return int(edge * edge * 8 * (6 if cube else 1) * 4 / 3)
