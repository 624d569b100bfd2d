"""Area lights shaded as the whole emitter, against Cycles: the disk_wall scene (a 0.6 m disk
light whose rim is 6 cm from a wall) direct-only. Point-sampled on both sides, shaded as a
cosine emitter at its centre the frame was 0.238 rRMSE off, the wall under the light dark
where it sees the disk past its horizon; as the disk (a 16-gon of its area) 0.023, the rest
being penumbrae and contacts (the shadow filter's). Our default frame (the film) against
Cycles' filtered one: 0.0147 (issue 13's target for direct-only: 0.015)."""
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

RES = 128
DISK_WALL_POINT_MAX = 0.03  # measured 0.023
DISK_WALL_MAX = 0.02  # measured 0.0147


@pytest.mark.parametrize("kind, settings, limit", [
    ("direct", dict(film_samples=1), DISK_WALL_POINT_MAX), ("direct_aa", {}, DISK_WALL_MAX)],
    ids=["point_sampled", "film"])
def test_disk_light_near_a_wall_matches_cycles(addon, kind, settings, limit):
    ref = R.reference("disk_wall", RES, kind)  # first: rendering it builds the scene
    scenes.build("disk_wall", RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0, **settings)
    ours, _ = R.render_to_array(sc)
    err = M.rrmse(ours, ref)
    assert err <= limit, f"disk_wall direct-only rRMSE {err:.4f} vs {kind}"
