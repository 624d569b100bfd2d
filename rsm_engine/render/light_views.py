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


def light_size(light: Light) -> float:
    """What widens the light's penumbrae, as direct.frag takes it: the diameter of its disc
    in metres (point and spot: twice the radius; area: the disc of the same area), or for
    the sun 2 tan(angle / 2), its disc's diameter per metre of distance."""
    if light.type == "SUN":
        return 2.0 * math.tan(min(max(light.angle, 0.0), math.radians(179.0)) * 0.5)
    if light.type == "AREA":
        return 2.0 * math.sqrt(max(light.area, 0.0) / math.pi)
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


def light_view(light: Light, bounds, size: int) -> LightView:
    lo, hi = (np.asarray(b, np.float64) for b in bounds)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (lo[2], hi[2])])
    scene_size = max(float(np.linalg.norm(hi - lo)), 1e-3)

    if light.type == "SUN":
        direction = light.direction
        center = 0.5 * (lo + hi)
        rot = look_along(center, direction)
        local = corners @ rot[:3, :3].T + rot[:3, 3]
        margin = 0.01 * scene_size
        l, b, zmin = local.min(axis=0) - margin
        r, t, zmax = local.max(axis=0) + margin
        # Put the eye behind everything so depths start at 0 on the near plane.
        eye = center - direction * zmax
        view = look_along(eye, direction)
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
