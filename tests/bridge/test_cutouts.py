"""Alpha cut-outs through Blender: an Image Texture's Alpha into the Principled BSDF's Alpha
is read as the cut-out (tests/fidelity/test_textures_vs_cycles.py renders the leaf card's
shadow against Cycles)."""
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON  # noqa: E402
from tests.devkit.material_scenes import leaf_alpha, leaf_scene  # noqa: E402


def test_image_alpha_is_read_as_the_cut_out(addon):
    """The base colour's image node gives the alpha too (the same pixels, read once)."""
    _, mat = leaf_scene()
    mats = sys.modules[f"{ADDON}.rsm_engine.blender.materials"]
    m = mats.material_from_blender(mat)
    assert m.alpha_texture is not None and m.alpha_texture is m.base_color_texture
    np.testing.assert_array_equal(m.alpha_texture.pixels[..., 3] / 255.0, leaf_alpha())
    assert m.has_cutout and mats.material_gaps(mat) == []


def test_a_plain_alpha_is_named_as_a_cut_out(addon):
    """A plain Alpha between 0 and 1 (which Cycles blends) is cut at 0.5: said so."""
    _, mat = leaf_scene()
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    tree.links.remove(bsdf.inputs["Alpha"].links[0])
    bsdf.inputs["Alpha"].default_value = 0.4
    mats = sys.modules[f"{ADDON}.rsm_engine.blender.materials"]
    m = mats.material_from_blender(mat)
    assert m.alpha_texture is None and m.alpha == pytest.approx(0.4)
    assert mats.material_gaps(mat) == ["Alpha between 0 and 1 (as a cut-out at 0.5)"]
