"""Viewport benchmark: the Rendered viewport's frames, one by one, until it converges.

    .venv/bin/python scripts/bench_viewport.py [--size 1322x784] [--frame 800x600]
        [--repeat 2] [--png DIR]

``bench_viewport(width, height, frame)`` is the function scripts/bench.py calls (the add-on
must be enabled, as bench.py and scripts/render.py do); run as a script it enables the
source-tree add-on itself. The scene is the demo Cornell box (``cornell_spot``, as
scripts/render.py renders it) in camera view: a region of --size whose camera frame covers
--frame pixels in its middle (the GUI test's 1322x784 and 800x600), or the whole region
without --frame. ViewportSession is fed that view as region data and renders on the
engine's GL thread, as in Blender, driven the way view_draw drives it.

Printed: the sync (full extraction, then an incremental one after moving an object); per
frame shown (the first frame, each pass of the accumulation, the surround) its size,
samples ("Sample N/M"), the median wall time of the job with its stages, and the time
since the view was first drawn; the time to converge; how far the converged camera frame is
from an F12 render of the same camera at the frame's size; and what drawing a frame costs
on top (the CPU copy into a gpu.types.Buffer; the GPU upload needs a GPU context).
"""
from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PKG = "bl_ext.rsm_dev.rsm_vsm"


def _modules(pkg):
    return {name: importlib.import_module(f"{pkg}.rsm_engine.blender.{name}")
            for name in ("viewport", "viewport_session", "scene_cache", "gl_thread",
                         "objects", "extract")}


def _camera_view(m, cam, depsgraph, size, frame):
    """region_data / space_data stand-ins for a region of ``size`` in camera view whose
    camera frame covers ``frame`` pixels in its middle (the whole region without one)."""
    from types import SimpleNamespace

    import numpy as np
    (rw, rh), (fw, fh) = size, frame or size
    ev = cam.evaluated_get(depsgraph)
    mw = np.array(ev.matrix_world, np.float64)
    mw[:3, :3] /= np.linalg.norm(mw[:3, :3], axis=0)
    proj = np.array(ev.calc_matrix_camera(depsgraph, x=fw, y=fh), np.float64)
    x0, y0 = (rw - fw) // 2, (rh - fh) // 2
    if frame:
        proj = np.linalg.inv(m["objects"].crop_matrix((x0, y0, x0 + fw, y0 + fh), rw, rh)) @ proj
    region = SimpleNamespace(view_matrix=np.linalg.inv(mw), window_matrix=proj,
                             view_perspective='CAMERA')
    return region, SimpleNamespace(clip_start=0.01, clip_end=1000.0, camera=cam)


def _converge(session, view, final, first):
    """Drive update() as view_draw does, until no job is left: (frame, seconds since the
    start) of each frame that came in on top or under it."""
    start, seen, out = time.perf_counter(), set(), []
    while True:
        layers = session.update(view, final, first)
        for frame in layers:
            if frame.want[0] == session.version and id(frame) not in seen:
                seen.add(id(frame))
                out.append((frame, time.perf_counter() - start))
        if not session.busy:
            return out
        session.wait(600)


def bench_viewport(width=1322, height=784, frame=(800, 600), repeat=2, pkg=PKG,
                   png_dir=None, out=print):
    """Print (and return as a dict) the viewport's frames at width x height."""
    import bpy

    sys.path.insert(0, str(ROOT))
    from tests.devkit import scenes

    m = _modules(pkg)
    vp, vs = m["viewport"], m["viewport_session"]
    scenes.build("cornell_spot", 512)  # the README demo
    scene = bpy.context.scene
    scene.render.engine = 'RSM_VSM'
    fw, fh = frame or (width, height)
    scene.render.resolution_x, scene.render.resolution_y = fw, fh
    session = vs.ViewportSession(cache=m["scene_cache"].SceneCache())
    dg = bpy.context.evaluated_depsgraph_get()
    results = _time_sync(session, dg)
    view = vp.view_from_region(*_camera_view(m, scene.camera, dg, (width, height), frame),
                               width, height, scene)
    final = vp.final_settings(scene, width, height)
    first = vp.first_settings(scene, width, height)
    info = m["gl_thread"].gl_info()
    out(f"# viewport {width}x{height}, camera frame {fw}x{fh} at {view.target}, demo "
        f"Cornell box, GL: {info['renderer']}")
    out(f"sync: full {results['sync_full_s'] * 1e3:.1f} ms ({session.stats.instances} "
        f"objects), after a move {results['sync_mode']} "
        f"{(results['sync_incremental_s'] or float('nan')) * 1e3:.2f} ms")
    runs = []
    for n in range(repeat + 1):  # the first run warms up (targets, shader variants)
        session.version += 1  # as an edit would: start again from the first frame
        runs.append(_converge(session, view, final, first))
    runs = runs[1:]
    out("| frame | size | samples | AA | job ms | since start ms | stages (ms) |")
    out("|---|---|---|---|---|---|---|")
    frames = []
    for k, (f, _t) in enumerate(runs[0]):
        job = statistics.median(run[k][0].seconds for run in runs)
        since = statistics.median(run[k][1] for run in runs)
        stages = ", ".join(f"{name} {v * 1e3:.0f}" for name, v in f.timings.items())
        aa = first.antialiasing if f.quality == vs.FIRST else final.antialiasing
        out(f"| {f.quality} | {f.pixels.shape[1]}x{f.pixels.shape[0]} | Sample "
            f"{f.samples}/{f.total} | {aa} | {job * 1e3:.0f} | {since * 1e3:.0f} | "
            f"{stages} |")
        frames.append(dict(quality=f.quality, size=f.pixels.shape[1::-1], samples=f.samples,
                           job_s=job, since_s=since))
    converge = statistics.median(run[-1][1] for run in runs)
    out(f"converged after {converge:.2f} s (median of {repeat})")
    results.update(frames=frames, converge_s=converge)
    results.update(_against_f12(m, session, scene, dg, (fw, fh), out))
    if png_dir is not None:
        from rsm_engine.render.png import to_srgb8, write_png
        Path(png_dir).mkdir(parents=True, exist_ok=True)
        for f, _t in runs[-1]:
            write_png(Path(png_dir) / f"viewport_{f.quality}_{f.samples}.png",
                      to_srgb8(f.pixels[..., :3]))  # write_png takes rows bottom-up
    results.update(_drawing_cost(session.latest.pixels, out))
    session.free()
    return results


