"""Image textures on the base colour: read at the mesh's UVs by the camera (G-buffer) and
by the light (the RSM's flux, so the bounce takes the texture's colours)."""
import math

import numpy as np
import pytest

from rsm_engine.render import Camera, ImageTexture, Instance, Material, Mesh, Scene
from rsm_engine.render.demo_scene import quad
from rsm_engine.render.transforms import look_at, orthographic, perspective

from tests.core import srgb_model
from tests.core.helpers import fast_settings, sun, top_camera

RED, GREEN, BLUE, WHITE = (0.8, 0, 0), (0, 0.8, 0), (0, 0, 0.8), (0.8, 0.8, 0.8)
SUN_E = 3.0


def textured_quad(corner, edge_u, edge_v, name):
    """quad() with UVs (0, 0) ... (1, 1) from its corner along edge_u and edge_v."""
    q = quad(corner, edge_u, edge_v, name)
    return Mesh(q.name, q.positions, q.normals, q.indices, q.material_indices,
                uvs=[(0, 0), (1, 0), (1, 1), (0, 1)])


def checker(interpolation="Closest"):
    """2 x 2 texels, rows bottom-up: red, green / blue, white."""
    return ImageTexture("Checker", np.array([[RED, GREEN], [BLUE, WHITE]], np.float32),
                        interpolation=interpolation)


def floor_scene(image, camera=None, extra=()):
    floor = textured_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    meshes = [floor] + [m for m, _ in extra]
    instances = [Instance(0, np.eye(4), (0,), name="Floor")]
    for i, (mesh, kw) in enumerate(extra, start=1):
        instances.append(Instance(i, np.eye(4), (1,), name=mesh.name, **kw))
    materials = [Material("Textured", (0.5, 0.5, 0.5), base_color_texture=image),
                 Material("White", WHITE)]
    return Scene(camera=camera or top_camera(), meshes=meshes, instances=instances,
                 materials=materials, lights=[sun(strength=SUN_E)])


