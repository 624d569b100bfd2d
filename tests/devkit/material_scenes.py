"""Small Blender scenes for texture sets, normal maps and alpha cut-outs (issue 15): the
bridge tests read them, the fidelity tests render them with Cycles and with ours. Images
are made with numpy and packed; every scene is framed exactly by an orthographic camera
straight down, so each texel of a 2 x 2 image is one quarter of the frame."""
from __future__ import annotations

import math

import numpy as np

from .blender import reset_startup_scene

GRAY = np.array([0.2126, 0.7152, 0.0722])  # Blender's Color -> Float (Rec.709)
# 2 x 2 texels, rows bottom-up (Image.pixels' order), Non-Color
ROUGH = np.array([[(0.25, 0.25, 0.25), (0.6, 0.6, 0.6)],
                  [(0.2, 0.5, 0.3), (0.9, 0.9, 0.9)]])
METAL = np.array([[(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)],
                  [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)]])
# 8-bit values of tangent-space normals
NORMALS = np.round(np.array([[(0.5, 0.5, 1.0), (0.8, 0.5, 0.9)],
                             [(0.5, 0.8, 0.9), (0.3, 0.65, 0.95)]]) * 255) / 255
LEAF_TEXELS = 128


def image(name, texels, colorspace="Non-Color"):
    import bpy
    h, w = texels.shape[:2]
    img = bpy.data.images.new(name, w, h, alpha=texels.shape[2] == 4)
    img.colorspace_settings.name = colorspace
    rgba = texels if texels.shape[2] == 4 else np.concatenate(
        [texels, np.ones((h, w, 1))], axis=2)
    img.pixels.foreach_set(rgba.astype(np.float32).ravel())
    img.pack()
    return img


def add_overhead_spot(sc):
    """The textured planes' light: a 60 W point-like spot 1.2 m up, its cone wide open."""
    import bpy
    light = bpy.data.lights.new("Spot", 'SPOT')
    light.energy, light.shadow_soft_size = 60.0, 0.0
    light.spot_size, light.spot_blend = math.pi, 0.0
    spot = bpy.data.objects.new("Spot", light)
    spot.location = (0.15, 0.1, 1.2)
    sc.collection.objects.link(spot)


def top_view(sc, ortho_scale, size):
    """An orthographic camera 5 m above the origin looking down, no world."""
    import bpy
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.data.type, cam.data.ortho_scale = 'ORTHO', ortho_scale
    cam.location = (0, 0, 5)
    sc.collection.objects.link(cam)
    sc.camera = cam
    sc.render.resolution_x = sc.render.resolution_y = size
    sc.render.resolution_percentage = 100
    sc.world = None


def textured_plane(output="Color"):
    """A 2 m plane with ROUGH and METAL (Closest) into Roughness and Metallic (from the
    images' ``output``) under a spot of radius 0 (no sampling noise in Cycles' direct
    light); 32 px. Returns (scene, material)."""
    import bpy
    reset_startup_scene(empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.active_object
    mat = bpy.data.materials.new("Textured")
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.45, 0.2, 1.0)
    for socket, name, texels in (("Roughness", "Rough", ROUGH), ("Metallic", "Metal", METAL)):
        tex = tree.nodes.new("ShaderNodeTexImage")
        tex.image, tex.interpolation = image(name, texels), "Closest"
        tree.links.new(tex.outputs[output], bsdf.inputs[socket])
    plane.data.materials.append(mat)
    add_overhead_spot(sc)
    top_view(sc, 2.0, 32)
    return sc, mat


