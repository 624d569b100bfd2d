"""A thin pole's foot on a sunlit floor (shadow_shapes) against Cycles' indirect light passes
(`indirect_aa`) at 128x128, default settings.

The ground under the 6 cm pole's foot holds a bounce peak one or two pixels wide (Cycles
0.110 / 0.103 at the two pixels under it). The listed pixels there are filtered by a plane
fitted over their window; the 5x5 spread the peak over five pixels (the three ground pixels
under the pole's lowest pixel 0.754 of Cycles'), and on small frames the 3x3 window, where
its taps weigh enough, keeps more of it (0.827; indirect.LIST_NARROW, docs/design.md "The
listed pixels' window on small frames")."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
FOOT_MIN = 0.79  # the foot's three ground pixels, ours:Cycles: 0.754 with the 5x5, 0.827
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
