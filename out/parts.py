"""parts.py ROOT RES [SCENE]: per-part times (ctx.finish() around each) of the film samples'
own gather, best of 3 warm renders, plus the frame with sample_gather on/off, round-robin."""
import sys, time, importlib, collections
root = sys.argv[1]
sys.path.insert(0, root)
from tests.devkit import blender
blender.use_private_user_resources()
import bpy  # noqa
blender.enable_addon()
from tests.devkit import reference as R, scenes
mod = lambda m: importlib.import_module("bl_ext.rsm_dev.rsm_vsm.rsm_engine.render." + m)
sg, pl, comp, ind, tg = mod("sample_gather"), mod("pixel_list"), mod("composite"), mod("indirect"), mod("targets")
res = sys.argv[2] if len(sys.argv) > 2 else "256"
w, h = (int(v) for v in res.split("x")) if "x" in res else (int(res), int(res))
scene = sys.argv[3] if len(sys.argv) > 3 else "cornell_spot"
acc = collections.defaultdict(float)
CTX = []
def timed(label, fn, get_ctx=None):
    def wrap(*a, **k):
        dev = a[0] if a and hasattr(a[0], "ctx") else None
        ctx = dev.ctx if dev else (CTX[0] if CTX else None)
        if dev and not CTX: CTX.append(dev.ctx)
        if ctx: ctx.finish()
        t = time.perf_counter(); r = fn(*a, **k)
        if ctx: ctx.finish()
        acc[label] += time.perf_counter() - t
        return r
    return wrap
_prep = timed("prepare (mask+lists)", sg.prepare)
COUNTS = {}
def _prep2(*a, **k):
    r = _prep(*a, **k)
    COUNTS.update({kk: (v[0].count, v[0].size) for kk, v in sg._state.get("lists", {}).items()})
    il = a[3]
    if il is not None and il.pixel_list is not None: COUNTS["listed"] = (getattr(il.pixel_list, "count", None), il.pixel_list.slots.size)
    return r
sg.prepare = _prep2
_g = timed("gathers (per light)", sg.gather)
STUDY = {}
def _g2(device, frame, define, contact, uniforms, textures):
    if STUDY.get("nocontact"): contact = {}
    if STUDY.get("quarter"):  # study only: a quarter of the samples, local and global
        uniforms = dict(uniforms, u_samples=max(uniforms["u_samples"] // 4, 1),
                        u_local_samples=max(uniforms.get("u_local_samples", 4) // 4, 1))
    return _g(device, frame, define, contact, uniforms, textures)
sg.gather = _g2
sg.scatter = timed("scatters", sg.scatter)
pl.build = timed("  lists' builds (in prepare)", pl.build)
tg.Target.read = (lambda f: (lambda self, *a, **k: timed("  readbacks (all)", lambda: f(self, *a, **k))()))(tg.Target.read)
comp.composite_samples = timed("composite_samples", comp.composite_samples)
ind.denoise_indirect = timed("denoise_indirect", ind.denoise_indirect)
_tp = mod("targets").TargetPool if hasattr(mod("targets"), "TargetPool") else None
if _tp is not None:
    _df = _tp.draw_fullscreen
    def _df2(self, program, target, **t):
        self.ctx.finish(); t0 = time.perf_counter(); _df(self, program, target, **t); self.ctx.finish()
        acc["  draw into " + "x".join(map(str, target.size))] += time.perf_counter() - t0
    _tp.draw_fullscreen = _df2
# renderer imports names via modules? patch renderer's references too
rr = mod("renderer")
for name in ("sample_gather", "composite", "indirect"):
    pass
scenes.build(scene, w); sc = bpy.context.scene
sc.render.resolution_x, sc.render.resolution_y = w, h
R.configure_ours(sc)
best = {}
_shape = getattr(sg, "list_shape", None)
SHAPES = {"w1024s8": lambda c: dict(width=1024, rows_step=8), "w1024s4": lambda c: dict(width=1024, rows_step=4),
          "w256s4": lambda c: dict(width=256, rows_step=4), "adaptive": _shape}
VARIANTS = sys.argv[4].split(",") if len(sys.argv) > 4 else ["on", "off"]
for rnd in range(4):
    for on in VARIANTS:
        sg.ENABLED = on != "off"
        sg.list_shape = SHAPES.get(on, _shape)
        STUDY["nocontact"] = on == "nocontact"
        STUDY["quarter"] = on == "quarter"
        ind.MAX_MARCH_GROUPS = int(on[6:]) if on.startswith("groups") else 32  # study only
        acc.clear()
        t = time.perf_counter(); R.render_to_array(sc); dt = time.perf_counter() - t
        if rnd:
            parts = dict(acc, frame=dt)
            prev = best.setdefault(on, {})
            for k, v in parts.items(): prev[k] = min(prev.get(k, 1e9), v)
sg.ENABLED = True
print("COUNTS", COUNTS)
for on in VARIANTS:
    for k, v in sorted(best[on].items()):
        print(f"RESULT {scene} {res} sg={on}: {k} {v*1000:.1f} ms")
