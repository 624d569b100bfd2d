"""Area lights shaded as the whole emitter, against Cycles: the disk_wall scene (a 0.6 m disk
light whose rim is 6 cm from a wall) direct-only, both point-sampled. Shaded as a cosine
emitter at its centre the frame was 0.238 rRMSE off, the wall under the light dark where it
sees the disk past its horizon; as the disk (a 16-gon of its area) 0.023, the rest being
penumbrae and contacts (the shadow filter's)."""
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402

RES = 128
DISK_WALL_MAX = 0.03  # measured 0.023


def test_disk_light_near_a_wall_matches_cycles(addon):
    ref = R.reference("disk_wall", RES, "direct")  # first: rendering it builds the scene
    scenes.build("disk_wall", RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0)
    ours, _ = R.render_to_array(sc)
    err = M.rrmse(ours, ref)
    assert err <= DISK_WALL_MAX, f"disk_wall direct-only rRMSE {err:.4f}"
