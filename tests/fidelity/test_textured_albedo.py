"""textured_sun's images against Cycles' Diffuse Color and indirect light passes
(`indirect_aa`, 128x128, default settings).

Cycles interpolates an 8-bit sRGB image's bytes and decodes afterwards, and its window
averages point samples over each pixel's own footprint. Read as a GL sRGB texture (each
texel decoded first, one isotropic read at the footprint's longer axis, and the same read
at the film's samples) Suzanne's albedo was 1.008 and the cube's 1.015 of Cycles' mean
(rRMSE 0.0445 / 0.0564), and the indirect light 0.0695 rRMSE, mean 1.019. Read as Cycles
reads them (docs/design.md "Image textures"): 0.998 / 1.003 (0.040 / 0.041) and 0.0620,
mean 1.009 (docs/fidelity.md "Image textures as Cycles reads them"). A pixel centre's
read as a 3x3 grid over the middle 0.8 of the pixel rather than one read (surface.glsl
image_rgb): 0.034 / 0.036, indirect 0.0624 -> 0.0597 (docs/fidelity.md "The pixel
centre's texture read"; without these changes the bounds fail)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from tests.devkit import exr, scenes  # noqa: E402
from tests.devkit import metrics as M  # noqa: E402
from tests.devkit import reference as R  # noqa: E402

RES = 128
ALBEDO_RRMSE = {"Suzanne": 0.037, "Cube": 0.038}  # 0.0445 / 0.0564 -> 0.0399 / 0.0410 -> 0.0342 / 0.0359
INDIRECT_RRMSE = 0.0610  # 0.0695 -> 0.0624 -> 0.0597 (four patterns: 0.0702 -> 0.0623 -> 0.0595)


def test_textured_albedo_and_bounce_match_cycles(addon, tmp_path):
    cycles = R.reference("textured_sun", RES, "indirect_aa")
    reference = exr.read_passes(R.reference_path("textured_sun", RES, "indirect_aa"))
    cycles_albedo = exr.rgb(reference, "Diffuse Color")
    scenes.build("textured_sun", RES)
    sc = bpy.context.scene
    R.configure_ours(sc, indirect_strength=1.0)
    sc.view_layers[0].use_pass_diffuse_color = True
    path = tmp_path / "ours.exr"
    R.set_exr_output(sc, str(path))
    R.set_light_passes_output(sc)
    bpy.ops.render.render(write_still=True)
    passes = exr.read_passes(str(path))
    albedo, lit = exr.rgb(passes, "Diffuse Color"), exr.rgb(passes, "Combined")
    R.configure_ours(sc, indirect_strength=0.0)
    bpy.ops.render.render(write_still=True)
    ours = lit - exr.rgb(exr.read_passes(str(path)), "Combined")
    ids, names = R.object_ids(sc)
    for name, bound in ALBEDO_RRMSE.items():
        m = ids == names.index(name)
        err = M.rrmse(albedo[m], cycles_albedo[m])
        mean = albedo[m].mean() / cycles_albedo[m].mean()
        print(f"{name} albedo rRMSE {err:.4f}, mean {mean:.4f}")
        assert err <= bound
        assert abs(mean - 1.0) < 0.005
    err = M.rrmse(ours, cycles)
    print(f"indirect rRMSE {err:.4f}, mean {ours.mean() / cycles.mean():.4f}")
    assert err <= INDIRECT_RRMSE
    assert np.isfinite(ours).all() and abs(ours.mean() / cycles.mean() - 1.0) < 0.015
