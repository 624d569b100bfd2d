"""RSM one-bounce gather: against a numpy brute-force sum over every RSM texel, and its
invariants (map-size independence, exact zero when off, no negative or NaN values)."""
import math

import numpy as np
import pytest

from rsm_engine.render import Camera, Instance, Material, Scene, indirect
from rsm_engine.render.renderer import Renderer
from rsm_engine.render.transforms import look_at, perspective

from tests.core.helpers import fast_settings, pixel_world, quad, spot

ALBEDO = 0.8
SIZE = (96, 96)


def floor_and_wall() -> Scene:
    """A 2 x 2 m floor patch lit by a narrow spot, and a perpendicular wall at x = 0 that
    gets no direct light at all, only the bounce from the floor."""
    floor = quad((0, -1, 0), (2, 0, 0), (0, 2, 0), "Floor")
    wall = quad((0, -1, 0), (0, 2, 0), (0, 0, 2), "Wall")  # normal +x
    camera = Camera(look_at((3.0, 0.0, 1.0), (0.0, 0.0, 1.0)),
                    perspective(math.tan(math.radians(25)), 0.1, 50.0), 0.1, 50.0)
    light = spot((1.2, 0.0, 1.5), size_deg=60, blend=0.1, power=2000.0, name="Spot")
    return Scene(camera=camera, meshes=[floor, wall],
                 instances=[Instance(0, np.eye(4), (0,)), Instance(1, np.eye(4), (0,))],
                 materials=[Material("White", (ALBEDO,) * 3)], lights=[light])


def near_light(cos_p, v, d2, b, normal, area, n):
    """near_field.glsl's near field of the local samples: cos_p cos / d^4 times
    1/(1 - c) where c < 0 and 1 + min(c, 1) where c > 0, c the disc's second-order term
    (A_p/pi)/d^2 (1 - 3 cos_p^2 - (n.n_p) cos_p/cos) (1/(d^2 (d^2 + A_p/pi)) on axis), at
    most its whole plane's (1 - n.n_p) pi / (2 A_p)."""
    n_p = normal / np.linalg.norm(normal, axis=1, keepdims=True)
    a = np.einsum("ij,ij->i", n_p, v)
    c = area / math.pi * (1 - 3 * a * a / d2 - (n_p @ n) * a / np.maximum(b, 1e-30)) / d2
    gain = np.where(c < 0, 1 / (1 - np.minimum(c, 0)), 1 + np.clip(c, 0, 1))
    return np.minimum(cos_p * b * gain / (d2 * d2), (1 - n_p @ n) * math.pi / (2 * area))


def brute_force_irradiance(maps, x, n):
    """E(x, n) = sum over all texels of F_p/pi cos_p cos times the near field's factor."""
    pos = maps["position"].reshape(-1, 4).astype(np.float64)
    nrm = maps["normal"].reshape(-1, 4).astype(np.float64)
    flux = maps["flux"].reshape(-1, 4)[:, :3].astype(np.float64)
    valid = nrm[:, 3] > 0
    pos, nrm, flux = pos[valid], nrm[valid], flux[valid]
    v = x - pos[:, :3]
    d2 = np.einsum("ij,ij->i", v, v)
    b = -(v @ n)
    k = near_light(np.maximum(np.einsum("ij,ij->i", nrm[:, :3], v), 0), v, d2,
                   np.maximum(b, 0), nrm[:, :3], pos[:, 3], n)
    return (flux * k[:, None]).sum(axis=0) / math.pi


def wall_patch(scene, depth):
    """Pixels on the wall between z = 0.2 and 1.8 (the image's central columns)."""
    pixels = []
    for py in range(20, 76, 5):
        for px in range(30, 66, 5):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[0]) < 1e-3 and 0.1 < x[2] < 1.9:
                pixels.append((px, py, x))
    assert len(pixels) > 30
    return pixels


