"""The bounce where a wall stands on a lit floor, against a quadrature of the floor's light:
the near field of a texel beside the crease (near_field.glsl's near_light), and the listed
pixels' window along a crease that runs diagonally through the picture (denoise.frag's
plane fit). Both darkened or brightened the contacts of soft_light and shadow_shapes
against Cycles (docs/design.md "The near field at a crease", "Edges' windows")."""
import math
from dataclasses import replace

import numpy as np

from rsm_engine.render import Camera, Instance, Material, Scene, Settings
from rsm_engine.render import indirect
from rsm_engine.render.transforms import look_at, perspective

from tests.core.helpers import fast_settings, pixel_world, quad, sun
from tests.core.test_indirect_light import ALBEDO, SIZE, floor_and_wall, spot_irradiance
from tests.devkit.bounce_scenes import FOOT_SIZE, foot_teeth, turned_foot

E_SUN = 3.0
N = 2000  # quadrature cells along each side of the 2 x 2 m floor
_X = (np.arange(N) + 0.5) / N * 2
_XX, _YY = np.meshgrid(_X, _X - 1)


def wall_irradiance(x, exitance):
    """E at x on the wall x = 0 (normal +x) from the floor z = 0, 0 < x < 2, |y| < 1, of
    Lambertian exitance ``exitance`` (an array over the quadrature cells)."""
    r2 = _XX**2 + (_YY - x[1]) ** 2 + x[2] ** 2
    return (exitance / math.pi * x[2] * _XX / r2**2).sum() * (2 / N) ** 2


def wall_on_sunlit_floor() -> Scene:
    """floor_and_wall's floor and wall under a sun straight down: the floor lit evenly up to
    the wall, which gets no direct light."""
    floor = quad((0, -1, 0), (2, 0, 0), (0, 2, 0), "Floor")
    wall = quad((0, -1, 0), (0, 2, 0), (0, 0, 2), "Wall")
    camera = Camera(look_at((3.0, 0.0, 1.0), (0.0, 0.0, 1.0)),
                    perspective(math.tan(math.radians(25)), 0.1, 50.0), 0.1, 50.0)
    return Scene(camera=camera, meshes=[floor, wall],
                 instances=[Instance(0, np.eye(4), (0,)), Instance(1, np.eye(4), (0,))],
                 materials=[Material("White", (ALBEDO,) * 3)], lights=[sun((0, 0, -1), E_SUN)])


def test_wall_foot_by_a_lit_floor_keeps_its_bounce(renderer):
    """A floor texel beside the wall's foot is off the axis of the receiving pixel: the
    on-axis disc form factor used for it before took 20% of the lowest row's bounce at a
    32-texel bounce map (0.80 / 0.93 / 0.95 of the quadrature on the three lowest rows;
    0.90 / 0.96 / 0.98 with the disc's loss side only, 0.95 / 0.97 / 0.98 with its gain)."""
    scene = wall_on_sunlit_floor()
    settings = fast_settings(resolution=SIZE, samples=4096, shadow_map_size=256,
                             bounce_map_size=32, indirect_downscale=2, small_frame_boost=False)
    res = renderer.render(scene, settings)
    irradiance = res.passes["Indirect"][..., 0] * math.pi / ALBEDO
    depth = res.passes["Depth"][..., 0]
    exitance = np.full(_XX.shape, ALBEDO * E_SUN)
    rows = []
    for py in range(SIZE[1]):
        ratios = []
        for px in range(36, 60, 4):
            x = pixel_world(scene, depth[py, px], px, py, SIZE)
            if abs(x[0]) < 1e-3:
                ratios.append(irradiance[py, px] / wall_irradiance(x, exitance))
        if ratios:
            rows.append(np.mean(ratios))
        if len(rows) == 3:
            break
    assert len(rows) == 3
    assert np.mean(rows) > 0.93, rows
    assert min(rows) > 0.88, rows


def spot_exitance():
    """floor_and_wall's floor: ALBEDO times the spot's irradiance (its smoothstep blend)."""
    return ALBEDO * spot_irradiance(_XX, _YY)


def test_listed_pixels_along_a_diagonal_crease_keep_the_gradient(renderer, monkeypatch):
    """floor_and_wall seen obliquely, so the crease runs diagonally and its listed pixels form
    a staircase two or three pixels wide; the wall's bounce grows from 0 at the floor. A box
    window over the listed taps took the mean of taps above and below each pixel: on the
    listed wall pixels below 15 cm, up to 6x the quadrature by the floor and 0.6x higher
    up, a mean absolute error of 0.37 of the light; the plane fit under 0.12."""
    scene = floor_and_wall()
    scene = replace(scene, camera=Camera(look_at((3.0, 2.0, 1.6), (0.0, 0.0, 0.4)),
                                         perspective(math.tan(math.radians(25)), 0.1, 50.0),
                                         0.1, 50.0))
    masks = []
    mask = indirect.interpolation_mask

    def keep_mask(*args):
        result = mask(*args)
        masks.append(result.weights.read(1, 1, "f1")[..., 0] > 127)
        return result

    monkeypatch.setattr(indirect, "interpolation_mask", keep_mask)
    settings = fast_settings(resolution=SIZE, samples=4096, shadow_map_size=256,
                             indirect_downscale=2, small_frame_boost=False)
    res = renderer.render(scene, settings)
    irradiance = res.passes["Indirect"][..., 0] * math.pi / ALBEDO
    depth = res.passes["Depth"][..., 0]
    exitance = spot_exitance()
    ours, exact = [], []
    for py, px in zip(*np.nonzero(masks[-1])):
        x = pixel_world(scene, depth[py, px], px, py, SIZE)
        if abs(x[0]) < 1e-3 and 0.0 < x[2] < 0.15 and abs(x[1]) < 0.7:
            ours.append(irradiance[py, px])
            exact.append(wall_irradiance(x, exitance))
    assert len(ours) >= 12
    ours, exact = np.array(ours), np.array(exact)
    assert np.sum(ours) / np.sum(exact) < 1.1
    # Box: brighter by the floor (up to 6x) and darker higher up (0.6x): 0.37.
    assert np.abs(ours - exact).sum() / exact.sum() < 0.12


