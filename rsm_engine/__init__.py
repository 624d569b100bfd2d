"""rsm_vsm: one-bounce global illumination from Reflective Shadow Maps with soft Variance
Shadow Maps. ``render`` is the bpy-free core, ``blender`` the thin Blender bridge."""
