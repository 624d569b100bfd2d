"""Principled, Glossy and Mix Shader materials through the full core (Renderer.render) on a
plane, pixel by pixel against the numpy model of Cycles (tests/devkit/principled.py, held to
Cycles by tests/fidelity/test_principled_vs_cycles.py; tests/devkit/ltc.py for polygon
lights): the G-buffer's lobes, direct.frag's evals, Cycles' light passes, the world's
glossy light and the RSM's diffuse albedo."""
import math

import numpy as np
import pytest

from rsm_engine.render import Camera, Light, Material
from rsm_engine.render.transforms import light_matrix, look_at, perspective

from tests.core.helpers import fast_settings, pixel_world, plane_scene
from tests.devkit import ltc as L
from tests.devkit import principled as P

SIZE = (48, 48)
EYE = np.array([-2.4, 0.0, 1.6])
LIGHT = np.array([0.6, 0.0, 1.5])
POWER = 300.0
BASE = (0.8, 0.35, 0.1)
TABLES = P.BrdfTables.load()

MATERIALS = {
    "dielectric_r03": dict(roughness=0.3, specular_ior_level=0.5),
    "tinted_level": dict(roughness=0.5, ior=1.45, specular_ior_level=0.7,
                         specular_tint=(1.0, 0.8, 0.6)),
    "metal_tint": dict(base_color=(0.95, 0.65, 0.3), roughness=0.4, metallic=1.0,
                       specular_tint=(0.7, 0.9, 1.0)),
    "half_metal": dict(roughness=0.35, metallic=0.5, specular_ior_level=0.5),
    "coat": dict(roughness=0.3, specular_ior_level=0.5, coat_weight=1.0, coat_roughness=0.1),
    "single_scatter": dict(roughness=0.6, specular_ior_level=0.5, multiscatter=False),
    "glossy_mix": dict(base_color=(0.56, 0.245, 0.07), glossy_color=(0.9, 0.6, 0.3),
                       glossy_weight=0.3, roughness=0.3),
}


def camera() -> Camera:
    view = look_at(EYE, (0.3, 0.0, 0.0))
    return Camera(view, perspective(math.tan(math.radians(25)), 0.1, 100.0), 0.1, 100.0)


def render(renderer, light, material, world=(0.0, 0.0, 0.0), size=SIZE):
    """The passes, and the world position of each pixel (the plane reaches past the frame's
    top edge)."""
    scene = plane_scene(light, size=400.0, camera=camera(), materials=(material,))
    scene.world.color = world
    res = renderer.render(scene, fast_settings(resolution=size, indirect_strength=0.0))
    depth = res.passes["Depth"][..., 0]
    assert depth.max() < 1e9, "every pixel sees the plane"
    xs = np.array([[pixel_world(scene, depth[j, i], i, j, size) for i in range(size[0])]
                   for j in range(size[1])])
    return res, xs


def closures(material: Material, mu):
    """(diffuse weight, [Lobe]) of a core Material seen at cos(n, v) = mu (numpy)."""
    if material.glossy_weight > 0.0:
        lobe = P.glossy_lobes(material.glossy_color, material.roughness, mu, TABLES,
                              material.multiscatter)
        lobe.weight = lobe.weight * material.glossy_weight
        return np.broadcast_to(np.asarray(material.base_color), mu.shape + (3,)), [lobe]
    fields = {k: getattr(material, k) for k in ("base_color", "metallic", "roughness", "ior",
                                                "specular_ior_level", "specular_tint",
                                                "coat_weight", "coat_roughness", "coat_ior",
                                                "coat_tint", "multiscatter")}
    return P.principled_lobes(P.Principled(**fields), mu, TABLES)


