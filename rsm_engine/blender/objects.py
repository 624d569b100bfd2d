# SPDX-License-Identifier: GPL-3.0-or-later
"""One Blender object -> a core Instance, Light or Camera. Shared by the full extraction and
the viewport's patches (extract.py), so both read an object the same way."""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..render.scene import Camera, Instance, Light
from .errors import ExtractError


# --------------------------------------------------------------------------- mesh instances

class Visibility(NamedTuple):
    camera: bool  # seen by the camera (Blender's visible_camera)
    shadow: bool  # casts shadows (visible_shadow)


def ray_visibility(obj, instancer=None) -> Visibility:
    """An object's ray visibility and, for an instance, its instancer's as well (as Cycles
    combines them)."""
    def visible(attr):
        seen = getattr(obj, attr, True)
        if instancer is not None:
            seen = seen and getattr(instancer, attr, True)
        return bool(seen)
    return Visibility(camera=visible("visible_camera"), shadow=visible("visible_shadow"))


def finite_matrix(matrix):
    """A world matrix as float64, or None when it is not finite (it would spoil the scene
    bounds every light's maps are fitted to)."""
    matrix = np.array(matrix, np.float64)
    return matrix if np.isfinite(matrix).all() else None


def mesh_instance(obj, mesh, matrix, materials, visibility) -> Instance:
    """``obj`` drawing scene mesh ``mesh`` at ``matrix`` (finite_matrix) with its slots'
    scene materials."""
    return Instance(mesh=mesh, matrix=matrix, materials=materials,
                    cast_shadow=visibility.shadow, visible_camera=visibility.camera,
                    name=obj.name)


# --------------------------------------------------------------------------- lights

def light_from_blender(obj, matrix) -> Light | None:
    """A point, sun, spot or area light object at ``matrix`` (its instance's), in the core's
    units (docs/light_units.md); None for another light type."""
    light = obj.data
    if light.type not in ('POINT', 'SUN', 'SPOT', 'AREA'):
        return None
    color = np.asarray(light.color[:3], np.float64)
    if getattr(light, "use_temperature", False):  # Blender 4.5+: blackbody tint
        color = color * np.asarray(light.temperature_color[:3], np.float64)
    # docs/light_units.md: Cycles scales by 2^exposure; an un-normalized area light's
    # energy is per square metre of its surface.
    power = float(light.energy) * 2.0 ** float(getattr(light, "exposure", 0.0))
    if light.type == 'AREA' and not getattr(light, "normalize", True):
        power *= area_light_area(light)
    radius, soft, angle, area = 0.0, True, 0.0, 0.0
    shape, size = "SQUARE", (0.0, 0.0)
    if light.type in ('POINT', 'SPOT'):
        radius = float(light.shadow_soft_size)
        soft = bool(getattr(light, "use_soft_falloff", True))
    elif light.type == 'SUN':
        angle = float(light.angle)
    else:  # the light's own size, in world units (its object's scale)
        scale = np.linalg.norm(np.asarray(matrix, np.float64)[:3, :2], axis=0)
        area = area_light_area(light) * float(scale[0] * scale[1])
        shape = light.shape
        size_x = float(light.size)
        size_y = float(light.size_y) if shape in ('RECTANGLE', 'ELLIPSE') else size_x
        size = (size_x * float(scale[0]), size_y * float(scale[1]))
    ours = getattr(light, "rsm_vsm", None)  # the per-light overrides
    return Light(
        type=light.type,
        matrix=np.array(matrix, np.float64),
        color=tuple(float(c) for c in color),
        power=power,
        spot_size=float(getattr(light, "spot_size", 0.785398)),
        spot_blend=float(getattr(light, "spot_blend", 0.15)),
        cast_shadow=bool(light.use_shadow),
        radius=radius,
        angle=angle,
        area=area,
        shape=shape,
        size=size,
        soft_falloff=soft,
        shadow_map_size=int(ours.shadow_map_size) if ours and ours.use_shadow_map_size else 0,
        blur_radius=float(ours.blur_radius) if ours and ours.use_blur_radius else -1.0,
        name=obj.name,
    )


