"""The film (film.py, edges.py, film_resolve.py): Blender's default pixel filter, Cycles'
separable Blackman-Harris window over +-1.5 px, through one sample at each pixel centre
and extra samples only at edges."""
import math

import numpy as np
import pytest

from rsm_engine.render import Instance, Material, Scene, Settings, World
from rsm_engine.render import renderer as renderer_module
from rsm_engine.render.film import (CELL_POINTS, ROOKS, blackman_harris, pixel_weights,
                                    plan_film, sample_cells, sample_offsets, splat_shares)
from tests.core.helpers import fast_settings, plane_scene, quad, spot, sun, top_camera

N = 64  # the top camera spans 4 m over N px
BH = (0.35875, 0.48829, 0.14128, 0.01168)


def film_settings(**kw) -> Settings:
    """fast_settings with the default film."""
    return fast_settings(**{"film_samples": Settings().film_samples, **kw})


def half_plane(angle, shift, **material) -> Scene:
    """An emissive half-plane seen from the top, its edge through the image centre turned
    by `angle` from the image's vertical and moved `shift` px towards +x; black behind."""
    c, s = math.cos(angle), math.sin(angle)
    across, along = np.array([c, -s, 0.0]), np.array([s, c, 0.0])
    origin = -5.0 * along + across * shift * 4.0 / N
    mesh = quad(tuple(origin), tuple(-10.0 * across), tuple(10.0 * along), "Half")
    mat = Material("Emitter", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 1.0, **material)
    return Scene(camera=top_camera(half_width=2.0), meshes=[mesh],
                 instances=[Instance(0, np.eye(4), (0,))], materials=[mat], lights=[],
                 world=World((0.0, 0.0, 0.0)))


def filtered_half_plane(angle, shift, width=1.5, n=N, steps=384) -> np.ndarray:
    """What Cycles' film makes of half_plane: the window over each pixel's neighbourhood,
    numerically (rows bottom-up, as the passes)."""
    c, s = math.cos(angle), math.sin(angle)
    t = (np.arange(steps) + 0.5) / steps * 2 * width - width
    w = blackman_harris(t, width)
    w2 = np.outer(w, w) / w.sum() ** 2
    centres = np.arange(n) + 0.5 - n / 2
    out = np.empty((n, n))
    for j, y in enumerate(centres):
        for i, x in enumerate(centres):
            out[j, i] = (w2 * (((x + t[None, :]) * c - (y + t[:, None]) * s) < shift)).sum()
    return out


def edge_errors(image, expected):
    band = (expected > 1e-3) & (expected < 1 - 1e-3)
    err = (image - expected)[band]
    return float(np.sqrt(np.mean(err ** 2))), float(np.abs(err).max()), band


# -- the pattern and the window ------------------------------------------------------------
def test_sample_patterns_are_rooks_with_the_centre_first():
    for n in range(1, 17):
        offsets = sample_offsets(n)
        assert offsets.shape == (n, 2) and tuple(offsets[0]) == (0.0, 0.0)
        assert np.all(np.abs(offsets) < 0.5)
        for axis in (0, 1):  # one sample per row and per column
            assert len(np.unique(offsets[:, axis])) == n, n
        assert sorted(ROOKS[n]) == list(range(n))
        assert np.abs(offsets.mean(axis=0)).max() <= 0.5 / n ** 2 + 1e-12  # nearly centred


