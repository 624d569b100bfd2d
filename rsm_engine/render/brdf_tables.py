"""The GGX lobe's lookup tables (shaders/brdf_tables.npz, from scripts/fit_ltc.py) as float
textures, uploaded once per context for every program that includes brdf.glsl or ltc.glsl:
the lobe's albedo E, its mean, the Fresnel remap's mean, the LTC fit and the split of a
diffuse bounce between the diffuse closure and the lobes (scripts/fit_bounce_share.py)."""
from __future__ import annotations

import moderngl
import numpy as np

from .gl import SHADER_DIR

TABLES_FILE = SHADER_DIR / "brdf_tables.npz"
# sampler name -> (table in the .npz, components); read with texelFetch (brdf.glsl) but LINEAR's
SAMPLERS = {"u_ggx_e": ("ggx_e", 1), "u_ggx_eavg": ("ggx_eavg", 1), "u_ior_s": ("ior_s", 1),
            "u_ltc": ("ltc", 4), "u_ltc_amp": ("ltc_amp", 4),
            "u_bounce_share": ("bounce_share", 2)}
LINEAR = {"bounce_share"}  # smooth tables read with the hardware's filter (lobes.glsl)


class BrdfTextures:
    """The tables' textures on one context, by sampler name."""

    key = "brdf_tables"  # a TargetPool resource, made once

    def __init__(self, ctx):
        with np.load(TABLES_FILE) as tables:
            arrays = {name: np.ascontiguousarray(tables[name], np.float32)
                      for name in tables.files}
        self.by_sampler = {}
        for sampler, (name, components) in SAMPLERS.items():
            table = arrays[name]
            if table.ndim == 1:
                table = table[None, :]
            if table.ndim == 3 + (components > 1):  # ior_s, bounce_share: (z, y, x[, c])
                z, y, x = table.shape[:3]
                tex = ctx.texture3d((x, y, z), components, table.tobytes(), dtype="f4")
            else:
                y, x = table.shape[:2]
                tex = ctx.texture((x, y), components, table.tobytes(), dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            if name in LINEAR:  # read with texture(), clamped to its edge texels
                tex.filter = (moderngl.LINEAR, moderngl.LINEAR)
                tex.repeat_x = tex.repeat_y = tex.repeat_z = False
            self.by_sampler[sampler] = tex

    def release(self):
        for tex in self.by_sampler.values():
            tex.release()
        self.by_sampler.clear()


def brdf_textures(device) -> dict:
    """The tables' textures (sampler name -> texture) for bind_textures / draw_fullscreen."""
    return device.targets.keep("brdf_tables", BrdfTextures.key,
                               lambda: BrdfTextures(device.ctx)).by_sampler
