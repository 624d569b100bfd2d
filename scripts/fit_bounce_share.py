#!/usr/bin/env python3
"""Compute the `bounce_share` table of shaders/brdf_tables.npz: how Cycles' one-bounce
reference splits a diffuse bounce that arrives at a surface with GGX lobes (docs/materials.md
"The bounce on a surface with lobes"). numpy only; about 20 s here.

Cycles picks one closure at the camera's hit with probability sample_weight / sum (the
diffuse's: the mean of its weight; a lobe's: the mean of its estimated albedo times its
multiple-scattering darkening), samples a direction from it, and evaluates ALL closures
there over the sum of the sample-weighted pdfs. With glossy bounces 0 only the diffuse-picked
paths go on to gather the bounce, so the light they bring back is

    integral of  w(o) (f_diffuse(o) + f_lobe(o)) cos L(o) do,
    w(o) = pdf_d(o) / (pdf_d(o) + k pdf_s(o)),   k = P(lobe) / P(diffuse),

pdf_d = cos / pi, pdf_s Cycles' visible-normal pdf D G1(v) / (4 cos_nv). For a bounce light
taken as uniform over the hemisphere (irradiance E, L = E / pi) this is
    E / pi * (diffuse weight * T_d + lobe albedo * U),
    T_d = integral of w cos / pi  = 1 - k E_s[pdf_d / (pdf_d + k pdf_s)],
    U   = integral of w f_lobe cos / integral of f_lobe cos  = E_s[w G2 / G1] / E_s[G2 / G1],
E_s the mean over the lobe's visible-normal samples (where the lobe's shape is), its Fresnel
taken as constant over the lobe (the albedo carries its mean). Grid: roughness i / 15,
cos(n, v) j / 15 (at least 0.01), z = k / (1 + k) = the lobe's share of the sampling l / 15;
stored as (z, mu, roughness, 2) = (T_d, U).

    .venv/bin/python scripts/fit_bounce_share.py          # adds/replaces it in the .npz
    .venv/bin/python scripts/fit_bounce_share.py --check  # prints it against a finer grid
    .venv/bin/python scripts/fit_bounce_share.py --floor  # the uniform-light form against
        # the exact split under a floor's light, over a sphere (docs/materials.md)
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TABLES = ROOT / "shaders" / "brdf_tables.npz"
SIZE = 16


def ggx_lambda(alpha2, cos_n):
    tan2 = np.maximum(1.0 / np.maximum(cos_n, 1e-12) ** 2 - 1.0, 0.0)
    return 0.5 * (np.sqrt(1.0 + alpha2 * tan2) - 1.0)


def vndf_samples(alpha, mu, n):
    """Outgoing directions o (k, 3) from Heitz 2018's visible-normal sampling of a view
    at cos mu (in the xz-plane) on an n x n midpoint grid, their half vectors h."""
    u1, u2 = np.meshgrid((np.arange(n) + 0.5) / n, (np.arange(n) + 0.5) / n, indexing="ij")
    u1, u2 = u1.ravel(), u2.ravel()
    v = np.array([np.sqrt(1.0 - mu * mu), 0.0, mu])
    vh = np.array([alpha * v[0], 0.0, v[2]])
    vh /= np.linalg.norm(vh)
    t1 = np.array([0.0, 1.0, 0.0]) if vh[0] > 0 else np.array([1.0, 0.0, 0.0])
    t2 = np.cross(vh, t1)
    r, phi = np.sqrt(u1), 2.0 * np.pi * u2
    a, b = r * np.cos(phi), r * np.sin(phi)
    s = 0.5 * (1.0 + vh[2])
    b = (1.0 - s) * np.sqrt(np.maximum(1.0 - a * a, 0.0)) + s * b
    nh = (a[:, None] * t1 + b[:, None] * t2
          + np.sqrt(np.maximum(1.0 - a * a - b * b, 0.0))[:, None] * vh)
    h = np.stack([alpha * nh[:, 0], alpha * nh[:, 1], np.maximum(nh[:, 2], 1e-12)], -1)
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    o = 2.0 * (h @ v)[:, None] * h - v
    return o, h


def shares(roughness, mu, z, n=256):
    """(T_d, U) for one roughness and view over the z values (array)."""
    z = np.asarray(z, np.float64)
    out = np.zeros(z.shape + (2,))
    alpha = roughness * roughness
    if alpha * alpha <= 2e-10:  # a mirror: Cycles cannot evaluate it, its pdf never meets
        out[..., 0] = np.where(z < 1.0, 1.0, 0.0)  # a diffuse sample's direction
        return out
    alpha2 = alpha * alpha
    o, h = vndf_samples(alpha, mu, n)
    cos_o, cos_h = o[:, 2], h[:, 2]
    up = cos_o > 0.0
    d = alpha2 / (np.pi * ((1.0 - cos_h ** 2) + alpha2 * cos_h ** 2) ** 2)
    lam_v = ggx_lambda(alpha2, mu)
    pdf_s = d / (4.0 * mu * (1.0 + lam_v))
    pdf_d = np.where(up, cos_o, 0.0) / np.pi
    g_ratio = np.where(up, (1.0 + lam_v) / (1.0 + lam_v + ggx_lambda(alpha2, np.abs(cos_o))), 0.0)
    e = g_ratio.mean()
    for i, zi in enumerate(z):
        if zi >= 1.0:
            continue  # no diffuse closure: no path bounces
        k = zi / (1.0 - zi)
        w = np.where(up, pdf_d / np.maximum(pdf_d + k * pdf_s, 1e-300), 0.0)
        out[i, 0] = 1.0 - k * w.mean()
        out[i, 1] = (w * g_ratio).mean() / e if e > 0 else 0.0
    return out


def table(size=SIZE, n=256):
    grid = np.arange(size) / (size - 1)
    t = np.zeros((size, size, size, 2))
    for i, r in enumerate(grid):
        for j, mu in enumerate(grid):
            t[:, j, i] = shares(r, max(mu, 0.01), grid, n)
    return t


def split_under(roughness, n, v, z, radiance, nn=256):
    """The exact split for a bounce light of `radiance(world directions)` at a point of
    normal n seen from v (world): (E / pi, the diffuse part, the lobe's part / its albedo)."""
    alpha = roughness * roughness
    a2 = alpha * alpha
    mu = float(n @ v)
    t = v - n * mu
    t /= np.linalg.norm(t)
    to_world = np.stack([t, np.cross(n, t), n])  # rows: the local frame's axes
    o, h = vndf_samples(alpha, mu, nn)
    up = o[:, 2] > 0
    d = a2 / (np.pi * ((1 - h[:, 2] ** 2) + a2 * h[:, 2] ** 2) ** 2)
    lam_v = ggx_lambda(a2, mu)
    pdf_s = d / (4 * mu * (1 + lam_v))
    pdf_d = np.where(up, o[:, 2], 0) / np.pi
    g = np.where(up, (1 + lam_v) / (1 + lam_v + ggx_lambda(a2, np.abs(o[:, 2]))), 0)
    k = z / (1 - z)
    w = np.where(up, pdf_d / np.maximum(pdf_d + k * pdf_s, 1e-300), 0)
    lit = radiance(o @ to_world)
    u1, u2 = np.meshgrid((np.arange(nn) + .5) / nn, (np.arange(nn) + .5) / nn, indexing="ij")
    r, phi = np.sqrt(u1.ravel()), 2 * np.pi * u2.ravel()
    cosine = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - r * r)], -1)
    e = radiance(cosine @ to_world).mean()
    return e, e - k * (lit * w).mean(), (lit * w * g).mean() / g.mean()


