"""The film's resolve (film.py): the passes at the output size, each pixel the window over
the pixel centres around it (film_resolve.frag), plus what the edge pixels' extra samples
add, splatted from their list (film_splat.vert + .frag)."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .film import MAX_FILM_SAMPLES, MAX_SHARE_TABLE, splat_shares
from .frame import LIGHT_ATTACHMENTS
from .targets import additive, bind_textures, set_uniforms

if TYPE_CHECKING:
    from .composite import Composited
    from .edges import EdgeList
    from .frame import Device, Frame
    from .targets import Target

# The passes the resolve filters, in the order of its targets: with the frame's other
# outputs all four, else Combined only.
RESOLVED = ("Combined", "Direct", "Indirect", "aux")


def resolve(device: Device, frame: Frame, composited: Composited, edges: EdgeList | None,
            sample_passes: Target | None) -> tuple:
    """RESOLVED's passes at the output size, one target each."""
    film, count = frame.film, 4 if frame.all_outputs else 1
    out = composited.target.textures
    centres = (out[0], composited.direct.textures[0], *out[1:3])[:count]
    resolved = tuple(device.targets.target(f"film_resolved/{i}", frame.output_size,
                                           [(4, "f4")]) for i in range(count))
    # One pass each: llvmpipe writes four float targets at once 2.4 times slower.
    program = device.programs.get("fullscreen.vert", "film_resolve.frag", TAPS=film.taps)
    set_uniforms(program, **_filter_uniforms(film))
    for source, target in zip(centres, resolved):
        device.targets.draw_fullscreen(program, target, u_source=source)
    if edges is not None:
        samples = sample_passes.textures
        _splat(device, frame, edges, resolved, centres,
               (samples[0], edges.direct.textures[0], *samples[1:3])[:count])
    if frame.sharp:  # into Combined and Direct
        _splat_sharp(device, frame, composited.direct, resolved[:2])
    return resolved


def resolve_light_passes(device: Device, frame: Frame, composited: Composited,
                         edges: EdgeList | None, sample_passes: Target | None) -> tuple:
    """Cycles' light passes' numerators and colours (the composite's attachments from
    LIGHT_ATTACHMENTS on) filtered as resolve() filters the others, one target each."""
    first = LIGHT_ATTACHMENTS
    centres = composited.target.textures[first:first + 4]
    resolved = tuple(device.targets.target(f"film_resolved_light/{i}", frame.output_size,
                                           [(4, "f4")]) for i in range(4))
    program = device.programs.get("fullscreen.vert", "film_resolve.frag", TAPS=frame.film.taps)
    set_uniforms(program, **_filter_uniforms(frame.film))
    for source, target in zip(centres, resolved):
        device.targets.draw_fullscreen(program, target, u_source=source)
    if edges is not None:  # the splat's four planes (ALL_OUTPUTS: light passes imply it)
        _splat(device, frame, edges, resolved, centres,
               sample_passes.textures[first:first + 4])
    if frame.sharp:  # into the Glossy Direct pass's light
        _splat_sharp(device, frame, composited.direct, resolved[1:2])
    return resolved


def _splat(device, frame, edges, resolved, centres, samples):
    """What the listed pixels' extra samples add, onto the filtered centres."""
    film = frame.film
    shares = splat_shares(film)
    table = {"SHARE_TABLE": len(shares)} if len(shares) <= MAX_SHARE_TABLE else {}
    program = device.programs.get("film_splat.vert", "film_splat.frag", TAPS=film.taps,
                                  SAMPLES=film.samples, **frame.outputs_define(), **table)
    offsets = np.zeros((MAX_FILM_SAMPLES, 2), np.float32)
    offsets[:film.samples] = film.offsets
    set_uniforms(program, **_filter_uniforms(film), u_offsets=offsets.tobytes(),
                 u_shares=shares.tobytes() if table else None,
                 u_splat_half=film.splat_size // 2,
                 u_rows=edges.rows,
                 u_output_size=np.array(frame.output_size, np.float64))
    names = ("combined", "direct", "indirect", "aux")
    bind_textures(program, **{f"u_{n}": t for n, t in zip(names, centres)},
                  **{f"s_{n}": t for n, t in zip(names, samples)})
    vao = device.geometry.frame_vertex_array(
        program, [(edges.pixels.points, "2f 2f", "in_pixel", "in_slot")])
    ctx = device.ctx
    fbo = ctx.framebuffer([target.textures[0] for target in resolved])
    try:
        fbo.use()
        ctx.point_size = float(film.splat_size)
        with additive(ctx):
            vao.render(moderngl.POINTS, vertices=edges.pixels.count)
    finally:
        ctx.point_size = 1.0
        fbo.release()


def _splat_sharp(device, frame, direct: Target, into):
    """The highlights sharper than a pixel (direct.frag SHARP: the direct light's last two
    attachments) added into the targets ``into``, each at its centroid."""
    film = frame.film
    program = device.programs.get("fullscreen.vert", "sharp_splat.frag", TAPS=film.taps)
    reach = int(math.ceil(film.filter_size * film.scale + 0.5))
    sharp = direct.textures[-2]
    sharp.build_mipmaps()  # the means that let pixels without a highlight near skip it
    set_uniforms(program, **_filter_uniforms(film), u_reach=reach,
                 u_skip_level=int(math.ceil(math.log2(2 * reach + 1))))
    for target in into:
        with additive(device.ctx):
            device.targets.draw_fullscreen(program, target, u_sharp=sharp,
                                           u_sharp_centroid=direct.textures[-1])


def _filter_uniforms(film) -> dict:
    return dict(u_weights=film.weights.astype(np.float32).tobytes(), u_first=film.first_tap,
                u_scale=film.scale, u_filter_size=film.filter_size)
