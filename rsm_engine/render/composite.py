"""The end of a frame: the composite of emission, ambient, direct and indirect light into
the passes (composite.frag), at the pixel centres and at the film's extra samples of the
edge pixels; supersampling's box resolve without the film (resolve.frag; the film's is
film_resolve.py); one float32 read per pass wanted (Cycles' light passes divided there);
and the debug views."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from .brdf_tables import brdf_textures
from .film_resolve import RESOLVED
from .edges import GLOSSY_SAMPLE_ATTACHMENT
from .frame import AUX_PASSES, LIGHT_ATTACHMENTS, glossy_attachment
from .map_readback import read_texture
from .passes import PASS_BY_NAME
from . import sample_gather
from .targets import set_uniforms
from .uniforms import footprint

if TYPE_CHECKING:
    from .edges import EdgeList
    from .frame import Accumulators, Device, Frame
    from .gbuffer import FilmSamples, GBuffer
    from .indirect import Interpolation
    from .light_maps import LightMaps
    from .targets import Target


STUDY_DEFINES: dict = {}  # study scripts: composite.frag's film-sample defines


@dataclass(frozen=True)
class Composited:
    """The frame's passes on the GPU, at the render size."""

    target: Target  # Combined; with all_outputs also Indirect (1) and the aux channels (2);
    # with light_passes the light passes' numerators and colours (3 to 6, LIGHT_ATTACHMENTS)
    direct: Target  # the direct accumulator: Direct (0)
    gbuffer: GBuffer  # Normal



def _outputs(frame) -> list:
    """The composite's attachments (composite.frag's outputs)."""
    return [(4, "f4")] * (7 if frame.light_passes else 3 if frame.all_outputs else 1)


def composite(device: Device, frame: Frame, gbuffer: GBuffer, accumulators: Accumulators,
              interpolation: Interpolation | None) -> Composited:
    program = _program(device, frame, accumulators, interpolation)
    set_uniforms(program, **gbuffer.camera)
    outputs = _outputs(frame)
    out = device.targets.target("composite" if len(outputs) == 1 else f"composite_{len(outputs)}",
                                frame.size, outputs)
    direct = accumulators.direct
    # Unread samplers get a texture anyway: the unshadowed light (attachment 1) when there.
    device.targets.draw_fullscreen(program, out, **gbuffer.textures(),
                                   u_direct=direct.textures[0],
                                   u_unshadowed=direct.textures[min(1, len(direct.textures) - 1)],
                                   **_bounce_textures(frame, accumulators, interpolation),
                                   **_table_textures(device, frame),
                                   **_light_textures(frame, direct,
                                                     glossy_attachment(frame)))
    return Composited(out, direct, gbuffer)


def composite_samples(device: Device, frame: Frame, gbuffer: GBuffer,
                      accumulators: Accumulators, interpolation: Interpolation | None,
                      samples: FilmSamples, edges: EdgeList) -> Target:
    """The composite at the film's extra samples of the edge pixels, laid out as their
    list (edges.EdgeList), with the attachments of the frame's composite."""
    own = sample_gather.bounces()  # the study switch's (sample_gather.py), empty when off
    program = _program(device, frame, accumulators, interpolation, SAMPLE_LIST=1,
                       **({"SAMPLE_OWN_GATHER": 1} if own else {}),
                       **({"SAMPLE_OWN_SHARE": 1} if own and frame.occlusion == "VOXELS" else {}),
                       **STUDY_DEFINES)
    set_uniforms(program, **gbuffer.camera, **footprint(frame))
    out = edges.target(device, f"film_composite_{len(_outputs(frame))}", _outputs(frame))
    textures = dict(gbuffer.textures(), u_pixel_list=edges.pixels.slots.textures[0],
                    u_direct=edges.direct.textures[0], u_unshadowed=edges.direct.textures[1],
                    **_bounce_textures(frame, accumulators, interpolation),
                    **_table_textures(device, frame),
                    **_light_textures(frame, edges.direct, GLOSSY_SAMPLE_ATTACHMENT))
    for k in range(1, frame.film.samples):
        set_uniforms(program, u_tile_row=edges.tile_row(k), u_sample_offset=frame.film.offsets[k])
        if own:  # sample k's bit of the mask, none for a sample without a list
            bounce = own.get(k, next(iter(own.values())))
            set_uniforms(program, u_sample_bit=(1 << (k - 1)) if k in own else 0)
            textures.update(u_sample_bounce=bounce.textures[0],
                            u_sample_visibility=bounce.textures[-1],
                            u_sample_mask=sample_gather.mask().textures[0])
        bound = dict(textures, **samples.textures(k))
        with edges.tile(out, k):
            device.targets.draw_fullscreen(
                program, out, **(sample_gather.used(program, bound) if own else bound))
    return out


