"""Blender's Principled BSDF for direct light, as Cycles 5.0 evaluates it (numpy reference).

This is the model that ``shaders/brdf.glsl`` implements and that ``scripts/fit_ltc.py``
fits: docs/materials.md derives it from Cycles' source, line by line. Conventions follow
Cycles: ``v`` is the direction to the viewer (Cycles' ``wi``), ``l`` the direction to the
light (``wo``), all unit vectors; an "eval" is the BSDF times cos(n, l), so the radiance a
point light of intensity I at distance d sends back is eval * I / d^2.

Everything is vectorised over leading axes: arrays of directions ``(..., 3)`` and cosines
``(...)``. The lookup tables (``BrdfTables``) are computed by ``scripts/fit_ltc.py`` and
shipped as ``shaders/brdf_tables.npz``; they are read here exactly as Cycles reads its own
(``kernel/util/lookup_table.h``: grid points at i / (n - 1), linear in between).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

TABLES_PATH = Path(__file__).resolve().parents[2] / "shaders" / "brdf_tables.npz"
ROUGHNESS_SQ_THRESH = 2e-10  # Cycles' BSDF_ROUGHNESS_SQ_THRESH: below it a lobe is a mirror


# --------------------------------------------------------------------------- microfacet terms

def ggx_d(alpha2, cos_nh):
    """Trowbridge-Reitz / GGX normal distribution (bsdf_microfacet.h bsdf_D)."""
    c2 = np.minimum(np.square(cos_nh), 1.0)
    return alpha2 / (np.pi * np.square(1.0 - c2 + alpha2 * c2))


def ggx_lambda(alpha2, cos_n):
    """Smith's Lambda for GGX (bsdf_lambda, Heitz 2014 eq. 72)."""
    c2 = np.maximum(np.square(cos_n), 1e-30)
    return 0.5 * (np.sqrt(1.0 + alpha2 * np.maximum(1.0 / c2 - 1.0, 0.0)) - 1.0)


def ggx_single(alpha, cos_nv, cos_nl, cos_nh):
    """Single-scattering GGX without Fresnel, times cos(n, l): D G2 / (4 cos_nv), with the
    height-correlated G2 = 1 / (1 + Lambda_v + Lambda_l) (bsdf_microfacet_eval). Zero where
    either direction is below the surface."""
    alpha2 = np.square(alpha)
    with np.errstate(divide="ignore", invalid="ignore"):
        g2 = 1.0 / (1.0 + ggx_lambda(alpha2, cos_nv) + ggx_lambda(alpha2, cos_nl))
        f = ggx_d(alpha2, cos_nh) * g2 * 0.25 / cos_nv
    return np.where((cos_nv > 0) & (cos_nl > 0), np.nan_to_num(f), 0.0)


# --------------------------------------------------------------------------- Fresnel

def f0_from_ior(ior):
    return np.square((ior - 1.0) / (ior + 1.0))


def ior_from_f0(f0):
    s = np.sqrt(np.clip(f0, 0.0, 0.99))
    return (1.0 + s) / (1.0 - s)


def fresnel_dielectric(cos_i, eta):
    """Unpolarised dielectric Fresnel reflectance (bsdf_util.h fresnel_dielectric)."""
    cos_i = np.abs(cos_i)
    t2 = np.square(eta) - (1.0 - np.square(cos_i))
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_t = -np.sqrt(np.maximum(t2, 0.0)) / eta
        rs = (cos_i + eta * cos_t) / (cos_i - eta * cos_t)
        rp = (cos_t + eta * cos_i) / (eta * cos_i - cos_t)
    return np.where(t2 <= 0.0, 1.0, 0.5 * (np.square(rs) + np.square(rp)))


def fresnel_dielectric_fss(eta):
    """Cosine-weighted average of the dielectric Fresnel (Kulla & Conty's fit, eta > 1)."""
    return (eta - 1.0) / (4.08567 + 1.00071 * eta)


def f82_tint_b(f0, tint):
    """The F82-tint model's B for F0 and Specular Tint (fresnel_f82tint_B)."""
    f = 6.0 / 7.0
    f5 = f ** 5
    return (f0 + (1.0 - f0) * f5) * (7.0 / (f5 * f)) * (1.0 - tint)


def fresnel_f82(cos_i, f0, b):
    """Schlick's Fresnel minus B cos (1 - cos)^6 (Kutz et al. 2021; fresnel_f82)."""
    s = np.clip(1.0 - cos_i, 0.0, 1.0)[..., None]
    s5 = s ** 5
    return np.clip(f0 + (1.0 - f0) * s5 - b * np.asarray(cos_i)[..., None] * s5 * s, 0.0, 1.0)