def model_point(material, xs, light_pos, intensity):
    """(diffuse, glossy) radiance per pixel under a point light of intensity I (W/sr)."""
    n = np.array([0.0, 0.0, 1.0])
    v = EYE - xs
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    to_light = light_pos - xs
    d2 = np.sum(to_light ** 2, axis=-1)
    l = to_light / np.sqrt(d2)[..., None]
    diffuse, lobes = closures(material, v[..., 2])
    d, g = P.eval_lobes(diffuse, lobes, np.broadcast_to(n, xs.shape), v, l)
    return d * (intensity / d2)[..., None], g * (intensity / d2)[..., None]


def spot():
    return Light("SPOT", light_matrix(LIGHT, (0, 0, -1)), power=POWER,
                 spot_size=math.pi, spot_blend=0.0, cast_shadow=False)


def lobe_albedo(lobes, mu):
    """The lobes' albedo as Cycles' layering estimates it (Glossy Color): weight x E x the
    lobe's mean Fresnel."""
    total = np.zeros(mu.shape + (3,))
    for lobe in lobes:
        r = math.sqrt(lobe.alpha)
        e = P.lookup(TABLES.ggx_e, r, mu)[..., None]
        if lobe.fresnel == "none":
            f = 1.0
        elif lobe.fresnel == "f82":
            t = np.sqrt(1.0 - mu)
            s5 = P.lookup(TABLES.ltc_amp[..., 1], r, t)[..., None]
            s6 = P.lookup(TABLES.ltc_amp[..., 2], r, t)[..., None]
            f = lobe.f0 + (1.0 - lobe.f0) * s5 - lobe.b * s6
        else:
            f0 = lobe.f0 if lobe.fresnel == "schlick_ior" else P.f0_from_ior(lobe.eta)
            f = f0 + (1.0 - f0) * P.lookup(TABLES.ior_s, r, mu, P.ior_z(lobe.eta))[..., None]
        total = total + lobe.weight * e * f
    return total


@pytest.mark.parametrize("name", sorted(MATERIALS))
def test_point_light_specular_matches_model(renderer, name):
    material = Material(name, **{"base_color": BASE, **MATERIALS[name]})
    res, xs = render(renderer, spot(), material)
    d, g = model_point(material, xs, LIGHT, POWER / (4 * math.pi))
    want = d + g
    got = res.passes["Direct"]
    assert g.max() > 0.05 * d.max()  # the glossy light is in the frame
    # half-float lobes: 1e-3 relative; float32 highlights
    np.testing.assert_allclose(got, want, rtol=4e-3, atol=2e-3 * want.max())
    # Cycles' light passes: Diffuse/Glossy Direct are the light divided by their colour
    diffuse_w, lobes = closures(material, (EYE - xs)[..., 2] / np.linalg.norm(EYE - xs, axis=-1))
    np.testing.assert_allclose(res.passes["Diffuse Color"], diffuse_w, rtol=2e-3, atol=1e-4)
    glossy_color = lobe_albedo(lobes, (EYE - xs)[..., 2] / np.linalg.norm(EYE - xs, axis=-1))
    np.testing.assert_allclose(res.passes["Glossy Color"], glossy_color, rtol=3e-3, atol=1e-4)
    split = (res.passes["Diffuse Direct"] * res.passes["Diffuse Color"]
             + res.passes["Glossy Direct"] * res.passes["Glossy Color"])
    np.testing.assert_allclose(split, got, rtol=1e-4, atol=1e-5 * got.max())
    np.testing.assert_allclose(res.passes["Glossy Direct"] * res.passes["Glossy Color"], g,
                               rtol=4e-3, atol=2e-3 * want.max())


