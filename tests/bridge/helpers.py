"""Helpers shared by the bridge tests that render through bpy as a user does: a module of
the enabled add-on, the reports Blender prints, passes read back from a multilayer EXR,
physical-range checks of every pass, and small scenes built from plain data.

Reports are read from the console, where Blender prints them in background mode
("Info: ...", "Warning: ...", "Error: ...").
"""
from __future__ import annotations

import importlib
import re

import bpy
import numpy as np

from tests.devkit.blender import ADDON, read_exr, setup_render

CHANNEL_ORDER = "RGBAXYZ"
_REPORT = re.compile(r"^(Info|Warning|Error): (.*)$", re.M)


def module(name):
    """A module of the enabled add-on, e.g. module("blender.engine"); imported if the
    add-on has not loaded it yet (the core loads on the first render)."""
    return importlib.import_module(f"{ADDON}.rsm_engine.{name}")


def reports(capfd):
    """(kind, message) of every report printed since the last call, plus all output."""
    out, err = capfd.readouterr()
    return [(k, m.strip()) for k, m in _REPORT.findall(out + err)], out + err


def render_passes(scene, path, write=True):
    """Render the current frame to a multilayer EXR; {pass: (H, W, C)} of the first layer."""
    im = scene.render.image_settings
    if hasattr(im, "media_type"):
        im.media_type = 'MULTI_LAYER_IMAGE'
    im.file_format, im.exr_codec, im.color_depth = 'OPEN_EXR_MULTILAYER', 'NONE', '32'
    scene.render.filepath = str(path)
    assert bpy.ops.render.render(write_still=write) == {'FINISHED'}
    return exr_passes(read_exr(path))


def exr_passes(channels, layer="ViewLayer"):
    grouped = {}
    for key, data in channels.items():
        lay, name, chan = key.split(".")
        if lay == layer:
            grouped.setdefault(name, {})[chan] = data
    return {name: np.stack([c[k] for k in sorted(c, key=CHANNEL_ORDER.index)], axis=-1)
            for name, c in grouped.items()}


def assert_physical(p):
    """Every pass finite; light non-negative; shadow and alpha in [0, 1]; depth positive."""
    for name, data in p.items():
        assert np.isfinite(data).all(), f"{name} has {np.count_nonzero(~np.isfinite(data))} " \
                                        f"non-finite values"
    for name in ("Combined", "Direct", "Indirect"):
        assert p[name].min() >= 0.0, (name, p[name].min())
    assert 0.0 <= p["Combined"][..., 3].min() and p["Combined"][..., 3].max() <= 1.0
    assert -1e-6 <= p["Shadow"].min() and p["Shadow"].max() <= 1.0 + 1e-6
    if "Depth" in p:
        assert p["Depth"].min() > 0.0


def inner(mask, px=2):
    """The pixels of ``mask`` (H, W) whose neighbours up to ``px`` pixels away in x and y
    are all in it: where the film's filter (Filter Size 1.5 px, and the extra samples of
    edge pixels) sees only that surface."""
    out = mask.copy()
    for _ in range(px):
        p = np.pad(out, 1)
        out = out & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:] \
            & p[:-2, :-2] & p[:-2, 2:] & p[2:, :-2] & p[2:, 2:]
    return out


def small(scene, width=32, height=24, samples=16, shadow_map_size=128):
    setup_render(scene, width, height, samples=samples, shadow_map_size=shadow_map_size)
    scene.rsm_vsm.indirect_downscale = 2
    vl = bpy.context.view_layer
    vl.use_pass_z = vl.use_pass_normal = True


def set_world(scene, color):
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.color = color
    bg = next((n for n in (world.node_tree.nodes if world.node_tree else ())
               if n.type == 'BACKGROUND'), None)
    if bg is not None:
        bg.inputs["Color"].default_value = (*color, 1.0)
        bg.inputs["Strength"].default_value = 1.0


def add_camera(scene, location=(0, 0, 10), rotation=(0, 0, 0), ortho_scale=None):
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = location, rotation
    if ortho_scale:
        cam.data.type, cam.data.ortho_scale = 'ORTHO', ortho_scale
    scene.camera = cam
    return cam


def add_mesh(scene, name, verts, faces=(), edges=(), smooth=False, location=(0, 0, 0)):
    me = bpy.data.meshes.new(name)
    me.from_pydata([tuple(float(c) for c in v) for v in verts], list(edges), list(faces))
    if smooth:
        me.shade_smooth()
    ob = bpy.data.objects.new(name, me)
    ob.location = location
    scene.collection.objects.link(ob)
    return ob


def add_light(scene, kind, name="Lamp", energy=1000.0, location=(0, 0, 5), rotation=(0, 0, 0)):
    light = bpy.data.objects.new(name, bpy.data.lights.new(name, kind))
    light.data.energy = energy
    light.location, light.rotation_euler = location, rotation
    scene.collection.objects.link(light)
    return light
