"""Where the light's map samples a thin faceted pole: its texel centres (light_view.frag).

A vertical pole lies along the sun map's columns, so every row's texel centres land on the
same facets: shadow shapes' 6 cm, 16-facet pole takes three texels a row, with the 236°,
281° and 326° facets' normals (the 236° one 4.2x its cross-section, the 259° one none;
the pole's whole cross-section 1.10x), and a quarter texel's shift of the map gives other
facets and 2 or 3 texels a row (docs/design.md "The pole's edge texels: which facet a texel
centre lands on"). That is the texels' phase, not a bias of the flux each texel takes: over
the phases each facet gets its own cross-section, which the first test checks on the same
pole with the texels as their centres alone take them (light_maps.RSM_COVERAGE 0; the
study switch light_views.MAP_SHIFT moves the map's texels). With their coverage (on), each
phase gives the pole its own cross-section and the first moment of its normals (the second
test; "The pole's edge texels with their coverage")."""
import math

import numpy as np

from rsm_engine.render import Mesh
from rsm_engine.render import light_maps, light_views
from tests.core.helpers import fast_settings, mean_normals, plane_scene, sun, top_camera

SIDES = 16
RADIUS = 0.03
ELEVATION = math.radians(15)
SHIFTS = 32  # sub-texel shifts of the map, evenly over one texel
FACET_TOL = 0.12  # a facet's mean cross-section over the shifts against its own (0.91-1.07)


def flat_pole(radius=RADIUS, height=1.0, sides=SIDES) -> Mesh:
    """A flat-shaded open 16-gon prism standing on z = 0 (Blender's cylinder primitive)."""
    a = 2 * np.pi * np.arange(sides + 1) / sides
    positions, normals, tris = [], [], []
    for k in range(sides):
        mid = 0.5 * (a[k] + a[k + 1])
        n = [math.cos(mid), math.sin(mid), 0.0]
        for ang, z in ((a[k], 0.0), (a[k + 1], 0.0), (a[k + 1], height), (a[k], height)):
            positions.append([radius * math.cos(ang), radius * math.sin(ang), z])
            normals.append(n)
        v = 4 * k
        tris += [[v, v + 1, v + 2], [v, v + 2, v + 3]]
    return Mesh("Pole", np.array(positions, np.float32), np.array(normals, np.float32),
                np.array(tris, np.uint32), np.zeros(len(tris), np.uint32))


def facet_cross_sections(maps, w):
    """The map's cross-section (texel area times the facet's cosine to the light) per facet,
    over the pole's texels 0.1-0.9 m up, and the facets' true ones there."""
    p = maps["position"].astype(np.float64)
    n = maps["normal"][..., :3].astype(np.float64)
    on = (np.hypot(p[..., 0], p[..., 1]) < RADIUS * 1.2) & (p[..., 2] > 0.1) & (p[..., 2] < 0.9)
    cos = np.maximum(-(n @ w), 0.0)
    angle = np.degrees(np.arctan2(n[..., 1], n[..., 0])) % 360
    width = 2 * RADIUS * math.sin(math.pi / SIDES)
    got, true = [], []
    for k in range(SIDES):
        mid = (k + 0.5) * 360 / SIDES
        c = -(np.array([math.cos(math.radians(mid)), math.sin(math.radians(mid)), 0.0]) @ w)
        if c <= 0.3:  # facets under 0.35 cm wide in a 2.2 cm texel: few phases hit them
            continue
        facet = on & (np.abs((angle - mid + 180) % 360 - 180) < 2)
        got.append((p[..., 3] * cos)[facet].sum())
        true.append(width * 0.8 * c)
    return np.array(got), np.array(true)


W = np.array([-math.cos(ELEVATION) * 0.5, -math.cos(ELEVATION) * math.sqrt(0.75),
              -math.sin(ELEVATION)])  # from the light, as shadow shapes' sun


def pole_scene():
    scene = plane_scene(sun(direction=tuple(W)), size=22.0, camera=top_camera(half_width=1.0),
                        extra=[(flat_pole(), np.eye(4))])
    return scene, fast_settings(shadow_map_size=1024, bounce_map_size=1024)


def test_poles_facets_get_their_own_cross_section_over_the_maps_phases(renderer, monkeypatch):
    w = W
    scene, settings = pole_scene()
    monkeypatch.setattr(light_maps, "RSM_COVERAGE", 0)
    runs = []
    for i in range(SHIFTS):
        monkeypatch.setattr(light_views, "MAP_SHIFT", (i / SHIFTS, 0.0))
        runs.append(facet_cross_sections(renderer.capture_light_maps(scene, settings), w))
    got = np.array([g for g, _ in runs])
    true = runs[0][1]
    one = got[0] / true
    mean = got.mean(0) / true
    print("one phase", np.round(one, 2), "over the phases", np.round(mean, 2))
    # one phase: a few facets take whole texels, the others none
    assert (one < 0.05).sum() >= 2 and one.max() > 2.0
    # over the phases: each facet its own cross-section, and the pole's whole one
    np.testing.assert_allclose(mean, 1.0, atol=FACET_TOL)
    assert abs(got.sum(1).mean() / true.sum() - 1.0) < 0.03


def pole_flux_and_moment(maps, w):
    """The pole's flux 0.1-0.9 m up and its first moment (flux times mean normal), both in
    the floor's texels' flux (the same white), against the facets' true ones."""
    p, f = maps["position"].astype(np.float64), maps["flux"][..., :3].sum(-1)
    lit = maps["normal"][..., 3] > 0
    floor = lit & (maps["normal"][..., 2] > 0.99)
    texel = np.median(f[floor])
    measure = np.median((p[..., 3] * -(maps["normal"][..., :3] @ w))[floor])  # texel^2
    on = lit & (np.hypot(p[..., 0], p[..., 1]) < RADIUS * 1.5) & (p[..., 2] > 0.1) & (p[..., 2] < 0.9)
    flux = f[on].sum() / texel
    moment = (f[on][:, None] * mean_normals(maps["normal"])[on]).sum(0) / texel
    width = 2 * RADIUS * math.sin(math.pi / SIDES)
    true_flux, true_moment = 0.0, np.zeros(3)
    for k in range(SIDES):
        mid = 2 * math.pi * (k + 0.5) / SIDES
        n = np.array([math.cos(mid), math.sin(mid), 0.0])
        cross = max(-(n @ w), 0.0) * width * 0.8 / measure
        true_flux += cross
        true_moment += cross * n
    return flux, moment, true_flux, true_moment


def test_pole_gets_its_cross_section_and_normals_at_every_phase(renderer, monkeypatch):
    """With the texels' coverage (light_maps.RSM_COVERAGE, on): at four phases of the map,
    the pole's flux (0.90-1.01 of its own; without the coverage 0.50-1.01) and the first
    moment of its normals per flux (off the true one by 0.025-0.089; without 0.12-0.31)."""
    scene, settings = pole_scene()
    for shift in (0.0, 0.25, 0.5, 0.75):
        monkeypatch.setattr(light_views, "MAP_SHIFT", (shift, 0.0))
        flux, moment, true_flux, true_moment = pole_flux_and_moment(
            renderer.capture_light_maps(scene, settings), W)
        off = np.linalg.norm(moment / flux - true_moment / true_flux)
        print(f"shift {shift}: flux {flux / true_flux:.3f} of its own, moment off by {off:.3f}")
        assert abs(flux / true_flux - 1.0) < 0.12
        assert off < 0.15
