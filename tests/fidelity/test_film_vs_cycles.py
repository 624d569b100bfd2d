"""The film and the shadows' edges against Cycles through Blender's default film
(Blackman-Harris, 1.5 px; the `direct_aa` references): the edge profiles of a straight
shadow edge and of silhouettes, a thin pole's hard shadow, and the contact shadow under a
sphere resting on a floor under a large area light. Our frames are the default F12 frame,
direct light only (the bounce is another issue's)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import blender  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import area_mesh, pole_sun  # noqa: E402

RES = 128
LUMA = np.array([0.2126, 0.7152, 0.0722])


def direct_only(name, **settings):
    scenes.build(name, RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0, **settings)
    return R.render_to_array(sc)[0]


def ground_points():
    """Where each pixel centre's camera ray meets z = 0 (H, W, 2), of the scene built."""
    origin, d = R.pixel_rays()
    t = -origin[2] / np.where(np.abs(d[..., 2]) > 1e-9, d[..., 2], -1e-9)
    return origin[None, None, :2] + t[..., None] * d[..., :2]


def edge_bands(ref, ground):
    """Pixels on the slab's and the pole's silhouettes (object boundaries, 1 px either side)
    and on the slab's straight shadow edges (the reference's direct light steps there, off
    the silhouettes and away from the pole's shadow)."""
    ids, _ = R.object_ids()
    p = np.pad(ids, 1, mode="edge")
    silhouette = ((p[1:-1, 1:-1] != p[:-2, 1:-1]) | (p[1:-1, 1:-1] != p[2:, 1:-1])
                  | (p[1:-1, 1:-1] != p[1:-1, :-2]) | (p[1:-1, 1:-1] != p[1:-1, 2:]))
    g = np.pad(silhouette, 1)
    grown = silhouette | g[:-2, 1:-1] | g[2:, 1:-1] | g[1:-1, :-2] | g[1:-1, 2:]
    along, across, length, footprint = pole_shadow_coordinates(ground)
    pole_shadow = (along > -0.1) & (along < length + 0.1) & (across < 6 * footprint)
    shadow = M.gradient_mask(ref, rel=0.25, dilate=1) & ~grown & ~pole_shadow
    return grown, shadow


def pole_shadow_coordinates(ground):
    """Ground points (H, W, 2) along and across the pole's shadow (m from its base and from
    its centre line), its length, and a pixel's mean footprint on the ground."""
    d = np.array(pole_sun.sun_travel())
    base = np.array(pole_sun.POLE_BASE)
    tip = base + d[:2] / -d[2] * pole_sun.POLE_HEIGHT
    axis = (tip - base) / np.linalg.norm(tip - base)
    along = (ground - base) @ axis
    across = np.abs((ground - base) @ np.array([-axis[1], axis[0]]))
    footprint = np.linalg.norm(np.diff(ground, axis=1), axis=-1).mean()
    return along, across, float(np.linalg.norm(tip - base)), float(footprint)


def band_error(img, ref, band, contrast):
    """RMS difference over the band, in units of the edge's contrast."""
    return float(np.sqrt(np.mean(((img - ref)[band] @ LUMA) ** 2)) / contrast)


@pytest.fixture(scope="module")
def pole():
    blender.enable_addon()
    ref = R.reference("pole_sun", RES, "direct_aa")
    ours = direct_only("pole_sun")
    point = direct_only("pole_sun", film_samples=1)
    ground = ground_points()
    silhouette, shadow = edge_bands(ref, ground)
    return dict(ref=ref, ours=ours, point=point, silhouette=silhouette, shadow=shadow,
                ground=ground)


def test_edge_profiles_of_silhouettes_and_a_shadow_edge_match_cycles(pole):
    """Across the slab's and the pole's silhouettes and the slab's straight shadow edge our
    pixels follow Cycles' filtered edge: one sample a pixel is far off there."""
    ref, lit = pole["ref"], float(np.percentile(pole["ref"] @ LUMA, 90))
    for band, tolerance in ((pole["silhouette"], 0.03), (pole["shadow"], 0.04)):
        err = band_error(pole["ours"], ref, band, lit)
        err_point = band_error(pole["point"], ref, band, lit)
        print(f"band of {band.sum()} px: film {err:.4f}, one sample {err_point:.4f}")
        assert err <= tolerance
        assert err_point >= 2 * err


