"""The Bump node on an image's height (BUMP): Cycles' svm_node_set_bump from the height at
the pixel and at Filter Width pixels along each screen axis. On a height that rises linearly
across a floor the bumped normal is analytic: normalize(n - Distance grad h), mixed with n
by Strength, the other way round with Invert (a negative distance); the G-buffer's and the
light maps' normals follow it."""
import numpy as np
import pytest

from rsm_engine.render import ImageTexture, Instance, Material, Scene, Settings

from tests.core.helpers import fast_settings, sun, top_camera
from tests.devkit import principled as P
from tests.core.test_textures import textured_quad

N = 16  # texels: h = u exactly between the first and last texel centres (Linear, EXTEND)
SIZE = 4.0  # the floor's width: grad h = 1 / SIZE per metre along +x


def ramp() -> ImageTexture:
    u = (np.arange(N) + 0.5) / N
    px = np.repeat(np.repeat(u[None, :, None], N, axis=0), 3, axis=2).astype(np.float32)
    return ImageTexture("Ramp", px, "Linear", "EXTEND")


def bumped_floor(light=None, **bump):
    mesh = textured_quad((-2, -2, 0), (SIZE, 0, 0), (0, SIZE, 0), "Floor")
    material = Material("Bumped", (0.8, 0.8, 0.8), bump_texture=ramp(), **bump)
    return Scene(camera=top_camera(), meshes=[mesh], instances=[Instance(0, np.eye(4), (0,))],
                 materials=[material], lights=[light or sun(strength=0.0)])


def expected(distance, strength=1.0):
    n = np.array([0.0, 0.0, 1.0])
    m = np.array([-distance / SIZE, 0.0, 1.0])
    m /= np.linalg.norm(m)
    out = strength * m + (1.0 - strength) * n
    return out / np.linalg.norm(out)


INTERIOR = (slice(8, 56), slice(8, 56))  # away from the EXTEND edges


@pytest.mark.parametrize("distance,strength,film", [
    (2.0, 1.0, False), (2.0, 0.5, False), (-1.0, 1.0, False), (2.0, 1.0, True)],
    ids=["full", "half strength", "inverted", "film"])
def test_bumped_normal_on_a_linear_ramp(renderer, distance, strength, film):
    """The Normal pass inside the floor is the analytic bumped normal to 1e-3."""
    kw = dict(indirect_strength=0.0, passes=["Normal"])
    if film:
        kw["film_samples"] = Settings().film_samples
    scene = bumped_floor(bump_distance=distance, bump_strength=strength)
    normal = renderer.render(scene, fast_settings(**kw)).passes["Normal"][INTERIOR]
    want = expected(distance, strength)
    np.testing.assert_allclose(normal.reshape(-1, 3), np.broadcast_to(want, (48 * 48, 3)),
                               atol=1e-3)


def test_bumped_floor_is_lit_as_its_bumped_normal(renderer):
    """Under a sun from +x, the bumped floor's Direct light is E cos(n', l) albedo / pi,
    times Cycles' terminator softening of the bumped normal against the smooth one."""
    light = sun(direction=(-0.6, 0.0, -0.8), strength=3.0, cast_shadow=False)
    scene = bumped_floor(light, bump_distance=2.0)
    direct = renderer.render(scene, fast_settings(indirect_strength=0.0,
                                                  passes=["Direct"])).passes["Direct"]
    n = expected(2.0)
    l = np.array([0.6, 0.0, 0.8])
    want = 3.0 * max(float(n @ l), 0.0) * 0.8 / np.pi
    want *= float(P.bump_shadowing(np.array([0.0, 0.0, 1.0]), n, l))
    np.testing.assert_allclose(direct[INTERIOR][..., 0], want, rtol=2e-3)
