"""Each material's closures as functions of the view (material_table.frag), once a frame
for the frames with specular lobes: the G-buffer and the light maps look them up
(material_table.glsl) instead of setting up Cycles' closures at every pixel, whose lookup
tables were the costly part (3-5x the G-buffer pass on llvmpipe)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import moderngl
import numpy as np

from .brdf_tables import brdf_textures
from .targets import set_uniforms
from .uniforms import set_material

if TYPE_CHECKING:
    from .frame import Device, Frame, Geometry

MU_SAMPLES = 256  # texels a row, at cos(n, v) = i / 255 (64 were 0.5% off at grazing views)
ROWS = 7  # rows a material (material_table.frag)


@dataclass(frozen=True)
class MaterialTable:
    texture: object  # RGBA32F, MU_SAMPLES x ROWS per material
    first_rows: dict  # id(Material) -> its first row
    rsm_weights: dict  # id(Material) -> the bounce's diffuse weight per unit base colour

    def uniforms(self, material) -> dict:
        return dict(u_material_row=self.first_rows[id(material)])

    def rsm_uniforms(self, material) -> dict:
        """light_view.frag's: the bounce is diffuse, with the diffuse weight at a point a
        diffuse ray reached (no specular or coat layer above it: Cycles without Reflective
        Caustics), the coat tint's view, unknown there, at cos(n, v) = 0.5
        (docs/materials.md)."""
        return dict(u_rsm_weight=self.rsm_weights[id(material)])


def drawn_materials(geometry: Geometry) -> list:
    """The distinct materials the frame draws, in a stable order."""
    seen = {}
    for batch in geometry.batches:
        for material in batch.materials:
            seen.setdefault(id(material), material)
    return list(seen.values())


def build_material_table(device: Device, frame: Frame, geometry: Geometry) -> MaterialTable:
    materials = drawn_materials(geometry) or [None]
    height = ROWS * len(materials)
    target = device.targets.target("material_table", (MU_SAMPLES, height), [(4, "f4")])
    program = device.programs.get("fullscreen.vert", "material_table.frag")
    tables = brdf_textures(device)
    set_uniforms(program, u_mu_samples=MU_SAMPLES)
    first_rows = {}
    for index, material in enumerate(materials):
        if material is None:
            break
        first_rows[id(material)] = ROWS * index
        set_material(program, material, device.geometry, tables)
        # base colour 1: the rows hold what the reader multiplies by it (and no image)
        set_uniforms(program, u_albedo=(1.0, 1.0, 1.0), u_textured=False,
                     u_first_row=ROWS * index)
        target.fbo.viewport = (0, ROWS * index, MU_SAMPLES, ROWS)
        device.targets.draw_fullscreen(program, target)
    target.fbo.viewport = (0, 0, MU_SAMPLES, height)
    target.textures[0].filter = (moderngl.NEAREST, moderngl.NEAREST)
    rows = target.read(0, 4)  # a few KB: the light maps' weights as uniforms
    half = (MU_SAMPLES - 1) / 2  # cos 0.5 falls between two texels
    lo, hi = int(np.floor(half)), int(np.ceil(half))
    bounce = ROWS - 1  # material_table.frag's last row
    weights = {key: tuple(float(c) for c in 0.5 * (rows[row + bounce, lo, :3]
                                                   + rows[row + bounce, hi, :3]))
               for key, row in first_rows.items()}
    return MaterialTable(target.textures[0], first_rows, weights)
