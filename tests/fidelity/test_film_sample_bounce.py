"""The film's samples' own bounce (rsm_engine/render/sample_gather.py) against Cycles'
indirect light passes (`indirect_aa`) at 128x128, default settings.

At a listed pixel's film samples that lie off the centre's surface (a crease's or a
silhouette's far side) the bounce of a centre a pixel away is not theirs. A 384x384 frame
resolved to 128x128 by the film's window holds the gain (area_mesh 0.0697 -> 0.0510) on
the film's edge pixels alone (0.0512 spliced there), while its pixel centres alone give
none (docs/fidelity.md "The film's samples' own gather"). With those samples gathering
their own bounce, Suzanne under the area light goes 0.0697 -> 0.0625 and the soft light's
floating slab and post 0.0524 -> 0.0444 (without it these bounds fail).

On frames of at least sample_gather.NEIGHBOUR_ROWS rows a sample gathers no bounce of its own
where the neighbouring centre the composite takes for it lies on its surface: at 256x256
that leaves 5% of the receivers (area_mesh 1964 -> 94, soft_light 955 -> 67) for indirect
rRMSE .0625 -> .0632 and .0383 -> .0371; at 1080p Cornell 21,720 -> 638."""
import importlib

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


LARGE_RES = 256
# receivers with the neighbour rule / without (.048 / .070 measured), and the rRMSE it may add
RECEIVERS_SHARE_MAX = 0.15
ADDED_MAX = 0.002  # +.0007 / -.0012 measured


@pytest.mark.parametrize("scene", sorted(BOUNDS))
def test_larger_frames_gather_only_the_samples_no_neighbouring_centre_serves(addon, scene,
                                                                            monkeypatch):
    gather = importlib.import_module(addon.__name__ + ".rsm_engine.render.sample_gather")
    prepare, counts = gather.prepare, []

    def counted(*args, **kwargs):
        prepare(*args, **kwargs)
        counts.append(sum(one.count for one, _ in gather._state.get("lists", {}).values()))

    monkeypatch.setattr(gather, "prepare", counted)
    assert LARGE_RES >= gather.NEIGHBOUR_ROWS > RES
    ref = R.reference(scene, LARGE_RES, "indirect_aa")
    ours, _ = R.ours_indirect(scene, LARGE_RES)
    with_rule = max(counts)
    counts.clear()
    monkeypatch.setattr(gather, "NEIGHBOUR_ROWS", 1 << 30)
    every, _ = R.ours_indirect(scene, LARGE_RES)
    without_rule = max(counts)
    err, err_every = M.rrmse(ours, ref), M.rrmse(every, ref)
    print(f"{scene} {LARGE_RES}^2: receivers {without_rule} -> {with_rule}, indirect-only "
          f"rRMSE {err_every:.4f} -> {err:.4f}")
    assert without_rule > 0 and with_rule <= RECEIVERS_SHARE_MAX * without_rule
    assert err <= err_every + ADDED_MAX, f"{scene} rRMSE {err_every:.4f} -> {err:.4f}"
