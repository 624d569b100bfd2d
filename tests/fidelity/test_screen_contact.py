"""The contact test on screen (shaders/contact_trace.glsl, indirect.SCREEN_CONTACT) against
Cycles' indirect light passes (`indirect_aa`) at 128x128, default settings.

The voxel march starts a voxel off the receiver, skips 1.5 voxels and takes the run of set
voxels around its start as the receiver's own, so in area_mesh (4.7 cm voxels) a gap of
1-3 cm round Suzanne's eyes or in her ears lies inside her own voxels and stays open. Her
most concave pixels (a third or more of 48 rays from her surface hit her within 6 cm, 22 px)
were 1.205x Cycles' and the frame's indirect rRMSE 0.095; with the segment's first 1.5
voxels tested against the G-buffer 1.051x and 0.0742 (docs/fidelity.md "Suzanne's creases").

Her brow, eye sockets and cheeks (a tenth or more of the rays hit her within 6 cm: 106 px on
area_mesh, 112 on textured_sun) took the floor's light through her own surface a few mm to
8 cm away while the test counted a point blocked only 0.1 voxel under the seen surface's
plane: 1.055x / 1.039x Cycles' (1.034-1.055 / 1.033-1.049 over four sample patterns and
march seeds); counted at any depth under it (indirect.CONTACT_BIAS 0) 1.021x / 1.011x
(1.007-1.021 / 1.007-1.019; docs/fidelity.md "Suzanne's brow")."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
REACH = 0.06  # metres: a ray from her surface that hits her within this is in a crease
RAYS = 48
DEEP = 0.33  # a pixel in a deep crease: at least this share of its rays hit her
DEEP_MAX = 1.12  # deep creases' ours/Cycles: 1.205 without the contact test, 1.051
AREA_MESH_MAX = 0.082  # indirect-only rRMSE: 0.0950 without the contact test, 0.0742
CREASE = 0.1  # a pixel in a crease (her brow, sockets, cheeks): this share of its rays hit her
CREASE_MAX = 1.03  # creases' ours/Cycles: 1.055 / 1.039 with the 0.1 voxel bias, 1.021 / 1.011


def concavity(sc, mask):
    """Per masked pixel, the share of RAYS cosine-distributed rays from the surface seen
    there that hit Suzanne within REACH."""
    from mathutils import Vector
    dg = bpy.context.evaluated_depsgraph_get()
    origin, d = R.pixel_rays(sc)
    u = np.random.default_rng(1).random((RAYS, 2))
    radius, phi = np.sqrt(u[:, 0]), 2.0 * np.pi * u[:, 1]
    share = np.zeros(mask.shape)
    for j, i in zip(*np.nonzero(mask)):
        hit, p, normal, _, _, _ = sc.ray_cast(dg, Vector(origin), Vector(d[j, i]))
        if not hit:
            continue
        n = np.array(normal) * (-1.0 if np.dot(normal, d[j, i]) > 0 else 1.0)
        a = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        rays = ((radius * np.cos(phi))[:, None] * a + (radius * np.sin(phi))[:, None] * b
                + np.sqrt(1.0 - u[:, 0])[:, None] * n)
        start = Vector(np.array(p) + 1e-4 * n)
        hits = 0
        for ray in rays:
            h, _, _, _, ob, _ = sc.ray_cast(dg, start, Vector(ray), distance=REACH)
            hits += bool(h and ob.name == "Suzanne")
        share[j, i] = hits / RAYS
    return share


def test_suzannes_creases_are_not_brighter_than_cycles(addon):
    ref = R.reference("area_mesh", RES, "indirect_aa")
    ours, sc = R.ours_indirect("area_mesh", RES)
    deep = concavity(sc, R.object_mask(["Suzanne"], erode=0)) >= DEEP
    assert deep.sum() >= 15  # the gaps round her eyes, her ears, the mouth's corners
    ratio = float(ours[deep].sum() / ref[deep].sum())
    err = M.rrmse(ours, ref)
    print(f"deep creases ({deep.sum()} px) {ratio:.3f}x Cycles', rRMSE {err:.4f}")
    assert ratio <= DEEP_MAX, f"Suzanne's deep creases {ratio:.3f}x Cycles'"
    assert err <= AREA_MESH_MAX, f"area_mesh indirect-only rRMSE {err:.4f}"


@pytest.mark.parametrize("scene", ["area_mesh", "textured_sun"])
def test_suzannes_brow_and_cheeks_take_no_light_through_her(addon, scene):
    ref = R.reference(scene, RES, "indirect_aa")
    ours, sc = R.ours_indirect(scene, RES)
    crease = concavity(sc, R.object_mask(["Suzanne"], erode=0)) >= CREASE
    assert crease.sum() >= 80  # her brow, the eye sockets' rims, the cheeks by the muzzle
    lum = np.array([0.2126, 0.7152, 0.0722])
    ratio = float((ours[crease] @ lum).sum() / (ref[crease] @ lum).sum())
    print(f"{scene}: creases ({crease.sum()} px) {ratio:.3f}x Cycles'")
    assert ratio <= CREASE_MAX, f"{scene}: Suzanne's creases {ratio:.3f}x Cycles'"
