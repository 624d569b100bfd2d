"""Depsgraph -> core Scene, checked against Blender's own evaluation of the same objects."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit.blender import ADDON, reset_startup_scene  # noqa: E402


@pytest.fixture
def ex(addon):
    reset_startup_scene(empty=True)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    bpy.context.scene.collection.objects.link(cam)
    bpy.context.scene.camera = cam
    cam.location = (0, -10, 0)
    cam.rotation_euler = (math.pi / 2, 0, 0)
    return sys.modules[ADDON + ".rsm_engine.blender.extract"]


def extract(ex, w=64, h=48, window=None):
    dg = bpy.context.evaluated_depsgraph_get()
    scene, stats = ex.extract_scene(dg, bpy.context.scene.camera.evaluated_get(dg), w, h, window)
    return scene, stats


def instance_points(scene, inst):
    m = np.asarray(inst.matrix)
    p = scene.meshes[inst.mesh].positions.astype(np.float64)
    return p @ m[:3, :3].T + m[:3, 3]


def sort_rows(a):
    a = np.round(np.asarray(a, np.float64), 5)
    return a[np.lexsort(a.T[::-1])]


def bounds(points):
    return np.min(points, axis=0), np.max(points, axis=0)


def blender_world_mesh(obj):
    """Triangle count and world-space vertices of obj as Blender evaluates it."""
    dg = bpy.context.evaluated_depsgraph_get()
    ob = obj.evaluated_get(dg)
    me = ob.to_mesh()
    try:
        me.calc_loop_triangles()
        co = np.array([v.co for v in me.vertices], np.float64)
        m = np.array(ob.matrix_world)
        return len(me.loop_triangles), co @ m[:3, :3].T + m[:3, 3]
    finally:
        ob.to_mesh_clear()


def add_cube(name="Cube", size=2.0, location=(0, 0, 0)):
    bpy.ops.mesh.primitive_cube_add(size=size, location=location)
    ob = bpy.context.object
    ob.name = name
    return ob


def test_collection_instance_x10_shares_one_mesh(ex):
    src_col = bpy.data.collections.new("Source")
    bpy.context.scene.collection.children.link(src_col)
    me = bpy.data.meshes.new("Tri")
    me.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    src_col.objects.link(bpy.data.objects.new("Tri", me))
    # The source collection itself is excluded, the usual setup.
    bpy.context.view_layer.layer_collection.children["Source"].exclude = True
    for i in range(10):
        e = bpy.data.objects.new(f"Inst{i}", None)
        e.instance_type = 'COLLECTION'
        e.instance_collection = src_col
        e.location = (3.0 * i, 0.0, 1.0)
        e.rotation_euler = (0, 0, math.pi / 2 * i)
        bpy.context.scene.collection.objects.link(e)
    scene, stats = extract(ex)
    assert len(scene.meshes) == 1 and len(scene.instances) == 10
    assert stats.triangles == 10
    for i, inst in enumerate(sorted(scene.instances, key=lambda k: k.matrix[0][3])):
        pts = instance_points(scene, inst)
        a = math.pi / 2 * i
        rot = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])
        want = np.array([(0, 0, 0), (1, 0, 0), (0, 1, 0)]) @ rot.T + (3.0 * i, 0, 1)
        np.testing.assert_allclose(sort_rows(pts), sort_rows(want), atol=1e-5)


def _instance_on_points_group(size):
    ng = bpy.data.node_groups.new("InstanceCubes", 'GeometryNodeTree')
    ng.interface.new_socket("Geometry", in_out='INPUT', socket_type='NodeSocketGeometry')
    ng.interface.new_socket("Geometry", in_out='OUTPUT', socket_type='NodeSocketGeometry')
    gin, gout = ng.nodes.new('NodeGroupInput'), ng.nodes.new('NodeGroupOutput')
    iop, cube = ng.nodes.new('GeometryNodeInstanceOnPoints'), ng.nodes.new('GeometryNodeMeshCube')
    cube.inputs['Size'].default_value = (size, size, size)
    setmat = ng.nodes.new('GeometryNodeSetMaterial')
    mat = bpy.data.materials.new("Blue")
    mat.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0, 0, 1, 1)
    setmat.inputs['Material'].default_value = mat
    ng.links.new(gin.outputs[0], iop.inputs['Points'])
    ng.links.new(cube.outputs[0], setmat.inputs[0])
    ng.links.new(setmat.outputs[0], iop.inputs['Instance'])
    ng.links.new(iop.outputs[0], gout.inputs[0])
    return ng


def test_geometry_nodes_instance_on_points(ex):
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, size=4, location=(1, 2, 3))
    grid = bpy.context.object
    grid.modifiers.new("GN", 'NODES').node_group = _instance_on_points_group(0.2)
    points = np.array([grid.matrix_world @ v.co for v in grid.data.vertices])
    scene, stats = extract(ex)
    # The grid's own mesh is replaced by the instances; 16 cubes share one mesh.
    assert len(scene.instances) == len(points) == 16
    assert len(scene.meshes) == 1 and len(scene.meshes[0].indices) == 12
    centres = np.array([np.asarray(i.matrix)[:3, 3] for i in scene.instances])
    np.testing.assert_allclose(sort_rows(centres), sort_rows(points), atol=1e-5)
    lo, hi = bounds(np.vstack([instance_points(scene, i) for i in scene.instances]))
    np.testing.assert_allclose(lo, points.min(0) - 0.1, atol=1e-5)
    np.testing.assert_allclose(hi, points.max(0) + 0.1, atol=1e-5)
    # Set Material reaches the instances through their mesh's slots.
    mats = {scene.materials[inst.materials[m]].name
            for inst in scene.instances for m in np.unique(scene.meshes[inst.mesh].material_indices)}
    assert mats == {"Blue"}
    assert scene.materials[scene.instances[0].materials[1]].base_color == (0.0, 0.0, 1.0)


def test_array_modifier_is_applied(ex):
    cube = add_cube(location=(0, 0, 0))
    arr = cube.modifiers.new("Array", 'ARRAY')
    arr.count = 5
    cube.rotation_euler = (0, 0, 0.3)
    want_tris, want_pts = blender_world_mesh(cube)
    scene, stats = extract(ex)
    assert want_tris == 60 and stats.triangles == want_tris and len(scene.instances) == 1
    got_lo, got_hi = bounds(instance_points(scene, scene.instances[0]))
    want_lo, want_hi = bounds(want_pts)
    np.testing.assert_allclose(got_lo, want_lo, atol=1e-5)
    np.testing.assert_allclose(got_hi, want_hi, atol=1e-5)


@pytest.mark.parametrize("kind", ["text", "curve", "metaball"])
def test_text_curve_metaball_appear_once(ex, kind):
    if kind == "text":
        bpy.ops.object.text_add(location=(1, 0, 0))
        bpy.context.object.data.extrude = 0.1
    elif kind == "curve":
        bpy.ops.curve.primitive_bezier_circle_add(location=(0, 1, 0))
        bpy.context.object.data.bevel_depth = 0.1
    else:
        bpy.ops.object.metaball_add(location=(0, 0, 2))
    ob = bpy.context.object
    ob.rotation_euler = (0.2, 0.3, 0.4)
    ob.scale = (1.5, 1.5, 1.5)
    want_tris, want_pts = blender_world_mesh(ob)
    assert want_tris > 50
    scene, stats = extract(ex)
    assert len(scene.instances) == 1 and stats.triangles == want_tris
    got_lo, got_hi = bounds(instance_points(scene, scene.instances[0]))
    want_lo, want_hi = bounds(want_pts)
    np.testing.assert_allclose(got_lo, want_lo, atol=1e-4)
    np.testing.assert_allclose(got_hi, want_hi, atol=1e-4)


def test_custom_split_normals(ex):
    cube = add_cube()
    me = cube.data
    up = [(0.0, 0.0, 1.0)] * len(me.loops)
    me.normals_split_custom_set(up)
    assert me.normals_domain == 'CORNER'
    scene, _ = extract(ex)
    mesh = scene.meshes[0]
    assert len(mesh.normals) == len(me.loops)
    # Blender stores custom normals compressed (about 5e-5 off).
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (len(mesh.normals), 1)), atol=2e-4)


def test_flat_and_smooth_normals(ex):
    add_cube("Flat", location=(-3, 0, 0))
    bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, location=(3, 0, 0))
    smooth = bpy.context.object
    smooth.name = "Smooth"
    bpy.ops.object.shade_smooth()
    scene, _ = extract(ex)
    by_name = {i.name: scene.meshes[i.mesh] for i in scene.instances}
    # Flat: every corner carries its face normal (axis-aligned for a cube).
    n = by_name["Flat"].normals
    assert len(n) == 24 and np.allclose(np.sort(np.abs(n), axis=1), [0, 0, 1], atol=1e-6)
    # Smooth: vertices are shared and the normal is Blender's vertex normal.
    m = by_name["Smooth"]
    assert len(m.positions) == len(smooth.data.vertices)
    want = np.array([v.normal for v in smooth.data.vertices])
    np.testing.assert_allclose(m.normals, want, atol=1e-5)
    # Triangles are the same faces Blender's loop triangles make (winding kept).
    tris = np.array([[smooth.data.loops[c].vertex_index for c in t.loops]
                     for t in smooth.data.loop_triangles])
    np.testing.assert_array_equal(m.indices, tris)


def test_per_polygon_material_slots(ex):
    cube = add_cube()
    red, green = bpy.data.materials.new("Red"), bpy.data.materials.new("Green")
    red.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (1, 0, 0, 1)
    green.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0, 1, 0, 1)
    cube.data.materials.append(red)
    cube.data.materials.append(green)
    for poly in cube.data.polygons:
        poly.material_index = 1 if poly.normal.z > 0.5 else 0
    scene, _ = extract(ex)
    inst = scene.instances[0]
    mesh = scene.meshes[inst.mesh]
    names = [scene.materials[inst.materials[i]].name for i in mesh.material_indices]
    assert names.count("Green") == 2 and names.count("Red") == 10
    # The two green triangles are the top face.
    top = mesh.positions[mesh.indices[np.array(names) == "Green"]][..., 2]
    assert np.allclose(top, 1.0)


def test_material_node_tree_reading(ex):
    cube = add_cube()
    mat = bpy.data.materials.new("Glow")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (0.1, 0.2, 0.3, 1)
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.5, 0.25, 1)
    bsdf.inputs["Emission Strength"].default_value = 4.0
    cube.data.materials.append(mat)
    textured = bpy.data.materials.new("Textured")
    textured.diffuse_color = (0.9, 0.1, 0.4, 1)
    tex = textured.node_tree.nodes.new("ShaderNodeTexChecker")
    textured.node_tree.links.new(tex.outputs["Color"],
                                 textured.node_tree.nodes["Principled BSDF"].inputs["Base Color"])
    cube.data.materials.append(textured)
    cube.data.materials.append(None)  # empty slot -> default grey
    glass = bpy.data.materials.new("Glassy")
    out = glass.node_tree.nodes["Material Output"]
    glass.node_tree.links.new(glass.node_tree.nodes.new("ShaderNodeBsdfGlass").outputs[0],
                              out.inputs["Surface"])
    cube.data.materials.append(glass)
    scene, stats = extract(ex)
    # What is read as a plain colour instead is named, per material, for the report.
    assert stats.skipped == {ex.MATERIAL_NODES: {"Textured (Checker Texture into Base Color)",
                                                 "Glassy (Glass BSDF surface)"}}
    mats = {m.name: m for m in scene.materials}
    np.testing.assert_allclose(mats["Glow"].base_color, (0.1, 0.2, 0.3), atol=1e-6)
    np.testing.assert_allclose(mats["Glow"].emission, (4.0, 2.0, 1.0), atol=1e-6)
    # A linked Base Color falls back to the viewport display colour.
    np.testing.assert_allclose(mats["Textured"].base_color, (0.9, 0.1, 0.4), atol=1e-6)
    default = scene.materials[scene.instances[0].materials[2]]
    assert default.base_color == (0.8, 0.8, 0.8) and not default.emission.any()


def test_world_background_color_times_strength(ex):
    world = bpy.data.worlds.new("W")
    bpy.context.scene.world = world
    if bpy.app.version < (5, 0, 0):
        world.use_nodes = True
    bg = next(n for n in world.node_tree.nodes if n.type == 'BACKGROUND')
    bg.inputs["Color"].default_value = (0.5, 0.25, 1.0, 1)
    bg.inputs["Strength"].default_value = 2.0
    scene, _ = extract(ex)
    np.testing.assert_allclose(scene.world.color, (1.0, 0.5, 2.0), atol=1e-6)
    bpy.context.scene.world = None
    assert extract(ex)[0].world.color == (0.0, 0.0, 0.0)


def test_visibility_flags(ex):
    a, b, c, d = (add_cube(n, location=(3 * i, 0, 0)) for i, n in enumerate("ABCD"))
    b.hide_render = True
    c.visible_camera = False
    d.visible_shadow = False
    bpy.context.view_layer.update()
    scene, _ = extract(ex)
    got = {i.name: (i.visible_camera, i.cast_shadow) for i in scene.instances}
    assert got == {"A": (True, True), "C": (False, True), "D": (True, False)}
    c.visible_shadow = False  # neither: left out
    assert "C" not in {i.name for i in extract(ex)[0].instances}


def test_lights(ex):
    specs = {
        "Point": dict(type='POINT', energy=1000.0, color=(1, 0.5, 0.25)),
        "Spot": dict(type='SPOT', energy=500.0, spot_size=1.0, spot_blend=0.3),
        "Sun": dict(type='SUN', energy=3.0),
        "Area": dict(type='AREA', energy=100.0),
    }
    objs = {}
    for name, kw in specs.items():
        light = bpy.data.lights.new(name, kw.pop("type"))
        for k, v in kw.items():
            setattr(light, k, v)
        ob = bpy.data.objects.new(name, light)
        ob.location = (1, 2, 3)
        ob.rotation_euler = (0.5, 0, 0)
        bpy.context.scene.collection.objects.link(ob)
        objs[name] = ob
    objs["Spot"].data.use_shadow = False
    objs["Spot"].data.rsm_vsm.use_shadow_map_size = True
    objs["Spot"].data.rsm_vsm.shadow_map_size = 2048
    objs["Sun"].data.exposure = 1.0
    objs["Sun"].data.angle = math.radians(2.0)
    objs["Area"].scale = (2.0, 3.0, 1.0)  # its size in the world: 1 x 6 m
    area = objs["Area"].data
    area.normalize = False
    area.shape, area.size, area.size_y = 'RECTANGLE', 0.5, 2.0
    objs["Point"].data.shadow_soft_size = 0.25
    objs["Point"].data.rsm_vsm.use_blur_radius = True
    objs["Point"].data.rsm_vsm.blur_radius = 5.0
    scene, stats = extract(ex)
    lights = {l.name: l for l in scene.lights}
    assert stats.lights == 4 and set(lights) == set(specs)
    p, s, sun, a = lights["Point"], lights["Spot"], lights["Sun"], lights["Area"]
    assert (p.type, p.power, p.color, p.radius, p.cast_shadow) == ('POINT', 1000.0, (1.0, 0.5, 0.25), 0.25, True)
    assert (p.blur_radius, p.shadow_map_size) == (5.0, 0)
    assert s.type == 'SPOT' and not s.cast_shadow and s.shadow_map_size == 2048 and s.blur_radius < 0
    assert math.isclose(s.spot_size, 1.0, rel_tol=1e-6) and math.isclose(s.spot_blend, 0.3, rel_tol=1e-6)
    assert sun.type == 'SUN' and math.isclose(sun.power, 6.0)  # 3 W/m^2 x 2^1
    assert a.type == 'AREA' and math.isclose(a.power, 100.0 * 0.5 * 2.0)  # per m^2 when not normalized
    # What sizes their soft shadows: the sun's angle, the area light's surface in the world.
    assert math.isclose(sun.angle, math.radians(2.0), rel_tol=1e-6) and sun.radius == 0.0
    assert math.isclose(a.area, 0.5 * 2.0 * 2.0 * 3.0, rel_tol=1e-6) and a.radius == 0.0
    # ... and what shades as the whole emitter: its shape and size in the world
    assert a.shape == 'RECTANGLE' and np.allclose(a.size, (0.5 * 2.0, 2.0 * 3.0))
    np.testing.assert_allclose(p.position, (1, 2, 3), atol=1e-6)
    want_dir = -np.array(objs["Spot"].matrix_world)[:3, 2]
    np.testing.assert_allclose(s.direction, want_dir / np.linalg.norm(want_dir), atol=1e-6)


def test_camera_matrices_and_border_window(ex):
    cam = bpy.context.scene.camera
    cam.data.shift_x = 0.1
    cam.scale = (2, 2, 2)  # Blender renders from the unscaled camera
    render = bpy.context.scene.render
    render.pixel_aspect_x = 2.0
    scene, _ = extract(ex, 64, 48)
    dg = bpy.context.evaluated_depsgraph_get()
    want = np.array(cam.evaluated_get(dg).calc_matrix_camera(dg, x=64, y=48, scale_x=2.0, scale_y=1.0))
    np.testing.assert_allclose(scene.camera.projection_matrix, want, atol=1e-6)
    np.testing.assert_allclose(np.linalg.inv(scene.camera.view_matrix)[:3, 3], (0, -10, 0), atol=1e-6)
    np.testing.assert_allclose(np.linalg.det(scene.camera.view_matrix[:3, :3]), 1.0, atol=1e-6)

    # Border: a world point that lands on full-frame pixel (px, py) lands on
    # (px - x0, py - y0) of the border-sized frame.
    render.use_border = True
    render.border_min_x, render.border_max_x = 0.25, 0.75
    render.border_min_y, render.border_max_y = 0.5, 1.0
    window = ex.border_pixels(render, 64, 48)
    assert window == (16, 24, 48, 48)
    cropped, _ = extract(ex, 64, 48, window)
    point = np.array([0.3, 0.0, 1.0, 1.0])

    def pixel(cam_, w, h):
        clip = cam_.projection_matrix @ cam_.view_matrix @ point
        ndc = clip[:2] / clip[3]
        return (ndc + 1) / 2 * (w, h)

    full_px = pixel(scene.camera, 64, 48)
    np.testing.assert_allclose(pixel(cropped.camera, 32, 24), full_px - (16, 24), atol=1e-6)


def test_unsupported_geometry_and_cameras_are_named(ex):
    add_cube()
    bpy.ops.object.pointcloud_random_add() if hasattr(bpy.ops.object, "pointcloud_random_add") \
        else bpy.ops.object.pointcloud_add()
    cloud = bpy.context.object
    scene, stats = extract(ex)
    assert len(scene.instances) == 1
    assert stats.skipped == {"point clouds": {cloud.name}}
    bpy.context.scene.camera.data.type = 'PANO'
    with pytest.raises(ex.ExtractError, match="panoramic cameras are not supported"):
        extract(ex)
