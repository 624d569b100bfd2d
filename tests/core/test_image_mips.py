"""8-bit sRGB images read as Cycles reads them: the numpy model (srgb_model.py) against
brute force, and the GPU's level 1 of such an image (geometry.upload_image,
image_levels.frag) against the model."""
import numpy as np
import pytest

from rsm_engine.render import ImageTexture
from rsm_engine.render.geometry import upload_image
from tests.core import srgb_model as M


def bilinear_supersampled(encoded, s):
    """Cycles' point values (bytes interpolated, then decoded) at s x s points a texel,
    wrapped (REPEAT)."""
    n = encoded.shape[0]
    x = (np.arange(n * s) + 0.5) / s - 0.5
    i0 = np.floor(x).astype(int)
    f = (x - i0)[None, :, None]
    rows = encoded[:, i0 % n] * (1 - f) + encoded[:, (i0 + 1) % n] * f
    f = f.reshape(-1, 1, 1)
    return M.srgb_decode(rows[i0 % n] * (1 - f) + rows[(i0 + 1) % n] * f)


def blocks(n=64, seed=5):
    """Dark and light 4-texel blocks with noise: the textured sun scene's kind of image."""
    rng = np.random.default_rng(seed)
    base = np.kron(rng.integers(0, 2, (n // 4, n // 4)), np.ones((4, 4)))[..., None]
    value = 0.15 + 0.75 * base + rng.uniform(-0.05, 0.05, (n, n, 3))
    return np.round(np.clip(value, 0, 1) * 255).astype(np.uint8)


def test_decode_is_cycles_srgb_to_linear():
    c = np.array([-0.1, 0.0, 0.04, 0.5, 1.0])
    np.testing.assert_allclose(M.srgb_decode(c), [0.0, 0.0, 0.04 / 12.92,
                                                  ((0.5 + 0.055) / 1.055) ** 2.4, 1.0],
                               rtol=1e-6)
    np.testing.assert_allclose(M.srgb_decode(M.srgb_encode(np.linspace(0, 1, 11))),
                               np.linspace(0, 1, 11), atol=1e-6)


def test_cell_means_are_the_texels_mean_of_cycles_point_values():
    """The midpoint rule on each texel's four bilinear quarters against 16 x 16 points a
    texel, on blocks from 0.15 to 0.9 (a harsh case: the midpoints miss some of the convex
    decode's excess): 0.9% under on the mean, 0.014 at worst; the plain decoded texels
    (what a GL sRGB texture filters) are 7.7% over."""
    px = blocks()
    exact = bilinear_supersampled(px / 255.0, 16).reshape(64, 16, 64, 16, 3).mean(axis=(1, 3))
    cells = M.cell_means(px)
    assert cells.mean() == pytest.approx(exact.mean(), rel=0.012)
    assert np.abs(cells - exact).max() < 0.02
    assert M.srgb_decode(px / 255.0).mean() > 1.06 * exact.mean()


def test_edges_extend_or_wrap():
    """A light column at the right edge: wrapped, the left column's mean takes some of it;
    extended, none."""
    px = np.full((4, 4, 3), 30, np.uint8)
    px[:, 3] = 240
    wrapped, extended = M.cell_means(px, True), M.cell_means(px, False)
    assert wrapped[:, 0].mean() > 1.5 * extended[:, 0].mean()
    np.testing.assert_allclose(extended[:, 0], M.srgb_decode(np.full((4, 3), 30 / 255.0)),
                               rtol=1e-5)


@pytest.mark.parametrize("extension", ["REPEAT", "EXTEND"])
def test_gpu_level_one_is_the_model_in_linear_light(renderer, extension):
    """Level 1 of an sRGB image, made on the GPU from its bytes: each texel the mean of its
    2 x 2 texels' model means (within 0.5% rms, 2% anywhere: the GL blends the bytes to 8
    bits), not the 7.7% brighter mean of the decoded texels; its chain keeps the mean."""
    renderer._context()
    px = blocks()
    image = ImageTexture("Blocks", px, extension=extension, srgb=True)
    textures = upload_image(renderer.ctx, image, renderer.programs)
    try:
        coarse = textures[2]
        got = np.frombuffer(coarse.read(), np.float16).reshape(32, 32, 4)[..., :3]
        want = M.cell_means(px, extension == "REPEAT").reshape(32, 2, 32, 2, 3).mean(axis=(1, 3))
        assert np.sqrt(np.mean((got - want) ** 2) / np.mean(want ** 2)) < 0.005
        assert np.abs(got - want).max() < 0.02 * want.max()
        assert got.mean() == pytest.approx(want.mean(), rel=0.003)
        last = np.frombuffer(coarse.read(level=5), np.float16).reshape(4)[:3]
        assert last.mean() == pytest.approx(want.mean(), rel=0.003)
    finally:
        for tex in textures:
            tex.release()
