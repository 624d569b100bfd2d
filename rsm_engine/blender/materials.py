# SPDX-License-Identifier: GPL-3.0-or-later
"""Materials, images and the world, read from their shading nodes.

A Principled BSDF, Diffuse BSDF, Glossy BSDF, Mix Shader of a Diffuse and a Glossy BSDF or
Emission surface is read as plain values, with an Image Texture into the base colour, into
a Principled BSDF's Roughness and Metallic and into the Emission Color; anything else falls
back to the Viewport Display colour, and ``material_gaps`` names what was not read (and the
Principled inputs that are not modelled) so the user is told.
"""
from __future__ import annotations

import numpy as np

from ..render.scene import Material, World
from .images import image_from_blender
from .node_inputs import (BASE_COLOR_INPUT, base_color_image, bump_map, emission_image,
                          linked_node, normal_map, output_surface, socket_color, socket_value,
                          uses_nodes, value_images)

DEFAULT_MATERIAL = Material(name="Default", base_color=(0.8, 0.8, 0.8))
# Principled BSDF sockets -> core Material fields, read as plain values.
_PRINCIPLED_VALUES = {"Roughness": "roughness", "Metallic": "metallic", "IOR": "ior",
                      "Specular IOR Level": "specular_ior_level", "Coat Weight": "coat_weight",
                      "Coat Roughness": "coat_roughness", "Coat IOR": "coat_ior"}
_PRINCIPLED_COLORS = {"Specular Tint": "specular_tint", "Coat Tint": "coat_tint"}
# The surface shaders material_from_blender reads, and the inputs it reads of each.
_READ_INPUTS = {'BSDF_PRINCIPLED': ("Base Color", "Emission Color", "Emission",
                                    "Emission Strength", "Alpha", *_PRINCIPLED_VALUES,
                                    *_PRINCIPLED_COLORS),
                'BSDF_DIFFUSE': ("Color",),
                'BSDF_GLOSSY': ("Color", "Roughness"),
                'EMISSION': ("Color", "Strength")}
# Inputs not modelled, named when they change the look (value: the neutral one).
_LEFT_OUT = {'BSDF_PRINCIPLED': {"Sheen Weight": 0.0, "Transmission Weight": 0.0,
                                 "Subsurface Weight": 0.0, "Anisotropic": 0.0,
                                 "Diffuse Roughness": 0.0, "Thin Film Thickness": 0.0},
             'BSDF_GLOSSY': {"Anisotropy": 0.0}}
_GGX = ('GGX', 'MULTI_GGX')  # the microfacet distributions modelled
# Principled inputs an Image Texture may drive -> the core Material's image field
_VALUE_IMAGES = {"Roughness": "roughness_texture", "Metallic": "metallic_texture"}


# --------------------------------------------------------------------------- materials, world

def material_from_blender(mat, cache=None) -> Material:
    """Principled BSDF / Diffuse / Glossy / Mix of Diffuse and Glossy / Emission read from
    the node tree, else diffuse_color; Image Textures into the base colour, Roughness and
    Metallic (the plain values are then their means), an image's Alpha into Alpha, a
    Normal Map's image and an image into Emission Color (or an Emission shader's Color) come
    along. Images come from ``cache`` when unchanged
    (image_from_blender)."""
    if mat is None:
        return DEFAULT_MATERIAL
    base = tuple(float(c) for c in mat.diffuse_color[:3])
    texture = None
    image_node_base = base_color_image(mat)
    if image_node_base is not None:
        texture = image_from_blender(image_node_base, cache)
        if texture is not None:
            base = _image_mean(texture)
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL') if uses_nodes(mat) else None
    values = dict(base_color=base)
    if node is not None:
        values = _surface_values(node, base, texture is not None)
    for name, image_node in value_images(mat).items():
        # the base colour's image node again (its Alpha): the same pixels, read once
        image = texture if image_node == image_node_base else image_from_blender(image_node,
                                                                                 cache)
        if image is None:
            continue
        if name == "Alpha":  # cut out where its alpha is under 0.5
            values["alpha_texture"] = image
            continue
        values[_VALUE_IMAGES[name]] = image  # the plain value (the material table's) is
        values[_PRINCIPLED_VALUES[name]] = image.mean_gray()  # its mean
    mapped = normal_map(mat)
    if mapped is not None:
        image = image_from_blender(mapped[0], cache)
        if image is not None:
            values.update(normal_texture=image, normal_strength=mapped[1])
    bump = bump_map(mat)
    image = None if bump is None else image_from_blender(bump[0], cache)
    if image is not None:
        values.update(bump_texture=image, bump_strength=bump[1], bump_distance=bump[2],
                      bump_filter_width=bump[3])
    glow = emission_image(mat)
    image = None if glow is None else (texture if glow[0] == image_node_base
                                       else image_from_blender(glow[0], cache))
    if image is not None:  # the plain colour holds its mean (whether the material emits)
        values.update(emission_texture=image, emission_color=_image_mean(image))
    return Material(name=mat.name, base_color_texture=texture, **values)


