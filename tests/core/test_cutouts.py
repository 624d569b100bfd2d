"""Alpha cut-outs (ALPHA): where a material's alpha is under 0.5 the G-buffer shows what is
behind, and the light maps let the light through, so a card cut to a disc casts a disc's
shadow."""
import math

import numpy as np

from rsm_engine.render import ImageTexture, Instance, Material, Scene
from rsm_engine.render.frame import plan_frame

from tests.core.helpers import fast_settings, sun, top_camera
from tests.core.test_textures import textured_quad

N = 64  # the alpha image's texels a side
RADIUS = 0.35  # of the disc kept, in UV units
CARD_Z = 0.5
SUN_E = 3.0
FLOOR, CARD = (0.8, 0.8, 0.8), (0.2, 0.6, 0.1)


def disc_image():
    """A green card's colour with alpha 1 inside a disc of RADIUS about the UV centre."""
    j, i = np.mgrid[0:N, 0:N]
    inside = np.hypot((i + 0.5) / N - 0.5, (j + 0.5) / N - 0.5) < RADIUS
    rgba = np.zeros((N, N, 4), np.float32)
    rgba[..., :3] = CARD
    rgba[..., 3] = inside
    return ImageTexture("Leaf", rgba, "Closest")


def card_scene(card_visible=True, alpha=1.0, image=True):
    """A floor at z = 0 and a 2 m card at CARD_Z under a sun straight down; the card's
    alpha from the disc image (or only the plain ``alpha``)."""
    leaf = disc_image()
    card_material = Material("Leaf", CARD, base_color_texture=leaf,
                             alpha_texture=leaf if image else None, alpha=alpha)
    floor = textured_quad((-2, -2, 0), (4, 0, 0), (0, 4, 0), "Floor")
    card = textured_quad((-1, -1, CARD_Z), (2, 0, 0), (0, 2, 0), "Card")
    return Scene(camera=top_camera(), meshes=[floor, card],
                 instances=[Instance(0, np.eye(4), (0,), name="Floor"),
                            Instance(1, np.eye(4), (1,), name="Card",
                                     visible_camera=card_visible)],
                 materials=[Material("Floor", FLOOR), card_material],
                 lights=[sun(strength=SUN_E)])


def disc_mask(size=64, half_width=2.0, grow=0.0):
    """The pixels of the top view whose centre lies over the card's disc (grown by
    ``grow`` metres)."""
    c = (np.arange(size) + 0.5) / size * 2 * half_width - half_width
    x, y = np.meshgrid(c, c)
    return np.hypot(x, y) < RADIUS * 2.0 + grow


def iou(a, b):
    return float((a & b).sum() / (a | b).sum())


def test_camera_sees_through_the_cut_out(renderer):
    """From above, the card's colour only over the disc, the lit floor around it (past the
    shadow's filtered edge, 0.15 m)."""
    res = renderer.render(card_scene(), fast_settings(indirect_strength=0.0))
    direct = res.passes["Direct"][..., :3]
    card_seen = direct[..., 0] < 0.5 * FLOOR[0] / math.pi * SUN_E
    assert iou(card_seen, disc_mask()) >= 0.95
    floor_lit = FLOOR[0] / math.pi * SUN_E
    np.testing.assert_allclose(direct[~disc_mask(grow=0.15)][:, 0], floor_lit, rtol=0.02)


def test_the_cut_out_card_casts_the_discs_shadow(renderer):
    """The card hidden from the camera: its shadow on the floor is the disc (IoU >= 0.9
    with the disc, the rest of the floor fully lit), and the RSM sees the floor through the
    cut."""
    res = renderer.render(card_scene(card_visible=False), fast_settings(indirect_strength=0.0))
    lit = FLOOR[0] / math.pi * SUN_E
    shadow = res.passes["Direct"][..., 0] < 0.5 * lit
    assert iou(shadow, disc_mask()) >= 0.9
    maps = renderer.capture_light_maps(card_scene(), fast_settings(), 0)
    covered = maps["normal"][..., 3] > 0
    p = maps["position"][covered][:, :3]
    on_card = np.abs(p[:, 2] - CARD_Z) < 1e-3
    assert on_card.any()
    assert np.hypot(p[on_card, 0], p[on_card, 1]).max() < RADIUS * 2.0 + 0.05
    under = (np.hypot(p[:, 0], p[:, 1]) > RADIUS * 2.0 + 0.1) & (np.abs(p[:, :2]).max(axis=1)
                                                                   < 0.9)
    assert under.any() and np.all(np.abs(p[under, 2]) < 1e-3)  # the floor, through the cut


def test_plain_alpha_and_the_variant(renderer):
    """A plain alpha under 0.5 cuts the whole card out (Blender's clip); at 0.5 and above
    nothing is cut; scenes without cut-outs keep the program without ALPHA."""
    lit = FLOOR[0] / math.pi * SUN_E
    gone = renderer.render(card_scene(alpha=0.3, image=False),
                           fast_settings(indirect_strength=0.0)).passes["Direct"]
    np.testing.assert_allclose(gone[..., 0], lit, rtol=0.02)
    kept = renderer.render(card_scene(alpha=0.5, image=False),
                           fast_settings(indirect_strength=0.0)).passes["Direct"]
    np.testing.assert_allclose(kept[18:46, 18:46, 0], CARD[0] / math.pi * SUN_E, rtol=0.02)
    frames = [plan_frame(card_scene(alpha=a, image=False), fast_settings(), 4096, 4096, [])
              for a in (1.0, 0.3)]
    assert ["ALPHA" in f.surface_define() for f in frames] == [False, True]
