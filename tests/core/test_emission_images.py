"""Images into Emission Color: the G-buffer (centres and the film's samples) reads the texel
at the surface's UVs times Emission Strength, decoded as the base colour's image is (sRGB or
linear); it adds to the reflected light in Combined only, and scenes without one compile
EMISSION_MAP out."""
import numpy as np
import pytest

from rsm_engine.render import ImageTexture, Instance, Material, Scene, Settings

from tests.core.helpers import fast_settings, spot, top_camera
from tests.core.test_textures import textured_quad

# 2 x 2 texels, rows bottom-up, as 8-bit values
TEXELS = np.array([[(255, 64, 0), (0, 128, 255)], [(32, 255, 96), (200, 200, 200)]], np.uint8)
QUARTERS = {(0, 0): (slice(3, 21), slice(3, 21)), (0, 1): (slice(3, 21), slice(27, 45)),
            (1, 0): (slice(27, 45), slice(3, 21)), (1, 1): (slice(27, 45), slice(27, 45))}


def srgb_to_linear(c):
    c = np.asarray(c, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def glowing_floor(material, lights=()):
    mesh = textured_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    return Scene(camera=top_camera(), meshes=[mesh], instances=[Instance(0, np.eye(4), (0,))],
                 materials=[material], lights=list(lights))


def image(srgb=True):
    return ImageTexture("Glow", TEXELS, "Closest", srgb=srgb)


@pytest.mark.parametrize("srgb", [True, False], ids=["sRGB", "linear"])
@pytest.mark.parametrize("film", [False, True], ids=["centres", "film"])
def test_each_texel_emits_its_colour_times_the_strength(renderer, srgb, film):
    """No light, black base: Combined in each quarter is the texel's decoded colour x 3
    (within the GPU's 8-bit sRGB decode: 0.5%, 0.1% of full scale near black)."""
    material = Material("Glow", (0.0, 0.0, 0.0), (0.5, 0.5, 0.5), 3.0,
                        emission_texture=image(srgb))
    kw = dict(resolution=(48, 48), indirect_strength=0.0)
    if film:
        kw["film_samples"] = Settings().film_samples
    combined = renderer.render(glowing_floor(material), fast_settings(**kw)).passes["Combined"]
    for (j, i), (ys, xs) in QUARTERS.items():
        want = (srgb_to_linear(TEXELS[j, i]) if srgb else TEXELS[j, i] / 255.0) * 3.0
        got = combined[ys, xs, :3].reshape(-1, 3)
        np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=6e-3,
                                   atol=1e-3 * 3.0, err_msg=f"texel {j, i}")


def test_emission_image_adds_to_the_reflected_light(renderer):
    """Under a spot, the emitting floor is the plain floor plus its emission, and the
    Direct pass does not see the emission."""
    light = spot((0.7, 0.4, 2.0), power=800.0, size_deg=170.0, blend=0.0, cast_shadow=False)
    kw = dict(resolution=(48, 48), indirect_strength=0.0, passes=["Combined", "Direct"])
    glow = Material("Glow", (0.5, 0.5, 0.5), (0.5, 0.5, 0.5), 2.0, emission_texture=image())
    lit = renderer.render(glowing_floor(glow, [light]), fast_settings(**kw)).passes
    plain = renderer.render(glowing_floor(Material("Plain", (0.5, 0.5, 0.5)), [light]),
                            fast_settings(**kw)).passes
    np.testing.assert_allclose(lit["Direct"], plain["Direct"], rtol=1e-5, atol=1e-6)
    for (j, i), (ys, xs) in QUARTERS.items():
        added = lit["Combined"][ys, xs, :3] - plain["Combined"][ys, xs, :3]
        want = srgb_to_linear(TEXELS[j, i]) * 2.0
        np.testing.assert_allclose(added.reshape(-1, 3),
                                   np.broadcast_to(want, (added.size // 3, 3)),
                                   rtol=6e-3, atol=1e-3 * 2.0, err_msg=f"texel {j, i}")


def test_zero_strength_or_no_image_compiles_the_variant_out(renderer):
    """An image with strength 0 emits nothing (Combined black), and the frame plans no
    EMISSION_MAP; a plain emission colour keeps today's path."""
    from rsm_engine.render.frame import plan_frame
    off = Material("Off", (0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 0.0, emission_texture=image())
    plain = Material("Plain", (0.0, 0.0, 0.0), (1.0, 0.5, 0.25), 2.0)
    for material, mapped in ((off, False), (plain, False),
                             (Material("On", (0, 0, 0), (1, 1, 1), 1.0,
                                       emission_texture=image()), True)):
        frame = plan_frame(glowing_floor(material), Settings(resolution=(48, 48)), 4096, 4096,
                           [])
        assert frame.emission_mapped is mapped
        assert ("EMISSION_MAP" in frame.emission_map_define()) is mapped
    combined = renderer.render(glowing_floor(off), fast_settings(resolution=(48, 48)))
    assert np.abs(combined.passes["Combined"][..., :3]).max() == 0.0
