"""Issue 15's sphere rows (tests/devkit/scenes/spheres.py: roughness 0.1-0.9, a dielectric and
a metal row) through our engine against Cycles, direct light only: the frame's rRMSE, the
highlights included, and each sphere's highlight (its peak's position and value).

Twice: point-sampled on both sides (one sample at each pixel centre: the `direct` reference
kind, our Anti-Aliasing Samples 1), where the silhouettes fall on the same pixels; and our
default frame (the film, with extra samples at edges and highlights) against Cycles'
Blackman-Harris film (`direct_aa`). The near-mirror metal sphere of roughness 0.1 under the
0.1 m spot has a highlight a fraction of a pixel wide: point samples gave 1.6x Cycles'
filtered peak and the frame 0.31; each sample's share of the pixel, 0.073; the highlight's
energy splatted at its centroid (direct.frag SHARP, sharp_splat.frag), with the spread's
term 0.0065 (the area light's rows 0.0082). Every sphere of roughness >= 0.2 is held to the
highlight targets. And the indirect light on the rows against Cycles' light passes
(`indirect_aa`): the bounce on the dielectrics' lobes, none on the metal.
"""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import spheres  # noqa: E402

RES = 128
FRAME_MAX = 0.03  # issue 15 (point-sampled 0.0056 / 0.0127, filtered 0.019 / 0.0087)
# the film (0.0065, 0.0082; spheres_spot against its 524288-cap reference, reference.py
# KIND_SAMPLES, whose own noise is ~0.006 there)
FILM_FRAME_MAX = {"spheres_spot": 0.012, "spheres_area": 0.012}
SPHERE_MAX = 0.03  # each sphere of roughness >= 0.2 (worst measured 0.026, filtered)
PEAK_PIXELS = 1  # the peak's position, in pixels (either axis)
PEAK_VALUE = 0.10  # its value, relative, for roughness >= 0.2


def render_ours(name, **settings):
    scenes.build(name, RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0, **settings)
    px, _ = R.render_to_array(sc)
    return px, sc


def spheres_report(name, ours, ref, sc, per_sphere=False):
    """The frame's rRMSE and, for the spheres of roughness >= 0.2, those whose highlight
    (and with ``per_sphere`` whose rRMSE) is off the targets."""
    err = M.rrmse(ours, ref)
    report, bad = [f"{name}: frame rRMSE {err:.4f}"], []
    for (kind, r), mask in spheres.sphere_masks(sc).items():
        (pc, vc), (po, vo) = M.highlight_peak(ref, mask), M.highlight_peak(ours, mask)
        shift = max(abs(pc[0] - po[0]), abs(pc[1] - po[1]))
        sphere = M.rrmse(ours, ref, mask)
        report.append(f"  {kind} {r}: rRMSE {sphere:.4f}, peak {vo:.3f} / {vc:.3f} = "
                      f"{vo / vc:.3f} at {shift} px")
        if r >= 0.2 and (shift > PEAK_PIXELS or abs(vo / vc - 1) > PEAK_VALUE
                         or (per_sphere and sphere > SPHERE_MAX)):
            bad.append(f"{kind} {r}")
    print("\n".join(report))
    return err, bad


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_sphere_rows_match_cycles_direct(addon, name):
    ref = R.reference(name, RES, "direct")  # first: rendering it builds the scene anew
    ours, sc = render_ours(name, film_samples=1)
    err, bad = spheres_report(name, ours, ref, sc)
    assert err <= FRAME_MAX, f"{name}: direct-only rRMSE {err:.4f} > {FRAME_MAX}"
    assert not bad, f"{name}: highlights off for {bad}"


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_sphere_rows_through_the_film_match_cycles_filtered(addon, name):
    ref = R.reference(name, RES, "direct_aa")
    ours, sc = render_ours(name)
    err, bad = spheres_report(name, ours, ref, sc, per_sphere=True)
    assert not bad, f"{name}: highlights off for {bad}"
    limit = FILM_FRAME_MAX[name]
    assert err <= limit, f"{name}: direct-only rRMSE {err:.4f} > {limit}"


# The bounce on the dielectrics (docs/materials.md "The bounce on a surface with lobes"):
# Cycles' one-bounce reference adds the lobe's reflection of the bounce light (white) and
# takes some of the diffuse part; with the diffuse part alone the spheres' blue / red was
# 0.50-0.65 of Cycles' (now 0.85-0.94) and the frames' indirect rRMSE 0.121 / 0.101 (then
# 0.087 / 0.074; 0.0711 / 0.0616 with the later merges and the caps' change below; the
# bounds are those plus ~10%). Metal has no diffuse closure: no path bounces off it, in
# Cycles nor ours (its spheres' mean under 1e-5, the dielectrics' 0.015-0.06).
INDIRECT_MAX = {"spheres_spot": 0.068, "spheres_area": 0.079}
TINT_RANGE = (0.8, 1.2)  # each dielectric of roughness >= 0.3: (ours b/r) / (Cycles' b/r)


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_the_dielectrics_bounce_matches_cycles_indirect(addon, name):
    ref = R.reference(name, RES, "indirect_aa")
    ours, sc = R.ours_indirect(name, RES)
    err = M.rrmse(ours, ref)
    tints, metal = {}, {}
    masks = spheres.sphere_masks(sc)
    dielectrics = np.mean([ours[m].mean() for (kind, _), m in masks.items()
                           if kind == "dielectric"])
    for (kind, r), mask in masks.items():
        if kind == "dielectric" and r >= 0.3:
            o, c = ours[mask].mean(axis=0), ref[mask].mean(axis=0)
            tints[r] = round(float((o[2] / o[0]) / (c[2] / c[0])), 3)
        elif kind == "metal":
            metal[r] = float(np.abs(ours[mask]).mean() / dielectrics)
    print(f"{name}: indirect rRMSE {err:.4f}, blue / red against Cycles' {tints}")
    assert err <= INDIRECT_MAX[name], f"{name}: indirect rRMSE {err:.4f}"
    off = {r: t for r, t in tints.items() if not TINT_RANGE[0] <= t <= TINT_RANGE[1]}
    assert len(tints) == 4 and not off, f"{name}: the dielectrics' tint is off: {off}"
    assert max(metal.values()) < 2e-3, f"{name}: metal spheres get a bounce: {metal}"


