"""Direct light (direct.frag): each light's contribution at every G-buffer pixel, the whole
emitter's unshadowed light on the diffuse closure and the GGX lobes, shadowed by its blurred
VSM moments, added into the direct accumulator."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .brdf_tables import brdf_textures
from .light_maps import blur_radius, penumbra_size
from .light_views import emitter_define, emitter_uniforms
from .targets import additive, set_uniforms
from .uniforms import cube_define, light_uniforms

if TYPE_CHECKING:
    from .frame import Device, Frame
    from .gbuffer import GBuffer
    from .light_maps import LightMaps
    from .targets import Target

# A Gaussian blur of radius r (sigma r / 2) has the 10-90% rise of a disc light's penumbra
# 1.86 r wide (2.56 sigma against 0.69 of the width): what direct.frag's soft shadows add to.
BLUR_PENUMBRA = 1.86


def render_direct(device: Device, frame: Frame, gbuffer: GBuffer, maps: LightMaps,
                  into: Target):
    """One light added into ``into``: attachment 0 the shadowed light, with the frame's
    other outputs attachment 1 the unshadowed light (the Shadow pass's divisor), and with
    specular lobes the last attachment the shadowed light's glossy part."""
    view, settings = maps.view, frame.settings
    size = penumbra_size(view, settings)
    # Soft shadows are a program of their own, so that hard lights do not pay for them.
    program = device.programs.get("fullscreen.vert", "direct.frag", **cube_define(view),
                                  **frame.outputs_define(), **frame.material_define(),
                                  **emitter_define(view.light), **({"SOFT": 1} if size else {}))
    set_uniforms(program, **light_uniforms(view, settings), **emitter_uniforms(view.light),
                 **gbuffer.camera, u_shadowed=view.light.cast_shadow,
                 u_light_view_proj=None if view.cube else view.view_proj(),
                 u_light_size=size,
                 u_texel=math.sqrt(view.texel_size * view.texel_height),
                 u_max_lod=float(math.log2(view.size)),
                 u_blur_width=BLUR_PENUMBRA * blur_radius(view.light, settings))
    textures = {name: t for name, t in gbuffer.textures().items() if name != "g_emission"}
    with additive(device.ctx):
        device.targets.draw_fullscreen(program, into, **textures, u_moments=maps.moments,
                                       **(brdf_textures(device) if frame.specular else {}))
