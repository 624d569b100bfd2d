#!/usr/bin/env python3
"""Compute shaders/brdf_tables.npz: the integrals of Cycles' GGX lobe that the Principled
direct light needs, and a linearly-transformed-cosine (LTC) fit of that lobe for polygon
and sphere lights (Heitz et al. 2016). numpy only (a small Nelder-Mead of our own).

Tables (principled.BrdfTables documents the layouts):
- ggx_e (32 x 32), ggx_eavg (32): the lobe's albedo and its cosine-weighted mean, on
  Cycles' grids (kernel/util/lookup_table.h), for the multiple-scattering compensation;
- ior_s (16^3): the lobe's mean of the Principled Fresnel remap factor, per roughness, view
  cosine and z = sqrt((eta - 1) / (eta + 1)), for the diffuse layering weight;
- ltc (n x n x 4): M^-1 entries per (t = sqrt(1 - cos_nv), roughness); ltc_amp (n x n x 4):
  the lobe's albedo E, its Fresnel moments s5, s6, and the fit's relative L1 error.
(The file's `bounce_share` table is scripts/fit_bounce_share.py's; kept when rewriting.)

    .venv/bin/python scripts/fit_ltc.py            # writes shaders/brdf_tables.npz (32^2)
    .venv/bin/python scripts/fit_ltc.py --size 64 --out /tmp/t.npz
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.devkit import principled as P  # noqa: E402

MIN_ROUGHNESS = 0.02  # the LTC table's first row: below it the lobe is a near-mirror


def gauss01(n):
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def half_vector_samples(alpha, n_u=192, n_phi=96):
    """Half vectors h distributed as D(h) cos(n, h) (exact inverse CDF of GGX), on a
    Gauss-Legendre grid in u and midpoints in phi over [0, pi] (the lobe is symmetric
    about the xz-plane): (h (k, 3), weight (k,)) with weights summing to 1."""
    u, wu = gauss01(n_u)
    phi = (np.arange(n_phi) + 0.5) / n_phi * np.pi
    tan2 = alpha * alpha * u / (1.0 - u)
    cos_t = 1.0 / np.sqrt(1.0 + tan2)
    sin_t = np.sqrt(1.0 - cos_t * cos_t)
    h = np.stack([np.outer(sin_t, np.cos(phi)), np.outer(sin_t, np.sin(phi)),
                  np.outer(cos_t, np.ones(n_phi))], axis=-1).reshape(-1, 3)
    return h, np.repeat(wu, n_phi) / n_phi


def lobe_moments(alpha, mu, funcs, n_u=192, n_phi=96):
    """Integrals over l of ggx_single(v, l) * g(cos_hv) for each g in ``funcs``, v at
    cos(n, v) = mu: the change of variables dw_l = 4 (v.h) dw_h turns the lobe into
    G2 (v.h) / (cos_nv cos_nh) per half-vector sample."""
    mu = max(mu, 1e-4)
    v = np.array([np.sqrt(1.0 - mu * mu), 0.0, mu])
    h, w = half_vector_samples(alpha, n_u, n_phi)
    vh = h @ v
    l = 2.0 * vh[:, None] * h - v
    ok = (vh > 0) & (l[:, 2] > 0)
    a2 = alpha * alpha
    g2 = 1.0 / (1.0 + P.ggx_lambda(a2, mu) + P.ggx_lambda(a2, np.maximum(l[:, 2], 1e-9)))
    val = np.where(ok, g2 * vh / (mu * h[:, 2]), 0.0) * w
    return [float(np.sum(val * g(vh))) for g in funcs]


def cycles_tables():
    """ggx_e, ggx_eavg and ior_s on Cycles' grids (cycles_precompute.cpp's parameters:
    x = roughness, y = mu, z as ior_from_F0(z^4), each i / (n - 1), clamped to 1e-4)."""
    grid = lambda n: np.clip(np.arange(n) / (n - 1), 1e-4, 1.0)  # noqa: E731
    one = lambda c: np.ones_like(c)  # noqa: E731
    e = np.array([[lobe_moments(r * r, mu, [one])[0] for r in grid(32)] for mu in grid(32)])
    mu_q, w_q = gauss01(48)
    eavg = np.array([sum(2 * m * wq * lobe_moments(r * r, m, [one])[0]
                         for m, wq in zip(mu_q, w_q)) for r in grid(32)])
    ior_s = np.zeros((16, 16, 16))
    for k, z in enumerate(np.clip(np.arange(16) / 15, 1e-4, 0.99)):
        eta = P.ior_from_f0(z ** 4)
        f0 = P.f0_from_ior(eta)
        remap = lambda c: np.clip((P.fresnel_dielectric(c, eta) - f0) / (1 - f0), 0, 1)  # noqa
        for j, mu in enumerate(grid(16)):
            for i, r in enumerate(grid(16)):
                e_, s_ = lobe_moments(r * r, mu, [one, remap], 96, 48)
                ior_s[k, j, i] = np.clip(s_ / e_, 0.0, 1.0) if e_ > 0 else 0.0
    return e, eavg, ior_s


# --------------------------------------------------------------------------- the LTC fit

def nelder_mead(f, x0, step, iters=300, tol=1e-7):
    """Minimise f from x0 (a plain Nelder-Mead: reflection, expansion, contraction,
    shrink)."""
    n = len(x0)
    simplex = [np.asarray(x0, float)] + [np.asarray(x0, float) + step * np.eye(n)[i]
                                         for i in range(n)]
    values = [f(x) for x in simplex]
    for _ in range(iters):
        order = np.argsort(values)
        simplex = [simplex[i] for i in order]
        values = [values[i] for i in order]
        if abs(values[-1] - values[0]) <= tol * (abs(values[0]) + 1e-12):
            break
        centre = np.mean(simplex[:-1], axis=0)
        xr = centre + (centre - simplex[-1])
        fr = f(xr)
        if fr < values[0]:
            xe = centre + 2.0 * (centre - simplex[-1])
            fe = f(xe)
            simplex[-1], values[-1] = (xe, fe) if fe < fr else (xr, fr)
        elif fr < values[-2]:
            simplex[-1], values[-1] = xr, fr
        else:
            xc = centre + 0.5 * (simplex[-1] - centre)
            fc = f(xc)
            if fc < values[-1]:
                simplex[-1], values[-1] = xc, fc
            else:
                simplex = [simplex[0]] + [simplex[0] + 0.5 * (s - simplex[0])
                                          for s in simplex[1:]]
                values = [values[0]] + [f(s) for s in simplex[1:]]
    i = int(np.argmin(values))
    return simplex[i], values[i]


class LobeFit:
    """Fits M = frame * [[a, 0, b], [0, c, 0], [0, 0, 1]] so that the LTC distribution
    matches the normalised lobe ggx_single(v, l) / E, minimising the cubed error by
    multiple importance sampling from the lobe and from the LTC (Heitz et al.'s choice)."""

    def __init__(self, alpha, mu, n=32):
        self.alpha, self.mu = alpha, mu
        self.v = np.array([np.sqrt(1.0 - mu * mu), 0.0, mu])
        h, w = half_vector_samples(alpha, n, n)
        vh = h @ self.v
        l = 2.0 * vh[:, None] * h - self.v
        self.l_brdf = l
        self.e = lobe_moments(alpha, mu, [np.ones_like])[0]
        self.f_brdf = self.lobe(l)
        # the lobe's density of these l: D(h) cos_nh / (4 v.h) (h sampled by D cos)
        a2 = alpha * alpha
        self.p_brdf = P.ggx_d(a2, h[:, 2]) * h[:, 2] / np.maximum(4.0 * vh, 1e-12)
        self.w_brdf = w
        # cosine-distributed directions (for the LTC's own samples), Gauss in u, mid phi
        u, wu = gauss01(n)
        phi = (np.arange(2 * n) + 0.5) / (2 * n) * 2.0 * np.pi
        r = np.sqrt(u)
        self.l_cos = np.stack([np.outer(r, np.cos(phi)), np.outer(r, np.sin(phi)),
                               np.outer(np.sqrt(1.0 - u), np.ones(2 * n))],
                              axis=-1).reshape(-1, 3)
        self.w_cos = np.repeat(wu, 2 * n) / (2 * n)
        self.frame = self.average_frame()

    def lobe(self, l):
        h = l + self.v
        h /= np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-30)
        return P.ggx_single(self.alpha, self.mu, l[..., 2], h[..., 2]) / self.e

    def average_frame(self):
        d = np.sum(self.l_brdf * (self.f_brdf / np.maximum(self.p_brdf, 1e-30)
                                  * self.w_brdf)[:, None], axis=0)
        d[1] = 0.0
        z = d / np.linalg.norm(d)
        x = np.array([z[2], 0.0, -z[0]])
        return np.stack([x, [0.0, 1.0, 0.0], z], axis=1)  # columns x, y, z

    def matrix(self, p):
        a, b, c = p
        return self.frame @ np.array([[a, 0.0, b], [0.0, c, 0.0], [0.0, 0.0, 1.0]])

    @staticmethod
    def density(m_inv, det_inv, l):
        lo = l @ m_inv.T
        length = np.linalg.norm(lo, axis=-1)
        return np.maximum(lo[..., 2] / length, 0.0) / np.pi * det_inv / length ** 3

    def error(self, p):
        m = self.matrix(p)
        det = np.linalg.det(m)
        if not np.isfinite(det) or abs(det) < 1e-14 or p[0] <= 0 or p[2] <= 0:
            return 1e30
        m_inv = np.linalg.inv(m)
        det_inv = abs(1.0 / det)
        l_ltc = self.l_cos @ m.T
        l_ltc /= np.linalg.norm(l_ltc, axis=-1, keepdims=True)
        d_ltc_at_ltc = self.density(m_inv, det_inv, l_ltc)
        f_at_ltc = self.lobe(l_ltc)
        h = l_ltc + self.v
        h /= np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-30)
        vh = np.maximum(h @ self.v, 1e-12)
        p_brdf_at_ltc = P.ggx_d(self.alpha ** 2, h[:, 2]) * np.maximum(h[:, 2], 0) / (4 * vh)
        d_ltc_at_brdf = self.density(m_inv, det_inv, self.l_brdf)
        e1 = np.abs(f_at_ltc - d_ltc_at_ltc) ** 3 / (d_ltc_at_ltc + p_brdf_at_ltc + 1e-30)
        e2 = np.abs(self.f_brdf - d_ltc_at_brdf) ** 3 / (d_ltc_at_brdf + self.p_brdf + 1e-30)
        return float(np.sum(e1 * self.w_cos) + np.sum(e2 * self.w_brdf))

    def relative_l1(self, p):
        """Integral of |lobe - LTC| over the sphere (both integrate to ~1), by MIS."""
        m = self.matrix(p)
        m_inv, det_inv = np.linalg.inv(m), abs(1.0 / np.linalg.det(m))
        d = self.density(m_inv, det_inv, self.l_brdf)
        return float(np.sum(np.abs(self.f_brdf - d) / np.maximum(self.p_brdf, 1e-30)
                            * self.w_brdf * (self.p_brdf > 0)))

    def stored(self, p):
        """(a, b, c, d) of M^-1 in the shading frame, scaled so that M^-1[1][1] = 1."""
        m_inv = np.linalg.inv(self.matrix(p))
        m_inv /= m_inv[1, 1]
        return np.array([m_inv[0, 0], m_inv[0, 2], m_inv[2, 0], m_inv[2, 2]])


