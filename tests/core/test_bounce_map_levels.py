"""The bounce map's levels (light_maps.py, rsm_reduce.frag). A reduced cluster's spread of
normals: the wrapped cosine it emits keeps its members' whole flux and their mean normal's
first moment, flat clusters stay plain clamped cosines, and a thin pole's bounce keeps more
of its light at a coarser bounce map (docs/design.md, "The normals' spread"). The mid level
(the study switch light_maps.NEAR_SHARE) estimates the same light."""
import math

import numpy as np
import pytest

from rsm_engine.render import Camera, Mesh
from rsm_engine.render import light_maps, light_views, off_plane
from rsm_engine.render.transforms import look_at, perspective

from tests.core.helpers import (fast_settings, mean_normals, plane_scene, quad, sun,
                                top_camera)


def cylinder(radius, height, sides=48) -> Mesh:
    """A smooth-shaded open cylinder standing on z = 0."""
    a = 2 * np.pi * (np.arange(sides) + 0.5) / sides
    ring = np.stack([np.cos(a), np.sin(a), np.zeros(sides)], 1)
    positions = np.concatenate([ring * radius, ring * radius + [0, 0, height]])
    i = np.arange(sides)
    j = (i + 1) % sides
    tris = np.concatenate([np.stack([i, j, j + sides], 1), np.stack([i, j + sides, i + sides], 1)])
    return Mesh("Pole", positions, np.concatenate([ring, ring]), tris, np.zeros(len(tris)))


def pole_scene():
    """A 4 cm pole, 1 m tall, on a 4 m floor under a sun 15 degrees high."""
    elevation = math.radians(15)
    light = sun(direction=(-math.cos(elevation), 0.0, -math.sin(elevation)))
    return plane_scene(light, size=4.0, camera=top_camera(half_width=0.5),
                       extra=[(cylinder(0.02, 1.0), np.eye(4))])


def mean_length(a):
    return (1 + 1.5 * a - 0.5 * a**3) / (1 + a) ** 2


def sphere_directions(n=20000):
    """Fibonacci points on the unit sphere (equal areas 4 pi / n)."""
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = math.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], 1)


