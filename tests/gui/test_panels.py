"""Our panels as Blender draws them in a real window (Xvfb): Render and Light Properties and
Preferences > Add-ons > RSM + VSM with Check OpenGL pressed.

Opt-in: see tests/gui/support.py (BLENDER, BLENDER_GUI_EXEC) and docs/gui_tests.md.
The texts come from the drawn layouts (UILayout.introspect in tests/gui/drive_panels.py),
not from reading pixels; the screenshots are for a person to look at.
"""
from __future__ import annotations

import pytest

from tests.gui.support import console_errors, session_fixture

RENDER_PANELS = ("RSMVSM_RENDER_PT_indirect", "RSMVSM_RENDER_PT_shadows",
                 "RSMVSM_RENDER_PT_film", "RSMVSM_RENDER_PT_passes")


session = session_fixture("panels", "drive_panels.py", timeout=300)


@pytest.mark.parametrize("tab", ["render_tab", "render_tab_large"])
def test_render_properties_show_our_panels(session, tab):
    shown = session.result[tab]
    assert set(RENDER_PANELS) <= set(shown["polled"]), shown["polled"]
    # Open by default: drawn, with their labels.
    indirect = set(shown["drawn"]["RSMVSM_RENDER_PT_indirect"])
    assert {"Strength", "Samples Render", "Viewport", "Radius", "Local Share", "Map Size",
            "Downscale Render", "Occlusion", "Method", "Resolution Render"} <= indirect, indirect
    shadows = set(shown["drawn"]["RSMVSM_RENDER_PT_shadows"])
    assert {"Map Size", "Softness", "Soft Shadows", "Light Bleed Reduction",
            "Minimum Variance"} <= shadows, shadows
    # Blender's own panels that ui.py enables for the engine (colour management).
    assert "RENDER_PT_color_management" in shown["polled"], shown["polled"]


def test_closed_render_panels_draw_their_labels(session):
    closed = session.result["closed_panels"]
    assert {"Anti-Aliasing Render", "Filter Size", "Transparent",
            "Supersampling"} <= set(closed["RSMVSM_RENDER_PT_film"]), closed
    assert {"Z", "Normal", "Direct", "Indirect", "Shadow", "Reflective Shadow Map",
            "Indirect Recomputed"} <= set(closed["RSMVSM_RENDER_PT_passes"]), closed


def test_light_properties_show_our_shadow_panel(session):
    shown = session.result["light_tab"]
    assert "RSMVSM_LIGHT_PT_shadow" in shown["drawn"], sorted(shown["drawn"])
    assert {"Map Size", "Softness"} <= set(shown["drawn"]["RSMVSM_LIGHT_PT_shadow"])
    # Blender's fuller EEVEE light panel stands in for the plain one (ui.py).
    assert "DATA_PT_EEVEE_light" in shown["drawn"], sorted(shown["drawn"])
    assert "DATA_PT_light" not in shown["drawn"], sorted(shown["drawn"])
    assert "Power" in shown["drawn"]["DATA_PT_EEVEE_light"], shown["drawn"]["DATA_PT_EEVEE_light"]


def test_preferences_check_opengl(session):
    before, after = session.result["prefs_before_check"], session.result["prefs_after_check"]
    assert "Check OpenGL" in before, before
    assert not any(s.startswith("OpenGL ") for s in before), before
    assert session.result["check_opengl"] == ["FINISHED"]
    found = [s for s in after if s.startswith("OpenGL ") and " on " in s]
    assert found, after  # e.g. "OpenGL 4.5 (Core Profile) Mesa ... on llvmpipe (...)"
    assert any("Samples" in s for s in after), after  # the defaults for new scenes
    # No column heading: Blender shows one beside the first checkbox (it sat at Occlusion).
    assert "Defaults for New Scenes" not in before, before


def test_no_errors_on_the_console(session):
    assert console_errors(session.log) == []
