"""Images into Roughness and Metallic: the G-buffer, the film's samples and the light maps set
the closures up per pixel (PIXEL_CLOSURES) from the image's gray value, so each texel's
patch of a surface is shaded as the plain material of that value is."""
import math

import numpy as np
import pytest

from rsm_engine.render import ImageTexture, Instance, Material, Scene, Settings
from rsm_engine.render.scene import GRAY_WEIGHTS

from tests.core.helpers import fast_settings, spot, top_camera
from tests.core.test_textures import textured_quad

BASE = (0.9, 0.6, 0.3)
# 2 x 2 texels, rows bottom-up, in colours whose gray differs from each channel
ROUGH_TEXELS = np.array([[(0.1, 0.2, 0.9), (0.3, 0.3, 0.3)],
                         [(0.9, 0.6, 0.2), (0.05, 0.15, 0.1)]], np.float32)
METAL_TEXELS = np.array([[(0.0, 0.0, 0.0), (1.0, 1.0, 1.0)],
                         [(0.2, 0.6, 0.4), (1.0, 0.9, 0.8)]], np.float32)
QUARTERS = ("bottom left", "bottom right", "top left", "top right")


def floor(material, light):
    mesh = textured_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    return Scene(camera=top_camera(), meshes=[mesh], instances=[Instance(0, np.eye(4), (0,))],
                 materials=[material], lights=[light])


def light():
    return spot((0.7, 0.4, 2.0), power=800.0, size_deg=170.0, blend=0.0, cast_shadow=False)


def textured_material():
    return Material("Textured", BASE, specular_ior_level=0.5,
                    roughness_texture=ImageTexture("Rough", ROUGH_TEXELS, "Closest"),
                    metallic_texture=ImageTexture("Metal", METAL_TEXELS, "Closest"))


def plain(texel) -> Material:
    """The untextured material of one texel's gray values."""
    j, i = texel
    return Material("Plain", BASE, specular_ior_level=0.5,
                    roughness=float(ROUGH_TEXELS[j, i] @ GRAY_WEIGHTS),
                    metallic=float(METAL_TEXELS[j, i] @ GRAY_WEIGHTS))


def quarter_slices(size):
    h = size // 2
    lo, hi = slice(3, h - 3), slice(h + 3, size - 3)
    return {"bottom left": (lo, lo), "bottom right": (lo, hi), "top left": (hi, lo),
            "top right": (hi, hi)}


@pytest.mark.parametrize("film", [False, True], ids=["centres", "film"])
def test_each_texel_shades_as_the_plain_material_of_its_gray(renderer, film):
    """Under a spot, pixel by pixel inside each quarter, the textured floor's Combined,
    Diffuse and Glossy Direct equal those of the plain material of that texel's values
    (the material table's path), through the film too."""
    passes = ["Combined", "Diffuse Direct", "Glossy Direct"]
    kw = dict(resolution=(48, 48), indirect_strength=0.0, passes=passes)
    if film:
        kw["film_samples"] = Settings().film_samples
    textured = renderer.render(floor(textured_material(), light()), fast_settings(**kw))
    texels = {"bottom left": (0, 0), "bottom right": (0, 1), "top left": (1, 0),
              "top right": (1, 1)}
    glossy_seen = 0.0
    for where, (ys, xs) in quarter_slices(48).items():
        want = renderer.render(floor(plain(texels[where]), light()), fast_settings(**kw))
        for name in passes:
            got, ref = textured.passes[name][ys, xs, :3], want.passes[name][ys, xs, :3]
            np.testing.assert_allclose(got, ref, rtol=3e-3, atol=2e-4 * ref.max(),
                                       err_msg=f"{where} {name}")
        glossy_seen = max(glossy_seen, float(ref.max()))
    assert glossy_seen > 0.05  # the highlights are there to be compared


def flux_per_area(maps) -> dict:
    """The RSM's reflected flux per unit area, averaged over the texels that see each
    quarter of the floor (by their world position, 0.2 m from the quarters' borders)."""
    position, flux = maps["position"], maps["flux"][..., :3]
    x, y = position[..., 0], position[..., 1]
    covered = (maps["normal"][..., 3] > 0) & (np.abs(x) > 0.2) & (np.abs(y) > 0.2) \
        & (np.abs(x) < 1.8) & (np.abs(y) < 1.8)
    per_area = flux / np.maximum(position[..., 3:4], 1e-12)
    out = {}
    for where, (top, right) in zip(QUARTERS, ((0, 0), (0, 1), (1, 0), (1, 1))):
        mask = covered & ((y > 0) == bool(top)) & ((x > 0) == bool(right))
        assert mask.sum() > 20, where
        out[where] = per_area[mask].mean(axis=0)
    return out


def test_light_maps_take_each_texels_diffuse_weight(renderer):
    """The RSM's flux over each quarter is the plain material's: nothing where the image
    says metal, (1 - metallic) times the dielectric's diffuse elsewhere."""
    settings = fast_settings()
    got = flux_per_area(renderer.capture_light_maps(floor(textured_material(), light()),
                                                    settings, 0))
    texels = dict(zip(QUARTERS, ((0, 0), (0, 1), (1, 0), (1, 1))))
    for where, texel in texels.items():
        want = flux_per_area(renderer.capture_light_maps(floor(plain(texel), light()),
                                                         settings, 0))[where]
        np.testing.assert_allclose(got[where], want, rtol=5e-3, err_msg=where)
    assert np.all(got["bottom right"] < 1e-6)  # metallic 1
    assert got["bottom left"].min() > 0.01
    assert got["top left"][0] < 0.9 * got["bottom left"][0]  # partly metal


def test_the_variant_is_compiled_only_where_an_image_drives_a_closure(renderer):
    """Plain materials keep the material table's programs; an image into Roughness or
    Metallic of a specular scene selects PIXEL_CLOSURES."""
    from rsm_engine.render.frame import plan_frame
    plain_scene = floor(plain((0, 0)), light())
    textured_scene = floor(textured_material(), light())
    frames = [plan_frame(s, fast_settings(), 4096, 4096, []) for s in (plain_scene,
                                                                      textured_scene)]
    assert [f.surface_define() for f in frames] == [{}, {"PIXEL_CLOSURES": 1}]
    assert math.isclose(textured_material().metallic_texture.mean_gray(),
                        float(np.mean(METAL_TEXELS @ GRAY_WEIGHTS)), rel_tol=1e-6)
