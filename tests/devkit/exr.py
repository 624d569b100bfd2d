"""A reader for the uncompressed multi-layer OpenEXR files Blender writes, by pass name.

bpy's image API gives the pixels of one pass of a multi-layer file only, and the render
passes of a Cycles reference (Diffuse Indirect, Diffuse Color, ...) are what the indirect-only
reference is made of. Blender writes multi-layer EXR as a multi-part file, one part a pass;
with *Codec: None* each chunk is one scanline of float32 or half channels, which is all this
reads (OpenEXR 2.0 file layout, openexr.com "OpenEXR File Layout").
"""
from __future__ import annotations

import struct

import numpy as np

_PIXEL_TYPES = {1: np.float16, 2: np.float32}  # HALF, FLOAT (UINT is not written for passes)
_MULTIPART, _SINGLE_TILE = 0x1000, 0x200


def _cstring(buf, at):
    end = buf.index(b"\0", at)
    return buf[at:end].decode(), end + 1


def _header(buf, at):
    attrs = {}
    while buf[at] != 0:
        name, at = _cstring(buf, at)
        kind, at = _cstring(buf, at)
        (size,) = struct.unpack_from("<i", buf, at)
        attrs[name] = (kind, buf[at + 4:at + 4 + size])
        at += 4 + size
    return attrs, at + 1


def _channels(raw):
    out, at = [], 0
    while raw[at] != 0:
        name, at = _cstring(raw, at)
        (ptype,) = struct.unpack_from("<i", raw, at)
        out.append((name, _PIXEL_TYPES[ptype]))
        at += 16  # pixel type, pLinear + 3 reserved, x and y sampling
    return out


def read_passes(path) -> dict[str, np.ndarray]:
    """{'ViewLayer.Diffuse Indirect.R': (H, W) float32, ...}, row 0 at the bottom (Blender's
    order). Raises ValueError for files this reader does not handle (compressed, tiled)."""
    buf = open(path, "rb").read()
    magic, flags = struct.unpack_from("<iI", buf, 0)
    if magic != 20000630 or flags & _SINGLE_TILE:
        raise ValueError(f"'{path}': not a scanline OpenEXR file")
    headers, at = [], 8
    while True:
        attrs, at = _header(buf, at)
        headers.append(attrs)
        if not flags & _MULTIPART or buf[at] == 0:
            at += 1 if flags & _MULTIPART else 0
            break
    parts = []
    for attrs in headers:
        if attrs["compression"][1][0] != 0:
            raise ValueError(f"'{path}': compressed (write it with Codec: None)")
        x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"][1])
        chans = _channels(attrs["channels"][1])
        height, width = y1 - y0 + 1, x1 - x0 + 1
        planes = {n: np.empty((height, width), np.float32) for n, _ in chans}
        parts.append((y0, width, chans, planes))
    chunks = sum(p[3][p[2][0][0]].shape[0] for p in parts)
    at += 8 * chunks  # the offset tables: chunks follow them in order
    for _ in range(chunks):
        part, y, size = struct.unpack_from("<3i", buf, at) if flags & _MULTIPART else \
            (0,) + struct.unpack_from("<2i", buf, at)
        at += 12 if flags & _MULTIPART else 8
        y0, width, chans, planes = parts[part]
        line = at
        for name, dtype in chans:
            n = width * np.dtype(dtype).itemsize
            planes[name][y - y0] = np.frombuffer(buf, dtype, width, line)
            line += n
        at += size
    out = {}
    for _, _, _, planes in parts:
        out.update({n: p[::-1].copy() for n, p in planes.items()})  # EXR is top-down
    return out


def rgb(passes: dict, name: str, layer: str = "ViewLayer") -> np.ndarray:
    """One pass's (H, W, 3) RGB from `read_passes`' dict, e.g. rgb(p, 'Diffuse Indirect')."""
    return np.stack([passes[f"{layer}.{name}.{c}"] for c in "RGB"], axis=-1)
