"""Pass: shadow views over the emitter. A light with a size (an area light, a spot light with a
radius) casts the penumbrae and contacts of its whole surface, which one shadow map from its
centre only estimates (PCSS: one mean blocker depth). Here its surface is split into
n x n strata (n^2 = Soft Shadow Samples), and the casters are rasterised into a depth map from each
stratum's centre (one tile each of an atlas); direct.frag (SOFT_VIEWS) averages their
depth tests, each weighted by the light that point sends to the receiver, which is what
Cycles' light sampling computes stochastically. Point lights with a radius (cube maps) and
the sun keep PCSS."""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .light_views import LightView, _axes, emitter
from .targets import set_uniforms
from .transforms import look_along, perspective
from .uniforms import set_material

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry

MAX_VIEW_GRID = 4  # strata per side: up to 16 views (direct.frag's SOFT_VIEWS)
MAX_PROBES = 12  # the strata tested first (emitter_views.glsl's u_view_probe)
MAX_VIEW_TAN = 2.5  # an area light's views see 68 degrees off its axis; past it, PCSS
MIN_TILE = 64
MAX_TILE = 1024
PREFIX = "emitter_views/"


@dataclass(frozen=True)
class EmitterViews:
    """The depth maps of one light's views over its emitter, as an atlas of tiles."""

    atlas: object  # depth texture with comparison (sampler2DShadow), grid^2 tiles
    depths: object  # the same depths as a float texture (sampler2D): the blockers' own
    view_proj: bytes  # mat4[grid^2], column-major float32: world to each tile's clip
    eyes: bytes  # vec3[grid^2]: the stratum centres, world space
    texel: float  # a tile's texel at unit distance along its axis, radians
    spacing: float  # the strata's spacing on the emitter, m
    grid: int  # strata per side
    probes: bytes  # int[MAX_PROBES]: the outermost strata, which direct.frag tests first
    depth_ab: tuple  # (a, b): a view's depth along its axis is b / (ndc depth + a)


def view_grid(settings) -> int:
    """Strata per side of the emitter: the square root of Soft Shadow Samples, 1 to 4."""
    return min(max(math.isqrt(max(int(settings.soft_shadow_samples), 1)), 1), MAX_VIEW_GRID)


def uses_emitter_views(view: LightView, settings) -> bool:
    """Lights that get views over their emitter: area lights with a size and spot lights
    with a radius, casting shadows, with soft shadows on and more than one sample."""
    light = view.light
    if not (settings.soft_shadows and light.cast_shadow and view_grid(settings) > 1):
        return False
    if light.type == "AREA":
        return emitter(light) == "POLYGON"
    return light.type == "SPOT" and light.radius > 0.0 and not view.cube


def stratum_points(light, n: int) -> np.ndarray:
    """(n^2, 3) the centres of n x n strata of the emitter, world space: a rectangle's
    grid; a disk's (or a spot's disc) by Shirley and Chiu's concentric map of the grid."""
    g = (np.arange(n) + 0.5) / n * 2.0 - 1.0
    a, b = (x.ravel() for x in np.meshgrid(g, g, indexing="xy"))
    if light.type == "AREA":
        ax, ay = _axes(light)
        hx, hy = 0.5 * float(light.size[0]), 0.5 * float(light.size[1])
        round_shape = light.shape in ("DISK", "ELLIPSE")
    else:  # a sphere: seen from any receiver, the disc facing it
        ax, ay = _perpendicular(light.direction)
        return light.position + float(light.radius) * (_ball_points(n) @ np.array(
            [ax, ay, light.direction]))
    if round_shape:
        a, b = _concentric(a, b)
    return light.position + np.outer(a * hx, ax) + np.outer(b * hy, ay)


