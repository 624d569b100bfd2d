"""A thin pole's foot on a sunlit floor (shadow_shapes) against Cycles' indirect light passes
(`indirect_aa`) at 128x128, default settings.

The ground under the 6 cm pole's foot holds a bounce peak one or two pixels wide (Cycles
0.110 / 0.103 at the two pixels under it). The listed pixels there are filtered by a plane
fitted over their window; the 5x5 spread the peak over five pixels (the three ground pixels
under the pole's lowest pixel 0.754 of Cycles'), and on small frames the 3x3 window, where
its taps weigh enough, keeps more of it (0.827; indirect.LIST_NARROW, docs/design.md "The
listed pixels' window on small frames").

Beside the foot, the floor left of the pole's lowest pixels is in no lit surface's view but
the pole's edge at grazing: the clusters that mixed those edge texels with the floor behind
them no longer light it through their normals' spread (light_maps.SPREAD_BEHIND); checked on
two sample patterns, as the default one hid most of it."""
import importlib

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
FOOT_MIN = 0.79  # the foot's three ground pixels, ours:Cycles: 0.754 with the 5x5, 0.827
# (0.898 before light_maps.SPREAD_BEHIND, 0.846 with it)
FRAME_MAX = 0.085  # indirect-only rRMSE: 0.0882 with the 5x5, 0.0817


def foot_pixels(sc):
    """The three ground pixels in the row under the pole's lowest pixel, about its column."""
    ids, names = R.object_ids(sc)
    rows, cols = np.nonzero(ids == names.index("Pole"))
    low = rows.min()
    col = int(round(cols[rows == low].mean()))
    assert ids[low - 1, col] == names.index("Ground")
    return (np.full(3, low - 1), np.arange(col - 1, col + 2))


def test_thin_poles_foot_keeps_its_bounce_peak(addon):
    ref = R.reference("shadow_shapes", RES, "indirect_aa")
    ours, sc = R.ours_indirect("shadow_shapes", RES)
    foot = foot_pixels(sc)
    ratio = float(ours[foot].sum() / ref[foot].sum())
    err = M.rrmse(ours, ref)
    print(f"pole's foot {ratio:.3f}x Cycles', rRMSE {err:.4f}")
    assert ratio >= FOOT_MIN, f"the pole's foot {ratio:.3f}x Cycles'"
    assert err <= FRAME_MAX, f"shadow_shapes indirect-only rRMSE {err:.4f}"


# The two ground pixels left of the pole's two lowest pixels (rows from the bottom), beside
# the foot, where a cluster of the pole's lowest edge texels and the floor a few cm behind
# them floated 1-2 cm over the floor and its normals' spread lit it (light_maps.SPREAD_BEHIND,
# docs/design.md "Two surfaces apart in one cluster"). ours:Cycles on the default sample
# pattern / pattern 1: 2.47 / 6.11 with the spread as before (SPREAD_BEHIND 1), 1.41 / 1.39
# now; the frame .0673 / .1016 before, .0646 / .0790 now.
BESIDE_MAX = 1.8
PATTERN_FRAME_MAX = 0.088  # the frame on pattern 1 (indirect.frag PATTERN_SEED)


def beside_foot_pixels(sc):
    """The ground pixels left of the pole's two lowest pixels."""
    ids, names = R.object_ids(sc)
    rows, cols = np.nonzero(ids == names.index("Pole"))
    low = rows.min()
    pixels = [(r, int(cols[rows == r].min()) - 1) for r in (low, low + 1)]
    assert all(ids[p] == names.index("Ground") for p in pixels)
    return tuple(np.array(v) for v in zip(*pixels))


@pytest.mark.parametrize("pattern", [0, 1])
def test_floor_beside_the_poles_foot_takes_no_light_from_the_air(addon, monkeypatch, pattern):
    indirect = importlib.import_module(addon.__name__ + ".rsm_engine.render.indirect")
    if pattern:
        monkeypatch.setitem(indirect.STUDY_DEFINES, "PATTERN_SEED", str(pattern))
    ref = R.reference("shadow_shapes", RES, "indirect_aa")
    ours, sc = R.ours_indirect("shadow_shapes", RES)
    beside = beside_foot_pixels(sc)
    ratio = float(ours[beside].sum() / ref[beside].sum())
    err = M.rrmse(ours, ref)
    print(f"pattern {pattern}: beside the foot {ratio:.3f}x Cycles', rRMSE {err:.4f}")
    assert ratio <= BESIDE_MAX, f"the floor beside the pole's foot {ratio:.3f}x Cycles'"
    assert err <= (FRAME_MAX if pattern == 0 else PATTERN_FRAME_MAX), (
        f"shadow_shapes indirect-only rRMSE {err:.4f} on sample pattern {pattern}")