def test_world_light_is_reflected_by_the_lobes(renderer):
    """A uniform world lights the diffuse by its weight and the lobes by their albedo, and
    Cycles' light passes count it as direct light."""
    material = Material("M", base_color=BASE, roughness=0.4, specular_ior_level=0.5)
    world = (0.2, 0.3, 0.4)
    res, xs = render(renderer, spot(), material, world=world)
    mu = (EYE - xs)[..., 2] / np.linalg.norm(EYE - xs, axis=-1)
    diffuse_w, lobes = closures(material, mu)
    ambient = np.asarray(world) * (diffuse_w + lobe_albedo(lobes, mu))
    np.testing.assert_allclose(res.passes["Combined"][..., :3] - res.passes["Direct"],
                               ambient, rtol=3e-3, atol=1e-4)
    split = (res.passes["Diffuse Direct"] * res.passes["Diffuse Color"]
             + res.passes["Glossy Direct"] * res.passes["Glossy Color"])
    # (Combined takes the lobes' albedo from the material table, the passes their own)
    np.testing.assert_allclose(split, res.passes["Combined"][..., :3], rtol=1e-3, atol=1e-5)


def test_white_furnace(renderer):
    """Under a white world a white dielectric reflects about 1 (diffuse + specular), as the
    layering Cycles does keeps energy; a white metal with Multiscatter GGX exactly 1."""
    for metallic, lo, hi in ((0.0, 0.96, 1.03), (1.0, 0.985, 1.015)):
        material = Material("W", base_color=(1.0, 1.0, 1.0), roughness=0.5,
                            metallic=metallic, specular_ior_level=0.5)
        res, _ = render(renderer, spot(), material, world=(1.0, 1.0, 1.0))
        ambient = res.passes["Combined"][..., :3] - res.passes["Direct"]
        assert lo < ambient.min() and ambient.max() < hi, (metallic, ambient.min(),
                                                           ambient.max())


def polygon_model(material, xs, points_of, radiance):
    """Radiance per pixel of a polygon light (points_of(x): its vertices relative to x):
    the diffuse form factor and each lobe's corrected LTC integral times its Fresnel where
    it meets the light (as scripts/spheres_vs_cycles.py traces it)."""
    n = np.array([0.0, 0.0, 1.0])
    out = np.zeros(xs.shape)
    for j in range(xs.shape[0]):
        for i in range(xs.shape[1]):
            v = EYE - xs[j, i]
            v /= np.linalg.norm(v)
            pts = points_of(xs[j, i])
            diffuse, lobes = closures(material, np.asarray(v[2]))
            total = diffuse * L.diffuse_polygon(n, pts)
            for lobe in lobes:
                r = math.sqrt(lobe.alpha)
                h = L.lobe_direction(TABLES, r, n, v, pts) + v
                h /= np.linalg.norm(h)
                total = total + lobe.weight * lobe.fresnel_at(np.dot(h, v)) \
                    * L.lobe_polygon_sampled(TABLES, r, n, v, pts)
            out[j, i] = radiance * total
    return out


def test_area_light_specular_matches_ltc_model(renderer):
    """A 1 m square area light 1.5 m up: the diffuse form factor and the LTC lobe."""
    material = Material("M", base_color=BASE, roughness=0.35, specular_ior_level=0.5)
    m = np.eye(4)
    m[:3, 3] = LIGHT
    light = Light("AREA", m, power=POWER, size=(1.0, 1.0), cast_shadow=False)
    res, xs = render(renderer, light, material, size=(24, 24))
    u, v = np.array([0.5, 0.0, 0.0]), np.array([0.0, 0.5, 0.0])
    want = polygon_model(material, xs, lambda x: L.quad(LIGHT - x, u, v), POWER / math.pi)
    got = res.passes["Direct"]
    np.testing.assert_allclose(got, want, rtol=0.01, atol=2e-3 * want.max())


def test_sized_spot_specular_matches_ltc_model(renderer):
    """A spot of radius 0.2 m: a disc facing the receiver, its octagon under the LTC."""
    material = Material("M", base_color=(0.95, 0.65, 0.3), roughness=0.3, metallic=1.0)
    r = 0.2
    light = Light("SPOT", light_matrix(LIGHT, (0, 0, -1)), power=POWER, spot_size=math.pi,
                  spot_blend=0.0, radius=r, cast_shadow=False)
    res, xs = render(renderer, light, material, size=(24, 24))

    def disc(x):
        rel = LIGHT - x
        return L.disk_polygon(rel, -rel, r, 8)
    want = polygon_model(material, xs, disc, POWER / (4 * math.pi) / (math.pi * r * r))
    got = res.passes["Direct"]
    np.testing.assert_allclose(got, want, rtol=0.01, atol=2e-3 * want.max())