def test_spread_keeps_flux_and_first_moment_of_the_members(renderer):
    scene = pole_scene()
    fine = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=512,
                                                            bounce_map_size=512))
    coarse = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=512,
                                                              bounce_map_size=256))
    weight = fine["flux"][..., :3].astype(np.float64).sum(-1)
    # the fine map's mean normals (a texel over two facets codes its spread: its coverage)
    normals = mean_normals(fine["normal"]) * weight[..., None]
    members = normals.reshape(256, 2, 256, 2, 3).sum((1, 3))
    weights = weight.reshape(256, 2, 256, 2).sum((1, 3))
    # clusters of one layer: those of several (the pole's edge and the floor behind it, at
    # the rolled map's phases) take one layer's shape, not all members' mean
    positions = (fine["position"][..., :3].astype(np.float64) * weight[..., None]).reshape(
        256, 2, 256, 2, 3).sum((1, 3))
    mean_p = positions / np.maximum(weights, 1e-30)[..., None]
    one_layer = np.linalg.norm(coarse["position"][..., :3] - mean_p, axis=-1) < 1e-4
    lit = (weights > 0) & one_layer
    mean = members[lit] / weights[lit][:, None]  # the members' flux-weighted mean normal
    stored = coarse["normal"][lit].astype(np.float64)
    n, w = stored[:, :3], stored[:, 3]
    plain = w == 1.0
    scale = np.linalg.norm(n, axis=1)
    a = 1 / np.sqrt(scale) - 1
    spread = ~plain & (np.abs(w - 1 - a * scale) < 1e-5)  # wrapped all the way (no guard)
    assert spread.sum() > 20, "the pole's clusters spread their normals"
    assert plain.sum() > 1000  # the floor
    assert np.abs(n[plain] - mean[plain]).max() < 1e-4
    decoded = n[spread] / scale[spread, None] * mean_length(a[spread])[:, None]
    assert np.abs(decoded - mean[spread]).max() < 2e-3
    # within the wrap's range (a <= 1 reaches L = 1/2); the pole's foot, floor and pole in
    # one layer at the rolled map's phases, reaches 0.70
    assert 0.5 < np.linalg.norm(mean[spread], axis=1).min()
    # What the stored form emits, max(n.w + (w - 1), 0) over the sphere: the whole flux
    # (pi, the clamped cosine's integral) and the members' first moment 2 pi / 3 m.
    d = sphere_directions()
    for k in np.flatnonzero(spread)[:: max(1, spread.sum() // 8)]:
        g = np.maximum(d @ n[k] + (w[k] - 1), 0) * (4 * math.pi / len(d))
        assert g.sum() == pytest.approx(math.pi, rel=2e-3)
        assert np.abs(g @ d - 2 * math.pi / 3 * mean[k]).max() < 4e-3


def test_thin_pole_keeps_more_of_its_bounce_on_a_coarser_map(renderer, monkeypatch):
    """The floor's bounce from the pole at bounce map 512 (reduced from the light's 1024)
    against the light's own 1024 map. Before clusters of several layers took one layer's
    shape (rsm_reduce.frag LAYERS) 0.806 with the spread and 0.783 with the plain mean
    normal (the pole's edge clusters floated between it and the floor far behind); now
    1.13 and 1.05: the layer with most of the flux takes all of it, and at this pole's
    edges that is more often the pole (the fidelity scenes' means: docs/fidelity.md).
    The uniform global set's premise: the global samples off the dominant plane read the
    bounce map itself (off_plane.ENABLED, pinned off here)."""
    monkeypatch.setattr(off_plane, "ENABLED", False)
    scene = pole_scene()

    def bounce(size):
        settings = fast_settings(samples=1024, shadow_map_size=1024, bounce_map_size=size)
        return renderer.render(scene, settings).passes["Indirect"][..., 0].mean()

    spread = bounce(512) / bounce(1024)
    monkeypatch.setattr(light_maps, "NORMAL_SPREAD", ())
    plain = bounce(512) / bounce(1024)
    assert 0.95 < spread < 1.2
    assert spread > plain + 0.03


def total_flux(maps) -> np.ndarray:
    """The bounce map's flux per texel: the first layer's, which holds the cluster's whole
    flux (light_maps.BOTH_LAYERS), or both summed where each holds its own (the study
    light_maps.OTHER_EACH_SAMPLE)."""
    flux = maps["flux"][..., :3].astype(np.float64)
    each = "other_flux" in maps and light_maps.OTHER_EACH_SAMPLE
    return flux + maps["other_flux"][..., :3] if each else flux


def test_no_cluster_floats_between_layers(renderer):
    """A cluster of the pole's edge and the floor far behind it (seen by the sun at 15
    degrees) takes one layer's shape (with light_maps.BOTH_LAYERS the bounce map keeps the
    other as its second): every lit reduced texel of each lies within two sizes of one
    of its lit members, but for a few of three layers (the mean between the layers floated
    in the air: 252 clusters here before, 3 then), and the flux is kept exactly."""
    scene = pole_scene()
    fine = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=1024,
                                                            bounce_map_size=1024))
    coarse = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=1024,
                                                              bounce_map_size=512))

    def members(a):
        return a.astype(np.float64).reshape(512, 2, 512, 2, -1).transpose(0, 2, 1, 3, 4)

    pos, nrm, flux = members(fine["position"]), members(fine["normal"]), members(fine["flux"])
    np.testing.assert_allclose(total_flux(coarse).sum((0, 1)),
                               flux[..., :3].sum((0, 1, 2, 3)), rtol=1e-5)
    size = np.sqrt(np.maximum(pos[..., 3], 1e-30))
    member_lit = (nrm[..., 3] > 0) & (flux[..., :3].sum(-1) > 0)
    for layer in ("", "other_") if "other_flux" in coarse else ("",):  # BOTH_LAYERS: each
        lit = coarse[layer + "flux"][..., :3].sum(-1) > 0
        p = coarse[layer + "position"][..., :3].astype(np.float64)
        distance = np.linalg.norm(p[:, :, None, None, :] - pos[..., :3], axis=-1)
        floating = lit & ~((distance <= 2 * size) & member_lit).any((2, 3))
        assert lit.sum() > (1000 if layer == "" else 10), layer
        assert floating.sum() < 10, f"{floating.sum()} clusters float between layers"


