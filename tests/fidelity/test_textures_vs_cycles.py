"""Texture sets, normal maps and alpha cut-outs against Cycles itself (direct light only,
rendered here: the scenes are 32-64 px; tests/devkit/material_scenes.py builds them)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import reference as R  # noqa: E402
from tests.devkit import material_scenes as S  # noqa: E402

QUARTERS = [(slice(3, 13), slice(3, 13)), (slice(3, 13), slice(19, 29)),
            (slice(19, 29), slice(3, 13)), (slice(19, 29), slice(19, 29))]


def rrmse(got, want):
    return float(np.sqrt(np.mean((got - want) ** 2) / np.mean(want ** 2)))


def both(sc, samples=64, transparent=0, **ours):
    """(Cycles', ours) direct light; ``transparent``: Cycles' transparent bounces (the
    references keep none, which makes cut-outs opaque to shadow and camera rays alike)."""
    R.configure_cycles(sc, "direct", samples=samples)
    sc.cycles.transparent_max_bounces = transparent
    cycles, _ = R.render_to_array(sc)
    R.configure_ours(sc, indirect_strength=0.0, **ours)
    mine, _ = R.render_to_array(sc)
    return cycles, mine


def test_textured_roughness_and_metallic_match_cycles(addon):
    """Each texel's quarter (dielectric at roughness 0.25 and 0.46, metal at 0.6 and 0.9)
    within 0.03 rRMSE of Cycles, highlight included; the quarters differ."""
    cycles, ours = both(S.textured_plane()[0], blur_radius=0.0, film_samples=1)
    errors = [rrmse(ours[q], cycles[q]) for q in QUARTERS]
    print("rRMSE per quarter", [round(e, 4) for e in errors])
    assert max(errors) <= 0.03
    means = [cycles[q].mean() for q in QUARTERS]
    assert max(means) > 1.5 * min(means)


@pytest.mark.parametrize("strength,turn,ngon", [(1.0, 0.0, False), (0.5, np.pi / 2, False),
                                               (0.5, 0.0, True)])
def test_normal_mapped_plane_matches_cycles(addon, strength, turn, ngon):
    """Each texel's quarter within 0.005 rRMSE of Cycles, highlight included (issue 15 asks
    0.03), Cycles' softened diffuse terminator on mapped normals with it (bump_shadowing on
    the smooth normal the G-buffer keeps: the worst quarter 0.0184 without it, 0.0016 with);
    on one face of 8 corners too (its tangents from the loop triangles)."""
    sc, _, _ = S.mapped_plane(strength, turn=turn, ngon=ngon)
    cycles, ours = both(sc, blur_radius=0.0, film_samples=1)
    errors = [rrmse(ours[q], cycles[q]) for q in QUARTERS]
    print("rRMSE per quarter", [round(e, 4) for e in errors])
    assert max(errors) <= 0.005
    means = [cycles[q].mean() for q in QUARTERS]
    assert max(means) > 1.1 * min(means)  # the map is seen


def dark(image):
    """Pixels darker than half the lit floor (the frame's 90th percentile)."""
    lum = image[..., :3].mean(axis=2)
    lit = np.percentile(lum, 90)
    return lum < 0.5 * lit


def test_leaf_card_shadow_matches_cycles(addon):
    """The leaf card's shadow on the floor, thresholded at half the lit floor, against
    Cycles' thresholded alike: IoU >= 0.9; with the card seen too (leaf and shadow)."""
    for visible in (False, True):
        cycles, ours = both(S.leaf_scene(card_visible=visible)[0], samples=32, transparent=8)
        want, got = dark(cycles), dark(ours)
        iou = float((want & got).sum() / (want | got).sum())
        print("card seen" if visible else "shadow", "IoU", round(iou, 3), int(want.sum()))
        assert want.sum() > 200  # a leaf's worth of pixels
        assert iou >= 0.9


@pytest.mark.parametrize("shader", ["PRINCIPLED", "EMISSION"])
@pytest.mark.parametrize("interpolation,limit", [("Linear", 0.006), ("Closest", 0.005)])
def test_emission_image_matches_cycles(addon, shader, interpolation, limit):
    """A plane whose Emission Color (a Principled BSDF's, over its light from a spot; or an
    Emission shader's) is a smooth sRGB image x 2.5, magnified 2x: the frame within 0.006
    rRMSE of Cycles, point-sampled (measured 0.0025 / 0.0029: the bytes interpolated, then
    decoded, as Cycles reads them; 0.0028 / 0.0032 with one read 1.25 levels sharper than
    the pixel; 0.0084 / 0.0096 when the GPU decoded each texel first, ~1% brighter between
    texels), and within 0.005 with Closest texels (measured 0.0012 /
    0.0013: the emission itself)."""
    sc, _ = S.emission_plane(shader, interpolation=interpolation)
    cycles, ours = both(sc, samples=16, blur_radius=0.0, film_samples=1)
    error = rrmse(ours, cycles)
    print(shader, interpolation, "rRMSE", round(error, 4))
    assert error <= limit
    assert cycles.mean() > 0.8  # 2.5 x the image's mean linear colour: it is what is compared


@pytest.mark.parametrize("distance,strength,invert,chained", [
    (0.1, 1.0, False, False), (0.2, 0.5, True, False), (0.1, 1.0, False, True)],
    ids=["bump", "half, inverted", "over a normal map"])
def test_bumped_plane_matches_cycles(addon, distance, strength, invert, chained):
    """A smooth height image through a Bump node (over a Normal Map too), under an oblique
    sun: the frame within 0.005 rRMSE of Cycles (issue 15 asks 0.03), point-sampled,
    highlight included, the terminator term with it (0.0011-0.0014; 0.0015-0.0043 without);
    the bumps are seen (the frame's spread against the flat plane's)."""
    sc, _, _ = S.bumped_plane(distance, strength, invert, chained)
    cycles, ours = both(sc, blur_radius=0.0, film_samples=1)
    error = rrmse(ours, cycles)
    print("bump", distance, strength, invert, chained, "rRMSE", round(error, 4),
          "spread", round(float(cycles.std() / cycles.mean()), 3))
    assert error <= 0.005
    assert cycles.std() > 0.1 * cycles.mean()