def test_gather_matches_brute_force_sum_over_all_texels(renderer):
    scene = floor_and_wall()
    settings = fast_settings(resolution=SIZE, samples=4096, shadow_map_size=256)
    res = renderer.render(scene, settings)
    assert res.passes["Direct"][48, 48].max() == 0.0, "the wall must get no direct light"
    maps = renderer.capture_light_maps(scene, settings)
    irradiance = res.passes["Indirect"] * math.pi / ALBEDO
    ours, reference = [], []
    for px, py, x in wall_patch(scene, res.passes["Depth"][..., 0]):
        ours.append(irradiance[py, px, 0])
        reference.append(brute_force_irradiance(maps, x, np.array([1.0, 0, 0]))[0])
    ours, reference = np.array(ours), np.array(reference)
    assert reference.min() > 0
    assert ours.mean() == pytest.approx(reference.mean(), rel=0.02)
    assert np.abs(ours / reference - 1).max() < 0.1


def test_flux_is_area_weighted_so_map_size_does_not_matter(renderer):
    scene = floor_and_wall()
    results = []
    for size in (256, 512):
        res = renderer.render(scene, fast_settings(resolution=SIZE, samples=2048,
                                                   shadow_map_size=size))
        results.append(res.passes["Indirect"][20:76, 30:66].mean())
    assert results[1] == pytest.approx(results[0], rel=0.02)
    maps = [renderer.capture_light_maps(scene, fast_settings(shadow_map_size=s))
            for s in (256, 512)]
    total = [m["flux"][..., :3].sum() for m in maps]
    assert total[1] == pytest.approx(total[0], rel=0.01)


@pytest.mark.parametrize("fine, coarse", [(512, 128), (512, 200), (300, 128)])
def test_bounce_map_reduction_keeps_flux_area_and_light(renderer, fine, coarse):
    """The gather's maps are reduced from the light's (to the bounce map size for the
    local samples, 4x coarser for the global ones): same total flux and area (exactly,
    whether or not the sizes divide), flux-weighted positions on the lit surface, and the
    same bounce light on the wall."""
    scene = floor_and_wall()
    full = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=fine,
                                                            bounce_map_size=fine))
    maps = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=fine,
                                                            bounce_map_size=coarse))
    assert full["flux"].shape == (fine, fine, 4)
    assert maps["flux"].shape == (coarse, coarse, 4)
    assert maps["far_flux"].shape == (coarse // 4, coarse // 4, 4)
    assert maps["moments"].shape == (fine, fine, 2)  # shadows keep their resolution
    for level in ("", "far_"):
        for name, channel in (("flux", 0), ("position", 3)):
            assert maps[level + name][..., channel].astype(np.float64).sum() == pytest.approx(
                full[name][..., channel].astype(np.float64).sum(), rel=1e-4), level + name
        lit = maps[level + "flux"][..., 0] > 0
        assert np.abs(maps[level + "position"][lit, 2]).max() < 1e-4  # on the floor, z = 0
        assert np.allclose(maps[level + "normal"][lit, :3], (0, 0, 1), atol=1e-4)
    wall = {}
    for size in (fine, coarse):
        res = renderer.render(scene, fast_settings(resolution=SIZE, samples=2048,
                                                   shadow_map_size=fine, bounce_map_size=size))
        wall[size] = res.passes["Indirect"][20:76, 30:66].mean()
    assert wall[coarse] == pytest.approx(wall[fine], rel=0.02)


def spot_irradiance(xx, yy):
    """floor_and_wall's spot's irradiance on its floor at (xx, yy, 0): 2000 W, 60 degrees,
    Blender's smoothstep blend 0.1, from (1.2, 0, 1.5) straight down."""
    dx, dz = xx - 1.2, 1.5
    d2 = dx**2 + yy**2 + dz**2
    cos_axis = dz / np.sqrt(d2)
    cos_half = math.cos(math.radians(30))
    t = np.clip((cos_axis - cos_half) / ((1 - cos_half) * 0.1), 0, 1)
    intensity = 2000 / (4 * math.pi) * np.where(cos_axis > cos_half, t * t * (3 - 2 * t), 0)
    return intensity * cos_axis / d2


def test_total_flux_is_what_the_floor_reflects(renderer):
    """Summed RSM flux = albedo x the light's flux through the floor (numerical integral)."""
    scene = floor_and_wall()
    maps = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=512))
    g = np.linspace(0, 2, 801)[:-1] + 1 / 800
    gy = np.linspace(-1, 1, 801)[:-1] + 1 / 800
    incident = spot_irradiance(*np.meshgrid(g, gy)).sum() * (2 / 800) ** 2
    assert maps["flux"][..., 0].sum() == pytest.approx(ALBEDO * incident, rel=0.01)