def fresnel_f82_fss(f0, b):
    return f0 + (1.0 - f0) / 21.0 - b / 126.0


def fresnel_schlick_ior(cos_i, eta, f0):
    """Principled's specular Fresnel: the real curve for ``eta`` remapped to start at the
    tinted ``f0`` (generalized Schlick with a negative exponent, microfacet_fresnel)."""
    f_real = fresnel_dielectric(cos_i, eta)
    f0_real = f0_from_ior(eta)
    s = np.clip((f_real - f0_real) / np.maximum(1.0 - f0_real, 1e-30), 0.0, 1.0)[..., None]
    return f0 + (1.0 - f0) * s


# --------------------------------------------------------------------------- lookup tables

@dataclass
class BrdfTables:
    """Precomputed integrals of ``ggx_single`` (scripts/fit_ltc.py), on Cycles' grids:
    ``ggx_e[mu, rough]`` the albedo (32 x 32), ``ggx_eavg[rough]`` its cosine-weighted mean,
    ``ior_s[z, mu, rough]`` the lobe's mean remap factor of fresnel_schlick_ior with
    z = sqrt((eta - 1) / (eta + 1)) (16^3). ``ltc`` and ``ltc_amp`` are the LTC fit."""

    ggx_e: np.ndarray
    ggx_eavg: np.ndarray
    ior_s: np.ndarray
    ltc: np.ndarray | None = None  # (n_theta, n_rough, 4) inverse-matrix entries
    ltc_amp: np.ndarray | None = None  # (n_theta, n_rough, 4): E, s5, s6, the fit's L1
    # error (ltc.lobe_polygon_sampled corrects the LTC in proportion to it)
    bounce_share: np.ndarray | None = None  # (z, mu, rough, 2): scripts/fit_bounce_share.py

    @classmethod
    def load(cls, path=TABLES_PATH) -> "BrdfTables":
        with np.load(path) as z:
            return cls(**{k: z[k].astype(np.float64) for k in z.files})


def lookup(table, *coords):
    """Cycles' lookup_table_read{,_2D,_3D}: ``coords`` (x, y, z) in [0, 1], clamped, for the
    table's last, second-last and third-last axes; grid point i sits at i / (n - 1), and
    values are multilinear in between."""
    table = np.asarray(table, np.float64)
    coords = np.broadcast_arrays(*[np.asarray(c, np.float64) for c in coords])
    lo, hi, w = [], [], []
    for axis, c in zip(range(table.ndim - 1, -1, -1), coords):
        n = table.shape[axis]
        t = np.clip(c, 0.0, 1.0) * (n - 1)
        i = np.minimum(np.floor(t).astype(int), n - 1)
        lo.append(i)
        hi.append(np.minimum(i + 1, n - 1))
        w.append(t - i)
    out = np.zeros(coords[0].shape)
    for corner in range(1 << len(coords)):
        weight = np.ones(coords[0].shape)
        index = []
        for k in range(len(coords)):
            up = (corner >> k) & 1
            weight = weight * (w[k] if up else 1.0 - w[k])
            index.append(hi[k] if up else lo[k])
        out += weight * table[tuple(reversed(index))]
    return out


def ior_z(eta):
    """The third coordinate of the ior_s table (bsdf_microfacet_estimate_albedo)."""
    return np.sqrt(np.abs((eta - 1.0) / (eta + 1.0)))


# --------------------------------------------------------------------------- closures

@dataclass
class Principled:
    """The Principled BSDF inputs the direct light reads (Blender's socket names)."""

    base_color: tuple = (0.8, 0.8, 0.8)
    metallic: float = 0.0
    roughness: float = 0.5
    ior: float = 1.5
    specular_ior_level: float = 0.5
    specular_tint: tuple = (1.0, 1.0, 1.0)
    coat_weight: float = 0.0
    coat_roughness: float = 0.03
    coat_ior: float = 1.5
    coat_tint: tuple = (1.0, 1.0, 1.0)
    multiscatter: bool = True  # Distribution: Multiscatter GGX (the default) or GGX


