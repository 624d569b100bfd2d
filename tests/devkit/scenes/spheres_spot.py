"""(i) issue 15: the sphere rows (spheres.py) under a spot light of radius 0.1 m."""
from . import spheres

SOURCES = (spheres,)  # the reference cache hashes it too


def build(resolution: int = 128):
    spheres.build(resolution, "SPOT")
