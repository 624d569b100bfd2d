"""The denoise's taps weighed by their normals (shaders/denoise.frag, TAP_COS_*), against
Cycles' indirect light passes (`indirect_aa`) at 128x128, default settings.

A curved surface's irradiance turns with its normal, steeply where its light comes from near
its horizon. At 128x128 the 3x3 denoise window spans 6x6 px, an eighth of Suzanne's head,
and its same-surface test lets normals 26 degrees apart in: area_mesh's Suzanne, lit from
below by the floor, had the faces turned up from it 1.14x Cycles' (1.08x her own mean,
1.06), textured_sun's indirect 0.1016 rRMSE. With the taps weighed by their normals: 1.08
(1.02x her mean) and 0.0946 (docs/fidelity.md "The denoise's normals")."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
LUMA = np.array([0.2126, 0.7152, 0.0722])
UP = 0.5  # a face "turned up": its normal's z above this
UP_STEEPNESS_MAX = 1.05  # up-faces' ours/Cycles over all of Suzanne's: 1.079 unweighed, 1.020
TEXTURED_SUN_MAX = 0.098  # indirect-only rRMSE: 0.1016 unweighed, 0.0946


def indirect(name):
    return R.ours_indirect(name, RES)


def face_normals_z(sc, mask):
    """The z of the face normal (turned to the camera) through each masked pixel centre."""
    from mathutils import Vector
    dg = bpy.context.evaluated_depsgraph_get()
    origin, d = R.pixel_rays(sc)
    z = np.zeros(mask.shape)
    for j, i in zip(*np.nonzero(mask)):
        hit, _, normal, _, _, _ = sc.ray_cast(dg, Vector(origin), Vector(d[j, i]))
        if hit:
            z[j, i] = -normal.z if normal.dot(Vector(d[j, i])) > 0 else normal.z
    return z


def test_suzannes_faces_turned_up_are_not_brighter_than_the_rest(addon):
    ref = R.reference("area_mesh", RES, "indirect_aa")
    ours, sc = indirect("area_mesh")
    suzanne = R.object_mask(["Suzanne"], erode=1)
    up = suzanne & (face_normals_z(sc, suzanne) > UP)
    assert up.sum() > 100  # her brow, crown and the top of her muzzle

    def ratio(m):
        return float((ours[m] @ LUMA).sum() / (ref[m] @ LUMA).sum())

    steepness = ratio(up) / ratio(suzanne)
    print(f"ours/Cycles: faces turned up {ratio(up):.3f}, Suzanne {ratio(suzanne):.3f}")
    assert steepness <= UP_STEEPNESS_MAX, f"faces turned up {steepness:.3f}x her mean"


def test_textured_sun_indirect_matches_cycles(addon):
    ref = R.reference("textured_sun", RES, "indirect_aa")
    ours, _ = indirect("textured_sun")
    err = M.rrmse(ours, ref)
    assert err <= TEXTURED_SUN_MAX, f"textured_sun indirect-only rRMSE {err:.4f}"
