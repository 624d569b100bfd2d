"""A compact list of the frame's pixels that a pass treats apart (the bounce's fallback
gather, the film's edge samples): laid out as a dense image of its own, since a
rasteriser shades whole pixel blocks, so masking the full frame would save little."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .targets import bind_textures, set_uniforms

if TYPE_CHECKING:
    from .frame import Device
    from .targets import Target

LIST_WIDTH = 1024  # slots per row
LIST_ROWS_STEP = 8  # the list's height grows in steps of this many rows


@dataclass(frozen=True)
class PixelList:
    count: int
    slots: Target  # per slot: (x, y) of its pixel in the frame; x < 0: an unused slot
    points: object  # moderngl.Buffer: (pixel x, y, slot x, y) per listed pixel, to scatter

    @property
    def size(self) -> tuple:
        return self.slots.size


def _marked_pixels(marked: np.ndarray) -> tuple:
    """np.nonzero(marked) of a few percent of a frame's pixels: read 8 at a time, so the
    frame is scanned as 64-bit words (a 1080p frame in a fifth of np.nonzero's time)."""
    flat = np.ascontiguousarray(marked, dtype=bool).view(np.uint8).reshape(-1)
    tail = (-len(flat)) % 8
    if tail:
        flat = np.concatenate([flat, np.zeros(tail, np.uint8)])
    words = np.flatnonzero(flat.view(np.uint64))
    word, byte = np.nonzero(flat.reshape(-1, 8)[words])
    index = words[word] * 8 + byte
    return np.divmod(index, marked.shape[1])


def build(device: Device, marked: np.ndarray, name: str) -> PixelList | None:
    """The pixels where ``marked`` (rows bottom-up) is true, or None where none is; the
    slots' target is named ``name`` in the pool."""
    rows, cols = _marked_pixels(marked)
    return build_pixels(device, rows, cols, marked.shape[1], name)


def build_pixels(device: Device, rows, cols, frame_w: int, name: str) -> PixelList | None:
    """build() of the pixels (``rows``, ``cols``) in row-major order, of a frame ``frame_w``
    pixels wide."""
    count = len(rows)
    if not count:
        return None
    # Rows rounded up, so frames of an animation or a viewport reuse the targets.
    list_w = LIST_WIDTH
    list_h = -(-count // (list_w * LIST_ROWS_STEP)) * LIST_ROWS_STEP
    # The rasteriser shades the list in 4x4 blocks of slots: each block takes 16 pixels
    # of one 4x4 tile of the frame, so its reads of the maps stay coherent.
    tiles_x = (frame_w + 3) // 4
    key = ((rows // 4) * tiles_x + cols // 4) * 16 + (rows % 4) * 4 + cols % 4
    order = np.argsort(key, kind="stable")
    rows, cols = rows[order], cols[order]
    k = np.arange(count)
    block, within = k // 16, k % 16
    slot_x = (block % (list_w // 4)) * 4 + within % 4
    slot_y = (block // (list_w // 4)) * 4 + within // 4
    pixels = np.full((list_h, list_w, 2), -1.0, np.float32)
    pixels[slot_y, slot_x] = np.stack([cols, rows], axis=1)
    slots = device.targets.target(name, (list_w, list_h), [(2, "f4")])
    slots.textures[0].write(pixels.tobytes())
    points = device.geometry.frame_buffer(
        np.stack([cols, rows, slot_x, slot_y], axis=1).astype(np.float32).tobytes())
    return PixelList(count, slots, points)


def scatter(device: Device, size, listed, values: Target, into: Target):
    """Put values laid out as the compact list ``listed`` back at their pixels in ``into``,
    a target of the frame's ``size`` (and the marched samples' light where both have it)."""
    both = len(values.textures) > 1 and len(into.textures) > 1
    program = device.programs.get("scatter.vert", "scatter.frag",
                                  **({"VISIBILITY": 1} if both else {}))
    set_uniforms(program, u_target_size=np.array(size, float))
    bind_textures(program, u_values=values.textures[0],
                  u_visibility=values.textures[1] if both else None)
    into.fbo.use()
    vao = device.geometry.frame_vertex_array(
        program, [(listed.points, "2f 2f", "in_pixel", "in_slot")])
    vao.render(moderngl.POINTS, vertices=listed.count)