def test_strength_zero_is_exactly_zero_and_one_is_sane(renderer):
    scene = floor_and_wall()
    off = renderer.render(scene, fast_settings(resolution=SIZE, indirect_strength=0.0))
    assert not off.passes["Indirect"].any()
    on = renderer.render(scene, fast_settings(resolution=SIZE, indirect_downscale=4))
    for name, img in on.passes.items():
        assert np.isfinite(img).all(), name
    assert on.passes["Indirect"].min() >= 0.0
    assert on.passes["Indirect"].max() > 0.0
    assert on.passes["Combined"][..., :3] == pytest.approx(
        off.passes["Combined"][..., :3] + on.passes["Indirect"], abs=1e-5)


def test_interpolation_matches_the_full_gather(renderer):
    from rsm_engine.render.demo_scene import cornell_box
    scene = cornell_box((192, 144))
    settings = dict(resolution=(192, 144), samples=256, shadow_map_size=256)
    full = renderer.render(scene, fast_settings(indirect_downscale=1, **settings))
    low = renderer.render(scene, fast_settings(indirect_downscale=4, **settings))
    a, b = full.passes["Indirect"], low.passes["Indirect"]
    rrmse = math.sqrt(((a - b) ** 2).mean() / (a**2).mean())
    assert rrmse < 0.1
    recomputed = low.passes["IndirectRecomputed"][..., 0]
    geometry = full.passes["Depth"][..., 0] < 1e9
    assert 0.0 < recomputed[geometry].mean() < 0.3


def test_same_scene_twice_is_bit_identical(renderer):
    from rsm_engine.render.demo_scene import cornell_box
    scene = cornell_box((96, 72))
    settings = fast_settings(resolution=(96, 72), indirect_downscale=2)
    a = renderer.render(scene, settings).passes
    b = Renderer().render(scene, settings).passes
    again = renderer.render(scene, settings).passes  # after another context was current
    for name in a:
        assert np.array_equal(a[name], b[name]), name
        assert np.array_equal(a[name], again[name]), name


def blocked_wall() -> Scene:
    """Spot-lit floor at x > 0.4, a 2 m high, 0.6 m deep block at x in [-0.3, 0.3] and a
    wall at x = -2 behind it: the block stands between the lit floor and the wall."""
    from tests.core.helpers import box
    from rsm_engine.render.transforms import object_matrix
    floor = quad((-2, -1, 0), (4, 0, 0), (0, 2, 0), "Floor")
    wall = quad((-2, -1, 0), (0, 2, 0), (0, 0, 2), "Wall")
    camera = Camera(look_at((0.0, -6.0, 1.0), (0.0, 0.0, 1.0)),
                    perspective(math.tan(math.radians(22)), 0.1, 50.0), 0.1, 50.0)
    light = spot((1.2, 0.0, 1.5), size_deg=60, blend=0.1, power=2000.0)
    return Scene(camera=camera, meshes=[floor, wall, box((0.6, 0.6, 2.0), "Block")],
                 instances=[Instance(0, np.eye(4), (0,)), Instance(1, np.eye(4), (0,)),
                            Instance(2, object_matrix((0, 0, 1.0)), (0,))],
                 materials=[Material("White", (ALBEDO,) * 3)], lights=[light])


def segments_hit_box(a, b, lo, hi):
    """Which segments a -> b[i] pass through the axis-aligned box (slab test)."""
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (lo - a) / d, (hi - a) / d
    t_in = np.nanmax(np.minimum(t1, t2), axis=1)
    t_out = np.nanmin(np.maximum(t1, t2), axis=1)
    return (t_out >= np.maximum(t_in, 0)) & (t_in < 1 - 1e-6) & (t_out > 1e-6)


BLOCK = (np.array([-0.3, -0.3, 0.0]), np.array([0.3, 0.3, 2.0]))  # blocked_wall's block


