"""The Rendered 3D viewport in a real Blender window (Xvfb), against an F12 render.

Opt-in: see tests/gui/support.py (BLENDER, BLENDER_GUI_EXEC) and docs/gui_tests.md.
One Blender session (tests/gui/drive_viewport.py) fits the camera frame to 800x600 whole
pixels of the viewport, switches to Rendered shading, screenshots each frame drawn until the
viewport converged, renders F12 at 800x600, redraws, then moves Suzanne, waits again, and
undoes the move.
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from tests.gui.support import console_errors, crop, session_fixture, write_png

session = session_fixture("viewport", "drive_viewport.py", timeout=600)

# What the converged camera frame may differ from F12 by, in 8-bit sRGB: the viewport draws
# a half-float texture through Blender's GPU display transform, F12 is saved through its
# CPU one, so a level or two apart at most (measured: 0.0001-0.0003 by region, 1 level at
# the 99th percentile, with Screen Space occlusion). Through the voxel grid (the default
# since issue 14) the refinement's passes average to F12's bounce within its noise only,
# the visible share being a ratio: 0.0007-0.0038 by region (the ceiling, lit by the bounce
# alone, the most) and 4 levels at the 99th percentile: faint grain in the difference at 4x,
# no structure. The refined frame before issue 16 (viewport samples and
# downscale) was 0.0045-0.0093 by region and 8 levels at the 99th percentile.
REGION_MAD = 2 / 255
P99_LEVELS = 4


def _frame(session, shot):
    return crop(session.image(shot), session.result["frame_screen"]).astype(np.float64)


@pytest.fixture(scope="module")
def f12(session):
    img = session.image("f12").astype(np.float64)
    assert img.shape == (600, 800, 3), img.shape
    return img


def _corr(a, b):
    return float(np.corrcoef(a.reshape(-1), b.reshape(-1))[0, 1])


def _stats(img, ref):
    diff = np.abs(img - ref)
    return {"mean": img.mean() / 255, "ref_mean": ref.mean() / 255,
            "corr": _corr(img, ref), "mad": float(diff.mean() / 255),
            "p99_levels": float(np.percentile(diff.max(axis=2), 99)),
            "regions": {name: float(diff[y0:y1, x0:x1].mean() / 255)
                        for name, (x0, y0, x1, y1) in REGIONS.items()}}


def test_converged_viewport_matches_f12(session, f12):
    view = _frame(session, "converged_clean")
    assert view.shape == f12.shape, (view.shape, session.result["frame_screen"])
    s = _stats(view, f12)
    _save_comparison(session, view, f12, s)
    assert abs(s["mean"] - s["ref_mean"]) <= 0.05 * s["ref_mean"], s
    assert s["corr"] >= 0.98, s


def test_converged_viewport_within_the_issue_target(session, f12):
    """Issue 16's target: mean absolute difference to F12 at most 1/200 in 8-bit sRGB; and,
    since a mean hides blotches (the refined frame of before met it at 0.00485), every
    region of the picture and the 99th percentile of the pixels within a level or two."""
    s = _stats(_frame(session, "converged_clean"), f12)
    assert s["mad"] <= 0.005, s
    assert max(s["regions"].values()) <= REGION_MAD, s
    assert s["p99_levels"] <= P99_LEVELS, s


def test_each_step_is_closer_to_f12(session, f12):
    """The first frame drawn is the farthest from F12, the converged one the closest; the
    passes on the way are in between (noise may swap two neighbours)."""
    steps = [d for d in session.result["draws"] if d.get("shot", "").startswith("first_")]
    errors = [_stats(_frame(session, d["shot"]), f12)["mad"] for d in steps]
    assert len(errors) >= 2, steps
    assert errors[0] == max(errors) and errors[-1] == min(errors), errors
    assert errors[-1] <= 0.005 < errors[0], errors


def test_every_frame_drawn_shows_the_scene(session, f12):
    """No black, grey or stale frame on the way: each frame drawn after switching to
    Rendered (and after the move and the undo) already shows the lit box."""
    shots = [d["shot"] for d in session.result["draws"] if d.get("shot")]
    for kind in ("first", "moved", "undone"):
        assert any(s.startswith(kind) for s in shots), (kind, shots)
    for shot in shots:
        s = _stats(_frame(session, shot), f12)
        assert abs(s["mean"] - s["ref_mean"]) <= 0.1 * s["ref_mean"], (shot, s)
        assert s["corr"] >= 0.9, (shot, s)


def test_first_frame_then_sample_passes(session):
    """A first frame at half the region's pixels (from 256x256 up), then passes of 1/8,
    1/8, 1/4 and 1/2 of the render samples over the camera frame, the status showing
    Cycles' "Sample N/M"; then the region around the frame. A frame that a faster one
    replaced before Blender redrew is never drawn (the next job starts as soon as one
    ends), so the statuses drawn are a part of that sequence, in its order."""
    left, top, width, height = session.result["region"]
    frames = [d for d in session.result["draws"] if d.get("shot", "").startswith("first_")]
    if frames[0]["quality"] == "first":
        assert frames[0]["size"] == [-(-width // 2), -(-height // 2)], frames[0]
    sequence = ["Sample 25/400"] + [f"Sample {n}/400" for n in (50, 100, 200, 400)]
    statuses = [d["status"] for d in frames]
    assert [s for s in sequence if s in statuses] == statuses, statuses
    assert [d["quality"] for d in frames[1:]] == ["pass"] * (len(frames) - 1), frames
    last = session.result["converged_draw"]
    assert last["converged"] and last["quality"] == "pass" and last["layers"] == 2, last
    assert last["size"] == [800, 600], last
    x0, y0, x1, y1 = session.result["frame_region"]
    assert last["rect"] == [round(x0), round(y0), round(x1), round(y1)], last
    assert last["status"] == "Sample 400/400", last
    _save_timings(session)


def test_f12_leaves_the_converged_viewport_alone(session):
    """F12 makes Blender call view_update with no updates: the session walks the scene,
    finds it unchanged, and keeps its frames (no new job)."""
    after = session.result["after_f12_draw"]
    assert after["frame"] == session.result["converged_draw"]["frame"], after
    assert after["converged"], after
    engine = session.result["converged_draw"]["engine"]
    syncs = [d for d in session.result["syncs"] if d["engine"] == engine]
    assert syncs[0]["sync"] == "full", syncs  # switching to Rendered: the first walk
    f12 = [d for d in syncs[1:] if d["t"] <= after["t"]]
    assert f12 and all(d["updates"] == 0 and d["sync"] == "unchanged" for d in f12), syncs


def test_a_new_window_leaves_the_converged_viewport_alone(session):
    """Window > New Window calls view_update with no updates too (and the new window's
    own viewport renders on its own): this viewport's frame stays."""
    assert session.result["new_window"], "no window was opened"
    after = session.result["after_new_window_draw"]
    converged = session.result["converged_draw"]
    assert after["frame"] == converged["frame"] and after["converged"], after
    t0 = session.result["after_f12_draw"]["t"]
    ours = [d for d in session.result["syncs"]
            if d["engine"] == converged["engine"] and t0 <= d["t"] <= after["t"]]
    assert all(d["sync"] == "unchanged" for d in ours), ours


