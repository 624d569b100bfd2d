"""Light units against Cycles: the same white plane under each light type, rendered by
Cycles (max_bounces=0, i.e. direct light only) and by RSM_VSM, must agree within 2%.

Both write linear float EXRs (no view transform). The comparison is over 8x8-pixel blocks
of the lit area, which averages Cycles' sampling noise well below the tolerance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import render_exr, reset_startup_scene, setup_render  # noqa: E402

SIZE = 64
BLOCK = 8


def plane_scene(light_type, **light_props):
    reset_startup_scene(empty=True)
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=12, location=(0, 0, 0))
    plane = bpy.context.object
    mat = bpy.data.materials.new("White")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.8, 0.8, 0.8, 1)
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular IOR Level"].default_value = 0.0
    plane.data.materials.append(mat)

    light = bpy.data.lights.new("L", light_type)
    for k, v in light_props.pop("data", {}).items():
        setattr(light, k, v)
    ob = bpy.data.objects.new("L", light)
    ob.location = light_props.pop("location", (0, 0, 2))
    ob.rotation_euler = light_props.pop("rotation", (0, 0, 0))
    scene.collection.objects.link(ob)

    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.data.type, cam.data.ortho_scale = 'ORTHO', 6.0
    cam.location = (0, 0, 5)
    scene.collection.objects.link(cam)
    scene.camera = cam
    world = bpy.data.worlds.new("Black")
    world.color = (0, 0, 0)
    bg = next(n for n in world.node_tree.nodes if n.type == 'BACKGROUND')
    bg.inputs["Color"].default_value = (0, 0, 0, 1)
    scene.world = world
    return scene


def render_cycles(scene, path):
    scene.render.engine = 'CYCLES'
    c = scene.cycles
    c.device, c.samples, c.use_adaptive_sampling, c.use_denoising = 'CPU', 64, False, False
    c.max_bounces = 0
    c.filter_width = 0.01  # point-sample pixels as a rasterizer does (no 1.5 px blur)
    scene.render.resolution_x = scene.render.resolution_y = SIZE
    scene.render.resolution_percentage = 100
    scene.render.threads_mode, scene.render.threads = 'FIXED', 2
    return render_exr(scene, path, multilayer=False)


def render_ours(scene, path):
    setup_render(scene, SIZE, SIZE, samples=16, shadow_map_size=512)
    scene.rsm_vsm.indirect_strength = 0.0  # Cycles max_bounces=0: direct light only
    scene.render.filter_size = 0.01  # Film > Filter Size: point-sampled, as Cycles is here
    return render_exr(scene, path, multilayer=False)


def blocks(d):
    img = np.stack([d[c] for c in "RGB"], -1).mean(-1)
    return img.reshape(SIZE // BLOCK, BLOCK, SIZE // BLOCK, BLOCK).mean((1, 3))


CASES = {
    "point": ("POINT", dict(data=dict(energy=1000.0, shadow_soft_size=0.0))),
    "point_radius_soft": ("POINT", dict(data=dict(energy=500.0, shadow_soft_size=0.5))),
    "spot": ("SPOT", dict(data=dict(energy=1000.0, spot_size=math.radians(70), spot_blend=0.3,
                                    shadow_soft_size=0.0))),
    "sun_tilted": ("SUN", dict(data=dict(energy=3.0, angle=0.0), rotation=(math.radians(40), 0, 0))),
    "area_square": ("AREA", dict(data=dict(energy=300.0, size=0.5))),
    "area_unnormalized": ("AREA", dict(data=dict(energy=300.0, size=0.5, normalize=False))),
    "point_colored_exposure": ("POINT", dict(data=dict(energy=250.0, color=(1.0, 0.5, 0.25),
                                                      exposure=1.0, shadow_soft_size=0.0))),
}


@pytest.mark.parametrize("case", CASES)
def test_plane_radiance_matches_cycles(addon, tmp_path, case):
    light_type, props = CASES[case]
    scene = plane_scene(light_type, **props)
    if "normalize" in props.get("data", {}) and not hasattr(scene.objects["L"].data, "normalize"):
        pytest.skip("this Blender has no area light normalize")
    ref = blocks(render_cycles(scene, tmp_path / "cycles.exr"))
    ours = blocks(render_ours(scene, tmp_path / "ours.exr"))
    lit = ref > 0.05 * ref.max()
    assert lit.sum() >= 8 and ref.max() > 0.05
    rel = np.abs(ours[lit] / ref[lit] - 1.0)
    assert rel.max() < 0.02, (case, float(rel.max()), ours[lit].mean(), ref[lit].mean())
    # Unlit blocks (outside a spot cone) stay dark in both.
    assert np.all(ours[~lit] < 0.08 * ref.max())
