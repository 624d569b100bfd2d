"""The contact test on the interpolation grid too (indirect.CONTACT_ON_GRID), against Cycles'
indirect light passes (`indirect_aa`) at 512x512: Suzanne (area_mesh), default settings.

The contact test on screen (contact_trace.glsl) blocks the first voxels of a marched segment
that the voxel march does not see. It ran at the listed pixels only, so a grid pixel beside
one of Suzanne's creases took an unblocked, too bright bounce, and the boundary between
listed and grid pixels showed as a step (the "ear seam"). At 128^2 and 256^2 it moves at most
a few pixels; at 512^2 the pixels it changes (0.1% of the frame) were 1.25x Cycles' and are
1.15x with it, and the frame's rRMSE goes 0.0795 -> 0.0772 (another sample pattern: 1.15x ->
1.04x, 0.0756 -> 0.0744; docs/fidelity.md "The contact test on the grid")."""
import importlib

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 512
# Over the pixels the grid's contact test changes: ours:Cycles 1.146 with it, 1.251 without;
# their error with it at most this share of the error without it (0.68; 0.58 on another
# sample pattern).
MOVED_MAX = 1.20
ERROR_SHARE_MAX = 0.85
FRAME_MAX = 0.085  # the frame's indirect-only rRMSE, a guard: 0.0772 with it (0.0795 without)


def test_contact_test_on_the_grid_darkens_the_grid_pixels_by_creases(addon, monkeypatch):
    indirect = importlib.import_module(addon.__name__ + ".rsm_engine.render.indirect")
    ref = R.reference("area_mesh", RES, "indirect_aa")
    ours, _ = R.ours_indirect("area_mesh", RES)
    monkeypatch.setattr(indirect, "CONTACT_ON_GRID", False)
    without, _ = R.ours_indirect("area_mesh", RES)
    moved = np.abs(ours - without).mean(-1) > 0.01 * ref.mean(-1).max()
    assert moved.sum() >= 50, (f"the grid's contact test changed {moved.sum()} pixels of "
                               f"Suzanne at {RES}x{RES}: is indirect.CONTACT_ON_GRID on?")
    ratio = float(ours[moved].mean() / ref[moved].mean())
    share = M.rrmse(ours[moved], ref[moved]) / M.rrmse(without[moved], ref[moved])
    err = M.rrmse(ours, ref)
    print(f"{moved.sum()} pixels moved: {float(without[moved].mean() / ref[moved].mean()):.3f}x "
          f"-> {ratio:.3f}x Cycles', their error x{share:.2f}; frame rRMSE {err:.4f}")
    assert ratio <= MOVED_MAX, f"the grid pixels by Suzanne's creases {ratio:.3f}x Cycles'"
    assert share <= ERROR_SHARE_MAX, f"their error only x{share:.2f} of that without the test"
    assert err <= FRAME_MAX, f"Suzanne's indirect-only rRMSE {err:.4f} at {RES}x{RES}"