def fit_ltc(size):
    ltc = np.zeros((size, size, 4))
    amp = np.zeros((size, size, 4))
    one = np.ones_like
    s5 = lambda c: (1.0 - c) ** 5  # noqa: E731
    s6 = lambda c: c * (1.0 - c) ** 6  # noqa: E731
    for j in range(size):  # t = sqrt(1 - mu)
        t = j / (size - 1)
        mu = max(1.0 - t * t, 0.01)
        p = None
        for i in range(size - 1, -1, -1):  # rough to smooth, warm-started
            r = max(i / (size - 1), MIN_ROUGHNESS)
            alpha = r * r
            fit = LobeFit(alpha, mu)
            if p is None:
                p = np.array([1.0, 0.0, 1.0])
            p, _ = nelder_mead(fit.error, p, 0.1 * p[0], iters=300, tol=1e-6)
            ltc[j, i] = fit.stored(p)
            e, m5, m6 = lobe_moments(alpha, mu, [one, s5, s6])
            amp[j, i] = (e, m5 / e, m6 / e, fit.relative_l1(p))
        print(f"row {j + 1}/{size}: mu {mu:.3f}, worst L1 {amp[j, :, 3].max():.3f}",
              flush=True)
    return ltc, amp


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=int, default=32, help="LTC table edge (default 32)")
    ap.add_argument("--out", type=Path, default=P.TABLES_PATH)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    e, eavg, ior_s = cycles_tables()
    print(f"albedo tables: {time.perf_counter() - t0:.0f} s", flush=True)
    ltc, amp = fit_ltc(args.size)
    # scripts/fit_bounce_share.py's table stays as it was
    kept = {}
    if args.out.exists():
        with np.load(args.out) as old:
            kept = {k: old[k] for k in old.files if k == "bounce_share"}
    np.savez_compressed(args.out, ggx_e=e.astype(np.float32), ggx_eavg=eavg.astype(np.float32),
                        ior_s=ior_s.astype(np.float32), ltc=ltc.astype(np.float32),
                        ltc_amp=amp.astype(np.float32), **kept)
    print(f"wrote {args.out} in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
