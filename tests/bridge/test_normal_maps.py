"""A tangent-space Normal Map node on a Non-Color image into the Principled BSDF's Normal:
the bridge reads the image, the Strength and the mesh's tangents (calc_tangents)
(tests/fidelity/test_textures_vs_cycles.py renders it against Cycles)."""
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON  # noqa: E402
from tests.devkit.material_scenes import mapped_plane  # noqa: E402


def module(name):
    return sys.modules[f"{ADDON}.rsm_engine.blender.{name}"]


def test_normal_map_and_tangents_are_read(addon):
    """The image, the Strength and calc_tangents' tangents and signs come along; nothing is
    reported as not read."""
    sc, plane, mat = mapped_plane(strength=0.7)
    m = module("materials").material_from_blender(mat)
    assert m.normal_texture is not None and m.normal_strength == pytest.approx(0.7)
    assert module("materials").material_gaps(mat) == []
    dg = bpy.context.evaluated_depsgraph_get()
    scene, _ = module("extract").extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    mesh = scene.meshes[0]
    me = plane.evaluated_get(dg).data
    me.calc_tangents(uvmap=me.uv_layers.active.name)
    want = np.empty(len(me.loops) * 3, np.float32)
    me.loops.foreach_get("tangent", want)
    me.free_tangents()
    assert mesh.tangents is not None
    np.testing.assert_allclose(mesh.tangents[:, :3], np.tile(want.reshape(-1, 3)[0],
                                                             (len(mesh.tangents), 1)), atol=1e-6)
    assert np.all(np.abs(mesh.tangents[:, 3]) == 1.0)


def test_an_unread_normal_input_is_reported(addon):
    """A Normal Map fed through its Strength socket by the image is not read: named."""
    _, _, mat = mapped_plane(node_input="Strength")
    assert module("materials").material_gaps(mat) == ["Normal Map into Normal"]


def test_normal_maps_on_n_gons_are_reported(addon):
    """calc_tangents refuses n-gons: the object keeps its own normals and is named."""
    sc, plane, _ = mapped_plane()
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.mesh.subdivide(number_cuts=1)
    bpy.ops.mesh.dissolve_faces()  # one face of 8 corners
    bpy.ops.object.mode_set(mode='OBJECT')
    assert max(len(p.vertices) for p in plane.data.polygons) > 4
    ex = module("extract")
    dg = bpy.context.evaluated_depsgraph_get()
    scene, stats = ex.extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    assert scene.meshes[0].tangents is None
    assert stats.skipped.get(ex.NO_TANGENTS) == {plane.name}


def test_tangents_are_cached_with_the_mesh(addon, monkeypatch):
    """calc_tangents runs when the mesh is built, not to find it: a second extraction of the
    unchanged mesh (the viewport's redraw: by identity; a second F12: by content, through a
    new depsgraph) takes the cached Mesh and computes no tangents; an edit of the mesh
    does, and so does a Normal Map that switches to another UV map."""
    sc, plane, mat = mapped_plane()
    meshes, extract = module("meshes"), module("extract")
    cache = module("scene_cache").SceneCache()
    calls = []
    real = meshes.corner_tangents
    monkeypatch.setattr(meshes, "corner_tangents",
                        lambda me, uv_map: calls.append(uv_map) or real(me, uv_map))

    def extracted(user="final"):
        dg = bpy.context.evaluated_depsgraph_get()
        scene, _ = extract.extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32,
                                         cache=cache.begin(user))
        return scene.meshes[0]

    first = extracted()
    assert len(calls) == 1 and first.tangents is not None
    assert extracted() is first and len(calls) == 1  # same evaluated mesh: identity
    assert extracted("viewport-1") is first and len(calls) == 1  # another user: content
    for v in plane.data.vertices:
        v.co.x *= 1.5
    plane.data.update()
    edited = extracted()
    assert edited is not first and len(calls) == 2
    plane.data.uv_layers.new(name="Other")
    plane.data.uv_layers["Other"].uv.foreach_set(
        "vector", np.random.default_rng(1).random(2 * len(plane.data.loops)))
    mat.node_tree.nodes["Normal Map"].uv_map = "Other"
    other = extracted()
    assert other is not edited and calls[-1] == "Other" and len(calls) == 3
