"""The end of a frame: the composite of emission, ambient, direct and indirect light into
the passes (composite.frag), the supersampling resolve (resolve.frag), one float32 read
per pass wanted, and the debug views."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .brdf_tables import brdf_textures
from .frame import AUX_PASSES, LIGHT_PASSES
from .light_maps import read_texture
from .passes import PASS_BY_NAME
from .targets import set_uniforms

if TYPE_CHECKING:
    from .frame import Accumulators, Device, Frame
    from .gbuffer import GBuffer
    from .indirect import Interpolation
    from .light_maps import LightMaps
    from .targets import Target


@dataclass(frozen=True)
class Composited:
    """The frame's passes on the GPU, at the render size."""

    target: Target  # Combined; with all_outputs also Indirect (1) and the aux channels (2);
    # with light_passes the light passes' numerators and colours (3 to 6, LIGHT_ATTACHMENTS)
    direct: Target  # the direct accumulator: Direct (0)
    gbuffer: GBuffer  # Normal


LIGHT_ATTACHMENTS = 3  # the first of the composite's light-pass outputs


def composite(device: Device, frame: Frame, gbuffer: GBuffer, accumulators: Accumulators,
              interpolation: Interpolation | None) -> Composited:
    program = device.programs.get("fullscreen.vert", "composite.frag", **frame.outputs_define(),
                                  **frame.emission_define(), **frame.material_define(),
                                  **({"LIGHT_PASSES": 1} if frame.light_passes else {}))
    count = 7 if frame.light_passes else 3 if frame.all_outputs else 1
    out = device.targets.target("composite" if count == 1 else f"composite_{count}",
                                frame.size, [(4, "f4")] * count)
    settings, full = frame.settings, accumulators.full.textures[0]
    # Without interpolation the full-resolution target stands in for the unread samplers.
    grid = accumulators.grid.textures[0] if frame.interpolate else full
    weights = interpolation.weights.textures[0] if frame.interpolate else full
    set_uniforms(program, u_scale=frame.grid_scale, u_interpolate=frame.interpolate,
                 u_world=np.asarray(frame.scene.world.color[:3], np.float64),
                 u_indirect_strength=(float(settings.indirect_strength) if frame.indirect
                                      else 0.0),
                 u_film_transparent=bool(settings.film_transparent), **gbuffer.camera)
    direct = accumulators.direct
    # Unread samplers get a texture anyway: the unshadowed light (attachment 1) when there.
    specular = dict(u_glossy=direct.textures[-1], **brdf_textures(device)) \
        if frame.specular else {}
    textures = {**gbuffer.textures(), "g_emission": gbuffer.emission}
    device.targets.draw_fullscreen(
        program, out, **textures, u_direct=direct.textures[0],
        u_unshadowed=direct.textures[min(1, len(direct.textures) - 1)],
        u_grid_irradiance=grid, u_weights=weights, u_full_irradiance=full, **specular)
    return Composited(out, direct, gbuffer)


def resolve(device: Device, frame: Frame, composited: Composited) -> Target:
    """Box average of the supersampled passes at the output size: Combined, Direct,
    Indirect, aux and Normal in attachments 0 to 4."""
    program = device.programs.get("fullscreen.vert", "resolve.frag")
    resolved = device.targets.target("resolved", frame.output_size, [(4, "f4")] * 5)
    set_uniforms(program, u_factor=frame.supersampling)
    out = composited.target
    device.targets.draw_fullscreen(program, resolved, u_combined=out.textures[0],
                                   u_direct=composited.direct.textures[0],
                                   u_indirect=out.textures[1], u_aux=out.textures[2],
                                   g_normal=composited.gbuffer.normal)
    return resolved


def resolve_light_passes(device: Device, frame: Frame, composited: Composited) -> Target:
    """The light passes' numerators and colours box-averaged to the output size."""
    program = device.programs.get("fullscreen.vert", "resolve_light.frag")
    resolved = device.targets.target("resolved_light", frame.output_size, [(4, "f4")] * 4)
    set_uniforms(program, u_factor=frame.supersampling)
    names = ("u_diffuse_light", "u_glossy_light", "u_diffuse_color", "u_glossy_color")
    out = composited.target.textures[LIGHT_ATTACHMENTS:]
    device.targets.draw_fullscreen(program, resolved, **dict(zip(names, out)))
    return resolved


