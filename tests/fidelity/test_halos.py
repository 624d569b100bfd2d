"""Halos (issue 14): in a closed room under a point light with boxes on the floor
(tests/devkit/scenes/halo_room.py), the bounce light in a 10 cm floor band around each
box's base against Cycles' (one-bounce minus direct). Light that passes through a box
shows there. With the screen-space test of before they were 1.59 / 1.93 / 1.40 x Cycles'
(boxes A / B / C): bounce light reached the floor through the boxes. Through the voxel
grid (the default) they were within 10% (0.93 / 0.94 / 0.98), and with the visible share's
own wider filter (share_filter.frag) within 3% (0.97 / 1.00 / 1.02).

The room's indirect-only rRMSE against Cycles' is guarded here too (its references are
point-sampled): 0.041 through the voxels (0.123 with the screen-space test, before the
film; 0.029 with the share's filter against the filtered ones), plus ~10%."""
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import bounce as B  # noqa: E402
from tests.devkit import halos  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
TOLERANCE = 0.06
INDIRECT_MAX = 0.045


@pytest.fixture(scope="module")
def halo_room():
    ref = R.reference("halo_room", RES, "onebounce") - R.reference("halo_room", RES, "direct")
    bands = halos.bands(RES)
    assert all(m.sum() > 30 for m in bands.values()), "each band must span pixels"
    return ref, bands


def bounce(**settings):
    from tests.fidelity.test_scenes_vs_cycles import render_ours
    return render_ours("halo_room", **settings) - render_ours("halo_room", indirect_strength=0.0,
                                                              **settings)


def band_ratios(halo_room, **settings):
    ref, bands = halo_room
    return B.halo_ratios(bounce(**settings), ref, bands)


def test_halos_match_cycles(addon, halo_room):
    ratios = band_ratios(halo_room)
    assert all(abs(r - 1) <= TOLERANCE for r in ratios.values()), ratios


def test_screen_space_occlusion_leaves_the_halos(addon, halo_room):
    """What the test measures: light through the boxes, which the camera cannot see."""
    ratios = band_ratios(halo_room, occlusion_method='SCREEN')
    assert min(ratios.values()) > 1.3, ratios


def test_halo_room_indirect_regression_guard(addon, halo_room):
    err = M.rrmse(bounce(), halo_room[0])
    assert err <= INDIRECT_MAX, f"halo room: indirect-only rRMSE {err:.4f}"
