"""Small analytic scenes for the renderer core's tests (no bpy)."""
from __future__ import annotations

import math

import numpy as np

from rsm_engine.render import Camera, Instance, Light, Material, Scene, Settings
from rsm_engine.render.demo_scene import box, merge, quad
from rsm_engine.render.transforms import light_matrix, look_at, orthographic, perspective

WHITE = Material("White", (0.8, 0.8, 0.8))


def top_camera(height=5.0, half_width=2.0, ortho=True) -> Camera:
    """Looking straight down at the origin, +Y up in the image."""
    view = look_at((0, 0, height), (0, 0, 0), (0, 1, 0))
    if ortho:
        proj = orthographic(-half_width, half_width, -half_width, half_width, 0.1, 100)
    else:
        proj = perspective(half_width / height, 0.1, 100)
    return Camera(view, proj, 0.1, 100.0)


def plane_scene(light: Light, size=20.0, camera=None, extra=(), materials=(WHITE,)) -> Scene:
    """A white floor at z = 0, plus optional (mesh, matrix) occluders."""
    meshes = [quad((-size / 2, -size / 2, 0), (size, 0, 0), (0, size, 0), "Floor")]
    instances = [Instance(0, np.eye(4), (0,), name="Floor")]
    for mesh, matrix in extra:
        meshes.append(mesh)
        instances.append(Instance(len(meshes) - 1, matrix, (0,), name=mesh.name))
    return Scene(camera=camera or top_camera(), meshes=meshes, instances=instances,
                 materials=list(materials), lights=[light])


def pixel_world(scene: Scene, depth: np.ndarray, px, py, size) -> np.ndarray:
    """World position of pixel centre (px, py) (row 0 at the bottom) at its Depth value."""
    w, h = size
    ndc = np.array([(px + 0.5) / w * 2 - 1, (py + 0.5) / h * 2 - 1, 0.0, 1.0])
    inv_proj = np.linalg.inv(scene.camera.projection_matrix)
    p = inv_proj @ ndc
    p = p[:3] / p[3]
    if scene.camera.is_ortho:
        view_point = np.array([p[0], p[1], -depth])
    else:
        view_point = p / -p[2] * depth
    cam_to_world = np.linalg.inv(scene.camera.view_matrix)
    return (cam_to_world @ np.append(view_point, 1.0))[:3]


def fast_settings(**kw) -> Settings:
    """Small and quick; one sample at each pixel centre, unfiltered (film_samples 1), as
    the analytic expectations of the shading tests are: the film has tests of its own."""
    base = dict(resolution=(64, 64), samples=64, shadow_map_size=256, blur_radius=1.0,
                indirect_downscale=1, film_samples=1)
    base.update(kw)
    return Settings(**base)


def sun(direction=(0, 0, -1), strength=3.0, **kw) -> Light:
    return Light("SUN", light_matrix((0, 0, 10), direction), power=strength, **kw)


def point(location, power=1000.0, **kw) -> Light:
    return Light("POINT", light_matrix(location, (0, 0, -1)), power=power, **kw)


def spot(location, direction=(0, 0, -1), power=1000.0, size_deg=60.0, blend=0.15, **kw):
    return Light("SPOT", light_matrix(location, direction), power=power,
                 spot_size=math.radians(size_deg), spot_blend=blend, **kw)


__all__ = ["box", "merge", "quad", "top_camera", "plane_scene", "pixel_world",
           "fast_settings", "sun", "point", "spot", "WHITE", "mean_normals"]


def mean_normals(n4):
    """The light map's normals as mean normals (rsm_reduce.frag's mean_normal: a spread's
    code decoded where w > 1)."""
    n = n4[..., :3].astype(np.float64)
    scale = np.maximum(np.linalg.norm(n, axis=-1), 1e-12)
    a = np.where(n4[..., 3] > 1.0, 1.0 / np.sqrt(scale) - 1.0, 0.0)
    length = (1.0 + 1.5 * a - 0.5 * a ** 3) / (1.0 + a) ** 2
    return np.where((n4[..., 3] > 1.0)[..., None], n * (length / scale)[..., None], n)