# The caps (docs/fidelity.md "The small curved receivers"): the top third of each dielectric
# in the picture faces the sky and takes its bounce from near its horizon, so it turns fast
# with the normal; the grid's bilinear blend over normals up to 25 degrees apart and the
# denoise's taps over 18 degrees read 1.06-1.24x Cycles' there (no denoise at all: 0.95-1.10).
# Measured 1.00-1.09 until the voxels' reach was centred on the surfaces (voxels.INWARD),
# 1.04-1.12 since: the neighbours that block the caps' horizon are no longer fattened. The
# bound was 1.10; the caps move +-0.03 with the sample pattern alone (six other patterns:
# spheres_spot's roughness-0.7 cap 1.06-1.12 before, 1.09-1.14 now), and a 1024 bounce
# map brings them to 1.01-1.10 (docs/fidelity.md "The voxels' reach"). 1.13 still fails
# every interpolation that test was made for (1.14-1.30).
CAP_RANGE = (0.92, 1.13)


def cap_ratios(ours, ref, sc):
    """{roughness: ours / Cycles' over the top third of each dielectric in the picture}."""
    out = {}
    for (kind, r), mask in spheres.sphere_masks(sc).items():
        if kind != "dielectric":
            continue
        rows = np.nonzero(mask.any(axis=1))[0]  # row 0 is the picture's bottom
        cap = mask.copy()
        cap[:rows.max() + 1 - (rows.max() + 1 - rows.min()) // 3] = False
        out[r] = round(float(ours[cap].sum() / ref[cap].sum()), 3)
    return out


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_the_dielectrics_caps_match_cycles_indirect(addon, name):
    ref = R.reference(name, RES, "indirect_aa")
    ours, sc = R.ours_indirect(name, RES)
    caps = cap_ratios(ours, ref, sc)
    print(f"{name}: the dielectrics' caps against Cycles' {caps}")
    off = {r: c for r, c in caps.items() if not CAP_RANGE[0] <= c <= CAP_RANGE[1]}
    assert len(caps) == 5 and not off, f"{name}: the caps' bounce is off: {off}"


# The floor just in front of the dielectric row (docs/fidelity.md "The floor in front of the
# spheres"): its bounce comes from the spheres' lower fronts and rises fast towards them, and
# the grid's 3x3 denoise window (half-weight rows two pixels away) took 4-6% off it; there
# the window's outer taps now weigh a quarter on small frames' grids (indirect.near_outer).
# Measured 0.902 / 0.892 of Cycles' (0.887 / 0.878 with the half weight); 0.914 / 0.919
# with the voxels' reach centred on the surfaces (voxels.INWARD; 0.900 / 0.898 without).
# What is left: the bounce map's resolution (its exhaustive sum is 0.95-0.99 of the exact
# one there) and the voxels' occlusion (right in front of the spheres 0.92 of the unoccluded
# light stays visible, 0.90 before the centring, where an exact quadrature keeps 0.91-0.96).
FLOOR_BAND = (-0.44, -0.25)  # world y of the floor strip in front of the row (front at -0.3)
FLOOR_BAND_MIN = {"spheres_spot": 0.908, "spheres_area": 0.912}


def floor_band(sc):
    """The floor's pixels (1 px from other objects) whose point lies in FLOOR_BAND."""
    ids, names = R.object_ids(sc)
    floor = M.erode(ids == names.index("Floor"), 1)
    origin, d = R.pixel_rays(sc)
    y = origin[1] + (-origin[2] / d[..., 2]) * d[..., 1]
    return floor & (y > FLOOR_BAND[0]) & (y < FLOOR_BAND[1])


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_the_floor_in_front_of_the_spheres_keeps_its_bounce(addon, name):
    ref = R.reference(name, RES, "indirect_aa")
    ours, sc = R.ours_indirect(name, RES)
    band = floor_band(sc)
    ratio = float(ours[band].sum() / ref[band].sum())
    print(f"{name}: the floor in front of the spheres {ratio:.3f} of Cycles' ({band.sum()} px)")
    assert band.sum() > 300
    assert ratio >= FLOOR_BAND_MIN[name], f"{name}: the floor's band {ratio:.3f} of Cycles'"
