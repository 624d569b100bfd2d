"""Tangent-space normal maps (NORMAL_MAP): Cycles' Normal Map formula on the mesh's tangents,
in the G-buffer (so the direct light follows it) and in the RSM's normals."""
import math

import numpy as np
import pytest

from rsm_engine.render import ImageTexture, Instance, Material, Mesh, Scene
from rsm_engine.render.frame import plan_frame
from rsm_engine.render.geometry import instance_data

from tests.core.helpers import fast_settings, sun, top_camera
from tests.devkit import principled as P
from tests.core.test_textures import quadrant_means

# 2 x 2 texels, rows bottom-up, as 8-bit Non-Color values
TEXELS = np.round(np.array([[(0.5, 0.5, 1.0), (0.8, 0.5, 0.9)],
                            [(0.5, 0.8, 0.9), (0.3, 0.65, 0.95)]]) * 255).astype(np.uint8)
ALBEDO = 0.8
SUN_E = 3.0
TO_SUN = np.array([0.35, -0.25, 1.0]) / np.linalg.norm([0.35, -0.25, 1.0])
ANGLE = math.radians(30)  # the tangent's turn about the normal, against the UVs' +u
QUARTERS = ("bottom left", "bottom right", "top left", "top right")


def mapped(texel, strength, tangent, sign, normal, cofactor):
    """Cycles' svm_node_normal_map in object space, then to world by the normal matrix."""
    c = 2.0 * np.asarray(texel, np.float64) / 255.0 - 1.0
    c[:2] *= strength
    c[2] = 1.0 + (c[2] - 1.0) * min(max(strength, 0.0), 1.0)
    m = c[0] * tangent + c[1] * sign * np.cross(normal, tangent) + c[2] * normal
    m = cofactor @ m
    return m / np.linalg.norm(m)


def plane(tangents=True, sign=1.0):
    """The unit square z = 0 of UVs 0..1, tangents turned by ANGLE about +z."""
    t = (math.cos(ANGLE), math.sin(ANGLE), 0.0, sign)
    return Mesh("Plane", [(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [(0, 0, 1)] * 4,
                [(0, 1, 2), (0, 2, 3)], [0, 0], uvs=[(0, 0), (1, 0), (1, 1), (0, 1)],
                tangents=[t] * 4 if tangents else None)


def scene(strength=1.0, matrix=np.eye(4), mesh=None):
    material = Material("Mapped", (ALBEDO,) * 3, normal_strength=strength,
                        normal_texture=ImageTexture("Bumps", TEXELS, "Closest"))
    return Scene(camera=top_camera(half_width=1.0), meshes=[mesh or plane()],
                 instances=[Instance(0, matrix, (0,))], materials=[material],
                 lights=[sun(direction=tuple(-TO_SUN), strength=SUN_E)])


def cofactor(matrix):
    return instance_data(matrix)[0, 16:].reshape(3, 3).T


@pytest.mark.parametrize("strength,sign", [(1.0, 1.0), (0.5, 1.0), (1.0, -1.0)])
def test_direct_light_follows_cycles_normal_map(renderer, strength, sign):
    """Each texel's quarter is lit as Lambert on the normal Cycles' formula gives (tangent
    turned 30 degrees, both bitangent signs, half strength), times Cycles' terminator
    softening of mapped normals (bump_shadowing against the smooth normal)."""
    res = renderer.render(scene(strength, mesh=plane(sign=sign)),
                          fast_settings(resolution=(32, 32), indirect_strength=0.0))
    means = quadrant_means(res.passes["Direct"][..., :3])
    t = np.array([math.cos(ANGLE), math.sin(ANGLE), 0.0])
    n = np.array([0.0, 0.0, 1.0])
    for where, texel in zip(QUARTERS, TEXELS.reshape(-1, 3)):
        shading = mapped(texel, strength, t, sign, n, np.eye(3))
        want = ALBEDO / math.pi * SUN_E * max(float(shading @ TO_SUN), 0.0)
        want *= float(P.bump_shadowing(n, shading, TO_SUN))  # Cycles' terminator softening
        np.testing.assert_allclose(means[where], want, rtol=2e-3, err_msg=where)
    flat = ALBEDO / math.pi * SUN_E * TO_SUN[2]
    # the map changes the light
    assert max(abs(m[0] - flat) for m in means.values()) > 0.05 * flat


def test_rsm_normals_follow_the_map_through_the_normal_matrix(renderer):
    """A plane squashed along x and turned about z: the light maps' normals are Cycles'
    object-space normal taken to world by the normal matrix, texel by texel."""
    c, s = math.cos(0.4), math.sin(0.4)
    matrix = np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]) \
        @ np.diag([0.5, 1.0, 1.0, 1.0])
    maps = renderer.capture_light_maps(scene(matrix=matrix), fast_settings(), 0)
    covered = maps["normal"][..., 3] > 0
    position = maps["position"][..., :3]
    local = (np.linalg.inv(matrix[:3, :3]) @ position[covered].T).T  # object space
    t = np.array([math.cos(ANGLE), math.sin(ANGLE), 0.0])
    n = np.array([0.0, 0.0, 1.0])
    normals = maps["normal"][covered][:, :3]
    for (top, right), texel in zip(((0, 0), (0, 1), (1, 0), (1, 1)), TEXELS.reshape(-1, 3)):
        inside = ((local[:, 1] > 0.1) == bool(top)) & ((local[:, 1] < -0.1) != bool(top)) \
            & ((local[:, 0] > 0.1) == bool(right)) & ((local[:, 0] < -0.1) != bool(right)) \
            & (np.abs(local[:, :2]).max(axis=1) < 0.9)
        assert inside.sum() > 10
        want = mapped(texel, 1.0, t, 1.0, n, cofactor(matrix))
        np.testing.assert_allclose(normals[inside], np.broadcast_to(want, (inside.sum(), 3)),
                                   atol=2e-3)


def test_meshes_without_tangents_and_scenes_without_maps(renderer):
    """A mesh without tangents keeps its own normal under a normal-mapped material; a scene
    without normal maps keeps the program without NORMAL_MAP."""
    res = renderer.render(scene(mesh=plane(tangents=False)),
                          fast_settings(resolution=(32, 32), indirect_strength=0.0))
    flat = ALBEDO / math.pi * SUN_E * TO_SUN[2]
    np.testing.assert_allclose(res.passes["Direct"][4:28, 4:28, :3], flat, rtol=2e-3)
    plain = scene()
    plain.materials[0].normal_texture = None
    assert "NORMAL_MAP" in plan_frame(scene(), fast_settings(), 4096, 4096, []).surface_define()
    assert plan_frame(plain, fast_settings(), 4096, 4096, []).surface_define() == {}
