"""Image-fidelity metrics, numpy only (independent of rsm_engine and of bpy).

Images are float (H, W, 3) linear RGB, scene-referred.
"""
from __future__ import annotations

import numpy as np


def _check(img, ref):
    img, ref = np.asarray(img, np.float64), np.asarray(ref, np.float64)
    if img.shape != ref.shape:
        raise ValueError(f"image shape {img.shape} differs from reference shape {ref.shape}")
    return img, ref


def rrmse(img, ref, mask=None) -> float:
    """Relative RMSE: sqrt(mean((img - ref)^2)) / sqrt(mean(ref^2)) over RGB (and `mask`)."""
    img, ref = _check(img, ref)
    if mask is not None:
        img, ref = img[mask], ref[mask]
    den = np.sqrt(np.mean(ref ** 2))
    if den == 0:
        raise ValueError("reference is black: relative RMSE undefined")
    return float(np.sqrt(np.mean((img - ref) ** 2)) / den)


def indirect_rrmse(ours_on, ours_off, ref_onebounce, ref_direct, mask=None) -> float:
    """rRMSE of our indirect light (on - off) against Cycles' (onebounce - direct)."""
    return rrmse(np.asarray(ours_on, np.float64) - ours_off,
                 np.asarray(ref_onebounce, np.float64) - ref_direct, mask)


def error_share(img, ref, masks: dict) -> dict:
    """Share of the total squared error that falls inside each (possibly overlapping) mask."""
    img, ref = _check(img, ref)
    e = ((img - ref) ** 2).sum(axis=-1)
    tot = e.sum()
    return {k: float(e[m].sum() / tot) if tot > 0 else 0.0 for k, m in masks.items()}


def gradient_mask(ref, rel=0.25, dilate=1) -> np.ndarray:
    """Pixels where the luminance of `ref` jumps by more than `rel` x its mean to a neighbour
    (shadow and silhouette edges), grown by `dilate` pixels."""
    y = np.asarray(ref, np.float64) @ np.array([0.2126, 0.7152, 0.0722])
    thr = rel * y.mean()
    m = np.zeros(y.shape, bool)
    dx = np.abs(np.diff(y, axis=1)) > thr
    dy = np.abs(np.diff(y, axis=0)) > thr
    m[:, 1:] |= dx
    m[:, :-1] |= dx
    m[1:, :] |= dy
    m[:-1, :] |= dy
    for _ in range(dilate):
        p = np.pad(m, 1)
        m = m | p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
    return m


def to_srgb(img, exposure=0.0) -> np.ndarray:
    """Display transform shared by every image in a report: 2^exposure, clip, sRGB curve;
    float in [0, 1]."""
    x = np.clip(np.asarray(img, np.float64) * 2.0 ** exposure, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def to_srgb8(img, exposure=0.0) -> np.ndarray:
    """to_srgb as 8-bit values, for PNGs."""
    return (to_srgb(img, exposure) * 255 + 0.5).astype(np.uint8)


def false_colour(diff, scale) -> np.ndarray:
    """Signed difference (mean over RGB) to RGB8: black at 0, red where img > ref, blue where
    img < ref, full at |diff| >= scale (sqrt ramp so small errors stay visible)."""
    d = np.asarray(diff, np.float64)
    if d.ndim == 3:
        d = d.mean(axis=-1)
    t = np.clip(d / scale, -1.0, 1.0)
    a = np.sqrt(np.abs(t))
    rgb = np.stack([a * (t > 0), 0.25 * a, a * (t < 0)], -1)
    return (rgb * 255 + 0.5).astype(np.uint8)


def display_exposure(ref) -> float:
    """The exposure (log2) that puts the reference's 90th-percentile luminance at 0.5: one
    display transform for every image of a scene (report strips and LDR-FLIP)."""
    y = np.asarray(ref, np.float64) @ np.array([0.2126, 0.7152, 0.0722])
    return float(np.log2(0.5 / max(np.percentile(y, 90), 1e-6)))


def flip_available() -> bool:
    try:
        import flip_evaluator  # noqa: F401
    except ImportError:
        return False
    return True


def ldr_flip(img, ref, exposure=0.0) -> float:
    """Mean LDR-FLIP (NVIDIA's perceptual error, `pip install flip-evaluator`) of the sRGB
    pictures of `img` and `ref` at 2^exposure, at FLIP's default 67 pixels per degree."""
    import flip_evaluator
    img, ref = _check(img, ref)
    srgb = [to_srgb(x, exposure).astype(np.float32) for x in (ref, img)]
    _, mean, _ = flip_evaluator.evaluate(*srgb, "LDR", inputsRGB=True, applyMagma=False)
    return float(mean)


def blackman_harris(v, width=1.5) -> np.ndarray:
    """Cycles' pixel filter along one axis (intern/cycles/scene/film.cpp): a Blackman-Harris
    window over [-width, width] px (filter_width is its half-width for this type), not
    normalised. The film is separable: a sample at (dx, dy) from the pixel centre weighs
    blackman_harris(dx) * blackman_harris(dy)."""
    v = np.asarray(v, np.float64)
    x = 2 * np.pi * (np.clip(v / (2 * width), -0.5, 0.5) + 0.5)
    w = 0.35875 - 0.48829 * np.cos(x) + 0.14128 * np.cos(2 * x) - 0.01168 * np.cos(3 * x)
    return np.where(np.abs(v) < width, w, 0.0)


def filtered_step(distance, width=1.5, n=4096) -> np.ndarray:
    """A pixel's value across a straight step from 0 to 1 through the film's filter, for a
    pixel centre `distance` px on the bright side of the edge (negative: the dark side)."""
    u = (np.arange(n) + 0.5) / n * 2 * width - width
    w = blackman_harris(u, width)
    cdf = np.cumsum(w) / w.sum()
    return np.interp(np.asarray(distance, np.float64), u, cdf, left=0.0, right=1.0)


def luminance(img) -> np.ndarray:
    return np.asarray(img, np.float64) @ np.array([0.2126, 0.7152, 0.0722])


def highlight_peak(img, mask) -> tuple:
    """((row, col), luminance) of the brightest pixel of ``img`` inside ``mask``."""
    lum = np.where(mask, luminance(img), -np.inf)
    at = np.unravel_index(int(np.argmax(lum)), lum.shape)
    return (int(at[0]), int(at[1])), float(lum[at])


def erode(mask, steps=1) -> np.ndarray:
    """Pixels of ``mask`` whose 4-neighbours within ``steps`` are all in it."""
    m = np.asarray(mask, bool)
    for _ in range(steps):
        p = np.pad(m, 1, constant_values=False)
        m = m & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return m
