"""Image Texture nodes into a Principled BSDF's Roughness and Metallic: read as Blender
converts their colour to a float (gray), with the base colour's UVs and image cache; and into
Emission Color (tests/fidelity/test_textures_vs_cycles.py renders them against Cycles)."""
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON  # noqa: E402
from tests.devkit.material_scenes import (GRAY, ROUGH, emission_plane, glow_texels,  # noqa: E402
                                         textured_plane)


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


@pytest.mark.parametrize("shader", ["PRINCIPLED", "EMISSION"])
def test_an_image_into_emission_color_is_read(addon, shader):
    """The image into a Principled BSDF's Emission Color or an Emission shader's Color
    comes along (sRGB, decoded by the GPU), with Emission Strength, the plain colour its
    mean, UVs on the mesh; nothing is reported as not read."""
    sc, mat = emission_plane(shader, strength=2.5)
    mats = module("materials")
    m = mats.material_from_blender(mat)
    assert m.emission_texture is not None and m.emission_texture.srgb
    assert m.emission_strength == pytest.approx(2.5)
    want = glow_texels()
    np.testing.assert_allclose(m.emission_texture.pixels[..., :3] / 255.0, want,
                               atol=0.51 / 255)
    assert np.all(np.asarray(m.emission_color) > 0.05) and m.emits
    assert m.base_color_texture is None
    assert mats.material_gaps(mat) == []
    dg = bpy.context.evaluated_depsgraph_get()
    scene, _ = module("extract").extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    assert all(mesh.uvs is not None for mesh in scene.meshes)


def test_emission_inputs_not_read_are_named(addon):
    """An image into Emission Strength, or one into Emission Color through a Mapping (its
    Vector linked), is not read: the one unread-nodes warning names each."""
    _, mat = emission_plane()
    tree = mat.node_tree
    bsdf, tex = tree.nodes["Principled BSDF"], tree.nodes["Image Texture"]
    tree.links.new(tex.outputs["Alpha"], bsdf.inputs["Emission Strength"])
    mats = module("materials")
    assert mats.material_gaps(mat) == ["Image Texture into Emission Strength"]
    tree.links.remove(bsdf.inputs["Emission Strength"].links[0])
    mapping = tree.nodes.new("ShaderNodeMapping")
    tree.links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
    m = mats.material_from_blender(mat)
    assert m.emission_texture is None
    assert mats.material_gaps(mat) == ["Image Texture into Emission Color"]
