"""Principled BSDF, Glossy BSDF and Mix Shader surfaces -> core Materials: the socket values
the direct light's specular reads, and the one warning that names what is not read."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON, reset_startup_scene  # noqa: E402


@pytest.fixture
def mats(addon):
    reset_startup_scene(empty=True)
    return sys.modules[ADDON + ".rsm_engine.blender.materials"]


def principled(name, **inputs):
    mat = bpy.data.materials.new(name)
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    for key, value in inputs.items():
        bsdf.inputs[key].default_value = value
    return mat, bsdf


def shader(name, kind):
    """A material whose surface is a new node of ``kind``, returned with the node."""
    mat = bpy.data.materials.new(name)
    tree = mat.node_tree
    node = tree.nodes.new(kind)
    tree.links.new(node.outputs[0], tree.nodes["Material Output"].inputs["Surface"])
    return mat, node


def test_principled_values_are_read(mats):
    mat, bsdf = principled("Lacquer", **{
        "Base Color": (0.5, 0.2, 0.1, 1.0), "Roughness": 0.35, "Metallic": 0.25,
        "IOR": 1.45, "Specular IOR Level": 0.7, "Specular Tint": (1.0, 0.8, 0.6, 1.0),
        "Coat Weight": 0.5, "Coat Roughness": 0.1, "Coat IOR": 1.6,
        "Coat Tint": (0.9, 0.9, 1.0, 1.0)})
    bsdf.distribution = 'GGX'
    m = mats.material_from_blender(mat)
    assert (m.roughness, m.metallic, m.ior, m.specular_ior_level) == pytest.approx(
        (0.35, 0.25, 1.45, 0.7))
    assert (m.coat_weight, m.coat_roughness, m.coat_ior) == pytest.approx((0.5, 0.1, 1.6))
    np.testing.assert_allclose(m.specular_tint, (1.0, 0.8, 0.6), atol=1e-6)
    np.testing.assert_allclose(m.coat_tint, (0.9, 0.9, 1.0), atol=1e-6)
    assert not m.multiscatter and m.has_specular and m.has_coat and m.has_metal_tint
    assert mats.material_gaps(mat) == []
    # Blender's default Principled BSDF has a specular lobe; Specular IOR Level 0 has none
    assert mats.material_from_blender(principled("Default")[0]).has_specular
    flat = mats.material_from_blender(principled("Flat", **{"Specular IOR Level": 0.0})[0])
    assert not flat.has_specular


def test_glossy_and_mix_shader(mats):
    glossy, node = shader("Chrome", "ShaderNodeBsdfGlossy")
    node.inputs["Color"].default_value = (0.9, 0.6, 0.3, 1.0)
    node.inputs["Roughness"].default_value = 0.2
    m = mats.material_from_blender(glossy)
    assert m.glossy_weight == 1.0 and m.base_color == (0.0, 0.0, 0.0)
    assert m.roughness == pytest.approx(0.2) and m.multiscatter
    np.testing.assert_allclose(m.glossy_color, (0.9, 0.6, 0.3), atol=1e-6)
    mix, node = shader("Satin", "ShaderNodeMixShader")
    tree = mix.node_tree
    node.inputs[0].default_value = 0.3
    diffuse = tree.nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (0.8, 0.4, 0.2, 1.0)
    gloss = tree.nodes.new("ShaderNodeBsdfGlossy")
    gloss.inputs["Roughness"].default_value = 0.4
    tree.links.new(gloss.outputs[0], node.inputs[1])  # Glossy first: its share is 1 - 0.3
    tree.links.new(diffuse.outputs[0], node.inputs[2])
    m = mats.material_from_blender(mix)
    assert m.glossy_weight == pytest.approx(0.7) and m.roughness == pytest.approx(0.4)
    np.testing.assert_allclose(m.base_color, (0.24, 0.12, 0.06), atol=1e-6)
    assert mats.material_gaps(mix) == []


def test_what_is_not_read_is_named(mats):
    mat, bsdf = principled("Velvet", **{"Sheen Weight": 0.5, "Transmission Weight": 1.0})
    tree = mat.node_tree
    noise = tree.nodes.new("ShaderNodeTexNoise")
    tree.links.new(noise.outputs["Fac"], bsdf.inputs["Roughness"])
    gaps = mats.material_gaps(mat)
    assert set(gaps) == {"Sheen Weight left out", "Transmission Weight left out",
                         "Noise Texture into Roughness"}
    assert mats.material_from_blender(mat).roughness == 0.5  # the socket's own value
    glossy, node = shader("Brushed", "ShaderNodeBsdfGlossy")
    node.distribution = 'BECKMANN'
    node.inputs["Anisotropy"].default_value = 0.5
    assert set(mats.material_gaps(glossy)) == {"Anisotropy left out",
                                               "Beckmann distribution (as GGX)"}
    mix, node = shader("TwoGlossies", "ShaderNodeMixShader")
    for i in (1, 2):
        mix.node_tree.links.new(mix.node_tree.nodes.new("ShaderNodeBsdfGlossy").outputs[0],
                                node.inputs[i])
    assert mats.material_gaps(mix) == ["Mix Shader surface"]


def test_narrow_spread_is_named(addon):
    reset_startup_scene(empty=True)
    extract = sys.modules[ADDON + ".rsm_engine.blender.extract"]
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    light = bpy.data.lights.new("Beam", 'AREA')
    light.spread = math.radians(30)
    bpy.context.scene.collection.objects.link(bpy.data.objects.new("Beam", light))
    dg = bpy.context.evaluated_depsgraph_get()
    _, stats = extract.extract_scene(dg, cam.evaluated_get(dg), 32, 32, None)
    assert stats.skipped == {extract.NARROW_SPREAD: {"Beam"}}