def mapped_plane(strength=1.0, node_input="Color", turn=0.0, ngon=False):
    """A 2 m plane (turned ``turn`` about z: a quarter turn keeps it framed; with ``ngon``
    one face of 8 corners) with NORMALS (Closest) through a Normal Map node (its
    ``node_input``) into a Principled BSDF of roughness 0.4, under an oblique sun; 32 px.
    Returns (scene, plane, material)."""
    import bpy
    reset_startup_scene(empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.active_object
    if ngon:
        bpy.ops.object.mode_set(mode='EDIT')
        bpy.ops.mesh.select_all(action='SELECT')
        bpy.ops.mesh.subdivide(number_cuts=1)
        bpy.ops.mesh.dissolve_faces()
        bpy.ops.object.mode_set(mode='OBJECT')
    plane.rotation_euler = (0.0, 0.0, turn)
    mat = bpy.data.materials.new("Mapped")
    tree = mat.node_tree
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image, tex.interpolation = image("Bumps", NORMALS), "Closest"
    nmap = tree.nodes.new("ShaderNodeNormalMap")
    nmap.inputs["Strength"].default_value = strength
    bsdf = tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.4
    tree.links.new(tex.outputs["Color"], nmap.inputs[node_input])
    tree.links.new(nmap.outputs["Normal"], bsdf.inputs["Normal"])
    plane.data.materials.append(mat)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    sun.data.energy, sun.data.angle = 3.0, 0.0
    sun.rotation_euler = (math.radians(40), math.radians(-25), 0.0)
    sc.collection.objects.link(sun)
    top_view(sc, 2.0, 32)
    bpy.context.view_layer.update()
    return sc, plane, mat


def leaf_alpha():
    """A leaf, numpy only: a pointed blade with a stem and three notches on each side,
    alpha 1 inside and 0 outside, (N, N) rows bottom-up."""
    n = LEAF_TEXELS
    j, i = np.mgrid[0:n, 0:n]
    u, v = (i + 0.5) / n - 0.5, (j + 0.5) / n  # u across, v along the leaf
    half_width = 0.32 * np.sin(np.pi * np.clip((v - 0.12) / 0.8, 0.0, 1.0))
    blade = np.abs(u) < half_width
    for k, at in enumerate((0.35, 0.52, 0.69)):
        side = 1 if k % 2 == 0 else -1
        blade &= np.hypot(u - side * half_width, v - at) > 0.06
        blade &= np.hypot(u + side * half_width, v - at - 0.08) > 0.05
    stem = (np.abs(u) < 0.015) & (v < 0.15) & (v > 0.02)
    return (blade | stem).astype(np.float32)


def leaf_scene(card_visible=False, size=64):
    """A white floor, a 1.6 m leaf card 0.6 m above it (hidden from the camera unless
    ``card_visible``, so its shadow is seen), a sun 0.5 degrees wide from 10 degrees off
    the zenith; the card's Base Color and Alpha from one RGBA image (8-bit sRGB, straight
    alpha). Returns (scene, card material)."""
    import bpy
    reset_startup_scene(empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=6.0)
    floor = bpy.context.active_object
    white = bpy.data.materials.new("Floor")
    white.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    floor.data.materials.append(white)
    bpy.ops.mesh.primitive_plane_add(size=1.6, location=(0.0, 0.0, 0.6),
                                     rotation=(0.0, 0.0, math.radians(20)))
    card = bpy.context.active_object
    card.visible_camera = card_visible
    rgba = np.zeros((LEAF_TEXELS, LEAF_TEXELS, 4))
    rgba[..., :3] = (0.2, 0.5, 0.1)
    rgba[..., 3] = leaf_alpha()
    mat = bpy.data.materials.new("Leaf")
    tree = mat.node_tree
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = image("Leaf", rgba, colorspace="sRGB")
    bsdf = tree.nodes["Principled BSDF"]
    tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    tree.links.new(tex.outputs["Alpha"], bsdf.inputs["Alpha"])
    card.data.materials.append(mat)
    sun = bpy.data.objects.new("Sun", bpy.data.lights.new("Sun", 'SUN'))
    sun.data.energy, sun.data.angle = 3.0, math.radians(0.5)
    sun.rotation_euler = (math.radians(10), 0.0, 0.0)
    sc.collection.objects.link(sun)
    top_view(sc, 2.4, size)
    bpy.context.view_layer.update()
    return sc, mat


def glow_texels(n=24):
    """A smooth periodic RGB pattern, numpy only, (n, n, 3) rows bottom-up: waves in red,
    green and blue along different directions (every channel from 0 to 1)."""
    j, i = np.mgrid[0:n, 0:n]
    u, v = (i + 0.5) / n, (j + 0.5) / n
    red = 0.5 + 0.5 * np.sin(2 * np.pi * 2 * u) * np.cos(2 * np.pi * v)
    green = 0.5 + 0.5 * np.cos(2 * np.pi * (u + v))
    blue = 0.5 + 0.5 * np.sin(2 * np.pi * v)
    return np.stack([red, green, blue], axis=2)


def emission_plane(shader="PRINCIPLED", strength=2.5, size=48, interpolation="Linear"):
    """A 2 m plane whose Emission Color (``shader`` 'PRINCIPLED', base colour 0.3 gray) or
    Emission shader's Color ('EMISSION') is glow_texels (8-bit sRGB, Linear: magnified 2x,
    so no mipmap is read) times ``strength``, under a spot of radius 0; ``size`` px.
    Returns (scene, material)."""
    import bpy
    reset_startup_scene(empty=True)
    sc = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=2.0)
    plane = bpy.context.active_object
    mat = bpy.data.materials.new("Glow")
    tree = mat.node_tree
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = image("Glow", glow_texels(), colorspace="sRGB")
    tex.interpolation = interpolation
    if shader == "EMISSION":
        node = tree.nodes.new("ShaderNodeEmission")
        node.inputs["Strength"].default_value = strength
        tree.links.new(node.outputs["Emission"],
                       tree.nodes["Material Output"].inputs["Surface"])
        tree.links.new(tex.outputs["Color"], node.inputs["Color"])
    else:
        node = tree.nodes["Principled BSDF"]
        node.inputs["Base Color"].default_value = (0.3, 0.3, 0.3, 1.0)
        node.inputs["Emission Strength"].default_value = strength
        tree.links.new(tex.outputs["Color"], node.inputs["Emission Color"])
    plane.data.materials.append(mat)
    add_overhead_spot(sc)
    top_view(sc, 2.0, size)
    return sc, mat


