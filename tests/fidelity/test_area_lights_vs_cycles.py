"""Area lights shaded as the whole emitter, against Cycles: the disk_wall scene (a 0.6 m disk
light whose rim is 6 cm from a wall) direct-only. Point-sampled on both sides, shaded as a
cosine emitter at its centre the frame was 0.238 rRMSE off, the wall under the light dark
where it sees the disk past its horizon; as the disk (a 16-gon of its area) 0.023, the rest
being penumbrae and contacts (the shadow filter's). Our default frame (the film) against
Cycles' filtered one: 0.0147 (issue 13's target for direct-only: 0.015)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402
from tests.devkit import scenes  # noqa: E402
from tests.devkit.scenes import area_mesh  # noqa: E402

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


# -- penumbrae under a large light (issue 13): the shadow views over the emitter ----------
LUMA = np.array([0.2126, 0.7152, 0.0722])
PENUMBRA_RADIUS = 1.2  # m around the sphere's foot: its shadow's penumbra on the floor
PENUMBRA_MAX = 0.02  # mean |visibility ours - Cycles'| over it; measured 0.008
PENUMBRA_BIAS = 0.01  # mean signed; measured +0.001


def _floor_ground():
    origin, d = R.pixel_rays()
    t = -origin[2] / np.where(np.abs(d[..., 2]) > 1e-9, d[..., 2], -1e-9)
    return origin[None, None, :2] + t[..., None] * d[..., :2]


def _without_shadows(sc):
    for ob in sc.objects:
        if ob.type == 'LIGHT':
            ob.data.use_shadow = False


def test_penumbra_under_a_large_area_light_follows_cycles(addon, samples=None):
    """area_mesh, direct only: on the floor within 1.2 m of the resting sphere's foot,
    where Cycles' visibility (its light over our unshadowed light, the same divisor for
    both) is between 0.05 and 0.95 (the sphere's and Suzanne's penumbrae, 367 px), our
    default frame's visibility differs from Cycles' by at most PENUMBRA_MAX on average
    and is not brighter on average by more than PENUMBRA_BIAS. Measured with the 16
    shadow views over the emitter: mean |diff| 0.008, mean +0.001; PCSS alone (Soft
    Shadow Samples 1): 0.078 and +0.065 (too bright in the penumbrae's outer half)."""
    ref = R.reference("area_mesh", RES, "direct_aa")
    scenes.build("area_mesh", RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0,
                     **({"soft_shadow_samples": samples} if samples else {}))
    ours, _ = R.render_to_array(sc)
    _without_shadows(sc)
    unshadowed, _ = R.render_to_array(sc)
    floor = R.object_mask(["Floor"], erode=1)
    near = floor & (np.linalg.norm(_floor_ground() - np.array(area_mesh.SPHERE_CENTRE[:2]),
                                   axis=-1) < PENUMBRA_RADIUS)
    y0 = np.maximum(unshadowed @ LUMA, 1e-6)
    v_ref, v = ref @ LUMA / y0, ours @ LUMA / y0
    band = near & (v_ref > 0.05) & (v_ref < 0.95)
    diff = v[band] - v_ref[band]
    print(f"penumbra: {band.sum()} px, mean |diff| {np.abs(diff).mean():.4f}, "
          f"mean {diff.mean():+.4f} (visibility)")
    assert band.sum() >= 100
    assert np.abs(diff).mean() <= PENUMBRA_MAX
    assert diff.mean() <= PENUMBRA_BIAS


def test_shadow_views_keep_the_unshadowed_light(addon):
    """The floor of area_mesh alone (Suzanne and the sphere removed) under its 0.8 m light:
    with the 16 shadow views, the frame equals the one with the light's shadow off (no
    self-shadowing of the lit floor: mean within 0.1%, every pixel within 1%)."""
    scenes.build("area_mesh", RES)
    for name in ("Suzanne", area_mesh.SPHERE):
        bpy.data.objects.remove(bpy.data.objects[name])
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0)
    shadowed, _ = R.render_to_array(sc)
    _without_shadows(sc)
    unshadowed, _ = R.render_to_array(sc)
    y, y0 = shadowed @ LUMA, unshadowed @ LUMA
    lit = y0 > 1e-3 * y0.max()
    ratio = y[lit] / y0[lit]
    print(f"unshadowed floor: mean ratio {y.sum() / y0.sum():.5f}, "
          f"range {ratio.min():.4f}..{ratio.max():.4f}")
    assert y.sum() / y0.sum() == pytest.approx(1.0, abs=1e-3)
    assert np.all(np.abs(ratio - 1.0) <= 0.01)


AREA_MESH_MAX = 0.013  # direct-only rRMSE of the default frame vs direct_aa; measured 0.0107


def test_area_mesh_direct_light_matches_cycles(addon):
    """area_mesh direct-only, our default frame against Cycles' filtered one: within issue
    13's 0.015 (measured 0.0107; 0.0185 when every view's box took PCSS's one mean blocker
    depth and only pixels where PCSS's search found a blocker ran the views, 0.060 with
    PCSS alone). Of its squared error 66% is on Suzanne (at 128² mostly her shading: our
    unshadowed light against Cycles'), 18% on the floor near the two."""
    ref = R.reference("area_mesh", RES, "direct_aa")
    scenes.build("area_mesh", RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=0.0)
    ours, _ = R.render_to_array(sc)
    err = M.rrmse(ours, ref)
    print(f"area_mesh direct-only rRMSE {err:.4f}")
    assert err <= AREA_MESH_MAX, f"area_mesh direct-only rRMSE {err:.4f} vs direct_aa"
