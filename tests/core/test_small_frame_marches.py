"""Small frames march more segments a pixel (frame.SMALL_FRAME_MARCHES, issue 14): below
640x360's grid a frame may march up to SMALL_FRAME_GROUPS = 128 segments a gathered pixel
instead of 32, as long as it marches no more in all than 640x360 does. At 128x128 a pixel
marched 32 where MIN_FRAME_MARCHES asked for 391, and the marches' noise was a large piece of
the picture: Suzanne's indirect light at 128^2 differed by 0.022-0.033 rRMSE from one set of
the marches' random choices to another, 0.012-0.015 with 112 (docs/fidelity.md "Suzanne's
footprint"). The noise is measured as tests/core/test_visible_share.py does: the frame minus
the mean of frames that differ only in MARCH_SEED."""
import math

import numpy as np
import pytest

from rsm_engine.render import Settings, frame, indirect
from tests.devkit import bounce as B
from tests.devkit import bounce_scenes as BS

SIZE = (128, 128)
SEEDS = 4
# The core halo room at 128x128, 4 seeds: 0.0067 of the mean with 112 marches a pixel,
# 0.0132 with 32; plus 25%.
NOISE_MAX = 0.0085


def test_only_small_frames_march_more():
    # (samples, groups) per gathered pixel: 128^2 on its 64x64 grid, 320x240 on 80x60;
    # 640x360 (160x90), 1280x720 and 1920x1080 at 1/4 keep what they marched before.
    assert frame._sample_counts(400, 64 * 64) == (1600, 112)
    assert frame._sample_counts(400, 80 * 60) == (1600, 96)
    assert frame._sample_counts(400, 160 * 90) == (556, 32)
    assert frame._sample_counts(400, 320 * 180) == (400, 28)
    assert frame._sample_counts(400, 480 * 270) == (400, 13)
    assert frame._sample_counts(400, math.inf) == (400, 13)  # Small Frame Boost off
    assert 112 * 64 * 64 <= frame.SMALL_FRAME_MARCHES == 32 * 160 * 90


def frames(renderer, scene, seeds=SEEDS):
    out = []
    for seed in range(seeds):
        indirect.STUDY_DEFINES.update(MARCH_SEED=seed)
        try:
            res = renderer.render(scene, Settings(resolution=SIZE, passes=("Indirect",)))
        finally:
            indirect.STUDY_DEFINES.clear()
        out.append(B.luminance(res.passes["Indirect"]))
    return np.array(out)


def march_noise(stack):
    mean = stack.mean(axis=0)
    lit = mean > 1e-3 * mean.max()
    k = len(stack)
    return float(np.sqrt(((stack[0] - mean)[lit] ** 2).mean() * k / (k - 1)) / mean[lit].mean())


def test_small_frames_march_noise_is_lower(renderer, monkeypatch):
    room = BS.halo_room(SIZE)[0]
    more = frames(renderer, room)
    monkeypatch.setattr(frame, "SMALL_FRAME_MARCHES", 0)  # the cap of 32 before
    before = frames(renderer, room)
    noise, old = march_noise(more), march_noise(before)
    assert noise <= 0.7 * old, (noise, old)
    assert noise <= NOISE_MAX, noise
    # More marches change the noise, not the light.
    assert more.mean() == pytest.approx(before.mean(), rel=0.01)
