"""(h) Closed white room under a point light, with boxes standing on the floor: the bounce
light on the floor right around each box's base is where light that passes through a box
shows as a halo (issue 14). The camera looks down at the boxes, so a 10 cm band around
each base is several pixels wide at 128 x 128."""
import math

from . import _common as C

# name: (lo, hi, turn about z in degrees); all stand on the floor (z = 0)
BOXES = {
    "BoxA": ((-1.15, -0.75, 0.0), (-0.55, -0.15, 0.6), 0.0),
    "BoxB": ((0.35, -0.95, 0.0), (0.95, -0.45, 0.9), 20.0),
    "BoxC": ((-0.45, 0.55, 0.0), (0.45, 0.95, 0.4), -10.0),
}
FLOOR = "Room_floor"
BAND = 0.10  # metres around each base


def build(resolution: int = 128):
    C.reset(resolution)
    white = C.material("White")
    mats = {k: white for k in ("floor", "ceiling", "-x", "+x", "-y", "+y")}
    C.room("Room", (-2.0, -2.0, 0.0), (2.0, 2.0, 2.5), 0.2, mats)
    grey = C.material("Grey", (0.5, 0.5, 0.5))
    for name, (lo, hi, turn) in BOXES.items():
        C.box(name, lo, hi, grey if name == "BoxB" else white, rotation_z=math.radians(turn))
    C.light("POINT", (0.3, 0.4, 2.1), 300.0)
    C.camera((0.1, -1.85, 2.3), (-0.1, -0.2, 0.2), lens=20.0)


def footprint_distance(name, x, y):
    """Distance in the floor plane from points (x, y) to box `name`'s footprint (0 inside)."""
    import numpy as np
    (x0, y0, _), (x1, y1, _), turn = BOXES[name]
    cx, cy, hx, hy = (x0 + x1) / 2, (y0 + y1) / 2, (x1 - x0) / 2, (y1 - y0) / 2
    c, s = math.cos(math.radians(turn)), math.sin(math.radians(turn))
    dx, dy = np.asarray(x) - cx, np.asarray(y) - cy
    u, v = c * dx + s * dy, -s * dx + c * dy  # into the box's frame
    return np.hypot(np.maximum(np.abs(u) - hx, 0.0), np.maximum(np.abs(v) - hy, 0.0))
