"""Drawing for scripts/gallery.py with numpy and Blender's own UI font (blf): labels, tiles,
dots and lines, a log-log plot, and small PNGs (Paeth-filtered, zlib level 9).

Images here are (H, W, 3) float RGB in [0, 1] with row 0 at the top, as on screen.
"""
from __future__ import annotations

import math
import os
import struct
import tempfile
import zlib
from pathlib import Path

import numpy as np

BACKGROUND = (0.12, 0.12, 0.12)
TEXT = (0.92, 0.92, 0.92)
DIM = (0.62, 0.62, 0.62)
_masks = {}


def text_mask(text: str, size: int = 13) -> np.ndarray:
    """Coverage (H, W) in [0, 1] of ``text`` in Blender's UI font at ``size`` px."""
    key = (text, size)
    if key in _masks:
        return _masks[key]
    import blf
    import bpy
    import imbuf
    font = 0
    blf.size(font, size)
    width, _ = blf.dimensions(font, text)
    w, h = max(1, int(math.ceil(width)) + 2), int(size * 1.45)
    buf = imbuf.new((w, h))
    with blf.bind_imbuf(font, buf):
        blf.size(font, size)
        blf.color(font, 1.0, 1.0, 1.0, 1.0)
        blf.position(font, 1, int(size * 0.38), 0)
        blf.draw_buffer(font, text)
    fd, path = tempfile.mkstemp(suffix=".png")
    os.close(fd)
    try:
        imbuf.write(buf, filepath=path)
        image = bpy.data.images.load(path)
        pixels = np.empty(w * h * 4, np.float32)
        image.pixels.foreach_get(pixels)
        bpy.data.images.remove(image)
    finally:
        os.remove(path)
    mask = pixels.reshape(h, w, 4)[::-1, :, 3].astype(np.float64)  # coverage is the alpha
    _masks[key] = mask
    return mask


def put_text(img, text, x, y, size=13, color=TEXT, anchor="left"):
    """Draw ``text`` with its box's top-left (or top-centre, top-right) at (x, y)."""
    mask = text_mask(text, size)
    h, w = mask.shape
    x = int(round(x - {"left": 0, "centre": w / 2, "right": w}[anchor]))
    y = int(round(y))
    x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + w, img.shape[1]), min(y + h, img.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    m = mask[y0 - y:y1 - y, x0 - x:x1 - x, None]
    img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - m) + np.asarray(color) * m


def canvas(width, height, color=BACKGROUND) -> np.ndarray:
    return np.ones((height, width, 3)) * np.asarray(color, np.float64)


def captioned(tile, lines, width=None, size=12) -> np.ndarray:
    """``tile`` with ``lines`` of text under it (the first bright, the others dim)."""
    width = width or tile.shape[1]
    line_h = int(size * 1.5)
    out = canvas(width, tile.shape[0] + 6 + line_h * len(lines))
    out[:tile.shape[0], :tile.shape[1]] = tile
    for k, line in enumerate(lines):
        put_text(out, line, 2, tile.shape[0] + 4 + k * line_h, size, TEXT if k == 0 else DIM)
    return out


def row(images, gap=6) -> np.ndarray:
    height = max(i.shape[0] for i in images)
    parts = []
    for k, image in enumerate(images):
        pad = canvas(image.shape[1], height)
        pad[:image.shape[0]] = image
        parts.append(pad)
        if k < len(images) - 1:
            parts.append(canvas(gap, height))
    return np.concatenate(parts, axis=1)


def column(images, gap=6) -> np.ndarray:
    width = max(i.shape[1] for i in images)
    parts = []
    for k, image in enumerate(images):
        pad = canvas(width, image.shape[0])
        pad[:, :image.shape[1]] = image
        parts.append(pad)
        if k < len(images) - 1:
            parts.append(canvas(width, gap))
    return np.concatenate(parts, axis=0)


def titled(image, title, size=15) -> np.ndarray:
    out = canvas(image.shape[1], image.shape[0] + int(size * 1.9))
    put_text(out, title, 2, 3, size)
    out[int(size * 1.9):] = image
    return out


def disc(img, x, y, radius, color, alpha=1.0):
    """An anti-aliased filled disc centred at (x, y) in pixels."""
    r = radius + 1.5
    x0, x1 = max(int(x - r), 0), min(int(x + r) + 1, img.shape[1])
    y0, y1 = max(int(y - r), 0), min(int(y + r) + 1, img.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(xx + 0.5 - x, yy + 0.5 - y)
    m = (np.clip(radius + 0.5 - d, 0.0, 1.0) * alpha)[..., None]
    img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - m) + np.asarray(color) * m


def line(img, p0, p1, color, width=1.5):
    """An anti-aliased line segment from p0 to p1 (x, y) in pixels."""
    (xa, ya), (xb, yb) = p0, p1
    r = width / 2 + 1.0
    x0, x1 = max(int(min(xa, xb) - r), 0), min(int(max(xa, xb) + r) + 1, img.shape[1])
    y0, y1 = max(int(min(ya, yb) - r), 0), min(int(max(ya, yb) + r) + 1, img.shape[0])
    if x1 <= x0 or y1 <= y0:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1] + 0.5
    dx, dy = xb - xa, yb - ya
    t = np.clip(((xx - xa) * dx + (yy - ya) * dy) / max(dx * dx + dy * dy, 1e-12), 0, 1)
    d = np.hypot(xx - (xa + t * dx), yy - (ya + t * dy))
    m = np.clip(width / 2 + 0.5 - d, 0.0, 1.0)[..., None]
    img[y0:y1, x0:x1] = img[y0:y1, x0:x1] * (1 - m) + np.asarray(color) * m