def exact_past_block(maps, x):
    """The brute-force bounce (rgb) at the wall point x, without the texels whose segment
    to x passes through blocked_wall's block."""
    normal = maps["normal"].reshape(-1, 4)
    valid = normal[:, 3] > 0
    position = maps["position"].reshape(-1, 4)[valid]
    hidden = segments_hit_box(x, position[:, :3].astype(np.float64), *BLOCK)
    visible = dict(maps, normal=normal[valid].copy(), position=position,
                   flux=maps["flux"].reshape(-1, 4)[valid])
    visible["normal"][hidden, 3] = 0.0
    return brute_force_irradiance(visible, x, np.array([1.0, 0, 0]))


def wall_against_exact(renderer, scene, rows, step, half_width=None, **settings):
    """(ours, exact): the summed bounce per channel on the wall x = -2 at ``rows``, every
    ``step``-th pixel (where |y| < half_width, if given), ours and exact_past_block."""
    settings = dict(resolution=SIZE, samples=512, shadow_map_size=256, **settings)
    ours = renderer.render(scene, fast_settings(**settings)).passes
    maps = renderer.capture_light_maps(scene, fast_settings(**settings))
    depth = ours["Depth"][..., 0]
    total, exact = np.zeros(3), np.zeros(3)
    for py in rows:
        for px in range(0, SIZE[0], step):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[0] + 2.0) > 1e-3 or (half_width is not None and abs(x[1]) > half_width):
                continue  # not the wall, or not its middle
            exact += exact_past_block(maps, x)
            total += ours["Indirect"][py, px, :3] * math.pi / ALBEDO
    return total, exact


def test_screen_space_occlusion_moves_towards_exact_visibility(renderer):
    """Against a brute-force sum with exact segment-box visibility: the screen-space test
    removes a real part of the light the block stops (only the paths the camera can see
    behind: it cannot know what lies behind the block), and never more than it stops."""
    scene = blocked_wall()
    settings = dict(resolution=SIZE, samples=2048, shadow_map_size=256)
    # The marches' random choices move one frame's sum by a few percent (ours / exact
    # 0.938-0.981 over MARCH_SEED 0-3, 0.939-0.981 before small frames marched more,
    # frame.SMALL_FRAME_MARCHES): the occluded frame is their mean over 4 seeds (0.962).
    frames = []
    for seed in range(4):
        indirect.STUDY_DEFINES.update(MARCH_SEED=seed)
        try:
            frames.append(renderer.render(scene, fast_settings(**settings)).passes)
        finally:
            indirect.STUDY_DEFINES.clear()
    on = dict(frames[0], Indirect=np.mean([f["Indirect"] for f in frames], axis=0))
    off = renderer.render(scene, fast_settings(indirect_occlusion=False, **settings)).passes
    maps = renderer.capture_light_maps(scene, fast_settings(**settings))
    depth = on["Depth"][..., 0]
    ours_on = ours_off = exact = 0.0
    for py in (40, 60):
        for px in range(0, SIZE[0], 3):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[0] + 2.0) > 1e-3:
                continue  # not the wall
            full = brute_force_irradiance(maps, x, np.array([1.0, 0, 0]))[0]
            exact += exact_past_block(maps, x)[0]
            ours_on += on["Indirect"][py, px, 0] * math.pi / ALBEDO
            ours_off += off["Indirect"][py, px, 0] * math.pi / ALBEDO
            assert full > 0
    assert exact < 0.5 * ours_off  # the block really stops most of it
    assert ours_on < 0.85 * ours_off
    assert ours_on > 0.95 * exact


def test_occlusion_leaves_an_open_view_alone(renderer):
    scene = floor_and_wall()
    settings = dict(resolution=SIZE, samples=1024, shadow_map_size=256)
    on = renderer.render(scene, fast_settings(**settings)).passes["Indirect"]
    off = renderer.render(scene, fast_settings(indirect_occlusion=False, **settings)).passes
    assert on.mean() == pytest.approx(off["Indirect"].mean(), rel=0.01)


