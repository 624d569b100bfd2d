"""The voxel occlusion's visible share (issue 14, indirect.frag, share_filter.frag): each
gathered cell marches a dozen segments, so its share of visible light is noisy, and over
the denoise's 3x3-7x7 window that noise read as smoke-like blotches on floors and walls
near occluders at 4x exposure. The share is now averaged over its own wider window.

The noise is measured as the frame minus the mean of frames that differ only in the
marches' random choices (indirect.frag's MARCH_SEED, as scripts/study_march_noise.py), so
the gather's own error cancels: on the core halo room (boxes on a floor under a point
light) at 320x240."""
import pytest

from rsm_engine.render import indirect
from tests.devkit import bounce as B
from tests.devkit import bounce_scenes as BS

SIZE = (320, 240)
SEEDS = 4
# Measured with 8 seeds: 0.0130 of the mean through the share's filter, 0.0238 with the
# denoise's window alone (the light's mean the same within 0.04%); plus 25%.
NOISE_MAX = 0.016


@pytest.fixture(scope="module")
def room():
    return BS.halo_room(SIZE)[0]


def test_share_filter_lowers_the_march_noise_and_keeps_the_light(renderer, room, monkeypatch):
    filtered = BS.march_seed_frames(renderer, room, SIZE, SEEDS)
    monkeypatch.setattr(indirect, "SHARE_FILTER", False)
    window = BS.march_seed_frames(renderer, room, SIZE, SEEDS)
    noise, before = B.march_noise(filtered), B.march_noise(window)
    assert noise <= 0.7 * before, (noise, before)
    assert noise <= NOISE_MAX, noise
    # Averaging the share over a wider window moves no light from one surface to another.
    assert filtered.mean() == pytest.approx(window.mean(), rel=0.01)


def test_share_radius_follows_the_grid():
    assert indirect.share_radius(60) == 4    # 320x240 on its grid of 60 rows
    assert indirect.share_radius(270) == 8   # 1920x1080 at 1/4
    assert indirect.share_radius(20) == 3
    assert indirect.share_radius(2000) == 8  # the cap keeps the pass cheap