def pole_shadow_profile(pole, image):
    """The darkness (lit ground minus the pixel, over the lit ground) of the pixels whose
    ground point lies within half a pixel's footprint of the centre line of the pole's
    shadow, away from its ends; and that of the band within 3 footprints."""
    along, across, length, footprint = pole_shadow_coordinates(pole["ground"])
    middle = (along > 0.2 * length) & (along < 0.8 * length)
    y = image @ LUMA
    lit = np.median(y[middle & (across > 6 * footprint) & (across < 10 * footprint)])
    darkness = 1 - y / lit
    return (darkness[middle & (across < 0.5 * footprint)],
            darkness[middle & (across < 3 * footprint)])


def test_thin_pole_keeps_the_darkness_of_its_hard_shadow(pole):
    """A 6 cm pole under a sun of angle 0: the middle of its shadow is as dark as Cycles'
    (>= 90%), and the shadow is no wider (its darkness summed across it, within 15%)."""
    ours_line, ours_band = pole_shadow_profile(pole, pole["ours"])
    ref_line, ref_band = pole_shadow_profile(pole, pole["ref"])
    depth, mass = ours_line.mean() / ref_line.mean(), ours_band.sum() / ref_band.sum()
    print(f"pole shadow: centre line {ours_line.mean():.3f} vs Cycles {ref_line.mean():.3f} "
          f"({len(ours_line)} px): {depth:.3f}; mass {mass:.3f}")
    assert len(ours_line) >= 10
    assert depth >= 0.9
    assert mass == pytest.approx(1.0, abs=0.15)


CONTACT_RADIUS = 0.5  # m around the contact point: the floor seen beside the sphere
CONTACT_UMBRA = 0.3  # ... where Cycles' floor gets less than this share of the lit floor's


def test_contact_shadow_under_the_resting_sphere_is_nearly_as_dark_as_cycles(addon):
    """Under a 0.8 m area light, the floor's contact shadow beside and behind the sphere
    (where Cycles' floor gets under 30% of the lit floor's light) is as dark as Cycles'
    within 3%, with at most 1.15 times its light (measured 1.001 and 0.98x with the 16
    shadow views over the emitter). PCSS alone (Soft Shadow Samples 1) left it 93% as dark
    with 1.8 times the light; before its box filter, 86% (2.6 times)."""
    ref = R.reference("area_mesh", RES, "direct_aa")
    ours = direct_only("area_mesh")
    ground, floor = ground_points(), R.object_mask(["Floor"], erode=1)
    near = floor & (np.linalg.norm(ground - np.array(area_mesh.SPHERE_CENTRE[:2]), axis=-1)
                    < CONTACT_RADIUS)
    y_ref, y = ref @ LUMA, ours @ LUMA
    lit = np.percentile(y_ref[floor], 95)
    contact = near & (y_ref < CONTACT_UMBRA * lit)
    darkness = (1 - y[contact] / lit).mean() / (1 - y_ref[contact] / lit).mean()
    print(f"contact: {contact.sum()} px, darkness ours / Cycles {darkness:.3f}, radiance "
          f"{y[contact].mean() / y_ref[contact].mean():.2f}x")
    assert contact.sum() >= 40
    assert darkness == pytest.approx(1.0, abs=0.03)
    assert y[contact].mean() <= 1.15 * y_ref[contact].mean()


CORNELL_MAX = 0.015  # issue 13's target; measured 0.0144


def test_cornell_direct_light_meets_the_films_target(addon):
    """cornell_spot direct-only, our default frame against Cycles' filtered one: within
    issue 13's 0.015 (measured 0.0144). 0.0170 with 8 samples and the spot's cone edge
    unflagged (film_edges.frag sees the cone as a shadow now: 0.0167), 0.0167 → 0.0144
    with 9 rooks; 70% of the squared error is on pixels the surface test flags
    (Suzanne's silhouette, the box's creases)."""
    ref = R.reference("cornell_spot", RES, "direct_aa")
    ours = direct_only("cornell_spot")
    err = M.rrmse(ours, ref)
    print(f"cornell_spot direct-only rRMSE {err:.4f}")
    assert err <= CORNELL_MAX, f"cornell_spot direct-only rRMSE {err:.4f} vs direct_aa"