def quadrant_means(image):
    h, w = image.shape[:2]
    q = lambda ys, xs: image[ys, xs].reshape(-1, image.shape[2]).mean(axis=0)
    lo_y, hi_y, lo_x, hi_x = slice(4, h // 2 - 4), slice(h // 2 + 4, h - 4), \
        slice(4, w // 2 - 4), slice(w // 2 + 4, w - 4)
    return {"bottom left": q(lo_y, lo_x), "bottom right": q(lo_y, hi_x),
            "top left": q(hi_y, lo_x), "top right": q(hi_y, hi_x)}


def test_camera_sees_the_texture_at_its_uvs(renderer):
    """Sunlit floor, top view: each quarter has its texel's albedo / pi * E, exactly."""
    out = renderer.render(floor_scene(checker()), fast_settings(indirect_strength=0.0))
    means = quadrant_means(out.passes["Direct"][..., :3])
    for where, albedo in {"bottom left": RED, "bottom right": GREEN, "top left": BLUE,
                          "top right": WHITE}.items():
        np.testing.assert_allclose(means[where], np.array(albedo) / math.pi * SUN_E,
                                   atol=2e-3, err_msg=where)


def test_linear_interpolation_blends_between_texel_centres(renderer):
    out = renderer.render(floor_scene(checker("Linear")), fast_settings(indirect_strength=0.0))
    direct = out.passes["Direct"][..., :3]
    h, w = direct.shape[:2]
    centre = direct[h // 2 - 1:h // 2 + 1, w // 2 - 1:w // 2 + 1].reshape(-1, 3).mean(axis=0)
    mean_albedo = np.mean([RED, GREEN, BLUE, WHITE], axis=0)
    np.testing.assert_allclose(centre, mean_albedo / math.pi * SUN_E, atol=0.01)


def test_bounce_carries_the_texture_colours(renderer):
    """A white ceiling 0.5 m over the floor (it casts no shadow), seen from below: over the
    red and blue half of the texture the bounce is red and blue, and over the middle its
    colour is the mean of what the floor reflects there."""
    image = ImageTexture("Halves", np.array([[RED, BLUE]], np.float32), "Closest")
    ceiling = quad((-2, -2, 0.5), (0, 4, 0), (4, 0, 0), "Ceiling")  # faces down
    camera = Camera(look_at((0, 0, 0.25), (0, 0, 1), (0, 1, 0)),
                    orthographic(-2, 2, -2, 2, 0.01, 10), 0.01, 10.0)
    scene = floor_scene(image, camera, extra=[(ceiling, dict(cast_shadow=False))])
    out = renderer.render(scene, fast_settings(samples=256, resolution=(64, 64)))
    indirect = out.passes["Indirect"][..., :3]
    assert out.passes["Direct"][..., :3].max() == 0.0  # the ceiling faces away from the sun
    # Looking up, +x is on the image's left: x < 0 (red on the floor) is the right half.
    over_red, over_blue = indirect[24:40, 44:56].mean(axis=(0, 1)), \
        indirect[24:40, 8:20].mean(axis=(0, 1))
    assert over_red[0] > 3 * over_red[2] and over_red[1] == 0.0
    assert over_blue[2] > 3 * over_blue[0] and over_blue[1] == 0.0
    middle = indirect[24:40, 31:33].mean(axis=(0, 1))
    assert middle[0] == pytest.approx(middle[2], rel=0.1)


def srgb_floor(pixels, extension="EXTEND"):
    image = ImageTexture("Bytes", pixels, interpolation="Linear", extension=extension,
                         srgb=True)
    return floor_scene(image)


def test_srgb_bytes_are_interpolated_before_they_are_decoded(renderer):
    """Cycles interpolates an 8-bit sRGB image's bytes and decodes the result
    (srgb_model.py). Two texels, 38 and 242, magnified over the floor: each pixel column
    has decode(the bytes' blend) / pi * E, which halfway is 0.26 against the 0.45 of
    decoding first."""
    pixels = np.array([[[38] * 3, [242] * 3]], np.uint8)
    out = renderer.render(srgb_floor(pixels), fast_settings(indirect_strength=0.0))
    column = out.passes["Direct"][8:56, :, 0].mean(axis=0) / (SUN_E / math.pi)
    x = -2.0 + (np.arange(64) + 0.5) / 16.0
    f = np.clip((x + 2.0) / 4.0 * 2.0 - 0.5, 0.0, 1.0)  # EXTEND: flat beyond the centres
    a, b = 38 / 255.0, 242 / 255.0
    # the blend to within the byte the GL's filter rounds it to (llvmpipe)
    np.testing.assert_allclose(srgb_model.srgb_encode(column), (1 - f) * a + f * b,
                               atol=1.01 / 255)
    decoded_first = (1 - f) * srgb_model.srgb_decode(a) + f * srgb_model.srgb_decode(b)
    assert np.abs(column - decoded_first)[28:36].min() > 0.15


def test_minified_srgb_bytes_keep_the_mean_of_cycles_point_values(renderer):
    """Blocks of 4 texels from 0.15 to 0.9, 5 texels a pixel (the levels from 1 are read):
    the floor's mean albedo is Cycles' point values' mean (within 1%), where decoding the
    texels before filtering (a GL sRGB texture's own levels) gives 7.7% more."""
    rng = np.random.default_rng(5)
    base = np.kron(rng.integers(0, 2, (80, 80)), np.ones((4, 4)))[..., None]
    value = 0.15 + 0.75 * base + rng.uniform(-0.05, 0.05, (320, 320, 3))
    pixels = np.round(np.clip(value, 0, 1) * 255).astype(np.uint8)
    out = renderer.render(srgb_floor(pixels, "REPEAT"), fast_settings(indirect_strength=0.0))
    albedo = out.passes["Direct"][..., :3].mean() / (SUN_E / math.pi)
    cycles = srgb_model.cell_means(pixels).mean()
    assert albedo == pytest.approx(cycles, rel=0.01)
    assert srgb_model.srgb_decode(pixels / 255.0).mean() > 1.06 * cycles


def test_a_grazing_texture_is_read_along_its_footprint(renderer):
    """sRGB stripes 32 texels wide across u (bytes 124 / 231: 0.2 / 0.8), 1024 texels over
    the 4 m floor seen from 0.5 m up, so that on its far rows a pixel's footprint is several
    times longer along the stripes than across: read along the footprint those rows keep
    the stripes' own albedo (5th / 95th percentiles 0.203 / 0.796); one read at the longer
    axis' level blurred them across (0.266 / 0.732)."""
    u = np.arange(1024) // 32 % 2
    pixels = np.repeat(np.where(u, 231, 124)[None, :, None], 1024, axis=0).repeat(3, axis=2)
    image = ImageTexture("Stripes", pixels.astype(np.uint8), interpolation="Linear", srgb=True)
    camera = Camera(look_at((0, -2.5, 0.5), (0, 0, 0), (0, 0, 1)),
                    perspective(0.5, 0.1, 100), 0.1, 100.0)
    out = renderer.render(floor_scene(image, camera), fast_settings(indirect_strength=0.0))
    albedo = out.passes["Direct"][..., 0] / (SUN_E / math.pi)
    far = albedo[32:40]
    far = far[far > 0.0]  # the floor's far rows (beyond it, nothing)
    lo, hi = np.percentile(far, [5, 95])
    dark, light = srgb_model.srgb_decode(np.array([124, 231]) / 255.0)
    assert lo == pytest.approx(dark, abs=0.03) and hi == pytest.approx(light, abs=0.03)
