"""Small frames march more segments a pixel (frame.SMALL_FRAME_MARCHES, issue 14): below
640x360's grid a frame may march up to SMALL_FRAME_GROUPS = 128 segments a gathered pixel
instead of 32, as long as it marches no more in all than 640x360 does. At 128x128 a pixel
marched 32 where MIN_FRAME_MARCHES asked for 391, and the marches' noise was a large piece of
the picture: Suzanne's indirect light at 128^2 differed by 0.022-0.033 rRMSE from one set of
the marches' random choices to another, 0.012-0.015 with 112 (docs/fidelity.md "Suzanne's
footprint"). The noise is measured as tests/core/test_visible_share.py does: the frame minus
the mean of frames that differ only in MARCH_SEED."""
import math

import pytest

from rsm_engine.render import frame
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


def test_small_frames_march_noise_is_lower(renderer, monkeypatch):
    room = BS.halo_room(SIZE)[0]
    more = BS.march_seed_frames(renderer, room, SIZE, SEEDS)
    monkeypatch.setattr(frame, "SMALL_FRAME_MARCHES", 0)  # the cap of 32 before
    before = BS.march_seed_frames(renderer, room, SIZE, SEEDS)
    noise, old = B.march_noise(more), B.march_noise(before)
    assert noise <= 0.7 * old, (noise, old)
    assert noise <= NOISE_MAX, noise
    # More marches change the noise, not the light.
    assert more.mean() == pytest.approx(before.mean(), rel=0.01)
