"""A Cornell box built from plain arrays, for the core's tests and benchmarks (the Blender
demo scene is built with bpy in scripts/demo_scene.py)."""
from __future__ import annotations

import math

import numpy as np

from .scene import Camera, Instance, Light, Material, Mesh, Scene, World
from .transforms import light_matrix, look_at, object_matrix, perspective


def quad(corner, edge_u, edge_v, name="Quad", material=0) -> Mesh:
    """One flat quad; its normal is edge_u x edge_v."""
    c, u, v = (np.asarray(a, np.float32) for a in (corner, edge_u, edge_v))
    n = np.cross(u, v)
    n /= np.linalg.norm(n)
    return Mesh(name, np.array([c, c + u, c + u + v, c + v]), np.tile(n, (4, 1)),
                np.array([[0, 1, 2], [0, 2, 3]]), np.full(2, material))


def box(size=(1, 1, 1), name="Box", material=0) -> Mesh:
    """An axis-aligned box centred on the origin, flat normals, outward."""
    hx, hy, hz = (s / 2 for s in size)
    faces = [
        ((-hx, -hy, -hz), (0, 2 * hy, 0), (2 * hx, 0, 0)),  # -Z
        ((-hx, -hy, hz), (2 * hx, 0, 0), (0, 2 * hy, 0)),  # +Z
        ((-hx, -hy, -hz), (2 * hx, 0, 0), (0, 0, 2 * hz)),  # -Y
        ((-hx, hy, -hz), (0, 0, 2 * hz), (2 * hx, 0, 0)),  # +Y
        ((-hx, -hy, -hz), (0, 0, 2 * hz), (0, 2 * hy, 0)),  # -X
        ((hx, -hy, -hz), (0, 2 * hy, 0), (0, 0, 2 * hz)),  # +X
    ]
    return merge([quad(*f, material=material) for f in faces], name)


def uv_sphere(radius=1.0, segments=32, rings=16, name="Sphere", material=0) -> Mesh:
    theta = np.linspace(0, math.pi, rings + 1)
    phi = np.linspace(0, 2 * math.pi, segments + 1)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    n = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], -1).reshape(-1, 3)
    idx = []
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b = i * w + j, (i + 1) * w + j
            idx += [[a, b, a + 1], [a + 1, b, b + 1]]
    return Mesh(name, n * radius, n, np.array(idx), np.full(len(idx), material))


def merge(meshes, name) -> Mesh:
    offset, pos, nor, idx, mat = 0, [], [], [], []
    for m in meshes:
        pos.append(m.positions)
        nor.append(m.normals)
        idx.append(m.indices + offset)
        mat.append(m.material_indices)
        offset += len(m.positions)
    return Mesh(name, np.vstack(pos), np.vstack(nor), np.vstack(idx), np.concatenate(mat))


def cornell_box(resolution=(640, 360), light="SPOT", power=None) -> Scene:
    """A 4 m box (x, y in [-2, 2], z in [0, 4]), open towards the camera at y = -2: white
    floor, ceiling and back wall, red left wall, green right wall, a tall block and a
    sphere, lit from below the ceiling."""
    white, red, green = 0, 1, 2
    materials = [Material("White", (0.8, 0.8, 0.8)), Material("Red", (0.8, 0.1, 0.1)),
                 Material("Green", (0.1, 0.8, 0.1))]
    room = merge([
        quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor", white),
        quad((-2, -2, 4), (0, 4, 0), (4, 0, 0), "Ceiling", white),
        quad((-2, 2, 0), (4, 0, 0), (0, 0, 4), "Back", white),
        quad((-2, -2, 0), (0, 4, 0), (0, 0, 4), "Left", red),
        quad((2, -2, 0), (0, 0, 4), (0, 4, 0), "Right", green),
    ], "Room")
    block, sphere = box((1.0, 1.0, 2.0), "Block"), uv_sphere(0.7, name="Sphere")
    instances = [
        Instance(0, np.eye(4), (white, red, green), name="Room"),
        Instance(1, object_matrix((-0.8, 0.6, 1.0), math.radians(20)), (white,), name="Block"),
        Instance(2, object_matrix((0.8, -0.4, 0.7)), (white,), name="Sphere"),
    ]
    w, h = resolution
    camera = Camera(look_at((0, -7.5, 2), (0, 0, 2)),
                    perspective(math.tan(math.radians(22)), 0.1, 100.0, w / h), 0.1, 100.0)
    if light == "SPOT":
        lights = [Light("SPOT", light_matrix((0, 0, 3.9), (0, 0, -1)), power=power or 1500.0,
                        spot_size=math.radians(100), spot_blend=0.2, name="Spot")]
    elif light == "POINT":
        lights = [Light("POINT", light_matrix((0, -0.5, 3.5), (0, 0, -1)),
                        power=power or 1000.0, name="Point")]
    else:
        lights = [Light("SUN", light_matrix((0, 0, 10), (0.3, 0.5, -1)),
                        power=power or 3.0, name="Sun")]
    return Scene(camera=camera, meshes=[room, block, sphere], instances=instances,
                 materials=materials, lights=lights, world=World((0.0, 0.0, 0.0)))
