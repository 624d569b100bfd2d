"""The bounce on a surface with GGX lobes (docs/materials.md "The bounce on a surface with
lobes"): Cycles' one-bounce reference lets only the paths that picked the diffuse closure
bounce, carrying all the closures' evals over the sample-weighted pdfs. The table
(scripts/fit_bounce_share.py) against a Monte Carlo simulation of that estimator, and the
composite (lobes.glsl lobes_bounce) against the table on a plane lit by a wall's bounce."""
import math

import numpy as np
import pytest

from rsm_engine.render import Instance, Light, Material, Scene
from rsm_engine.render.demo_scene import quad
from rsm_engine.render.transforms import light_matrix

from tests.core.helpers import WHITE, fast_settings, pixel_world
from tests.core.test_specular import BASE, EYE, camera, closures, lobe_albedo
from tests.devkit import principled as P

fit = pytest.importorskip("scripts.fit_bounce_share")
SHARE = np.load(fit.TABLES)["bounce_share"]


def share_lookup(roughness, mu, z):
    """(T_d, U) read from the table as lobes.glsl reads it."""
    return np.stack([P.lookup(SHARE[..., c], roughness, mu, z) for c in range(2)], -1)


def lobe_albedo_f1(roughness, mu):
    """The single-scattering albedo of the lobe with F = 1 (the table's own quadrature)."""
    o, _ = fit.vndf_samples(roughness * roughness, mu, 256)
    a2 = roughness ** 4
    lam_v = fit.ggx_lambda(a2, mu)
    g = np.where(o[:, 2] > 0, (1 + lam_v) / (1 + lam_v + fit.ggx_lambda(a2, np.abs(o[:, 2]))),
                 0.0)
    return g.mean()


def simulate(roughness, mu, z, n=400_000, seed=3):
    """Cycles' estimator under a uniform bounce light of radiance 1: pick the lobe with
    probability z (its path ends: glossy bounces 0), else the diffuse closure, and sample
    its cosine; weigh all the closures' evals, (f_d + f_lobe) cos, over the pick-weighted
    sum of pdfs. Returns (T_d, U): the diffuse part per unit diffuse weight, the lobe's part
    per unit of the lobe's albedo (F = 1)."""
    rng = np.random.default_rng(seed)
    a2 = roughness ** 4
    picked = rng.random(n) >= z
    u1, u2 = rng.random(n), rng.random(n)
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    o = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1.0 - u1)], -1)
    h = o + np.array([math.sqrt(1.0 - mu * mu), 0.0, mu])
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    d = a2 / (np.pi * ((1.0 - h[:, 2] ** 2) + a2 * h[:, 2] ** 2) ** 2)
    lam_v, lam_o = fit.ggx_lambda(a2, mu), fit.ggx_lambda(a2, o[:, 2])
    pdf_s = d / (4.0 * mu * (1.0 + lam_v))  # Cycles' visible-normal pdf
    lobe_cos = d / (4.0 * mu * (1.0 + lam_v + lam_o))  # its eval (BSDF x cos), F = 1
    pdf_d = o[:, 2] / np.pi
    weight = picked / ((1.0 - z) * pdf_d + z * pdf_s)
    return (np.mean(weight * pdf_d),
            np.mean(weight * lobe_cos) / lobe_albedo_f1(roughness, mu))


@pytest.mark.parametrize("roughness,mu,z", [(0.3, 0.8, 0.15), (0.5, 0.5, 0.2),
                                            (0.7, 0.9, 0.1), (0.9, 0.3, 0.4)])
def test_table_is_cycles_estimator(roughness, mu, z):
    """The tabulated split = the estimator simulated (Monte Carlo, 400k paths: ~0.2% noise)
    at grid points, and read between them within 1%."""
    got = fit.shares(roughness, mu, np.array([z]))[0]
    want = np.array(simulate(roughness, mu, z))
    np.testing.assert_allclose(got, want, rtol=0.006)
    np.testing.assert_allclose(share_lookup(roughness, mu, z), got, rtol=0.01, atol=0.003)


def wall_scene(material: Material) -> Scene:
    """A floor of `material` under test_specular's camera, lit by a sun only through the
    bounce off a white wall beyond it (a plane does not light itself)."""
    meshes = [quad((-200, -200, 0), (400, 0, 0), (0, 400, 0), "Floor"),
              quad((2.0, -6.0, 0.0), (0, 0, 3.0), (0, 12.0, 0), "Wall")]
    instances = [Instance(0, np.eye(4), (0,), name="Floor"),
                 Instance(1, np.eye(4), (1,), name="Wall")]
    sun = Light("SUN", light_matrix((0, 0, 10), (1.0, 0.0, -0.6)), power=3.0)
    return Scene(camera=camera(), meshes=meshes, instances=instances,
                 materials=[material, WHITE], lights=[sun])


@pytest.mark.parametrize("name,extra", [
    ("dielectric_r05", dict(roughness=0.5, specular_ior_level=0.5)),
    ("dielectric_r02", dict(roughness=0.2, specular_ior_level=0.5)),
    ("half_metal", dict(roughness=0.6, metallic=0.5, specular_ior_level=0.5)),
    ("metal", dict(roughness=0.5, metallic=1.0)),
])
def test_bounce_on_lobes_splits_as_cycles(renderer, name, extra):
    """The Indirect pass on a floor with lobes over the same floor Lambertian (the same
    irradiance): the diffuse weight times T_d plus the lobes' albedo times U, per channel,
    per pixel's view; a metal's is zero (no diffuse closure: no path bounces)."""
    size = (40, 40)
    settings = fast_settings(resolution=size, samples=256)
    lambert = renderer.render(wall_scene(Material("L", base_color=BASE)), settings)
    scene = wall_scene(Material("M", base_color=BASE, **extra))
    res = renderer.render(scene, settings)
    depth = res.passes["Depth"][..., 0]
    xs = np.array([[pixel_world(scene, depth[j, i], i, j, size) for i in range(size[0])]
                   for j in range(size[1])])
    floor = (np.abs(xs[..., 2]) < 1e-3) & (xs[..., 0] < 1.5)
    ref = lambert.passes["Indirect"][..., :3]
    floor &= ref[..., 0] > 0.05 * ref[..., 0].max()
    assert floor.sum() > 300
    got = res.passes["Indirect"][..., :3][floor]
    if extra.get("metallic", 0.0) == 1.0:
        assert np.abs(got).max() < 1e-6
        return
    v = EYE - xs[floor]
    mu = np.clip(v[:, 2] / np.linalg.norm(v, axis=-1), 0.0, 1.0)
    diffuse, lobes = closures(scene.materials[0], mu)
    albedo = lobe_albedo(lobes, mu)
    z = albedo.mean(-1) / (albedo.mean(-1) + diffuse.mean(-1))
    t = share_lookup(extra["roughness"], mu, z)
    want = (diffuse * t[:, :1] + albedo * t[:, 1:]) / np.asarray(BASE) * ref[floor]
    np.testing.assert_allclose(got, want, rtol=0.01, atol=2e-3 * want.max())
    if name == "dielectric_r05":  # the white lobe shows where the base colour is dark
        assert np.median(got[:, 2] / got[:, 0]) > 1.15 * BASE[2] / BASE[0]
