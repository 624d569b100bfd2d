# SPDX-License-Identifier: GPL-3.0-or-later
"""Shading node trees: the node into a material's Surface, plain socket values, and which
Image Texture nodes feed which inputs (the base colour, Roughness, Metallic, Alpha, a Normal
Map, a Bump node, the emission). materials.py reads them into the core's Material; meshes.py
asks whether a material reads UVs and tangents."""
from __future__ import annotations

import bpy

_ALWAYS_NODES = bpy.app.version >= (5, 0, 0)
BASE_COLOR_INPUT = {'BSDF_PRINCIPLED': "Base Color", 'BSDF_DIFFUSE': "Color"}
EMISSION_INPUT = {'BSDF_PRINCIPLED': "Emission Color", 'EMISSION': "Color"}
NORMAL_MAPPED = ('BSDF_PRINCIPLED', 'BSDF_DIFFUSE')  # surfaces whose Normal is read
VALUE_IMAGES = ("Roughness", "Metallic")  # Principled inputs an image's Color may drive


# --------------------------------------------------------------------------- node trees

def linked_output(socket):
    """The output socket feeding ``socket`` through reroutes, or None when unlinked or
    muted."""
    while socket is not None and socket.is_linked:
        link = socket.links[0]
        if getattr(link, "is_muted", False) or not link.is_valid:
            return None
        if link.from_node.type != 'REROUTE':
            return link.from_socket
        socket = link.from_node.inputs[0] if link.from_node.inputs else None
    return None


def linked_node(socket):
    """The node feeding ``socket`` through reroutes, or None when unlinked or muted."""
    output = linked_output(socket)
    return output.node if output is not None else None


def output_surface(node_tree, output_type):
    """The node into the Surface of the tree's active output (EEVEE's, else All)."""
    if node_tree is None:
        return None
    out = None
    for target in ('EEVEE', 'ALL'):
        try:
            out = node_tree.get_output_node(target)
        except (AttributeError, TypeError):
            out = None
        if out is not None:
            break
    if out is None:
        out = next((n for n in node_tree.nodes if n.type == output_type), None)
    if out is None or "Surface" not in out.inputs:
        return None
    return linked_node(out.inputs["Surface"])


def socket_color(node, names, fallback):
    for name in names:
        sock = node.inputs.get(name)
        if sock is None:
            continue
        if not sock.is_linked:
            return tuple(float(c) for c in sock.default_value[:3])
        src = linked_node(sock)
        if src is not None and src.type == 'RGB':
            return tuple(float(c) for c in src.outputs[0].default_value[:3])
        return fallback
    return fallback


def socket_value(node, name, fallback):
    sock = node.inputs.get(name)
    if sock is None or sock.is_linked:
        return fallback
    return float(sock.default_value)


def uses_nodes(idblock):
    if idblock.node_tree is None:
        return False
    # Blender 5.0 always uses the node tree (use_nodes is deprecated and always True).
    return _ALWAYS_NODES or getattr(idblock, "use_nodes", True)


# --------------------------------------------------------------------------- images

def base_color_image(mat):
    """The Image Texture node that gives ``mat`` its base colour, read at the render UV map
    (nothing into its Vector input, flat projection), or None."""
    if mat is None or not uses_nodes(mat):
        return None
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL')
    name = BASE_COLOR_INPUT.get(node.type) if node is not None else None
    return image_into(node, name) if name else None


def reads_uvs(mat) -> bool:
    """Whether ``mat`` reads an image at the mesh's UVs (base colour, roughness, metallic,
    normal map, emission)."""
    return (base_color_image(mat) is not None or bool(value_images(mat))
            or normal_map(mat) is not None or emission_image(mat) is not None
            or bump_map(mat) is not None)


def emission_image(mat):
    """(Image Texture node, the input it drives) of an image's Color into a Principled
    BSDF's Emission Color or an Emission shader's Color, or None."""
    if mat is None or not uses_nodes(mat):
        return None
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL')
    name = EMISSION_INPUT.get(node.type) if node is not None else None
    image = image_into(node, name, "Color") if name else None
    return None if image is None else (image, name)


def _normal_input(mat):
    """The node into the surface's Normal (Principled or Diffuse BSDF), or None."""
    if mat is None or not uses_nodes(mat):
        return None
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL')
    if node is None or node.type not in NORMAL_MAPPED:
        return None
    return linked_node(node.inputs.get("Normal"))


def normal_map(mat):
    """(Image Texture node, Strength, UV Map) of a tangent-space Normal Map node into the
    surface's Normal (or into the Normal of a Bump node there), its Color from the image, or
    None. Its tangents are those of its UV Map ("": the render UV map), the image is read
    at the render UV map, as in Cycles."""
    nmap = _normal_input(mat)
    if nmap is not None and nmap.type == 'BUMP':
        nmap = linked_node(nmap.inputs.get("Normal"))
    if nmap is None or nmap.type != 'NORMAL_MAP' or nmap.space != 'TANGENT':
        return None
    strength = nmap.inputs.get("Strength")
    if strength is None or strength.is_linked:
        return None
    image = image_into(nmap, "Color", "Color")
    return None if image is None else (image, float(strength.default_value), nmap.uv_map)


def bump_map(mat):
    """(Image Texture node, Strength, Distance (negative with Invert), Filter Width) of a
    Bump node into the surface's Normal, an image's Color into its Height and plain values
    in the rest, or None."""
    bump = _normal_input(mat)
    if bump is None or bump.type != 'BUMP':
        return None
    values = [bump.inputs.get(name) for name in ("Strength", "Distance")]
    if any(sock is None or sock.is_linked for sock in values):
        return None
    width = bump.inputs.get("Filter Width")  # Blender 5.0; 0.1 before it
    if width is not None and width.is_linked:
        return None
    image = image_into(bump, "Height", "Color")
    if image is None:
        return None
    distance = float(values[1].default_value) * (-1.0 if bump.invert else 1.0)
    return (image, float(values[0].default_value), distance,
            0.1 if width is None else float(width.default_value))


def image_into(node, name, output=None):
    """The Image Texture node into ``node``'s input ``name`` (from its ``output`` socket
    where given), read at the render UV map (nothing into its Vector, flat projection), or
    None."""
    sock = linked_output(node.inputs.get(name))
    src = sock.node if sock is not None else None
    if src is None or src.type != 'TEX_IMAGE' or src.image is None:
        return None
    if output is not None and sock.name != output:
        return None
    vector = src.inputs.get("Vector")
    if (vector is not None and vector.is_linked) or src.projection != 'FLAT':
        return None
    return src


def value_images(mat) -> dict:
    """The Image Texture nodes into a Principled BSDF's Roughness and Metallic (their Color,
    converted to gray as Blender does) and Alpha (their Alpha): {input name: node}."""
    if mat is None or not uses_nodes(mat):
        return {}
    node = output_surface(mat.node_tree, 'OUTPUT_MATERIAL')
    if node is None or node.type != 'BSDF_PRINCIPLED':
        return {}
    found = {name: image_into(node, name, "Color") for name in VALUE_IMAGES}
    found["Alpha"] = image_into(node, "Alpha", "Alpha")  # an image's alpha: a cut-out
    return {name: src for name, src in found.items() if src is not None}
