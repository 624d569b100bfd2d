"""Save ours' frames (strength 1) for a few scenes, to compare two checkouts bit for bit."""
import sys
root = sys.argv[1]
sys.path.insert(0, root)
from tests.devkit import blender
blender.use_private_user_resources()
import bpy  # noqa
import numpy as np
blender.enable_addon()
from tests.devkit import reference as R, scenes
out = {}
for name in sys.argv[2].split(","):
    import importlib
    tree = importlib.import_module("bl_ext.rsm_dev.rsm_vsm.rsm_engine.render.light_tree")
    for use_tree in (False, True):
        tree.ENABLED = use_tree
        scenes.build(name, 128); sc = bpy.context.scene
        R.configure_ours(sc, indirect_strength=1.0); a, _ = R.render_to_array(sc)
        out[name + str(use_tree)] = a
    tree.ENABLED = False
np.savez(sys.argv[3], **out)