def test_sample_shares_tile_the_pixel_in_equal_parts_near_their_samples():
    """glossy_footprint.glsl's shares: a grid over the pixel, every point in exactly one
    share, the same count each, and each share around its sample (for 8 samples its mean
    within 0.08 px of it, every point within 0.4 px: a compact blob of 1/8 of the pixel)."""
    for n in range(2, 17):
        offsets = sample_offsets(n)
        cells = sample_cells(offsets)
        count = cells.shape[1]
        assert cells.shape == (n, count, 2) and 1 <= count <= CELL_POINTS, n
        points = np.round((cells + offsets[:, None, :]).reshape(-1, 2), 9)
        grid = np.array([len(np.unique(points[:, 0])), len(np.unique(points[:, 1]))])
        assert grid.prod() == len(points) and abs(grid[0] - grid[1]) <= 4
        index = np.round((points + 0.5) * grid - 0.5).astype(int)
        assert np.allclose(points, (index + 0.5) / grid - 0.5)  # on the grid ...
        assert len({tuple(i) for i in index}) == len(points)  # ... each point once
        assert count >= CELL_POINTS // 3, n
        if n == 8:
            assert count == CELL_POINTS
            assert np.abs(cells.mean(axis=1)).max() < 0.08
            assert np.linalg.norm(cells, axis=2).max() < 0.4


def bh_integral(a, b, width):
    """The window integrated from a to b (its antiderivative, not a quadrature)."""
    def antiderivative(x):
        t = np.pi * np.clip(x, -width, width) / width + np.pi
        return width / np.pi * (BH[0] * t - BH[1] * np.sin(t) + BH[2] * np.sin(2 * t) / 2
                                - BH[3] * np.sin(3 * t) / 3)
    return antiderivative(b) - antiderivative(a)


@pytest.mark.parametrize("width,scale", [(1.5, 1), (0.4, 1), (2.5, 1), (1.5, 2), (1.5, 4)])
def test_pixel_weights_are_the_window_integrated_over_each_pixel(width, scale):
    first, weights = pixel_weights(width, scale)
    assert weights.sum() == pytest.approx(1.0)
    total = bh_integral(-width, width, width)
    for i, w in enumerate(weights):
        centre = (first + i + 0.5) / scale - 0.5  # render pixel centre, output px
        exact = bh_integral(centre - 0.5 / scale, centre + 0.5 / scale, width) / total
        assert w == pytest.approx(exact, abs=1e-4)
    for j in (first - 1, first + len(weights)):  # no pixel the window reaches is left out
        centre = (j + 0.5) / scale - 0.5
        assert bh_integral(centre - 0.5 / scale, centre + 0.5 / scale, width) < 1e-9


@pytest.mark.parametrize("samples,width,scale", [(8, 1.5, 1), (9, 1.5, 1), (16, 2.5, 1),
                                                  (8, 1.5, 2), (5, 1.5, 4)])
def test_splat_shares_are_the_window_at_each_sample_over_their_sum(samples, width, scale):
    """film_splat.frag's table, at every render pixel position inside its output pixel and
    every output pixel its splat reaches: the window at each sample over the sum at all."""
    film = plan_film(samples, width, scale, print)
    size, half = film.splat_size, film.splat_size // 2
    table = splat_shares(film).reshape(scale, scale, size, size, samples)
    rng = np.random.default_rng(3)
    for _ in range(20):
        sx, sy = rng.integers(scale, size=2)
        ox, oy = rng.integers(-half, half + 1, size=2)
        # the render pixel's centre from the output pixel p's, in output px
        centre = (np.array([sx, sy]) + 0.5) / scale - 0.5 - np.array([ox, oy])
        d = centre + film.offsets / scale
        w = blackman_harris(d[:, 0], width) * blackman_harris(d[:, 1], width)
        expected = w / w.sum() if w.sum() > 0 else np.full(samples, 1.0 / samples)
        np.testing.assert_allclose(table[sy, sx, oy + half, ox + half], expected, atol=1e-6)
    np.testing.assert_allclose(table.sum(axis=-1), 1.0, atol=1e-5)


