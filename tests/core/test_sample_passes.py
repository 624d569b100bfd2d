"""Progressive frames (Settings.sample_pass): passes over a partition of the sample residues,
averaged with weights 1 / modulus, are the frame of all samples (what the viewport's
accumulation relies on to end on F12's frame), and each pass alone is an estimate of it."""
import dataclasses

import numpy as np
import pytest

from rsm_engine.render import Settings
from rsm_engine.render.demo_scene import cornell_box
from rsm_engine.render.errors import RenderError

# The viewport's schedule for 8 shares: 1/8, 1/8, 1/4, 1/2 of the samples.
PARTITION = ((0, 8), (4, 8), (2, 4), (1, 2))


def _combined(renderer, scene, settings):
    return renderer.render(scene, settings).passes["Combined"][..., :3].astype(np.float64)


@pytest.mark.parametrize("downscale, antialiasing", [(4, 1), (1, 1), (4, 2)])
def test_passes_over_a_partition_average_to_the_whole_frame(renderer, downscale,
                                                            antialiasing):
    """The coarse grid with its pixel list, the dense gather and supersampling alike."""
    scene = cornell_box((96, 72))
    whole = Settings(resolution=(96, 72), samples=256, shadow_map_size=256,
                     indirect_downscale=downscale, antialiasing=antialiasing,
                     passes=("Combined",))
    reference = _combined(renderer, scene, whole)
    direct = _combined(renderer, scene, dataclasses.replace(whole, indirect_strength=0.0))
    bounce = reference - direct
    assert bounce.mean() > 0.05 * reference.mean()  # the bounce is a real part of the frame
    mean = np.zeros_like(reference)
    for residue, modulus in PARTITION:
        image = _combined(renderer, scene,
                          dataclasses.replace(whole, sample_pass=(residue, modulus)))
        # Alone, a pass estimates the whole frame: its bounce has the whole bounce's mean.
        assert (image - direct).mean() == pytest.approx(bounce.mean(), rel=0.1)
        assert np.abs(image - reference).max() > 1e-4  # and is not the same picture
        mean += image / modulus
    np.testing.assert_allclose(mean, reference, rtol=1e-5, atol=1e-6)


def test_the_whole_frame_is_the_default(renderer):
    scene = cornell_box((48, 36))
    settings = Settings(resolution=(48, 36), samples=32, shadow_map_size=256)
    a = renderer.render(scene, settings).passes["Combined"]
    b = renderer.render(scene, dataclasses.replace(settings, sample_pass=(0, 1))).passes
    np.testing.assert_array_equal(a, b["Combined"])


@pytest.mark.parametrize("sample_pass", [(1, 1), (-1, 4), (4, 4), (0, 0)])
def test_a_pass_that_does_not_exist_is_refused(renderer, sample_pass):
    scene = cornell_box((16, 16))
    with pytest.raises(RenderError, match="Sample pass"):
        renderer.render(scene, Settings(resolution=(16, 16), sample_pass=sample_pass))