@dataclass
class Lobe:
    """One GGX lobe: eval = weight * ggx_single * F(cos_hv), ``weight`` already holding the
    multiple-scattering compensation (energy_scale * darkening)."""

    weight: np.ndarray  # (..., 3)
    alpha: float
    fresnel: str  # "none", "schlick_ior" (f0, eta), "dielectric" (eta), "f82" (f0, b)
    f0: np.ndarray | None = None
    eta: float = 1.0
    b: np.ndarray | None = None

    def fresnel_at(self, cos_hv):
        if self.fresnel == "none":
            return np.ones(np.shape(cos_hv) + (3,))
        if self.fresnel == "dielectric":
            return np.repeat(fresnel_dielectric(cos_hv, self.eta)[..., None], 3, axis=-1)
        if self.fresnel == "schlick_ior":
            return fresnel_schlick_ior(cos_hv, self.eta, self.f0)
        return fresnel_f82(cos_hv, self.f0, self.b)


def multiscatter_factor(tables, alpha, mu, fss):
    """(energy_scale * darkening, energy_scale) of microfacet_ggx_preserve_energy: the
    first, 1 + Fms (1 - E) / E, scales the lobe's eval; the second, 1 / E, is in the eval
    only, not in the closure's weight that the layering's albedo estimate reads."""
    rough = np.sqrt(alpha)
    e = lookup(tables.ggx_e, rough, mu)
    e_avg = lookup(tables.ggx_eavg, rough)
    fss = np.asarray(fss, np.float64)
    fms = fss * e_avg[..., None] / (1.0 - fss * (1.0 - e_avg[..., None]))
    return 1.0 + fms * ((1.0 - e) / e)[..., None], (1.0 / e)[..., None]