def log_plot(series, width=620, height=380, x_label="", y_label="", title="") -> np.ndarray:
    """A log-log plot: ``series`` is a list of (name, colour, [(x, y, label), ...], label
    offsets [(dx, dy), ...] in pixels, taken in turn), drawn as points joined by lines, each
    point's label beside it; a legend at the top right."""
    img = canvas(width, height, (1.0, 1.0, 1.0))
    left, right, top, bottom = 64, 14, 30 if title else 12, 44
    xs = [p[0] for _, _, pts, _ in series for p in pts]
    ys = [p[1] for _, _, pts, _ in series for p in pts]
    lx = (math.floor(math.log10(min(xs))), math.ceil(math.log10(max(xs))))
    ly = (math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys))))

    def to_px(x, y):
        u = (math.log10(x) - lx[0]) / (lx[1] - lx[0])
        v = (math.log10(y) - ly[0]) / (ly[1] - ly[0])
        return left + u * (width - left - right), height - bottom - v * (height - top - bottom)

    grey, ink = (0.86, 0.86, 0.86), (0.2, 0.2, 0.2)
    for e in range(lx[0], lx[1] + 1):
        for m in (1, 2, 5) if e < lx[1] else (1,):
            x, _ = to_px(m * 10.0 ** e, 10.0 ** ly[0])
            line(img, (x, top), (x, height - bottom), grey if m > 1 else (0.75,) * 3, 1.0)
        x, _ = to_px(10.0 ** e, 10.0 ** ly[0])
        put_text(img, _tick(10.0 ** e, " s"), x, height - bottom + 4, 12, ink, "centre")
    for e in range(ly[0], ly[1] + 1):
        for m in (1, 2, 5) if e < ly[1] else (1,):
            _, y = to_px(10.0 ** lx[0], m * 10.0 ** e)
            line(img, (left, y), (width - right, y), grey if m > 1 else (0.75,) * 3, 1.0)
        _, y = to_px(10.0 ** lx[0], 10.0 ** e)
        put_text(img, _tick(10.0 ** e), left - 6, y - 9, 12, ink, "right")
    line(img, (left, top), (left, height - bottom), ink, 1.2)
    line(img, (left, height - bottom), (width - right, height - bottom), ink, 1.2)
    for name, colour, pts, offsets in series:
        pix = [to_px(x, y) for x, y, _ in pts]
        for a, b in zip(pix, pix[1:]):
            line(img, a, b, colour, 2.0)
        for k, ((x, y), (_, _, label)) in enumerate(zip(pix, pts)):
            disc(img, x, y, 3.5, colour)
            if label:
                dx, dy = offsets[k % len(offsets)]
                put_text(img, label, x + dx, y + dy, 11, colour)
    for k, (name, colour, _, _) in enumerate(series):
        y = top + 8 + 18 * k
        line(img, (width - right - 150, y + 8), (width - right - 128, y + 8), colour, 2.5)
        put_text(img, name, width - right - 122, y, 12, ink)
    if title:
        put_text(img, title, left, 6, 14, ink)
    put_text(img, x_label, (left + width - right) / 2, height - 20, 12, ink, "centre")
    put_text(img, y_label, left + 4, top + 2, 12, ink)
    return img


def _tick(v, unit="") -> str:
    text = f"{v:g}" if v >= 1e-3 else f"{v:.0e}"
    return text + unit


def to_uint8(img) -> np.ndarray:
    return (np.clip(img, 0.0, 1.0) * 255 + 0.5).astype(np.uint8)


def write_png(path, img, bits=8):
    """(H, W, 3) float in [0, 1] or uint8, row 0 at the top -> an 8-bit RGB PNG, each row
    Paeth-filtered (about half the size of unfiltered rows for renders); with ``bits`` < 8
    the values are rounded to that many bits first (7: a quarter smaller for renders)."""
    rgb = img if img.dtype == np.uint8 else to_uint8(img)
    if bits < 8:
        step = 1 << (8 - bits)
        rgb = np.minimum((rgb.astype(np.int32) // step) * step + step // 2, 255).astype(np.uint8)
    h, w = rgb.shape[:2]
    x = rgb.reshape(h, w * 3).astype(np.int16)
    a = np.zeros_like(x)
    a[:, 3:] = x[:, :-3]  # left
    b = np.zeros_like(x)
    b[1:] = x[:-1]  # up
    c = np.zeros_like(x)
    c[1:, 3:] = x[:-1, :-3]  # up-left
    p = a + b - c
    pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
    pred = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
    rows = ((x - pred) % 256).astype(np.uint8)
    raw = np.concatenate([np.full((h, 1), 4, np.uint8), rows], axis=1)

    def chunk(kind, body):
        return (struct.pack(">I", len(body)) + kind + body
                + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF))
    Path(path).write_bytes(b"\x89PNG\r\n\x1a\n"
                           + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                           + chunk(b"IDAT", zlib.compress(raw.tobytes(), 9))
                           + chunk(b"IEND", b""))


def resample(img, size: int) -> np.ndarray:
    """A square image box-filtered to size x size (exact for ratios of small integers)."""
    n = img.shape[0]
    g = math.gcd(n, size)
    up = np.kron(np.asarray(img, np.float64), np.ones((size // g, size // g, 1)))
    return downscale(up, n // g)


def downscale(img, factor: int) -> np.ndarray:
    """Box average over factor x factor pixels (the edges cropped to a multiple)."""
    h, w = (s // factor * factor for s in img.shape[:2])
    x = img[:h, :w].astype(np.float64)
    return x.reshape(h // factor, factor, w // factor, factor, -1).mean(axis=(1, 3))