def test_rsm_stores_the_diffuse_weight_a_bounce_arrives_at(renderer):
    """The bounce's albedo: at a point a diffuse ray reached, Cycles without Reflective
    Caustics (the references) builds no specular or coat lobe, so a dielectric's diffuse
    keeps its whole base colour; the metal's share and the coat's tint (at cos(n, v) = 0.5)
    still take theirs; a Mix Shader's diffuse share is its base colour."""
    from tests.core.helpers import sun
    tint, coat_ior = np.array([0.5, 0.8, 1.0]), 1.5
    flux = {}
    for name, material in (
            ("lambert", Material("L", base_color=BASE)),
            ("dielectric", Material("D", base_color=BASE, roughness=0.3,
                                    specular_ior_level=0.5)),
            ("half_metal", Material("H", base_color=BASE, roughness=0.3, metallic=0.5,
                                    specular_ior_level=0.5)),
            ("coat", Material("C", base_color=BASE, roughness=0.3, specular_ior_level=0.5,
                              coat_weight=1.0, coat_ior=coat_ior, coat_tint=tuple(tint))),
            ("metal", Material("M", base_color=BASE, metallic=1.0)),
            ("mix", Material("X", base_color=BASE, glossy_weight=0.4))):
        scene = plane_scene(sun(), materials=(material,))
        maps = renderer.capture_light_maps(scene, fast_settings(), 0)
        covered = maps["normal"][..., 3] > 0
        flux[name] = maps["flux"][covered][:, :3].mean(axis=0)
    np.testing.assert_allclose(flux["dielectric"], flux["lambert"], rtol=2e-3)
    np.testing.assert_allclose(flux["half_metal"], 0.5 * flux["lambert"], rtol=2e-3)
    cos_t = math.sqrt(1.0 - 0.75 / coat_ior ** 2)  # refracted into the coat at cos 0.5
    np.testing.assert_allclose(flux["coat"], tint ** (1.0 / cos_t) * flux["lambert"],
                               rtol=2e-3)
    assert np.all(flux["metal"] == 0.0)
    np.testing.assert_allclose(flux["mix"], flux["lambert"], rtol=1e-5)


def test_material_table_matches_closures_set_up_per_pixel(renderer, monkeypatch):
    """The material table (the closures of plain values by view, interpolated) against
    Cycles' closures set up at every pixel (gbuffer.frag's PIXEL_CLOSURES, the path for
    inputs that vary over a surface): the same frame within half floats' precision."""
    from rsm_engine.render.frame import Frame
    material = Material("M", base_color=(0.9, 0.6, 0.3), roughness=0.3, metallic=0.6,
                        specular_ior_level=0.6, specular_tint=(0.8, 0.9, 1.0), coat_weight=0.4)
    table, _ = render(renderer, spot(), material, world=(0.1, 0.1, 0.1))
    define = Frame.material_define
    monkeypatch.setattr(Frame, "material_define",
                        lambda self: {**define(self), "PIXEL_CLOSURES": 1})
    pixel, _ = render(renderer, spot(), material, world=(0.1, 0.1, 0.1))
    for name in ("Combined", "Direct", "Diffuse Color", "Glossy Color"):
        np.testing.assert_allclose(table.passes[name], pixel.passes[name], rtol=2e-3,
                                   atol=1e-4 * pixel.passes[name].max())