def sunlit_corner():
    """A 4 m floor and a 2 m wall at x = 0 facing +x, both lit by a sun 45 degrees high,
    seen from (3, 0, 1): flat emitters, whose bounce does not depend on the map's size."""
    elevation = math.radians(45)
    light = sun(direction=(-math.cos(elevation), 0.3, -math.sin(elevation)))
    wall = quad((0, -2, 0), (0, 4, 0), (0, 0, 2), "Wall")
    camera = Camera(look_at((3.0, 0.0, 1.0), (0.0, 0.0, 0.6)),
                    perspective(math.tan(math.radians(35)), 0.1, 50.0), 0.1, 50.0)
    return plane_scene(light, size=4.0, camera=camera, extra=[(wall, np.eye(4))])


def test_far_local_samples_from_the_mid_level_estimate_the_same_light(renderer, monkeypatch):
    """With NEAR_SHARE < 1 the local samples beyond the near field read a map half as fine,
    with the same density: the bounce between a sunlit floor and wall stays the same (and
    changes: those samples do read another map)."""
    scene = sunlit_corner()
    settings = fast_settings(samples=1024, shadow_map_size=1024, bounce_map_size=1024)
    bounce = {}
    for share in (1.0, 0.5, 0.25):
        monkeypatch.setattr(light_maps, "NEAR_SHARE", share)
        bounce[share] = renderer.render(scene, settings).passes["Indirect"][..., 0]
    for share in (0.5, 0.25):
        assert bounce[share].mean() == pytest.approx(bounce[1.0].mean(), rel=0.01), share
        assert np.abs(bounce[share] - bounce[1.0]).max() > 0


def test_global_level_keeps_a_thin_poles_flux_by_chance(renderer, monkeypatch):
    """A 6 cm pole on a 22 m floor (light texels 2.2 cm wide at 1024, as shadow shapes'):
    at the global level (128, a cluster 17 cm wide) the pole shares every cluster with the
    floor far behind it and has less of its flux, so the layer with most of the flux (the
    floor) takes it all and the pole keeps none: its light on the floor around it lost
    from the global samples' share (the rolled map's 5% in docs/design.md). With
    light_maps.LAYER_CHANCE each such cluster takes a layer with the chance of its share
    of the flux: the pole keeps its flux on average; the total is exact either way."""
    elevation = math.radians(15)
    scene = plane_scene(sun(direction=(-math.cos(elevation), 0.0, -math.sin(elevation))),
                        size=22.0, camera=top_camera(half_width=1.0),
                        extra=[(cylinder(0.03, 1.0), np.eye(4))])
    monkeypatch.setattr(light_views, "MAP_ROLL", 0.1)

    def on_pole(maps, level):
        flux = maps[level + "flux"][..., :3].astype(np.float64).sum(-1)
        p = maps[level + "position"][..., :3].astype(np.float64)
        kept = flux[(np.hypot(p[..., 0], p[..., 1]) < 0.05) & (p[..., 2] > 0.05)].sum()
        return kept + (on_pole(maps, "other_") if level == "" and "other_flux" in maps else 0)

    own = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=1024,
                                                           bounce_map_size=1024))
    share = {}
    for chance in ((), ("rsm_global",)):
        monkeypatch.setattr(light_maps, "LAYER_CHANCE", chance)
        maps = renderer.capture_light_maps(scene, fast_settings(shadow_map_size=1024,
                                                                bounce_map_size=512))
        np.testing.assert_allclose(maps["far_flux"][..., :3].astype(np.float64).sum(),
                                   own["flux"][..., :3].astype(np.float64).sum(), rtol=1e-4)
        share[chance] = on_pole(maps, "far_") / on_pole(own, "")
        assert on_pole(maps, "") / on_pole(own, "") > 0.95  # the bounce map keeps it
    assert share[()] < 0.05
    assert 0.6 < share[("rsm_global",)] < 1.5  # 20-odd clusters, each a coin (1.20 here)
