"""Deterministic frames across processes: what two farm workers render from one .blend.

Two processes build a scene with the geometry whose normals Blender computes on several
threads (a smooth high-poly sphere, sharp edges from Smooth by Angle, custom normals stored
in the mesh and made by Weighted Normal and Bevel's Harden Normals, subdivision), an image
texture and three kinds of light, and render it as built. The first saves it, reloads it and
renders frame 1; the second opens that file, renders frame 2 first (its caches then hold
another frame's data) and then frame 1. The two processes' multilayer EXRs (every pass) must
be identical byte for byte, both as built and from the file; the metadata that holds the
date and render time is switched off for that (pixels are the same either way).
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

_COMMON = r"""
import os, sys, tempfile
os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="rsm_vsm_det_")
sys.path.insert(0, {scripts!r})
import bpy
import render  # scripts/render.py: enables the add-on from the source tree
render.enable_addon(False)

def render_frame(frame, path):
    scene = bpy.context.scene
    scene.frame_set(frame)
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
"""

_BUILD = r"""
import math
import numpy as np
bpy.ops.wm.read_homefile(use_empty=True, use_factory_startup=True)
scene = bpy.context.scene

def add(op, name, **kw):
    op(**kw)
    ob = bpy.context.object
    ob.name = name
    return ob

add(bpy.ops.mesh.primitive_plane_add, "Floor", size=12, location=(0, 0, -1))
img = bpy.data.images.new("Grid", 128, 128)
img.generated_type = 'COLOR_GRID'
img.pack()
mat = bpy.data.materials.new("Grid")
mat.use_nodes = True
tex = mat.node_tree.nodes.new('ShaderNodeTexImage')
tex.image = img
mat.node_tree.links.new(tex.outputs['Color'],
                        mat.node_tree.nodes['Principled BSDF'].inputs['Base Color'])
bpy.data.objects["Floor"].data.materials.append(mat)
add(bpy.ops.mesh.primitive_uv_sphere_add, "Smooth", segments=192, ring_count=96,
    location=(-2.2, 0, 0))
bpy.ops.object.shade_smooth()
add(bpy.ops.mesh.primitive_cylinder_add, "ByAngle", vertices=48, location=(-0.7, 1, 0))
bpy.ops.object.shade_smooth_by_angle(angle=math.radians(30))
monkey = add(bpy.ops.mesh.primitive_monkey_add, "Weighted", location=(0.8, 0, 0))
bpy.ops.object.shade_smooth()
monkey.modifiers.new("Subdivision", 'SUBSURF').levels = 2
monkey.modifiers.new("Weighted", 'WEIGHTED_NORMAL')
for frame, angle in ((1, 0.0), (2, 0.6)):
    monkey.rotation_euler.z = angle
    monkey.keyframe_insert("rotation_euler", frame=frame)
cube = add(bpy.ops.mesh.primitive_cube_add, "Harden", size=1.2, location=(2.3, 0.5, -0.4))
bevel = cube.modifiers.new("Bevel", 'BEVEL')
bevel.width, bevel.segments, bevel.harden_normals = 0.15, 3, True
custom = add(bpy.ops.mesh.primitive_uv_sphere_add, "Custom", segments=64, ring_count=32,
             location=(0.5, 2.2, -0.3), radius=0.7)
bpy.ops.object.shade_smooth()
n = len(custom.data.loops)
rng = np.random.default_rng(7)
normals = np.tile([0.0, 0.0, 1.0], (n, 1)) + rng.normal(0, 0.3, (n, 3))
custom.data.normals_split_custom_set([tuple(v) for v in normals])

sun = add(bpy.ops.object.light_add, "Sun", type='SUN', rotation=(0.7, 0.2, 0.4))
sun.data.energy, sun.data.angle = 2.0, math.radians(3)
point = add(bpy.ops.object.light_add, "Point", type='POINT', location=(0, -1.5, 2.5))
point.data.energy, point.data.shadow_soft_size = 300.0, 0.2
area = add(bpy.ops.object.light_add, "Area", type='AREA', location=(-2, 2, 3))
area.data.energy, area.data.size = 200.0, 1.0
cam = add(bpy.ops.object.camera_add, "Camera", location=(0, -7, 3.5),
          rotation=(math.radians(65), 0, 0))
scene.camera = cam

scene.render.engine = 'RSM_VSM'
r = scene.render
r.resolution_x, r.resolution_y, r.resolution_percentage = 64, 48, 100
scene.rsm_vsm.samples, scene.rsm_vsm.shadow_map_size = 64, 256
for layer in scene.view_layers:
    layer.rsm_vsm.use_pass_direct = layer.rsm_vsm.use_pass_indirect = True
    layer.rsm_vsm.use_pass_shadow = True
im = r.image_settings
if hasattr(im, "media_type"):
    im.media_type = 'MULTI_LAYER_IMAGE'
im.file_format, im.color_depth = 'OPEN_EXR_MULTILAYER', '32'
r.use_stamp_date = r.use_stamp_render_time = False  # in the EXR header: differ per run

# Rendered as built, without the objects whose custom normals Blender itself encodes
# differently in each process that makes them (they come from threaded sums).
made_here = [bpy.data.objects[n] for n in ("Weighted", "Harden", "Custom")]
for ob in made_here:
    ob.hide_render = True
render_frame(1, {built!r})
for ob in made_here:
    ob.hide_render = False
"""

_FIRST = r"""
bpy.ops.wm.save_as_mainfile(filepath={blend!r})
bpy.ops.wm.open_mainfile(filepath={blend!r})  # frames come from the saved file
render_frame(1, {first!r})
"""

_SECOND = r"""
bpy.ops.wm.open_mainfile(filepath={blend!r})
render_frame(2, {other!r})
render_frame(1, {second!r})
"""


def _python(source: str, cwd: Path) -> str:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run([sys.executable, "-c", source], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc.stdout


def _same(a: Path, b: Path, what: str):
    x, y = a.read_bytes(), b.read_bytes()
    differing = sum(p != q for p, q in zip(x, y)) + abs(len(x) - len(y))
    assert x == y, f"{what} differs between the two processes in {differing} bytes"
    return x


def test_same_frame_in_two_processes_is_bit_identical(tmp_path):
    paths = {k: tmp_path / f for k, f in dict(
        blend="shot.blend", first="a_0001.exr", second="b_0001.exr", other="b_0002.exr",
        built="a_built.exr").items()}
    common = _COMMON.format(scripts=str(REPO / "scripts"))
    names = {k: str(v) for k, v in paths.items()}
    _python(common + _BUILD.format(**names) + _FIRST.format(**names), tmp_path)
    names["built"] = str(tmp_path / "b_built.exr")
    _python(common + _BUILD.format(**names) + _SECOND.format(**names), tmp_path)
    # A farm: one saved file, frame 1 in two workers (the second rendered frame 2 first).
    frame = _same(paths["first"], paths["second"], "frame 1 of the saved file")
    assert paths["other"].read_bytes() != frame  # frame 2 is another picture
    assert b"Indirect" in frame and b"Shadow" in frame  # every pass went in
    # A script that builds the scene in each process: Blender's smooth normals of new
    # meshes differ in the last bits there; the extraction sums its own in a fixed order.
    _same(paths["built"], Path(names["built"]), "the scene built in each process")
