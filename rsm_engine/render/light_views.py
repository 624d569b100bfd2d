"""Where each light's shadow and RSM maps look from, and the factors that put a Blender
light into physical units (see docs/light_units.md for the measurements against Cycles).

- Sun: one orthographic map fitted to the scene bounds.
- Spot up to 150 degrees: one perspective map covering the cone.
- Point, area, and wider spots: a cube map of 6 faces around the light.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .scene import Light
from .transforms import look_along, orthographic, perspective, view_from_rotation

MAX_SPOT_MAP_ANGLE = math.radians(150.0)  # wider cones go to a cube map

# GL cube face order (+X, -X, +Y, -Y, +Z, -Z); direction = s * ds + t * dt + d0, the same
# table as lights.glsl, so a face rendered into a 2D target lands as the cube face.
CUBE_FACES = (
    ((0, 0, -1), (0, -1, 0), (1, 0, 0)),
    ((0, 0, 1), (0, -1, 0), (-1, 0, 0)),
    ((1, 0, 0), (0, 0, 1), (0, 1, 0)),
    ((1, 0, 0), (0, 0, -1), (0, -1, 0)),
    ((1, 0, 0), (0, -1, 0), (0, 0, 1)),
    ((-1, 0, 0), (0, -1, 0), (0, 0, -1)),
)


@dataclass
class LightView:
    light: Light
    cube: bool
    size: int  # texels per map edge (per face for cubes)
    views: list  # world-to-light-view matrices: 1, or 6 faces
    projection: np.ndarray
    origin: np.ndarray  # local lights: the position; sun: a point on the near plane
    depth_range: float  # light depth that maps to moment depth 1
    texel_size: float  # spot/cube: texel width at unit distance; sun: metres
    texel_height: float

    def view_proj(self, face: int = 0) -> np.ndarray:
        return self.projection @ self.views[face]


def intensity_factor(light: Light) -> float:
    """Radiant intensity (W/sr, on-axis for area lights) per unit colour, or the sun's
    irradiance: point/spot P/(4 pi), area P/pi, sun S."""
    if light.type in ("POINT", "SPOT"):
        return light.power / (4.0 * math.pi)
    if light.type == "AREA":
        return light.power / math.pi
    return light.power


# direct.frag's emitters: how a light's size shades (docs/light_units.md)
EMITTERS = {"POINT": 0, "POLYGON": 1, "SPHERE": 2, "FACING_DISC": 3, "SUN_DISC": 4}
DISK_SIDES = 16  # a disk or ellipse as a polygon of its area: within 0.13% (an 8-gon: 57%)
MAX_SUN_ANGLE = math.radians(179.0)
# Below this radius (m) or sun angle (rad) a light is a point: its emitter's radiance would
# overflow float32, and it differs from the point's light by under 1e-12.
MIN_EMITTER_SIZE = 1e-6


def emitter(light: Light) -> str:
    """What direct.frag integrates over: a polygon for an area light with a size, a sphere
    (Soft Falloff off) or a disc facing the receiver (on) for a point or spot light with a
    radius, the sun's disc for an angle; else a point (the sun: a direction)."""
    if light.type == "AREA":
        return ("POLYGON" if min(light.size) > MIN_EMITTER_SIZE and _axes(light) is not None
                else "POINT")
    if light.type == "SUN":
        return "SUN_DISC" if light.angle > MIN_EMITTER_SIZE else "POINT"
    if light.radius > MIN_EMITTER_SIZE:
        return "FACING_DISC" if light.soft_falloff else "SPHERE"
    return "POINT"


def emitter_area(light: Light) -> float:
    """An area light's surface from its size, m^2 (a disk's and an ellipse's size are
    diameters)."""
    sx, sy = (max(float(v), 0.0) for v in light.size)
    return sx * sy * (math.pi / 4.0 if light.shape in ("DISK", "ELLIPSE") else 1.0)


def _axes(light: Light):
    """The light's local X and Y in world space, unit length, or None when degenerate."""
    m = np.asarray(light.matrix, np.float64)[:3, :2]
    norms = np.linalg.norm(m, axis=0)
    return None if np.any(norms < 1e-12) else (m[:, 0] / norms[0], m[:, 1] / norms[1])


def emitter_define(light: Light) -> dict:
    """direct.frag's program variant for the light's emitter (points compile neither)."""
    kind = emitter(light)
    if kind == "POINT":
        return {}
    if kind == "POLYGON":  # its value: the sides of the polygon (a loop bound, unrolled)
        return {"POLYGON_EMITTER": 4 if light.shape in ("SQUARE", "RECTANGLE") else DISK_SIDES}
    return {"CONE_EMITTER": 1}


def emitter_uniforms(light: Light) -> dict:
    """direct.frag's u_emitter_* uniforms: the emitter's shape and its surface's radiance
    (area: P/(pi A); a sphere or disc of radius r: P/(4 pi^2 r^2); the sun: S/(pi sin^2 of
    half its angle)), times the light's colour."""
    kind = emitter(light)
    intensity = np.asarray(light.color[:3], np.float64) * intensity_factor(light)
    out = dict(u_emitter=EMITTERS[kind], u_emitter_u=np.zeros(3), u_emitter_v=np.zeros(3),
               u_emitter_radius=0.0, u_emitter_radiance=np.zeros(3))
    if kind == "POLYGON":
        ax, ay = _axes(light)
        out.update(u_emitter_u=ax * 0.5 * float(light.size[0]),
                   u_emitter_v=ay * 0.5 * float(light.size[1]),
                   u_emitter_radiance=intensity / emitter_area(light))
    elif kind == "SUN_DISC":
        half = 0.5 * min(light.angle, MAX_SUN_ANGLE)
        out.update(u_emitter_radius=math.tan(half),
                   u_emitter_radiance=intensity / (math.pi * math.sin(half) ** 2))
    elif kind in ("SPHERE", "FACING_DISC"):
        out.update(u_emitter_radius=float(light.radius),
                   u_emitter_radiance=intensity / (math.pi * float(light.radius) ** 2))
    return out