def test_nothing_drawn_with_a_specular_material(renderer):
    """A scene whose only mesh has no faces left (the bridge drops faces with NaN vertices)
    and a glossy material: the world's frame, not a crash."""
    scene = plane_scene(spot(), materials=(Material("Glossy", roughness=0.3,
                                                    specular_ior_level=0.5),))
    mesh = scene.meshes[0]
    mesh.indices = np.zeros((0, 3), np.uint32)
    mesh.material_indices = np.zeros(0, np.uint32)
    scene.world.color = (0.1, 0.2, 0.3)
    res = renderer.render(scene, fast_settings(resolution=(16, 16)))
    np.testing.assert_allclose(res.passes["Combined"][..., :3], np.broadcast_to(
        (0.1, 0.2, 0.3), (16, 16, 3)), rtol=1e-6)


def test_the_films_edge_samples_are_shaded_with_the_material(renderer):
    """A metal half-plane under a sun, seen from above through an orthographic camera, is
    one uniform glossy radiance L: with the film's samples at its silhouette (shaded by
    direct.frag's shade(), lobes and all) Combined / L is the window's filtered edge, as an
    emitter's is (test_film.py); Glossy Direct, divided by a Glossy Color filtered alike,
    stays L's own value across the edge."""
    from rsm_engine.render import Instance, Scene, Settings, World
    from tests.core.helpers import quad, sun, top_camera
    from tests.core.test_film import N, edge_errors, filtered_half_plane
    angle, shift = 0.13, 0.21
    c, s = math.cos(angle), math.sin(angle)
    across, along = np.array([c, -s, 0.0]), np.array([s, c, 0.0])
    origin = -5.0 * along + across * shift * 4.0 / N
    metal = Material("Metal", (0.9, 0.6, 0.3), roughness=0.4, metallic=1.0)
    scene = Scene(camera=top_camera(half_width=2.0),
                  meshes=[quad(tuple(origin), tuple(-10.0 * across), tuple(10.0 * along))],
                  instances=[Instance(0, np.eye(4), (0,))], materials=[metal],
                  lights=[sun(direction=(0.3, 0.1, -1.0), cast_shadow=False)],
                  world=World((0.0, 0.0, 0.0)))
    passes = ["Combined", "Glossy Direct", "Glossy Color", "Diffuse Color"]
    settings = fast_settings(resolution=(N, N), indirect_strength=0.0, passes=passes,
                             film_samples=Settings().film_samples)
    res = renderer.render(scene, settings).passes
    expected = filtered_half_plane(angle, shift)
    inside = expected > 1 - 1e-3
    combined = res["Combined"][..., 0]
    lit = float(np.median(combined[inside]))
    assert lit > 0.05 and res["Diffuse Color"].max() == 0.0  # all of it glossy
    rms, worst, band = edge_errors(combined / lit, expected)
    assert rms <= 0.035 and worst <= 0.16, (rms, worst)
    glossy = res["Glossy Direct"][..., 0]
    covered = band & (expected > 0.2)
    np.testing.assert_allclose(glossy[covered], float(np.median(glossy[inside])), rtol=0.02)


def test_film_samples_of_a_glossy_scene_through_an_extreme_clip_range(renderer):
    """Clip Start 1e-5 m, End 1e6 m, the projection rounded to float32 as Blender hands it
    in: the film's camera rays stay finite (the far plane's w is 0 there), and so does
    the light of the glossy samples at the edges."""
    from rsm_engine.render import Settings
    from rsm_engine.render.transforms import look_at, object_matrix
    from tests.core.helpers import box, point
    projection = perspective(0.5, 1e-5, 1e6).astype(np.float32).astype(np.float64)
    cam = Camera(look_at((3, -3, 2), (0, 0, 0.5)), projection, 1e-5, 1e6)
    scene = plane_scene(point((1, 1, 3)), size=6.0, camera=cam,
                        materials=(Material("Glossy", specular_ior_level=0.5),),
                        extra=[(box((1, 1, 1), "Box"), object_matrix((0, 0, 0.5)))])
    res = renderer.render(scene, fast_settings(resolution=(32, 24),
                                               film_samples=Settings().film_samples))
    combined = res.passes["Combined"]
    assert np.isfinite(combined).all() and combined[..., :3].max() > 0.01