def _image_mean(image) -> tuple:
    """An image's mean linear colour, from a few thousand texels."""
    step = max(1, int(np.sqrt(image.pixels.shape[0] * image.pixels.shape[1] / 4096)))
    return tuple(float(v) for v in image.linear(step).reshape(-1, 3).mean(axis=0))


def _surface_values(node, base, textured) -> dict:
    """The core Material fields a surface node gives (base: the fallback base colour)."""
    if node.type == 'BSDF_PRINCIPLED':
        values = dict(
            base_color=base if textured else socket_color(node, ("Base Color",), base),
            emission_color=socket_color(node, ("Emission Color", "Emission"), (0.0,) * 3),
            emission_strength=socket_value(node, "Emission Strength", 1.0),
            alpha=socket_value(node, "Alpha", 1.0),
            multiscatter=getattr(node, "distribution", 'MULTI_GGX') == 'MULTI_GGX')
        defaults = Material()
        for socket, field in _PRINCIPLED_VALUES.items():
            values[field] = socket_value(node, socket, getattr(defaults, field))
        for socket, field in _PRINCIPLED_COLORS.items():
            values[field] = socket_color(node, (socket,), getattr(defaults, field))
        return values
    if node.type == 'BSDF_DIFFUSE':
        return dict(base_color=base if textured else socket_color(node, ("Color",), base))
    if node.type == 'BSDF_GLOSSY':
        return dict(base_color=(0.0, 0.0, 0.0), **_glossy_values(node, 1.0))
    if node.type == 'EMISSION':
        return dict(base_color=(0.0, 0.0, 0.0),
                    emission_color=socket_color(node, ("Color",), (1.0, 1.0, 1.0)),
                    emission_strength=socket_value(node, "Strength", 1.0))
    mix = _diffuse_glossy_mix(node)
    if mix is not None:
        diffuse, glossy, fac = mix
        color = socket_color(diffuse, ("Color",), base)
        return dict(base_color=tuple((1.0 - fac) * c for c in color),
                    **_glossy_values(glossy, fac))
    return dict(base_color=base)


def _glossy_values(node, weight) -> dict:
    return dict(glossy_color=socket_color(node, ("Color",), (0.8, 0.8, 0.8)),
                roughness=socket_value(node, "Roughness", 0.5), glossy_weight=float(weight),
                multiscatter=getattr(node, "distribution", 'MULTI_GGX') == 'MULTI_GGX')


def _diffuse_glossy_mix(node):
    """(Diffuse BSDF, Glossy BSDF, the Glossy's share) of a Mix Shader of the two with a
    plain factor, in either order; else None."""
    if node.type != 'MIX_SHADER' or len(node.inputs) < 3 or node.inputs[0].is_linked:
        return None
    first, second = linked_node(node.inputs[1]), linked_node(node.inputs[2])
    fac = min(max(float(node.inputs[0].default_value), 0.0), 1.0)
    kinds = (getattr(first, "type", None), getattr(second, "type", None))
    if kinds == ('BSDF_DIFFUSE', 'BSDF_GLOSSY'):
        return first, second, fac
    if kinds == ('BSDF_GLOSSY', 'BSDF_DIFFUSE'):
        return second, first, 1.0 - fac
    return None


