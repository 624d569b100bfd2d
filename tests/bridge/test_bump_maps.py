"""A Bump node on a Non-Color image's height into the Principled BSDF's Normal (through a
Normal Map into its Normal too): the bridge reads the image and the Bump's Strength,
Distance, Invert and Filter Width (tests/fidelity/test_textures_vs_cycles.py renders it
against Cycles)."""
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON  # noqa: E402
from tests.devkit.material_scenes import bumped_plane, height_texels  # noqa: E402


def module(name):
    return sys.modules[f"{ADDON}.rsm_engine.blender.{name}"]


@pytest.mark.parametrize("chained", [False, True])
def test_bump_node_on_an_image_is_read(addon, chained):
    """The height image, Strength, Distance (negated by Invert) and Filter Width come along,
    the Normal Map under the Bump too where it is there; UVs on the mesh; nothing is
    reported as not read."""
    sc, _, mat = bumped_plane(distance=0.2, strength=0.7, invert=True, chained=chained)
    mats = module("materials")
    m = mats.material_from_blender(mat)
    assert m.bump_texture is not None
    np.testing.assert_allclose(m.bump_texture.linear(), height_texels(), atol=0.51 / 255)
    assert (m.bump_strength, m.bump_distance) == pytest.approx((0.7, -0.2))
    assert m.bump_filter_width == pytest.approx(0.1)
    assert (m.normal_texture is not None) is chained
    assert mats.material_gaps(mat) == []
    dg = bpy.context.evaluated_depsgraph_get()
    scene, _ = module("extract").extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    assert scene.meshes[0].uvs is not None
    assert (scene.meshes[0].tangents is not None) is chained


def test_a_bump_not_read_is_reported(addon):
    """A Bump whose Distance is driven by a node, or whose Height is not an image's
    Color, is named and left out (the surface keeps its normal)."""
    _, _, mat = bumped_plane()
    tree = mat.node_tree
    bump = tree.nodes["Bump"]
    value = tree.nodes.new("ShaderNodeValue")
    tree.links.new(value.outputs[0], bump.inputs["Distance"])
    mats = module("materials")
    assert mats.material_from_blender(mat).bump_texture is None
    assert mats.material_gaps(mat) == ["Bump into Normal"]
    tree.links.remove(bump.inputs["Distance"].links[0])
    tree.links.new(tree.nodes["Image Texture"].outputs["Alpha"], bump.inputs["Height"])
    assert mats.material_from_blender(mat).bump_texture is None
    assert mats.material_gaps(mat) == ["Bump into Normal"]
