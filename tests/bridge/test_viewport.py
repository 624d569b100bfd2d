"""Rendered viewport logic (viewport_session.ViewportSession), through bpy: incremental
sync, a degenerate view, drawing (helpers and their notes on background mode in
tests/bridge/viewport_helpers.py; the frames are in test_viewport_frames.py).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.bridge.viewport_helpers import (H, W, camera_region, edit, instance,  # noqa: E402
                                           mesh_names, mod, new_session)


# -- incremental sync ------------------------------------------------------------------------

def test_moved_object_changes_only_its_transform(world, synced, counted):
    s = new_session(world)
    synced.append(s)
    assert s.last_sync == 'full' and sorted(counted) == mesh_names("Floor", "Cube", "Smooth")
    before = {i.name: i for i in s.scene.instances}
    meshes, version = s.scene.meshes, s.version
    counted.clear()

    cube = bpy.data.objects["Cube"]
    edit(lambda: setattr(cube, "location", (-1.5, 1.0, 0.75)))
    assert s.last_sync == 'incremental' and s.version > version
    assert counted == []  # nothing extracted
    assert s.scene.meshes is meshes  # the same Mesh objects: no upload either
    moved = instance(s, "Cube")
    assert moved.mesh == before["Cube"].mesh
    np.testing.assert_allclose(moved.matrix[:3, 3], (-1.5, 1.0, 0.75))
    for name in ("Floor", "Smooth"):
        assert instance(s, name) is before[name]  # untouched entries are the same objects

    # What the patch made is what a full walk of the same depsgraph makes.
    full = mod("blender.viewport").ViewportSession(cache=world.cache)
    full.sync(bpy.context.evaluated_depsgraph_get())
    for name in ("Floor", "Cube", "Smooth"):
        np.testing.assert_allclose(instance(full, name).matrix, instance(s, name).matrix)
        assert full.scene.meshes[instance(full, name).mesh] is \
            s.scene.meshes[instance(s, name).mesh]  # shared cache: the very same Mesh
    full.free()


def test_geometry_edit_reextracts_only_that_mesh(world, synced, counted):
    s = new_session(world)
    synced.append(s)
    floor_mesh = s.scene.meshes[instance(s, "Floor").mesh]
    counted.clear()
    cube = bpy.data.objects["Cube"]
    edit(lambda: (cube.data.vertices[0].co.__setitem__(2, -1.0), cube.data.update()))
    assert s.last_sync == 'full' and counted == ["Cube"]
    assert s.scene.meshes[instance(s, "Floor").mesh] is floor_mesh
    assert s.last_pass.identity_hits == 2  # Floor and Smooth: not even fingerprinted
    new_cube = s.scene.meshes[instance(s, "Cube").mesh]
    assert new_cube.positions[:, 2].min() == pytest.approx(-1.0)  # object space


def test_edit_mode_changes_are_seen(world, synced, counted):
    """In edit mode a modified mesh evaluates to a wrapper whose attributes lack positions:
    the cache must still see the edit (by the collections extraction reads)."""
    smooth = bpy.data.objects["Smooth"]
    bpy.context.view_layer.objects.active = smooth
    assert bpy.ops.object.mode_set(mode='EDIT') == {'FINISHED'}
    s = new_session(world)
    synced.append(s)
    z0 = s.scene.meshes[instance(s, "Smooth").mesh].positions[:, 2].min()
    counted.clear()
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.transform.translate(value=(0, 0, 1))
    bpy.context.view_layer.update()
    assert counted == mesh_names("Smooth")
    z1 = s.scene.meshes[instance(s, "Smooth").mesh].positions[:, 2].min()
    assert z1 == pytest.approx(z0 + 1.0, abs=1e-5)
    bpy.ops.object.mode_set(mode='OBJECT')


def test_light_and_material_changes_are_patched(world, synced, counted):
    s = new_session(world)
    synced.append(s)
    counted.clear()
    edit(lambda: setattr(world.light.data, "energy", 123.0))
    assert s.last_sync == 'incremental' and s.scene.lights[0].power == pytest.approx(123.0)
    mat = bpy.data.materials.new("Red")
    cube = bpy.data.objects["Cube"]
    edit(lambda: cube.data.materials.append(mat))  # a new material: walks again
    assert s.last_sync == 'full'
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    edit(lambda: setattr(bsdf.inputs["Base Color"], "default_value", (0.9, 0.1, 0.1, 1)))
    assert s.last_sync == 'incremental'
    slot = instance(s, "Cube").materials[0]
    assert s.scene.materials[slot].base_color == pytest.approx((0.9, 0.1, 0.1))
    assert counted == []  # a new slot changes no geometry: the cube's mesh came back by content
    # An image on the base colour: the cube's mesh needs its UVs now, so it walks again.
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.new("Paint", 4, 4)
    edit(lambda: mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"]))
    assert s.last_sync == 'full' and counted == ["Cube"]
    assert s.scene.meshes[instance(s, "Cube").mesh].uvs is not None
    assert s.scene.materials[instance(s, "Cube").materials[0]].base_color_texture is not None


def test_images_are_cached_per_user_like_meshes(world):
    """Another user's extraction without an image (here a final render while the cube has
    no material) leaves a viewport's image cached: the viewport's next walk gets the same
    ImageTexture, so it is neither read nor uploaded again. It goes when the viewport does."""
    ex = mod("blender.extract")
    mat = bpy.data.materials.new("Painted")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    tex = mat.node_tree.nodes.new("ShaderNodeTexImage")
    tex.image = bpy.data.images.new("Paint", 4, 4)
    assert not tex.image.is_dirty  # else it is read every time
    mat.node_tree.links.new(tex.outputs["Color"], bsdf.inputs["Base Color"])
    cube = bpy.data.objects["Cube"]
    cube.data.materials.append(mat)
    bpy.context.view_layer.update()

    def painted(session):
        return session.scene.materials[instance(session, "Cube").materials[0]] \
            .base_color_texture

    s = new_session(world)
    texture = painted(s)
    assert texture is not None
    cube.data.materials.clear()
    bpy.context.view_layer.update()
    dg = bpy.context.evaluated_depsgraph_get()
    final, _ = ex.extract_scene(dg, world.cam.evaluated_get(dg), W, H,
                                cache=world.cache.begin("final-test"))
    assert all(m.base_color_texture is None for m in final.materials)
    cube.data.materials.append(mat)
    bpy.context.view_layer.update()
    # A walk (no updates), which finds the very scene it had: the same image object.
    assert s.sync(bpy.context.evaluated_depsgraph_get()) == 'unchanged'
    assert painted(s) is texture
    s.free()  # its image goes with it: a new viewport reads it again
    again = new_session(world)
    assert painted(again) is not texture
    again.free()


def test_moving_an_instanced_object_walks_again(world, synced):
    col = bpy.data.collections.new("Src")
    world.scene.collection.children.link(col)
    src = bpy.data.objects.new("Src", bpy.data.objects["Cube"].data)
    col.objects.link(src)
    empty = bpy.data.objects.new("Inst", None)
    empty.instance_type, empty.instance_collection = 'COLLECTION', col
    empty.location = (0, 2, 0)
    world.scene.collection.objects.link(empty)
    bpy.context.view_layer.update()
    s = new_session(world)
    synced.append(s)
    edit(lambda: setattr(src, "location", (0, 0, 1)))
    assert s.last_sync == 'full'  # its instance moves with it
    z = sorted(i.matrix[2, 3] for i in s.scene.instances if i.name == "Src")
    assert z == pytest.approx([1.0, 1.0])  # the object itself and its instance at +2 in y


def test_degenerate_view_is_a_clear_error(world):
    vp = mod("blender.viewport")
    region, space = camera_region(world.cam)
    region.view_matrix = np.zeros((4, 4))
    with pytest.raises(mod("blender.extract").ExtractError, match="viewport's view"):
        vp.view_from_region(region, space, W, H, world.scene)


# -- drawing ---------------------------------------------------------------------------------

@pytest.mark.skipif(bpy.app.background, reason="no GPU context: Blender's gpu module cannot "
                    "draw in background mode (bpy module, blender -b), so the texture upload "
                    "and draw_texture_2d only run in an interactive Blender")
def test_draw_frame_uploads_and_draws_the_pixels(world):
    import gpu
    vp = mod("blender.viewport")
    pixels = np.random.default_rng(1).random((H, W, 4)).astype(np.float32)
    frame = mod("blender.viewport_session").Frame(
        want=(), quality="pass", pixels=pixels, seconds=0.0, timings={}, warnings=[],
        rect=(0, 0, W, H), region=(W, H))
    fake = SimpleNamespace(bind_display_space_shader=lambda scene: None,
                           unbind_display_space_shader=lambda: None)
    from mathutils import Matrix
    offscreen = gpu.types.GPUOffScreen(W, H, format='RGBA32F')
    with offscreen.bind():
        gpu.state.active_framebuffer_get().clear(color=(0.0, 0.0, 0.0, 0.0))
        gpu.matrix.load_identity()
        gpu.matrix.load_projection_matrix(Matrix(((2 / W, 0, 0, -1), (0, 2 / H, 0, -1),
                                                  (0, 0, 1, 0), (0, 0, 0, 1))))
        vp.FrameTexture().draw(fake, world.scene, [frame], W, H)
        out = np.array(offscreen.texture_color.read().to_list(), np.float32).reshape(H, W, 4)
    offscreen.free()
    # Premultiplied over transparent black: the pixels themselves, at half-float precision.
    np.testing.assert_allclose(out[..., :3], pixels[..., :3], rtol=2e-3, atol=1e-3)
