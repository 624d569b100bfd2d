"""Material preview spheres in a real Blender window (Xvfb): Properties > Material > Preview.

Opt-in: see tests/gui/support.py (BLENDER, BLENDER_GUI_EXEC) and docs/gui_tests.md.
The engine sets bl_use_preview, so Blender renders the preview with RSM + VSM itself (not
EEVEE). tests/gui/drive_preview.py opens the red wall's Material tab and its Preview panel
with a simulated click, and waits for our engine's render of the sphere.
"""
from __future__ import annotations

import numpy as np

from tests.gui.support import console_errors, crop, session_fixture, write_png

session = session_fixture("preview", "drive_preview.py", timeout=300)


def _preview_box(session):
    """Where the preview image is drawn: under the Preview header, left of the column of
    preview-type buttons (screen pixels: left, top, right, bottom)."""
    left, _top, width, _height = session.result["region"]
    header_y = session.result["header_screen"][1]
    return [left + 15, header_y + 20, left + width - 75, header_y + 180]


def _red_share(rgb):
    r, g, b = (rgb[..., i].astype(int) for i in range(3))
    return float(((r > 60) & (r > 2 * g) & (r > 2 * b)).mean())


def test_our_engine_renders_the_preview(session):
    renders = session.result["renders"]
    assert renders and all(r["preview"] for r in renders), renders
    assert any(min(r["size"]) >= 96 for r in renders), renders  # the panel's sphere
    assert session.result["preview_panel_strings"] is not None


def test_preview_shows_the_red_material_shaded(session):
    box = _preview_box(session)
    shown = crop(session.image("material_preview"), box)
    # The panel closed: other UI there (a corner of the red Base Color swatch at most).
    before = crop(session.image("material_tab"), box)
    write_png(session.dir / "preview_crop_4x.png", np.kron(shown, np.ones((4, 4, 1), np.uint8)))
    assert _red_share(before) < 0.1, _red_share(before)
    assert _red_share(shown) > 0.2, _red_share(shown)  # a red sphere, not a grey placeholder
    red = shown[(shown[..., 0] > 60) & (shown[..., 0] > 2 * shown[..., 1])]
    assert red[:, 0].max() - red[:, 0].min() > 80, "the sphere is flat, not shaded"


def test_preview_sphere_is_anti_aliased(session):
    """Previews render with anti-aliasing 2 (properties.to_settings): along the sphere's
    left outline, where lit red meets the white backdrop, most rows have a pixel in
    between (measured: 70 % of the rows; 22 % without anti-aliasing)."""
    shown = crop(session.image("material_preview"), _preview_box(session)).astype(int)
    red, green = shown[..., 0], shown[..., 1]
    rows = []
    for y in range(shown.shape[0]):
        inside = np.nonzero((red[y] > 150) & (green[y] < 110))[0]
        if len(inside) >= 5:
            left = green[y, max(0, inside[0] - 3):inside[0]]
            rows.append(bool(((left > 110) & (left < 215)).any()))
    assert len(rows) > 50, len(rows)  # the sphere is there
    assert np.mean(rows) >= 0.5, np.mean(rows)


def test_no_errors_on_the_console(session):
    assert console_errors(session.log) == []
