"""Shared bpy helpers for the procedural fidelity scenes.

Everything is built from an empty file: no .blend in git. Materials are Lambertian
(Principled BSDF, roughness 1, specular 0, metallic 0), the world is black, point and spot
lights are hard (radius 0). Walls are solid boxes so that shadow maps see thick occluders
and no light leaks through a zero-thickness plane.
"""
from __future__ import annotations

import bpy
from mathutils import Vector

WHITE = (0.8, 0.8, 0.8)


def reset(resolution: int):
    """Empty file, square frame of `resolution` pixels, black world, no view transform."""
    # read_homefile keeps the preferences and so enabled add-ons (read_factory_settings
    # would disable the RSM_VSM extension); the scene data is the same empty factory file.
    bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
    sc = bpy.context.scene
    sc.render.resolution_x = sc.render.resolution_y = int(resolution)
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = False
    sc.view_settings.view_transform = "Standard"
    sc.view_settings.look = "None"
    sc.view_settings.exposure = 0.0
    sc.view_settings.gamma = 1.0
    world = bpy.data.worlds.new("World")
    world.color = (0.0, 0.0, 0.0)
    if world.node_tree is not None:  # 5.0 creates worlds with a Background node
        bg = world.node_tree.nodes.get("Background")
        if bg is not None:
            bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
            bg.inputs["Strength"].default_value = 0.0
    sc.world = world
    return sc


def material(name: str, color=WHITE):
    m = bpy.data.materials.new(name)
    m.diffuse_color = (*color, 1.0)
    if m.node_tree is None:  # Blender < 5.0 makes node trees only on request
        m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*color, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Metallic"].default_value = 0.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    if "Diffuse Roughness" in bsdf.inputs:  # 4.3+: 0 keeps the diffuse lobe Lambertian
        bsdf.inputs["Diffuse Roughness"].default_value = 0.0
    return m


def link(ob):
    bpy.context.scene.collection.objects.link(ob)
    return ob


def box(name, lo, hi, mat, rotation_z=0.0):
    """Axis-aligned box from corner `lo` to corner `hi`, optionally turned about its centre."""
    lo, hi = Vector(lo), Vector(hi)
    c, h = (lo + hi) / 2, (hi - lo) / 2
    v = [(sx * h.x, sy * h.y, sz * h.z) for sz in (-1, 1) for sy in (-1, 1) for sx in (-1, 1)]
    # outward-facing quads (counter-clockwise seen from outside)
    f = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    me = bpy.data.meshes.new(name)
    me.from_pydata(v, [], f)
    me.update()
    me.materials.append(mat)
    ob = link(bpy.data.objects.new(name, me))
    ob.location = c
    ob.rotation_euler = (0.0, 0.0, rotation_z)
    return ob


def room(name, lo, hi, thickness, mats, window=None):
    """Closed room: interior from `lo` to `hi`, walls `thickness` thick.

    `mats` maps 'floor', 'ceiling', '-x', '+x', '-y', '+y' to materials; a missing wall is
    left open (Cornell box front). `window = (wall, (u0, u1), (z0, z1))` cuts a rectangular
    opening in wall '+x'/'-x' (u = y) or '+y'/'-y' (u = x).
    """
    (x0, y0, z0), (x1, y1, z1), t = lo, hi, thickness
    slabs = {
        "floor": ((x0 - t, y0 - t, z0 - t), (x1 + t, y1 + t, z0)),
        "ceiling": ((x0 - t, y0 - t, z1), (x1 + t, y1 + t, z1 + t)),
        "-x": ((x0 - t, y0 - t, z0), (x0, y1 + t, z1)),
        "+x": ((x1, y0 - t, z0), (x1 + t, y1 + t, z1)),
        "-y": ((x0, y0 - t, z0), (x1, y0, z1)),
        "+y": ((x0, y1, z0), (x1, y1 + t, z1)),
    }
    obs = []
    for key, (a, b) in slabs.items():
        if key not in mats:
            continue
        if window is None or window[0] != key:
            obs.append(box(f"{name}_{key}", a, b, mats[key]))
            continue
        (u0, u1), (wz0, wz1) = window[1], window[2]
        ax = 1 if key in ("+x", "-x") else 0  # horizontal axis inside the wall
        ua, ub = a[ax], b[ax]
        pieces = [((ua, a[2]), (u0, b[2])), ((u1, a[2]), (ub, b[2])),
                  ((u0, a[2]), (u1, wz0)), ((u0, wz1), (u1, b[2]))]
        for i, ((pu0, pz0), (pu1, pz1)) in enumerate(pieces):
            pa, pb = list(a), list(b)
            pa[ax], pa[2], pb[ax], pb[2] = pu0, pz0, pu1, pz1
            obs.append(box(f"{name}_{key}_{i}", pa, pb, mats[key]))
    return obs


def camera(location, target, lens=24.0):
    cam = bpy.data.cameras.new("Camera")
    cam.lens = lens
    cam.sensor_fit = "AUTO"
    cam.sensor_width = 36.0
    cam.clip_start = 0.05
    cam.clip_end = 100.0
    ob = link(bpy.data.objects.new("Camera", cam))
    ob.location = location
    ob.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    bpy.context.scene.camera = ob
    return ob


def light(kind, location, energy, target=None, color=(1.0, 1.0, 1.0), **props):
    """Hard point/spot light (radius 0) or a sun; `target` aims -Z at a point."""
    la = bpy.data.lights.new(kind.title(), type=kind)
    la.energy = energy
    la.color = color
    la.use_shadow = True
    if kind in ("POINT", "SPOT"):
        la.shadow_soft_size = 0.0
    for k, v in props.items():
        setattr(la, k, v)
    ob = link(bpy.data.objects.new(la.name, la))
    ob.location = location
    if target is not None:
        ob.rotation_euler = (Vector(target) - Vector(location)).to_track_quat("-Z", "Y").to_euler()
    return ob


def sun_direction(sun_ob) -> Vector:
    """Direction the sun light travels (its local -Z) in world space."""
    return (sun_ob.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))).normalized()
