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


def test_normal_maps_on_n_gons_get_tangents(addon):
    """calc_tangents refuses n-gons: their tangents are built from the loop triangles
    instead ((1, 0, 0), sign +1 on the flat plane, as calc_tangents gives on its quad), and
    nothing is reported."""
    sc, plane, _ = mapped_plane(ngon=True)  # one face of 8 corners
    assert max(len(p.vertices) for p in plane.data.polygons) > 4
    ex = module("extract")
    dg = bpy.context.evaluated_depsgraph_get()
    scene, stats = ex.extract_scene(dg, sc.camera.evaluated_get(dg), 32, 32)
    tangents = scene.meshes[0].tangents
    assert tangents is not None
    np.testing.assert_allclose(tangents, np.tile((1.0, 0.0, 0.0, 1.0), (len(tangents), 1)),
                               atol=1e-6)
    assert ex.NO_TANGENTS not in stats.skipped


def test_loop_triangle_tangents_follow_calc_tangents(addon):
    """The n-gons' tangents, built from loop triangles, against calc_tangents where both
    work: the same on a UV sphere (every corner: cos >= 1 - 1e-6), and cos >= 0.95 for 99%
    of Suzanne's corners (MikkTSpace merges its groups by angle, which this does not;
    measured: median 0.99975, 1st percentile 0.966, worst 0.885)."""
    meshes = module("meshes")
    for prim, median, p1, worst in (("uv_sphere", 1.0 - 1e-6, 1.0 - 1e-6, 1.0 - 1e-6),
                                    ("monkey", 0.999, 0.95, 0.8)):
        mapped_plane()
        getattr(bpy.ops.mesh, f"primitive_{prim}_add")()
        bpy.ops.object.shade_smooth()
        obj = bpy.context.active_object
        me = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        name = me.uv_layers.active.name
        want = meshes.corner_tangents(me, name)
        got = meshes._triangulated_tangents(me, name)
        cos = np.einsum("ij,ij->i", got[:, :3], want[:, :3])
        assert np.median(cos) >= median and np.percentile(cos, 1) >= p1, prim
        assert cos.min() >= worst, prim
        assert np.all(got[:, 3] == want[:, 3])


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
