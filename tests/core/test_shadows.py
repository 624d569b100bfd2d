"""VSM shadows: occluded points dark, open points lit, blur widens the penumbra."""
import numpy as np
import pytest

from rsm_engine.render.transforms import object_matrix

from tests.core.helpers import box, fast_settings, plane_scene, point, spot, sun


def blocker_scene(light):
    """A 1 m cube floating 1 m above the floor, centred over the origin."""
    return plane_scene(light, size=8.0, extra=[(box((1, 1, 1), "Blocker"),
                                                object_matrix((0, 0, 1.5)))])


def shadow_ratio(renderer, light, **kw):
    settings = fast_settings(indirect_strength=0.0, resolution=(128, 128), **kw)
    shadowed = renderer.render(blocker_scene(light), settings).passes
    light.cast_shadow = False
    open_ = renderer.render(blocker_scene(light), settings).passes
    light.cast_shadow = True
    return shadowed["Direct"][..., 0] / np.maximum(open_["Direct"][..., 0], 1e-12), shadowed


# Pixel (64, 64) is the floor under the blocker's centre (hidden from the top camera by
# the blocker itself, so use floor points beside it in the image instead): the ortho top
# camera spans 4 m over 128 px, so 32 px = 1 m.
@pytest.mark.parametrize("make", [
    lambda: sun(direction=(0.5, 0.0, -1.0)),
    lambda: spot((2.0, 0.0, 4.0), direction=(-0.5, 0, -1.0), size_deg=70),
    lambda: point((2.0, 0.0, 4.0)),
], ids=["sun", "spot", "point"])
def test_umbra_dark_and_open_floor_lit(renderer, make):
    light = make()
    ratio, passes = shadow_ratio(renderer, light, blur_radius=1.0)
    # The shadow falls towards -x (light at +x); the camera sees the floor around it.
    visible_floor = passes["Depth"][..., 0] > 4.9
    shadow_pixels = ratio[visible_floor] < 0.5
    assert shadow_pixels.mean() > 0.02, "a shadow must be cast on the visible floor"
    # A point well inside the shadow, beyond the blocker's silhouette: row 64, x = -1.5 m
    # for the sun (offset 0.5 * 1.5 m height of the blocker's middle).
    lit_far = ratio[64, 120]
    assert lit_far > 0.98
    umbra = ratio[visible_floor & (ratio < 0.5)]
    assert np.median(umbra) < 0.02
    assert passes["Shadow"][64, 120, 0] > 0.98


def penumbra_width(renderer, blur):
    light = sun(direction=(0.5, 0.0, -1.0))
    ratio, passes = shadow_ratio(renderer, light, blur_radius=blur, shadow_map_size=128)
    row = ratio[64]
    return int(np.sum((row > 0.05) & (row < 0.95)))


def test_blur_widens_the_penumbra_monotonically(renderer):
    widths = [penumbra_width(renderer, b) for b in (0.0, 2.0, 6.0, 12.0)]
    assert widths == sorted(widths) and widths[-1] > widths[0] + 2, widths


def test_shadow_pass_is_visibility(renderer):
    light = sun(direction=(0.5, 0.0, -1.0))
    ratio, passes = shadow_ratio(renderer, light)
    floor = passes["Depth"][..., 0] > 4.9
    assert passes["Shadow"][..., 0][floor] == pytest.approx(ratio[floor], abs=1e-4)


# ------------------------------------------------------------ soft shadows (light size)
# A half-plane blocker (x < 0) at height h over the floor, hidden from the camera so the
# floor's shadow edge can be read along the image's middle row; the light's centre is over
# the edge (x = 0). Light H = 4 m up; the top camera spans 4 m over 256 px.
LIGHT_HEIGHT = 4.0
EDGE_RES = 256