def narrowed_spread(obj) -> bool:
    """Whether an area light's Spread is below 180 degrees, which Cycles renders as a
    concentrated beam and we as a plain (180 degree) emitter."""
    light = obj.data
    return light.type == 'AREA' and float(getattr(light, "spread", np.pi)) < np.pi - 1e-4


def light_is_finite(light) -> bool:
    """Whether a core Light's transform, colour, power and sizes are all finite."""
    values = (light.power, light.spot_size, light.spot_blend, light.radius, light.angle,
              light.area, *light.size, *light.color)
    return bool(np.isfinite(light.matrix).all() and np.isfinite(values).all())


def area_light_area(light) -> float:
    """Surface area of an area light in its local units (``size`` is a diameter for discs)."""
    size_x = float(light.size)
    size_y = float(light.size_y) if light.shape in ('RECTANGLE', 'ELLIPSE') else size_x
    return size_x * size_y * (np.pi / 4.0 if light.shape in ('DISK', 'ELLIPSE') else 1.0)


# --------------------------------------------------------------------------- cameras

def crop_matrix(window, width, height):
    """Clip-space matrix mapping the NDC sub-rectangle of ``window`` onto [-1, 1]^2."""
    x0, y0, x1, y1 = window
    nx0, nx1 = 2.0 * x0 / width - 1.0, 2.0 * x1 / width - 1.0
    ny0, ny1 = 2.0 * y0 / height - 1.0, 2.0 * y1 / height - 1.0
    crop = np.eye(4)
    crop[0, 0], crop[0, 3] = 2.0 / (nx1 - nx0), -(nx1 + nx0) / (nx1 - nx0)
    crop[1, 1], crop[1, 3] = 2.0 / (ny1 - ny0), -(ny1 + ny0) / (ny1 - ny0)
    return crop


def camera_from_blender(cam_obj, depsgraph, width, height, render, window=None) -> Camera:
    """The scene camera (or any object viewed through) for a width x height frame, cropped
    to the border ``window`` (extract.border_pixels) when there is one."""
    if cam_obj.type == 'CAMERA' and cam_obj.data.type == 'PANO':
        raise ExtractError(f"Camera '{cam_obj.name}': panoramic cameras are not supported by "
                           f"RSM + VSM; use a perspective or orthographic camera")
    proj = np.array(cam_obj.calc_matrix_camera(
        depsgraph, x=int(width), y=int(height),
        scale_x=float(render.pixel_aspect_x), scale_y=float(render.pixel_aspect_y)), np.float64)
    if window is not None:
        proj = crop_matrix(window, width, height) @ proj
    # Blender renders from the camera matrix with its scale removed.
    matrix = np.array(cam_obj.matrix_world, np.float64)
    scale = np.linalg.norm(matrix[:3, :3], axis=0)
    if not (np.isfinite(matrix).all() and np.all(scale > 0)):
        raise ExtractError(f"Camera '{cam_obj.name}' has a zero, NaN or infinite scale, "
                           f"rotation or location; fix its transform")
    matrix[:3, :3] /= scale
    if abs(np.linalg.det(matrix[:3, :3])) < 1e-9 or not np.isfinite(proj).all():
        raise ExtractError(f"Camera '{cam_obj.name}' has a degenerate transform or lens; "
                           f"fix its rotation, scale and lens settings")
    clip_start, clip_end = 0.1, 100.0
    if cam_obj.type == 'CAMERA':
        clip_start, clip_end = float(cam_obj.data.clip_start), float(cam_obj.data.clip_end)
    return Camera(view_matrix=np.linalg.inv(matrix), projection_matrix=proj,
                  clip_start=clip_start, clip_end=clip_end)