def test_moving_an_object_changes_the_image_there(session):
    before = _frame(session, "converged_clean")
    after = _frame(session, "moved_clean")
    x0, y0 = session.result["frame_screen"][:2]
    boxes = [session.result["suzanne_before"], session.result["suzanne_after"]]
    # Suzanne's screen box before and after, in frame pixels, grown by 40 px for her
    # shadow and the bounce light she blocks nearby.
    mask = np.zeros(before.shape[:2], bool)
    for left, top, right, bottom in boxes:
        mask[max(0, int(top - y0) - 40):int(bottom - y0) + 40,
             max(0, int(left - x0) - 40):int(right - x0) + 40] = True
    change = np.abs(after - before).max(axis=2)
    changed = change > 24
    assert changed[mask].mean() > 0.1, "Suzanne's move did not show"
    outside = changed & ~mask
    assert outside.sum() <= 0.05 * changed.sum(), (int(outside.sum()), int(changed.sum()))
    # Beyond her neighbourhood only the bounce light may shift, a little.
    assert change[~mask].mean() < 3.0, change[~mask].mean()


def test_undo_brings_back_the_converged_frame(session):
    """Undo puts Suzanne back: the viewport renders again and converges on the very frame
    of before (the frames are deterministic)."""
    before = _frame(session, "converged_clean")
    undone = _frame(session, "undone_clean")
    assert np.abs(undone - before).max() <= 1, np.abs(undone - before).max()
    moved_t = session.result["moved_wall_s"]
    assert session.result["undone_wall_s"] > 0 and moved_t > 0


def test_no_errors_on_the_console(session):
    assert console_errors(session.log) == []


# -- for the person reading out/gui/viewport -------------------------------------------------

# Parts of the 800x600 camera frame (left, top, right, bottom) for compare.json.
REGIONS = {"back wall": (230, 100, 560, 260), "ceiling": (150, 0, 650, 60),
           "block, left face": (170, 250, 215, 560), "block, front": (230, 250, 390, 560),
           "floor": (120, 560, 680, 600), "red wall": (0, 50, 120, 500)}


def _save_comparison(session, view, f12, stats):
    diff = np.clip(np.abs(view - f12) * 4, 0, 255)
    write_png(session.dir / "compare_viewport_f12_diff4x.png",
              np.concatenate([view, f12, diff], axis=1).astype(np.uint8))
    (session.dir / "compare.json").write_text(json.dumps(stats, indent=1))


def _save_timings(session):
    rows = [{k: d.get(k) for k in ("t", "quality", "size", "seconds", "status", "shot")}
            for d in session.result["draws"] if d.get("shot")]
    (session.dir / "timings.json").write_text(json.dumps({
        "frames": rows, "converged_wall_s": session.result["converged_wall_s"],
        "moved_wall_s": session.result["moved_wall_s"],
        "undone_wall_s": session.result["undone_wall_s"], "f12_s": session.result["f12_s"],
        "syncs": session.result["syncs"]}, indent=1))
