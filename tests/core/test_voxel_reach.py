"""The voxel grid's reach past a surface (rsm_engine/render/voxels.py INWARD: the surfaces
moved in by half a voxel before the draws), through the march (voxel_trace.glsl)."""
import numpy as np
import pytest

from rsm_engine.render import Instance, Scene
from rsm_engine.render import voxels as V
from rsm_engine.render.demo_scene import uv_sphere
from tests.core.helpers import spot
from tests.core.test_voxels import WHITE, build, march, thin_things


def lines_past_a_sphere(radius, clearance, n=64 * 64, seed=4):
    """Segments 2 m long, in random directions, whose closest point lies ``clearance`` off
    a sphere of ``radius`` at the origin (negative: that deep inside), at their middle."""
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(u, rng.normal(size=(n, 3)))
    w /= np.linalg.norm(w, axis=1, keepdims=True)  # across u: the closest point's side
    mid = w * (radius + clearance)
    return mid - u, mid + u


@pytest.mark.parametrize("inward", [V.INWARD, 0.0])
def test_the_grid_reaches_half_a_voxel_past_a_surface(renderer, monkeypatch, inward):
    """A voxel is set where a surface crosses it, so a surface's voxels reached 0 to 1 voxel
    past it along an axis normal (0 to 1.7 along a diagonal one: a voxel is |n.x| + |n.y| +
    |n.z| across along n); with the surfaces moved in by INWARD = 0.5 voxel before the
    draws, -0.5 to 0.5 (to 1.2). Lines past a smooth sphere 0.9 voxel clear of it: none
    blocked now (2 of 4096), 85% at INWARD 0 (0.7 voxel clear: 36% / 99%); lines half a voxel deep
    inside it: all blocked, either way."""
    monkeypatch.setattr(V, "INWARD", inward)
    radius = 0.5
    mesh = uv_sphere(radius, 96, 48)
    scene = Scene(camera=thin_things(64).camera, meshes=[mesh],
                  instances=[Instance(0, np.eye(4), (0,))], materials=[WHITE],
                  lights=[spot((0, 0, 3))])
    grid = build(renderer, scene, 64)
    h = grid.box.voxel
    try:
        clear = march(renderer, grid, *lines_past_a_sphere(radius, 0.9 * h))
        deep = march(renderer, grid, *lines_past_a_sphere(radius, -0.5 * h))
    finally:
        grid.release()
    assert deep.max() < 0.5
    blocked = (clear < 0.5).mean()
    assert (blocked < 0.002) if inward else (blocked > 0.5), blocked
