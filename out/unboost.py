"""unboost.py: study: 128² indirect rRMSE (issue 14's) of the default frame and of the film
samples' own gathers at the Samples setting unboosted (the small frame's up-to-4x off)."""
import sys, importlib
sys.path.insert(0, sys.argv[2] if len(sys.argv) > 2 else "/work/wt/samplecost")
from tests.devkit import blender
blender.use_private_user_resources()
import bpy  # noqa
blender.enable_addon()
from tests.devkit import reference as R, metrics as M
sg = importlib.import_module("bl_ext.rsm_dev.rsm_vsm.rsm_engine.render.sample_gather")
_g = sg.gather
MODE = {"on": False}
def g2(device, frame, define, contact, uniforms, textures):
    if MODE["on"]:
        s = frame.settings.samples
        uniforms = dict(uniforms, u_samples=min(uniforms["u_samples"], s),
                        u_local_samples=min(uniforms["u_local_samples"],
                                            int(round(s * min(max(frame.settings.local_fraction, 0), 1)))))
    return _g(device, frame, define, contact, uniforms, textures)
sg.gather = g2
for name in sys.argv[1].split(","):
    p = R.reference_path(name, 128, "indirect_aa")
    if not p.exists(): print("no cached reference", name); continue
    ref = R.reference(name, 128, "indirect_aa")
    for on in (False, True):
        MODE["on"] = on
        img, _ = R.ours_indirect(name, 128)
        print(f"RESULT {name} unboosted={on}: {M.rrmse(img, ref):.4f}", flush=True)