def material_gaps(mat) -> list:
    """What material_from_blender cannot read of ``mat``: "<node> into <input>" where a
    texture or another node drives an input it reads, "<shader> surface" for a surface it
    does not read, and "<input> left out" for a Principled input it does not model."""
    if mat is None or not uses_nodes(mat):
        return []
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL')
    if node is None:
        return []
    mix = _diffuse_glossy_mix(node)
    if mix is not None:
        return _input_gaps(mix[0], {}) + _input_gaps(mix[1], {})
    if node.type not in _READ_INPUTS:
        return [f"{node.bl_label} surface"]
    images = value_images(mat)
    base = BASE_COLOR_INPUT.get(node.type)
    if base_color_image(mat) is not None:
        images[base] = base_color_image(mat)
    glow = emission_image(mat)
    if glow is not None:
        images[glow[1]] = glow[0]
    gaps = _input_gaps(node, images) + _normal_gaps(mat, node)
    alpha = socket_value(node, "Alpha", 1.0) if "Alpha" in node.inputs else 1.0
    if 0.0 < alpha < 1.0:  # Cycles blends it; we cut out under 0.5, keep it above
        gaps.append("Alpha between 0 and 1 (as a cut-out at 0.5)")
    return list(dict.fromkeys(gaps))  # one image into two inputs: named once


def _normal_gaps(mat, node) -> list:
    """What drives the surface's Normal when it is not a normal map or a bump map read
    (normal_map, bump_map)."""
    src = linked_node(node.inputs.get("Normal"))
    if src is None:
        return []
    found = []
    if src.type == 'BUMP':
        bump = bump_map(mat)
        if bump is None:
            return [f"{src.bl_label} into Normal"]
        found.append(bump[0].image)
        src = linked_node(src.inputs.get("Normal"))
    gaps = []
    if src is not None:
        mapped = normal_map(mat)
        if mapped is None:
            gaps.append(f"{src.bl_label} into Normal")
        else:
            found.append(mapped[0].image)
    return gaps + [f"missing image '{image.name}'" for image in found
                   if image.size[0] * image.size[1] == 0]


def _input_gaps(node, images) -> list:
    """The inputs of ``node`` that material_from_blender reads but something drives, and
    those it does not model that are not neutral (``images``: {input: the Image Texture
    node read into it})."""
    gaps = [f"{name} left out" for name, neutral in _LEFT_OUT.get(node.type, {}).items()
            if name in node.inputs and socket_value(node, name, neutral) != neutral]
    distribution = getattr(node, "distribution", 'GGX')
    if node.type in _LEFT_OUT and distribution not in _GGX:
        gaps.append(f"{distribution.replace('_', ' ').title()} distribution (as GGX)")
    for name in _READ_INPUTS.get(node.type, ()):
        sock = node.inputs.get(name)
        src = linked_node(sock) if sock is not None else None
        if src is None or src.type == 'RGB':
            continue
        image = (images or {}).get(name)
        if src == image:
            if image.image.size[0] * image.image.size[1] == 0:
                gaps.append(f"missing image '{image.image.name}'")
            continue
        gaps.append(f"{src.bl_label} into {name}")
    return gaps


def world_from_blender(world) -> World:
    """Background node Color x Strength, else world.color; no world is black."""
    if world is None:
        return World(color=(0.0, 0.0, 0.0))
    color = tuple(float(c) for c in world.color[:3])
    node = output_surface(world.node_tree, 'OUTPUT_WORLD') if uses_nodes(world) else None
    if node is not None and node.type == 'BACKGROUND':
        background = socket_color(node, ("Color",), color)
        strength = socket_value(node, "Strength", 1.0)
        color = tuple(x * strength for x in background)
    return World(color=color)