def _program(device, frame, accumulators, interpolation, **defines):
    program = device.programs.get("fullscreen.vert", "composite.frag", **frame.outputs_define(),
                                  **frame.emission_define(), **frame.material_define(),
                                  **({"LIGHT_PASSES": 1} if frame.light_passes else {}),
                                  **defines)
    settings = frame.settings
    set_uniforms(program, u_scale=frame.grid_scale, u_interpolate=frame.interpolate,
                 u_world=np.asarray(frame.scene.world.color[:3], np.float64),
                 u_indirect_strength=(float(settings.indirect_strength) if frame.indirect
                                      else 0.0),
                 u_film_transparent=bool(settings.film_transparent))
    return program


def _bounce_textures(frame, accumulators, interpolation) -> dict:
    full = accumulators.full.textures[0]
    # Without interpolation the full-resolution target stands in for the unread samplers.
    return dict(u_grid_irradiance=accumulators.grid.textures[0] if frame.interpolate else full,
                u_weights=interpolation.weights.textures[0] if frame.interpolate else full,
                u_full_irradiance=full)


def _light_textures(frame, direct: Target, glossy_index) -> dict:
    """The light passes' glossy part (the direct light's attachment `glossy_index`)."""
    if not frame.light_passes:
        return {}
    glossy = direct.textures[glossy_index] if frame.glossy_output else direct.textures[0]
    return dict(u_glossy=glossy)


def _table_textures(device, frame) -> dict:
    """The lobes' tables: their albedo (the light passes' colours) and the bounce's split
    between the diffuse closure and the lobes (lobes.glsl lobes_bounce)."""
    return brdf_textures(device) if frame.specular else {}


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


def read_back(frame: Frame, composited: Composited, resolved, resolved_light=None) -> dict:
    """One float32 read per pass wanted, from the resolve where there is one (the film's,
    or supersampling's box): name -> (H, W, C), rows bottom-up. With the film, Depth and
    Normal come from the pixel centres, as Cycles writes them from one sample (and the
    debug IndirectRecomputed, a mask). resolved: supersampling's box resolve (a Target),
    the film's (film_resolve.RESOLVED's targets), or None. resolved_light: the light
    passes' planes resolved alike (a Target of four attachments from the box, a tuple of
    four targets from the film), or None."""
    out = composited.target
    centres = {"Combined": (out, 0), "Direct": (composited.direct, 0), "Indirect": (out, 1),
               "aux": (out, 2), "Normal": (composited.gbuffer.target, 1)}
    if resolved is None:
        sources = centres
    elif frame.film is None:
        sources = {"Combined": (resolved, 0), "Direct": (resolved, 1),
                   "Indirect": (resolved, 2), "aux": (resolved, 3), "Normal": (resolved, 4)}
    else:  # film_resolve.RESOLVED's targets
        sources = {name: (target, 0) for name, target in zip(RESOLVED, resolved)}
        # IndirectRecomputed too: a debug mask of the pixels gathered in full, not light.
        sources.update(Normal=centres["Normal"], Depth=centres["aux"],
                       IndirectRecomputed=centres["aux"])
    wanted, passes = frame.wanted, {}
    for name in ("Combined", "Direct", "Indirect", "Normal"):
        if name in wanted:
            passes[name] = _read(frame, *sources[name], PASS_BY_NAME[name].channels)
            if frame.film is not None and name != "Normal":
                # The splat's differences add up to a sum of positive weights, but in float
                # a value of 0 (or an alpha of 1) can come out a rounding step beyond.
                np.maximum(passes[name], 0.0, out=passes[name])
    if frame.film is not None and "Combined" in passes:
        np.minimum(passes["Combined"][..., 3], 1.0, out=passes["Combined"][..., 3])
    if frame.light_passes:
        passes.update(_light_passes(frame, _light_planes(frame, composited, resolved_light)))
    reads = {}  # (target, attachment) -> the aux passes read from it
    for name, channel in AUX_PASSES.items():
        if name in wanted:
            reads.setdefault(sources.get(name, sources["aux"]), []).append((name, channel))
    for (target, attachment), names in reads.items():
        # only the channels up to the last one wanted (Depth is first)
        aux = _read(frame, target, attachment, max(c for _, c in names) + 1)
        for name, channel in names:
            passes[name] = aux if aux.shape[2] == 1 else aux[..., channel:channel + 1].copy()
    return passes


def _read(frame, target, attachment, components) -> np.ndarray:
    """A pass read back at the output size: a render-size target by its subpixels at the
    output pixels' centres (supersampling)."""
    image = target.read(attachment, components)
    scale = frame.supersampling
    if target.size == tuple(frame.output_size) or scale == 1:
        return image
    return image[scale // 2::scale, scale // 2::scale].copy()



def _light_planes(frame, composited, resolved_light) -> list:
    """The light passes' numerators and colours (Diffuse and Glossy light, Diffuse and
    Glossy Color) at the output size."""
    if resolved_light is None:
        return [composited.target.read(LIGHT_ATTACHMENTS + i, 3) for i in range(4)]
    if isinstance(resolved_light, tuple):  # the film's: its splat may round below 0
        return [np.maximum(target.read(0, 3), 0.0) for target in resolved_light]
    return [resolved_light.read(i, 3) for i in range(4)]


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
