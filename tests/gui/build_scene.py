# SPDX-License-Identifier: GPL-3.0-or-later
"""Save the GUI tests' scene, built by the Blender under test (a .blend saved by a newer
Blender may not open in an older one):

    blender -b --factory-startup --addons bl_ext.user_default.rsm_vsm \
        --python build_scene.py -- OUT.blend

A Cornell box as in scripts/demo_scene.py: red and green side walls, a white floor, back
wall and ceiling, a tall block whose left face is lit by light bounced off the red wall, a
subdivided Suzanne and a spot light under the ceiling. 800x600 pixels (the camera frame the
viewport test fits in the window), Standard view transform and no dither, so the viewport
and an F12 render can be compared pixel for pixel in 8-bit sRGB. ``build(scene)`` is also
imported by tests/bridge/test_viewport_surround.py.
"""
import math
import sys

import bpy

WHITE, RED, GREEN = (0.73, 0.73, 0.73), (0.63, 0.065, 0.05), (0.14, 0.45, 0.091)


def material(name, color):
    mat = bpy.data.materials.new(name)
    mat.diffuse_color = (*color, 1.0)
    mat.use_nodes = True
    bsdf = next(n for n in mat.node_tree.nodes if n.type == 'BSDF_PRINCIPLED')
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    return mat


def quad(name, corners, mat, col):
    me = bpy.data.meshes.new(name)
    me.from_pydata(corners, [], [(0, 1, 2, 3)])
    me.materials.append(mat)
    ob = bpy.data.objects.new(name, me)
    col.objects.link(ob)
    return ob


def build(scene):
    col = scene.collection
    white, red, green = material("White", WHITE), material("Red", RED), material("Green", GREEN)
    quad("Floor", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], white, col)
    quad("Ceiling", [(-1, -1, 2), (-1, 1, 2), (1, 1, 2), (1, -1, 2)], white, col)
    quad("Back", [(-1, 1, 0), (1, 1, 0), (1, 1, 2), (-1, 1, 2)], white, col)
    quad("Left", [(-1, -1, 0), (-1, 1, 0), (-1, 1, 2), (-1, -1, 2)], red, col)
    quad("Right", [(1, -1, 0), (1, -1, 2), (1, 1, 2), (1, 1, 0)], green, col)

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
    subsurf = monkey.modifiers.new("Subdivision", 'SUBSURF')
    subsurf.levels = subsurf.render_levels = 1  # the same mesh in the viewport and F12
    bpy.ops.object.shade_smooth()
    monkey.data.materials.append(white)

    light = bpy.data.lights.new("Spot", 'SPOT')
    light.energy = 150.0
    light.spot_size = math.radians(130)
    light.spot_blend = 0.3
    light.shadow_soft_size = 0.05
    spot = bpy.data.objects.new("Spot", light)
    spot.location = (0.0, 0.0, 1.97)
    col.objects.link(spot)

    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.data.lens = 52.0
    cam.location = (0.0, -3.9, 1.0)
    cam.rotation_euler = (math.radians(90), 0, 0)
    col.objects.link(cam)
    scene.camera = cam

    world = bpy.data.worlds.new("Black")
    world.color = (0.0, 0.0, 0.0)
    scene.world = world

    r = scene.render
    r.resolution_x, r.resolution_y, r.resolution_percentage = 800, 600, 100
    r.dither_intensity = 0.0
    r.image_settings.color_mode = 'RGB'
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    r.engine = 'RSM_VSM'  # TypeError here: the extension is not enabled
    # Suzanne stays the active object, with the Properties editor on the Object tab.
    bpy.context.view_layer.objects.active = monkey


def main():
    out = sys.argv[sys.argv.index("--") + 1]
    scene = bpy.context.scene
    for ob in list(bpy.data.objects):  # the factory cube, camera and light
        bpy.data.objects.remove(ob)
    build(scene)
    bpy.ops.wm.save_as_mainfile(filepath=out)


if __name__ == "__main__":  # Blender runs --python scripts as __main__
    main()