def height_texels(n=16):
    """A smooth periodic height field, numpy only, (n, n, 3) gray rows bottom-up, 0 to 1."""
    j, i = np.mgrid[0:n, 0:n]
    u, v = (i + 0.5) / n, (j + 0.5) / n
    h = 0.5 + 0.5 * np.sin(2 * np.pi * 2 * u) * np.sin(2 * np.pi * v)
    return np.repeat(h[..., None], 3, axis=2)


def bumped_plane(distance=0.1, strength=1.0, invert=False, chained=False, size=64):
    """A 2 m plane with height_texels (Non-Color, Linear: 4 px a texel) into a Bump node
    (Distance, Strength, Invert) into a Principled BSDF's Normal of roughness 0.4 (with
    ``chained`` a Normal Map of NORMALS at strength 0.5 into the Bump's Normal), under the
    oblique sun of mapped_plane; ``size`` px. Returns (scene, plane, material)."""
    import bpy
    sc, plane, mat = mapped_plane(0.5)
    sc.render.resolution_x = sc.render.resolution_y = size
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    nmap = tree.nodes["Normal Map"]
    tex = tree.nodes.new("ShaderNodeTexImage")
    tex.image = image("Height", height_texels())
    bump = tree.nodes.new("ShaderNodeBump")
    bump.inputs["Distance"].default_value = distance
    bump.inputs["Strength"].default_value = strength
    bump.invert = invert
    tree.links.new(tex.outputs["Color"], bump.inputs["Height"])
    tree.links.new(bump.outputs["Normal"], bsdf.inputs["Normal"])
    if chained:
        tree.links.new(nmap.outputs["Normal"], bump.inputs["Normal"])
    else:
        tree.nodes.remove(nmap)
    bpy.context.view_layer.update()
    return sc, plane, mat
