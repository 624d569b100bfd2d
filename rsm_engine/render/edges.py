"""The film's edge pixels: where the surface under a pixel's extra samples differs from
the one at its centre, or where the light's visibility steps between neighbours
(film_edges.frag), listed compactly (pixel_list.py) with one tile of the list per extra
sample, for the direct light and the composite at those samples."""
from __future__ import annotations

from contextlib import contextmanager, nullcontext
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from . import pixel_list
from .targets import additive, set_uniforms
from .uniforms import footprint

if TYPE_CHECKING:
    from .frame import Accumulators, Device, Frame
    from .gbuffer import FilmSamples, GBuffer
    from .pixel_list import PixelList
    from .targets import Target

SAMPLES_PER_DRAW = 8  # film_edges.frag's sampler array (with 3 more, in GL 4.1's 16 units)
VISIBILITY_STEP = 0.1  # a shadow edge: the visibility steps by more between neighbours
# With glossy lobes (HIGHLIGHTS), a highlight narrower than the window: the direct light's
# luminance steps by more than this share of the larger one between neighbours.
HIGHLIGHT_STEP = 0.25
DIRECT_FORMATS = [(4, "f4"), (4, "f4")]  # at each sample: shadowed, unshadowed
GLOSSY_SAMPLE_ATTACHMENT = 2  # then, with Frame.glossy_output, the glossy part


@dataclass(frozen=True)
class EdgeList:
    """The edge pixels, and the direct light added at their extra samples: sample k's
    values of the pixel in slot (x, y) are at (x, y + tile_row(k)) of ``direct``."""

    pixels: PixelList
    direct: Target  # shadowed (0) and unshadowed (1) direct light at each extra sample,
    # with Frame.glossy_output the shadowed light's glossy part (2)

    @property
    def rows(self) -> int:
        """The height of one sample's tile."""
        return self.pixels.size[1]

    def tile_row(self, k) -> int:
        return (k - 1) * self.rows

    def target(self, device: Device, name, formats) -> Target:
        """A target laid out as ``direct``, one tile per extra sample."""
        return device.targets.target(name, self.direct.size, formats)

    @contextmanager
    def tile(self, target: Target, k):
        """Draws inside go to sample k's tile of ``target``."""
        width, rows = self.pixels.size
        target.fbo.viewport = (0, self.tile_row(k), width, rows)
        try:
            yield
        finally:
            target.fbo.viewport = (0, 0, *target.size)


def edge_list(device: Device, frame: Frame, gbuffer: GBuffer, samples: FilmSamples,
              accumulators: Accumulators) -> EdgeList | None:
    """The pixels that take the film's extra samples (None where none does), from the
    G-buffers and, for shadow edges, the direct light of every light added up."""
    flags = device.targets.target("film_edges", frame.size, [(1, "f1")])
    film = frame.film
    units = list(range(3, 3 + SAMPLES_PER_DRAW))  # after draw_fullscreen's three
    for first in range(1, film.samples, SAMPLES_PER_DRAW):
        ks = list(range(first, min(first + SAMPLES_PER_DRAW, film.samples)))
        program = device.programs.get("fullscreen.vert", "film_edges.frag", SAMPLES=len(ks),
                                      **({"HIGHLIGHTS": 1} if frame.specular else {}))
        set_uniforms(program, **gbuffer.camera, **footprint(frame),
                     u_visibility_step=VISIBILITY_STEP, u_highlight_step=HIGHLIGHT_STEP,
                     u_shadow_test=first == 1,
                     u_offsets=film.offsets[ks].astype(np.float32).tobytes())
        for unit, k in zip(units, ks):
            samples.targets[k - 1].textures[0].use(location=unit)
        # an array of one (10 samples' second draw) is set as a scalar
        program["u_geometry"].value = units[:len(ks)] if len(ks) > 1 else units[0]
        with additive(device.ctx) if first > 1 else nullcontext():
            device.targets.draw_fullscreen(program, flags, g_position=gbuffer.position,
                                           g_normal=gbuffer.normal,
                                           u_luminance=accumulators.direct.textures[2])
    marked = flags.read(0, 1, "f1")[..., 0] > 127
    pixels = pixel_list.build(device, marked, "film_list")
    if pixels is None:
        return None
    width, rows = pixels.size
    glossy = [(4, "f4")] if frame.glossy_output else []  # the light passes' glossy part
    values = device.targets.target("film_direct", (width, rows * (film.samples - 1)),
                                   DIRECT_FORMATS + glossy)
    values.fbo.clear()
    return EdgeList(pixels, values)