def light_size(light: Light) -> float:
    """What widens the light's penumbrae, as direct.frag takes it: the diameter of its disc
    in metres (point and spot: twice the radius; area: the disc of the same area), or for
    the sun 2 tan(angle / 2), its disc's diameter per metre of distance."""
    if light.type == "SUN":
        return 2.0 * math.tan(min(max(light.angle, 0.0), math.radians(179.0)) * 0.5)
    if light.type == "AREA":
        area = light.area if light.area > 0.0 else emitter_area(light)
        return 2.0 * math.sqrt(max(area, 0.0) / math.pi)
    return 2.0 * max(light.radius, 0.0)


def spot_smooth(light: Light) -> tuple[float, float]:
    """(cos of the half angle, 1 / blend width in cosine) for Blender's smoothstep cone."""
    cos_half = math.cos(min(light.spot_size, math.pi) * 0.5)
    width = (1.0 - cos_half) * light.spot_blend
    return cos_half, (1.0 / width if width > 1e-9 else 0.0)


def cube_face_views(eye) -> list:
    """View matrices mapping each face's direction s*ds + t*dt + d0 to view (s, t, -1)."""
    views = []
    for ds, dt, d0 in CUBE_FACES:
        basis = np.array([ds, dt, d0], np.float64)  # rows; orthonormal
        views.append(view_from_rotation(np.diag([1.0, 1.0, -1.0]) @ basis, eye))
    return views


def uses_cube(light: Light) -> bool:
    return light.type in ("POINT", "AREA") or (
        light.type == "SPOT" and light.spot_size > MAX_SPOT_MAP_ANGLE)


# The sun map's roll about its axis (radians; a study switch, 0). Unrolled, a vertical
# pole or wall lies along the map's columns (look_along keeps world up), so every row
# covers the same whole number of texels and every row's edge texel centre lands on the
# same facet: shadow shapes' floor beside its pole 1.9x Cycles'. 0.1 gives the rows other
# phases (docs/design.md "Where a rolled pole's light goes": with the global level's layer
# by chance, light_maps.LAYER_CHANCE, shadow shapes 0.094 -> 0.087, pole sun 0.059 ->
# 0.054), but any roll (0.05-0.3) breaks the sun room ceiling's structure target (0.0093
# -> 0.0116-0.0158, test_bounce_structure.py: 0.01). Spot maps are not rolled: perspective
# turns verticals off the columns already, and rolled 0.1 soft light's mean fell to 0.969.
MAP_ROLL = 0.0
# The sun map's shift across its axis, in texels (s, t; a study switch, (0, 0)): the phase
# at which the map's texel centres sample a thin object's facets (docs/design.md "The
# pole's edge texels: which facet a texel centre lands on").
MAP_SHIFT = (0.0, 0.0)


def _rolled(view: np.ndarray) -> np.ndarray:
    """The world-to-view matrix turned by MAP_ROLL about the view's axis."""
    c, s = math.cos(MAP_ROLL), math.sin(MAP_ROLL)
    roll = np.eye(4)
    roll[:2, :2] = [[c, -s], [s, c]]
    return roll @ view


def light_view(light: Light, bounds, size: int) -> LightView:
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    scene_size = max(float(np.linalg.norm(hi - lo)), 1e-3)

    if light.type == "SUN":
        direction = light.direction
        center = 0.5 * (lo + hi)
        rot = _rolled(look_along(center, direction))
        local = corners @ rot[:3, :3].T + rot[:3, 3]
        margin = 0.01 * scene_size
        l, b, zmin = local.min(axis=0) - margin
        r, t, zmax = local.max(axis=0) + margin
        shift_s, shift_t = MAP_SHIFT[0] * (r - l) / size, MAP_SHIFT[1] * (t - b) / size
        l, r, b, t = l + shift_s, r + shift_s, b + shift_t, t + shift_t
        # Put the eye behind everything so depths start at 0 on the near plane.
        eye = center - direction * zmax
        view = _rolled(look_along(eye, direction))
        depth_range = zmax - zmin
        return LightView(light, False, size, [view], orthographic(l, r, b, t, 0.0, depth_range),
                         eye, depth_range, (r - l) / size, (t - b) / size)

    eye = light.position
    far = float(np.max(np.linalg.norm(corners - eye, axis=1))) * 1.01 + 1e-3
    near = max(far * 1e-4, 1e-5)
    if uses_cube(light):
        return LightView(light, True, size, cube_face_views(eye), perspective(1.0, near, far),
                         eye, far, 2.0 / size, 2.0 / size)
    tan_half = math.tan(light.spot_size * 0.5)
    view = look_along(eye, light.direction)
    return LightView(light, False, size, [view], perspective(tan_half, near, far), eye, far,
                     2.0 * tan_half / size, 2.0 * tan_half / size)
