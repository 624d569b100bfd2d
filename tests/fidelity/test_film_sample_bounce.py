"""The film's samples' own bounce (rsm_engine/render/sample_gather.py) against Cycles'
indirect light passes (`indirect_aa`) at 128x128, default settings.

At a listed pixel's film samples that lie off the centre's surface (a crease's or a
silhouette's far side) the bounce of a centre a pixel away is not theirs. A 384x384 frame
resolved to 128x128 by the film's window holds the gain (area_mesh 0.0697 -> 0.0510) on
the film's edge pixels alone (0.0512 spliced there), while its pixel centres alone give
none (docs/fidelity.md "The film's samples' own gather"). With those samples gathering
their own bounce, Suzanne under the area light goes 0.0697 -> 0.0625 and the soft light's
floating slab and post 0.0524 -> 0.0444 (without it these bounds fail)."""
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
# indirect-only rRMSE, before -> with the samples' own bounce (one pattern; other march
# seeds move these scenes by +-0.003)
BOUNDS = {"area_mesh": 0.066,  # 0.0697 -> 0.0625
          "soft_light": 0.048}  # 0.0524 -> 0.0444


@pytest.mark.parametrize("scene", sorted(BOUNDS))
def test_film_samples_off_the_centres_surface_take_their_own_bounce(addon, scene):
    ref = R.reference(scene, RES, "indirect_aa")
    ours, _ = R.ours_indirect(scene, RES)
    err = M.rrmse(ours, ref)
    print(f"{scene} indirect-only rRMSE {err:.4f}, mean {ours.mean() / ref.mean():.3f}")
    assert err <= BOUNDS[scene], f"{scene} indirect-only rRMSE {err:.4f}"
    assert abs(ours.mean() / ref.mean() - 1.0) < 0.03