def test_grid_narrows_its_window_near_another_surface_only_on_small_frames(renderer,
                                                                           monkeypatch):
    """indirect.near_outer: the grid's 3x3 denoise window weighs its outer taps a quarter
    near another surface on small frames' grids (fewer than NEAR_MAX_ROWS rows, raised
    counts), a half elsewhere (docs/fidelity.md "The floor in front of the spheres"). A
    640x360 frame (a 90-row grid) is the one with the half weight everywhere; a 128x128 one
    (64 rows) changes near the wall's foot and nowhere else on the wall."""
    assert indirect.near_outer(64) == indirect.NEAR_OUTER == 0.25
    assert indirect.near_outer(90) == indirect.near_outer(64, boosted=False) == 0.5
    scene = floor_and_wall()

    def frames(size):
        settings = fast_settings(resolution=size, samples=256, shadow_map_size=256,
                                 indirect_downscale=2 if size[1] <= 128 else 4,
                                 passes=("Indirect", "Depth"))
        now = renderer.render(scene, settings).passes
        monkeypatch.setitem(indirect.STUDY_DEFINES, "NEAR_OUTER", 0.5)
        half = renderer.render(scene, settings).passes["Indirect"]
        monkeypatch.undo()
        return now, half

    now, half = frames((640, 360))
    np.testing.assert_array_equal(now["Indirect"], half)
    size = (128, 128)
    now, half = frames(size)
    depth = now["Depth"][..., 0]
    changed, far_changed = 0, 0
    for py in range(size[1]):
        for px in range(size[0]):
            x = pixel_world(scene, depth[py, px], px, py, size)
            if abs(x[0]) < 1e-3 and abs(x[1]) < 0.6:  # on the wall, clear of its sides
                moved = not np.array_equal(now["Indirect"][py, px], half[py, px])
                changed += moved
                # 8 cells of 44 mm clear of the floor and of the wall's top
                far_changed += moved and 0.35 < x[2] < 1.65
    assert changed > 20 and far_changed == 0, (changed, far_changed)


def foot_rows(renderer, light, spot_x=0.13, bands=(0, 0.5, 1, 2)):
    """(pixels, mean, teeth) per band of texels up the turned foot's wall
    (bounce_scenes.turned_foot, scripts/study_teeth.py), 128 bounce map, Downscale 1."""
    scene, turn = turned_foot(20.0, light, spot_x)
    settings = Settings(resolution=FOOT_SIZE, bounce_map_size=128, indirect_downscale=1,
                        samples=800)
    return foot_teeth(scene, turn, renderer.render(scene, settings), 128, light, bands)


def test_foot_of_a_wall_the_light_sees_has_no_teeth(renderer):
    """A wall on a floor, turned 20 degrees so the foot runs obliquely across the light
    map's lattice, under a spot 13 cm in front of the wall, so the light's map sees the
    wall at a grazing angle: the bounce map's clusters along the foot hold floor and wall
    texels. Each took one layer with the whole flux, so the wall's light sat on the floor
    at the foot in some and the floor's on the wall in others: teeth 0.40 / 0.18 (each
    band's spread along the foot over its mean, 0.5-1 / 1-2 texels up). With both layers
    (light_maps.BOTH_LAYERS) read near the receiver and the near texels summed exactly
    (indirect.NEAR_BLOCK, near_texels.glsl): 0.24 / 0.12."""
    teeth = [t for _, _, t in foot_rows(renderer, "spot")[1:]]
    assert teeth[0] < 0.29 and teeth[1] < 0.145, teeth


def test_foot_of_a_wall_on_a_sunlit_floor_has_no_teeth(renderer):
    """The turned foot under a sun straight down (the wall unseen, the floor's exitance
    uniform, so the bounce on the wall is exact: floor_form_factor): the near texels read
    as points at their centres summed a lattice whose phase moves along the foot, teeth
    0.057 / 0.016 (0-0.5 / 0.5-1 texels up; 0.007 / 0.003 with the foot along the lattice,
    the noise). As their patches (indirect.NEAR_PATCHES): 0.016 / 0.006, and the bands'
    means within 4% of the exact light."""
    rows = foot_rows(renderer, "sun")
    teeth = [t for _, _, t in rows[:2]]
    assert teeth[0] < 0.03 and teeth[1] < 0.01, teeth
    for _, mean, _ in rows:
        assert abs(mean - 1.0) < 0.04, rows
