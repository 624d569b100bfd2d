"""Uniforms that more than one pass sets: a light's, a material's base colour, the size of
a pixel in the scene (same_surface.glsl's)."""
from __future__ import annotations

import numpy as np

from .light_views import LightView, intensity_factor, spot_smooth
from .targets import bind_textures, set_uniforms

LIGHT_TYPE_IDS = {"POINT": 0, "SUN": 1, "SPOT": 2, "AREA": 3}  # lights.glsl's


def light_uniforms(view: LightView, settings) -> dict:
    """lights.glsl's uniforms for one light seen from its maps."""
    light = view.light
    cos_half, smooth = spot_smooth(light)
    radius2 = light.radius ** 2 if light.soft_falloff and light.type != "SUN" else 0.0
    return dict(
        u_light_type=LIGHT_TYPE_IDS[light.type],
        u_light_pos=np.asarray(view.origin, np.float64),
        u_light_dir=light.direction,
        u_light_intensity=np.asarray(light.color[:3], np.float64) * intensity_factor(light),
        u_spot_cos_half=cos_half if light.type == "SPOT" else -2.0,
        u_spot_smooth=smooth,
        u_depth_range=float(view.depth_range),
        u_min_variance=float(settings.min_variance),
        u_bleed_reduction=float(min(max(settings.light_bleed_reduction, 0.0), 0.99)),
        u_radius2=radius2,
    )


def cube_define(view: LightView) -> dict:
    """The program variant for cube-mapped lights."""
    return {"CUBE": 1} if view.cube else {}


def set_base_color(program, material, geometry):
    """A material's base colour for surface.glsl: its image (from the GeometryCache), or the
    plain colour."""
    image = material.base_color_texture
    set_uniforms(program, u_albedo=np.asarray(material.base_color[:3], np.float64),
                 u_textured=image is not None)
    if image is not None:
        bind_textures(program, u_base_texture=geometry.image(image))


def footprint(frame) -> dict:
    """World size of a pixel at depth 1 (perspective) or the pixel size (ortho)."""
    camera = frame.scene.camera
    proj = np.asarray(camera.projection_matrix, np.float64)
    return dict(u_footprint=2.0 / (proj[1, 1] * frame.size[1]), u_ortho=camera.is_ortho)
