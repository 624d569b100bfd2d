# SPDX-License-Identifier: GPL-3.0-or-later
"""RSM + VSM render engine for Blender (extension entry point).

Installed, this package is ``bl_ext.<repo>.rsm_vsm``: every import is relative.
"""
from __future__ import annotations

if "bpy" in locals():
    import importlib
    importlib.reload(blender)

import bpy

from .rsm_engine import blender


def register():
    blender.register()


def unregister():
    blender.unregister()