def test_the_lists_pixels_are_those_marked_in_raster_order():
    """pixel_list's word-at-a-time scan finds what np.nonzero does, at any frame size."""
    from rsm_engine.render.pixel_list import _marked_pixels
    rng = np.random.default_rng(5)
    for shape in ((1080, 1920), (7, 13), (1, 1), (3, 5), (128, 128)):
        for share in (0.0, 0.014, 0.5, 1.0):
            marked = rng.random(shape) < share
            for got, expected in zip(_marked_pixels(marked), np.nonzero(marked)):
                np.testing.assert_array_equal(got, expected)


def test_one_sample_or_no_width_plan_no_film():
    assert plan_film(1, 1.5, 1, print) is None
    assert plan_film(8, 0.0, 1, print) is None
    warnings = []
    film = plan_film(64, 40.0, 1, warnings.append)
    assert film.samples == 16 and film.filter_size == 6.0 and warnings


# -- silhouettes -----------------------------------------------------------------------------
EDGES = [(0.0, 0.3), (0.0, 0.5), (0.05, 0.0), (0.13, 0.21), (0.4, 0.77), (0.785, 0.21),
         (1.2, 0.5)]


@pytest.fixture(scope="module")
def expected_edges():
    return {edge: filtered_half_plane(*edge) for edge in EDGES}


def test_a_silhouette_has_the_films_edge_profile(renderer, expected_edges):
    """Across straight silhouettes at 7 angles and sub-pixel offsets the pixels follow the
    window's (rms 0.022 over the edge pixels at the default 9 samples, worst 0.085, the
    9 rooks' own error; 8 rooks, whose centre is moved off their strata: 0.034, 0.131; one
    sample a pixel 0.2), and off the edge (the window under 0.1% there) the value is."""
    errors = []
    for edge, expected in expected_edges.items():
        image = renderer.render(half_plane(*edge), film_settings(resolution=(N, N)))
        image = image.passes["Combined"][..., 0]
        rms, worst, band = edge_errors(image, expected)
        errors.append(rms)
        assert worst <= 0.12, edge
        np.testing.assert_allclose(image[~band], np.round(expected[~band]), atol=2e-3)
    assert np.sqrt(np.mean(np.square(errors))) <= 0.027
    point = renderer.render(half_plane(*EDGES[3]), fast_settings(resolution=(N, N)))
    assert edge_errors(point.passes["Combined"][..., 0], expected_edges[EDGES[3]])[0] >= 0.15


def test_more_samples_follow_the_edge_closer(renderer, expected_edges):
    """16 samples (two draws of the edge test) against 8."""
    edge = EDGES[4]
    rms = {}
    for n in (8, 16):
        image = renderer.render(half_plane(*edge), film_settings(resolution=(N, N),
                                                                 film_samples=n))
        rms[n] = edge_errors(image.passes["Combined"][..., 0], expected_edges[edge])[0]
    assert rms[16] < rms[8]


def test_every_sample_count_follows_the_edge(renderer, expected_edges):
    """Anti-Aliasing Samples 2 to 16, each a valid choice in the panel (10 once failed: its
    second draw of the edge test has one sample): the edge closer to the window's profile
    than one sample a pixel's (0.2) by far (measured 0.075 at 2, 0.037-0.046 at 3-7,
    0.016-0.031 from 8 on)."""
    edge = EDGES[4]
    for n in range(2, 17):
        image = renderer.render(half_plane(*edge), film_settings(resolution=(N, N),
                                                                 film_samples=n))
        rms = edge_errors(image.passes["Combined"][..., 0], expected_edges[edge])[0]
        assert rms <= (0.09 if n == 2 else 0.055 if n < 8 else 0.04), n


