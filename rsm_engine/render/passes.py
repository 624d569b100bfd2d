"""The passes a frame can deliver: one table, read by the core (what to compute and read
back) and by the bridge (what to register with Blender, filtered by the view layer's
toggles)."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PassInfo:
    name: str
    channels: int
    chanid: str  # Blender's channel letters, one per channel
    kind: str  # Blender's pass type: 'COLOR', 'VECTOR' or 'VALUE'


# In the order Blender lists them.
PASSES = (
    PassInfo("Combined", 4, "RGBA", 'COLOR'),
    PassInfo("Depth", 1, "Z", 'VALUE'),
    PassInfo("Normal", 3, "XYZ", 'VECTOR'),
    PassInfo("Direct", 3, "RGB", 'COLOR'),
    PassInfo("Indirect", 3, "RGB", 'COLOR'),
    PassInfo("Shadow", 1, "X", 'VALUE'),
    # Cycles' light passes (its names from Blender 5.0; the bridge renames them for older
    # versions), the world light included as in Cycles: Combined = Diffuse Direct x Diffuse
    # Color + Glossy Direct x Glossy Color + Indirect + emission
    PassInfo("Diffuse Direct", 3, "RGB", 'COLOR'),
    PassInfo("Diffuse Color", 3, "RGB", 'COLOR'),
    PassInfo("Glossy Direct", 3, "RGB", 'COLOR'),
    PassInfo("Glossy Color", 3, "RGB", 'COLOR'),
    PassInfo("RSM", 3, "RGB", 'COLOR'),  # debug: the first shadow light's flux buffer
    PassInfo("ShadowDepth", 1, "Z", 'VALUE'),  # debug: its shadow map's depths, metres
    PassInfo("IndirectRecomputed", 1, "X", 'VALUE'),  # debug: pixels gathered in full
)
PASS_BY_NAME = {p.name: p for p in PASSES}
