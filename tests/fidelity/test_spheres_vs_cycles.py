"""Issue 15's sphere rows (tests/devkit/scenes/spheres.py: roughness 0.1-0.9, a dielectric and
a metal row) through our engine against Cycles, direct light only: the frame's rRMSE, the
highlights included, and each sphere's highlight (its peak's position and value).

Both sides are point-sampled (one sample at each pixel centre: the `direct` reference kind,
our Anti-Aliasing 1), so that silhouettes fall on the same pixels; once the film's
anti-aliasing lands, the `direct_aa` kind is the one to judge the default frame against.
"""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import spheres  # noqa: E402

RES = 128
FRAME_MAX = 0.03  # issue 15
PEAK_PIXELS = 1  # the peak's position, in pixels (either axis)
PEAK_VALUE = 0.10  # its value, relative, for roughness >= 0.2


def render_ours(name):
    scenes.build(name, RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0)
    px, _ = R.render_to_array(sc)
    return px, sc


@pytest.mark.parametrize("name", ["spheres_spot", "spheres_area"])
def test_sphere_rows_match_cycles_direct(addon, name):
    ref = R.reference(name, RES, "direct")  # first: rendering it builds the scene anew
    ours, sc = render_ours(name)
    err = M.rrmse(ours, ref)
    report = [f"{name}: frame rRMSE {err:.4f}"]
    bad = []
    for (kind, r), mask in spheres.sphere_masks(sc).items():
        (pc, vc), (po, vo) = M.highlight_peak(ref, mask), M.highlight_peak(ours, mask)
        shift = max(abs(pc[0] - po[0]), abs(pc[1] - po[1]))
        report.append(f"  {kind} {r}: rRMSE {M.rrmse(ours, ref, mask):.4f}, peak {vo:.3f} / "
                      f"{vc:.3f} = {vo / vc:.3f} at {shift} px")
        if r >= 0.2 and (shift > PEAK_PIXELS or abs(vo / vc - 1) > PEAK_VALUE):
            bad.append(f"{kind} {r}")
    print("\n".join(report))
    assert err <= FRAME_MAX, f"{name}: direct-only rRMSE {err:.4f} > {FRAME_MAX}"
    assert not bad, f"{name}: highlights off for {bad}"