def layered(weight, albedo):
    """closure_layering_weight: the layers below a lobe keep 1 - its largest albedo share
    (safe_divide_color: a zero weight channel counts 0)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        share = np.where(weight > 0, albedo / np.where(weight > 0, weight, 1.0), 0.0)
    return weight * np.clip(1.0 - np.max(share, axis=-1), 0.0, 1.0)[..., None]


def coat_layer(m: Principled, mu, tables: BrdfTables):
    """The coat's lobe (a list of 0 or 1) and the weight left below it, (..., 3): what the
    layers under the coat, emission included (svm/closure.h:337), are multiplied by."""
    mu = np.asarray(mu, np.float64)
    weight = np.ones(mu.shape + (3,))
    if m.coat_weight <= 1e-5:
        return [], weight
    ca = float(np.clip(m.coat_roughness, 0.0, 1.0)) ** 2
    eta_c = max(m.coat_ior, 1.0)
    ms, scale = multiscatter_factor(tables, ca, mu, np.full(3, fresnel_dielectric_fss(eta_c)))
    coat_w = m.coat_weight * weight * ms
    f0 = f0_from_ior(eta_c)
    albedo = coat_w / scale * (f0 + (1 - f0) * lookup(tables.ior_s, ca ** 0.5, mu,
                                                      ior_z(eta_c)))[..., None]
    weight = layered(weight, albedo)
    tint = np.maximum(np.asarray(m.coat_tint, np.float64), 0.0)
    if not np.all(tint == 1.0):
        cos_t = np.sqrt(1.0 - (1.0 - mu ** 2) / eta_c ** 2)
        weight = weight * (1.0 + m.coat_weight * (tint ** (1.0 / cos_t[..., None]) - 1.0))
    return [Lobe(coat_w, ca, "dielectric", eta=eta_c)], weight


def principled_lobes(m: Principled, mu, tables: BrdfTables):
    """The closures Cycles builds for ``m`` seen at cos(n, v) = ``mu`` (svm/closure.h, the
    CLOSURE_BSDF_PRINCIPLED_ID case): (diffuse weight (..., 3), [Lobe]). No sheen,
    subsurface, transmission, thin film or anisotropy; Alpha is handled as coverage."""
    mu = np.asarray(mu, np.float64)
    base = np.maximum(np.asarray(m.base_color, np.float64), 0.0)
    alpha = float(np.clip(m.roughness, 0.0, 1.0)) ** 2
    lobes, weight = coat_layer(m, mu, tables)
    tint = np.maximum(np.asarray(m.specular_tint, np.float64), 0.0)
    metallic = float(np.clip(m.metallic, 0.0, 1.0))
    if metallic > 1e-5:
        f0 = np.minimum(base, 1.0)
        f82 = np.minimum(tint, 1.0)
        b = np.zeros(3) if np.all(f82 == 1.0) else f82_tint_b(f0, f82)
        w = metallic * weight
        if m.multiscatter:
            w = w * multiscatter_factor(tables, alpha, mu, fresnel_f82_fss(f0, b))[0]
        lobes.append(Lobe(w, alpha, "f82", f0=f0, b=b))
        weight = weight * (1.0 - metallic)
    eta, f0 = max(m.ior, 1e-5), f0_from_ior(max(m.ior, 1e-5))
    if m.specular_ior_level != 0.5:
        f0 = f0 * 2.0 * max(m.specular_ior_level, 0.0)
        eta = ior_from_f0(f0)
        eta = 1.0 / eta if m.ior < 1.0 else eta
    if eta != 1.0:
        f0t = np.clip(f0 * tint, 0.0, 1.0)
        w, scale = weight, 1.0
        if m.multiscatter:
            s_avg = np.clip((fresnel_dielectric_fss(eta) - f0_from_ior(eta))
                            / (1.0 - f0_from_ior(eta)), 0.0, 1.0)
            ms, scale = multiscatter_factor(tables, alpha, mu, f0t + (1.0 - f0t) * s_avg)
            w = w * ms
        lobes.append(Lobe(w, alpha, "schlick_ior", f0=f0t, eta=eta))
        s = lookup(tables.ior_s, np.sqrt(alpha), mu, ior_z(eta))[..., None]
        albedo = w / scale * (f0t + (1.0 - f0t) * s)
        weight = layered(weight, albedo)
    return weight * base, lobes


def glossy_lobes(color, roughness, mu, tables, multiscatter=True):
    """A Glossy BSDF: one GGX lobe without Fresnel, of weight Color (closure.h,
    CLOSURE_BSDF_MICROFACET_{,MULTI_}GGX_ID; multiscatter: setup_fresnel_constant)."""
    mu = np.asarray(mu, np.float64)
    color = np.maximum(np.asarray(color, np.float64), 0.0)
    alpha = float(np.clip(roughness, 0.0, 1.0)) ** 2
    w = np.broadcast_to(color, mu.shape + (3,)).astype(np.float64)
    if multiscatter:
        w = w * multiscatter_factor(tables, alpha, mu, color)[0]
    return Lobe(w, alpha, "none")


def bump_shadowing(smooth, mapped, l):
    """Cycles' softening of the diffuse eval on normal- or bump-mapped surfaces (closure/bsdf.h
    bump_shadowing_term, Conty Estevez et al. 2019; the material's Bump Map Correction, on by
    default): 0 where l, the smooth normal and the mapped one disagree on the side, else the
    GGX G1 of alpha^2 = saturate(tan^2(smooth, mapped) / 8) at |cos(smooth, l)|. Glossy
    closures only get the side test."""
    smooth, mapped, l = (np.asarray(a, np.float64) for a in (smooth, mapped, l))
    cos_sl = np.sum(smooth * l, axis=-1)
    cos_sm = np.sum(smooth * mapped, axis=-1)
    cos_ml = np.sum(mapped * l, axis=-1)
    cos_d, cos_i = np.abs(cos_sm), np.abs(cos_sl)
    with np.errstate(divide="ignore"):
        alpha2 = np.clip(0.125 * (1.0 / np.square(cos_d) - 1.0), 0.0, 1.0)
    g = 1.0 / (1.0 + ggx_lambda(alpha2, cos_i))
    g = np.where((cos_d >= 1.0) | (cos_i >= 1.0), 1.0, np.where(cos_i < 1e-6, 0.0, g))
    return np.where(cos_sl * cos_sm * cos_ml < 0.0, 0.0, g)


def eval_lobes(diffuse, lobes, n, v, l):
    """(diffuse eval, glossy eval), each (..., 3): BSDF * cos(n, l) toward the light ``l``,
    as Cycles' Diffuse and Glossy Direct passes split them (before light colour)."""
    n, v, l = (np.asarray(a, np.float64) for a in (n, v, l))
    cos_nv = np.sum(n * v, axis=-1)
    cos_nl = np.sum(n * l, axis=-1)
    h = v + l
    h = h / np.maximum(np.linalg.norm(h, axis=-1, keepdims=True), 1e-30)
    cos_nh = np.sum(n * h, axis=-1)
    cos_hv = np.sum(h * v, axis=-1)
    lit = ((cos_nl > 0) & (cos_nv > 0))[..., None]
    diff = np.where(lit, diffuse * np.maximum(cos_nl, 0.0)[..., None] / np.pi, 0.0)
    gloss = np.zeros(np.shape(diff))
    for lobe in lobes:
        if lobe.alpha ** 2 <= ROUGHNESS_SQ_THRESH:
            continue  # a mirror: point lights leave no highlight (Cycles cannot eval it)
        f = ggx_single(lobe.alpha, cos_nv, cos_nl, cos_nh)[..., None]
        gloss = gloss + lobe.weight * f * lobe.fresnel_at(cos_hv)
    return diff, gloss
