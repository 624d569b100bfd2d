"""Fixtures of the bridge tests: a small scene for the Rendered viewport and the scene
cache, mesh extractions counted, sessions synced from Blender's own depsgraph updates.
bpy is imported inside them: this file loads before any test module has checked for bpy."""
from __future__ import annotations

import math
from types import SimpleNamespace

import pytest


@pytest.fixture
def world(addon):
    """Floor, a cube, a subdivided (static) cube, a spot light and a camera."""
    import bpy
    from tests.bridge.viewport_helpers import mod
    from tests.devkit.blender import reset_startup_scene
    reset_startup_scene(empty=True)
    scene = bpy.context.scene
    scene.render.engine = 'RSM_VSM'
    scene.rsm_vsm.shadow_map_size = 256
    scene.rsm_vsm.viewport_samples = 32
    scene.rsm_vsm.samples = 100  # passes of 25, 25, 50 samples (viewport_session.py)
    # The camera's frame fills a W x H region (viewport_helpers): its aspect.
    scene.render.resolution_x, scene.render.resolution_y = 64, 48
    scene.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_plane_add(size=10)
    bpy.context.object.name = "Floor"
    bpy.ops.mesh.primitive_cube_add(size=1, location=(-1, 0, 0.5))
    bpy.context.object.name = "Cube"
    bpy.ops.mesh.primitive_cube_add(size=1, location=(1.2, 0.5, 0.5))
    sub = bpy.context.object
    sub.name = "Smooth"
    sub.modifiers.new("Subdivision", 'SUBSURF').levels = 1
    light = bpy.data.objects.new("Spot", bpy.data.lights.new("Spot", 'SPOT'))
    light.data.energy, light.data.spot_size = 800.0, math.radians(100)
    light.location = (0, 0, 4)
    scene.collection.objects.link(light)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location, cam.rotation_euler = (0, -7, 4), (math.radians(60), 0, 0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    bpy.context.view_layer.update()
    cache_mod = mod("blender.scene_cache")
    yield SimpleNamespace(scene=scene, cam=cam, light=light, cache=cache_mod.SceneCache())


@pytest.fixture
def counted(monkeypatch):
    """Counts meshes.mesh_from_blender calls by mesh name."""
    from tests.bridge.viewport_helpers import mod
    ex = mod("blender.meshes")
    calls = []
    real = ex.mesh_from_blender

    def counting(me, name="", uvs=None):
        calls.append(name or me.name)
        return real(me, name=name, uvs=uvs)

    monkeypatch.setattr(ex, "mesh_from_blender", counting)
    return calls


@pytest.fixture
def synced(world):
    """Sessions here are synced from the depsgraph_update_post handler, with real updates."""
    import bpy
    sessions = []

    def handler(scene, depsgraph):
        for s in sessions:
            s.sync(depsgraph)

    bpy.app.handlers.depsgraph_update_post.append(handler)
    yield sessions
    bpy.app.handlers.depsgraph_update_post.remove(handler)
    for s in sessions:
        s.free()