def floor_check(z=0.15):
    """Points over a 0.3 m sphere on a floor, seen from spheres_area's camera, lit by the
    floor alone (L = 1 below the horizon): exact / uniform-light form, per roughness."""
    floor = lambda o: (o[:, 2] < 0).astype(float)
    cam, centre = np.array([0.0, -3.0, 2.9]), np.array([0.0, 0.0, 0.3])
    for rough in (0.1, 0.3, 0.5, 0.7, 0.9):
        rows = []
        for el in (-60, -30, 0, 30, 60):
            for az in (-60, 0, 60):
                e, a = np.radians(el), np.radians(az)
                n = np.array([np.sin(a) * np.cos(e), -np.cos(a) * np.cos(e), np.sin(e)])
                v = cam - (centre + 0.3 * n)
                v /= np.linalg.norm(v)
                if n @ v < 0.05:
                    continue
                irr, diffuse, lobe = split_under(rough, n, v, z, floor)
                if irr < 1e-3:
                    continue
                iso = shares(rough, float(n @ v), np.array([z]))[0]
                rows.append((diffuse / irr / iso[0], lobe / irr / iso[1], irr))
        rows = np.array(rows)
        mean_diffuse = np.average(rows[:, 0], weights=rows[:, 2])
        print(f"roughness {rough}: diffuse exact/uniform {mean_diffuse:.3f}"
              f" ({rows[:, 0].min():.3f}-{rows[:, 0].max():.3f}), lobe {rows[:, 1].mean():.3f}"
              f" ({rows[:, 1].min():.3f}-{rows[:, 1].max():.3f})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare with a finer quadrature")
    ap.add_argument("--floor", action="store_true", help="the uniform form under a floor's light")
    args = ap.parse_args(argv)
    if args.floor:
        floor_check()
        return
    if args.check:
        grid = np.arange(SIZE) / (SIZE - 1)
        worst = 0.0
        for r in grid[1::3]:
            for mu in (0.05, 0.3, 0.7, 1.0):
                a, b = shares(r, mu, grid, 256), shares(r, mu, grid, 1024)
                worst = max(worst, float(np.abs(a - b).max()))
                print(f"r {r:.2f} mu {mu:.2f} T_d {np.round(a[2:5, 0], 4)} U {np.round(a[2:5, 1], 4)}"
                      f" |256 - 1024| {np.abs(a - b).max():.1e}")
        print("worst", worst)
        return
    t = table().astype(np.float32)
    with np.load(TABLES) as f:
        arrays = {name: f[name] for name in f.files}
    arrays["bounce_share"] = t
    np.savez_compressed(TABLES, **arrays)
    print("wrote", TABLES, {k: v.shape for k, v in arrays.items()})


if __name__ == "__main__":
    sys.exit(main())
