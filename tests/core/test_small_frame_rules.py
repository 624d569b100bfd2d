"""Which frame sizes the small-frame rules act on (issue 14; docs/fidelity.md "The
small-frame rules at 256x256"). The grid's quarter weight near another surface
(indirect.near_outer) and the small frames' marches (frame.SMALL_FRAME_MARCHES) act on grids
of under 80 rows and frames under 640x360's grid: at 256x256 (a 64-row grid, as 128x128's)
both still lowered the indirect error against Cycles' 256x256 references. The listed pixels'
3x3 window (indirect.list_narrow) is a window of the frame's pixels, and at 256x256 it raised
the error on 3 of 4 scenes over four sample patterns (soft_light +0.0007 to +0.0032, a
beaded line along the block's foot), so it wants a frame of under LIST_NARROW_PIXEL_ROWS
rows too: 128x128 keeps it, 256x256 and larger frames fit the 5x5."""
import pytest

from rsm_engine.render import Settings, indirect
from rsm_engine.render.demo_scene import cornell_box
from rsm_engine.render.frame import plan_frame


def planned(size, **settings):
    frame = plan_frame(cornell_box((8, 8)), Settings(resolution=size, **settings), 16384,
                       8192, [])
    return frame, -(-frame.size[1] // frame.grid_scale)


@pytest.mark.parametrize("size, rows, near, narrow", [
    ((128, 128), 64, 0.25, 1.9),
    ((256, 256), 64, 0.25, 0.0),
    ((320, 240), 60, 0.25, 0.0),
    ((640, 360), 90, 0.5, 0.0),
    ((1920, 1080), 270, 0.5, 0.0)])
def test_the_small_frame_rules_act_where_measured(size, rows, near, narrow):
    frame, grid_rows = planned(size)
    assert grid_rows == rows
    assert indirect.near_outer(grid_rows, frame.settings.small_frame_boost) == near
    assert indirect.list_narrow(frame) == narrow
    assert (frame.march_groups > indirect.MAX_MARCH_GROUPS) == (size[0] * size[1] < 640 * 360)


def test_no_small_frame_rule_without_the_boost():
    frame, grid_rows = planned((128, 128), small_frame_boost=False)
    assert indirect.near_outer(grid_rows, False) == 0.5
    assert indirect.list_narrow(frame) == 0.0
    assert frame.march_groups <= indirect.MAX_MARCH_GROUPS


def test_supersampling_counts_the_frames_pixels():
    # Supersampling 2 at 128x128: a 64-row grid of a 256-row frame, whose pixels are 256^2's
    frame, grid_rows = planned((128, 128), antialiasing=2)
    assert (grid_rows, frame.size[1]) == (64, 256)
    assert indirect.list_narrow(frame) == 0.0
