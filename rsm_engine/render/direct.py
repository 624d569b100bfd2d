"""Direct light (direct.frag): each light's contribution at every G-buffer pixel, the whole
emitter's unshadowed light on the diffuse closure and the GGX lobes, shadowed by its blurred
VSM moments, added into the direct accumulator; and at the film's extra samples of the edge
pixels (edges.py), through the same shade(), added into their list."""
from __future__ import annotations

import math
from contextlib import nullcontext
from typing import TYPE_CHECKING

import numpy as np

from .brdf_tables import brdf_textures
from .film import CELL_POINTS
from .light_maps import blur_radius, penumbra_size
from .light_views import emitter_define, emitter_uniforms
from .targets import additive, set_uniforms
from .uniforms import LIGHT_TYPE_IDS, cube_define, light_uniforms

if TYPE_CHECKING:
    from .edges import EdgeList, FilmSamples
    from .frame import Device, Frame
    from .gbuffer import GBuffer
    from .light_maps import ShadowMap
    from .targets import Target

# A Gaussian blur of radius r (sigma r / 2) has the 10-90% rise of a disc light's penumbra
# 1.86 r wide (2.56 sigma against 0.69 of the width): what direct.frag's soft shadows add to.
BLUR_PENUMBRA = 1.86


def _program(device, frame, shadow: ShadowMap, **defines):
    """direct.frag for this light, its uniforms set. Soft shadows are a program of their
    own, so that hard lights do not pay for them."""
    view, settings = shadow.view, frame.settings
    size = penumbra_size(view, settings)
    views = shadow.views if size else None
    program = device.programs.get("fullscreen.vert", "direct.frag", **cube_define(view),
                                  **frame.emission_define(), **frame.material_define(),
                                  **emitter_define(view.light), **defines,
                                  LIGHT_TYPE=LIGHT_TYPE_IDS[view.light.type],
                                  **({} if view.light.cast_shadow else {"SHADOWLESS": 1}),
                                  **({"SOFT": 1} if size else {}),
                                  **({"MAPPED_NORMALS": 1} if frame.normal_mapped
                                     or frame.bumped else {}),
                                  **({"SOFT_VIEWS": views.grid} if views else {}))
    set_uniforms(program, **light_uniforms(view, settings), **emitter_uniforms(view.light),
                 u_light_view_proj=None if view.cube else view.view_proj(),
                 u_light_size=size,
                 u_texel=math.sqrt(view.texel_size * view.texel_height),
                 u_max_lod=float(math.log2(view.size)),
                 u_blur_width=BLUR_PENUMBRA * blur_radius(view.light, settings))
    if views is not None:
        set_uniforms(program, u_view_proj_k=views.view_proj, u_view_eye=views.eyes,
                     u_view_texel=views.texel, u_view_spacing=views.spacing,
                     u_view_probe=views.probes, u_view_depth_ab=views.depth_ab)
    return program


def _shadow_textures(shadow: ShadowMap) -> dict:
    """The light's moments, and its views over the emitter where it has them."""
    views = shadow.views
    return dict(u_moments=shadow.moments, u_views=views.atlas if views else None,
                u_view_depths=views.depths if views else None)


def render_direct(device: Device, frame: Frame, gbuffer: GBuffer, shadow: ShadowMap,
                  into: Target, first: bool = False):
    """One light added into ``into``: attachment 0 the shadowed light, and where the frame
    needs it (Frame.unshadowed) attachment 1 the unshadowed light, with the film 2 the
    luminances of both, and with Frame.glossy_output, last, the shadowed light's glossy
    part. The ``first`` light writes them instead (every pixel and attachment: ``into``
    is not cleared, frame.clear_accumulators), which saves the clear and the blend's reads."""
    program = _program(device, frame, shadow, **frame.direct_define())
    set_uniforms(program, **gbuffer.camera, **_cell(frame, 0))
    textures = {name: t for name, t in gbuffer.textures().items() if name != "g_emission"}
    with nullcontext() if first else additive(device.ctx):
        device.targets.draw_fullscreen(program, into, **textures, **_shadow_textures(shadow),
                                       **_tables(device, frame))


def render_direct_samples(device: Device, frame: Frame, gbuffer: GBuffer,
                          samples: FilmSamples, edges: EdgeList, shadow: ShadowMap):
    """One light added at the extra samples of the listed edge pixels, into
    ``edges.direct``: one tile of the list per sample, shadowed (attachment 0),
    unshadowed (1) and with Frame.glossy_output the glossy part (2)."""
    program = _program(device, frame, shadow, SAMPLE_LIST=1, UNSHADOWED=1,
                       **({"GLOSSY": 1} if frame.glossy_output else {}),
                       **({"SHARP": 1} if frame.sharp else {}))
    set_uniforms(program, **gbuffer.camera)
    # the centres: glossy_footprint.glsl's neighbours, and with SHARP the centre's test
    centres = {name: t for name, t in gbuffer.textures().items() if name != "g_emission"}
    with additive(device.ctx):
        for k in range(1, frame.film.samples):
            set_uniforms(program, u_tile_row=edges.tile_row(k),
                         u_sample_offset=frame.film.offsets[k], **_cell(frame, k))
            textures = {name: t for name, t in samples.textures(k).items()
                        if name != "f_emission"}
            textures.update(centres)
            with edges.tile(edges.direct, k):
                device.targets.draw_fullscreen(
                    program, edges.direct, u_pixel_list=edges.pixels.slots.textures[0],
                    **_shadow_textures(shadow), **textures, **_tables(device, frame))


def _cell(frame, k) -> dict:
    """glossy_footprint.glsl's uniforms for sample k (0: the centres): its share of the
    pixel, or none without the film."""
    film = frame.film
    if film is None or not frame.specular:
        return dict(u_cell_count=0)
    points = np.zeros((CELL_POINTS, 2), np.float32)
    points[:film.cells.shape[1]] = film.cells[k]
    return dict(u_cell_points=points.tobytes(), u_cell_count=film.cells.shape[1],
                u_cell_side=1.0 / math.sqrt(film.samples))


def _tables(device, frame) -> dict:
    """The GGX lobes' lookup tables, which SPECULAR programs read."""
    return brdf_textures(device) if frame.specular else {}
