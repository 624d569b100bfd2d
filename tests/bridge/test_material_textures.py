"""Image Texture nodes into a Principled BSDF's Roughness and Metallic: read as Blender
converts their colour to a float (gray), with the base colour's UVs and image cache
(tests/fidelity/test_textures_vs_cycles.py renders them against Cycles)."""
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON  # noqa: E402
from tests.devkit.material_scenes import GRAY, ROUGH, textured_plane  # noqa: E402


def module(name):
    return sys.modules[f"{ADDON}.rsm_engine.blender.{name}"]


def test_images_into_roughness_and_metallic_are_read(addon):
    """The images come along as linear pixels with the mesh's UVs, the plain values are
    their mean gray, and nothing is reported as not read."""
    sc, mat = textured_plane()
    mats = module("materials")
    m = mats.material_from_blender(mat)
    assert m.roughness_texture is not None and m.metallic_texture is not None
    # an 8-bit image: within a level of the values set
    np.testing.assert_allclose(m.roughness_texture.linear()[..., :3], ROUGH, atol=1.01 / 255)
    assert m.roughness == pytest.approx(float(np.mean(ROUGH @ GRAY)), abs=1.01 / 255)
    assert m.metallic == pytest.approx(0.5, rel=1e-5)
    assert mats.material_gaps(mat) == []
    dg = bpy.context.evaluated_depsgraph_get()
    scene, _ = module("extract").extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    assert all(mesh.uvs is not None for mesh in scene.meshes)


def test_an_images_alpha_into_roughness_is_reported_not_read(addon):
    """Only an image's Color is read into Roughness and Metallic: its Alpha is named."""
    _, mat = textured_plane(output="Alpha")
    mats = module("materials")
    m = mats.material_from_blender(mat)
    assert m.roughness_texture is None and m.metallic_texture is None
    assert set(mats.material_gaps(mat)) == {"Image Texture into Roughness",
                                           "Image Texture into Metallic"}
