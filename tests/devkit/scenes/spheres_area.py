"""(j) issue 15: the sphere rows (spheres.py) under a 1 m square area light."""
from . import spheres

SOURCES = (spheres,)  # the reference cache hashes it too


def build(resolution: int = 128):
    spheres.build(resolution, "AREA")
