"""Lights with a size through the full core (Renderer.render): the radiance of a white
Lambertian floor is albedo / pi x the emitter's radiance x its projected solid angle, checked
at five points against analytic form factors (rectangles and discs parallel to the floor)
and against quadrature of the emitter where it stands past the points' horizon."""
import math

import numpy as np
import pytest

from rsm_engine.render import Light
from rsm_engine.render.transforms import light_matrix

from tests.core.helpers import fast_settings, pixel_world, plane_scene, top_camera

ALBEDO = 0.8
POWER = 200.0
SIZE = (96, 96)
PIXELS = [(48, 48), (20, 70), (80, 12), (5, 5), (90, 60)]


def area_light(centre, x_axis, facing, size, shape="RECTANGLE", power=POWER):
    """An area light at ``centre`` shining towards ``facing`` (its local -Z), its local X
    along ``x_axis`` (perpendicular to it); returns the light and its half axes (u, v)."""
    x, f = (np.asarray(a, np.float64) / np.linalg.norm(a) for a in (x_axis, facing))
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(-f, x), -f, centre
    light = Light("AREA", m, power=power, shape=shape, size=tuple(size), cast_shadow=False)
    return light, x * size[0] / 2, m[:3, 1] * size[1] / 2


def floor_points(renderer, light, half_width=3.0):
    """(world positions, Direct radiance) of PIXELS on a white floor seen from above."""
    scene = plane_scene(light, camera=top_camera(half_width=half_width))
    res = renderer.render(scene, fast_settings(resolution=SIZE, indirect_strength=0.0))
    direct, depth = res.passes["Direct"][..., 0], res.passes["Depth"][..., 0]
    xs = np.array([pixel_world(scene, depth[py, px], px, py, SIZE) for px, py in PIXELS])
    return xs, np.array([direct[py, px] for px, py in PIXELS])


def rectangle_above(x0, x1, y0, y1, h):
    """Projected solid angle of the rectangle [x0, x1] x [y0, y1] (relative to the receiver)
    parallel to it at height h: the corner form factors summed with signs."""
    def corner(a, b):
        ua, ub = a / h, b / h
        sa, sb = math.sqrt(1 + ua * ua), math.sqrt(1 + ub * ub)
        return (ua / sa * math.atan(ub / sa) + ub / sb * math.atan(ua / sb)) / (2 * math.pi)
    return math.pi * (corner(x1, y1) - corner(x0, y1) - corner(x1, y0) + corner(x0, y0))


def disc_above(r, h, a):
    """Projected solid angle of a disc of radius r parallel to the receiver at height h, its
    axis a sideways of it."""
    s = h * h + a * a + r * r
    return math.pi * 0.5 * (1 - (h * h + a * a - r * r) / math.sqrt(s * s - 4 * r * r * a * a))


def quadrature(x, n, centre, u, v, facing, k=600):
    """Midpoint quadrature of max(cos_r, 0) max(cos_l, 0) / d^2 over the parallelogram
    centre +- u +- v emitting towards ``facing``."""
    s = (np.arange(k) + 0.5) / k * 2 - 1
    S, T = np.meshgrid(s, s)
    p = centre + S.reshape(-1, 1) * u + T.reshape(-1, 1) * v
    w = p - x
    d2 = np.sum(w * w, axis=1)
    d = np.sqrt(d2)
    cos_r = np.maximum(w @ n / d, 0.0)
    cos_l = np.maximum(-(w @ facing) / d, 0.0)
    return float(np.sum(cos_r * cos_l / d2) * np.linalg.norm(np.cross(u, v)) * 4 / k / k)


def expected(projected, area, power=POWER):
    return ALBEDO / math.pi * power / (math.pi * area) * np.asarray(projected)


def test_rectangle_light_irradiance_matches_form_factor(renderer):
    """A 1.2 x 0.6 m rectangle 0.8 m above the floor, facing it."""
    h, (a, b) = 0.8, (1.2, 0.6)
    xs, got = floor_points(renderer, area_light((0.3, -0.2, h), (1, 0, 0), (0, 0, -1),
                                                (a, b))[0])
    ref = [rectangle_above(0.3 - a / 2 - x[0], 0.3 + a / 2 - x[0], -0.2 - b / 2 - x[1],
                           -0.2 + b / 2 - x[1], h) for x in xs]
    np.testing.assert_allclose(got, expected(ref, a * b), rtol=0.02)
    # the point model (a cosine emitter at the centre) is 30% off under the light
    d2 = (xs[0, 0] - 0.3) ** 2 + (xs[0, 1] + 0.2) ** 2 + h * h
    point = ALBEDO / math.pi * POWER / math.pi * h * h / d2 ** 2
    assert abs(point / got[0] - 1) > 0.2


def test_disk_light_irradiance_matches_form_factor(renderer):
    """A 1 m disk 0.5 m above the floor (its 16-gon of equal area, within 0.2%)."""
    h, r = 0.5, 0.5
    xs, got = floor_points(renderer, area_light((0.0, 0.0, h), (1, 0, 0), (0, 0, -1),
                                                (2 * r, 2 * r), "DISK")[0])
    ref = [disc_above(r, h, math.hypot(x[0], x[1])) for x in xs]
    np.testing.assert_allclose(got, expected(ref, math.pi * r * r), rtol=0.02)


