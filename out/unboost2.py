"""unboost2.py: study: 128² indirect rRMSE with the film samples' own gathers at a share of
the small frame's boosted samples (ind._film_sample_counts patched)."""
import sys, importlib
sys.path.insert(0, "/work/wt/samplecost")
from tests.devkit import blender
blender.use_private_user_resources()
import bpy  # noqa
blender.enable_addon()
from tests.devkit import reference as R, metrics as M
ind = importlib.import_module("bl_ext.rsm_dev.rsm_vsm.rsm_engine.render.indirect")
orig = lambda frame: dict(u_samples=min(frame.samples, int(frame.settings.samples)))
def share(d):
    def f(frame):
        s = max(orig(frame)["u_samples"], frame.samples // d)
        return dict(u_samples=s, u_local_samples=int(round(s * min(max(frame.settings.local_fraction, 0), 1))))
    return f
for name in sys.argv[1].split(","):
    ref = R.reference(name, 128, "indirect_aa") if R.reference_path(name, 128, "indirect_aa").exists() else None
    if ref is None: print("no ref", name); continue
    for d in [int(v) for v in (sys.argv[2] if len(sys.argv) > 2 else "1,2").split(",")]:
        ind._film_sample_counts = share(d)
        img, _ = R.ours_indirect(name, 128)
        print(f"RESULT {name} boosted/{d}: {M.rrmse(img, ref):.4f}", flush=True)
