"""Minimal PNG writer for previews from the core (Blender writes its own images)."""
from __future__ import annotations

import struct
import zlib

import numpy as np


def to_srgb8(linear: np.ndarray, exposure: float = 0.0) -> np.ndarray:
    """Linear RGB -> 8-bit sRGB with Blender's 'Standard' transform (clip, sRGB curve)."""
    c = np.clip(np.asarray(linear, np.float64)[..., :3] * 2.0 ** exposure, 0.0, 1.0)
    c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    return (c * 255.0 + 0.5).astype(np.uint8)


def write_png(path, rgb8: np.ndarray, bottom_up: bool = True):
    """Write (H, W, 3) uint8; rows bottom-up as the renderer returns them by default."""
    img = np.ascontiguousarray(rgb8[::-1] if bottom_up else rgb8, np.uint8)
    h, w = img.shape[:2]
    raw = b"".join(b"\x00" + img[y].tobytes() for y in range(h))

    def chunk(tag, data):
        return (struct.pack(">I", len(data)) + tag + data
                + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF))

    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n")
        f.write(chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)))
        f.write(chunk(b"IDAT", zlib.compress(raw, 6)))
        f.write(chunk(b"IEND", b""))