def test_light_past_the_horizon_lights_the_floor(renderer):
    """A 2 x 1 m panel standing across the floor's plane (from 0.3 m below it to 0.7 m
    above), leaning 20 degrees towards it: points in front see its upper part above their
    horizon (as a wall sees a light beside it); points behind it get nothing."""
    facing = np.array([0.0, -math.cos(math.radians(20)), -math.sin(math.radians(20))])
    centre = np.array([0.0, 1.0, 0.2])
    light, u, v = area_light(centre, (1, 0, 0), facing, (2.0, 1.0))
    xs, got = floor_points(renderer, light)
    ref = np.array([quadrature(x, np.array([0.0, 0.0, 1.0]), centre, u, v, facing)
                    for x in xs])
    assert (ref > 0).sum() >= 3 and (ref == 0).sum() >= 1  # some in front, some behind
    np.testing.assert_allclose(got, expected(ref, 2.0), rtol=0.02, atol=1e-6)


@pytest.mark.parametrize("soft_falloff, h", [(True, 0.1), (False, 0.45)],
                         ids=["facing_disc", "sphere"])
def test_sized_point_light(renderer, soft_falloff, h):
    """A point light of radius 0.3 m: with Soft Falloff (a disc facing the receiver) 0.1 m
    above the floor, far points see its disc across their horizon, which the centre alone
    would not light as much; without it, a sphere (above the floor: never across it)."""
    r, power = 0.3, 500.0
    light = Light("POINT", light_matrix((0.0, 0.0, h), (0, 0, -1)), power=power, radius=r,
                  soft_falloff=soft_falloff, cast_shadow=False)
    xs, got = floor_points(renderer, light)
    radiance = power / (4 * math.pi) / (math.pi * r * r)
    point = []
    for x, value in zip(xs, got):
        d = math.hypot(x[0], x[1], h)
        sin2 = r * r / (d * d + r * r) if soft_falloff else r * r / (d * d)
        ref = cone_projected(h / d, sin2)
        assert value == pytest.approx(ALBEDO / math.pi * radiance * ref, rel=0.02)
        point.append(ALBEDO / math.pi * power / (4 * math.pi) * (h / d) / (d * d + r * r))
    if soft_falloff:  # the far corner: the disc straddles its horizon
        assert got[3] > 1.15 * point[3]


def cone_projected(cos_beta, sin2_alpha, k=800):
    """Quadrature of max(cos, 0) over the cone of half angle alpha around an axis at
    cos_beta from the normal."""
    cos_a = math.sqrt(1 - sin2_alpha)
    t = (np.arange(k) + 0.5) / k
    T, P = np.meshgrid(1 - t * (1 - cos_a), t * 2 * np.pi)
    sin_t = np.sqrt(1 - T * T)
    sin_b = math.sqrt(1 - cos_beta ** 2)
    cos_n = T * cos_beta + sin_t * np.cos(P) * sin_b  # the direction's cosine with the normal
    return float(np.mean(np.maximum(cos_n, 0.0)) * 2 * np.pi * (1 - cos_a))


@pytest.mark.parametrize("angle_deg, elevation_deg", [(10.0, 1.0), (0.526, 0.0)],
                         ids=["wide_sun_above", "default_sun_at_the_horizon"])
def test_sun_disc_at_the_horizon(renderer, angle_deg, elevation_deg):
    """A sun grazing a floor: the part of its disc above the horizon (Cycles integrates the
    disc; the centre alone gives sin(elevation)): a 10 degree sun 1 degree up, and Blender's
    default 0.526 degree sun on the horizon, half of whose tiny cone is above it (where the
    cone formula cancels to a millionth of its terms)."""
    angle, elevation = math.radians(angle_deg), math.radians(elevation_deg)
    direction = (-math.cos(elevation), 0.0, -math.sin(elevation))
    light = Light("SUN", light_matrix((0, 0, 10), direction), power=2.0, angle=angle,
                  cast_shadow=False)
    _, got = floor_points(renderer, light)
    half = angle / 2
    radiance = 2.0 / (math.pi * math.sin(half) ** 2)
    ref = ALBEDO / math.pi * radiance * cone_projected(math.sin(elevation), math.sin(half) ** 2)
    if elevation_deg == 0.0:  # half the cone: alpha - sin(alpha) cos(alpha)
        assert ref == pytest.approx(ALBEDO / math.pi * radiance
                                    * (half - math.sin(half) * math.cos(half)), rel=1e-3)
    np.testing.assert_allclose(got, ref, rtol=0.02)
    assert ref > 1.3 * ALBEDO / math.pi * 2.0 * math.sin(elevation)


@pytest.mark.parametrize("kind", ["POINT", "SUN", "AREA"])
def test_lights_of_a_vanishing_size_shade_as_points(renderer, kind):
    """A radius, angle or size of 1e-30 (whose emitter radiance would overflow float32)
    shades as size 0, finite everywhere (shadows off: a size also softens them)."""
    frames = []
    for size in (0.0, 1e-30):
        light = {"POINT": Light("POINT", light_matrix((0.3, 0.2, 1.0), (0, 0, -1)),
                                power=POWER, radius=size, cast_shadow=False),
                 "SUN": Light("SUN", light_matrix((0, 0, 5), (0.2, 0.1, -1)), power=3.0,
                              angle=size, cast_shadow=False),
                 "AREA": Light("AREA", light_matrix((0.3, 0.2, 1.0), (0, 0, -1)),
                               power=POWER, size=(size, size), area=size * size,
                               cast_shadow=False)}[kind]
        res = renderer.render(plane_scene(light, size=8.0, camera=top_camera()),
                              fast_settings(resolution=(32, 32), indirect_strength=0.0))
        frames.append(res.passes["Combined"])
    assert np.isfinite(frames[1]).all()
    np.testing.assert_allclose(frames[1], frames[0], rtol=1e-6, atol=1e-7)
