"""Uniforms that more than one pass sets: a light's, a material's (surface.glsl), the size of
a pixel in the scene (same_surface.glsl's)."""
from __future__ import annotations

import numpy as np

from .light_views import LightView, emitter, intensity_factor, spot_smooth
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
        # a spot that shades as a disc (direct.frag's CONE_EMITTER): its cone averaged
        u_spot_radius=float(light.radius) if light.type == "SPOT"
        and emitter(light) != "POINT" else 0.0,
    )


def cube_define(view: LightView) -> dict:
    """The program variant for cube-mapped lights."""
    return {"CUBE": 1} if view.cube else {}


def set_material(program, material, geometry, tables=None):
    """A material's uniforms for surface.glsl: its base colour (its image, from the
    GeometryCache, or the plain colour) and its Principled or Glossy BSDF values (with
    images into Roughness and Metallic for PIXEL_CLOSURES programs, the normal map's for
    NORMAL_MAP ones, the alpha for ALPHA ones, the emission image for EMISSION_MAP ones,
    the bump's for BUMP ones).
    With
    ``tables`` (brdf_tables.brdf_textures, for SPECULAR programs) they are bound first and
    the image after them, so no two samplers share a unit."""
    image = material.base_color_texture
    roughness, metallic = material.roughness_texture, material.metallic_texture
    color = lambda c: np.asarray(c[:3], np.float64)  # noqa: E731
    set_uniforms(program, u_albedo=color(material.base_color), u_textured=image is not None,
                 u_roughness=float(material.roughness), u_metallic=float(material.metallic),
                 u_ior=float(material.ior),
                 u_specular_ior_level=float(material.specular_ior_level),
                 u_specular_tint=color(material.specular_tint),
                 u_coat_weight=float(material.coat_weight),
                 u_coat_roughness=float(material.coat_roughness),
                 u_coat_ior=float(material.coat_ior), u_coat_tint=color(material.coat_tint),
                 u_multiscatter=bool(material.multiscatter),
                 u_glossy_color=color(material.glossy_color),
                 u_glossy_weight=float(material.glossy_weight),
                 u_roughness_textured=roughness is not None,
                 u_metallic_textured=metallic is not None,
                 u_normal_mapped=material.normal_texture is not None,
                 u_normal_strength=float(material.normal_strength),
                 u_alpha=float(material.alpha),
                 u_alpha_textured=material.alpha_texture is not None,
                 u_emission_textured=material.emission_texture is not None,
                 u_emission_strength=float(material.emission_strength),
                 u_bumped=material.bump_texture is not None,
                 u_bump_closest=getattr(material.bump_texture, "interpolation", "") == "Closest",
                 u_bump_repeat=getattr(material.bump_texture, "extension", "") == "REPEAT",
                 u_bump_strength=float(material.bump_strength),
                 u_bump_distance=float(material.bump_distance),
                 u_bump_filter_width=float(material.bump_filter_width))
    textures = dict(tables or {})
    for name, texture in (("u_base_texture", image), ("u_roughness_texture", roughness),
                          ("u_metallic_texture", metallic),
                          ("u_normal_texture", material.normal_texture),
                          ("u_alpha_texture", material.alpha_texture),
                          ("u_emission_texture", material.emission_texture),
                          ("u_bump_texture", material.bump_texture)):
        if texture is not None:
            textures[name] = geometry.image(texture)
    for name, texture in (("base", image), ("emission", material.emission_texture)):
        level0, coarse = (None, None) if texture is None else geometry.encoded(texture)
        set_uniforms(program, **{f"u_{name}_encoded": level0 is not None})
        if level0 is not None:
            textures.update({f"u_{name}_level0": level0, f"u_{name}_coarse": coarse})
    if textures:
        bind_textures(program, **textures)


def footprint(frame) -> dict:
    """World size of a pixel at depth 1 (perspective) or the pixel size (ortho)."""
    camera = frame.scene.camera
    proj = np.asarray(camera.projection_matrix, np.float64)
    return dict(u_footprint=2.0 / (proj[1, 1] * frame.size[1]), u_ortho=camera.is_ortho)