def test_grid_wide_window_averages_noise_only_where_it_fits(renderer, monkeypatch):
    """The coarse grid's 7x7 denoise window (indirect.GRID_WIDE_PERIOD): on the wall, far
    from its edges, it brings the interpolated frame closer to a converged full gather; in
    the band beside the floor, where the window would reach onto the floor, and in a frame
    too small for it (GRID_WIDE_SHARE), it changes nothing. The frame's samples are not
    raised here (frame.MIN_FRAME_SAMPLES): the window is for frames whose grid's noise is
    what is left (1080p); with twice the samples the noise it removes is below its bias."""
    import rsm_engine.render.frame as frame_plan
    import rsm_engine.render.indirect as core
    scene = floor_and_wall()
    size = (512, 512)

    def render(scale, samples, wide=True, frame=size):
        monkeypatch.setattr(frame_plan, "MIN_FRAME_SAMPLES", 0)
        if not wide:
            monkeypatch.setattr(core, "GRID_WIDE_PERIOD", 0)
        out = renderer.render(scene, fast_settings(
            resolution=frame, samples=samples, shadow_map_size=512, indirect_occlusion=False,
            indirect_downscale=scale, passes=("Indirect", "Depth")))
        monkeypatch.undo()
        return out.passes

    reference = render(1, 1024)["Indirect"]
    wide, narrow = render(4, 256), render(4, 256, wide=False)
    depth = wide["Depth"][..., 0]
    height = np.full(depth.shape, np.nan)  # world z of wall pixels (x = 0)
    for py in range(size[1]):
        for px in range(160, 352, 8):
            x = pixel_world(scene, depth[py, px], px, py, size)
            if abs(x[0]) < 1e-3:
                height[py, px] = x[2]
    interior = (height > 0.3) & (height < 1.7)
    edge = height < 0.03  # within 3 grid cells (22 mm each here) of the floor
    assert interior.sum() > 1000 and edge.sum() > 20

    def err(passes, mask):
        a, b = passes["Indirect"][mask], reference[mask]
        return math.sqrt(((a - b) ** 2).mean() / (b ** 2).mean())

    # 0.0053 against 0.0062 (with one linear form for the shifts 0.0040 / 0.0058, but
    # stripes on bounce-lit walls: indirect.frag's pixel_shift)
    assert err(wide, interior) < 0.9 * err(narrow, interior)
    np.testing.assert_array_equal(wide["Indirect"][edge], narrow["Indirect"][edge])
    small = (128, 128)
    np.testing.assert_array_equal(render(4, 64, frame=small)["Indirect"],
                                  render(4, 64, wide=False, frame=small)["Indirect"])


@pytest.mark.parametrize("scale", [2, 4])
def test_interpolation_knots_sit_on_the_grid_samples(renderer, scale):
    """A grid sample is gathered at full-resolution pixel c * scale + scale / 2 (indirect.frag),
    so the interpolation is linear between those pixels: along a row of interpolated wall
    pixels the second difference is zero except at them. (The knots once sat half a pixel
    before the samples for even scales, which shifted the bounce by half a pixel: on a
    sphere's bottom, bright and a few grid cells tall, 6% of its light at 128x128.)"""
    scene = floor_and_wall()
    size = (96, 96)
    out = renderer.render(scene, fast_settings(
        resolution=size, samples=64, indirect_occlusion=False, small_frame_boost=False,
        indirect_downscale=scale, passes=("Indirect", "IndirectRecomputed", "Depth")))
    value = out.passes["Indirect"][..., 0].astype(np.float64)
    listed = out.passes["IndirectRecomputed"][..., 0] > 0.5
    wall = out.passes["Depth"][..., 0] < 1e9
    wall[:, :20] = wall[:, 76:] = False  # a grid cell or more from the wall's sides
    kinks = np.zeros(size[0], int)
    rows = 0
    for py in range(30, 70):
        row, free = value[py], wall[py] & ~listed[py]
        inner = free[:-2] & free[1:-1] & free[2:]
        second = np.abs(row[:-2] - 2 * row[1:-1] + row[2:]) * inner
        if inner.sum() < 40:
            continue
        rows += 1
        kinks[1:-1] += second > 1e-4 * row.max()
    assert rows > 20
    knot = np.arange(size[0]) % scale == scale // 2
    assert kinks[knot].sum() > 10 * rows
    assert kinks[~knot].sum() == 0