def test_a_wider_filter_widens_the_edge(renderer):
    """Filter Size 3 px: the edge of the window twice as wide, and so about twice the
    10-90% rise (measured between pixel centres) of 1.5 px."""
    rises = {}
    for width in (1.5, 3.0):
        row = renderer.render(half_plane(0.0, 0.3), film_settings(
            resolution=(N, N), filter_size=width)).passes["Combined"][N // 2, :, 0]
        expected = filtered_half_plane(0.0, 0.3, width=width)[N // 2]
        np.testing.assert_allclose(row, expected, atol=0.04)
        x = np.arange(N)
        rises[width] = [np.interp(0.9, r[::-1], x) - np.interp(0.1, r[::-1], x)
                        for r in (row, expected)]
    ours, exact = (rises[3.0][i] / rises[1.5][i] for i in (0, 1))
    assert ours == pytest.approx(exact, rel=0.1) and ours > 1.4


def test_supersampling_keeps_the_films_edge(renderer, expected_edges):
    """With 2x2 supersampling the film filters at the output size: the same edge, closer."""
    edge = EDGES[3]
    res = renderer.render(half_plane(*edge), film_settings(resolution=(N, N), antialiasing=2))
    assert res.passes["Combined"].shape == (N, N, 4)
    rms, _, _ = edge_errors(res.passes["Combined"][..., 0], expected_edges[edge])
    assert rms <= 0.025


@pytest.mark.parametrize("width,scale", [(1.5, 1), (3.0, 2)])
def test_the_splats_table_and_its_computed_shares_agree(renderer, monkeypatch, width, scale):
    """Films whose table would be too long compute the shares in film_splat.frag: the
    same frame either way."""
    from rsm_engine.render import film_resolve
    scene, settings = half_plane(*EDGES[4]), film_settings(resolution=(N, N), antialiasing=scale,
                                                           filter_size=width)
    table = renderer.render(scene, settings).passes["Combined"]
    monkeypatch.setattr(film_resolve, "MAX_SHARE_TABLE", 0)
    computed = renderer.render(scene, settings).passes["Combined"]
    np.testing.assert_allclose(table, computed, atol=1e-5)
    assert np.abs(table - np.round(table)).max() > 0.1  # an edge was splatted


# -- shadow edges ----------------------------------------------------------------------------
def test_a_hard_shadow_edge_has_the_films_edge_profile(renderer):
    """A sun straight down past a hidden half-plane blocker: the floor's shadow edge, with
    map texels a sixth of a pixel, follows the window across it."""
    shift = 0.3
    blocker = quad((shift * 4.0 / N, -6, 1.0), (6, 0, 0), (0, 12, 0), "Blocker")
    scene = plane_scene(sun(strength=3.0), size=8.0, extra=[(blocker, np.eye(4))])
    scene.instances[1].visible_camera = False
    settings = film_settings(indirect_strength=0.0, resolution=(N, N), shadow_map_size=4096)
    res = renderer.render(scene, settings)
    lit = 0.8 * 3.0 / math.pi
    row = res.passes["Direct"][N // 2, :, 0] / lit
    expected = filtered_half_plane(0.0, shift)[N // 2]  # lit where x < shift
    np.testing.assert_allclose(row, expected, atol=0.05)
    point = renderer.render(scene, fast_settings(indirect_strength=0.0, resolution=(N, N),
                                                 shadow_map_size=4096))
    assert np.abs(point.passes["Direct"][N // 2, :, 0] / lit - expected).max() > 0.2


def test_a_hard_spot_cone_edge_has_the_films_edge_profile(renderer):
    """A hard spot's cone edge (Blend 0) on a Lambertian floor: its pixels are flagged as a
    shadow edge's are (the edge test sees the light without the cone), so the row across
    it follows the window: over the row rms 0.004, worst 0.03 (unflagged, the filtered
    centres alone: 0.026, 0.19)."""
    shift, height = 0.3, 2.0
    row_y = 0.5 * 4.0 / N  # the middle row's centre, m
    edge_x = shift * 4.0 / N
    rows = {}
    for size in (90.0, 170.0):  # the hard cone, and one whose edge is out of the frame
        light = spot((edge_x - height, row_y, height), size_deg=size, blend=0.0, power=500.0)
        settings = film_settings(indirect_strength=0.0, resolution=(N, N))
        rows[size] = renderer.render(plane_scene(light), settings).passes["Direct"][N // 2, :, 0]
    row = rows[90.0] / rows[170.0]  # the cone's share, the light's falloff divided out
    expected = filtered_half_plane(0.0, shift)[N // 2]  # lit where x < shift
    err = row - expected
    assert np.sqrt(np.mean(err ** 2)) <= 0.01 and np.abs(err).max() <= 0.06


# -- the passes ------------------------------------------------------------------------------
def lit_scene():
    """A sunlit floor with a floating emissive box casting a shadow, a grey world."""
    from tests.core.helpers import box
    from rsm_engine.render.transforms import object_matrix
    scene = plane_scene(sun(direction=(0.4, 0.2, -1.0)), size=3.0,
                        extra=[(box((0.8, 0.6, 0.5), "Box"), object_matrix((0.1, 0.2, 0.8)))])
    scene.materials.append(Material("Glow", (0.5, 0.6, 0.7), (1.0, 0.5, 0.2), 2.0))
    scene.instances[1].materials = (1,)
    scene.world.color = (0.02, 0.03, 0.04)
    return scene


def test_the_passes_are_filtered_alike(renderer):
    """Without emission or world light Combined is Direct + Indirect at every pixel (the
    resolve is linear and filters both alike); Depth and Normal are the pixel centres';
    Shadow stays a visibility."""
    scene = lit_scene()
    scene.materials[1] = Material("Grey", (0.5, 0.6, 0.7))
    scene.world.color = (0.0, 0.0, 0.0)
    res = renderer.render(scene, film_settings(resolution=(N, N), indirect_downscale=2))
    one = renderer.render(scene, fast_settings(resolution=(N, N), indirect_downscale=2))
    p = res.passes
    for name in ("Depth", "Normal"):
        np.testing.assert_array_equal(p[name], one.passes[name])
    assert np.all((p["Shadow"] >= -1e-6) & (p["Shadow"] <= 1 + 1e-6))
    assert not np.array_equal(p["Combined"], one.passes["Combined"])
    np.testing.assert_allclose(p["Combined"][..., :3], p["Direct"] + p["Indirect"],
                               atol=1e-5 * p["Combined"].max())


def test_transparent_film_has_fractional_alpha_at_silhouettes(renderer):
    res = renderer.render(half_plane(*EDGES[3]), film_settings(resolution=(N, N),
                                                               film_transparent=True))
    alpha = res.passes["Combined"][..., 3]
    expected = filtered_half_plane(*EDGES[3])
    np.testing.assert_allclose(alpha, expected, atol=0.16)
    assert np.any((alpha > 0.2) & (alpha < 0.8))


def test_one_sample_a_pixel_is_the_unfiltered_centre(renderer):
    scene = lit_scene()
    one = renderer.render(scene, fast_settings())
    no_width = renderer.render(scene, film_settings(filter_size=0.0))
    for name, image in one.passes.items():
        np.testing.assert_array_equal(no_width.passes[name], image)


def test_lights_beyond_the_kept_moments_budget_render_alike(renderer, monkeypatch):
    """A second light whose moments are not kept has its maps made again for the film's
    samples: the same frame."""
    scene = lit_scene()
    scene.lights.append(sun(direction=(-0.5, 0.3, -1.0), strength=1.0))
    settings = film_settings(resolution=(N, N))
    kept = renderer.render(scene, settings).passes
    one_light = renderer_module.MAX_KEPT_MOMENTS_BYTES
    monkeypatch.setattr(renderer_module, "MAX_KEPT_MOMENTS_BYTES",
                        one_light and 256 * 256 * 8 * 4 // 3 + 1)
    again = renderer.render(scene, settings).passes
    for name, image in kept.items():
        np.testing.assert_array_equal(again[name], image)
    assert not any(name.startswith("kept_moments/2d/1") for name in renderer.held_targets)
