"""The bounce on surfaces whose shading normal a normal or bump map perturbs: the coarse
grid's interpolation and the denoise test the smooth normal (g_normal.w, normal_code.glsl),
so a bumpy wall is still one surface to them. Testing the mapped normals instead, a wall of
fine bumps failed the same-surface test between most neighbours and nearly every pixel was
gathered at full resolution (the Indirect stage about 6x on a bumped floor at 1080p,
scripts/bench_specular.py). Here, at 160x120: 1153 pixels listed with the mapped normals
tested, 664 with the smooth ones, as many as on the plain wall (664); the wall's mean
bounce 1.6% below the plain wall's."""
import dataclasses

import numpy as np
import pytest

from rsm_engine.render import ImageTexture, Material, Mesh, Settings, indirect
from tests.devkit import bounce_scenes as BS

SIZE = (160, 120)
RNG = np.random.default_rng(7)
# 32 x 32 random tangent-space normals up to about 35 degrees off the surface's
TILT = RNG.uniform(-0.35, 0.35, (32, 32, 2))
BUMPS = np.round(np.dstack([0.5 + TILT, np.full((32, 32), 0.95)]) * 255).astype(np.uint8)


def wall_scene(mapped: bool):
    """tests/devkit/bounce_scenes.py's spot-lit floor and wall, the wall (lit only by the
    bounce) with UVs, tangents and, if ``mapped``, a normal map of fine bumps."""
    scene, mask = BS.bounce_wall(SIZE)
    wall = scene.meshes[1]
    p = wall.positions
    uvs = np.stack([(p[:, 1] + 2.0) / 4.0 * 8.0, p[:, 2] / 2.5 * 5.0], axis=1)
    tangents = np.tile([0.0, 1.0, 0.0, 1.0], (len(p), 1))
    meshes = list(scene.meshes)
    meshes[1] = Mesh(wall.name, p, wall.normals, wall.indices, wall.material_indices,
                     uvs=uvs, tangents=tangents)
    bumpy = Material("Bumpy", (0.8, 0.8, 0.8),
                     normal_texture=ImageTexture("Bumps", BUMPS) if mapped else None)
    instances = list(scene.instances)
    instances[1] = dataclasses.replace(instances[1], materials=(1,))
    return dataclasses.replace(scene, meshes=meshes, instances=instances,
                               materials=[*scene.materials, bumpy]), mask


def listed_pixels(renderer, scene, monkeypatch):
    """How many pixels the interpolation marks to gather at full resolution."""
    counts = []
    build = indirect.pixel_list.build

    def spy(device, marked, name):
        counts.append(int(np.count_nonzero(marked)))
        return build(device, marked, name)

    monkeypatch.setattr(indirect.pixel_list, "build", spy)
    res = renderer.render(scene, Settings(resolution=SIZE, passes=("Indirect",)))
    monkeypatch.undo()
    return counts[0], res.passes["Indirect"][..., :3]


def test_a_normal_mapped_wall_is_one_surface_to_the_bounce(renderer, monkeypatch):
    plain, plain_light = listed_pixels(renderer, wall_scene(False)[0], monkeypatch)
    mapped, mapped_light = listed_pixels(renderer, wall_scene(True)[0], monkeypatch)
    pixels = SIZE[0] * SIZE[1]
    assert mapped <= plain + 0.02 * pixels, (mapped, plain, pixels)
    # The bounce follows the mapped normals (their cosines) but keeps the wall's light.
    assert np.isfinite(mapped_light).all()
    assert mapped_light.mean() == pytest.approx(plain_light.mean(), rel=0.1)
    assert np.abs(mapped_light - plain_light).max() > 0.0
