"""The floor under the lower-left silhouette of shadow_shapes' orange sphere against Cycles'
indirect light passes (`indirect_aa`) at 128x128, default settings.

At a 15-degree sun the bounce map's 512 clusters along the sphere's lower silhouette hold
the sphere's edge and the floor far behind it: two layers (rsm_reduce.frag LAYERS). With
the layer of most flux always kept, the sphere's edge light was mostly dropped there, and
the floor in front of it read 0.95 of Cycles'. With the layer taken by the chance of its
share where the layers lie more than CHANCE_APART sizes apart (light_maps.LAYER_CHANCE on
the 512 level, docs/design.md "The 512 level's layer by chance, where its layers lie
apart") it reads 0.99 (0.97-0.99 over other coins and sample patterns). A layer so taken
keeps its own colour, scaled to the cluster's whole flux: given the whole rgb flux, the
sphere's edge carried the grey floor's light, and the band's blue share was 1.068 of
Cycles' (0.991 now)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
BAND_MIN = 0.965  # ours:Cycles on the band: 0.943 by the majority, 0.987 now (0.97-0.99)
BLUE_SHARE = 0.03  # |ours' blue share of the band's light / Cycles' - 1|: 0.068 with the whole flux
FRAME_MAX = 0.076  # indirect-only rRMSE: 0.0803 by the majority, 0.0711 now (0.069-0.071)


def band_pixels(sc):
    """Ground pixels from 5 rows under to 3 rows over the sphere's lowest pixel, from 5
    columns left of its leftmost pixel to 15 right of it (rows 28-36, columns 80-100)."""
    ids, names = R.object_ids(sc)
    rows, cols = np.nonzero(ids == names.index("Sphere"))
    low, left = rows.min(), cols.min()
    window = np.zeros(ids.shape, bool)
    window[low - 5:low + 4, left - 5:left + 16] = True
    return window & (ids == names.index("Ground"))


def test_floor_under_the_spheres_edge_keeps_its_bounce(addon):
    ref = R.reference("shadow_shapes", RES, "indirect_aa")
    ours, sc = R.ours_indirect("shadow_shapes", RES)
    band = band_pixels(sc)
    ratio = float(ours[band].sum() / ref[band].sum())
    err = M.rrmse(ours, ref)
    print(f"band under the sphere {ratio:.3f}x Cycles', rRMSE {err:.4f}")
    assert ratio >= BAND_MIN, f"the band under the sphere {ratio:.3f}x Cycles'"
    assert err <= FRAME_MAX, f"shadow_shapes indirect-only rRMSE {err:.4f}"


def test_floor_under_the_spheres_edge_keeps_its_colour(addon):
    ref = R.reference("shadow_shapes", RES, "indirect_aa")
    ours, sc = R.ours_indirect("shadow_shapes", RES)
    band = band_pixels(sc)
    share = [float(img[band][:, 2].sum() / img[band].sum()) for img in (ours, ref)]
    print(f"band's blue share {share[0]:.4f}, Cycles' {share[1]:.4f}")
    assert abs(share[0] / share[1] - 1.0) <= BLUE_SHARE, f"blue {share[0]:.4f} / {share[1]:.4f}"