def edge_profile(renderer, light, h, **kw):
    from rsm_engine.render.demo_scene import quad
    blocker = quad((-6, -6, h), (6, 0, 0), (0, 12, 0), "Blocker")
    scene = plane_scene(light, extra=[(blocker, np.eye(4))])
    scene.instances[1].visible_camera = False
    settings = fast_settings(indirect_strength=0.0, resolution=(EDGE_RES, EDGE_RES),
                             shadow_map_size=1024, blur_radius=1.0, passes=("Shadow",), **kw)
    row = renderer.render(scene, settings).passes["Shadow"][EDGE_RES // 2, :, 0]
    x = (np.arange(EDGE_RES) + 0.5) / EDGE_RES * 4.0 - 2.0
    return x, row


def disc_visible(u, width):
    """Visible share of a disc light at floor offset u from the shadow edge's middle,
    for a penumbra `width` wide: the disc cut by a line at 2u/width of its radius."""
    s = np.clip(2.0 * np.asarray(u) / width, -1.0, 1.0)
    return (np.pi - np.arccos(s) + s * np.sqrt(1.0 - s * s)) / np.pi


def disc_penumbra(light_size, h, sun_light=False):
    """Full penumbra width on the floor: D h / (H - h) for a disc D wide at height H, or
    2 tan(angle / 2) h for the sun."""
    return light_size * h if sun_light else light_size * h / (LIGHT_HEIGHT - h)


def assert_disc_profile(x, row, width, tolerance=0.08):
    """The measured edge matches the disc light's profile at 5 points across it."""
    for f in (-0.5, -0.25, 0.0, 0.25, 0.5):
        got = float(np.interp(f * width, x, row))
        want = float(disc_visible(f * width, width))
        assert got == pytest.approx(want, abs=tolerance), f"at {f:+} of the width: {got:.3f}"
    assert np.all(np.diff(row) >= -0.02), "the edge is not monotonic"


def soft_spot(radius):
    return spot((0, 0, LIGHT_HEIGHT), size_deg=120, blend=0.0, radius=radius,
                soft_falloff=False)


@pytest.mark.parametrize("radius,h", [(0.25, 1.0), (0.5, 1.0), (0.5, 0.3), (0.25, 2.0)])
def test_light_size_gives_a_disc_lights_penumbra(renderer, radius, h):
    """Spot light radius r: the edge follows a disc light's (Cycles' sphere light) visible
    share across a penumbra 2 r h / (H - h) wide; wider lights and higher blockers widen
    it, low blockers keep it narrow (contact hardening)."""
    x, row = edge_profile(renderer, soft_spot(radius), h)
    assert_disc_profile(x, row, disc_penumbra(2 * radius, h))


def test_point_light_size_through_the_cube_map(renderer):
    light = point((0, 0, LIGHT_HEIGHT), radius=0.25, soft_falloff=False)
    x, row = edge_profile(renderer, light, 1.0)
    assert_disc_profile(x, row, disc_penumbra(0.5, 1.0), tolerance=0.1)


def test_sun_angle_gives_its_penumbra(renderer):
    angle = np.radians(5.0)
    x, row = edge_profile(renderer, sun(angle=angle), 1.0)
    assert_disc_profile(x, row, disc_penumbra(2 * np.tan(angle / 2), 1.0, sun_light=True))


def test_hard_light_and_soft_shadows_off_keep_the_blurred_edge(renderer):
    """Size 0, or soft shadows off, is the plain blurred VSM edge, exactly."""
    hard = edge_profile(renderer, soft_spot(0.0), 1.0)[1]
    off = edge_profile(renderer, soft_spot(0.5), 1.0, soft_shadows=False)[1]
    np.testing.assert_array_equal(hard, off)
    width_hard = np.ptp(np.interp([0.1, 0.9], hard, np.arange(EDGE_RES)))
    assert width_hard < 3  # pixels: the 1-texel blur alone


@pytest.mark.parametrize("make", [lambda: spot((0.0, 0.0, 4.0), size_deg=60), sun],
                         ids=["spot", "sun"])
def test_shadow_depth_pass_shows_distances_from_the_light(renderer, make):
    """The ShadowDepth debug pass: the blocker's top (z = 2) is 2 m from a spot 4 m up,
    along the spot's axis; the sun's map measures planar depth, so the blocker's top is
    2 m nearer than the floor around it (the floor a few texels in from the map's edge: a
    rolled sun map, light_views.MAP_ROLL, has its corners off the floor)."""
    light = make()
    settings = fast_settings(indirect_strength=0.0, debug_shadow_depth=True, blur_radius=0.0,
                             passes=("Combined",))
    passes = renderer.render(blocker_scene(light), settings).passes
    depth = passes["ShadowDepth"][..., 0]
    assert depth.shape == (64, 64) and "RSM" not in passes
    centre = depth[30:34, 30:34]
    if light.type == "SPOT":
        assert centre == pytest.approx(2.0, rel=0.01)
    else:
        ring = np.concatenate([depth[8:12].ravel(), depth[-12:-8].ravel()])
        assert np.median(ring) - np.median(centre) == pytest.approx(2.0, rel=0.02)