def _against_f12(m, session, scene, depsgraph, size, out) -> dict:
    """The converged camera frame against F12's render of the same camera at that size."""
    import numpy as np
    vp, gl = m["viewport"], m["gl_thread"]
    core, _ = m["extract"].extract_scene(depsgraph, scene.camera, *size,
                                         cache=m["scene_cache"].SceneCache().begin("f12"))
    settings = vp.final_settings(scene, *size)
    t0 = time.perf_counter()
    f12 = gl.run_on_gl_thread(lambda: gl.get_renderer().render(core, settings)).result()
    seconds = time.perf_counter() - t0
    diff = np.abs(session.latest.pixels - f12.passes["Combined"])
    out(f"F12 of the same camera at {size[0]}x{size[1]}: {seconds * 1e3:.0f} ms; the "
        f"converged frame differs by at most {diff.max():.2e} (linear)")
    return dict(f12_s=seconds, f12_max_diff=float(diff.max()))


def _time_sync(session, depsgraph):
    """A full sync, then an incremental one with the real updates of a moved object."""
    import bpy
    t0 = time.perf_counter()
    session.sync(depsgraph)
    t_full = time.perf_counter() - t0
    timed = {}

    def handler(_scene, depsgraph):
        t = time.perf_counter()
        timed["mode"] = session.sync(depsgraph)
        timed["s"] = time.perf_counter() - t

    bpy.app.handlers.depsgraph_update_post.append(handler)
    try:
        block = bpy.data.objects["Block"]
        block.location.x += 0.05
        bpy.context.view_layer.update()
    finally:
        bpy.app.handlers.depsgraph_update_post.remove(handler)
    return {"sync_full_s": t_full, "sync_incremental_s": timed.get("s"),
            "sync_mode": timed.get("mode")}


def _drawing_cost(pixels, out) -> dict:
    """What drawing a frame costs on top of it: the CPU copy into a gpu.types.Buffer, and
    the upload where a GPU context exists."""
    import bpy
    import numpy as np
    t0 = time.perf_counter()
    for _ in range(5):
        flat = np.ascontiguousarray(pixels, np.float32).reshape(-1).copy()
    copy = (time.perf_counter() - t0) / 5
    out(f"upload, CPU side: {copy * 1e3:.2f} ms to copy {flat.nbytes / 1e6:.1f} MB of float "
        f"RGBA (what gpu.types.Buffer does)")
    upload = None
    if not bpy.app.background:
        import gpu
        t0 = time.perf_counter()
        buf = gpu.types.Buffer('FLOAT', flat.size, flat)
        tex = gpu.types.GPUTexture(pixels.shape[1::-1], format='RGBA16F', data=buf)
        tex.read()  # waits for the upload
        upload = time.perf_counter() - t0
        out(f"upload, Buffer + GPUTexture(RGBA16F): {upload * 1e3:.2f} ms")
    else:
        out("upload, GPUTexture: not measurable in background mode (no GPU context); "
            "expect about the CPU copy plus one 8-byte-per-pixel transfer")
    return dict(buffer_copy_s=copy, upload_s=upload)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="1322x784", help="the region's size")
    ap.add_argument("--frame", default="800x600",
                    help="the camera frame's size in it; '' for the whole region")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--png", default=None, help="also write each frame as a PNG here")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    frame = tuple(int(v) for v in args.frame.lower().split("x")) if args.frame else None
    sys.path.insert(0, str(ROOT))
    from tests.devkit import blender
    blender.use_private_user_resources("rsm_vsm_bench_")
    import bpy  # noqa: F401  (after the user directory; makes addon_utils importable)
    blender.enable_addon()
    bench_viewport(w, h, frame, args.repeat, pkg=blender.ADDON, png_dir=args.png)


if __name__ == "__main__":
    main()
