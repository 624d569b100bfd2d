"""The pieces of scripts/bench.py: probes that time the bridge from outside, timed F12
frames of our engine, PNGs, and Markdown tables (see bench.py for what is measured)."""
from __future__ import annotations

import importlib
import resource
import sys
import time
from pathlib import Path

# The core's stages in frame order (RenderResult.timings; a stage that did not run is absent).
STAGES = ("Geometry", "Voxels", "G-buffer", "Film samples", "Interpolation", "Light maps",
          "Blur", "Emitter views", "Direct", "Indirect", "Denoise", "Edges", "Film direct",
          "Composite", "Readback")


def parse_sizes(text):
    sizes = []
    for item in filter(None, (t.strip() for t in text.split(","))):
        w, _, h = item.lower().partition("x")
        if not (w.isdigit() and h.isdigit()) or min(int(w), int(h)) < 1:
            raise SystemExit(f"bad size {item!r}: expected WxH, e.g. 640x360")
        sizes.append((int(w), int(h)))
    return sizes


# ------------------------------------------------------------------------------ probes
class Probe:
    """Times the bridge's pieces by wrapping them in this process (no file is changed)."""

    def __init__(self, pkg):
        self.gl_thread = sys.modules[pkg + ".rsm_engine.blender.gl_thread"]
        final = sys.modules[pkg + ".rsm_engine.blender.final"]
        extract = sys.modules[pkg + ".rsm_engine.blender.extract"]
        renderer = importlib.import_module(pkg + ".rsm_engine.render.renderer")  # lazy there
        self.last = {}
        self._wrap(extract, "extract_scene", "extract", self._keep_stats)
        self._wrap(renderer.Renderer, "render", "core", self._keep_result)
        self._wrap(final, "render", "engine")
        self._wrap(final, "write_passes", "write")

    def _wrap(self, owner, name, key, keep=None):
        original = getattr(owner, name)
        last = self.last

        def wrapper(*args, **kwargs):
            start = time.perf_counter()
            try:
                out = original(*args, **kwargs)
            finally:
                last[key] = last.get(key, 0.0) + time.perf_counter() - start
            if keep is not None:
                keep(out)
            return out

        setattr(owner, name, wrapper)

    def _keep_stats(self, out):
        self.last["stats"] = out[1]

    def _keep_result(self, res):
        self.last["timings"] = dict(res.timings)
        self.last["passes"] = {k: res.passes[k] for k in ("Combined", "Indirect",
                                                          "IndirectRecomputed")
                               if k in res.passes}

    def renderer(self):
        return self.gl_thread._renderer


def gl_bytes(renderer) -> int:
    """Bytes held by the renderer's GL objects (targets, cubes, mesh buffers)."""
    if renderer is None or renderer.ctx is None:
        return 0

    def tex(t, faces=1):
        return faces * t.width * t.height * t.components * 4

    total = 0
    for target in renderer.held_targets.values():
        if hasattr(target, "textures"):
            total += sum(tex(t) for t in target.textures)
            if target.depth is not None:
                total += target.size[0] * target.size[1] * 4
        elif hasattr(target, "staging"):  # a cube map and its staging buffer
            total += tex(target.texture, 6) + target.staging.size
        else:  # lookup tables (brdf_tables.BrdfTextures)
            total += sum(t.width * t.height * getattr(t, "depth", 1) * t.components * 4
                         for t in target.by_sampler.values())
    for _, gpu in renderer.geometry._meshes.values():
        if gpu is not None:
            total += gpu.vbo.size + gpu.ibo.size
    return total


def rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0  # KiB on Linux


# ------------------------------------------------------------------------------ renders
def f12():
    import bpy
    start = time.perf_counter()
    bpy.ops.render.render()
    return time.perf_counter() - start


def set_size(sc, size):
    sc.render.resolution_x, sc.render.resolution_y = size
    sc.render.resolution_percentage = 100


def measured_passes(sc, on):
    """The Indirect and IndirectRecomputed passes the error tables read, or the scene's
    default passes (Combined only), which the timed frames use."""
    for view_layer in sc.view_layers:
        view_layer.rsm_vsm.use_pass_indirect = on
    sc.rsm_vsm.debug_interpolation = on


def ours(sc, probe, size, samples, scale, repeat, warm, **settings):
    """Best of `repeat` F12 frames with Blender's default passes and their breakdown (after
    one warm-up if `warm`), plus the passes of one more, untimed frame for the errors."""
    from tests.devkit import reference as R  # imports bpy: after the user directory is set
    R.configure_ours(sc, samples=samples, indirect_downscale=scale, **settings)
    set_size(sc, size)
    measured_passes(sc, False)
    if warm:
        f12()
    best = None
    for _ in range(repeat):
        probe.last.clear()
        total = f12()
        if "timings" not in probe.last:
            raise SystemExit("the RSM + VSM engine did not render (see the messages above)")
        run = dict(probe.last, total=total)
        if best is None or total < best["total"]:
            best = run
    best["rss"] = rss_mb()
    best["gl"] = gl_bytes(probe.renderer()) / 2**20
    measured_passes(sc, True)
    probe.last.clear()
    f12()
    best["passes"] = probe.last["passes"]
    measured_passes(sc, False)
    rec = best["passes"].get("IndirectRecomputed")
    best["recomputed"] = float(rec.mean()) if rec is not None and scale > 1 else float("nan")
    return best


def save_png(path, rgb, exposure=0.0):
    from rsm_engine.render.png import to_srgb8, write_png
    write_png(path, to_srgb8(rgb[..., :3], exposure))


# ------------------------------------------------------------------------------ tables
def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def ms(seconds):
    return "-" if seconds is None or seconds != seconds else f"{seconds * 1000:.0f}"


def sz(size):
    return f"{size[0]}x{size[1]}"


class Report:
    def __init__(self):
        self.parts = []

    def add(self, text):
        print(text + "\n", flush=True)
        self.parts.append(text)

    def write(self, path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text("\n\n".join(self.parts) + "\n")