def read_back(frame: Frame, composited: Composited, resolved: Target | None,
              resolved_light: Target | None = None) -> dict:
    """One float32 read per pass wanted, from the resolve when supersampling: name ->
    (H, W, C), rows bottom-up."""
    if resolved is not None:
        sources = {"Combined": (resolved, 0), "Direct": (resolved, 1),
                   "Indirect": (resolved, 2), "aux": (resolved, 3), "Normal": (resolved, 4)}
    else:
        out = composited.target
        sources = {"Combined": (out, 0), "Direct": (composited.direct, 0),
                   "Indirect": (out, 1), "aux": (out, 2),
                   "Normal": (composited.gbuffer.target, 1)}
    wanted, passes = frame.wanted, {}
    for name in ("Combined", "Direct", "Indirect", "Normal"):
        if name in wanted:
            target, attachment = sources[name]
            passes[name] = target.read(attachment, PASS_BY_NAME[name].channels)
    channels = [c for name, c in AUX_PASSES.items() if name in wanted]
    if channels:  # only the channels up to the last one wanted (Depth is first)
        target, attachment = sources["aux"]
        aux = target.read(attachment, max(channels) + 1)
        for name, channel in AUX_PASSES.items():
            if name in wanted:
                single = aux.shape[2] == 1
                passes[name] = aux if single else aux[..., channel:channel + 1].copy()
    if frame.light_passes:
        source, first = ((resolved_light, 0) if resolved_light is not None
                         else (composited.target, LIGHT_ATTACHMENTS))
        passes.update(_light_passes(frame, [source.read(first + i, 3) for i in range(4)]))
    return passes


def _light_passes(frame: Frame, planes) -> dict:
    """Cycles' light passes from their numerators and colours: the light divided by the
    colour, 0 where the colour is (as Cycles divides its passes)."""
    diffuse_light, glossy_light, diffuse_color, glossy_color = planes
    values = {"Diffuse Color": diffuse_color, "Glossy Color": glossy_color}
    for name, light, color in (("Diffuse Direct", diffuse_light, diffuse_color),
                               ("Glossy Direct", glossy_light, glossy_color)):
        if name in frame.wanted:
            out = np.zeros_like(light)
            np.divide(light, color, out=out, where=color > 0.0)
            values[name] = out
    return {name: value for name, value in values.items() if name in frame.wanted}


# -- debug views ---------------------------------------------------------------------------
def flux_view(frame: Frame, maps: LightMaps) -> np.ndarray:
    """The RSM pass: the light's flux buffer (the RSM paper's Figure 1), resampled to the
    frame; cube maps are laid out as a 3x2 atlas of faces."""
    image = read_texture(maps.local_rsm.flux, maps.view.cube, 4)
    return _fit(frame, _atlas(image, maps.view.cube), PASS_BY_NAME["RSM"].channels)


def shadow_depth_view(frame: Frame, maps: LightMaps) -> np.ndarray:
    """The ShadowDepth pass: what the light's shadow map holds, as distances from the light
    in metres (planar from the sun's map plane), laid out as flux_view. It is the blurred
    first moment, so depth edges show the blur; texels that see nothing read as the far
    end of the map's depth range."""
    moments = read_texture(maps.moments, maps.view.cube, 2)
    depth = (moments[..., :1] + 1.0) * maps.view.depth_range  # lights.glsl moment_depth
    return _fit(frame, _atlas(depth, maps.view.cube), PASS_BY_NAME["ShadowDepth"].channels)


def _atlas(image, cube) -> np.ndarray:
    """A cube map's 6 faces as a 3x2 atlas (GL order, +X -X +Y on the bottom row)."""
    return np.vstack([np.hstack(image[0:3]), np.hstack(image[3:6])]) if cube else image


def empty_view(frame: Frame, name) -> np.ndarray:
    """A debug pass with nothing to show (no light for it): zeros."""
    w, h = frame.output_size
    return np.zeros((h, w, PASS_BY_NAME[name].channels), np.float32)


def _fit(frame, image, channels) -> np.ndarray:
    """Nearest-neighbour resampling of ``image`` to the output size."""
    w, h = frame.output_size
    rows = (np.arange(h) * image.shape[0] // h)
    cols = (np.arange(w) * image.shape[1] // w)
    return image[rows][:, cols, :channels].copy()
