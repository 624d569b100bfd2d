# SPDX-License-Identifier: GPL-3.0-or-later
"""Image Texture nodes' images read into the core's ImageTexture, through the scene cache
while their pixels are unchanged (materials.py finds the nodes)."""
from __future__ import annotations

import os

import bpy
import numpy as np

from ..render.scene import ImageTexture


def _image_key(img, node):
    """What an image's pixels depend on, or None when that cannot be told (edited in
    Blender since it was loaded, a movie or sequence): then it is read every time."""
    if img.is_dirty or img.source not in ('FILE', 'GENERATED'):
        return None
    stamp = None
    if img.packed_file is not None:
        stamp = ("packed", img.packed_file.size)
    elif img.source == 'FILE':
        try:
            stamp = os.stat(bpy.path.abspath(img.filepath, library=img.library)).st_mtime_ns
        except OSError:
            return None
    else:
        stamp = (img.generated_type, tuple(img.generated_color), img.generated_width,
                 img.generated_height, img.use_generated_float)
    return (img.name, tuple(img.size), img.channels, img.is_float,
            img.colorspace_settings.name, img.filepath_raw, stamp, node.interpolation,
            node.extension)


def image_from_blender(node, cache=None) -> ImageTexture | None:
    """An Image Texture node's image, or None when it has no pixels (a missing file). Reading
    one is the slow part (a 4K image: ~1 s of Image.pixels), so ``cache`` (a
    scene_cache.CachePass) hands back the same ImageTexture while the image is unchanged,
    and the renderer keeps its texture for as long as it gets that object."""
    if cache is None:
        return _read_image(node)
    img = node.image
    return cache.image(img.as_pointer(), _image_key(img, node), lambda: _read_image(node))


def _read_image(node) -> ImageTexture | None:
    """Byte images stay 8-bit, sRGB-encoded unless their colour space is Non-Color or
    linear (the GPU decodes them); float images are linear already."""
    img = node.image
    width, height = (int(v) for v in img.size)
    channels = int(img.channels)
    if width * height * channels == 0:
        return None
    px = np.empty(width * height * channels, np.float32)
    img.pixels.foreach_get(px)
    px = px.reshape(height, width, channels)
    if channels < 3:
        px = np.repeat(px[..., :1], 3, axis=2)
    if not img.is_float:
        px = (px * 255.0 + 0.5).astype(np.uint8)  # what the byte buffer holds
    return ImageTexture(
        name=img.name, pixels=px, srgb="sRGB" in img.colorspace_settings.name,
        interpolation="Closest" if node.interpolation == 'Closest' else "Linear",
        extension="REPEAT" if node.extension == 'REPEAT' else "EXTEND")
