"""The demo scene, a Cornell box built with bpy: red left wall, green right wall, white floor,
ceiling and back wall, a tall block, a subdivided Suzanne and one spot light under the
ceiling shining down. The engine renders it with soft shadows and red/green colour bleeding.

    python scripts/demo_scene.py out/cornell.blend   # save it to open in Blender

scripts/render.py renders it when given no .blend file.
"""
from __future__ import annotations

import math
import sys

import bpy

# Albedos of the classic Cornell box (linear).
WHITE = (0.73, 0.73, 0.73)
RED = (0.63, 0.065, 0.05)
GREEN = (0.14, 0.45, 0.091)


def _material(name, color):
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*color, 1.0)
    if mat.node_tree is None:  # Blender < 5.0 makes node trees only on request
        mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == 'BSDF_PRINCIPLED')
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    return mat


def _quad_object(name, corners, mat, collection):
    me = bpy.data.meshes.new(name)
    me.from_pydata(corners, [], [(0, 1, 2, 3)])
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    collection.objects.link(ob)
    return ob


def build(scene=None, resolution=(512, 512)):
    """Fill ``scene`` (a new empty file's scene by default) with the box; returns it."""
    if scene is None:
        bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
        scene = bpy.context.scene
    col = scene.collection
    white, red, green = _material("White", WHITE), _material("Red", RED), _material("Green", GREEN)

    # A 2 m box, x in [-1, 1], y in [-1, 1] (open towards -y), z in [0, 2]. Normals point in.
    s = 1.0
    _quad_object("Floor", [(-s, -s, 0), (s, -s, 0), (s, s, 0), (-s, s, 0)], white, col)
    _quad_object("Ceiling", [(-s, -s, 2), (-s, s, 2), (s, s, 2), (s, -s, 2)], white, col)
    _quad_object("Back", [(-s, s, 0), (s, s, 0), (s, s, 2), (-s, s, 2)], white, col)
    _quad_object("Left", [(-s, -s, 0), (-s, s, 0), (-s, s, 2), (-s, -s, 2)], red, col)
    _quad_object("Right", [(s, -s, 0), (s, -s, 2), (s, s, 2), (s, s, 0)], green, col)

    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(-0.35, 0.3, 0.6))
    block = bpy.context.object
    block.name = "Block"
    block.scale = (0.55, 0.55, 1.2)
    block.rotation_euler = (0, 0, math.radians(20))
    block.data.materials.append(white)

    bpy.ops.mesh.primitive_monkey_add(size=0.7, location=(0.42, -0.25, 0.36))
    monkey = bpy.context.object
    monkey.name = "Suzanne"
    monkey.rotation_euler = (math.radians(-10), 0, math.radians(-25))
    monkey.modifiers.new("Subdivision", 'SUBSURF').levels = 1
    bpy.ops.object.shade_smooth()
    monkey.data.materials.append(white)

    light = bpy.data.lights.new("Spot", 'SPOT')
    light.energy = 150.0
    light.spot_size = math.radians(130)
    light.spot_blend = 0.3
    light.shadow_soft_size = 0.05
    spot = bpy.data.objects.new("Spot", light)
    spot.location = (0.0, 0.0, 1.97)  # just under the ceiling, shining down (-Z)
    col.objects.link(spot)

    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.data.lens = 52.0
    cam.location = (0.0, -3.9, 1.0)
    cam.rotation_euler = (math.radians(90), 0, 0)
    col.objects.link(cam)
    scene.camera = cam

    world = bpy.data.worlds.new("Black")
    world.color = (0.0, 0.0, 0.0)
    if world.node_tree is not None:
        bg = next((n for n in world.node_tree.nodes if n.type == 'BACKGROUND'), None)
        if bg is not None:
            bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
    scene.world = world

    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = *resolution, 100
    scene.view_settings.view_transform = 'Standard'
    if hasattr(r, "engine"):
        try:
            r.engine = 'RSM_VSM'
        except TypeError:  # the add-on is not enabled: the file still opens with it later
            pass
    return scene


if __name__ == "__main__":
    if len(sys.argv) != 2 or not sys.argv[1].endswith(".blend"):
        sys.exit("usage: python scripts/demo_scene.py OUT.blend")
    build()
    bpy.ops.wm.save_as_mainfile(filepath=bpy.path.abspath(sys.argv[1]))