def _ball_points(n: int) -> np.ndarray:
    """(n^2, 3) points in the unit ball whose projection onto any plane is close to
    uniform over the unit disc: points of the 3-sphere in R^4, uniform in Hopf coordinates
    (sin^2 eta stratified, the two angles on rotated lattices), with one coordinate dropped
    (Archimedes: the 3-sphere's uniform measure projects onto the plane's uniform disc)."""
    k = np.arange(n * n)
    i, j = k // n, k % n
    eta = np.arcsin(np.sqrt((i + 0.5) / n))
    xi1 = 2.0 * np.pi * (j + 0.5 * (i % 2)) / n
    xi2 = 2.0 * np.pi * ((j * (n // 2 + 1) + i) % n + 0.25) / n
    return np.stack([np.cos(eta) * np.cos(xi1), np.cos(eta) * np.sin(xi1),
                     np.sin(eta) * np.cos(xi2)], -1)


def _concentric(a, b):
    """Shirley-Chiu: the square [-1, 1]^2 onto the unit disc, equal areas to equal areas."""
    horizontal = np.abs(a) > np.abs(b)
    safe_a = np.where(a == 0.0, 1.0, a)
    safe_b = np.where(b == 0.0, 1.0, b)
    r = np.where(horizontal, a, b)
    phi = np.where(horizontal, math.pi / 4 * b / safe_a, math.pi / 2 - math.pi / 4 * a / safe_b)
    return r * np.cos(phi), r * np.sin(phi)


def _perpendicular(d):
    d = np.asarray(d, np.float64)
    u = np.cross(d, [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    return u, np.cross(d, u)


def view_tan(view: LightView) -> float:
    """Tangent of the views' half angle: an area light's MAX_VIEW_TAN, a spot's cone (a
    little wider: the views' eyes are off its centre)."""
    light = view.light
    if light.type == "AREA":
        return MAX_VIEW_TAN
    return min(math.tan(min(light.spot_size, math.radians(150.0)) * 0.5) * 1.05 + 0.05,
               2.0 * MAX_VIEW_TAN)


def tile_edge(view: LightView) -> int:
    """A tile's edge: a quarter of the light's shadow map (a cube face's half) edge."""
    edge = view.size * (2 if view.cube else 1) // 2
    return int(min(max(edge, MIN_TILE), MAX_TILE))


def render_emitter_views(device: Device, frame: Frame, geometry: Geometry, view: LightView,
                         keep: str = "") -> EmitterViews:
    """The casters' depth from each stratum centre into its tile of the atlas (kept under
    the light's name for the film's second direct pass with ``keep``)."""
    light = view.light
    n, tile = view_grid(frame.settings), tile_edge(view)
    tan_half = view_tan(view)
    eyes = stratum_points(light, n)
    far = float(view.depth_range)
    near = max(far * 1e-3, 1e-3)
    projection = perspective(tan_half, near, far)
    # the depths twice: to compare with (the depth attachment) and to read (a float copy:
    # the depth texture compares wherever it is sampled)
    target = device.targets.target(PREFIX + (keep or "frame"), (n * tile, n * tile),
                                   [(1, "f4")], depth=True)
    program = device.programs.get("scene.vert", "emitter_view.frag",
                                  **frame.textures_define(),
                                  **({"ALPHA": 1} if frame.cutout else {}))
    target.fbo.use()
    target.fbo.viewport = (0, 0, n * tile, n * tile)
    target.fbo.clear(red=1.0, depth=1.0)
    ctx = device.ctx
    ctx.enable(moderngl.DEPTH_TEST)
    ctx.depth_func = "<"
    ctx.polygon_offset = (1.0, 2.0)  # slope-scaled: a face's own depth test stays lit
    matrices = []
    try:
        for k, eye in enumerate(eyes):
            view_proj = projection @ look_along(eye, light.direction)
            matrices.append(view_proj)
            target.fbo.viewport = ((k % n) * tile, (k // n) * tile, tile, tile)
            set_uniforms(program, u_view_proj=view_proj)
            device.geometry.draw(program, geometry.casters,
                                 lambda material: set_material(program, material,
                                                               device.geometry))
    finally:
        ctx.polygon_offset = (0.0, 0.0)
        ctx.disable(moderngl.DEPTH_TEST)
        target.fbo.viewport = (0, 0, n * tile, n * tile)
    atlas = target.depth
    atlas.compare_func = "<="
    atlas.filter = (moderngl.LINEAR, moderngl.LINEAR)
    packed = np.ascontiguousarray(np.stack([m.T for m in matrices]), np.float32)
    return EmitterViews(atlas, target.textures[0], packed.tobytes(),
                        eyes.astype(np.float32).tobytes(),
                        2.0 * tan_half / tile, _spacing(light) / n, n, _probes(light, n),
                        (float(projection[2, 2]), float(projection[2, 3])))


def _probes(light, n: int) -> bytes:
    """The outermost strata, MAX_PROBES int slots (-1 past the last): a rectangle's (or a
    disk's) rim, its 4(n - 1) strata; a ball's 3n points nearest its equator (the first
    rows of _ball_points, largest cos eta: the outer ones of the disc under the spot).
    A blocker's outer penumbra covers an edge's middle before the corners: with only 4
    probes, the lit region's edge showed as a step in texels on the floor."""
    if light.type == "AREA":
        probes = [k for k in range(n * n)
                  if k % n in (0, n - 1) or k // n in (0, n - 1)]
    else:
        probes = list(range(min(3 * n, n * n)))
    probes += [-1] * (MAX_PROBES - len(probes))
    return np.array(probes, np.int32).tobytes()


def _spacing(light) -> float:
    """The emitter's size as one length, m: the spacing of n x n strata is this over n."""
    if light.type == "AREA":
        return math.sqrt(max(float(light.size[0]) * float(light.size[1]), 0.0))
    return 2.0 * float(light.radius)
