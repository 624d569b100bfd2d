"""What a person sees in the bounce light, as numbers (issue 14), numpy only.

- ``structure``: on a smooth surface, the luminance minus its smooth trend (a wide masked
  Gaussian), the residual's standard deviation as a share of the mean. Cycles' converged
  image is smooth there, so stripes, blotches and blocks of the gather are what remains.
- ``indirect_flip``: the indirect-only image at 4x the scene's display exposure
  (``metrics.display_exposure`` of the one-bounce reference) as a viewer sees it, and its
  mean LDR-FLIP against Cycles' indirect-only image (``flip-evaluator``).
- ``halo_ratios``: the bounce in bands of floor pixels around boxes, ours over Cycles'.

Images are float (H, W, 3) linear RGB, row 0 at the bottom; masks are (H, W) bool.
"""
from __future__ import annotations

import numpy as np

from . import metrics as M

LUMINANCE = np.array([0.2126, 0.7152, 0.0722])
TREND_SIGMA = 0.03  # the trend's Gaussian sigma as a share of the frame height
INDIRECT_EXPOSURE = 2.0  # log2: indirect-only images are judged at 4x exposure (issue 14)


def luminance(img) -> np.ndarray:
    img = np.asarray(img, np.float64)
    return img @ LUMINANCE if img.ndim == 3 else img


def erode(mask, pixels: int) -> np.ndarray:
    """Pixels whose 4-neighbourhood stays inside ``mask`` for ``pixels`` steps."""
    m = np.asarray(mask, bool)
    for _ in range(pixels):
        p = np.pad(m, 1, constant_values=False)
        m = m & p[:-2, 1:-1] & p[2:, 1:-1] & p[1:-1, :-2] & p[1:-1, 2:]
    return m


def _blur_axis(a, sigma, axis):
    radius = max(int(3 * sigma), 1)
    x = np.arange(-radius, radius + 1)
    kernel = np.exp(-0.5 * (x / sigma) ** 2)
    kernel /= kernel.sum()
    pad = [(0, 0)] * a.ndim
    pad[axis] = (radius, radius)
    padded = np.pad(a, pad)
    out = np.zeros_like(a)
    n = a.shape[axis]
    for k, w in enumerate(kernel):
        out += w * np.take(padded, np.arange(k, k + n), axis=axis)
    return out


def masked_gaussian(values, mask, sigma) -> np.ndarray:
    """Normalised convolution: the Gaussian mean of ``values`` over ``mask`` only, so the
    trend near the mask's border is not pulled towards what lies outside it."""
    m = np.asarray(mask, np.float64)
    v = np.where(mask, values, 0.0)
    num = _blur_axis(_blur_axis(v, sigma, 0), sigma, 1)
    den = _blur_axis(_blur_axis(m, sigma, 0), sigma, 1)
    return np.where(den > 1e-9, num / np.maximum(den, 1e-9), 0.0)


def structure(img, mask, sigma=None, margin=None) -> float:
    """Residual standard deviation over the mean luminance on ``mask``, after removing the
    trend (a masked Gaussian of ``sigma`` pixels, by default TREND_SIGMA of the height).
    The residual is read ``margin`` pixels (default 2 sigma) inside the mask, where the
    trend sees the surface on every side."""
    y = luminance(img)
    h = y.shape[0]
    sigma = sigma or max(TREND_SIGMA * h, 1.5)
    margin = int(round(2 * sigma)) if margin is None else margin
    trend = masked_gaussian(y, mask, sigma)
    inner = erode(mask, margin)
    if inner.sum() < 50:
        raise ValueError(f"mask too small for structure: {inner.sum()} pixels inside")
    residual = (y - trend)[inner]
    return float(residual.std() / y[inner].mean())


def column_profile(img, mask) -> np.ndarray:
    """Mean luminance per image column over ``mask`` (NaN where empty): vertical stripes
    show as a ripple in it."""
    y = luminance(img)
    m = np.asarray(mask, bool)
    count = m.sum(axis=0)
    return np.where(count > 0, (y * m).sum(axis=0) / np.maximum(count, 1), np.nan)


def indirect_exposure(ref_onebounce) -> float:
    """log2 exposure for indirect-only images: 4x the scene's display exposure."""
    return M.display_exposure(ref_onebounce) + INDIRECT_EXPOSURE


def indirect_flip(ind, ref_ind, exposure):
    """(mean LDR-FLIP, its (H, W) map, rows bottom-up) of the indirect-only image against
    Cycles' at ``exposure`` (log2, indirect_exposure); None without flip-evaluator."""
    if not M.flip_available():
        return None
    import flip_evaluator
    ldr = [np.ascontiguousarray(M.to_srgb(x, exposure)[::-1]).astype(np.float32)
           for x in (ref_ind, ind)]
    err_map, mean, _ = flip_evaluator.evaluate(*ldr, "LDR", inputsRGB=True, applyMagma=False)
    return float(mean), np.asarray(err_map).reshape(ldr[0].shape[:2])[::-1]


def halo_ratios(ind, ref_ind, bands: dict) -> dict:
    """Per band (name -> mask): the mean bounce in it, ours over Cycles'."""
    return {name: float(luminance(ind)[m].mean() / luminance(ref_ind)[m].mean())
            for name, m in bands.items()}


def march_noise(stack) -> float:
    """The marches' noise in a stack of frames that differ only in MARCH_SEED (luminance,
    (seeds, H, W)): RMS of the first frame minus the seeds' mean, over the mean, where the
    bounce lights (corrected for the mean's own share of the noise)."""
    mean = stack.mean(axis=0)
    lit = mean > 1e-3 * mean.max()
    k = len(stack)
    return float(np.sqrt(((stack[0] - mean)[lit] ** 2).mean() * k / (k - 1)) / mean[lit].mean())
